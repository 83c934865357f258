#include <memory>
#include <string>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/control/controllers.hpp"
#include "cgopt/control/trial.hpp"

#include "described_class.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {

py::dict trajectory_dict(const Trajectory& tr);

void expose_trial(py::module_& m) {
  py::class_<TrialParams> trial(m, "TrialParams",
                                described_doc<TrialParams>("How long a trial walks.").c_str());
  def_described(trial);

  py::class_<StepEnergy>(m, "StepEnergy",
                         "A step's energy ledger [J] (energy_ledger.hpp): end = pre_strike + "
                         "toe_off_work - collision_loss + hip_work to the integrator's tolerance.")
      .def_readonly("pre_strike", &StepEnergy::pre_strike)
      .def_readonly("toe_off_work", &StepEnergy::toe_off_work)
      .def_readonly("collision_loss", &StepEnergy::collision_loss)
      .def_readonly("launch_kinetic", &StepEnergy::launch_kinetic)
      .def_readonly("launch_potential", &StepEnergy::launch_potential)
      .def_readonly("hip_work", &StepEnergy::hip_work)
      .def_readonly("hip_positive_work", &StepEnergy::hip_positive_work,
                    "the hip torque's positive work, what the actuator puts in [J]")
      .def_readonly("end", &StepEnergy::end)
      .def_readonly("rise", &StepEnergy::rise, "next stance toe's height minus this one's [m]")
      .def("residual", &StepEnergy::residual);
  m.def("step_energy", &step_energy, py::arg("model"), py::arg("terrain"), py::arg("outcome"),
        py::arg("impulse"),
        "The energy ledger of a step taken with hip-work measurement on "
        "(StepSimulator.measure_hip_work).");

  py::class_<TrialStep>(m, "TrialStep")
      .def_readonly("t_start", &TrialStep::t_start)
      .def_readonly("action", &TrialStep::action)
      .def_readonly("outcome", &TrialStep::outcome)
      .def_readonly("energy", &TrialStep::energy);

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

  // A C++ controller, opaque to Python: trials with it run without the GIL.
  struct NativeController {
    Controller f;
    std::string name;
  };
  py::class_<NativeController>(m, "Controller", "A high-level controller implemented in C++.")
      .def(
          "__call__", [](const NativeController& c, const WalkerState& s) { return c.f(s); },
          py::arg("state"))
      .def_readonly("name", &NativeController::name)
      .def("__repr__", [](const NativeController& c) { return "Controller(" + c.name + ")"; });

  py::class_<PolicyTable, std::shared_ptr<PolicyTable>>(
      m, "PolicyTable", "A solved policy: mesh, actions, action index and value per node.")
      .def(py::init([](const MeshSpec& mesh, const ActionSet& actions, std::vector<std::int32_t> policy,
                       std::vector<double> value, double gamma, py::object refined) {
             auto t = std::make_shared<PolicyTable>(
                 PolicyTable{mesh, actions, std::move(policy), std::move(value), gamma, nullptr});
             if (!refined.is_none())
               t->refined = std::make_shared<const VariableMesh>(refined.cast<VariableMesh>());
             t->validate();
             return t;
           }),
           py::arg("mesh"), py::arg("actions"), py::arg("policy"), py::arg("value"),
           py::arg("gamma") = PolicyTable{}.gamma, py::arg("refined") = py::none(),
           "`refined`: the VariableMesh (of spec `mesh`) the policy and value are of, e.g. refine_mdp's.")
      .def_property_readonly("num_nodes", &PolicyTable::num_nodes)
      .def_readonly("mesh", &PolicyTable::mesh)
      .def_readonly("actions", &PolicyTable::actions)
      .def_readonly("gamma", &PolicyTable::gamma);

  m.def(
      "fixed_action_controller",
      [](const Action& a) {
        return NativeController{fixed_action(a), "fixed"};
      },
      py::arg("action"));
  m.def(
      "policy_controller",
      [](const ModelParams& model, const Terrain& terrain, std::shared_ptr<PolicyTable> table,
         const std::string& kind, const Action& fallback) {
        const ControllerKind k = controller_kind_from_string(kind);
        return NativeController{policy_controller(model, terrain, table, k, fallback), to_string(k)};
      },
      py::arg("model"), py::arg("terrain"), py::arg("table"), py::arg("kind") = "policy_barycentric",
      py::arg("fallback") = Action{},
      "The solved policy executed by interpolation; kind: policy_barycentric, policy_barycentric_raw "
      "or policy_nearest (docs/controllers.md).");
  m.def(
      "policy_actions",
      [](const PolicyTable& table, py::array_t<double, py::array::c_style | py::array::forcecast> points,
         const std::string& kind, const Action& fallback) {
        if (points.ndim() != 2 || points.shape(1) < kMeshDims)
          throw py::value_error("points must have shape (n, >= 4): X1m, X2m, X3m, X4m first");
        const ControllerKind pi = controller_kind_from_string(kind);
        require_policy_interpolation(pi);
        const Mesh mesh(table.mesh);
        const py::ssize_t n = points.shape(0);
        py::array_t<double> out({n, py::ssize_t{2}});
        auto pv = points.unchecked<2>();
        auto ov = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < n; ++i) {
          const std::array<double, kMeshDims> x{pv(i, 0), pv(i, 1), pv(i, 2), pv(i, 3)};
          const Action a = table.refined ? policy_action(*table.refined, table, pi, fallback, x)
                                         : policy_action(mesh, table, pi, fallback, x);
          ov(i, 0) = a.alpha_des;
          ov(i, 1) = a.impulse;
        }
        return out;
      },
      py::arg("table"), py::arg("points"), py::arg("kind") = "policy_barycentric",
      py::arg("fallback") = Action{},
      "The policy's (alpha_des, impulse) at each row's mesh coordinates (its first four columns, e.g. "
      "observations of cgopt.gym): (n, 2), what policy_controller takes at states with those "
      "coordinates.");
  m.def(
      "value_lookahead_controller",
      [](const StepSimulator& sim, std::shared_ptr<PolicyTable> table) {
        return NativeController{value_lookahead_controller(sim, table), "value_lookahead"};
      },
      py::arg("simulator"), py::arg("table"));
  m.def("paper_one_step_sequence", &paper_one_step_sequence, py::arg("nominal_deg") = 28.0,
        py::arg("spread_deg") = 15.0, py::arg("step_deg") = 1.0);
  m.def(
      "one_step_planner",
      [](const StepSimulator& sim, std::vector<double> alphas, double impulse) {
        return NativeController{one_step_planner(sim, std::move(alphas), impulse), "one_step"};
      },
      py::arg("simulator"), py::arg("alpha_sequence"), py::arg("impulse") = 2.0);
  m.def(
      "n_step_planner",
      [](const StepSimulator& sim, const ActionSet& actions, int horizon) {
        return NativeController{n_step_planner(sim, actions, horizon), "n_step_" + std::to_string(horizon)};
      },
      py::arg("simulator"), py::arg("actions"), py::arg("horizon"));

  m.def(
      "run_trial",
      [](StepSimulator& sim, const WalkerState& initial, py::object controller, const TrialParams& params) {
        if (py::isinstance<Action>(controller) || py::isinstance<NativeController>(controller)) {
          const Controller c = py::isinstance<Action>(controller)
                                   ? fixed_action(controller.cast<Action>())
                                   : controller.cast<const NativeController&>().f;
          py::gil_scoped_release release;
          return run_trial(sim, initial, c, params);
        }
        auto f = controller.cast<std::function<Action(const WalkerState&)>>();
        return run_trial(sim, initial, f, params);
      },
      py::arg("simulator"), py::arg("initial"), py::arg("controller"), py::arg("params") = TrialParams{},
      "Walk from `initial` until params.duration or a fall. `controller` is an Action (fixed) or "
      "Controller (from policy_controller, one_step_planner, ...) or a Python callable WalkerState -> "
      "Action.");
}

}  // namespace cgopt::python
