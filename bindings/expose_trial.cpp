#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/trial.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {

py::dict trajectory_dict(const Trajectory& tr);

void expose_trial(py::module_& m) {
  py::class_<TrialParams>(m, "TrialParams")
      .def(py::init([](double duration, long max_steps, bool record_trajectory, double trajectory_dt) {
             TrialParams p{duration, max_steps, record_trajectory, trajectory_dt};
             p.validate();
             return p;
           }),
           py::arg("duration") = 60.0, py::arg("max_steps") = 1000000,
           py::arg("record_trajectory") = false, py::arg("trajectory_dt") = 0.01)
      .def_readwrite("duration", &TrialParams::duration)
      .def_readwrite("max_steps", &TrialParams::max_steps)
      .def_readwrite("record_trajectory", &TrialParams::record_trajectory)
      .def_readwrite("trajectory_dt", &TrialParams::trajectory_dt);

  py::class_<TrialStep>(m, "TrialStep")
      .def_readonly("t_start", &TrialStep::t_start)
      .def_readonly("action", &TrialStep::action)
      .def_readonly("outcome", &TrialStep::outcome);

  py::class_<TrialResult>(m, "TrialResult")
      .def_readonly("steps", &TrialResult::steps)
      .def_readonly("fell", &TrialResult::fell)
      .def_property_readonly("failure", [](const TrialResult& r) { return to_string(r.failure); })
      .def_readonly("time", &TrialResult::time)
      .def_readonly("distance", &TrialResult::distance)
      .def_property_readonly("successful_steps", &TrialResult::successful_steps)
      .def_property_readonly("trajectory", [](const TrialResult& r) {
        py::dict d = trajectory_dict(r.trajectory);
        d["stance_x"] = py::array_t<double>(static_cast<py::ssize_t>(r.trajectory_stance_x.size()),
                                            r.trajectory_stance_x.data());
        return d;
      });

  m.def("run_trial",
        [](StepSimulator& sim, const WalkerState& initial, py::object controller,
           const TrialParams& params) {
          Controller c;
          if (py::isinstance<Action>(controller)) {
            c = fixed_action(controller.cast<Action>());
            py::gil_scoped_release release;
            return run_trial(sim, initial, c, params);
          }
          auto f = controller.cast<std::function<Action(const WalkerState&)>>();
          return run_trial(sim, initial, f, params);
        },
        py::arg("simulator"), py::arg("initial"), py::arg("controller"),
        py::arg("params") = TrialParams{},
        "Walk from `initial` until params.duration or a fall. `controller` is an Action (fixed) or "
        "a callable WalkerState -> Action.");
}

}  // namespace cgopt::python
