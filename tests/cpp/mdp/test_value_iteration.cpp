// Value iteration against an independent dense solver (exact policy iteration), and the walking set.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cgopt/mdp/value_iteration.hpp"

#include "random_mdp.hpp"

using namespace cgopt;

using cgopt::test_support::dense_optimum;
using cgopt::test_support::random_mdp;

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
