// How a solved policy is executed (controllers.cpp): the barycentric blend of the simplex's set
// points, leaving out the vertices where every action falls; the nearest node's action; and the
// value lookahead's choice. Each expected answer is worked out by hand (or, for the lookahead,
// from the simulator's own outcomes and a value function whose interpolation is exact), never by
// calling the function under test another way.
#include <memory>

#include <gtest/gtest.h>

#include "cgopt/control/controllers.hpp"
#include "cgopt/core/units.hpp"

using namespace cgopt;

namespace {

// The mesh of test_mesh.cpp's hand-worked barycentric example: 4 x 3 x 3 x 3 nodes, X1m periodic
// over [0, 2) (spacing 0.5), X2m over [-1, 0] (0.5), X3m over [-3, -1] (1), X4m over [0, 4] (2);
// node index i0 + 4 (i1 + 3 (i2 + 3 i3)). The point below has fractions (0.5, 0.25, 0.75, 0.125)
// in cell (0, 0, 0, 0); its simplex is (node: weight) 0: 1/4, 12: 1/4, 13: 1/4, 17: 1/8, 53: 1/8.
const std::array<double, kMeshDims> kPoint{0.25, -0.875, -2.25, 0.25};
constexpr std::int32_t kV0 = 0, kV1 = 12, kV2 = 13, kV3 = 17, kV4 = 53;

// Actions (index i_alpha + 3 i_impulse): 0 = (20°, 1), 1 = (30°, 1), 2 = (40°, 1), 3 = (20°, 2),
// 4 = (30°, 2), 5 = (40°, 2).
std::shared_ptr<PolicyTable> hand_table() {
  auto t = std::make_shared<PolicyTable>();
  t->mesh = MeshSpec{{4, 3, 3, 3}, {0.0, -1.0, -3.0, 0.0}, {2.0, 0.0, -1.0, 4.0}};
  t->actions = ActionSet{{20.0 * kDeg, 30.0 * kDeg, 40.0 * kDeg}, {1.0, 2.0}};
  const auto n = static_cast<std::size_t>(t->mesh.num_nodes());
  t->policy.assign(n, 4);  // (30°, 2) elsewhere: no vertex of the point's simplex
  t->value.assign(n, 1.0);
  t->policy[kV0] = 0;  // (20°, 1)
  t->policy[kV1] = 5;  // (40°, 2)
  t->policy[kV2] = 1;  // (30°, 1)
  t->policy[kV3] = 2;  // (40°, 1)
  t->policy[kV4] = 3;  // (20°, 2)
  return t;
}

const Action kFallback{25.0 * kDeg, 0.5};

void expect_action(const Action& a, double alpha_deg, double impulse) {
  EXPECT_NEAR(a.alpha_des, alpha_deg * kDeg, 1e-12);
  EXPECT_NEAR(a.impulse, impulse, 1e-12);
}

constexpr ControllerKind kBarycentric = ControllerKind::kPolicyBarycentric;
constexpr ControllerKind kRaw = ControllerKind::kPolicyBarycentricRaw;

/// policy_action at kPoint on the table's own mesh.
Action at_point(const PolicyTable& t, ControllerKind kind) {
  return policy_action(Mesh(t.mesh), t, kind, kFallback, kPoint);
}

}  // namespace

TEST(PolicyBarycentric, BlendsTheSimplexSetPointsWithTheirWeights) {
  // Every vertex walks (value > 0): alpha = 20/4 + 40/4 + 30/4 + 40/8 + 20/8 = 30°,
  // P = 1/4 + 2/4 + 1/4 + 1/8 + 2/8 = 1.375. The raw mode gives the same.
  const auto t = hand_table();
  expect_action(at_point(*t, kBarycentric), 30.0, 1.375);
  expect_action(at_point(*t, kRaw), 30.0, 1.375);
}

TEST(PolicyBarycentric, LeavesOutVerticesWhereEveryActionFallsAndRenormalises) {
  // Value exactly 0 (what value iteration gives a node from which every action falls) at v1
  // (40°, 2): the other weights sum to 3/4, alpha = (20/4 + 30/4 + 40/8 + 20/8) / (3/4) = 80/3°,
  // P = (1/4 + 1/4 + 1/8 + 2/8) / (3/4) = 7/6. The raw mode keeps v1: 30°, 1.375.
  auto t = hand_table();
  t->value[kV1] = 0.0;
  expect_action(at_point(*t, kBarycentric), 80.0 / 3.0, 7.0 / 6.0);
  expect_action(at_point(*t, kRaw), 30.0, 1.375);
  // Zero at v0, v1 and v2: left are v3 (1/8, 40°, 1) and v4 (1/8, 20°, 2): alpha = 30°, P = 1.5.
  t->value[kV0] = t->value[kV2] = 0.0;
  expect_action(at_point(*t, kBarycentric), 30.0, 1.5);
  // Zero at v0 and v2 only: v1 (1/4, 40°, 2), v3 (1/8, 40°, 1), v4 (1/8, 20°, 2) over 1/2:
  // alpha = (10 + 5 + 2.5) / 0.5 = 35°, P = (0.5 + 0.125 + 0.25) / 0.5 = 1.75.
  t->value[kV1] = 1.0;
  expect_action(at_point(*t, kBarycentric), 35.0, 1.75);
}

TEST(PolicyBarycentric, WhenEveryVertexFallsItTakesTheFallback) {
  // Nothing to blend: the fallback action (controllers.hpp), in the barycentric mode; the raw
  // mode still blends the tie-break actions (30°, 1.375).
  auto t = hand_table();
  for (std::int32_t k : {kV0, kV1, kV2, kV3, kV4}) t->value[k] = 0.0;
  expect_action(at_point(*t, kBarycentric), 25.0, 0.5);
  expect_action(at_point(*t, kRaw), 30.0, 1.375);
}

TEST(PolicyBarycentric, WithoutAValueFunctionEveryVertexCounts) {
  // A table without values (PolicyTable::value empty) cannot tell falling vertices: the blend is
  // the raw one.
  auto t = hand_table();
  t->value.clear();
  expect_action(at_point(*t, kBarycentric), 30.0, 1.375);
}

TEST(PolicyNearest, TakesTheRoundedNodesActionWhateverItsValue) {
  // kPoint's fractions (0.5, 0.25, 0.75, 0.125) round to (1, 0, 1, 0): node 13 = v2, (30°, 1),
  // even where that node's value is 0 (the nearest-node mode does not look at values).
  auto t = hand_table();
  const Mesh mesh(t->mesh);
  expect_action(at_point(*t, ControllerKind::kPolicyNearest), 30.0, 1.0);
  t->value[kV2] = 0.0;
  expect_action(at_point(*t, ControllerKind::kPolicyNearest), 30.0, 1.0);
  // Across the X1m wrap: x1 = 1.9 is 0.8 of the way from the last node (1.5) to node 0 (2 = 0).
  t->policy[0] = 5;
  expect_action(policy_action(mesh, *t, ControllerKind::kPolicyNearest, kFallback, {1.9, -1.0, -3.0, 0.0}),
                40.0, 2.0);
}

TEST(PolicyController, ActsAtAStatesMeshCoordinatesAsWorkedOutByHand) {
  // The controller maps the walker's state to its mesh coordinates (WalkerState::to_mesh) and acts
  // there: a state put down at kPoint (flat ground, period 2 like the mesh) gets the hand-worked
  // blend of the tests above, to the rounding of the coordinates' round trip.
  const ModelParams model;
  const Terrain terrain = Terrain::flat(2.0);
  auto t = hand_table();
  t->value[kV1] = 0.0;
  const WalkerState s = WalkerState::from_mesh(model, terrain, {kPoint[0], kPoint[1], kPoint[2], kPoint[3]});
  const Controller barycentric = policy_controller(model, terrain, t, kBarycentric, kFallback);
  const Action a = barycentric(s);
  EXPECT_NEAR(a.alpha_des, 80.0 / 3.0 * kDeg, 1e-9);
  EXPECT_NEAR(a.impulse, 7.0 / 6.0, 1e-9);
  const Action raw = policy_controller(model, terrain, t, kRaw, kFallback)(s);
  EXPECT_NEAR(raw.alpha_des, 30.0 * kDeg, 1e-9);
  EXPECT_NEAR(raw.impulse, 1.375, 1e-9);
  // The same state one period on: the same action.
  WalkerState later = s;
  later.x += 2.0;
  EXPECT_NEAR(barycentric(later).alpha_des, 80.0 / 3.0 * kDeg, 1e-9);
  // A state outside the mesh (X3m = -3.5 below its range) has no policy: the fallback.
  const WalkerState outside = WalkerState::from_mesh(model, terrain, {0.3, -0.5, -3.5, 1.0});
  for (ControllerKind mode : {kBarycentric, ControllerKind::kPolicyNearest})
    expect_action(policy_controller(model, terrain, t, mode, kFallback)(outside), 25.0, 0.5);
}

// ---------------------------------------------------------------------------------------------
// The value lookahead on a two-action toy. Its choice is argmax over actions of
// q = distance + gamma * J(landing), a fall scoring 0 (controllers.hpp). The test computes q from
// StepSimulator::step's own outcomes and a value function J that is affine in X2m, which the
// barycentric interpolation reproduces exactly (test_mesh.cpp), so J(landing) = c0 + c1 * X2m'.

namespace {

struct Toy {
  ModelParams model;
  ControlParams control;
  Terrain terrain = Terrain::flat();
  WalkerState s0;  // the flat-ground 30° gait's neighbourhood (docs/model.md)
  Toy() : s0(WalkerState::from_mesh(model, terrain, {0.0, -0.49, -1.03, 0.65})) {}
};

/// The paper's mesh ranges with a few nodes; J = c0 + c1 * X2m at every node.
std::shared_ptr<PolicyTable> affine_value_table(const ActionSet& actions, double c0, double c1) {
  auto t = std::make_shared<PolicyTable>();
  const MeshSpec paper = MeshSpec::paper();
  t->mesh = MeshSpec{{4, 8, 6, 6}, paper.min, paper.max};
  t->actions = actions;
  t->gamma = 0.9;
  const Mesh mesh(t->mesh);
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
    t->policy.push_back(0);
    t->value.push_back(c0 + c1 * mesh.node_coords(k).x2);
  }
  return t;
}

}  // namespace

TEST(ValueLookahead, TakesTheLongerStepWhenTheValueIsFlat) {
  Toy toy;
  StepSimulator sim(toy.model, toy.control, toy.terrain);
  const ActionSet actions{{26.0 * kDeg, 34.0 * kDeg}, {2.0}};
  const StepOutcome short_step = sim.step(toy.s0, actions.action(0));
  const StepOutcome long_step = sim.step(toy.s0, actions.action(1));
  ASSERT_TRUE(short_step.ok && long_step.ok);
  ASSERT_GT(long_step.distance, short_step.distance + 0.02);  // the toy's premise
  // J = 3 everywhere: q = d + 0.9 * 3, so the longer step wins (listed second: not the tie-break).
  const Action a = value_lookahead_controller(sim, affine_value_table(actions, 3.0, 0.0))(toy.s0);
  EXPECT_EQ(a.alpha_des, 34.0 * kDeg);
  EXPECT_EQ(a.impulse, 2.0);
}

TEST(ValueLookahead, TakesTheShorterStepWhenItLandsWhereTheValueIsEnoughHigher) {
  Toy toy;
  StepSimulator sim(toy.model, toy.control, toy.terrain);
  const ActionSet actions{{26.0 * kDeg, 34.0 * kDeg}, {2.0}};
  const StepOutcome s = sim.step(toy.s0, actions.action(0)), l = sim.step(toy.s0, actions.action(1));
  ASSERT_TRUE(s.ok && l.ok);
  const double xs = s.next.to_mesh(toy.model, toy.terrain).x2, xl = l.next.to_mesh(toy.model, toy.terrain).x2;
  ASSERT_GT(xs - xl, 0.01);  // the longer step lands with its swing toe farther behind
  const Mesh mesh(affine_value_table(actions, 0.0, 0.0)->mesh);
  Barycentric b;
  ASSERT_TRUE(mesh.interpolate(s.next.to_mesh(toy.model, toy.terrain), b));  // both land inside the
  ASSERT_TRUE(mesh.interpolate(l.next.to_mesh(toy.model, toy.terrain), b));  // mesh: J applies
  const double gamma = 0.9;
  // q_short - q_long = (d_s - d_l) + gamma c1 (xs - xl). With c1 = 2 (d_l - d_s) / (gamma (xs - xl))
  // it is +(d_l - d_s) > 0, so the shorter step wins. With c1 = 0.95 (d_l - d_s) / (gamma (xs - xl))
  // it is -0.05 (d_l - d_s) < 0, so the longer one does; without the discount it would be
  // (0.95 / 0.9 - 1) (d_l - d_s) > 0: this one also checks that gamma multiplies J.
  const double c_flip = 2.0 * (l.distance - s.distance) / (gamma * (xs - xl));
  const double c_near = 0.95 * (l.distance - s.distance) / (gamma * (xs - xl));
  EXPECT_EQ(value_lookahead_controller(sim, affine_value_table(actions, 5.0, c_flip))(toy.s0).alpha_des,
            26.0 * kDeg);
  EXPECT_EQ(value_lookahead_controller(sim, affine_value_table(actions, 5.0, c_near))(toy.s0).alpha_des,
            34.0 * kDeg);
}

TEST(ValueLookahead, AFallScoresZeroWhateverTheValueWhereItWouldLand) {
  Toy toy;
  StepSimulator sim(toy.model, toy.control, toy.terrain);
  // With a 3 kg m/s toe-off, alpha_des = 10° ends with the hip on the ground and 30° walks
  // (checked below). The fall is listed first, so that the tie-break alone would take it, and the
  // value function is high everywhere, so that only the fall rule rejects it.
  const ActionSet actions{{10.0 * kDeg, 30.0 * kDeg}, {3.0}};
  ASSERT_FALSE(sim.step(toy.s0, actions.action(0)).ok);
  ASSERT_TRUE(sim.step(toy.s0, actions.action(1)).ok);
  EXPECT_EQ(value_lookahead_controller(sim, affine_value_table(actions, 1000.0, 0.0))(toy.s0).alpha_des,
            30.0 * kDeg);
  // Without a toe-off every set point falls backward from here: each scores 0 and the first in the
  // action set's order is kept (q > best, best starting below 0).
  const ActionSet falling{{20.0 * kDeg, 30.0 * kDeg}, {0.0}};
  ASSERT_FALSE(sim.step(toy.s0, falling.action(0)).ok);
  ASSERT_FALSE(sim.step(toy.s0, falling.action(1)).ok);
  EXPECT_EQ(value_lookahead_controller(sim, affine_value_table(falling, 1000.0, 0.0))(toy.s0).alpha_des,
            20.0 * kDeg);
}
