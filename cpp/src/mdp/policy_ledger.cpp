#include "cgopt/mdp/policy_ledger.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <omp.h>

namespace cgopt {

std::vector<double> evaluate_chain(const Transitions& chain, const std::vector<double>& reward, double gamma,
                                   double tol, int* sweeps, int max_sweeps) {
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
  std::vector<double> v(reward), next(static_cast<std::size_t>(N));
  for (int sweep = 1; sweep <= max_sweeps; ++sweep) {
    double residual = 0.0;
#pragma omp parallel for reduction(max : residual) schedule(static)
    for (std::int64_t k = 0; k < N; ++k) {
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

PolicyLedger policy_ledger(const Walker& walker, const Mesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol, int threads) {
  T.require_whole("policy_ledger");
  if (T.num_nodes != mesh.num_nodes() || T.num_actions != walker.num_actions())
    throw std::invalid_argument("policy_ledger: transitions of " + std::to_string(T.num_nodes) + " nodes x " +
                                std::to_string(T.num_actions) + " actions for a mesh of " +
                                std::to_string(mesh.num_nodes()) + " nodes and a walker of " +
                                std::to_string(walker.num_actions()) + " actions");
  const Transitions chain = policy_rows(T, policy);  // checks the policy
  const std::int64_t N = T.num_nodes;
  std::vector<double> distance(static_cast<std::size_t>(N), 0.0), work(static_cast<std::size_t>(N), 0.0);
  const int t = threads > 0 ? threads : omp_get_max_threads();
  std::vector<std::unique_ptr<WalkerWorkspace>> pool;
  for (int i = 0; i < t; ++i) pool.push_back(walker.make_workspace());
#pragma omp parallel for schedule(dynamic, 16) num_threads(t)
  for (std::int64_t k = 0; k < N; ++k) {
    if (chain.falls(k)) continue;  // a fall (or a step off the mesh) earns nothing
    WalkerWorkspace* workspace = pool[static_cast<std::size_t>(omp_get_thread_num())].get();
    const WalkerStep s =
        walker.step_in(workspace, mesh.node_point(k), policy[static_cast<std::size_t>(k)], 0.0);
    distance[static_cast<std::size_t>(k)] = s.distance;
    work[static_cast<std::size_t>(k)] = s.work;
  }
  PolicyLedger ledger;
  int sweeps_d = 0, sweeps_w = 0;
  ledger.distance = evaluate_chain(chain, distance, gamma, tol, &sweeps_d);
  ledger.work = evaluate_chain(chain, work, gamma, tol, &sweeps_w);
  ledger.sweeps = std::max(sweeps_d, sweeps_w);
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
