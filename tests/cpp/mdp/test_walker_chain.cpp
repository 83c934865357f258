// The rimless wheel's chain through the project's own machinery (1-D mesh, the chunked builder,
// merge_terrain_samples, policy_chain, analyse_chain) and its Monte Carlo walks: rows that are
// probability distributions, the deterministic limit, thread independence, and the chain's MFPT
// against the walks of the closed-form map.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/control/walker_walks.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/model/rimless_wheel.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::invalid_argument_message;

namespace {
StochasticTerrainParams slopes(double mean_deg, double sd_deg, int samples) {
  StochasticTerrainParams t;
  t.mean_slope = -mean_deg * kDeg;  // negative downhill
  t.slope_sd = sd_deg * kDeg;
  t.samples = samples;
  return t;
}
}  // namespace

TEST(WalkerChain, OneDimensionalMeshInterpolatesLinearly) {
  const Mesh mesh(MeshSpec::line(5, 0.0, 4.0));
  EXPECT_EQ(mesh.num_nodes(), 5);
  EXPECT_EQ(mesh.node_point(3)[0], 3.0);
  Barycentric b;
  ASSERT_TRUE(mesh.interpolate(WalkerPoint{2.25}, b));
  EXPECT_EQ(b.node[0], 2);
  EXPECT_DOUBLE_EQ(b.weight[0], 0.75);
  EXPECT_EQ(b.node[1], 3);
  EXPECT_DOUBLE_EQ(b.weight[1], 0.25);
  for (int v = 2; v < kSimplexVertices; ++v) EXPECT_EQ(b.weight[v], 0.0);
  ASSERT_TRUE(mesh.interpolate(WalkerPoint{4.0}, b));  // the upper end is inside
  EXPECT_DOUBLE_EQ(b.weight[0] * mesh.node_point(b.node[0])[0] + b.weight[1] * mesh.node_point(b.node[1])[0],
                   4.0);
  EXPECT_FALSE(mesh.interpolate(WalkerPoint{4.0 + 1e-12}, b));  // not periodic
  EXPECT_FALSE(mesh.interpolate(WalkerPoint{-1e-12}, b));
  EXPECT_EQ(mesh.nearest_node(WalkerPoint{2.5}), 3);
  EXPECT_NE(MeshSpec::line(5, 0.0, 4.0).describe(), MeshSpec{}.describe());
  MeshSpec bad = MeshSpec::line(1, 0.0, 4.0);
  EXPECT_NE(invalid_argument_message([&] { bad.validate(); }).find("count must be >= 2"), std::string::npos);
}

TEST(WalkerChain, RowsAreDistributionsAndIdenticalForAnyThreads) {
  RimlessWheelParams p;
  p.push_max = 1.0;
  p.push_count = 3;
  const RimlessWheel wheel(p);
  const auto samples = terrain_samples(slopes(8.0, 5.0, 8));
  BuildOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const MeshSpec spec = MeshSpec::line(101, 0.0, 4.0);
  const StochasticTransitions a = build_walker_transitions(wheel, samples, spec, one);
  const StochasticTransitions b = build_walker_transitions(wheel, samples, spec, two);
  EXPECT_EQ(a.samples.successor, b.samples.successor);
  EXPECT_EQ(a.samples.weight, b.samples.weight);
  EXPECT_EQ(a.samples.outcome, b.samples.outcome);
  a.samples.validate();
  EXPECT_EQ(a.samples.num_actions, 3 * 8);
  const StochasticMdp mdp = merge_terrain_samples(a);
  ASSERT_EQ(mdp.num_nodes, 101);
  for (std::int64_t r = 0; r < mdp.P.rows(); ++r) EXPECT_NEAR(mdp.P.row(r).sum() + mdp.fall[r], 1.0, 1e-12);
  // Node 0 (omega = 0) cannot vault on the slopes of the samples that need a vault.
  EXPECT_GT(mdp.fall[0], 0.0);
  // A wrong mesh dimension is refused.
  EXPECT_NE(invalid_argument_message([&] {
              build_walker_transitions(wheel, samples, MeshSpec{});
            }).find("dimensions"),
            std::string::npos);
}

TEST(WalkerChain, DeterministicSlopeChainFollowsTheMap) {
  // sd = 0, one sample: every node's row interpolates the map's next state.
  const RimlessWheel wheel(RimlessWheelParams{});
  const std::vector<TerrainSample> samples{{-8.0 * kDeg, 1.0}};
  const MeshSpec spec = MeshSpec::line(41, 0.0, 4.0);
  const StochasticTransitions st = build_walker_transitions(wheel, samples, spec);
  const Mesh mesh(spec);
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
    const WalkerStep s = wheel.step(mesh.node_point(k), 0, samples[0].value);
    const std::int64_t r = st.samples.row(k, 0);
    ASSERT_EQ(st.samples.falls(r), !s.ok) << k;
    if (!s.ok) continue;
    double x = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v)
      x += st.samples.weight[kSimplexVertices * r + v] *
           mesh.node_point(st.samples.successor[kSimplexVertices * r + v])[0];
    EXPECT_NEAR(x, s.next[0], 1e-6);  // float32 weights
    EXPECT_DOUBLE_EQ(st.samples.reward[r], s.distance);
  }
}

TEST(WalkerChain, ChainMfptAgreesWithMonteCarloWalksOfTheMap) {
  // Slopes N(8 deg, 8 deg): an MFPT of about 11.5 steps, short enough for a fast test.
  const RimlessWheel wheel(RimlessWheelParams{});
  const StochasticTerrainParams terrain = slopes(8.0, 8.0, 32);
  const MeshSpec spec = MeshSpec::line(2001, 0.0, 4.0);
  const StochasticTransitions st = build_walker_transitions(wheel, terrain_samples(terrain), spec);
  const StochasticMdp mdp = merge_terrain_samples(st);
  const ChainAnalysis a = analyse_chain(policy_chain(mdp, std::vector<std::int32_t>(mdp.num_nodes, 0)));
  const double start = wheel.fixed_point(8.0 * kDeg);
  Barycentric b;
  ASSERT_TRUE(Mesh(spec).interpolate(WalkerPoint{start}, b));
  double predicted = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v) predicted += b.weight[v] * a.mfpt[b.node[v]];
  StochasticWalkParams params;
  params.walks = 200000;
  const std::vector<WalkOutcome> walks = run_walker_walks(wheel, terrain, {start}, {}, params);
  const WalkSummary s = summarise_walks(walks);
  EXPECT_EQ(s.censored, 0);
  // The 95 % interval, widened to 4 half-widths so the test fails by chance once in ~10^4 runs.
  EXPECT_NEAR(s.mean, predicted, 2.0 * s.half_width) << "chain " << predicted << ", walks " << s.mean;
  EXPECT_GT(predicted, 10.0);
  EXPECT_LT(predicted, 13.0);
}

TEST(WalkerWalks, ReproducibleForAnyThreadsAndCensoredWhereNothingFalls) {
  const RimlessWheel wheel(RimlessWheelParams{});
  StochasticWalkParams params;
  params.walks = 64;
  params.max_steps = 500;
  params.threads = 1;
  const StochasticTerrainParams terrain = slopes(8.0, 4.0, 8);
  const auto a = run_walker_walks(wheel, terrain, {1.4}, {}, params);
  params.threads = 2;
  const auto b = run_walker_walks(wheel, terrain, {1.4}, {}, params);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].steps_to_fall, b[i].steps_to_fall);
    EXPECT_EQ(a[i].distance, b[i].distance);
  }
  // A constant steep slope: the wheel never stalls, every walk is censored at max_steps.
  const auto c = run_walker_walks(wheel, slopes(15.0, 0.0, 1), {1.4}, {}, params);
  for (const WalkOutcome& w : c) EXPECT_EQ(w.end, kWalkCensored);
  // Level ground, no push: the wheel loses speed at every strike and stalls.
  const auto d = run_walker_walks(wheel, slopes(0.0, 0.0, 1), {1.4}, {}, params);
  for (const WalkOutcome& w : d) EXPECT_EQ(w.end, 1);
  params.reseat = true;
  EXPECT_NE(
      invalid_argument_message([&] { run_walker_walks(wheel, terrain, {1.4}, {}, params); }).find("reseat"),
      std::string::npos);
}

TEST(WalkerChain, IterativeSolverAgreesWithTheSparseLu) {
  // MFPTs of about 370, 4e4 and 6e5 steps: the Krylov solvers (the walker's default in cg_solve)
  // against the LU.
  const RimlessWheel wheel(RimlessWheelParams{});
  for (double sd : {3.0, 2.0, 1.75}) {
    const StochasticTransitions st =
        build_walker_transitions(wheel, terrain_samples(slopes(8.0, sd, 32)), MeshSpec::line(801, 0.0, 4.0));
    const SparseChain Q = policy_chain(merge_terrain_samples(st), std::vector<std::int32_t>(801, 0));
    const ChainAnalysis lu = analyse_chain(Q, 1.0, ChainSolver::kSparseLU);
    const ChainAnalysis it = analyse_chain(Q, 1.0, ChainSolver::kIterative);
    for (std::size_t k = 0; k < lu.mfpt.size(); k += 50)
      EXPECT_NEAR(it.mfpt[k], lu.mfpt[k], 1e-9 * lu.mfpt[k]);
    EXPECT_NEAR(it.spectrum.mfpt(), lu.spectrum.mfpt(), 1e-9 * lu.spectrum.mfpt());
    EXPECT_NEAR(it.spectrum.lambda3, lu.spectrum.lambda3, 1e-6);
    EXPECT_GT(lu.spectrum.mfpt(), sd == 3.0 ? 300.0 : sd == 2.0 ? 3e4 : 3e5);
  }
}
