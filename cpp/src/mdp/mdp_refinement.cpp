#include "cgopt/mdp/mdp_refinement.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "cgopt/mdp/transition_builder.hpp"

namespace cgopt {

MarkedLeaves mark_leaves(const VariableMesh& mesh, const Transitions& T, const Solution& solution,
                         MdpRefineCriterion criterion) {
  T.require_whole("mark_leaves");
  const auto N = static_cast<std::size_t>(mesh.num_nodes());
  if (static_cast<std::size_t>(T.num_nodes) != N || solution.policy.size() != N || solution.value.size() != N)
    throw std::invalid_argument("mark_leaves: the transitions and the solution must hold the mesh's " +
                                std::to_string(N) + " nodes");
  const bool by_policy = criterion != MdpRefineCriterion::kFall;
  const bool by_fall = criterion != MdpRefineCriterion::kPolicy;
  MarkedLeaves out;
  std::array<std::int32_t, kMaxBoxCorners> corner{};
  for (std::int32_t b : mesh.leaves()) {
    const int n = mesh.box_corners(b, corner);
    int falls = 0;
    bool same_action = true;
    double lo = INFINITY, hi = -INFINITY;
    for (int j = 0; j < n; ++j) {
      const auto k = static_cast<std::size_t>(corner[static_cast<std::size_t>(j)]);
      const std::int32_t a = solution.policy[k];
      falls += T.falls(T.row(static_cast<std::int64_t>(k), a));
      same_action = same_action && a == solution.policy[static_cast<std::size_t>(corner[0])];
      lo = std::min(lo, solution.value[k]);
      hi = std::max(hi, solution.value[k]);
    }
    const bool fall_edge = falls > 0 && falls < n;
    // Corners that all fall have no policy worth resolving.
    const bool decision = !same_action && falls < n;
    if ((by_policy && decision) || (by_fall && fall_edge)) {
      out.leaf.push_back(b);
      out.spread.push_back(hi - lo);
    }
  }
  return out;
}

RefinedMdp refine_mdp(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                      const SimulatorParams& simulator, const MeshSpec& spec, const ActionSet& actions,
                      const SolverParams& solver, const MdpRefineParams& params) {
  if (!(params.growth > 0.0) || !std::isfinite(params.growth))
    throw std::invalid_argument("refine: growth must be > 0, got " + std::to_string(params.growth));
  if (params.rounds < 0) throw std::invalid_argument("refine: rounds must be >= 0");
  RefinedMdp out{VariableMesh(spec), {}, {}, {}, {}, ""};
  VariableMesh& mesh = out.mesh;
  const std::int64_t budget = params.budget_nodes > 0 ? params.budget_nodes : 2 * mesh.num_uniform_nodes();
  if (budget < mesh.num_uniform_nodes())
    throw std::invalid_argument("refine: budget_nodes " + std::to_string(budget) + " is below the " +
                                std::to_string(mesh.num_uniform_nodes()) + " nodes of the uniform mesh");
  const int max_new = 1 << (mesh.dims() - 1);
  for (int round = 0;; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    MdpRefineRound r;
    r.rows_reweighted = out.landings.num_rows();
    r.rows_simulated =
        build_landings(model, control, terrain, simulator, mesh, actions, out.landings, params.threads);
    out.transitions =
        landing_transitions(model, control, terrain, simulator, mesh, actions, out.landings, params.threads);
    out.solution = value_iteration(out.transitions, solver);
    r.nodes = mesh.num_nodes();
    r.leaves = mesh.num_leaves();
    r.solver_iterations = out.solution.iterations;
    const auto done = [&](const char* why) {
      out.stopped = why;
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.rounds.push_back(r);
    };
    if (round >= params.rounds) {
      done("rounds");
      break;
    }
    if (mesh.num_nodes() + max_new > budget) {
      done("budget");
      break;
    }
    const MarkedLeaves marked = mark_leaves(mesh, out.transitions, out.solution, params.criterion);
    r.marked = static_cast<std::int64_t>(marked.leaf.size());
    std::vector<std::size_t> order(marked.leaf.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (marked.spread[a] != marked.spread[b]) return marked.spread[a] > marked.spread[b];
      return mesh.box(marked.leaf[a]).depth() < mesh.box(marked.leaf[b]).depth();
    });
    const std::int64_t begin_nodes = mesh.num_nodes();
    const std::int64_t limit =
        std::min(budget, begin_nodes + std::max<std::int64_t>(
                                           max_new, static_cast<std::int64_t>(params.growth * begin_nodes)));
    for (std::size_t i : order) {
      if (mesh.num_nodes() + max_new > limit) break;
      const std::int32_t b = marked.leaf[i];
      const int dim = mesh.coarsest_dim(b);
      if (mesh.box(b).level[dim] >= VariableMesh::kMaxLevel) continue;
      mesh.split(b, dim);
      ++r.splits;
    }
    if (r.splits == 0) {
      done("no marked box");
      break;
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.rounds.push_back(r);
  }
  return out;
}

}  // namespace cgopt
