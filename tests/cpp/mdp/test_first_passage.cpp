// The merged stochastic MDP, its policy iteration, and first passage to the fall: chains with
// known answers, and the spectrum against dense eigenvalues.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"

using namespace cgopt;

namespace {
SparseChain sparse(const Eigen::MatrixXd& dense) { return dense.sparseView(); }

/// A random substochastic n x n chain with `per_row` successors per row and fall probability p_i
/// growing with i.
Eigen::MatrixXd random_chain(int n, int per_row, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> col(0, n - 1);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < per_row; ++k) Q(i, col(rng)) += u(rng);
    Q.row(i) *= (1.0 - 0.01 - 0.2 * i / n) / Q.row(i).sum();
  }
  return Q;
}

/// A hand-made StochasticTransitions: `rows[node][column]` = (successor or kFall, reward), each a
/// whole-weight successor; `weights` the K sample probabilities.
StochasticTransitions hand_made(const std::vector<std::vector<std::pair<int, double>>>& rows,
                                const std::vector<double>& weights, int actions) {
  StochasticTransitions st;
  st.num_actions = actions;
  for (double w : weights) st.terrain.push_back({0.0, w});
  st.samples.resize(static_cast<std::int64_t>(rows.size()), actions * static_cast<int>(weights.size()));
  for (std::size_t n = 0; n < rows.size(); ++n)
    for (std::size_t c = 0; c < rows[n].size(); ++c) {
      const std::int64_t r = st.samples.row(static_cast<std::int64_t>(n), static_cast<int>(c));
      if (rows[n][c].first == kFall) continue;  // resize() made every row a fall
      st.samples.successor[kSimplexVertices * r] = rows[n][c].first;
      for (int v = 1; v < kSimplexVertices; ++v)
        st.samples.successor[kSimplexVertices * r + v] = rows[n][c].first;
      st.samples.weight[kSimplexVertices * r] = 0.75f;  // split over two slots: merged back
      st.samples.weight[kSimplexVertices * r + 1] = 0.25f;
      st.samples.reward[r] = rows[n][c].second;
    }
  return st;
}
}  // namespace

TEST(FirstPassage, UniformLeakChainHasMfptOneOverP) {
  // Every node falls with probability p: the time to fall is geometric, E = 1 / p exactly.
  const double p = 0.05;
  Eigen::MatrixXd Q = random_chain(6, 6, 3);
  for (int i = 0; i < 6; ++i) Q.row(i) *= (1 - p) / Q.row(i).sum();
  for (double m : mfpt_per_state(sparse(Q))) EXPECT_NEAR(m, 1 / p, 1e-12 / p);
  const ChainSpectrum s = chain_spectrum(sparse(Q));
  EXPECT_NEAR(s.lambda2, 1 - p, 1e-12);
  EXPECT_NEAR(s.mfpt(), 1 / p, 1e-9);
}

TEST(FirstPassage, TwoStateChainMatchesTheClosedForm) {
  // I - Q = [[0.5, -0.3], [-0.2, 0.4]], det 0.14: m = (0.7, 0.7) / 0.14 = (5, 5); eigenvalues 0.8, 0.3.
  Eigen::MatrixXd Q(2, 2);
  Q << 0.5, 0.3, 0.2, 0.6;
  const std::vector<double> m = mfpt_per_state(sparse(Q));
  EXPECT_NEAR(m[0], 5.0, 1e-13);
  EXPECT_NEAR(m[1], 5.0, 1e-13);
  const ChainSpectrum s = chain_spectrum(sparse(Q));
  EXPECT_NEAR(s.lambda2, 0.8, 1e-14);
  EXPECT_NEAR(s.lambda3, 0.3, 1e-12);
  // The QSD: the left eigenvector of 0.8, (2, 3) / 5.
  EXPECT_NEAR(s.qsd[0], 0.4, 1e-11);
  EXPECT_NEAR(s.qsd[1], 0.6, 1e-11);
  EXPECT_NEAR(s.qsd[0] * m[0] + s.qsd[1] * m[1], s.mfpt(), 1e-12);
  EXPECT_NEAR(s.mixing_time(), 1 / std::log(0.8 / 0.3), 1e-11);
}

TEST(FirstPassage, ChainValuesSumTheRewardsToTheFall) {
  // The two-state chain above with rewards r = (1, 2): (I - Q) v = r, v = (0.4 + 0.6, 0.2 + 1.0) / 0.14.
  Eigen::MatrixXd Q(2, 2);
  Q << 0.5, 0.3, 0.2, 0.6;
  const std::vector<double> v = chain_values(sparse(Q), {1.0, 2.0});
  EXPECT_NEAR(v[0], 1.0 / 0.14, 1e-12);
  EXPECT_NEAR(v[1], 1.2 / 0.14, 1e-12);
  // Discounted: (I - 0.5 Q) v = r.
  const std::vector<double> d = chain_values(sparse(Q), {1.0, 2.0}, 0.5);
  const Eigen::Vector2d want = (Eigen::Matrix2d::Identity() - 0.5 * Q).inverse() * Eigen::Vector2d(1.0, 2.0);
  EXPECT_NEAR(d[0], want[0], 1e-13);
  EXPECT_NEAR(d[1], want[1], 1e-13);
  // Rewards of one are the MFPT, bit for bit, on a random chain too.
  const SparseChain R = sparse(random_chain(40, 5, 11));
  EXPECT_EQ(chain_values(R, std::vector<double>(40, 1.0)), mfpt_per_state(R));
  // No reward, no value, with either solver (the Krylov solvers' residual is relative to r).
  EXPECT_EQ(chain_values(R, std::vector<double>(40, 0.0), 1.0, ChainSolver::kIterative),
            std::vector<double>(40, 0.0));
  EXPECT_THROW(chain_values(R, std::vector<double>(39, 1.0)), std::invalid_argument);
  EXPECT_THROW(chain_values(R, std::vector<double>(40, NAN)), std::invalid_argument);
  Eigen::MatrixXd closed(2, 2);
  closed << 0.0, 1.0, 1.0, 0.0;
  EXPECT_THROW(chain_values(sparse(closed), {1.0, 1.0}), std::domain_error);
}

TEST(FirstPassage, SpectrumMatchesDenseEigenvaluesOnRandomChains) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Eigen::MatrixXd Q = random_chain(60, 4, seed);
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(Q).eigenvalues();
    std::vector<double> mod;
    for (Eigen::Index i = 0; i < ev.size(); ++i) mod.push_back(std::abs(ev[i]));
    std::sort(mod.rbegin(), mod.rend());
    const ChainSpectrum s = chain_spectrum(sparse(Q));
    EXPECT_NEAR(s.lambda2, mod[0], 1e-12 * mod[0]) << "seed " << seed;
    // |lambda_3| from the growth rate: to 1e-3 even where it is a complex pair.
    EXPECT_NEAR(s.lambda3, mod[1], 1e-3 * mod[1]) << "seed " << seed;
    // MFPT = 1 / (1 - lambda_2) = qsd . m.
    const std::vector<double> m = mfpt_per_state(sparse(Q));
    double qsd_m = 0.0, total = 0.0;
    for (int i = 0; i < 60; ++i) {
      EXPECT_GE(s.qsd[i], 0.0);
      qsd_m += s.qsd[i] * m[i];
      total += s.qsd[i];
    }
    EXPECT_NEAR(total, 1.0, 1e-12);
    EXPECT_NEAR(qsd_m, s.mfpt(), 1e-9 * s.mfpt());
  }
}

TEST(FirstPassage, SlowInverseIterationStillConverges) {
  // Rate (1 - 0.5) / (1 - 0.4) = 0.83 per iteration, and 0.99 for the second chain.
  for (double other : {0.4, 0.495}) {
    Eigen::MatrixXd Q(2, 2);
    Q << 0.5, 0.0, 0.0, other;
    const ChainSpectrum s = chain_spectrum(sparse(Q));
    EXPECT_NEAR(s.lambda2, 0.5, 1e-12);
    EXPECT_NEAR(s.qsd[0], 1.0, 1e-10);
    EXPECT_NEAR(s.lambda3, other, 1e-12);
    EXPECT_LE(s.residual, 1e-12);
  }
}

TEST(FirstPassage, TheAnalysisBundlesMfptSpectrumAndFalls) {
  Eigen::MatrixXd Q(2, 2);
  Q << 0.5, 0.3, 0.2, 0.6;
  const ChainAnalysis a = analyse_chain(sparse(Q));
  EXPECT_NEAR(a.fall[0], 0.2, 1e-15);
  EXPECT_NEAR(a.fall[1], 0.2, 1e-15);
  EXPECT_NEAR(a.mfpt_qsd(), a.spectrum.mfpt(), 1e-11);
  EXPECT_NEAR(a.fall_probability_qsd(), 1 - a.spectrum.lambda2, 1e-12);
  EXPECT_NEAR(a.mfpt_max(), 5.0, 1e-13);
}

TEST(FirstPassage, AChainThatNeverFallsIsRefusedUnlessDiscounted) {
  Eigen::MatrixXd Q(2, 2);
  Q << 0.0, 1.0, 1.0, 0.0;
  EXPECT_THROW(mfpt_per_state(sparse(Q)), std::domain_error);
  for (double m : mfpt_per_state(sparse(Q), 0.9)) EXPECT_NEAR(m, 10.0, 1e-12);
  // lambda_2 = 1 (and the shift moves off the singular point); lambda_3 = |-1|.
  const ChainSpectrum s = chain_spectrum(sparse(Q));
  EXPECT_NEAR(s.lambda2, 1.0, 1e-12);
  EXPECT_NEAR(s.lambda3, 1.0, 1e-12);  // the other eigenvalue, -1
  EXPECT_TRUE(std::isinf(s.mfpt()));
  EXPECT_TRUE(std::isinf(s.mixing_time()));
  Eigen::MatrixXd bad(2, 2);
  bad << 0.7, 0.6, 0.0, 0.0;
  EXPECT_THROW(mfpt_per_state(sparse(bad)), std::invalid_argument);
  EXPECT_THROW(chain_spectrum(sparse(-bad)), std::invalid_argument);
  EXPECT_THROW(mfpt_per_state(SparseChain(2, 3)), std::invalid_argument);
}

TEST(StochasticMdp, MergedRowsMixTheSamplesAndSumToOne) {
  // Node 0: action 0 stays with sample 0 (p 0.9) and falls with sample 1 (p 0.1); action 1 goes to
  // node 1 under both. Node 1: both actions stay, or fall under sample 1.
  const StochasticTransitions st =
      hand_made({{{0, 0.5}, {kFall, 0.0}, {1, 0.3}, {1, 0.2}}, {{1, 0.4}, {1, 0.4}, {1, 0.1}, {kFall, 0.0}}},
                {0.9, 0.1}, 2);
  const StochasticMdp mdp = merge_terrain_samples(st);
  ASSERT_EQ(mdp.P.rows(), 4);
  ASSERT_EQ(mdp.P.cols(), 2);
  EXPECT_NEAR(mdp.P.coeff(0, 0), 0.9, 1e-15);
  EXPECT_NEAR(mdp.fall[0], 0.1, 1e-15);
  EXPECT_NEAR(mdp.distance[0], 0.45, 1e-15);
  EXPECT_NEAR(mdp.P.coeff(1, 1), 1.0, 1e-15);  // two slots and two samples merged into one entry
  EXPECT_EQ(mdp.P.outerIndexPtr()[2] - mdp.P.outerIndexPtr()[1], 1);
  EXPECT_NEAR(mdp.distance[1], 0.29, 1e-15);
  EXPECT_NEAR(mdp.P.coeff(3, 1) + mdp.fall[3], 1.0, 1e-15);
  const SparseChain Q = policy_chain(mdp, {1, 0});
  EXPECT_NEAR(Q.coeff(0, 1), 1.0, 1e-15);
  EXPECT_NEAR(Q.coeff(1, 1), 1.0, 1e-15);
  EXPECT_THROW(policy_chain(mdp, {1}), std::invalid_argument);
  EXPECT_THROW(policy_chain(mdp, {2, 0}), std::invalid_argument);
}

TEST(StochasticMdp, PolicyIterationFindsTheClosedFormOptimum) {
  // One node. Action 0: distance 1 or a fall (p 0.5 each): expected 0.5. Action 1: distance 0.1,
  // falls with probability 0.02. Distance, gamma 0.9: J0 = 0.5 / (1 - 0.45) = 0.91 >
  // J1 = 0.1 / (1 - 0.882) = 0.85. Steps, gamma 1: MFPT 2 against 50.
  const StochasticTransitions st = hand_made({{{0, 1.0}, {kFall, 0.0}, {0, 0.1}, {0, 0.1}}}, {0.5, 0.5}, 2);
  StochasticMdp mdp = merge_terrain_samples(st);
  // Action 1's row: stays with probability 0.98.
  mdp.P.coeffRef(1, 0) = 0.98;
  mdp.fall[1] = 0.02;
  const StochasticPolicy d = solve_stochastic_policy(mdp, StochasticObjective::kDistance, 0.9);
  EXPECT_EQ(d.policy[0], 0);
  EXPECT_NEAR(d.value[0], 0.5 / (1 - 0.45), 1e-12);
  const StochasticPolicy s = solve_stochastic_policy(mdp, StochasticObjective::kSteps, 1.0, d.policy);
  EXPECT_EQ(s.policy[0], 1);
  EXPECT_NEAR(s.value[0], 50.0, 1e-10);
  EXPECT_EQ(s.iterations, 2);
  // A policy whose chain never falls cannot be evaluated at gamma = 1.
  mdp.P.coeffRef(1, 0) = 1.0;
  EXPECT_THROW(solve_stochastic_policy(mdp, StochasticObjective::kSteps, 1.0, {1}), std::domain_error);
  EXPECT_THROW(solve_stochastic_policy(mdp, StochasticObjective::kSteps, 1.5), std::invalid_argument);
}
