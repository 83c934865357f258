// Walkers behind the walker interface (cgopt/model/walker.hpp): the rimless wheel and its
// closed-form step (on slopes, and on a deterministic terrain), the compass gait on a terrain and on
// stochastic terrain (cgopt/simulation/compass_gait_walker.hpp), the chain of any walker on its mesh
// (walker_chain.hpp), its Monte Carlo walks (walker_walks.hpp) and its trials (walker_trial.hpp). The chain
// goes on through merge_terrain_samples, policy_chain and analyse_chain (expose_stochastic.cpp), as the
// compass gait's does.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/control/walker_trial.hpp"
#include "cgopt/control/walker_walks.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/model/rimless_wheel.hpp"
#include "cgopt/model/rimless_wheel_on_terrain.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "described_class.hpp"
#include "expose.hpp"
#include "numpy_arrays.hpp"
#include "progress_hook.hpp"

namespace py = pybind11;

namespace cgopt::python {

namespace {
/// A walker's state from Python's list: state_dims numbers (`who` names the caller in the error).
WalkerPoint walker_point(const Walker& w, const std::vector<double>& x, const char* who) {
  if (static_cast<int>(x.size()) != w.state_dims())
    throw py::value_error(std::string(who) + ": the state has " + std::to_string(x.size()) +
                          " entries, the " + w.name() + "'s " + std::to_string(w.state_dims()));
  WalkerPoint p{};
  for (std::size_t i = 0; i < x.size(); ++i) p[i] = x[i];
  return p;
}

/// A fixed action or a policy on a mesh, from Python's arguments.
WalkerWalkPolicy walker_policy(int action, const py::object& mesh, std::vector<std::int32_t> policy,
                               bool needs_mesh, const char* who) {
  WalkerWalkPolicy p;
  p.fixed_action = action;
  if (!mesh.is_none()) p.mesh = mesh.cast<MeshSpec>();
  p.policy = std::move(policy);
  if ((!p.policy.empty() || needs_mesh) && mesh.is_none())
    throw py::value_error(std::string(who) + ": a policy or mesh_exit_is_fall needs the mesh");
  return p;
}
}  // namespace

void expose_walker(py::module_& m) {
  py::class_<WalkerStep>(m, "WalkerStep",
                         "One walker step: ok, failure code, next state, distance [m], and where the "
                         "objective charges work its positive work [J] and the reward [m].")
      .def_readonly("ok", &WalkerStep::ok)
      .def_readonly("failure", &WalkerStep::failure)
      .def_readonly("next", &WalkerStep::next)
      .def_readonly("distance", &WalkerStep::distance)
      .def_readonly("duration", &WalkerStep::duration)
      .def_readonly("work", &WalkerStep::work,
                    "positive actuator work [J] (0 unless the objective charges it)")
      .def_readonly("work_cost", &WalkerStep::work_cost, "the objective's charge for it [m]")
      .def_property_readonly("reward", &WalkerStep::reward, "the row's reward: distance - work_cost [m]");
  py::class_<Walker>(m, "Walker", "The walker interface: a post-collision state, actions, one step.")
      .def_property_readonly("name", &Walker::name)
      .def_property_readonly("state_dims", &Walker::state_dims)
      .def_property_readonly("state_names", &Walker::state_names)
      .def_property_readonly("num_actions", &Walker::num_actions)
      .def(
          "step",
          [](const Walker& w, std::vector<double> x, int action, double terrain_value) {
            const WalkerPoint p = walker_point(w, x, "step");
            if (action < 0 || action >= w.num_actions()) throw py::value_error("step: action out of range");
            return w.step(p, action, terrain_value);
          },
          py::arg("x"), py::arg("action"), py::arg("terrain_value"),
          "One step from post-collision state x (state_dims numbers) with `action` on a step whose terrain "
          "sample is terrain_value (a slope: negative downhill).")
      .def(
          "step_all",
          [](const Walker& w, std::vector<double> x, double terrain_value) {
            const WalkerPoint p = walker_point(w, x, "step_all");
            std::vector<WalkerStep> out(static_cast<std::size_t>(w.num_actions()));
            NodeStepFaults faults;
            {
              py::gil_scoped_release release;
              const std::unique_ptr<WalkerWorkspace> workspace = w.make_workspace();
              w.step_all(p, terrain_value, workspace.get(), out.data(), faults);
            }
            return out;
          },
          py::arg("x"), py::arg("terrain_value"),
          "Every action's step from x on one terrain sample, as the transition builders take them (the "
          "compass gait shares the swing before the gate): a list of WalkerStep, one per action.")
      .def(
          "strike_produces",
          [](const Walker& w, std::vector<double> x, double terrain_value) {
            return w.strike_produces(walker_point(w, x, "strike_produces"), terrain_value);
          },
          py::arg("x"), py::arg("terrain_value") = 0.0,
          "Whether some step can end in state x: False for a point of the mesh box that is no post-collision "
          "state (the compass gait: airborne at any push), which cgopt.unreachable_nodes marks.")
      .def("failure_name", &Walker::failure_name, py::arg("code"))
      .def("identity", &Walker::identity);

  py::class_<RimlessWheelParams> params(
      m, "RimlessWheelParams",
      described_doc<RimlessWheelParams>("The rimless wheel: spokes, spoke length, gravity, push actions.")
          .c_str());
  def_described(params).def_property_readonly("half_angle", &RimlessWheelParams::half_angle);
  py::class_<RimlessStepDetail>(m, "RimlessStepDetail", "The quantities of one rimless-wheel step.")
      .def_readonly("theta_start", &RimlessStepDetail::theta_start)
      .def_readonly("theta_end", &RimlessStepDetail::theta_end)
      .def_readonly("omega_pushed", &RimlessStepDetail::omega_pushed)
      .def_readonly("vault_omega_squared", &RimlessStepDetail::vault_omega_squared)
      .def_readonly("vaults", &RimlessStepDetail::vaults)
      .def_readonly("omega_before_strike", &RimlessStepDetail::omega_before_strike)
      .def_readonly("omega_next", &RimlessStepDetail::omega_next)
      .def_readonly("duration", &RimlessStepDetail::duration);
  py::class_<RimlessWheel, Walker>(
      m, "RimlessWheel", "The rimless wheel's closed-form step-to-step map (docs/rimless_wheel.md).")
      .def(py::init<const RimlessWheelParams&>(), py::arg("params") = RimlessWheelParams{})
      .def_property_readonly("params", &RimlessWheel::params)
      .def("push_energy", &RimlessWheel::push_energy, py::arg("action"))
      .def("step_detail", &RimlessWheel::step_detail, py::arg("omega"), py::arg("push_energy"),
           py::arg("gamma"),
           "The step from omega with push energy e [J/kg] on slope gamma [rad] (> 0 downhill).")
      .def("vault_omega_squared", &RimlessWheel::vault_omega_squared, py::arg("gamma"))
      .def("fixed_point", &RimlessWheel::fixed_point, py::arg("gamma"), py::arg("push_energy") = 0.0)
      .def(
          "next_omega",
          [](const RimlessWheel& w, py::array_t<double, py::array::forcecast> omega, double terrain_value,
             int action) {
            auto v = omega.unchecked<1>();
            py::array_t<double> out(v.shape(0));
            auto o = out.mutable_unchecked<1>();
            for (py::ssize_t i = 0; i < v.shape(0); ++i) {
              const WalkerStep s = w.step(WalkerPoint{v(i)}, action, terrain_value);
              o(i) = s.ok ? s.next[0] : std::nan("");
            }
            return out;
          },
          py::arg("omega"), py::arg("terrain_value"), py::arg("action") = 0,
          "The next omega of each omega (NaN where the step fails), on one terrain sample (negative "
          "downhill).");

  py::class_<RimlessWheelOnTerrain, Walker>(
      m, "RimlessWheelOnTerrain",
      "The rimless wheel on a deterministic terrain, each step on the terrain's local slope at the foothold; "
      "state (contact x, omega) on MeshSpec.periodic_and_line (docs/rimless_wheel.md).")
      .def(py::init<const RimlessWheelParams&, const Terrain&>(), py::arg("params"), py::arg("terrain"))
      .def_property_readonly("wheel", &RimlessWheelOnTerrain::wheel)
      .def_property_readonly("terrain", &RimlessWheelOnTerrain::terrain)
      .def("slope_at", &RimlessWheelOnTerrain::slope_at, py::arg("x"),
           "The slope gamma [rad] (> 0 downhill) the step from contact x rolls on.");
  m.attr("FOOTHOLD_IN_GAP") = kFootholdInGap;

  py::class_<CompassGaitWalker, Walker>(
      m, "CompassGaitWalker",
      "The compass gait behind the walker interface: state (x1, x2, dtheta1, dtheta2) in mesh coordinates, "
      "the actions of an ActionSet, a step of StepSimulator (compass_gait_walker.hpp).")
      .def_property_readonly("model", &CompassGaitWalker::model)
      .def_property_readonly("control", &CompassGaitWalker::control)
      .def_property_readonly("simulator", &CompassGaitWalker::simulator)
      .def_property_readonly("actions", &CompassGaitWalker::actions);
  py::class_<CompassGaitOnTerrain, CompassGaitWalker>(
      m, "CompassGaitOnTerrain",
      "The compass gait on a deterministic terrain (X1m: the stance toe's x; the terrain sample unused): "
      "build_deterministic_walker_transitions gives build_transitions' rows.")
      .def(py::init([](const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                       const ActionSet& actions, const SimulatorParams& simulator) {
             return CompassGaitOnTerrain(model, control, terrain, simulator, actions);
           }),
           py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("actions"),
           py::arg("simulator") = SimulatorParams{})
      .def_property_readonly("terrain", &CompassGaitOnTerrain::terrain);
  py::class_<CompassGaitOnStochasticTerrain, CompassGaitWalker>(
      m, "CompassGaitOnStochasticTerrain",
      "The compass gait on ground drawn afresh at every step (X1m: the history coordinate; the terrain "
      "sample: the drawn value): build_walker_transitions on stochastic_mesh gives "
      "build_stochastic_transitions' rows.")
      .def(py::init([](const ModelParams& model, const ControlParams& control,
                       const StochasticTerrainParams& terrain, const ActionSet& actions,
                       const SimulatorParams& simulator) {
             return CompassGaitOnStochasticTerrain(model, control, terrain, simulator, actions);
           }),
           py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("actions"),
           py::arg("simulator") = SimulatorParams{})
      .def_property_readonly("terrain", &CompassGaitOnStochasticTerrain::terrain);

  m.def("walker_transitions_identity",
        py::overload_cast<const Walker&, const std::vector<TerrainSample>&, const MeshSpec&>(
            &walker_transitions_identity),
        py::arg("walker"), py::arg("samples"), py::arg("mesh"));
  m.def(
      "build_walker_transitions",
      [](const Walker& walker, const std::vector<TerrainSample>& samples, const MeshSpec& mesh, int threads,
         py::object progress, py::object checkpoint, double checkpoint_interval, double progress_interval,
         py::object report) {
        const BuildOptions opts = build_options(threads, checkpoint, checkpoint_interval, progress_interval);
        return run_transition_build(opts, progress, report, [&](const BuildOptions& o) {
          return build_walker_transitions(walker, samples, mesh, o);
        });
      },
      py::arg("walker"), py::arg("samples"), py::arg("mesh"), py::arg("threads") = 0,
      py::arg("progress") = py::none(), py::arg("checkpoint") = py::none(),
      py::arg("checkpoint_interval") = 30.0, py::arg("progress_interval") = 0.5,
      py::arg("report") = py::none(),
      "K terrain samples per (node, action) of a walker on its mesh (MeshSpec.line for the rimless wheel): a "
      "StochasticTransitions for merge_terrain_samples.");
  m.def(
      "build_deterministic_walker_transitions",
      [](const Walker& walker, const MeshSpec& mesh, int threads, py::object progress, py::object report) {
        const BuildOptions opts = build_options(threads, py::none(), 30.0, 0.5);
        return run_transition_build(opts, progress, report, [&](const BuildOptions& o) {
          return build_deterministic_walker_transitions(walker, mesh, o);
        });
      },
      py::arg("walker"), py::arg("mesh"), py::arg("threads") = 0, py::arg("progress") = py::none(),
      py::arg("report") = py::none(),
      "The transitions of a walker on its own deterministic terrain (RimlessWheelOnTerrain), one column per "
      "action: the MDP for value_iteration.");
  m.def(
      "run_walker_walks",
      [](const Walker& walker, const StochasticTerrainParams& terrain, std::vector<double> start, int action,
         py::object mesh, std::vector<std::int32_t> policy, const StochasticWalkParams& params,
         py::object refined) {
        const WalkerPoint x = walker_point(walker, start, "run_walker_walks");
        WalkerWalkPolicy p =
            walker_policy(action, mesh, std::move(policy), params.mesh_exit_is_fall, "run_walker_walks");
        if (!refined.is_none())
          p.refined = std::make_shared<const VariableMesh>(refined.cast<VariableMesh>());
        std::vector<WalkOutcome> out;
        {
          py::gil_scoped_release release;
          out = run_walker_walks(walker, terrain, x, p, params);
        }
        return walks_dict(out);
      },
      py::arg("walker"), py::arg("terrain"), py::arg("start"), py::arg("action") = 0,
      py::arg("mesh") = py::none(), py::arg("policy") = std::vector<std::int32_t>{},
      py::arg("params") = StochasticWalkParams{}, py::arg("refined") = py::none(),
      "Monte Carlo walks of the walker's own map on freshly drawn terrain: a dict of arrays (steps_to_fall, "
      "distance, time, end, positive_work: the steps' WalkerStep.work) as run_stochastic_walks returns, for "
      "summarise_walks. `refined`: the VariableMesh the policy is of (its spec `mesh`).");
  m.def(
      "run_walker_trial",
      [](const Walker& walker, std::vector<double> start, int action, py::object mesh,
         std::vector<std::int32_t> policy, const TrialParams& params, double terrain_value,
         bool mesh_exit_is_fall) {
        const WalkerPoint x = walker_point(walker, start, "run_walker_trial");
        const WalkerWalkPolicy p =
            walker_policy(action, mesh, std::move(policy), mesh_exit_is_fall, "run_walker_trial");
        WalkerTrialResult r;
        {
          py::gil_scoped_release release;
          r = run_walker_trial(walker, x, p, params, terrain_value, mesh_exit_is_fall);
        }
        const auto n = static_cast<py::ssize_t>(r.steps.size());
        const int dims = walker.state_dims();
        py::array_t<double> states({n, static_cast<py::ssize_t>(dims)});
        py::array_t<double> next({n, static_cast<py::ssize_t>(dims)});
        std::vector<double> t_start, distance, duration;
        std::vector<std::int32_t> actions, failure;
        std::vector<bool> ok;
        auto S = states.mutable_unchecked<2>();
        auto N = next.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < n; ++i) {
          const WalkerTrialStep& s = r.steps[static_cast<std::size_t>(i)];
          for (int d = 0; d < dims; ++d) {
            S(i, d) = s.start[d];
            N(i, d) = s.step.ok ? s.step.next[d] : std::nan("");
          }
          t_start.push_back(s.t_start);
          actions.push_back(s.action);
          ok.push_back(s.step.ok);
          failure.push_back(s.step.failure);
          distance.push_back(s.step.distance);
          duration.push_back(s.step.duration);
        }
        py::dict out;
        out["t_start"] = to_numpy(t_start);
        out["start"] = states;
        out["next"] = next;
        out["action"] = to_numpy(actions);
        out["ok"] = to_numpy_bool(ok);
        out["failure"] = to_numpy(failure);
        out["distance"] = to_numpy(distance);
        out["duration"] = to_numpy(duration);
        out["fell"] = r.fell;
        out["failure_name"] = r.fell ? walker_trial_failure_name(walker, r.failure) : std::string("none");
        out["time"] = r.time;
        out["total_distance"] = r.distance;
        out["successful_steps"] = r.successful_steps();
        return out;
      },
      py::arg("walker"), py::arg("start"), py::arg("action") = 0, py::arg("mesh") = py::none(),
      py::arg("policy") = std::vector<std::int32_t>{}, py::arg("params") = TrialParams{},
      py::arg("terrain_value") = 0.0, py::arg("mesh_exit_is_fall") = false,
      "A trial of the walker's own map from `start`, the fixed `action` or `policy` at the nearest node of "
      "`mesh` (walker_trial.hpp): a dict of per-step arrays (t_start, start, next, action, ok, failure, "
      "distance, duration) and the trial's fell, failure_name, time, total_distance, successful_steps.");
}

}  // namespace cgopt::python
