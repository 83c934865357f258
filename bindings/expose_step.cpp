#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/simulation/step_simulator.hpp"

#include "described_class.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {
py::dict trajectory_to_dict(const Trajectory& tr) {
  const auto n = static_cast<py::ssize_t>(tr.t.size());
  py::array_t<double> t(n), tau(n), y({n, py::ssize_t{4}});
  auto tv = t.mutable_unchecked<1>();
  auto yv = y.mutable_unchecked<2>();
  auto uv = tau.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    tv(i) = tr.t[i];
    uv(i) = tr.torque[i];
    for (int j = 0; j < 4; ++j) yv(i, j) = tr.y[i][j];
  }
  py::dict d;
  d["t"] = t;
  d["y"] = y;
  d["torque"] = tau;
  return d;
}

void write_state(py::detail::unchecked_mutable_reference<double, 2>& out, py::ssize_t i,
                 const WalkerState& s) {
  out(i, 0) = s.x;
  out(i, 1) = s.theta1;
  out(i, 2) = s.theta2;
  out(i, 3) = s.dtheta1;
  out(i, 4) = s.dtheta2;
}
}  // namespace

py::dict trajectory_dict(const Trajectory& tr) { return trajectory_to_dict(tr); }

void expose_step(py::module_& m) {
  py::class_<IntegratorParams> integrator(
      m, "IntegratorParams", described_doc<IntegratorParams>("Integrator choice and tolerances.").c_str());
  def_described(integrator);
  integrator.def_readwrite(
      "bound_grazes", &IntegratorParams::bound_grazes,
      "Skip the graze samples a speed bound keeps clear of the ground (odeint; no result "
      "changes, only the work). Not part of the transitions' identity.");

  py::class_<SimulatorParams>(m, "SimulatorParams")
      .def(py::init([](const IntegratorParams& integrator, double max_step_time) {
             SimulatorParams p{integrator, max_step_time};
             p.validate();
             return p;
           }),
           py::arg("integrator") = SimulatorParams{}.integrator,
           py::arg("max_step_time") = SimulatorParams{}.max_step_time)
      .def_readwrite("integrator", &SimulatorParams::integrator)
      .def_readwrite("max_step_time", &SimulatorParams::max_step_time);

  py::class_<StepOutcome>(m, "StepOutcome", "Result of one step (see step_simulator.hpp).")
      .def_readonly("ok", &StepOutcome::ok)
      .def_property_readonly("failure", [](const StepOutcome& o) { return to_string(o.failure); })
      .def_readonly("start", &StepOutcome::start)
      .def_readonly("launch", &StepOutcome::launch)
      .def_readonly("end", &StepOutcome::end)
      .def_readonly("next", &StepOutcome::next)
      .def_readonly("gate_time", &StepOutcome::gate_time)
      .def_readonly("extension_time", &StepOutcome::extension_time,
                    "time the swing toe extended [s], -1 if never")
      .def_readonly("legs_crossed_after_gate", &StepOutcome::legs_crossed_after_gate)
      .def_readonly("hip_work", &StepOutcome::hip_work,
                    "work of the hip torque [J] (StepSimulator.measure_hip_work)")
      .def_readonly("hip_positive_work", &StepOutcome::hip_positive_work,
                    "its positive part, the work the actuator puts in [J] (the same)")
      .def_readonly("duration", &StepOutcome::duration)
      .def_readonly("distance", &StepOutcome::distance)
      .def_readonly("message", &StepOutcome::message)
      .def("__repr__", [](const StepOutcome& o) {
        return std::string("StepOutcome(ok=") + (o.ok ? "True" : "False") + ", failure='" +
               to_string(o.failure) + "', duration=" + std::to_string(o.duration) +
               ", distance=" + std::to_string(o.distance) + ")";
      });

  m.attr("STEP_FAILURES") = [] {
    py::list names;
    for (int i = 0; i < kNumStepFailures; ++i) names.append(to_string(static_cast<StepFailure>(i)));
    return names;
  }();

  py::class_<StepSimulator>(m, "StepSimulator",
                            "Simulates single steps of the walker on a terrain (not thread-safe: one "
                            "per thread).")
      .def(py::init<const ModelParams&, const ControlParams&, const Terrain&, const SimulatorParams&>(),
           py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("params") = SimulatorParams{})
      .def(
          "step",
          [](StepSimulator& sim, const WalkerState& s, double alpha_des, double impulse, bool trajectory,
             double dt) -> py::tuple {
            Action a{alpha_des, impulse};
            a.validate();
            if (!trajectory) return py::make_tuple(sim.step(s, a), py::none());
            Trajectory tr;
            tr.dt = dt;
            StepOutcome o = sim.step(s, a, &tr);
            return py::make_tuple(o, trajectory_to_dict(tr));
          },
          py::arg("state"), py::arg("alpha_des"), py::arg("impulse"), py::arg("trajectory") = false,
          py::arg("dt") = 0.005,
          "One step; returns (StepOutcome, trajectory dict or None). The trajectory has t [s], "
          "y (theta1, theta2, dtheta1, dtheta2) and torque [N m].")
      .def(
          "step_batch",
          [](StepSimulator& sim, py::array_t<double, py::array::c_style | py::array::forcecast> states,
             py::array_t<double, py::array::c_style | py::array::forcecast> alpha_des,
             py::array_t<double, py::array::c_style | py::array::forcecast> impulse) {
            if (states.ndim() != 2 || states.shape(1) != 5)
              throw std::invalid_argument(
                  "states must have shape (n, 5): x, theta1, theta2, dtheta1, dtheta2");
            const py::ssize_t n = states.shape(0);
            if (alpha_des.ndim() != 1 || alpha_des.shape(0) != n || impulse.ndim() != 1 ||
                impulse.shape(0) != n)
              throw std::invalid_argument("alpha_des and impulse must have shape (n,) with n = len(states)");
            auto sv = states.unchecked<2>();
            auto av = alpha_des.unchecked<1>();
            auto pv = impulse.unchecked<1>();
            for (py::ssize_t i = 0; i < n; ++i) {  // every input checked before any step runs
              try {
                Action{av(i), pv(i)}.validate();
                sim.check_start_state(WalkerState{sv(i, 0), sv(i, 1), sv(i, 2), sv(i, 3), sv(i, 4)});
              } catch (const std::invalid_argument& e) {
                throw py::value_error("step_batch row " + std::to_string(i) + ": " + e.what());
              }
            }
            py::array_t<bool> ok(n);
            py::array_t<int> failure(n);
            py::array_t<double> next({n, py::ssize_t{5}}), end({n, py::ssize_t{5}}), duration(n), distance(n);
            auto okv = ok.mutable_unchecked<1>();
            auto fv = failure.mutable_unchecked<1>();
            auto nv = next.mutable_unchecked<2>();
            auto ev = end.mutable_unchecked<2>();
            auto dv = duration.mutable_unchecked<1>();
            auto xv = distance.mutable_unchecked<1>();
            {
              py::gil_scoped_release release;
              for (py::ssize_t i = 0; i < n; ++i) {
                const WalkerState s{sv(i, 0), sv(i, 1), sv(i, 2), sv(i, 3), sv(i, 4)};
                const StepOutcome o = sim.step(s, Action{av(i), pv(i)});
                okv(i) = o.ok;
                fv(i) = static_cast<int>(o.failure);
                write_state(nv, i, o.next);
                write_state(ev, i, o.end);
                dv(i) = o.duration;
                xv(i) = o.distance;
              }
            }
            py::dict d;
            d["ok"] = ok;
            d["failure"] = failure;
            d["next"] = next;
            d["end"] = end;
            d["duration"] = duration;
            d["distance"] = distance;
            return d;
          },
          py::arg("states"), py::arg("alpha_des"), py::arg("impulse"),
          "Batched steps. states: (n, 5) array; alpha_des, impulse: (n,). Returns a dict of arrays: "
          "ok, failure (index into STEP_FAILURES), next (n, 5), end (n, 5), duration, distance.")
      .def_property("measure_hip_work", &StepSimulator::measure_hip_work,
                    &StepSimulator::set_measure_hip_work,
                    "whether steps add up the hip torque's work (StepOutcome.hip_work)")
      .def_property_readonly("model", &StepSimulator::model)
      .def_property_readonly("control", &StepSimulator::control)
      .def_property_readonly("terrain", &StepSimulator::terrain)
      .def_property_readonly("params", &StepSimulator::params);
}

}  // namespace cgopt::python
