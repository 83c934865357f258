// Heel strike and toe-off: conserved momenta computed independently from point positions and
// velocities; positions continuous; rewind and collide inverse to each other.
#include <cmath>

#include <gtest/gtest.h>

#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/terrain/terrain.hpp"

using namespace cgopt;

namespace {
double cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

struct PointVelocities {
  WalkerPoints r, v;
};

/// Positions and velocities (central differences along dq) of the pinned walker's points.
PointVelocities point_velocities(const ModelParams& p, const WalkerState& s) {
  const double h = 1e-6;
  WalkerState a = s, b = s;
  a.theta1 += h * s.dtheta1;
  a.theta2 += h * s.dtheta2;
  b.theta1 -= h * s.dtheta1;
  b.theta2 -= h * s.dtheta2;
  const WalkerPoints pa = walker_points(p, a, 0.0), pb = walker_points(p, b, 0.0);
  auto d = [h](const Eigen::Vector2d& x, const Eigen::Vector2d& y) -> Eigen::Vector2d {
    return (x - y) / (2 * h);
  };
  PointVelocities out;
  out.r = walker_points(p, s, 0.0);
  out.v = {d(pa.stance_toe, pb.stance_toe), d(pa.stance_mass, pb.stance_mass), d(pa.hip, pb.hip),
           d(pa.swing_mass, pb.swing_mass), d(pa.swing_toe, pb.swing_toe)};
  return out;
}

double whole_momentum(const ModelParams& p, const PointVelocities& k, const Eigen::Vector2d& about) {
  return p.m * cross(k.r.stance_mass - about, k.v.stance_mass) + p.mh * cross(k.r.hip - about, k.v.hip) +
         p.m * cross(k.r.swing_mass - about, k.v.swing_mass);
}

/// A pre-collision state on flat ground: swing toe ahead on the ground, moving down.
WalkerState pre_strike_state(const ModelParams& p) {
  const Terrain flat = Terrain::flat();
  const WalkerState post = WalkerState::from_mesh(p, flat, {1.0, -0.5, -1.2, 1.1});
  return rewind(p, post);
}
}  // namespace

TEST(Impact, MomentaMapsAgreeWithPointMasses) {
  const ModelParams p;
  const WalkerState s{0.0, 1.4, 3.5, -1.1, 0.7};
  const PointVelocities k = point_velocities(p, s);
  const Eigen::Vector2d pre = pre_strike_momentum_map(p, s.q()) * s.dq();
  EXPECT_NEAR(pre[0], whole_momentum(p, k, k.r.swing_toe), 1e-8);
  EXPECT_NEAR(pre[1], p.m * cross(k.r.stance_mass - k.r.hip, k.v.stance_mass), 1e-8);
  const Eigen::Vector2d post = post_strike_momentum_map(p, s.q()) * s.dq();
  EXPECT_NEAR(post[0], whole_momentum(p, k, k.r.stance_toe), 1e-8);
  EXPECT_NEAR(post[1], p.m * cross(k.r.swing_mass - k.r.hip, k.v.swing_mass), 1e-8);
}

TEST(Impact, HeelStrikeConservesBothAngularMomenta) {
  for (const ModelParams& p : {ModelParams{}, ModelParams::goswami()}) {
    const WalkerState pre = pre_strike_state(p);
    const WalkerState post = heel_strike(p, pre);
    // Whole walker about the striking toe, trailing leg about the hip, each in its own frame.
    const Eigen::Vector2d before = pre_strike_momentum_map(p, pre.q()) * pre.dq();
    const Eigen::Vector2d after = post_strike_momentum_map(p, post.q()) * post.dq();
    EXPECT_NEAR(before[0], after[0], 1e-12);
    EXPECT_NEAR(before[1], after[1], 1e-12);
  }
}

TEST(Impact, PositionsAreContinuousAndLegsSwap) {
  const ModelParams p;
  const WalkerState pre = pre_strike_state(p);
  const WalkerState post = heel_strike(p, pre);
  const WalkerPoints a = walker_points(p, pre, 0.0), b = walker_points(p, post, 0.0);
  EXPECT_NEAR((a.hip - b.hip).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.swing_toe - b.stance_toe).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.stance_toe - b.swing_toe).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.stance_mass - b.swing_mass).norm(), 0.0, 1e-12);
  EXPECT_NEAR(post.alpha(), -pre.alpha(), 1e-12);
}

TEST(Impact, HeelStrikeLosesKineticEnergy) {
  const ModelParams p;
  const WalkerState pre = pre_strike_state(p);
  EXPECT_LT(kinetic_energy(p, heel_strike(p, pre)), kinetic_energy(p, pre));
}

TEST(Impact, RewindThenCollideIsTheIdentity) {
  const Terrain flat = Terrain::flat();
  for (const ModelParams& p : {ModelParams{}, ModelParams::uniform_rods()})  // point masses and rods
    for (double x2 : {-0.8, -0.5, -0.2})
      for (double d1 : {-2.5, -1.0})
        for (double d2 : {0.0, 2.0, 4.5}) {
          const WalkerState s = WalkerState::from_mesh(p, flat, {2.0, x2, d1, d2});
          const WalkerState back = heel_strike(p, rewind(p, s));
          EXPECT_NEAR(back.x, s.x, 1e-12);
          EXPECT_NEAR(back.theta1, s.theta1, 1e-12);
          EXPECT_NEAR(back.theta2, s.theta2, 1e-12);
          EXPECT_NEAR(back.dtheta1, s.dtheta1, 1e-12);
          EXPECT_NEAR(back.dtheta2, s.dtheta2, 1e-12);
          const WalkerState pre = rewind(p, s);
          const WalkerState again = rewind(p, heel_strike(p, pre));
          EXPECT_NEAR(again.dtheta1, pre.dtheta1, 1e-12);
          EXPECT_NEAR(again.dtheta2, pre.dtheta2, 1e-12);
        }
}

TEST(Impact, ToeOffAddsItsMomentAboutTheLeadingToeOnly) {
  // Floating-base check: the impulse P e(theta1) at the trailing toe changes the angular momentum
  // about the leading toe by (r_trail - r_lead) x P e1 and not the trailing leg's about the hip.
  const ModelParams p;
  const WalkerState pre = pre_strike_state(p);
  const double P = 2.0;
  const WalkerState with = heel_strike(p, pre, P), without = heel_strike(p, pre, 0.0);
  const Eigen::Vector2d a = post_strike_momentum_map(p, with.q()) * with.dq();
  const Eigen::Vector2d b = post_strike_momentum_map(p, without.q()) * without.dq();
  const WalkerPoints w = walker_points(p, pre, 0.0);
  const Eigen::Vector2d e1(std::cos(pre.theta1), std::sin(pre.theta1));
  EXPECT_NEAR(a[0] - b[0], cross(w.stance_toe - w.swing_toe, P * e1), 1e-12);
  EXPECT_NEAR(a[1], b[1], 1e-12);
  // The impulse pushes the walker forward and up: more energy after the strike.
  EXPECT_GT(kinetic_energy(p, with), kinetic_energy(p, without));
}

TEST(Impact, ZeroImpulseLeavesTheLeadingToeMovingDown) {
  const ModelParams p;
  const WalkerState pre = pre_strike_state(p);
  const Eigen::Vector2d v0 = leading_toe_velocity_after_toe_off(p, pre, 0.0);
  EXPECT_LT(v0.y(), 0.0);
  // A huge impulse lifts it: the walker goes airborne.
  EXPECT_GT(leading_toe_velocity_after_toe_off(p, pre, 100.0).y(), 0.0);
}
