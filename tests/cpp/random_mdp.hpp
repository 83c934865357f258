#pragma once
// Random sparse MDPs in the Transitions layout and their exact optimum by dense policy iteration:
// the independent reference of the solver tests (in-process and PETSc).

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "cgopt/mdp/transitions.hpp"

namespace cgopt::test_support {

/// A random sparse MDP in the Transitions layout: some rows fall, others have up to five successors.
inline Transitions random_mdp(int nodes, int actions, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Transitions T;
  T.resize(nodes, actions);
  for (std::int64_t r = 0; r < T.num_rows(); ++r) {
    if (u(rng) < 0.2) continue;  // fall row
    double sum = 0.0;
    float w[5];
    for (float& x : w) sum += (x = static_cast<float>(u(rng)));
    for (int v = 0; v < 5; ++v) {
      T.successor[5 * r + v] = static_cast<std::int32_t>(rng() % nodes);
      T.weight[5 * r + v] = static_cast<float>(w[v] / sum);
    }
    T.reward[r] = u(rng);
  }
  return T;
}

/// Exact policy iteration with dense linear solves: an independent reference.
inline Eigen::VectorXd dense_optimum(const Transitions& T, double gamma) {
  const int n = static_cast<int>(T.num_nodes);
  std::vector<int> policy(n, 0);
  Eigen::VectorXd J = Eigen::VectorXd::Zero(n);
  for (int iter = 0; iter < 100; ++iter) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd r(n);
    for (int k = 0; k < n; ++k) {
      const std::int64_t row = T.row(k, policy[k]);
      r[k] = T.reward[row];
      if (T.falls(row)) continue;
      for (int v = 0; v < 5; ++v) A(k, T.successor[5 * row + v]) -= gamma * T.weight[5 * row + v];
    }
    J = A.partialPivLu().solve(r);
    bool changed = false;
    for (int k = 0; k < n; ++k) {
      int best = policy[k];
      double best_q = -1e300;
      for (int a = 0; a < T.num_actions; ++a) {
        const std::int64_t row = T.row(k, a);
        double q = 0.0;
        if (!T.falls(row)) {
          q = T.reward[row];
          for (int v = 0; v < 5; ++v) q += gamma * T.weight[5 * row + v] * J[T.successor[5 * row + v]];
        }
        if (q > best_q + 1e-12) {
          best_q = q;
          best = a;
        }
      }
      if (best != policy[k]) {
        const std::int64_t cur = T.row(k, policy[k]);
        double q_cur = 0.0;
        if (!T.falls(cur)) {
          q_cur = T.reward[cur];
          for (int v = 0; v < 5; ++v) q_cur += gamma * T.weight[5 * cur + v] * J[T.successor[5 * cur + v]];
        }
        if (best_q > q_cur + 1e-12) {
          policy[k] = best;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  return J;
}

}  // namespace cgopt::test_support
