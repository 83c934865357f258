// A walker's chain on a variable-resolution mesh (landings.hpp, walker_chain.hpp,
// chain_refinement.hpp): at depth 0 the uniform build's rows bit for bit; after splits only the new
// nodes are stepped and the re-weighted rows equal a full rebuild; the influence sums to the MFPT;
// the fall criterion marks exactly the boxes holding a sample's vault threshold.
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/model/rimless_wheel.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::expect_identical_transitions;
using cgopt::test_support::expect_same_round_counts;
using cgopt::test_support::invalid_argument_message;

namespace {
std::vector<TerrainSample> slopes(double mean_deg, double sd_deg, int samples) {
  StochasticTerrainParams t;
  t.mean_slope = -mean_deg * kDeg;  // negative downhill
  t.slope_sd = sd_deg * kDeg;
  t.samples = samples;
  return terrain_samples(t);
}

/// Splits the leaf holding each point of xs (1-D).
void split_at(VariableMesh& mesh, const std::vector<double>& xs) {
  for (double x : xs) mesh.split(mesh.locate({x, 0, 0, 0}), 0);
}

/// The refinements' case: the default rimless wheel on slopes N(-8 deg, 3 deg), 16 samples, its
/// omega line in 51 nodes over [0, 4], from omega = 1.4456.
struct WheelCase {
  static constexpr double kStart = 1.4456;
  RimlessWheel wheel{RimlessWheelParams{}};
  std::vector<TerrainSample> samples = slopes(8.0, 3.0, 16);
  MeshSpec spec = MeshSpec::line(51, 0.0, 4.0);
  /// The refinement's parameters from the case's start (the others at their defaults).
  ChainRefineParams params() const {
    ChainRefineParams p;
    p.start = {kStart};
    return p;
  }
  RefinedChain refine(const ChainRefineParams& p) const {
    return refine_walker_chain(wheel, samples, spec, p);
  }
};

SparseChain passive_chain(const StochasticTransitions& st) {
  const StochasticMdp mdp = merge_terrain_samples(st);
  return policy_chain(mdp, std::vector<std::int32_t>(static_cast<std::size_t>(mdp.num_nodes), 0));
}
}  // namespace

TEST(ChainRefinement, DepthZeroLandingsGiveTheUniformBuildsRowsBitForBit) {
  RimlessWheelParams p;
  p.push_max = 1.0;
  p.push_count = 3;
  const RimlessWheel wheel(p);
  const auto samples = slopes(8.0, 5.0, 8);
  const MeshSpec spec = MeshSpec::line(101, 0.0, 4.0);
  const StochasticTransitions uniform = build_walker_transitions(wheel, samples, spec);
  const VariableMesh mesh(spec);
  Landings landings;
  EXPECT_EQ(simulate_walker_landings(wheel, samples, mesh, landings), 101 * 3 * 8);
  const StochasticTransitions tree = walker_transitions(wheel, samples, mesh, landings);
  expect_identical_transitions(tree.samples, uniform.samples);
  EXPECT_EQ(tree.num_actions, uniform.num_actions);
  // Nothing new: nothing stepped.
  EXPECT_EQ(simulate_walker_landings(wheel, samples, mesh, landings), 0);
}

TEST(ChainRefinement, SplitsStepOnlyTheNewNodesAndReweightedRowsEqualAFullRebuild) {
  const RimlessWheel wheel(RimlessWheelParams{});
  const auto samples = slopes(8.0, 3.0, 16);
  VariableMesh mesh(MeshSpec::line(41, 0.0, 4.0));
  Landings landings;
  simulate_walker_landings(wheel, samples, mesh, landings);
  const StochasticTransitions before = walker_transitions(wheel, samples, mesh, landings);
  split_at(mesh, {1.41, 1.43, 1.46, 0.71, 3.99});
  split_at(mesh, {1.41, 1.43});
  ASSERT_EQ(mesh.num_nodes(), 48);
  EXPECT_EQ(simulate_walker_landings(wheel, samples, mesh, landings), 7 * 16);
  const StochasticTransitions after = walker_transitions(wheel, samples, mesh, landings);
  Landings fresh;
  simulate_walker_landings(wheel, samples, mesh, fresh);  // every node stepped again
  expect_identical_transitions(after.samples, walker_transitions(wheel, samples, mesh, fresh).samples);
  EXPECT_NE(after.samples.identity, before.samples.identity);  // the tree is part of the identity
  // Some old rows now land on new nodes: re-weighting changed them.
  int moved = 0;
  for (std::int64_t r = 0; r < before.samples.num_rows(); ++r)
    for (int v = 0; v < kSimplexVertices; ++v)
      moved += after.samples.successor[kSimplexVertices * r + v] >= 41;
  EXPECT_GT(moved, 0);
  after.samples.validate();
}

TEST(ChainRefinement, ExpectedVisitsSumToTheMfptFromTheStart) {
  const RimlessWheel wheel(RimlessWheelParams{});
  const SparseChain Q =
      passive_chain(build_walker_transitions(wheel, slopes(8.0, 4.0, 16), MeshSpec::line(201, 0.0, 4.0)));
  std::vector<double> start(201, 0.0);
  start[70] = 0.25;
  start[71] = 0.75;
  const std::vector<double> m = mfpt_per_state(Q, 1.0, ChainSolver::kSparseLU);
  for (ChainSolver solver : {ChainSolver::kSparseLU, ChainSolver::kIterative}) {
    const std::vector<double> nu = expected_visits(Q, start, 1.0, solver);
    const double total = std::accumulate(nu.begin(), nu.end(), 0.0);
    EXPECT_NEAR(total, 0.25 * m[70] + 0.75 * m[71], 1e-7 * total);
    for (double v : nu) EXPECT_GE(v, 0.0);
  }
  EXPECT_NE(invalid_argument_message([&] { expected_visits(Q, {1.0}); }).find("start has 1 entries"),
            std::string::npos);
}

TEST(ChainRefinement, InfluenceSumsToTheMfptAndTheFallCriterionMarksVaultThresholds) {
  const RimlessWheel wheel(RimlessWheelParams{});
  const auto samples = slopes(8.0, 3.0, 16);
  VariableMesh mesh(MeshSpec::line(61, 0.0, 4.0));
  split_at(mesh, {1.2, 1.3, 1.45, 1.45});
  Landings landings;
  simulate_walker_landings(wheel, samples, mesh, landings);
  const SparseChain Q = passive_chain(walker_transitions(wheel, samples, mesh, landings));
  const std::vector<double> m = mfpt_per_state(Q);
  const WalkerPoint start{1.4456};
  Barycentric b;
  ASSERT_TRUE(mesh.interpolate(start, b));
  std::vector<double> pi0(static_cast<std::size_t>(mesh.num_nodes()), 0.0);
  double m_start = 0.0;
  for (int k = 0; k < kSimplexVertices; ++k) {
    pi0[b.node[k]] += b.weight[k];
    m_start += b.weight[k] * m[b.node[k]];
  }
  const std::vector<double> nu = expected_visits(Q, pi0);
  const std::vector<std::int32_t> policy(static_cast<std::size_t>(mesh.num_nodes()), 0);
  CentreSteps centres;
  std::int64_t steps = 0;
  const LeafScores sc = score_leaves(wheel, samples, mesh, landings, policy, m, nu, start, centres, steps);
  ASSERT_EQ(sc.leaf.size(), static_cast<std::size_t>(mesh.num_leaves()));
  EXPECT_EQ(steps, mesh.num_leaves() * 16);
  const double influence = std::accumulate(sc.influence.begin(), sc.influence.end(), 0.0);
  EXPECT_NEAR(influence, m_start, 1e-6 * m_start);
  int marked = 0;
  for (std::size_t i = 0; i < sc.leaf.size(); ++i) {
    const double lo = mesh.box_lower(sc.leaf[i])[0], hi = mesh.box_upper(sc.leaf[i])[0];
    bool threshold_inside = false;
    for (const TerrainSample& s : samples) {
      const double need = wheel.vault_omega_squared(-s.value);
      threshold_inside = threshold_inside || (lo * lo <= need && need < hi * hi);
    }
    EXPECT_EQ(sc.fall[i] > 0.0, threshold_inside && sc.influence[i] > 0.0)
        << "box [" << lo << ", " << hi << "]";
    marked += sc.fall[i] > 0.0;
    EXPECT_GE(sc.mfpt[i], 0.0);
    if (!(sc.influence[i] > 0.0)) EXPECT_EQ(sc.mfpt[i], 0.0);
  }
  EXPECT_GT(marked, 0);
  // Scoring again steps no centre twice.
  score_leaves(wheel, samples, mesh, landings, policy, m, nu, start, centres, steps);
  EXPECT_EQ(steps, mesh.num_leaves() * 16);
}

TEST(ChainRefinement, RefinementKeepsItsBudgetAndReportsWhatItSteppedAndReweighted) {
  const WheelCase c;
  ChainRefineParams p = c.params();
  p.rounds = 0;
  const RefinedChain uniform = c.refine(p);
  EXPECT_EQ(uniform.mesh.num_nodes(), 51);
  EXPECT_EQ(uniform.stopped, "rounds");
  // Rounds = 0 is the uniform chain.
  const SparseChain Q = passive_chain(build_walker_transitions(c.wheel, c.samples, c.spec));
  const std::vector<double> m = analyse_chain(Q, 1.0, ChainSolver::kIterative).mfpt;
  Barycentric b;
  Mesh(c.spec).interpolate(WalkerPoint{WheelCase::kStart}, b);
  double m_start = 0.0;
  for (int k = 0; k < kSimplexVertices; ++k) m_start += b.weight[k] * m[b.node[k]];
  EXPECT_EQ(uniform.mfpt_start, m_start);

  p.rounds = 50;
  p.budget_nodes = 120;
  for (ChainRefineCriterion criterion :
       {ChainRefineCriterion::kMfpt, ChainRefineCriterion::kFall, ChainRefineCriterion::kMfptAndFall}) {
    p.criterion = criterion;
    const RefinedChain r = c.refine(p);
    if (criterion == ChainRefineCriterion::kFall) {
      // The fall criterion alone halves the few boxes holding a threshold the walks reach until
      // they are as fine as the lattice allows, then has nothing left to split.
      EXPECT_TRUE(r.stopped == "budget" || r.stopped == "no score") << r.stopped;
      EXPECT_LE(r.mesh.num_nodes(), 120);
    } else {
      EXPECT_EQ(r.stopped, "budget") << enum_name(criterion);
      EXPECT_EQ(r.mesh.num_nodes(), 120);
    }
    ASSERT_GE(r.rounds.size(), 2u);
    EXPECT_EQ(r.rounds[0].rows_simulated, 51 * 16);
    EXPECT_EQ(r.rounds[0].rows_reweighted, 0);
    for (std::size_t i = 1; i < r.rounds.size(); ++i) {
      EXPECT_EQ(r.rounds[i].rows_simulated, (r.rounds[i].nodes - r.rounds[i - 1].nodes) * 16);
      EXPECT_EQ(r.rounds[i].rows_reweighted, r.rounds[i - 1].nodes * 16);
      EXPECT_EQ(r.rounds[i].nodes, r.rounds[i - 1].nodes + r.rounds[i - 1].splits);  // 1-D: a node a split
      EXPECT_LE(r.rounds[i - 1].splits, std::max<std::int64_t>(1, r.rounds[i - 1].nodes / 4));
    }
    EXPECT_EQ(r.rounds.back().mfpt_start, r.mfpt_start);
    EXPECT_GT(r.mfpt_start, 100.0);  // MFPT ~ 370 steps at sd = 3 deg
  }
  p.budget_nodes = 10;
  EXPECT_NE(invalid_argument_message([&] { c.refine(p); }).find("below"), std::string::npos);
  p.budget_nodes = 0;
  p.growth = 0.0;
  EXPECT_NE(invalid_argument_message([&] { c.refine(p); }).find("growth"), std::string::npos);
  p.growth = 0.25;
  p.start = {5.0};
  EXPECT_NE(invalid_argument_message([&] { c.refine(p); }).find("outside"), std::string::npos);
}

TEST(ChainRefinement, EveryRoundIsReportedAndAnInterruptionStopsAfterARound) {
  const WheelCase c;
  ChainRefineParams p = c.params();
  p.budget_nodes = 120;
  std::vector<ChainRefineRound> seen;
  p.after_round = [&seen](const ChainRefineRound& r) { seen.push_back(r); };
  const RefinedChain whole = c.refine(p);
  ASSERT_EQ(seen.size(), whole.rounds.size());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].nodes, whole.rounds[i].nodes);
    EXPECT_EQ(seen[i].splits, whole.rounds[i].splits);
    EXPECT_EQ(std::isfinite(seen[i].estimated_error), i + 1 < seen.size())
        << "round " << i;  // last: unscored
  }
  // Interrupted after the second analysis: two rounds, the mesh of the second, nothing split after.
  int polls = 0;
  p.interrupted = [&polls] { return ++polls >= 2; };
  const RefinedChain stopped = c.refine(p);
  EXPECT_EQ(stopped.stopped, "interrupted");
  ASSERT_EQ(stopped.rounds.size(), 2u);
  EXPECT_EQ(stopped.mesh.num_nodes(), whole.rounds[1].nodes);
  EXPECT_EQ(stopped.mfpt_start, whole.rounds[1].mfpt_start);
}

TEST(ChainRefinement, ACheckpointSavedInARoundResumesToTheSameRefinementBitForBit) {
  const WheelCase c;
  ChainRefineParams p = c.params();
  p.budget_nodes = 120;
  const std::string path = testing::TempDir() + "chain_refinement_test.partial";
  p.stepped = [&](const RefinedChain& state, const ChainRefineRound& round) {
    if (state.rounds.size() == 2) write_refinement_checkpoint(path, "the chain", state, round);
  };
  const RefinedChain whole = c.refine(p);
  ASSERT_GE(whole.rounds.size(), 4u);
  ASSERT_GT(whole.rounds[1].centre_steps, 0);
  std::string why;
  EXPECT_FALSE(read_refinement_checkpoint<ChainRefineCheckpoint>(path, "another chain", c.spec, 16, why));
  EXPECT_EQ(why, "of another configuration");
  EXPECT_FALSE(read_refinement_checkpoint<ChainRefineCheckpoint>(path, "the chain", c.spec, 15, why));
  EXPECT_EQ(why, "damaged (rows of another action count)");
  std::optional<ChainRefineCheckpoint> saved =
      read_refinement_checkpoint<ChainRefineCheckpoint>(path, "the chain", c.spec, 16, why);
  ASSERT_TRUE(saved) << why;
  EXPECT_EQ(saved->state.rounds.size(), 2u);
  EXPECT_EQ(saved->state.rounds[1].mfpt_start, whole.rounds[1].mfpt_start);
  EXPECT_EQ(saved->round.rows_simulated, whole.rounds[2].rows_simulated);
  EXPECT_GT(saved->state.centres.steps.num_nodes, 0);
  p.stepped = nullptr;
  p.resume = &*saved;
  const RefinedChain resumed = c.refine(p);
  EXPECT_EQ(resumed.mesh.describe(), whole.mesh.describe());
  EXPECT_EQ(resumed.landings.point, whole.landings.point);
  EXPECT_EQ(resumed.landings.outcome, whole.landings.outcome);
  EXPECT_EQ(resumed.centres.steps.point, whole.centres.steps.point);
  EXPECT_EQ(resumed.centres.centre_of, whole.centres.centre_of);
  EXPECT_EQ(resumed.analysis.mfpt, whole.analysis.mfpt);
  EXPECT_EQ(resumed.mfpt_start, whole.mfpt_start);
  EXPECT_EQ(resumed.stopped, whole.stopped);
  expect_same_round_counts(resumed.rounds, whole.rounds);
  for (std::size_t i = 0; i < whole.rounds.size() && i < resumed.rounds.size(); ++i)
    EXPECT_EQ(resumed.rounds[i].mfpt_start, whole.rounds[i].mfpt_start) << "round " << i;
  // A checkpoint of another mesh is refused by the refinement.
  std::optional<ChainRefineCheckpoint> again =
      read_refinement_checkpoint<ChainRefineCheckpoint>(path, "the chain", c.spec, 16, why);
  ASSERT_TRUE(again) << why;
  p.resume = &*again;
  EXPECT_NE(invalid_argument_message([&] {
              refine_walker_chain(c.wheel, c.samples, MeshSpec::line(52, 0.0, 4.0), p);
            }).find("another mesh"),
            std::string::npos);
  std::remove(path.c_str());
}
