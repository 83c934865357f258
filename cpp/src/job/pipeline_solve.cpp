// The pipeline's solve stage: value iteration on any walker's transitions and the policy's files.
#include <algorithm>
#include <ostream>
#include <utility>
#include <vector>

#include "cgopt/core/run_files.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/parallel/process_group.hpp"

#include "pipeline_stages.hpp"

namespace cgopt::detail {

namespace {
/// The walking set of the solved policy. A distributed solve's blocks: each rank's rows under the
/// policy (the chain, one row a node) are gathered on rank 0, which alone gets the set (collective).
std::vector<bool> walking_nodes(const Transitions& T, const Solution& sol, const ProcessGroup* group) {
  if (!group) return walking_set(T, sol.policy);
  const std::vector<std::int64_t> ranges = partition_nodes(T.num_nodes, group->size());
  const std::vector<std::int32_t> mine = group->scatter(sol.policy, ranges);
  const Transitions chain = group->gather_rows(policy_rows(T, mine), ranges);
  if (group->rank() != 0) return {};
  return walking_set(chain, std::vector<std::int32_t>(static_cast<std::size_t>(chain.num_nodes), 0));
}
}  // namespace

std::function<bool(int, double)> solve_progress(const RunOptions& opt, std::ostream& log) {
  return [&opt, &log](int it, double residual) {
    if (opt.verbosity > 1) log << "solve: sweep " << it << " residual " << residual << "\n";
    return !(opt.interrupted && opt.interrupted());
  };
}

std::shared_ptr<const Solution> solve_stage(const Config& c, const Transitions& T, const RunOptions& opt,
                                            const std::filesystem::path& dir, std::ostream& log,
                                            nlohmann::json& summary) {
  SolverParams sp = c.solver;
  sp.threads = opt.threads;
  sp.progress = solve_progress(opt, log);
  // A PETSc solve: every rank with its block (in a distributed run) or the whole T.
  const bool petsc = c.solver.method == SolverMethod::kPetsc;
  const auto solution = std::make_shared<const Solution>(
      petsc ? opt.petsc_solver(row_span(T, T.first_node, T.end_node), sp) : value_iteration(T, sp));
  const Solution& sol = *solution;
  const std::vector<bool> walking = walking_nodes(T, sol, petsc ? opt.processes.get() : nullptr);
  if (!is_root(opt.processes.get())) return nullptr;  // a PETSc solve's other ranks: done
  if (opt.interrupted && opt.interrupted()) throw RunInterrupted("interrupted during value iteration");
  remove_other_runs_files(dir, RunOutputs{RunKind::kMdp});
  write_solution_files(c, sol, walking, opt, dir, log, summary);
  return solution;
}

void write_solution_files(const Config& c, const Solution& sol, const std::vector<bool>& walking,
                          const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                          nlohmann::json& summary) {
  std::vector<std::uint8_t> walking_u8(walking.begin(), walking.end());
  const auto n = static_cast<std::int64_t>(sol.value.size());
  write_file_atomically((dir / "value.npy").string(), npy_bytes(sol.value, {n}));
  write_file_atomically((dir / "policy.npy").string(), npy_bytes(sol.policy, {n}));
  write_file_atomically((dir / "walking.npy").string(), npy_bytes(walking_u8, {n}));
  write_file_atomically((dir / "residuals.npy").string(),
                        npy_bytes(sol.residuals, {static_cast<std::int64_t>(sol.residuals.size())}));
  std::int64_t walking_count = 0;
  for (bool w : walking) walking_count += w;
  double vmax = 0.0;
  for (double v : sol.value) vmax = std::max(vmax, v);
  summary["solve"] = {
      {"method", to_string(c.solver.method)},
      {"processes", opt.processes && c.solver.method == SolverMethod::kPetsc ? opt.processes->size() : 1},
      {"iterations", sol.iterations},
      {"evaluation_steps", sol.evaluation_steps},
      {"converged", sol.converged},
      {"residual", sol.residuals.empty() ? 0.0 : sol.residuals.back()},
      {"seconds", sol.seconds},
      {"walking_nodes", walking_count},
      {"value_max", vmax}};
  if (opt.verbosity > 0)
    log << "solve: " << to_string(c.solver.method) << " " << sol.iterations << " greedy sweeps, "
        << sol.evaluation_steps
        << (c.solver.method == SolverMethod::kPetsc ? " Krylov iterations" : " evaluation sweeps")
        << ", residual " << (sol.residuals.empty() ? 0.0 : sol.residuals.back())
        << (sol.converged ? " (converged)" : " (NOT converged)") << ", " << walking_count
        << " walking nodes, " << sol.seconds << " s\n";
}

std::shared_ptr<PolicyTable> compass_gait_policy(const Config& c, const Solution& sol,
                                                 std::shared_ptr<const VariableMesh> refined) {
  return std::make_shared<PolicyTable>(
      PolicyTable{c.mesh, c.actions, sol.policy, sol.value, c.solver.gamma, std::move(refined)});
}

}  // namespace cgopt::detail
