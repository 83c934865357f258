// The pipeline on stochastic terrain ([terrain] type = stochastic): the stochastic build, the
// policy and its first-passage analysis, and the Monte Carlo walks that check the prediction; for
// the compass gait (stochastic_stages, on the uniform mesh or refined: [mesh] refine) and for a
// Walker (walker_stages: the rimless wheel).
#include <array>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "cgopt/control/stochastic_walks.hpp"
#include "cgopt/control/walker_walks.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/core/parameter_json.hpp"
#include "cgopt/core/run_files.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/model/rimless_wheel.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "pipeline_stages.hpp"
#include "refinement_ranks.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
/// A number for JSON: infinities (a chain that never falls) as null.
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

StochasticTransitions stochastic_build(const Config& c, const ActionSet& actions, const RunOptions& opt,
                                       const fs::path& dir, std::ostream& log, json& summary, bool may_build,
                                       RowsPlace place) {
  const StochasticTerrainParams& p = c.stochastic;
  TransitionsRecipe recipe;
  recipe.identity = stochastic_transitions_identity(c.model, c.control, p, c.simulator, c.mesh, actions);
  recipe.nodes = stochastic_mesh(c.mesh, p.history_nodes).num_nodes();
  recipe.columns = actions.size() * p.samples;
  recipe.build = [&](const BuildOptions& bo) {
    return build_stochastic_transitions(c.model, c.control, p, c.simulator, c.mesh, actions, bo).samples;
  };
  StochasticTransitions st;
  st.samples = transitions_stage(c, recipe, opt, dir, log, summary, may_build, place);
  st.terrain = terrain_samples(p);
  st.num_actions = actions.size();
  return st;
}

/// Where the walks start, on the chain's mesh: the per-node MFPT is interpolated there.
/// And how its linear systems are solved.
struct ChainStart {
  Mesh mesh;
  WalkerPoint point;
  ChainSolver solver = ChainSolver::kSparseLU;
};

/// The compass gait's: [initial] on the node's reference ground.
ChainStart compass_gait_start(const Config& c) {
  return {Mesh(stochastic_mesh(c.mesh, c.stochastic.history_nodes)),
          WalkerPoint{history_coordinate(c.stochastic, c.stochastic.mean()), c.initial.x2, c.initial.dtheta1,
                      c.initial.dtheta2},
          ChainSolver::kSparseLU};
}

void chain_entry(const ChainAnalysis& a, double start, json& entry);

/// The first-passage analysis of one policy's chain (at gamma = 1, or kStepsDiscount where a set of
/// nodes never falls), and mfpt.json's entry for it; `start` is the per-node MFPT interpolated at
/// the walks' start (NaN outside the mesh).
ChainAnalysis analyse_policy(const ChainStart& at, const StochasticMdp& mdp, const StochasticPolicy& sol,
                             json& entry, double& start, std::ostream& log) {
  const SparseChain Q = policy_chain(mdp, sol.policy);
  ChainSolver solver = at.solver;
  std::string note;  // a set of nodes that never falls is counted to 1e9 steps (kStepsDiscount)
  const ChainAnalysis a = analyse_chain_or_fall_back(Q, solver, kStepsDiscount, &note);
  if (!note.empty()) log << "warning: " << note << "\n";
  Barycentric b;
  start = std::numeric_limits<double>::quiet_NaN();
  if (at.mesh.interpolate(at.point, b)) {
    start = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v) start += b.weight[v] * a.mfpt[b.node[v]];
  } else {
    log << "warning: [initial] lies outside the mesh: no predicted MFPT at the start\n";
  }
  entry["policy_iterations"] = sol.iterations;
  chain_entry(a, start, entry);
  return a;
}

/// mfpt.json's entry for a policy's chain analysis `a`, with `start` its MFPT at [initial].
void chain_entry(const ChainAnalysis& a, double start, json& entry) {
  entry["mfpt_discount"] = a.gamma;
  entry["lambda2"] = a.spectrum.lambda2;
  entry["lambda3"] = a.spectrum.lambda3;
  entry["mfpt_eigen"] = finite_or_null(a.spectrum.mfpt());
  entry["mfpt_qsd_linear"] = a.mfpt_qsd();
  entry["mixing_time"] = finite_or_null(a.spectrum.mixing_time());
  entry["mfpt_max"] = a.mfpt_max();
  entry["mfpt_start"] = finite_or_null(start);
  entry["fall_probability_qsd"] = a.fall_probability_qsd();
  entry["spectrum_residual"] = a.spectrum.residual;
}

void write_walks_csv(const fs::path& path, const std::vector<WalkOutcome>& walks) {
  std::ostringstream csv;
  csv.precision(17);
  csv << "walk,steps_to_fall,distance,time,end\n";
  for (std::size_t i = 0; i < walks.size(); ++i)
    csv << i << "," << walks[i].steps_to_fall << "," << walks[i].distance << "," << walks[i].time << ","
        << walk_end_name(walks[i].end) << "\n";
  write_file_atomically(path.string(), csv.str());
}
/// What the walks take from the solve: the chosen policy (empty for a fixed action) and what its
/// chain predicts (NaN when nothing was solved).
struct ChosenPolicy {
  std::vector<std::int32_t> policy;
  std::shared_ptr<const VariableMesh> refined;  ///< the refined mesh `policy` is of (null: uniform)
  bool analysed = false;                        ///< this run solved and analysed the chain (wrote its files)
  double predicted = std::numeric_limits<double>::quiet_NaN();   ///< MFPT from [initial]
  double mixing = std::numeric_limits<double>::quiet_NaN();      ///< mixing time [steps]
  double mfpt_eigen = std::numeric_limits<double>::quiet_NaN();  ///< 1 / (1 - lambda2)
};

/// The chain's run files, policy.npy (unless `policy` is empty), mfpt.npy, qsd.npy, fall.npy and
/// mfpt.json (`report`, also summary["mfpt"]).
void write_chain_files(const ChainAnalysis& chain, const std::vector<std::int32_t>& policy,
                       const json& report, const fs::path& dir, json& summary) {
  const auto n = static_cast<std::int64_t>(chain.mfpt.size());
  if (!policy.empty()) write_file_atomically((dir / "policy.npy").string(), npy_bytes(policy, {n}));
  write_file_atomically((dir / "mfpt.npy").string(), npy_bytes(chain.mfpt, {n}));
  write_file_atomically((dir / "qsd.npy").string(), npy_bytes(chain.spectrum.qsd, {n}));
  write_file_atomically((dir / "fall.npy").string(), npy_bytes(chain.fall, {n}));
  write_file_atomically((dir / "mfpt.json").string(), report.dump(2) + "\n");
  summary["mfpt"] = report;
}

/// The solve stage: the policies of the merged MDP (the fixed action; or the distance-optimal and,
/// with objective = steps, the MFPT-optimal one), their chains analysed, the run files written
/// (value, policy, mfpt, qsd, fall, mfpt.json) and summary["mfpt"].
ChosenPolicy solve_and_analyse(const Config& c, const ChainStart& at, const StochasticTransitions& st,
                               bool fixed, const std::string& chosen_name, const fs::path& dir, int verbosity,
                               std::ostream& log, json& summary) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto t0 = std::chrono::steady_clock::now();
  const StochasticMdp mdp = merge_terrain_samples(st);
  std::vector<std::pair<std::string, StochasticPolicy>> sols;
  if (fixed) {
    sols.emplace_back("fixed", StochasticPolicy{std::vector<std::int32_t>(mdp.num_nodes, 0), {}, 0});
  } else {
    sols.emplace_back("distance",
                      solve_stochastic_policy(mdp, StochasticObjective::kDistance, c.solver.gamma));
    if (c.stochastic_objective == StochasticObjective::kSteps)
      sols.emplace_back("steps", solve_stochastic_policy(mdp, StochasticObjective::kSteps, kStepsDiscount,
                                                         sols[0].second.policy));
  }
  json report;
  report["nodes"] = mdp.num_nodes;
  report["actions"] = mdp.num_actions;
  report["samples"] = st.num_samples();
  report["objective"] = chosen_name;
  ChainAnalysis chosen_chain;  // of the last policy analysed: the chosen one
  std::vector<double> starts;
  for (const auto& [name, sol] : sols) {
    starts.push_back(nan);
    chosen_chain = analyse_policy(at, mdp, sol, report[name], starts.back(), log);
  }
  const StochasticPolicy& chosen = sols.back().second;
  if (sols.size() == 2 && std::isfinite(starts[0]) && std::isfinite(starts[1]) && starts[0] > 0)
    report["mfpt_gain_at_start"] = starts[1] / starts[0];
  report["seconds"] = seconds_since(t0);
  ChosenPolicy out;
  out.analysed = true;
  out.predicted = starts.back();
  const ChainSpectrum& spectrum = chosen_chain.spectrum;
  out.mixing = spectrum.mixing_time();
  out.mfpt_eigen = spectrum.mfpt();
  const auto n = static_cast<std::int64_t>(mdp.num_nodes);
  remove_other_runs_files(dir, RunOutputs{RunKind::kChain, /*solve=*/true, /*refined=*/false, !fixed});
  if (!fixed) write_file_atomically((dir / "value.npy").string(), npy_bytes(chosen.value, {n}));
  write_chain_files(chosen_chain, fixed ? std::vector<std::int32_t>{} : chosen.policy, report, dir, summary);
  if (verbosity > 0)
    log << "solve: "
        << (fixed ? "the fixed action"
                  : chosen_name + "-optimal policy (" + std::to_string(chosen.iterations) +
                        " policy iterations)")
        << ": lambda2 " << spectrum.lambda2 << ", MFPT " << spectrum.mfpt() << " steps from the QSD, "
        << out.predicted << " from [initial], mixing time " << spectrum.mixing_time() << " steps\n";
  out.policy = chosen.policy;
  return out;
}

void walks_report(const std::vector<WalkOutcome>& walks, bool fixed, const ChosenPolicy& chosen,
                  double weight, std::chrono::steady_clock::time_point t0, const fs::path& dir, int verbosity,
                  std::ostream& log, json& summary);

/// The simulate stage: Monte Carlo walks on freshly drawn terrain from [initial], with the fixed
/// action or the chosen policy at the nearest node: walks.csv and summary["walks"].
void walks_stage(const Config& c, const RunOptions& opt, bool fixed, const ChosenPolicy& chosen,
                 const fs::path& dir, std::ostream& log, json& summary) {
  WalkPolicy wp;
  wp.fixed = c.action;
  if (!fixed) {
    wp.mesh = c.mesh;
    wp.actions = c.actions;
    wp.policy = chosen.policy;
    wp.refined = chosen.refined;
  }
  StochasticWalkParams params = c.walks;
  params.threads = opt.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<WalkOutcome> walks =
      run_stochastic_walks(c.model, c.control, c.stochastic, c.simulator, c.initial, wp, params);
  walks_report(walks, fixed, chosen, c.model.total_mass() * c.model.g, t0, dir, opt.verbosity, log, summary);
}

/// walks.csv and summary["walks"] of the walks run since t0, beside what the chain predicts; with
/// the walker's weight M g [N] (NaN: a walker without actuators), their cost of transport.
void walks_report(const std::vector<WalkOutcome>& walks, bool fixed, const ChosenPolicy& chosen,
                  double weight, std::chrono::steady_clock::time_point t0, const fs::path& dir, int verbosity,
                  std::ostream& log, json& summary) {
  // Walks alone (a fixed action, no analysis in this run): walks.csv is the folder's only output.
  if (!chosen.analysed) remove_other_runs_files(dir, RunOutputs{RunKind::kChain, /*solve=*/false});
  write_walks_csv(dir / "walks.csv", walks);
  const WalkSummary s = summarise_walks(walks);
  summary["walks"] = {{"walks", s.walks},
                      {"mean_steps_to_fall", s.mean},
                      {"ci95", {s.mean - s.half_width, s.mean + s.half_width}},
                      {"censored", s.censored},
                      {"speed", s.speed},
                      {"controller", fixed ? "fixed" : "policy_nearest"},
                      {"seconds", seconds_since(t0)}};
  if (std::isfinite(chosen.predicted)) summary["walks"]["mfpt_predicted"] = chosen.predicted;
  if (std::isfinite(weight))
    summary["walks"]["cost_of_transport"] = finite_or_null(s.cost_of_transport(weight));
  if (std::isfinite(chosen.mixing)) {
    // The walks still standing after 5 mixing times: their further steps estimate 1 / (1 - lambda_2).
    const WalkSummary late =
        summarise_walks(walks, static_cast<std::int64_t>(std::ceil(5.0 * chosen.mixing)));
    summary["walks"]["after_mixing"] = {{"skip", late.skip},
                                        {"walks", late.walks},
                                        {"mean_further_steps", late.mean},
                                        {"ci95", {late.mean - late.half_width, late.mean + late.half_width}},
                                        {"mfpt_eigen_predicted", finite_or_null(chosen.mfpt_eigen)}};
  }
  if (verbosity > 0) {
    log << "walks: " << s.walks << " walks on fresh terrain, mean " << s.mean << " +- " << s.half_width
        << " steps to fall (95 %), " << s.censored << " censored";
    if (std::isfinite(chosen.predicted)) log << "; the chain predicts " << chosen.predicted;
    log << "\n";
  }
}

json round_json(const ChainRefineRound& r) {
  return {{"nodes", r.nodes},
          {"leaves", r.leaves},
          {"mfpt_start", r.mfpt_start},
          {"mfpt_qsd", finite_or_null(r.mfpt_qsd)},
          {"estimated_error", finite_or_null(r.estimated_error)},
          {"rows_simulated", r.rows_simulated},
          {"rows_reweighted", r.rows_reweighted},
          {"rows_renormalised", r.rows_renormalised},
          {"centre_steps", r.centre_steps},
          {"splits", r.splits},
          {"seconds", r.seconds}};
}

/// The build and solve stages on a refined mesh ([mesh] refine): refine_walker_chain builds the
/// walker's chain (of its one action or of the MFPT-optimal policy) on the uniform mesh of `at`
/// and refines it, analysing it every round; the last round's chain gives the run files of
/// solve_and_analyse (policy.npy, mfpt.npy, qsd.npy, fall.npy, mfpt.json; no value.npy: no
/// distance objective is solved), with the tree (write_tree_files) and summary["refine"]. Over the
/// ranks of a distributed run each steps its share of the rows, and rank 0 alone writes (the others
/// return an empty choice). No transitions cache; the refinement's checkpoint is refine.partial
/// (RefinementCheckpointFile, refinement_checkpoint.hpp).
ChosenPolicy refine_and_analyse(const Config& c, const Walker& walker,
                                const std::vector<TerrainSample>& samples, const ChainStart& at, bool fixed,
                                const std::string& chosen_name, const RunOptions& opt, const fs::path& dir,
                                std::ostream& log, json& summary) {
  const auto t0 = std::chrono::steady_clock::now();
  ChainRefineParams p = c.refine;
  p.criterion = enum_from_name<ChainRefineCriterion>(c.mesh_refine);
  p.start = at.point;
  p.threads = opt.threads;
  // Over ranks, each steps its share of the rows, and an interruption stops all at the same point.
  const RefinementRanks ranks(opt);
  p.sharing = ranks.sharing();
  p.interrupted = [&ranks] { return ranks.interrupted(); };
  if (opt.verbosity > 0)
    p.after_round = [&log](const ChainRefineRound& r) {
      log << "refine: " << r.nodes << " nodes, " << r.rows_simulated << " rows simulated, "
          << r.rows_reweighted << " re-weighted; MFPT " << r.mfpt_start << " steps from [initial]";
      if (std::isfinite(r.estimated_error)) log << " (estimated error " << r.estimated_error << ")";
      log << "\n";
    };
  StageCheckpoint<ChainRefineCheckpoint> checkpoint(
      dir, chain_refinement_identity(walker, samples, at.mesh.spec(), p), at.mesh.spec(),
      walker.num_actions() * static_cast<int>(samples.size()), opt, ranks, log);
  p.resume = checkpoint.resume();
  p.stepped = checkpoint.stepped_hook();
  RefinedChain r = refine_walker_chain(walker, samples, at.mesh.spec(), p);
  if (r.stopped == "interrupted" || ranks.interrupted())
    ranks.stop_interrupted(checkpoint.save_interrupted(r));
  if (!ranks.root()) return {};  // rank 0 alone writes the run folder and runs the later stages
  json report;
  report["nodes"] = r.mesh.num_nodes();
  report["actions"] = walker.num_actions();
  report["samples"] = samples.size();
  report["objective"] = chosen_name;
  json& entry = report[chosen_name];
  chain_entry(r.analysis, r.mfpt_start, entry);
  report["seconds"] = seconds_since(t0);
  remove_other_runs_files(dir, RunOutputs{RunKind::kChain, /*solve=*/true, /*refined=*/true, !fixed});
  write_tree_files(r.mesh, dir);
  write_chain_files(r.analysis, fixed ? std::vector<std::int32_t>{} : r.policy, report, dir, summary);
  json rounds = json::array();
  std::int64_t simulated = 0;
  for (const ChainRefineRound& round : r.rounds) {
    rounds.push_back(round_json(round));
    simulated += round.rows_simulated;
  }
  summary["refine"] = {{"criterion", c.mesh_refine},
                       {"unreachable", c.refine.unreachable_as_no_information ? "no_information" : "fall"},
                       {"uniform_nodes", r.mesh.num_uniform_nodes()},
                       {"nodes", r.mesh.num_nodes()},
                       {"leaves", r.mesh.num_leaves()},
                       {"rows", r.transitions.samples.num_rows()},
                       {"rows_simulated", simulated},
                       {"stopped", r.stopped},
                       {"rounds", rounds},
                       {"seconds", seconds_since(t0)}};
  ChosenPolicy out;
  out.analysed = true;
  out.predicted = r.mfpt_start;
  out.mixing = r.analysis.spectrum.mixing_time();
  out.mfpt_eigen = r.analysis.spectrum.mfpt();
  out.policy = r.policy;
  out.refined = std::make_shared<const VariableMesh>(r.mesh);
  if (opt.verbosity > 0)
    log << "refine: stopped (" << r.stopped << ") at " << r.mesh.num_nodes() << " nodes ("
        << r.mesh.num_uniform_nodes() << " uniform), " << simulated << " rows simulated: MFPT "
        << r.mfpt_start << " steps from [initial], " << out.mfpt_eigen << " from the QSD\n";
  checkpoint.remove(/*any=*/true);  // the results are written: nothing left to resume
  return out;
}

}  // namespace

void stochastic_stages(const Config& c, const RunOptions& opt, const fs::path& dir, std::ostream& log,
                       json& summary) {
  // A fixed action ([action]) is a one-action MDP whose chain is analysed as it is; a policy
  // controller gets the distance-optimal policy and, with objective = steps, the MFPT-optimal one
  // (Config::parse allows no other controller).
  const bool fixed = c.controller == ControllerKind::kFixed;
  const ActionSet actions = fixed ? ActionSet{{c.action.alpha_des}, {c.action.impulse}} : c.actions;
  const std::string chosen_name = fixed ? "fixed" : enum_name(c.stochastic_objective);
  summary["stochastic"] = fields_json(c.stochastic);
  summary["stochastic"]["objective"] = chosen_name;
  const bool solve = opt.solve || (opt.simulate && !fixed);
  ChosenPolicy chosen;
  if (c.refined()) {  // the build and the solve are one refinement
    if (opt.build || solve) {
      const CompassGaitOnStochasticTerrain walker(c.model, c.control, c.stochastic, c.simulator, actions);
      chosen = refine_and_analyse(c, walker, terrain_samples(c.stochastic), compass_gait_start(c), fixed,
                                  chosen_name, opt, dir, log, summary);
    }
    if (opt.simulate && is_root(opt.processes.get())) walks_stage(c, opt, fixed, chosen, dir, log, summary);
    return;
  }
  if (opt.build || solve) {
    // The analysis runs in one process (rank 0); a build alone leaves each rank's rows where they are.
    const StochasticTransitions st = stochastic_build(c, actions, opt, dir, log, summary, opt.build,
                                                      solve ? RowsPlace::kRoot : RowsPlace::kRanks);
    if (!is_root(opt.processes.get())) return;  // rank 0 alone runs the later stages
    if (solve)
      chosen = solve_and_analyse(c, compass_gait_start(c), st, fixed, chosen_name, dir, opt.verbosity, log,
                                 summary);
  }
  if (!opt.simulate || !is_root(opt.processes.get())) return;
  walks_stage(c, opt, fixed, chosen, dir, log, summary);
}

void walker_stages(const Config& c, const RunOptions& opt, const fs::path& dir, std::ostream& log,
                   json& summary) {
  const RimlessWheel wheel(c.rimless);  // the one Walker cg_solve builds today
  const StochasticTerrainParams terrain = c.walker_terrain();
  const std::vector<TerrainSample> samples = terrain_samples(terrain);
  const MeshSpec mesh = c.walker_mesh();
  const bool fixed = c.controller == ControllerKind::kFixed;  // Config: then push_count = 1
  const std::string chosen_name = fixed ? "fixed" : enum_name(c.stochastic_objective);
  summary["stochastic"] = fields_json(terrain);
  summary["stochastic"]["objective"] = chosen_name;
  const bool solve = opt.solve || (opt.simulate && !fixed);
  const ChainStart at{Mesh(mesh), WalkerPoint{c.initial_omega}, c.rimless_chain_solver};
  ChosenPolicy chosen;
  if (c.refined() && (opt.build || solve)) {  // the build and the solve are one refinement
    chosen = refine_and_analyse(c, wheel, samples, at, fixed, chosen_name, opt, dir, log, summary);
  } else if (opt.build || solve) {
    TransitionsRecipe recipe;
    recipe.identity = walker_transitions_identity(wheel, samples, mesh);
    recipe.nodes = mesh.num_nodes();
    recipe.columns = wheel.num_actions() * static_cast<int>(samples.size());
    recipe.build = [&](const BuildOptions& bo) {
      return build_walker_transitions(wheel, samples, mesh, bo).samples;
    };
    StochasticTransitions st;
    st.samples = transitions_stage(c, recipe, opt, dir, log, summary, opt.build,
                                   solve ? RowsPlace::kRoot : RowsPlace::kRanks);
    st.terrain = samples;
    st.num_actions = wheel.num_actions();
    if (!is_root(opt.processes.get())) return;
    if (solve) chosen = solve_and_analyse(c, at, st, fixed, chosen_name, dir, opt.verbosity, log, summary);
  }
  if (!opt.simulate || !is_root(opt.processes.get())) return;
  WalkerWalkPolicy wp;
  wp.mesh = mesh;
  if (!fixed) {
    wp.policy = chosen.policy;
    wp.refined = chosen.refined;
  }
  StochasticWalkParams params = c.walks;
  params.threads = opt.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<WalkOutcome> walks = run_walker_walks(wheel, terrain, {c.initial_omega}, wp, params);
  walks_report(walks, fixed, chosen, std::numeric_limits<double>::quiet_NaN(), t0, dir, opt.verbosity, log,
               summary);
}

}  // namespace cgopt::detail
