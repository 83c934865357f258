// Stochastic terrain: quadrature, step grounds, the 3-D-mesh transitions and the Monte Carlo walks.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "cgopt/control/stochastic_walks.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

using namespace cgopt;

namespace {
double moment(const std::vector<TerrainSample>& q, int power) {
  double m = 0.0;
  for (const TerrainSample& s : q) m += s.weight * std::pow(s.value, power);
  return m;
}

/// The scale of moment()'s terms, for its rounding: sum w |z|^p.
double absolute_moment(const std::vector<TerrainSample>& q, int power) {
  double m = 0.0;
  for (const TerrainSample& s : q) m += s.weight * std::pow(std::abs(s.value), power);
  return m;
}

/// E[z^p] of the standard normal: (p - 1)!! for even p, 0 for odd p.
double normal_moment(int p) {
  if (p % 2) return 0.0;
  double m = 1.0;
  for (int k = p - 1; k > 1; k -= 2) m *= k;
  return m;
}

MeshSpec small_mesh() {
  MeshSpec s;
  s.count = {1, 4, 3, 3};
  s.min = {0.0, -0.7, -2.2, 0.2};
  s.max = {1.0, -0.25, -0.8, 2.2};
  return s;
}

ActionSet small_actions() { return ActionSet{{25.0 * kDeg, 35.0 * kDeg}, {0.0, 2.0}}; }

StochasticTerrainParams step_heights(double sd) {
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.height_sd = sd;
  return p;
}

/// The README's PD + toe-off action (alpha_des 30 deg, P = 2) and its flat-ground gait.
WalkPolicy pd_toe_off() {
  WalkPolicy policy;
  policy.fixed = Action{30.0 * kDeg, 2.0};
  return policy;
}
const MeshCoords kGait{0.0, -0.49, -1.03, 0.65};

/// A row's successors as node -> total weight (slots holding one node summed).
std::map<std::int32_t, double> distribution(const Transitions& T, std::int64_t r) {
  std::map<std::int32_t, double> d;
  for (int v = 0; v < kSimplexVertices; ++v)
    if (T.weight[kSimplexVertices * r + v] > 0.0f)
      d[T.successor[kSimplexVertices * r + v]] += T.weight[kSimplexVertices * r + v];
  return d;
}

void expect_same_distribution(const Transitions& a, std::int64_t ra, const Transitions& b, std::int64_t rb,
                              double tol) {
  const auto da = distribution(a, ra), db = distribution(b, rb);
  ASSERT_EQ(da.size(), db.size()) << "rows " << ra << ", " << rb;
  for (const auto& [node, w] : da) {
    ASSERT_EQ(db.count(node), 1u) << "node " << node;
    EXPECT_NEAR(w, db.at(node), tol);
  }
}
}  // namespace

TEST(StochasticTerrain, GaussHermiteIsExactUpToDegreeTwoKMinusOne) {
  for (int K : {1, 2, 4, 7, 16}) {
    const auto q = standard_normal_quadrature(K, TerrainQuadrature::kGaussHermite);
    ASSERT_EQ(static_cast<int>(q.size()), K);
    for (int p = 0; p <= 2 * K - 1; ++p)
      EXPECT_NEAR(moment(q, p), normal_moment(p), 1e-12 * absolute_moment(q, p)) << "K=" << K << " p=" << p;
    if (K > 1) EXPECT_GT(std::abs(moment(q, 2 * K) - normal_moment(2 * K)), 1e-6) << "K=" << K;  // not beyond
  }
}

TEST(StochasticTerrain, StratifiedHasEqualWeightsExactMeanAndConvergingVariance) {
  double previous_gap = 1.0;
  for (int K : {2, 8, 32}) {
    const auto q = standard_normal_quadrature(K, TerrainQuadrature::kStratified);
    for (const TerrainSample& s : q) EXPECT_DOUBLE_EQ(s.weight, 1.0 / K);
    EXPECT_NEAR(moment(q, 0), 1.0, 1e-14);
    EXPECT_NEAR(moment(q, 1), 0.0, 1e-14);
    const double gap = 1.0 - moment(q, 2);  // conditional means lose the within-bin variance
    EXPECT_GT(gap, 0.0);
    EXPECT_LT(gap, previous_gap);
    previous_gap = gap;
  }
  EXPECT_LT(previous_gap, 0.03);
}

TEST(StochasticTerrain, SamplesAreMeanPlusSdTimesTheNodes) {
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.height_sd = 0.02;
  p.samples = 5;
  const auto s = terrain_samples(p);
  const auto z = standard_normal_quadrature(5, TerrainQuadrature::kGaussHermite);
  for (int k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(s[k].value, 0.02 * z[k].value);
    EXPECT_DOUBLE_EQ(s[k].weight, z[k].weight);
  }
  p.samples = 0;
  EXPECT_THROW(terrain_samples(p), std::invalid_argument);
}

TEST(StochasticTerrain, StepHeightGroundRampsToALocallyFlatFoothold) {
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.ramp_length = 0.1;
  const Terrain g = step_terrain(reference_ground_behind(p), ground_ahead(p, 0.03));
  EXPECT_DOUBLE_EQ(g.height(0.0), 0.0);
  EXPECT_NEAR(g.height(0.05), 0.015, 1e-15);
  EXPECT_NEAR(g.height(0.1), 0.03, 1e-15);
  EXPECT_NEAR(g.height(0.6), 0.03, 1e-15);
  EXPECT_NEAR(g.height(-0.5), 0.0, 1e-15);  // behind: level reference ground
  EXPECT_NEAR(g.height(-1.9), 0.0, 1e-15);
  EXPECT_TRUE(g.steps().empty());  // continuous: the toe's clearance is defined everywhere
}

TEST(StochasticTerrain, SlopeGroundIsAPlaneAheadAndTheMeanSlopeBehind) {
  StochasticTerrainParams p;
  p.mean_slope = -4.0 * kDeg;
  const Terrain g = step_terrain(reference_ground_behind(p), ground_ahead(p, -6.0 * kDeg));
  EXPECT_NEAR(g.height(0.5), 0.5 * std::tan(-6.0 * kDeg), 1e-14);
  EXPECT_NEAR(g.height(-0.5), -0.5 * std::tan(-4.0 * kDeg), 1e-14);
}

TEST(StochasticTerrain, GroundBehindIsTheOldGroundSeenFromTheNewToe) {
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.ramp_length = 0.1;
  const GroundProfile ahead = ground_ahead(p, 0.03);
  const GroundProfile behind = ground_behind_after(reference_ground_behind(p), ahead, 0.5);
  EXPECT_DOUBLE_EQ(behind.x.back(), 0.0);
  EXPECT_DOUBLE_EQ(behind.h.back(), 0.0);
  EXPECT_NEAR(behind.height(-0.5), -0.03, 1e-15);  // the old stance toe
  EXPECT_NEAR(behind.height(-0.45), -0.015, 1e-15);
  EXPECT_NEAR(behind.height(-0.2), 0.0, 1e-15);
  EXPECT_NEAR(behind.height(-1.5), -0.03, 1e-15);
  EXPECT_THROW(ground_behind_after(reference_ground_behind(p), ahead, 0.0), std::invalid_argument);
}

TEST(StochasticTransitions, ZeroSdRowsAreTheDeterministicMapsRows) {
  const ModelParams model;
  const ControlParams control;
  const SimulatorParams sim;
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.height_sd = 0.0;
  p.samples = 3;
  const StochasticTransitions S =
      build_stochastic_transitions(model, control, p, sim, small_mesh(), small_actions());
  const Transitions D = build_transitions(model, control, Terrain::flat(1.0), sim,
                                          stochastic_mesh(small_mesh()), small_actions());
  ASSERT_EQ(S.samples.num_nodes, D.num_nodes);
  ASSERT_EQ(S.samples.num_actions, D.num_actions * 3);
  std::int64_t walking = 0;
  for (std::int64_t k = 0; k < D.num_nodes; ++k)
    for (int a = 0; a < D.num_actions; ++a)
      for (int s = 0; s < 3; ++s) {
        const std::int64_t rd = D.row(k, a), rs = S.samples.row(k, a * 3 + s);
        ASSERT_EQ(S.samples.outcome[rs], D.outcome[rd]) << "node " << k << " action " << a;
        ASSERT_DOUBLE_EQ(S.samples.reward[rs], D.reward[rd]);
        expect_same_distribution(S.samples, rs, D, rd, 1e-6);  // float weights
        walking += !D.falls(rd);
      }
  EXPECT_GT(walking, 0);  // the comparison covers steps that land, not only falls
}

TEST(StochasticTransitions, ZeroSdSlopeRowsMatchAConstantSlope) {
  const ModelParams model;
  const ControlParams control;
  const SimulatorParams sim;
  StochasticTerrainParams p;
  p.slope_sd = 0.0;
  p.samples = 2;
  const StochasticTransitions S =
      build_stochastic_transitions(model, control, p, sim, small_mesh(), small_actions());
  const Transitions D = build_transitions(model, control, Terrain::constant_slope(p.mean_slope, 1.0), sim,
                                          stochastic_mesh(small_mesh()), small_actions());
  std::int64_t walking = 0;
  for (std::int64_t k = 0; k < D.num_nodes; ++k)
    for (int a = 0; a < D.num_actions; ++a) {
      const std::int64_t rd = D.row(k, a), rs = S.samples.row(k, a * 2 + 1);
      ASSERT_EQ(S.samples.outcome[rs], D.outcome[rd]);
      ASSERT_NEAR(S.samples.reward[rs], D.reward[rd], 1e-9);
      expect_same_distribution(S.samples, rs, D, rd, 1e-6);
      walking += !D.falls(rd);
    }
  EXPECT_GT(walking, 0);
}

TEST(StochasticTransitions, SameRowsForAnyNumberOfThreads) {
  StochasticTerrainParams p = step_heights(0.01);
  p.samples = 4;
  BuildOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = build_stochastic_transitions({}, {}, p, {}, small_mesh(), small_actions(), one);
  const auto b = build_stochastic_transitions({}, {}, p, {}, small_mesh(), small_actions(), two);
  EXPECT_EQ(a.samples.successor, b.samples.successor);
  EXPECT_EQ(a.samples.weight, b.samples.weight);
  EXPECT_EQ(a.samples.reward, b.samples.reward);
  EXPECT_EQ(a.samples.identity, b.samples.identity);
}

TEST(StochasticWalks, ReproducibleForAnyNumberOfThreadsAndSeedDependent) {
  StochasticTerrainParams p = step_heights(0.01);
  StochasticWalkParams w;
  w.walks = 16;
  w.max_steps = 200;
  w.threads = 1;
  const auto a = run_stochastic_walks({}, {}, p, {}, kGait, pd_toe_off(), w);
  w.threads = 2;
  const auto b = run_stochastic_walks({}, {}, p, {}, kGait, pd_toe_off(), w);
  p.seed = 2;
  const auto c = run_stochastic_walks({}, {}, p, {}, kGait, pd_toe_off(), w);
  bool differs = false;
  for (int i = 0; i < w.walks; ++i) {
    EXPECT_EQ(a[i].steps_to_fall, b[i].steps_to_fall);
    EXPECT_EQ(a[i].distance, b[i].distance);
    EXPECT_GE(a[i].steps_to_fall, 1);
    differs |= a[i].steps_to_fall != c[i].steps_to_fall || a[i].distance != c[i].distance;
  }
  EXPECT_TRUE(differs);
}

TEST(StochasticWalks, ZeroSdWalkerOnItsLimitCycleIsCensored) {
  // Flat ground with sd 0 is deterministic: the PD + toe-off gait of the README walks on.
  StochasticWalkParams w;
  w.walks = 2;
  w.max_steps = 50;
  const auto out = run_stochastic_walks({}, {}, step_heights(0.0), {}, kGait, pd_toe_off(), w);
  for (const WalkOutcome& o : out) {
    EXPECT_EQ(o.end, kWalkCensored);
    EXPECT_EQ(o.steps_to_fall, 50);
    EXPECT_GT(o.distance, 50 * 0.2);
  }
}

TEST(StochasticTerrain, HistoryCoordinateSpansTheSamplesAndClamps) {
  StochasticTerrainParams p;
  p.slope_sd = 2.0 * kDeg;
  p.samples = 8;
  EXPECT_EQ(history_coordinate(p, 0.3), 0.0);  // one history node: always the reference ground
  EXPECT_EQ(history_value(p, 0.0), p.mean_slope);
  p.history_nodes = 5;
  const auto s = terrain_samples(p);
  EXPECT_DOUBLE_EQ(history_coordinate(p, s.front().value), 0.0);
  EXPECT_DOUBLE_EQ(history_coordinate(p, s.back().value), 4.0);
  EXPECT_NEAR(history_coordinate(p, p.mean_slope), 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(history_coordinate(p, 1.0), 4.0);  // clamped
  EXPECT_NEAR(history_value(p, history_coordinate(p, -5.0 * kDeg)), -5.0 * kDeg, 1e-15);
  p.slope_sd = 0.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(StochasticTransitions, HistoryNodesStandOnThePreviousGroundAndSuccessorsCarryTheSample) {
  StochasticTerrainParams p;
  p.model = StochasticModel::kStepHeight;
  p.height_sd = 0.01;
  p.samples = 3;
  p.history_nodes = 3;  // the three samples' values exactly: no interpolation along X1m
  const ModelParams model;
  const StochasticTransitions S =
      build_stochastic_transitions(model, {}, p, {}, small_mesh(), small_actions());
  const Mesh mesh(stochastic_mesh(small_mesh(), 3));
  ASSERT_EQ(S.samples.num_nodes, mesh.num_nodes());
  std::int64_t checked = 0;
  for (std::int64_t k = 0; k < S.samples.num_nodes; ++k)
    for (int c = 0; c < S.samples.num_actions; ++c) {
      const std::int64_t r = S.samples.row(k, c);
      if (S.samples.falls(r)) continue;
      const int sample = c % 3;
      for (int v = 0; v < kSimplexVertices; ++v)
        if (S.samples.weight[5 * r + v] > 0.0f)
          ASSERT_EQ(mesh.node_indices(S.samples.successor[5 * r + v])[0], sample);
      ++checked;
    }
  EXPECT_GT(checked, 0);
  // A node whose previous step rose 1 SD-node: its trailing toe sits one step down.
  const MeshCoords c = mesh.node_coords(mesh.node_index({2, 1, 1, 1}));
  const GroundProfile behind = node_ground_behind(p, history_value(p, c.x1), c.x2);
  EXPECT_NEAR(behind.height(c.x2), -history_value(p, 2.0), 1e-15);
  EXPECT_GT(history_value(p, 2.0), 0.0);
}
