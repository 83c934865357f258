// Trial metrics and the per-step table of a trial (trial_metrics.hpp), as numpy arrays.
#include <cstdint>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/control/trial_metrics.hpp"

#include "described_class.hpp"
#include "expose.hpp"
#include "numpy_arrays.hpp"

namespace py = pybind11;

namespace cgopt::python {
void expose_analysis(py::module_& m) {
  py::class_<TrialMetrics> metrics(m, "TrialMetrics",
                                   "What a trial achieved (trial_metrics.hpp): SI units, angles in rad; SDs "
                                   "are population SDs; NaN where there is no successful step.");
  def_described_result(metrics).def("__repr__", [](const TrialMetrics& t) {
    return "TrialMetrics(time=" + std::to_string(t.time) + ", steps=" + std::to_string(t.steps) +
           ", distance=" + std::to_string(t.distance) + ", fell=" + (t.fell ? "True" : "False") +
           ", failure='" + to_string(t.failure) + "')";
  });

  m.def(
      "cost_of_transport", &cost_of_transport, py::arg("metrics"), py::arg("model"),
      "The mechanical cost of transport: positive actuator work / (m_total g distance) (trial_metrics.hpp).");
  m.def("trial_metrics", &trial_metrics, py::arg("trial"), py::arg("terrain"),
        "Metrics of a trial walked on `terrain` (see TrialMetrics and docs/analysis.md).");

  m.def(
      "trial_table",
      [](const TrialResult& trial, const ModelParams& model, const Terrain& terrain) {
        const TrialTable t = trial_table(trial, model, terrain);
        py::dict d;
        d["t_start"] = to_numpy(t.t_start);
        d["duration"] = to_numpy(t.duration);
        d["x"] = to_numpy(t.x);
        d["foothold_h"] = to_numpy(t.foothold_h);
        d["step_length"] = to_numpy(t.step_length);
        d["alpha_des"] = to_numpy(t.alpha_des);
        d["impulse"] = to_numpy(t.impulse);
        d["alpha_at_strike"] = to_numpy(t.alpha_at_strike);
        d["x1"] = to_numpy(t.x1);
        d["x2"] = to_numpy(t.x2);
        d["dtheta1"] = to_numpy(t.dtheta1);
        d["dtheta2"] = to_numpy(t.dtheta2);
        d["energy_pre_strike"] = to_numpy(t.energy_pre_strike);
        d["toe_off_work"] = to_numpy(t.toe_off_work);
        d["collision_loss"] = to_numpy(t.collision_loss);
        d["launch_kinetic"] = to_numpy(t.launch_kinetic);
        d["launch_potential"] = to_numpy(t.launch_potential);
        d["hip_work"] = to_numpy(t.hip_work);
        d["hip_positive_work"] = to_numpy(t.hip_positive_work);
        d["energy_end"] = to_numpy(t.energy_end);
        d["rise"] = to_numpy(t.rise);
        d["ledger_residual"] = to_numpy(t.ledger_residual);
        d["ok"] = to_numpy_bool(t.ok);
        d["failure"] = to_numpy(t.failure);
        return d;
      },
      py::arg("trial"), py::arg("model"), py::arg("terrain"),
      "The trial step by step, one row per step taken (the failed last one included), as a dict of "
      "numpy arrays: t_start, duration [s]; x (stance toe at the start), foothold_h, step_length [m]; "
      "alpha_des [rad], impulse [kg m/s]; alpha_at_strike (theta2 - pi before the heel strike) [rad]; "
      "x1, x2, dtheta1, dtheta2: mesh coordinates of the post-collision state the step started "
      "from; the energy ledger [J] (energy_pre_strike, toe_off_work, collision_loss, "
      "launch_kinetic, launch_potential, hip_work, hip_positive_work, energy_end, ledger_residual; see "
      "energy_ledger.hpp) and rise [m]; ok (bool); failure (index into STEP_FAILURES). "
      "step_length, alpha_at_strike and rise are NaN in a failed row.");
}

}  // namespace cgopt::python
