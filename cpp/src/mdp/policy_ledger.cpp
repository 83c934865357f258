#include "cgopt/mdp/policy_ledger.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <omp.h>

#include "cgopt/mdp/stochastic/walker_chain.hpp"

namespace cgopt {

std::vector<double> evaluate_chain(const Transitions& chain, const std::vector<double>& reward, double gamma,
                                   double tol, int* sweeps, int max_sweeps,
                                   const std::vector<std::int64_t>& nodes) {
  chain.require_whole("evaluate_chain");
  if (chain.num_actions != 1)
    throw std::invalid_argument("evaluate_chain: a policy's chain has one row per node, not " +
                                std::to_string(chain.num_actions));
  const std::int64_t N = chain.num_nodes;
  if (static_cast<std::int64_t>(reward.size()) != N)
    throw std::invalid_argument("evaluate_chain: " + std::to_string(reward.size()) + " rewards for " +
                                std::to_string(N) + " nodes");
  if (!(gamma > 0.0 && gamma < 1.0))
    throw std::invalid_argument("evaluate_chain: gamma must lie in (0, 1), got " + std::to_string(gamma));
  if (!(tol > 0.0)) throw std::invalid_argument("evaluate_chain: tol must be > 0");
  const bool all = nodes.empty();
  const auto count = static_cast<std::int64_t>(all ? N : static_cast<std::int64_t>(nodes.size()));
  std::vector<double> v(static_cast<std::size_t>(N), 0.0);
  for (std::int64_t i = 0; i < count; ++i) {
    const std::int64_t k = all ? i : nodes[static_cast<std::size_t>(i)];
    v[static_cast<std::size_t>(k)] = reward[static_cast<std::size_t>(k)];
  }
  std::vector<double> next(v);
  for (int sweep = 1; sweep <= max_sweeps; ++sweep) {
    double residual = 0.0;
    // A sweep of a small chain is cheaper than waking the threads (and than their barrier when
    // the cores are shared).
#pragma omp parallel for reduction(max : residual) schedule(static) if (count >= 16384)
    for (std::int64_t i = 0; i < count; ++i) {
      const std::int64_t k = all ? i : nodes[static_cast<std::size_t>(i)];
      double x = reward[static_cast<std::size_t>(k)];
      if (!chain.falls(k)) {
        double sum = 0.0;
        for (int j = 0; j < kSimplexVertices; ++j)
          sum += chain.weight[kSimplexVertices * k + j] * v[chain.successor[kSimplexVertices * k + j]];
        x += gamma * sum;
      }
      next[static_cast<std::size_t>(k)] = x;
      residual = std::max(residual, std::abs(x - v[static_cast<std::size_t>(k)]));
    }
    v.swap(next);
    if (residual <= tol) {
      if (sweeps) *sweeps = sweep;
      return v;
    }
  }
  throw std::runtime_error("evaluate_chain: no convergence in " + std::to_string(max_sweeps) + " sweeps");
}

std::vector<std::int64_t> reachable_nodes(const Transitions& chain, const std::vector<std::int64_t>& from) {
  const std::int64_t N = chain.num_nodes;
  std::vector<char> seen(static_cast<std::size_t>(N), 0);
  std::vector<std::int64_t> stack;
  for (std::int64_t k : from) {
    if (k < 0 || k >= N)
      throw std::invalid_argument("reachable_nodes: node " + std::to_string(k) + " is not in [0, " +
                                  std::to_string(N) + ")");
    if (!seen[static_cast<std::size_t>(k)]) {
      seen[static_cast<std::size_t>(k)] = 1;
      stack.push_back(k);
    }
  }
  while (!stack.empty()) {
    const std::int64_t k = stack.back();
    stack.pop_back();
    if (chain.falls(chain.row(k, 0))) continue;
    for (int j = 0; j < kSimplexVertices; ++j) {
      const std::int64_t r = kSimplexVertices * chain.row(k, 0) + j;
      const std::int64_t n = chain.successor[static_cast<std::size_t>(r)];
      if (chain.weight[static_cast<std::size_t>(r)] > 0.0f && !seen[static_cast<std::size_t>(n)]) {
        seen[static_cast<std::size_t>(n)] = 1;
        stack.push_back(n);
      }
    }
  }
  std::vector<std::int64_t> out;
  for (std::int64_t k = 0; k < N; ++k)
    if (seen[static_cast<std::size_t>(k)]) out.push_back(k);
  return out;
}

namespace {

/// Each node's policy step, averaged over the terrain samples with their weights: its distance
/// and positive work (`nodes` only if given, the others 0). A sample whose row does not land
/// (lands(k, s) false: a fall, or a step off the mesh) earns nothing, as in the chain.
struct PolicySteps {
  std::vector<double> distance, work;
  std::int64_t stepped = 0;  ///< walker steps simulated
};

/// MeshT: a uniform Mesh or a VariableMesh (num_nodes, node_point).
template <class MeshT, class Lands>
PolicySteps step_policy(const Walker& walker, const MeshT& mesh, const std::vector<TerrainSample>& samples,
                        const std::vector<std::int32_t>& policy, const std::vector<std::int64_t>& nodes,
                        int threads, const Lands& lands) {
  const std::int64_t N = mesh.num_nodes();
  const auto count = static_cast<std::int64_t>(nodes.empty() ? N : static_cast<std::int64_t>(nodes.size()));
  PolicySteps out;
  out.distance.assign(static_cast<std::size_t>(N), 0.0);
  out.work.assign(static_cast<std::size_t>(N), 0.0);
  const int t = threads > 0 ? threads : omp_get_max_threads();
  std::vector<std::unique_ptr<WalkerWorkspace>> pool;
  for (int i = 0; i < t; ++i) pool.push_back(walker.make_workspace());
  const int K = static_cast<int>(samples.size());
  std::int64_t stepped = 0;
#pragma omp parallel for schedule(dynamic, 16) num_threads(t) reduction(+ : stepped)
  for (std::int64_t i = 0; i < count; ++i) {
    const std::int64_t k = nodes.empty() ? i : nodes[static_cast<std::size_t>(i)];
    WalkerWorkspace* workspace = pool[static_cast<std::size_t>(omp_get_thread_num())].get();
    double distance = 0.0, work = 0.0;
    for (int s = 0; s < K; ++s) {
      if (!lands(k, s)) continue;
      const WalkerStep step =
          walker.step_in(workspace, mesh.node_point(k), policy[static_cast<std::size_t>(k)],
                         samples[static_cast<std::size_t>(s)].value);
      distance += samples[static_cast<std::size_t>(s)].weight * step.distance;
      work += samples[static_cast<std::size_t>(s)].weight * step.work;
      ++stepped;
    }
    out.distance[static_cast<std::size_t>(k)] = distance;
    out.work[static_cast<std::size_t>(k)] = work;
  }
  out.stepped = stepped;
  return out;
}

template <class MeshT>
void check_ledger_inputs(const Walker& walker, const MeshT& mesh, const Transitions& T,
                         int columns_per_action, const char* who) {
  T.require_whole(who);
  if (T.num_nodes != mesh.num_nodes() || T.num_actions != walker.num_actions() * columns_per_action)
    throw std::invalid_argument(std::string(who) + ": transitions of " + std::to_string(T.num_nodes) +
                                " nodes x " + std::to_string(T.num_actions) + " columns for a mesh of " +
                                std::to_string(mesh.num_nodes()) + " nodes and a walker of " +
                                std::to_string(walker.num_actions()) + " actions x " +
                                std::to_string(columns_per_action) + " terrain samples");
}

template <class MeshT>
PolicyLedger deterministic_ledger(const Walker& walker, const MeshT& mesh, const Transitions& T,
                                  const std::vector<std::int32_t>& policy, double gamma, double tol,
                                  int threads, const std::vector<std::int64_t>& from) {
  check_ledger_inputs(walker, mesh, T, 1, "policy_ledger");
  const Transitions chain = policy_rows(T, policy);  // checks the policy
  std::vector<std::int64_t> nodes;
  if (!from.empty()) nodes = reachable_nodes(chain, from);
  // A deterministic walker's one sample; a fall (or a step off the mesh) earns nothing.
  const PolicySteps steps = step_policy(walker, mesh, deterministic_walker_samples(), policy, nodes, threads,
                                        [&](std::int64_t k, int) { return !chain.falls(k); });
  PolicyLedger ledger;
  int sweeps_d = 0, sweeps_w = 0;
  ledger.distance = evaluate_chain(chain, steps.distance, gamma, tol, &sweeps_d, 1000000, nodes);
  ledger.work = evaluate_chain(chain, steps.work, gamma, tol, &sweeps_w, 1000000, nodes);
  ledger.sweeps = std::max(sweeps_d, sweeps_w);
  ledger.stepped_nodes = steps.stepped;
  return ledger;
}

}  // namespace

PolicyLedger policy_ledger(const Walker& walker, const Mesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol, int threads,
                           const std::vector<std::int64_t>& from) {
  return deterministic_ledger(walker, mesh, T, policy, gamma, tol, threads, from);
}

PolicyLedger policy_ledger(const Walker& walker, const VariableMesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol, int threads,
                           const std::vector<std::int64_t>& from) {
  return deterministic_ledger(walker, mesh, T, policy, gamma, tol, threads, from);
}

PolicyLedger stochastic_policy_ledger(const Walker& walker, const Mesh& mesh, const StochasticTransitions& T,
                                      const StochasticMdp& mdp, const std::vector<std::int32_t>& policy,
                                      double gamma, ChainSolver solver, int threads) {
  const int K = T.num_samples();
  if (K < 1 || T.num_actions != walker.num_actions())
    throw std::invalid_argument("stochastic_policy_ledger: transitions of " + std::to_string(T.num_actions) +
                                " actions x " + std::to_string(K) + " samples for a walker of " +
                                std::to_string(walker.num_actions()) + " actions");
  check_ledger_inputs(walker, mesh, T.samples, K, "stochastic_policy_ledger");
  if (mdp.num_nodes != T.samples.num_nodes || mdp.num_actions != T.num_actions)
    throw std::invalid_argument("stochastic_policy_ledger: the merged MDP is not these transitions' (" +
                                std::to_string(mdp.num_nodes) + " nodes x " +
                                std::to_string(mdp.num_actions) + " actions)");
  const SparseChain Q = policy_chain(mdp, policy);  // checks the policy
  const Transitions& rows = T.samples;
  // A sample row lands as merge_terrain_samples counts it: not a fall, with weights to share.
  const auto lands = [&](std::int64_t k, int s) {
    const std::int64_t r = rows.row(k, policy[static_cast<std::size_t>(k)] * K + s);
    if (rows.falls(r)) return false;
    double total = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v) total += rows.weight[kSimplexVertices * r + v];
    return total > 0.0;
  };
  const PolicySteps steps = step_policy(walker, mesh, T.terrain, policy, {}, threads, lands);
  PolicyLedger ledger;
  ledger.distance = chain_values(Q, steps.distance, gamma, solver);
  ledger.work = chain_values(Q, steps.work, gamma, solver);
  ledger.stepped_nodes = steps.stepped;
  return ledger;
}

ControlParams control_measuring_work(ControlParams control) {
  control.objective = Objective::kCostOfTransport;
  return control;
}

LedgerPrediction predict_at(const PolicyLedger& ledger, const Barycentric& b, const ModelParams& model) {
  LedgerPrediction p;
  for (int j = 0; j < kSimplexVertices; ++j) {
    p.distance += b.weight[j] * ledger.distance[static_cast<std::size_t>(b.node[j])];
    p.work += b.weight[j] * ledger.work[static_cast<std::size_t>(b.node[j])];
  }
  p.cost_of_transport = p.distance > 0.0 ? p.work / (model.total_mass() * model.g * p.distance)
                                         : std::numeric_limits<double>::quiet_NaN();
  return p;
}

}  // namespace cgopt
