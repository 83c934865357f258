// The pipeline's build and solve stages on a refined mesh for a deterministic terrain ([mesh]
// refine = policy | fall | policy_and_fall | value): the compass gait's MDP refined by refine_mdp.
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <system_error>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"

#include "pipeline_stages.hpp"
#include "refinement_ranks.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {
using json = nlohmann::json;

namespace {
json round_json(const MdpRefineRound& r) {
  return {{"nodes", r.nodes},
          {"leaves", r.leaves},
          {"rows_simulated", r.rows_simulated},
          {"rows_reweighted", r.rows_reweighted},
          {"marked", r.marked},
          {"splits", r.splits},
          {"centre_steps", r.centre_steps},
          {"solver_iterations", r.solver_iterations},
          {"seconds", r.seconds}};
}

/// What the refinement's result depends on: the uniform build's identity, the criterion and its
/// parameters, the value criterion's starts and the solver (not the threads: the result does not
/// depend on them).
std::string refinement_identity(const Config& c, const Terrain& terrain, const MdpRefineParams& p) {
  std::string id = transitions_identity(c.model, c.control, terrain, c.simulator, c.mesh, c.actions) +
                   "\nrefine criterion=" + c.mesh_refine + " budget_nodes=" + std::to_string(p.budget_nodes) +
                   " rounds=" + std::to_string(p.rounds) + " growth=" + format_number(p.growth);
  if (p.criterion == MdpRefineCriterion::kValue) {  // the other criteria do not look at the starts
    id += " starts=";
    for (const WalkerPoint& x : p.starts)
      for (double v : x) id += format_number(v) + ",";
  }
  return id + "\nsolver " + fields_text(c.solver);
}
}  // namespace

std::shared_ptr<const PolicyTable> refined_mdp_stages(const Config& c, const Terrain& terrain,
                                                      const RunOptions& opt, const std::filesystem::path& dir,
                                                      std::ostream& log, json& summary) {
  const auto t0 = std::chrono::steady_clock::now();
  MdpRefineParams p;
  p.criterion = enum_from_name<MdpRefineCriterion>(c.mesh_refine);
  // The key's default (0) is four times the uniform mesh's nodes, as for a stochastic chain.
  p.budget_nodes = c.refine.budget_nodes > 0 ? c.refine.budget_nodes : 4 * c.mesh.num_nodes();
  p.rounds = c.refine.rounds;
  p.growth = c.refine.growth;
  p.threads = opt.threads;
  p.starts = {WalkerPoint{c.initial.x1, c.initial.x2, c.initial.dtheta1, c.initial.dtheta2}};  // value's
  // Over ranks, each steps its share of the rows, and an interruption stops all at the same point.
  const RefinementRanks ranks(opt);
  p.sharing = ranks.sharing();
  p.interrupted = [&ranks] { return ranks.interrupted(); };
  if (opt.verbosity > 0)
    p.after_round = [&log](const MdpRefineRound& r) {
      log << "refine: " << r.nodes << " nodes, " << r.rows_simulated << " rows simulated, "
          << r.rows_reweighted << " re-weighted; " << r.solver_iterations << " greedy sweeps, " << r.marked
          << " boxes marked, " << r.splits << " split\n";
    };
  SolverParams sp = c.solver;
  sp.threads = opt.threads;
  sp.progress = [&ranks](int, double) { return !ranks.interrupted(); };  // polled alike by every rank
  // The checkpoint (refinement_checkpoint.hpp): resumed if it is this refinement's, saved in a
  // round once its new nodes are stepped (at most every checkpoint_interval) and on Ctrl-C. Every
  // rank reads it (the run folder is shared, as for the build's checkpoints); rank 0 saves it.
  const std::string partial = (dir / "refine.partial").string();
  const std::string identity = refinement_identity(c, terrain, p);
  std::string why;
  std::optional<MdpRefineCheckpoint> saved =
      read_refinement_checkpoint(partial, identity, c.mesh, c.actions.size(), why);
  if (p.sharing)
    p.sharing->agree(saved ? refinement_fingerprint(saved->state.mesh, saved->state.solution.value) ^
                                 static_cast<std::uint64_t>(saved->state.landings.num_rows())
                           : 0,
                     "the refinement checkpoint to resume, " + partial +
                         " (the ranks must share the run folder; without it, every rank starts afresh)");
  if (saved) {
    if (opt.verbosity > 0)
      log << "refine: resuming from " << partial << ": " << saved->state.rounds.size() << " rounds done, "
          << saved->state.mesh.num_nodes() << " nodes stepped\n";
    p.resume = &*saved;  // moved from by refine_mdp
  } else if (!why.empty() && opt.verbosity > 0) {
    log << "refine: " << partial << " is " << why << ": not used, starting afresh\n";
  }
  const auto save = [&](const RefinedMdp& state, const MdpRefineRound& round) {
    if (!ranks.root()) return;
    require_free_space(dir.string(), refinement_checkpoint_bytes(state, identity.size()),
                       "the refinement checkpoint");
    write_refinement_checkpoint(partial, identity, state, round);
  };
  auto last_save = std::chrono::steady_clock::now();
  p.stepped = [&](const RefinedMdp& state, const MdpRefineRound& round) {
    if (seconds_since(last_save) < opt.checkpoint_interval) return;
    save(state, round);
    last_save = std::chrono::steady_clock::now();
  };
  RefinedMdp r = refine_mdp(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, sp, p);
  if (r.stopped == "interrupted" || ranks.interrupted()) {
    // The round it stopped in has its new nodes stepped: that round is saved as in progress.
    const MdpRefineRound in_progress = r.rounds.back();
    r.rounds.pop_back();
    save(r, in_progress);
    ranks.stop_interrupted("interrupted during the refinement: its " + std::to_string(r.rounds.size()) +
                           " finished rounds and " + std::to_string(r.landings.num_rows()) +
                           " stepped rows are saved in " + partial + "; running again resumes there");
  }
  if (!ranks.root()) return nullptr;  // rank 0 alone writes the run folder and runs the later stages
  remove_other_runs_files(dir, RunOutputs{RunKind::kMdp, /*solve=*/true, /*refined=*/true});
  write_tree_files(r.mesh, dir);
  write_solution_files(c, r.solution, walking_set(r.transitions, r.solution.policy), opt, dir, log, summary);
  json rounds = json::array();
  std::int64_t simulated = 0;
  for (const MdpRefineRound& round : r.rounds) {
    rounds.push_back(round_json(round));
    simulated += round.rows_simulated;
  }
  summary["refine"] = {{"criterion", c.mesh_refine},
                       {"uniform_nodes", r.mesh.num_uniform_nodes()},
                       {"budget_nodes", p.budget_nodes},
                       {"nodes", r.mesh.num_nodes()},
                       {"leaves", r.mesh.num_leaves()},
                       {"rows", r.landings.num_rows()},
                       {"rows_simulated", simulated},
                       {"stopped", r.stopped},
                       {"rounds", rounds},
                       {"seconds", seconds_since(t0)}};
  if (opt.verbosity > 0)
    log << "refine: stopped (" << r.stopped << ") at " << r.mesh.num_nodes() << " nodes ("
        << r.mesh.num_uniform_nodes() << " uniform), " << simulated << " rows simulated\n";
  std::error_code ec;
  std::filesystem::remove(partial, ec);            // the result is written: nothing left to resume
  if (opt.simulate && needs_policy(c.controller))  // as the uniform run's predict stage
    predict_stage(c, terrain, r.transitions, r.solution, opt, log, summary, &r.mesh);
  return compass_gait_policy(c, r.solution, std::make_shared<const VariableMesh>(r.mesh));
}

}  // namespace cgopt::detail
