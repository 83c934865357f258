#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/SparseLU>

namespace cgopt {

StochasticMdp merge_terrain_samples(const StochasticTransitions& st) {
  const Transitions& T = st.samples;
  T.require_whole("merge_terrain_samples");
  const int A = st.num_actions, K = st.num_samples();
  if (A < 1 || K < 1 || T.num_actions != A * K)
    throw std::invalid_argument("merge_terrain_samples: samples.num_actions must be num_actions * K");
  StochasticMdp mdp;
  mdp.num_nodes = T.num_nodes;
  mdp.num_actions = A;
  const std::int64_t rows = T.num_nodes * A;
  mdp.fall.assign(rows, 0.0);
  mdp.distance.assign(rows, 0.0);
  std::vector<int> outer(rows + 1, 0);
  std::vector<int> inner;
  std::vector<double> values;
  std::vector<std::pair<int, double>> row;  // (successor, probability) of one merged row
  for (std::int64_t r = 0; r < rows; ++r) {
    row.clear();
    const std::int64_t node = r / A;
    const int a = static_cast<int>(r % A);
    for (int s = 0; s < K; ++s) {
      const double q = st.terrain[s].weight;
      const std::int64_t sr = T.row(node, a * K + s);
      const std::int32_t* succ = &T.successor[kSimplexVertices * sr];
      const float* w = &T.weight[kSimplexVertices * sr];
      double total = 0.0;
      for (int v = 0; v < kSimplexVertices; ++v) total += w[v];
      if (T.falls(sr) || !(total > 0.0)) {
        mdp.fall[r] += q;
        continue;
      }
      mdp.distance[r] += q * T.reward[sr];
      for (int v = 0; v < kSimplexVertices; ++v)
        if (w[v] > 0) row.emplace_back(succ[v], q * w[v] / total);
    }
    std::sort(row.begin(), row.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i > 0 && row[i].first == row[i - 1].first) {
        values.back() += row[i].second;
        continue;
      }
      inner.push_back(row[i].first);
      values.push_back(row[i].second);
    }
    if (inner.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
      throw std::invalid_argument("merge_terrain_samples: more than 2^31 - 1 nonzeros (Eigen's int index)");
    outer[r + 1] = static_cast<int>(inner.size());
  }
  mdp.P = Eigen::Map<const SparseChain>(
      static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(T.num_nodes),
      static_cast<Eigen::Index>(inner.size()), outer.data(), inner.data(), values.data());
  return mdp;
}

namespace {
void check_policy(const StochasticMdp& mdp, const std::vector<std::int32_t>& policy, const char* what) {
  if (static_cast<std::int64_t>(policy.size()) != mdp.num_nodes)
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(mdp.num_nodes) +
                                " actions (one per node), got " + std::to_string(policy.size()));
  for (std::int32_t a : policy)
    if (a < 0 || a >= mdp.num_actions)
      throw std::invalid_argument(std::string(what) + ": actions must lie in [0, " +
                                  std::to_string(mdp.num_actions) + "), got " + std::to_string(a));
}
}  // namespace

SparseChain policy_chain(const StochasticMdp& mdp, const std::vector<std::int32_t>& policy) {
  check_policy(mdp, policy, "policy");
  SparseChain Q(mdp.num_nodes, mdp.num_nodes);
  std::vector<int> nnz(mdp.num_nodes);
  for (std::int64_t n = 0; n < mdp.num_nodes; ++n)
    nnz[n] = static_cast<int>(mdp.P.outerIndexPtr()[n * mdp.num_actions + policy[n] + 1] -
                              mdp.P.outerIndexPtr()[n * mdp.num_actions + policy[n]]);
  Q.reserve(nnz);
  for (std::int64_t n = 0; n < mdp.num_nodes; ++n)
    for (SparseChain::InnerIterator it(mdp.P, n * mdp.num_actions + policy[n]); it; ++it)
      Q.insert(n, it.col()) = it.value();
  Q.makeCompressed();
  return Q;
}

StochasticPolicy solve_stochastic_policy(const StochasticMdp& mdp, StochasticObjective objective,
                                         double gamma, const std::vector<std::int32_t>& initial,
                                         int max_iterations) {
  if (!(gamma > 0.0 && gamma <= 1.0))
    throw std::invalid_argument("solve_stochastic_policy: gamma must lie in (0, 1], got " +
                                std::to_string(gamma));
  const std::int64_t N = mdp.num_nodes;
  const int A = mdp.num_actions;
  const auto reward = [&](std::int64_t n, int a) {
    return objective == StochasticObjective::kDistance ? mdp.distance[n * A + a] : 1.0;
  };
  StochasticPolicy out;
  if (initial.empty()) {
    out.policy.assign(N, 0);
    for (std::int64_t n = 0; n < N; ++n)
      for (int a = 1; a < A; ++a)
        if (reward(n, a) > reward(n, out.policy[n])) out.policy[n] = a;
  } else {
    check_policy(mdp, initial, "initial policy");
    out.policy = initial;
  }
  Eigen::SparseMatrix<double> identity(N, N);
  identity.setIdentity();
  for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
    const Eigen::SparseMatrix<double> M =
        identity - gamma * Eigen::SparseMatrix<double>(policy_chain(mdp, out.policy));
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(M);
    Eigen::VectorXd r(N);
    for (std::int64_t n = 0; n < N; ++n) r[n] = reward(n, out.policy[n]);
    const Eigen::VectorXd v = lu.info() == Eigen::Success ? Eigen::VectorXd(lu.solve(r)) : Eigen::VectorXd();
    if (lu.info() != Eigen::Success || !v.allFinite())
      throw std::domain_error(
          "solve_stochastic_policy: a policy's chain has nodes that never fall; use gamma < 1");
    const Eigen::VectorXd Pv = mdp.P * v;
    const double tol = 1e-10 * std::max(1.0, v.cwiseAbs().maxCoeff());
    bool improved = false;
    for (std::int64_t n = 0; n < N; ++n) {
      int best = 0;
      double q_best = reward(n, 0) + gamma * Pv[n * A];
      for (int a = 1; a < A; ++a) {
        const double q = reward(n, a) + gamma * Pv[n * A + a];
        if (q > q_best) q_best = q, best = a;
      }
      const double q_now = reward(n, out.policy[n]) + gamma * Pv[n * A + out.policy[n]];
      if (q_best > q_now + tol) out.policy[n] = best, improved = true;
    }
    if (!improved) {
      out.value.assign(v.data(), v.data() + N);
      return out;
    }
  }
  throw std::runtime_error("solve_stochastic_policy: no convergence in " + std::to_string(max_iterations) +
                           " policy iterations");
}

}  // namespace cgopt
