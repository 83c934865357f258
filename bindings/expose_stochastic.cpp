// Stochastic terrain: its parameters, samples and step grounds, the 3-D-mesh transitions, and
// Monte Carlo walks, the merged MDP, its policies and the first-passage analysis (the helpers on
// top are python/cgopt/metastability.py).
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/control/stochastic_walks.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/policy_ledger.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/parallel/petsc_export.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

#include "described_class.hpp"
#include "expose.hpp"
#include "numpy_arrays.hpp"
#include "progress_hook.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {
/// nodes x actions as a 2-D array.
py::array_t<double> per_node_action(const std::vector<double>& v, const StochasticMdp& mdp) {
  return to_numpy(v).reshape(
      {static_cast<py::ssize_t>(mdp.num_nodes), static_cast<py::ssize_t>(mdp.num_actions)});
}

/// The walks of run_stochastic_walks' dict, back as outcomes.
std::vector<WalkOutcome> walks_from_dict(const py::dict& d) {
  const auto steps = d["steps_to_fall"].cast<py::array_t<std::int64_t, py::array::forcecast>>();
  const auto distance = d["distance"].cast<py::array_t<double, py::array::forcecast>>();
  const auto time = d["time"].cast<py::array_t<double, py::array::forcecast>>();
  const auto end = d["end"].cast<py::array_t<std::uint8_t, py::array::forcecast>>();
  const py::ssize_t n = steps.size();
  if (distance.size() != n || time.size() != n || end.size() != n)
    throw py::value_error(
        "summarise_walks: the arrays steps_to_fall, distance, time and end differ in length");
  // positive_work is optional: walks recorded without it count no work.
  const auto work =
      d.contains("positive_work")
          ? d["positive_work"].cast<py::array_t<double, py::array::forcecast>>()
          : py::array_t<double>(n, std::vector<double>(static_cast<std::size_t>(n), 0.0).data());
  if (work.size() != n)
    throw py::value_error("summarise_walks: positive_work differs in length from steps_to_fall");
  std::vector<WalkOutcome> out(static_cast<std::size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i)
    out[i] = {steps.at(i), distance.at(i), time.at(i), end.at(i), work.at(i)};
  return out;
}

}  // namespace

py::dict walks_dict(const std::vector<WalkOutcome>& walks) {
  std::vector<std::int64_t> steps;
  std::vector<double> distance, time, work;
  std::vector<std::uint8_t> end;
  for (const WalkOutcome& o : walks) {
    steps.push_back(o.steps_to_fall);
    distance.push_back(o.distance);
    time.push_back(o.time);
    end.push_back(o.end);
    work.push_back(o.positive_work);
  }
  py::dict d;
  d["steps_to_fall"] = to_numpy(steps);
  d["distance"] = to_numpy(distance);
  d["time"] = to_numpy(time);
  d["end"] = to_numpy(end);
  d["positive_work"] = to_numpy(work);
  return d;
}

namespace {
void expose_first_passage(py::module_& m) {
  py::class_<StochasticMdp>(m, "StochasticMdp",
                            "The stochastic MDP with its terrain samples merged (merge_terrain_samples).")
      .def_readonly("P", &StochasticMdp::P, "(nodes * actions) x nodes probabilities (scipy csr_matrix)")
      .def_property_readonly(
          "fall", [](const StochasticMdp& d) { return per_node_action(d.fall, d); },
          "nodes x actions: probability of the fall")
      .def_property_readonly(
          "distance", [](const StochasticMdp& d) { return per_node_action(d.distance, d); },
          "nodes x actions: expected distance of the step [m]")
      .def_readonly("num_nodes", &StochasticMdp::num_nodes)
      .def_readonly("num_actions", &StochasticMdp::num_actions);
  m.def("merge_terrain_samples", &merge_terrain_samples, py::arg("transitions"),
        "One sparse row per (node, action): the K terrain-sample rows mixed by their probabilities.");
  m.def("policy_chain", &policy_chain, py::arg("mdp"), py::arg("policy"),
        "Q: the policy's substochastic chain over the nodes (scipy csr_matrix).");
  py::class_<StochasticPolicy>(m, "StochasticPolicy")
      .def_property_readonly("policy", [](const StochasticPolicy& s) { return to_numpy(s.policy); })
      .def_property_readonly("value", [](const StochasticPolicy& s) { return to_numpy(s.value); })
      .def_readonly("iterations", &StochasticPolicy::iterations);
  m.def(
      "solve_stochastic_policy",
      [](const StochasticMdp& mdp, const std::string& objective, double gamma,
         std::vector<std::int32_t> initial, int max_iterations) {
        py::gil_scoped_release release;
        return solve_stochastic_policy(mdp, enum_from_name<StochasticObjective>(objective), gamma, initial,
                                       max_iterations);
      },
      py::arg("mdp"), py::arg("objective") = "distance", py::arg("gamma") = 0.99,
      py::arg("initial") = std::vector<std::int32_t>{}, py::arg("max_iterations") = 200,
      "Policy iteration: objective distance (expected discounted distance) or steps (reward 1 per "
      "step: with gamma -> 1 the value is the MFPT).");
  m.attr("STEPS_DISCOUNT") = kStepsDiscount;
  m.def("validate_chain", &validate_chain, py::arg("Q"));
  const auto solver_of = [](const std::string& name) { return enum_from_name<ChainSolver>(name); };
  m.def(
      "mfpt_per_state",
      [solver_of](const SparseChain& Q, double gamma, const std::string& solver) {
        return mfpt_per_state(Q, gamma, solver_of(solver));
      },
      py::arg("Q"), py::arg("gamma") = 1.0, py::arg("solver") = "sparse_lu",
      "Expected steps to the fall from each node, the falling step counted: (I - gamma Q) m = 1 (solver "
      "sparse_lu or iterative: restarted GMRES). ValueError naming 'never fall' if I - gamma Q is singular.");
  m.def(
      "chain_values",
      [solver_of](const SparseChain& Q, const std::vector<double>& reward, double gamma,
                  const std::string& solver) { return chain_values(Q, reward, gamma, solver_of(solver)); },
      py::arg("Q"), py::arg("reward"), py::arg("gamma") = 1.0, py::arg("solver") = "sparse_lu",
      "The expected sum of per-node rewards until the fall from each node: (I - gamma Q) v = r "
      "(mfpt_per_state is r = 1). ValueError naming 'never fall' if I - gamma Q is singular.");
  m.def(
      "stochastic_policy_ledger",
      [solver_of](const Walker& walker, const MeshSpec& mesh, const StochasticTransitions& T,
                  const StochasticMdp& mdp, std::vector<std::int32_t> policy, double gamma,
                  const std::string& solver, int threads) {
        const ChainSolver chain_solver = solver_of(solver);
        py::gil_scoped_release release;
        return stochastic_policy_ledger(walker, Mesh(mesh), T, mdp, policy, gamma, chain_solver, threads);
      },
      py::arg("walker"), py::arg("mesh"), py::arg("transitions"), py::arg("mdp"), py::arg("policy"),
      py::arg("gamma") = 1.0, py::arg("solver") = "sparse_lu", py::arg("threads") = 0,
      "A stochastic chain's policy ledger: each node's expected distance and positive work until the fall "
      "(gamma = 1), its step averaged over the terrain samples (cgopt/mdp/policy_ledger.hpp). mesh: the "
      "chain's own (stochastic_mesh(spec, history_nodes)); the walker must measure work "
      "(control_measuring_work).");
  py::class_<ChainSpectrum>(m, "ChainSpectrum")
      .def_readonly("lambda2", &ChainSpectrum::lambda2, "the Perron root of Q")
      .def_readonly("lambda3", &ChainSpectrum::lambda3, "modulus of the next eigenvalue")
      .def_property_readonly(
          "qsd", [](const ChainSpectrum& s) { return to_numpy(s.qsd); }, "quasi-stationary distribution")
      .def_readonly("residual", &ChainSpectrum::residual)
      .def_readonly("iterations", &ChainSpectrum::iterations)
      .def_property_readonly("mfpt", &ChainSpectrum::mfpt, "1 / (1 - lambda2)")
      .def_property_readonly("mixing_time", &ChainSpectrum::mixing_time, "1 / ln(lambda2 / |lambda3|) steps");
  m.def(
      "chain_spectrum",
      [solver_of](const SparseChain& Q, double tolerance, const std::string& solver) {
        return chain_spectrum(Q, tolerance, solver_of(solver));
      },
      py::arg("Q"), py::arg("tolerance") = 1e-12, py::arg("solver") = "sparse_lu",
      "lambda_2 (inverse iteration), |lambda_3| (deflated power iteration) and the QSD of Q.");
  py::class_<ChainAnalysis>(m, "ChainAnalysis", "A chain's per-node MFPT, spectrum and fall probability.")
      .def_property_readonly(
          "m", [](const ChainAnalysis& a) { return to_numpy(a.mfpt); }, "per-node MFPT [steps]")
      .def_readonly("spectrum", &ChainAnalysis::spectrum)
      .def_property_readonly(
          "fall", [](const ChainAnalysis& a) { return to_numpy(a.fall); },
          "per-node one-step fall probability")
      .def_readonly("gamma", &ChainAnalysis::gamma)
      .def_property_readonly("mfpt_qsd", &ChainAnalysis::mfpt_qsd, "qsd . m")
      .def_property_readonly("mfpt_max", &ChainAnalysis::mfpt_max)
      .def_property_readonly("fall_probability_qsd", &ChainAnalysis::fall_probability_qsd);
  m.def(
      "analyse_chain",
      [solver_of](const SparseChain& Q, double gamma, const std::string& solver) {
        return analyse_chain(Q, gamma, solver_of(solver));
      },
      py::arg("Q"), py::arg("gamma") = 1.0, py::arg("solver") = "sparse_lu",
      "mfpt_per_state, chain_spectrum and the fall probabilities of Q (solver sparse_lu or iterative).");
  py::class_<WalkSummary>(m, "WalkSummary")
      .def_readonly("mean", &WalkSummary::mean)
      .def_readonly("half_width", &WalkSummary::half_width)
      .def_readonly("walks", &WalkSummary::walks)
      .def_readonly("censored", &WalkSummary::censored)
      .def_readonly("speed", &WalkSummary::speed)
      .def_readonly("skip", &WalkSummary::skip)
      .def_readonly("distance", &WalkSummary::distance, "total distance of the walks counted [m]")
      .def_readonly("positive_work", &WalkSummary::positive_work, "their total positive actuator work [J]")
      .def("cost_of_transport", &WalkSummary::cost_of_transport, py::arg("weight"),
           "positive_work / (weight distance) for a walker of weight M g [N] (NaN without distance)");
  m.def(
      "summarise_walks",
      [](const py::dict& walks, std::int64_t skip) { return summarise_walks(walks_from_dict(walks), skip); },
      py::arg("walks"), py::kw_only(), py::arg("skip") = 0,
      "Mean steps to fall with its 95 % interval, from run_stochastic_walks' dict; with skip = k, of the "
      "walks standing after k steps, their steps beyond k (after mixing: 1 / (1 - lambda2)).");
  m.def("walk_end_name", &walk_end_name, py::arg("end"));
  m.def(
      "export_petsc_mdp",
      [](const StochasticMdp& mdp, py::object folder, double gamma) {
        export_petsc_mdp(mdp, py::str(folder).cast<std::string>(), gamma);
      },
      py::arg("mdp"), py::arg("folder"), py::arg("gamma") = 0.99,
      "The merged stochastic MDP in PETSc's binary format: transitions.petsc, reward.petsc, mdp.json "
      "(docs/petsc_export.md).");
  m.def(
      "export_petsc_mdp",
      [](const Transitions& transitions, py::object folder, double gamma) {
        export_petsc_mdp(transitions, py::str(folder).cast<std::string>(), gamma);
      },
      py::arg("transitions"), py::arg("folder"), py::arg("gamma") = 0.99,
      "The deterministic transitions in PETSc's binary format (docs/petsc_export.md).");
}
}  // namespace

void expose_stochastic(py::module_& m) {
  py::class_<StochasticTerrainParams> terrain(
      m, "StochasticTerrainParams",
      described_doc<StochasticTerrainParams>(
          "Terrain drawn afresh at every step: the slope ahead, or the next foothold's height "
          "(docs/metastability.md).")
          .c_str());
  def_described(terrain)
      .def("mean", &StochasticTerrainParams::mean, "mean of the drawn quantity (rad or m)")
      .def("sd", &StochasticTerrainParams::sd, "SD of the drawn quantity (rad or m)");

  py::class_<TerrainSample>(m, "TerrainSample")
      .def_readonly("value", &TerrainSample::value)
      .def_readonly("weight", &TerrainSample::weight)
      .def("__repr__", [](const TerrainSample& s) {
        return "TerrainSample(value=" + std::to_string(s.value) + ", weight=" + std::to_string(s.weight) +
               ")";
      });
  m.def(
      "standard_normal_quadrature",
      [](int points, const std::string& quadrature) {
        return standard_normal_quadrature(points, enum_from_name<TerrainQuadrature>(quadrature));
      },
      py::arg("points"), py::arg("quadrature") = "gauss_hermite",
      "K points and weights of N(0, 1): gauss_hermite or stratified.");
  m.def("terrain_samples", &terrain_samples, py::arg("terrain"),
        "The transitions' K samples of the terrain.");

  py::class_<GroundProfile>(m, "GroundProfile", "Ground relative to the stance toe at (0, 0).")
      .def_readonly("x", &GroundProfile::x)
      .def_readonly("h", &GroundProfile::h)
      .def("height", &GroundProfile::height, py::arg("x"));
  m.def("ground_ahead", &ground_ahead, py::arg("terrain"), py::arg("value"));
  m.def("reference_ground_behind", &reference_ground_behind, py::arg("terrain"));
  m.def("ground_behind_after", &ground_behind_after, py::arg("behind"), py::arg("ahead"),
        py::arg("foothold_x"));
  m.def("step_terrain", &step_terrain, py::arg("behind"), py::arg("ahead"),
        "One step's ground as a Terrain (period STEP_TERRAIN_PERIOD, stance toe at x = 0).");
  m.def("reference_step_terrain", &reference_step_terrain, py::arg("terrain"));
  m.def("stochastic_mesh", &stochastic_mesh, py::arg("mesh"), py::arg("history_nodes") = 1,
        "The stochastic mesh: X1m holds history_nodes nodes of the previous drawn value (1: the 3-D mesh).");
  m.def("history_coordinate", &history_coordinate, py::arg("terrain"), py::arg("value"));
  m.def("history_value", &history_value, py::arg("terrain"), py::arg("coordinate"));
  m.def("node_ground_behind", &node_ground_behind, py::arg("terrain"), py::arg("previous_value"),
        py::arg("x2"));
  m.attr("STEP_TERRAIN_PERIOD") = kStepTerrainPeriod;

  py::class_<StochasticTransitions>(m, "StochasticTransitions",
                                    "K terrain-sample rows per (node, action): samples.num_actions = "
                                    "num_actions * K, column a * K + s.")
      .def_readonly("samples", &StochasticTransitions::samples)
      .def_readonly("terrain", &StochasticTransitions::terrain)
      .def_readonly("num_actions", &StochasticTransitions::num_actions)
      .def_property_readonly("num_samples", &StochasticTransitions::num_samples)
      .def_property_readonly("sample_weight", [](const StochasticTransitions& t) {
        std::vector<double> w;
        for (const TerrainSample& s : t.terrain) w.push_back(s.weight);
        return to_numpy(w);
      });
  m.def("stochastic_transitions_identity", &stochastic_transitions_identity, py::arg("model"),
        py::arg("control"), py::arg("terrain"), py::arg("simulator"), py::arg("mesh"), py::arg("actions"));
  m.def(
      "build_stochastic_transitions",
      [](const ModelParams& model, const ControlParams& control, const StochasticTerrainParams& terrain,
         const MeshSpec& mesh, const ActionSet& actions, const SimulatorParams& simulator, int threads,
         py::object progress, py::object checkpoint, double checkpoint_interval, double progress_interval,
         py::object report) {
        const BuildOptions opts = build_options(threads, checkpoint, checkpoint_interval, progress_interval);
        return run_transition_build(opts, progress, report, [&](const BuildOptions& o) {
          return build_stochastic_transitions(model, control, terrain, simulator, mesh, actions, o);
        });
      },
      py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("mesh"), py::arg("actions"),
      py::arg("simulator") = SimulatorParams{}, py::arg("threads") = 0, py::arg("progress") = py::none(),
      py::arg("checkpoint") = py::none(), py::arg("checkpoint_interval") = 30.0,
      py::arg("progress_interval") = 0.5, py::arg("report") = py::none(),
      "K terrain samples per (node, action) on the stochastic mesh (stochastic_mesh); OpenMP, checkpoints "
      "and "
      "progress as build_transitions.");

  py::class_<StochasticWalkParams> walks(m, "StochasticWalkParams",
                                         described_doc<StochasticWalkParams>("Monte Carlo walks.").c_str());
  def_described(walks);
  py::class_<WalkOutcome>(m, "WalkOutcome")
      .def_readonly("steps_to_fall", &WalkOutcome::steps_to_fall)
      .def_readonly("distance", &WalkOutcome::distance)
      .def_readonly("time", &WalkOutcome::time)
      .def_readonly("end", &WalkOutcome::end)
      .def_readonly("positive_work", &WalkOutcome::positive_work);
  m.attr("WALK_CENSORED") = kWalkCensored;
  m.attr("WALK_LEFT_MESH") = kWalkLeftMesh;
  m.def(
      "run_stochastic_walks",
      [](const ModelParams& model, const ControlParams& control, const StochasticTerrainParams& terrain,
         const MeshCoords& start, const Action& action, py::object mesh, py::object actions,
         std::vector<std::int32_t> policy, const StochasticWalkParams& params,
         const SimulatorParams& simulator, const std::string& lookup, py::object refined) {
        if (lookup != "nearest" && lookup != "sampled_corner")
          throw py::value_error("run_stochastic_walks: lookup is 'nearest' or 'sampled_corner', not '" +
                                lookup + "'");
        WalkPolicy p;
        p.sample_corners = lookup == "sampled_corner";
        p.fixed = action;
        if (!mesh.is_none()) p.mesh = mesh.cast<MeshSpec>();
        if (!actions.is_none()) p.actions = actions.cast<ActionSet>();
        p.policy = std::move(policy);
        if (!refined.is_none())
          p.refined = std::make_shared<const VariableMesh>(refined.cast<VariableMesh>());
        if (!p.policy.empty() && (mesh.is_none() || actions.is_none()))
          throw py::value_error("run_stochastic_walks: a policy needs its mesh and actions");
        std::vector<WalkOutcome> out;
        {
          py::gil_scoped_release release;
          out = run_stochastic_walks(model, control, terrain, simulator, start, p, params);
        }
        return walks_dict(out);
      },
      py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("start"),
      py::arg("action") = Action{}, py::arg("mesh") = py::none(), py::arg("actions") = py::none(),
      py::arg("policy") = std::vector<std::int32_t>{}, py::arg("params") = StochasticWalkParams{},
      py::arg("simulator") = SimulatorParams{}, py::arg("lookup") = "nearest",
      py::arg("refined") = py::none(),
      "Monte Carlo walks on fresh terrain (OpenMP over walks, seeded by terrain.seed): a dict of "
      "arrays steps_to_fall, distance, time, end (StepFailure code, WALK_LEFT_MESH, WALK_CENSORED) and "
      "positive_work (the successful steps' toe-off and positive hip work [J]). "
      "With a policy (on stochastic_mesh(mesh, terrain.history_nodes)) the nearest node's action (lookup "
      "sampled_corner: a corner of the state's simplex drawn by its barycentric weight, as the chain "
      "executes the policy), else `action`; `refined`: the VariableMesh the policy is of (its spec "
      "stochastic_mesh(mesh, terrain.history_nodes); refine_walker_chain's mesh).");
  expose_first_passage(m);
}

}  // namespace cgopt::python
