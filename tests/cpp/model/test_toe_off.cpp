// The toe-off models (toe_off.hpp): one post-collision state for all three, the plain heel strike
// at P = 0, impulses and energies from the free walker's impulse equations, and each airborne test
// as defined.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {
const ToeOffModel kModels[] = {ToeOffModel::kSequential, ToeOffModel::kSimultaneous, ToeOffModel::kUnchecked};
const Eigen::Vector2d kUp(0.0, 1.0);

ModelParams with_toe_off(ToeOffModel model) {
  ModelParams p;
  p.toe_off = model;
  return p;
}

/// Pre-collision states of random post-collision states on flat ground (seeded).
std::vector<WalkerState> pre_states(const ModelParams& p, int n, unsigned seed) {
  test_support::RandomMeshCoords random(seed);
  std::vector<WalkerState> out;
  for (int i = 0; i < n; ++i)
    out.push_back(rewind(p, WalkerState::from_mesh(p, Terrain::flat(), random.at(1.0))));
  return out;
}

double cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

/// Positions of the walker's points with the trailing toe at (x, y): q = (x, y, theta1, theta2).
WalkerPoints points_at(const ModelParams& p, const Eigen::Vector4d& q) {
  WalkerPoints w = walker_points(p, WalkerState{0.0, q[2], q[3], 0.0, 0.0}, 0.0);
  const Eigen::Vector2d o(q[0], q[1]);
  return {w.stance_toe + o, w.stance_mass + o, w.hip + o, w.swing_mass + o, w.swing_toe + o};
}

/// Angular momenta of the free walker at configuration q with floating-base velocity v, from
/// the point masses by central differences: the whole walker's about the leading toe, and the
/// trailing leg's about the hip.
Eigen::Vector2d momenta(const ModelParams& p, const Eigen::Vector4d& q, const Eigen::Vector4d& v) {
  const double h = 1e-6;
  const WalkerPoints r = points_at(p, q), a = points_at(p, q + h * v), b = points_at(p, q - h * v);
  auto vel = [h](const Eigen::Vector2d& x, const Eigen::Vector2d& y) -> Eigen::Vector2d {
    return (x - y) / (2 * h);
  };
  const Eigen::Vector2d lead = r.swing_toe;
  const double whole = p.m * cross(r.stance_mass - lead, vel(a.stance_mass, b.stance_mass)) +
                       p.mh * cross(r.hip - lead, vel(a.hip, b.hip)) +
                       p.m * cross(r.swing_mass - lead, vel(a.swing_mass, b.swing_mass));
  const double trailing = p.m * cross(r.stance_mass - r.hip, vel(a.stance_mass, b.stance_mass));
  return {whole, trailing};
}
}  // namespace

TEST(ToeOff, NamesRoundTrip) {
  for (ToeOffModel m : kModels) EXPECT_EQ(toe_off_model_from_string(to_string(m)), m);
  EXPECT_THROW(toe_off_model_from_string("both"), std::invalid_argument);
  EXPECT_EQ(to_string(AirborneReason::kGroundPulls), "ground_pulls");
}

TEST(ToeOff, EveryModelGivesTheHeelStrikesPostCollisionState) {
  for (const WalkerState& pre : pre_states(ModelParams{}, 200, 1))
    for (double P : {0.0, 0.7, 2.0}) {
      const WalkerState expected = heel_strike(ModelParams{}, pre, P);
      for (ToeOffModel m : kModels) {
        const ToeOffStrike k = toe_off_strike(with_toe_off(m), pre, P, kUp, kUp);
        EXPECT_EQ(k.post.dtheta1, expected.dtheta1);
        EXPECT_EQ(k.post.dtheta2, expected.dtheta2);
        // The free walker's impulse solution: the leading toe at rest, the leading leg's absolute
        // rate and minus the relative rate are the new stance and swing rates.
        const Eigen::Vector4d& v = k.velocity_after;
        EXPECT_NEAR(v[2] + v[3], expected.dtheta1, 1e-12);
        EXPECT_NEAR(-v[3], expected.dtheta2, 1e-12);
      }
    }
}

TEST(ToeOff, ImpulsesBalanceTheAngularMomenta) {
  // Through the push and the strike together: the whole walker's momentum about the leading toe
  // changes by the push's moment (the ground impulse acts at that toe), and the trailing leg's
  // about the hip not at all (the push acts along it, through the hip).
  const ModelParams p;
  for (const WalkerState& pre : pre_states(p, 50, 2)) {
    const double P = 1.5;
    const ToeOffStrike k = toe_off_strike(p, pre, P, kUp, kUp);
    const Eigen::Vector4d q(0.0, 0.0, pre.theta1, pre.theta2);
    const Eigen::Vector2d before = momenta(p, q, Eigen::Vector4d(0.0, 0.0, pre.dtheta1, pre.dtheta2));
    const Eigen::Vector2d after = momenta(p, q, k.velocity_after);
    const WalkerPoints w = points_at(p, q);
    const Eigen::Vector2d e1(std::cos(pre.theta1), std::sin(pre.theta1));
    EXPECT_NEAR(after[0] - before[0], cross(w.stance_toe - w.swing_toe, P * e1), 1e-7);
    EXPECT_NEAR(after[1], before[1], 1e-7);
    // The leading toe ends at rest.
    const WalkerPoints a = points_at(p, q + 1e-6 * k.velocity_after),
                       b = points_at(p, q - 1e-6 * k.velocity_after);
    EXPECT_NEAR(((a.swing_toe - b.swing_toe) / 2e-6).norm(), 0.0, 1e-7);
  }
}

TEST(ToeOff, ZeroImpulseIsThePlainHeelStrikeForEveryModel) {
  const Terrain t = terrain_preset("mild_bumps").terrain;
  for (ToeOffModel m : kModels) {
    const ModelParams p = with_toe_off(m);
    for (const WalkerState& pre : pre_states(p, 50, 3)) {
      const ToeOffStrike k = toe_off_strike(p, pre, 0.0, kUp, kUp);
      const WalkerState plain = heel_strike(p, pre);
      EXPECT_EQ(k.post.theta1, plain.theta1);
      EXPECT_EQ(k.post.dtheta1, plain.dtheta1);
      EXPECT_EQ(k.post.dtheta2, plain.dtheta2);
      EXPECT_EQ(k.toe_off_work, 0.0);
    }
    // A step with P = 0 starts its swing from the mesh state itself, and never goes airborne.
    StepSimulator sim(p, ControlParams{}, t);
    const WalkerState s = WalkerState::from_mesh(p, t, {2.0, -0.5, -1.2, 1.0});
    const StepOutcome o = sim.step(s, {30 * kDeg, 0.0});
    EXPECT_EQ(o.launch.dtheta1, s.dtheta1);
    EXPECT_EQ(o.launch.dtheta2, s.dtheta2);
    EXPECT_NE(o.failure, StepFailure::kAirborne);
  }
}

TEST(ToeOff, EnergiesFromTheImpulsesCloseTheBalance) {
  // Pre-collision kinetic energy + the push's work - the strike's loss = the post-collision
  // kinetic energy, each computed separately (push work from the toe's velocity, the loss by
  // Carnot's theorem, the two ends from the pinned walker's mass matrix).
  const ModelParams p;
  for (const WalkerState& pre : pre_states(p, 100, 4))
    for (double P : {0.0, 1.0, 2.0}) {
      const ToeOffStrike k = toe_off_strike(p, pre, P, kUp, kUp);
      EXPECT_GE(k.toe_off_work, 0.0);
      EXPECT_GE(k.collision_loss, 0.0);
      const double before = kinetic_energy(p, pre), after = kinetic_energy(p, k.post);
      EXPECT_NEAR(before + k.toe_off_work - k.collision_loss, after, 1e-10 * (1.0 + before));
      if (P == 0.0) {
        EXPECT_EQ(k.toe_off_work, 0.0);
      } else {  // the push adds energy, more for a larger push
        EXPECT_GT(k.toe_off_work, 0.0);
        EXPECT_LT(k.toe_off_work, toe_off_strike(p, pre, 2.0 * P, kUp, kUp).toe_off_work);
      }
    }
}

TEST(ToeOff, EachAirborneTestIsAsDefined) {
  const Eigen::Vector2d lead_n(0.1, 1.0), trail_n(-0.05, 1.0);  // gently sloped ground
  int sequential = 0, simultaneous = 0, differ = 0, total = 0;
  for (const WalkerState& pre : pre_states(ModelParams{}, 300, 5))
    for (double P : {0.5, 1.0, 2.0, 3.0}) {
      const ToeOffStrike a = toe_off_strike(with_toe_off(ToeOffModel::kSequential), pre, P, lead_n, trail_n);
      const ToeOffStrike b =
          toe_off_strike(with_toe_off(ToeOffModel::kSimultaneous), pre, P, lead_n, trail_n);
      const ToeOffStrike c = toe_off_strike(with_toe_off(ToeOffModel::kUnchecked), pre, P, lead_n, trail_n);
      ++total;
      EXPECT_EQ(a.airborne != AirborneReason::kNone, a.lead_velocity_after_push.dot(lead_n) >= 0.0);
      const bool pulls = b.ground_impulse.dot(lead_n) <= 0.0;
      const bool stays = b.trail_velocity_after.dot(trail_n) <= 0.0;
      EXPECT_EQ(b.airborne, pulls   ? AirborneReason::kGroundPulls
                            : stays ? AirborneReason::kTrailingToeStays
                                    : AirborneReason::kNone);
      EXPECT_EQ(c.airborne, AirborneReason::kNone);
      // The impulses and energies do not depend on the model, only the verdict does.
      EXPECT_EQ(a.ground_impulse, b.ground_impulse);
      EXPECT_EQ(a.collision_loss, c.collision_loss);
      sequential += a.airborne != AirborneReason::kNone;
      simultaneous += b.airborne != AirborneReason::kNone;
      differ += (a.airborne != AirborneReason::kNone) != (b.airborne != AirborneReason::kNone);
    }
  EXPECT_GT(sequential, 0);
  EXPECT_LT(sequential, total);
  EXPECT_GT(differ, 0);  // the two physical tests are not the same test
  // A huge push lifts the leading toe under both physical models.
  const WalkerState pre = pre_states(ModelParams{}, 1, 6)[0];
  EXPECT_NE(toe_off_strike(with_toe_off(ToeOffModel::kSequential), pre, 100.0, kUp, kUp).airborne,
            AirborneReason::kNone);
  EXPECT_NE(toe_off_strike(with_toe_off(ToeOffModel::kSimultaneous), pre, 100.0, kUp, kUp).airborne,
            AirborneReason::kNone);
}

TEST(ToeOff, TheSequentialVerdictFlipsWhereTheLeadingToeStopsDescending) {
  // The leading toe's velocity after the push is affine in the impulse P (v(P) = v(0) + P M^-1 J'
  // e1 through the trailing toe): its normal component n . v(P) = a + b P is zero at P0 = -a / b.
  // The sequential test calls the walker airborne exactly when the toe no longer descends,
  // n . v >= 0: a push that leaves it rising at 1e-6 m/s is airborne, one that leaves it
  // descending at 1e-6 m/s is not.
  const ModelParams p = with_toe_off(ToeOffModel::kSequential);
  int checked = 0;
  for (const WalkerState& pre : pre_states(p, 40, 8)) {
    const double a = leading_toe_velocity_after_toe_off(p, pre, 0.0).dot(kUp);
    const double b = leading_toe_velocity_after_toe_off(p, pre, 1.0).dot(kUp) - a;
    if (!(a < 0.0 && b > 1e-3)) continue;  // descending before the push, lifted by it
    const double p_up = (1e-6 - a) / b, p_down = (-1e-6 - a) / b;
    ASSERT_NEAR(leading_toe_velocity_after_toe_off(p, pre, p_up).dot(kUp), 1e-6, 1e-12);
    EXPECT_EQ(toe_off_strike(p, pre, p_up, kUp, kUp).airborne, AirborneReason::kLeadingToeLeaves);
    EXPECT_EQ(toe_off_strike(p, pre, p_down, kUp, kUp).airborne, AirborneReason::kNone);
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(ToeOff, StepSimulatorUsesTheModelsVerdict) {
  const Terrain t = Terrain::flat();
  for (ToeOffModel m : kModels) {
    const ModelParams p = with_toe_off(m);
    StepSimulator sim(p, ControlParams{}, t);
    for (const WalkerState& pre : pre_states(p, 100, 7)) {
      const WalkerState s = heel_strike(p, pre);
      const ToeOffStrike k = toe_off_strike(p, rewind(p, s), 2.0, kUp, kUp);
      const StepOutcome o = sim.step(s, {30 * kDeg, 2.0});
      EXPECT_EQ(o.failure == StepFailure::kAirborne, k.airborne != AirborneReason::kNone) << to_string(m);
      if (o.failure != StepFailure::kAirborne) EXPECT_EQ(o.launch.dtheta1, k.post.dtheta1);
    }
  }
}
