#include "cgopt/mdp/mdp_refinement.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <omp.h>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "refinement_resume.hpp"

namespace cgopt {
namespace {

/// The value criterion's marks: each leaf the chain's landings reach from the starts, scored by
/// influence x |simulated backup - interpolated value| at its centre (mdp_refinement.hpp).
MarkedLeaves mark_by_value(const VariableMesh& mesh, const Landings& landings, const Transitions& T,
                           const Solution& solution, const CompassGaitOnTerrain& walker, double gamma,
                           const std::vector<WalkerPoint>& starts, CentreSteps& centres,
                           std::int64_t& centre_steps, int threads, const RowSharing* sharing) {
  const std::vector<double> nu = policy_occupation(mesh, T, solution.policy, gamma, starts);
  const std::vector<std::int32_t> leaves = mesh.leaves();
  std::vector<std::int32_t> position(static_cast<std::size_t>(mesh.num_boxes()), -1);
  for (std::size_t i = 0; i < leaves.size(); ++i)
    position[static_cast<std::size_t>(leaves[i])] = static_cast<std::int32_t>(i);
  // Influence: the discounted expected landings in each leaf (the starts count as landings).
  std::vector<double> influence(leaves.size(), 0.0);
  const auto land = [&](const WalkerPoint& x, double w) {
    const std::int32_t b = mesh.locate(x);
    if (b >= 0) influence[static_cast<std::size_t>(position[static_cast<std::size_t>(b)])] += w;
  };
  for (std::int64_t n = 0; n < mesh.num_nodes(); ++n) {
    const double w = nu[static_cast<std::size_t>(n)];
    if (!(w > 0.0)) continue;
    const auto r = static_cast<std::size_t>(landings.row(n, solution.policy[static_cast<std::size_t>(n)]));
    if (landings.outcome[r] == 0) land(landings.point[r], gamma * w);
  }
  for (const WalkerPoint& x : starts) land(x, 1.0);
  // The influenced leaves' centres not stepped yet: every action, shared set-point phases (step_all).
  centres.centre_of.resize(static_cast<std::size_t>(mesh.num_boxes()), -1);
  std::vector<std::int32_t> todo;
  for (std::size_t i = 0; i < leaves.size(); ++i)
    if (influence[i] > 0.0 && centres.centre_of[static_cast<std::size_t>(leaves[i])] < 0) {
      centres.centre_of[static_cast<std::size_t>(leaves[i])] =
          centres.steps.num_nodes + static_cast<std::int64_t>(todo.size());
      todo.push_back(leaves[i]);
    }
  const int A = walker.num_actions();
  if (!todo.empty()) {
    const std::int64_t first = centres.steps.num_nodes;
    const auto count = static_cast<std::int64_t>(todo.size());
    centres.steps.num_columns = A;
    centres.steps.grow(first + count);
    const auto [mine, mine_end] = my_rows(sharing, 0, count);  // this process's centres
    const int t = threads > 0 ? threads : omp_get_max_threads();
    const double ground = deterministic_walker_samples().front().value;  // as build_landings steps
#pragma omp parallel num_threads(t)
    {
      const std::unique_ptr<WalkerWorkspace> ws = walker.make_workspace();
      std::vector<WalkerStep> out(static_cast<std::size_t>(A));
#pragma omp for schedule(dynamic, 4)
      for (std::int64_t i = mine; i < mine_end; ++i) {
        NodeStepFaults faults;  // a step that could not be simulated is a failure: nothing to report here
        walker.step_all(mesh.box_centre(todo[static_cast<std::size_t>(i)]), ground, ws.get(), out.data(),
                        faults);
        for (int a = 0; a < A; ++a) {
          const WalkerStep& st = out[static_cast<std::size_t>(a)];
          centres.steps.set(centres.steps.row(first + i, a), st.ok, st.failure, st.next, st.reward());
        }
      }
    }
    if (sharing) sharing->share(centres.steps, first, count);
    centre_steps += count * A;
  }
  MarkedLeaves out;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    if (!(influence[i] > 0.0)) continue;
    const std::int32_t b = leaves[i];
    double interpolated = 0.0;
    interpolate_value(mesh, solution.value, mesh.box_centre(b), interpolated);
    const std::int64_t c = centres.centre_of[static_cast<std::size_t>(b)];
    double backup = 0.0;  // every action falling: a fall's value, 0
    for (int a = 0; a < A; ++a) {
      const auto r = static_cast<std::size_t>(centres.steps.row(c, a));
      if (centres.steps.outcome[r] != 0) continue;
      double next = 0.0;  // a landing outside the mesh is a fall, with no reward (interpolate_landings)
      if (!interpolate_value(mesh, solution.value, centres.steps.point[r], next)) continue;
      backup = std::max(backup, centres.steps.reward[r] + gamma * next);
    }
    const double score = influence[i] * std::abs(backup - interpolated);
    if (score > 0.0) {
      out.leaf.push_back(b);
      out.score.push_back(score);
    }
  }
  return out;
}
}  // namespace

std::vector<double> policy_occupation(const VariableMesh& mesh, const Transitions& T,
                                      const std::vector<std::int32_t>& policy, double gamma,
                                      const std::vector<WalkerPoint>& starts) {
  T.require_whole("policy_occupation");
  const auto N = static_cast<std::size_t>(mesh.num_nodes());
  if (static_cast<std::size_t>(T.num_nodes) != N || policy.size() != N)
    throw std::invalid_argument("policy_occupation: the transitions and the policy must hold the mesh's " +
                                std::to_string(N) + " nodes");
  std::vector<double> d(N, 0.0), next(N, 0.0);
  Barycentric b;
  for (const WalkerPoint& x : starts)
    if (mesh.interpolate(x, b))
      for (int k = 0; k < kSimplexVertices; ++k) d[static_cast<std::size_t>(b.node[k])] += b.weight[k];
  std::vector<double> nu = d;
  const double mass0 = std::accumulate(d.begin(), d.end(), 0.0);
  for (int sweep = 0; sweep < 100000 && mass0 > 0.0; ++sweep) {
    std::fill(next.begin(), next.end(), 0.0);
    for (std::size_t n = 0; n < N; ++n) {
      if (d[n] == 0.0) continue;
      const std::int64_t r = T.row(static_cast<std::int64_t>(n), policy[n]);
      if (T.falls(r)) continue;
      for (int k = 0; k < kSimplexVertices; ++k) {
        const auto j = static_cast<std::size_t>(kSimplexVertices * r + k);
        next[static_cast<std::size_t>(T.successor[j])] += gamma * T.weight[j] * d[n];
      }
    }
    double mass = 0.0;
    for (std::size_t n = 0; n < N; ++n) {
      nu[n] += next[n];
      mass += next[n];
    }
    d.swap(next);
    if (mass < 1e-12 * mass0) break;
  }
  return nu;
}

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
      out.score.push_back(hi - lo);
    }
  }
  return out;
}

std::string mdp_refinement_identity(const ModelParams& model, const ControlParams& control,
                                    const Terrain& terrain, const SimulatorParams& simulator,
                                    const MeshSpec& spec, const ActionSet& actions,
                                    const SolverParams& solver, const MdpRefineParams& p) {
  using detail::format_number;
  std::string id = transitions_identity(model, control, terrain, simulator, spec, actions) +
                   "\nrefine criterion=" + enum_name(p.criterion) +
                   " budget_nodes=" + std::to_string(p.budget_nodes) + " rounds=" + std::to_string(p.rounds) +
                   " growth=" + format_number(p.growth);
  if (p.criterion == MdpRefineCriterion::kValue) {  // the other criteria do not look at the starts
    id += " starts=";
    for (const WalkerPoint& x : p.starts)
      for (double v : x) id += format_number(v) + ",";
  }
  SolverParams s = solver;
  s.threads = 0;  // the result does not depend on them
  return id + "\nsolver " + fields_text(s);
}

RefinedMdp refine_mdp(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                      const SimulatorParams& simulator, const MeshSpec& spec, const ActionSet& actions,
                      const SolverParams& solver, const MdpRefineParams& params) {
  if (!(params.growth > 0.0) || !std::isfinite(params.growth))
    throw std::invalid_argument("refine: growth must be > 0, got " + std::to_string(params.growth));
  if (params.rounds < 0) throw std::invalid_argument("refine: rounds must be >= 0");
  MdpRefineCheckpoint* resume = params.resume;
  const detail::Resumption<MdpRefineCheckpoint> resumption(resume, spec);
  RefinedMdp out = resume ? std::move(resume->state) : RefinedMdp{VariableMesh(spec), {}, {}, {}, {}, "", {}};
  VariableMesh& mesh = out.mesh;
  const std::int64_t budget = params.budget_nodes > 0 ? params.budget_nodes : 2 * mesh.num_uniform_nodes();
  if (budget < mesh.num_uniform_nodes())
    throw std::invalid_argument("refine: budget_nodes " + std::to_string(budget) + " is below the " +
                                std::to_string(mesh.num_uniform_nodes()) + " nodes of the uniform mesh");
  const bool by_value = params.criterion == MdpRefineCriterion::kValue;
  if (by_value) {
    bool inside = false;
    for (const WalkerPoint& x : params.starts) inside = inside || mesh.locate(x) >= 0;
    if (!inside) throw std::invalid_argument("refine: criterion value needs a start inside the mesh");
  }
  const CompassGaitOnTerrain walker(model, control, terrain, simulator, actions);
  CentreSteps& centres = out.centres;
  const int max_new = 1 << (mesh.dims() - 1);
  for (int round = static_cast<int>(out.rounds.size());; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    MdpRefineRound r;
    const bool resumed = resumption.start(r, round, out.landings.num_rows());
    r.rows_simulated += build_landings(model, control, terrain, simulator, mesh, actions, out.landings,
                                       params.threads, nullptr, params.sharing);
    if (params.stepped && !resumed) params.stepped(out, r);  // a resumed round is saved already
    out.transitions =
        landing_transitions(model, control, terrain, simulator, mesh, actions, out.landings, params.threads);
    // Over processes one solves and shares its solution (or all take part in a distributed solve):
    // every process then marks and splits from the same values (and the tree is checked to be the same).
    if (params.solve)
      out.solution = params.solve(out.transitions, solver);
    else if (!params.sharing || params.sharing->solves())
      out.solution = value_iteration(out.transitions, solver);
    if (params.sharing) {
      if (!params.solve) params.sharing->share(out.solution);
      params.sharing->agree(refinement_fingerprint(mesh, out.solution.value), "the refined MDP");
    }
    r.nodes = mesh.num_nodes();
    r.leaves = mesh.num_leaves();
    r.solver_iterations = out.solution.iterations;
    const auto finish = [&] {
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.rounds.push_back(r);
      if (params.after_round) params.after_round(out.rounds.back());
    };
    const auto done = [&](const char* why) {
      out.stopped = why;
      finish();
    };
    // A distributed solve that was interrupted returns no solution (on every process alike): the
    // refinement stops in this round, whatever else would have stopped it.
    if (out.solution.value.size() != static_cast<std::size_t>(mesh.num_nodes())) {
      done("interrupted");
      break;
    }
    if (round >= params.rounds) {
      done("rounds");
      break;
    }
    if (mesh.num_nodes() + max_new > budget) {
      done("budget");
      break;
    }
    if (params.interrupted && params.interrupted()) {
      done("interrupted");
      break;
    }
    const MarkedLeaves marked =
        by_value ? mark_by_value(mesh, out.landings, out.transitions, out.solution, walker, solver.gamma,
                                 params.starts, centres, r.centre_steps, params.threads, params.sharing)
                 : mark_leaves(mesh, out.transitions, out.solution, params.criterion);
    r.marked = static_cast<std::int64_t>(marked.leaf.size());
    std::vector<std::size_t> order(marked.leaf.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (marked.score[a] != marked.score[b]) return marked.score[a] > marked.score[b];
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
    finish();
  }
  return out;
}

}  // namespace cgopt
