// The pipeline's build and solve stages on a refined mesh for a deterministic terrain ([mesh]
// refine = policy | fall | policy_and_fall | value): the compass gait's MDP refined by refine_mdp.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/parallel/process_group.hpp"

#include "pipeline_stages.hpp"
#include "refinement_ranks.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {
using json = nlohmann::json;

namespace {
/// [solver] method = petsc: each round's MDP solved on PETSc over every rank (each with a contiguous
/// slice of all the round's nodes, split as the sharing splits its steps), rank 0's solution then
/// shared. An interruption stops the solve on every rank alike (AgreedStop 130): the round's
/// solution is then empty on every rank, and the refinement stops in that round.
std::function<Solution(const Transitions&, const SolverParams&)> petsc_round_solve(
    const RunOptions& opt, const RowSharing* sharing) {
  return [&opt, sharing](const Transitions& T, const SolverParams& sp) {
    const auto [first, end] = my_rows(sharing, 0, T.num_nodes);
    Solution solution;
    try {
      solution = opt.petsc_solver(row_span(T, first, end), sp);
    } catch (const AgreedStop& stop) {
      if (stop.status != 130) throw;
      solution = Solution{};
    }
    if (sharing) sharing->share(solution);
    return solution;
  };
}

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
  for (const MeshCoords& x : c.value_refinement_starts())  // the value criterion's
    p.starts.push_back(WalkerPoint{x.x1, x.x2, x.dtheta1, x.dtheta2});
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
  // Polled by the process that solves (rank 0; every rank in a PETSc solve, which agrees on its
  // stop after a greedy step): its own Ctrl-C; the ranks agree after the round.
  sp.progress = solve_progress(opt, log);
  std::string identity =
      mdp_refinement_identity(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, sp, p);
  if (c.solver.method == SolverMethod::kPetsc) {
    p.solve = petsc_round_solve(opt, p.sharing);
    // Its values' last bits depend on the ranks' blocks (block-Jacobi) and on PETSC_OPTIONS (the
    // Krylov method, the preconditioner), and the later rounds' splits on those values.
    const char* options = std::getenv("PETSC_OPTIONS");
    identity += "\npetsc ranks " + std::to_string(opt.processes ? opt.processes->size() : 1) + " options " +
                (options ? options : "");
  }
  // The checkpoint, refine.partial: resumed if it is this refinement's, saved in a round once its
  // new nodes are stepped and when interrupted.
  StageCheckpoint<MdpRefineCheckpoint> checkpoint(dir, identity, c.mesh, c.actions.size(), opt, ranks, log);
  p.resume = checkpoint.resume();
  p.stepped = checkpoint.stepped_hook();
  RefinedMdp r = refine_mdp(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, sp, p);
  if (r.stopped == "interrupted" || ranks.interrupted())
    ranks.stop_interrupted(checkpoint.save_interrupted(r));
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
  checkpoint.remove(/*any=*/true);                 // the result is written: nothing left to resume
  if (opt.simulate && needs_policy(c.controller))  // as the uniform run's predict stage
    predict_stage(c, terrain, r.transitions, r.solution, opt, log, summary, &r.mesh);
  return compass_gait_policy(c, r.solution, std::make_shared<const VariableMesh>(r.mesh));
}

}  // namespace cgopt::detail
