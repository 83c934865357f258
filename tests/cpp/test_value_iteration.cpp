// Value iteration against an independent dense solver (exact policy iteration), and the walking set.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cgopt/value_iteration.hpp"

using namespace cgopt;

namespace {
/// A random sparse MDP in the Transitions layout: some rows fall, others have up to five successors.
Transitions random_mdp(int nodes, int actions, unsigned seed) {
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
Eigen::VectorXd dense_optimum(const Transitions& T, double gamma) {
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
}  // namespace

class SolverMethods : public ::testing::TestWithParam<SolverMethod> {};

TEST_P(SolverMethods, MatchTheDenseReference) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Transitions T = random_mdp(60, 4, seed);
    SolverParams p;
    p.gamma = 0.95;
    p.tol = 1e-12;
    p.method = GetParam();
    const Solution s = value_iteration(T, p);
    ASSERT_TRUE(s.converged);
    const Eigen::VectorXd ref = dense_optimum(T, p.gamma);
    for (int k = 0; k < 60; ++k) EXPECT_NEAR(s.value[k], ref[k], 1e-9) << "node " << k;
    // The policy is greedy: its own evaluation reproduces the value.
    for (int k = 0; k < 60; ++k) {
      const std::int64_t row = T.row(k, s.policy[k]);
      double q = 0.0;
      if (!T.falls(row)) {
        q = T.reward[row];
        for (int v = 0; v < 5; ++v) q += p.gamma * T.weight[5 * row + v] * s.value[T.successor[5 * row + v]];
      }
      EXPECT_NEAR(q, s.value[k], 1e-9);
    }
    // Residuals shrink.
    EXPECT_LT(s.residuals.back(), s.residuals.front());
  }
}

INSTANTIATE_TEST_SUITE_P(All, SolverMethods,
                         ::testing::Values(SolverMethod::kJacobi, SolverMethod::kGaussSeidel,
                                           SolverMethod::kModifiedPolicyIteration),
                         [](const auto& info) { return to_string(info.param); });

TEST(ValueIteration, JacobiIsIdenticalForAnyNumberOfThreads) {
  const Transitions T = random_mdp(500, 3, 9);
  for (SolverMethod m : {SolverMethod::kJacobi, SolverMethod::kModifiedPolicyIteration}) {
    SolverParams p;
    p.method = m;
    p.threads = 1;
    const Solution a = value_iteration(T, p);
    p.threads = 2;
    const Solution b = value_iteration(T, p);
    EXPECT_EQ(a.value, b.value);
    EXPECT_EQ(a.policy, b.policy);
  }
}

TEST(ValueIteration, TiesGoToTheLowestAction) {
  Transitions T;
  T.resize(1, 3);
  for (int a = 0; a < 3; ++a) {
    T.successor[5 * a] = 0;
    T.weight[5 * a] = 1.0f;
    T.reward[a] = a == 0 ? 0.5 : 1.0;  // actions 1 and 2 tie
  }
  const Solution s = value_iteration(T, {});
  EXPECT_EQ(s.policy[0], 1);
  EXPECT_NEAR(s.value[0], 1.0 / (1.0 - 0.99), 1e-3);
}

TEST(ValueIteration, FallIsAbsorbingWithZeroValue) {
  Transitions T;
  T.resize(2, 1);  // node 0 steps to node 1 earning 1; node 1 falls
  T.successor[0] = 1;
  T.weight[0] = 1.0f;
  T.reward[0] = 1.0;
  const Solution s = value_iteration(T, {});
  EXPECT_DOUBLE_EQ(s.value[1], 0.0);
  EXPECT_DOUBLE_EQ(s.value[0], 1.0);
}

TEST(WalkingSet, KeepsExactlyTheNodesThatNeverReachAFall) {
  // 0 -> 1 -> 0 cycle (walks forever); 2 -> {0, 3} with 3 falling; 4 -> 4 self-loop.
  Transitions T;
  T.resize(5, 1);
  auto link = [&](int from, std::vector<std::pair<int, float>> to) {
    for (std::size_t v = 0; v < to.size(); ++v) {
      T.successor[5 * from + v] = to[v].first;
      T.weight[5 * from + v] = to[v].second;
    }
    T.reward[from] = 0.5;
  };
  link(0, {{1, 1.0f}});
  link(1, {{0, 1.0f}});
  link(2, {{0, 0.9f}, {3, 0.1f}});
  link(4, {{4, 1.0f}, {3, 0.0f}});  // a zero weight does not count
  const std::vector<bool> in = walking_set(T, {0, 0, 0, 0, 0}, WalkingRule::kAllSuccessors);
  EXPECT_EQ(in, (std::vector<bool>{true, true, false, false, true}));
  // Following the most likely successor, node 2 goes to 0 and walks on.
  EXPECT_EQ(walking_set(T, {0, 0, 0, 0, 0}, WalkingRule::kMostLikely),
            (std::vector<bool>{true, true, true, false, true}));
}
