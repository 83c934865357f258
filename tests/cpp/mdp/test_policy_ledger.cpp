// The policy ledger's evaluation (policy_ledger.hpp): a policy's chain evaluated with its own rows'
// rewards is the value iteration's value; a two-node chain has its closed form; bad inputs are
// refused by name; a stochastic chain's ledger re-steps what its merged rows earn.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/mdp/policy_ledger.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/model/rimless_wheel.hpp"

#include "random_mdp.hpp"

using namespace cgopt;

TEST(PolicyLedger, EvaluatingTheOptimalPolicysRowsGivesItsValue) {
  const Transitions T = cgopt::test_support::random_mdp(80, 3, 7);
  SolverParams p;
  p.gamma = 0.9;
  p.tol = 1e-13;
  const Solution s = value_iteration(T, p);
  ASSERT_TRUE(s.converged);
  const Transitions chain = policy_rows(T, s.policy);
  std::vector<double> reward(80);
  for (int k = 0; k < 80; ++k) reward[k] = chain.falls(k) ? 0.0 : chain.reward[k];
  int sweeps = 0;
  const std::vector<double> v = evaluate_chain(chain, reward, p.gamma, 1e-13, &sweeps);
  EXPECT_GT(sweeps, 10);
  for (int k = 0; k < 80; ++k) EXPECT_NEAR(v[k], s.value[k], 1e-10) << "node " << k;
}

TEST(PolicyLedger, ATwoNodeChainHasItsClosedForm) {
  // Node 0 steps to node 1 (weight 0.25) or to itself (0.75); node 1 falls.
  Transitions chain;
  chain.resize(2, 1);
  chain.successor[0] = 1;
  chain.successor[1] = 0;
  chain.weight[0] = 0.25f;
  chain.weight[1] = 0.75f;
  const double g = 0.5;
  const std::vector<double> v = evaluate_chain(chain, {1.0, 3.0}, g, 1e-14);
  // v1 = 3 (it falls after its reward); v0 = 1 + g (0.25 v1 + 0.75 v0).
  EXPECT_DOUBLE_EQ(v[1], 3.0);
  EXPECT_NEAR(v[0], (1.0 + g * 0.25 * 3.0) / (1.0 - g * 0.75), 1e-13);
}

TEST(PolicyLedger, RefusesWhatItCannotEvaluate) {
  const Transitions T = cgopt::test_support::random_mdp(10, 2, 1);
  const Transitions chain = policy_rows(T, std::vector<std::int32_t>(10, 0));
  const std::vector<double> r(10, 1.0);
  EXPECT_THROW(evaluate_chain(T, r, 0.9, 1e-9), std::invalid_argument);  // two actions a node
  EXPECT_THROW(evaluate_chain(chain, std::vector<double>(9, 1.0), 0.9, 1e-9), std::invalid_argument);
  EXPECT_THROW(evaluate_chain(chain, r, 1.0, 1e-9), std::invalid_argument);
  EXPECT_THROW(evaluate_chain(chain, r, 0.9, 0.0), std::invalid_argument);
  EXPECT_THROW(evaluate_chain(chain, r, 0.999999, 1e-15, nullptr, 3), std::runtime_error);
}

TEST(PolicyLedger, ReachableNodesAreClosedAndTheirEvaluationIsTheWholeOnes) {
  // A chain 0 -> {1, 2}, 1 -> 1, 2 falls, 3 -> 0 (3 is not reached from 0); node 4 -> 4.
  Transitions chain;
  chain.resize(5, 1);
  auto set = [&](int k, std::vector<std::pair<int, float>> to) {
    for (std::size_t j = 0; j < to.size(); ++j) {
      chain.successor[5 * k + j] = to[j].first;
      chain.weight[5 * k + j] = to[j].second;
    }
  };
  set(0, {{1, 0.5f}, {2, 0.5f}});
  set(1, {{1, 1.0f}});
  set(3, {{0, 1.0f}});
  set(4, {{4, 0.0f}, {4, 1.0f}});
  EXPECT_EQ(reachable_nodes(chain, {0}), (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(reachable_nodes(chain, {3, 4}), (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
  EXPECT_THROW(reachable_nodes(chain, {5}), std::invalid_argument);
  const std::vector<double> r{1.0, 2.0, 4.0, 8.0, 16.0};
  const std::vector<double> all = evaluate_chain(chain, r, 0.9, 1e-13);
  const std::vector<double> part = evaluate_chain(chain, r, 0.9, 1e-13, nullptr, 1000000, {0, 1, 2});
  for (int k : {0, 1, 2}) EXPECT_NEAR(part[k], all[k], 1e-11) << k;
  EXPECT_EQ(part[3], 0.0);
  EXPECT_NEAR(all[1], 2.0 / (1.0 - 0.9), 1e-10);
}

TEST(PolicyLedger, TheStochasticLedgerReStepsWhatTheMergedRowsEarn) {
  // The rimless wheel on slopes N(-8 deg, 5 deg): its re-stepped distances, averaged over the
  // samples (falls and steps off the mesh earning nothing), summed along the distance-optimal
  // policy's chain, are that policy's value; a passive wheel does no work.
  RimlessWheelParams p;
  p.push_max = 1.0;
  p.push_count = 3;
  const RimlessWheel wheel(p);
  StochasticTerrainParams slopes;
  slopes.mean_slope = -8.0 * kDeg;
  slopes.slope_sd = 5.0 * kDeg;
  slopes.samples = 8;
  const MeshSpec spec = MeshSpec::line(41, 0.0, 4.0);
  const StochasticTransitions T = build_walker_transitions(wheel, terrain_samples(slopes), spec);
  const StochasticMdp mdp = merge_terrain_samples(T);
  const StochasticPolicy best = solve_stochastic_policy(mdp, StochasticObjective::kDistance, 0.9);
  const PolicyLedger ledger = stochastic_policy_ledger(wheel, Mesh(spec), T, mdp, best.policy, 0.9);
  ASSERT_GT(ledger.stepped_nodes, 41);  // several samples a node land
  for (int k = 0; k < 41; ++k) {
    EXPECT_NEAR(ledger.distance[k], best.value[k], 1e-10 * (1.0 + best.value[k])) << "node " << k;
    EXPECT_EQ(ledger.work[k], 0.0);
  }
  // To the fall, the distance is the chain's values of the policy's expected step distance.
  const SparseChain Q = policy_chain(mdp, best.policy);
  std::vector<double> step(41);
  for (int k = 0; k < 41; ++k) step[k] = mdp.distance[k * mdp.num_actions + best.policy[k]];
  const std::vector<double> to_fall = chain_values(Q, step);
  const PolicyLedger whole = stochastic_policy_ledger(wheel, Mesh(spec), T, mdp, best.policy);
  for (int k = 0; k < 41; ++k) EXPECT_NEAR(whole.distance[k], to_fall[k], 1e-9 * (1.0 + to_fall[k]));
  // Inputs that are not each other's are refused.
  EXPECT_THROW(stochastic_policy_ledger(wheel, Mesh(MeshSpec::line(40, 0.0, 4.0)), T, mdp, best.policy),
               std::invalid_argument);
  EXPECT_THROW(stochastic_policy_ledger(wheel, Mesh(spec), T, mdp, std::vector<std::int32_t>(41, 7)),
               std::invalid_argument);
}
