// When the swing toe extends (ModelParams::toe_extension), the exact geometry of a leg crossing
// with the toe extended, and a stance leg past horizontal as a fall.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {

ModelParams with_extension(ToeExtension option) {
  ModelParams p;
  p.toe_extension = option;
  return p;
}

SimulatorParams integrator(IntegratorKind kind) { return test_support::with_integrator(kind); }

using test_support::bit_identical;
using test_support::swing_toe;
using test_support::SwingToe;

using test_support::random_mesh_states;

// The flat-ground period-one gait at alpha_des = 28 deg under PD + 2 kg m/s with a telescoping
// toe (found by cgopt.find_fixed_point): its legs cross after the stance leg is vertical.
const MeshCoords kCrossingGait{0.0, -0.4650, -1.0659, 0.6028};
}  // namespace

TEST(ToeExtension, NamesRoundTrip) {
  for (ToeExtension o : {ToeExtension::kAtVertical, ToeExtension::kWhenClear})
    EXPECT_EQ(toe_extension_from_string(to_string(o)), o);
  EXPECT_THROW(toe_extension_from_string("vertical"), std::invalid_argument);
}

TEST(ToeExtension, BothOptionsGiveBitIdenticalStepsWhenTheToeIsClearAtVertical) {
  const ModelParams av = with_extension(ToeExtension::kAtVertical);
  const ModelParams wc = with_extension(ToeExtension::kWhenClear);
  for (const Terrain& t :
       {Terrain::flat(), terrain_preset("rough").terrain, terrain_preset("downhill").terrain}) {
    StepSimulator a(av, ControlParams{}, t), b(wc, ControlParams{}, t);
    int compared = 0;
    for (const WalkerState& s : random_mesh_states(av, t, 400, 3)) {
      for (double impulse : {0.0, 2.0}) {
        const PassiveSwing passive = a.begin(s, impulse);
        if (!passive.reached_gate || passive.outcome.gate_time <= 0.0) continue;
        const WalkerState gate = WalkerState::from_y(s.x, Eigen::Vector4d(passive.gate_y.data()));
        const SwingToe toe = swing_toe(av, t, gate);
        if (!(toe.dx > 0.0 && toe.clearance > 0.0)) continue;  // legs crossed before vertical, toe clear
        const StepOutcome oa = a.step(s, {30 * kDeg, impulse}), ob = b.step(s, {30 * kDeg, impulse});
        ++compared;
        EXPECT_EQ(oa.ok, ob.ok);
        EXPECT_EQ(oa.failure, ob.failure);
        EXPECT_TRUE(bit_identical(oa.end, ob.end));
        EXPECT_TRUE(bit_identical(oa.next, ob.next));
        EXPECT_EQ(oa.duration, ob.duration);
        EXPECT_EQ(oa.distance, ob.distance);
        EXPECT_EQ(oa.extension_time, oa.gate_time);
        EXPECT_EQ(ob.extension_time, ob.gate_time);
      }
    }
    EXPECT_GT(compared, 100);
  }
}

TEST(ToeExtension, WhenClearExtendsAtTheFirstInstantTheToeIsAheadAndClear) {
  const Terrain t = Terrain::flat();
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    const ModelParams wc = with_extension(ToeExtension::kWhenClear);
    StepSimulator sim(wc, ControlParams{}, t, integrator(kind));
    const WalkerState s = WalkerState::from_mesh(wc, t, kCrossingGait);
    Trajectory tr;
    tr.dt = 1e-4;
    const StepOutcome o = sim.step(s, {28 * kDeg, 2.0}, &tr);
    ASSERT_TRUE(o.ok) << to_string(o.failure);
    EXPECT_TRUE(o.legs_crossed_after_gate);
    EXPECT_GT(o.extension_time, o.gate_time + 0.01);
    EXPECT_LT(o.extension_time, o.duration);
    // Before the extension the toe was never both ahead and clear; after it, it is above the
    // ground until the strike.
    int before = 0, after = 0;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      const WalkerState w = WalkerState::from_y(s.x, Eigen::Vector4d(tr.y[i].data()));
      const SwingToe toe = swing_toe(wc, t, w);
      if (tr.t[i] > o.gate_time && tr.t[i] < o.extension_time - 1e-9) {
        EXPECT_LE(std::min(toe.dx, toe.clearance), 1e-12) << "t = " << tr.t[i];
        ++before;
      } else if (tr.t[i] > o.extension_time + 1e-9 && tr.t[i] < o.duration - 1e-9) {
        EXPECT_GT(toe.clearance, 0.0) << "t = " << tr.t[i];
        EXPECT_GT(toe.dx, 0.0);
        ++after;
      }
    }
    EXPECT_GT(before, 50);
    EXPECT_GT(after, 50);
    // The same step with the toe extended at vertical drives it into the ground.
    StepSimulator at(with_extension(ToeExtension::kAtVertical), ControlParams{}, t, integrator(kind));
    EXPECT_EQ(at.step(s, {28 * kDeg, 2.0}).failure, StepFailure::kScuff);
  }
}

TEST(ToeExtension, BothIntegratorsLocateTheExtensionInstant) {
  const Terrain t = terrain_preset("mild_bumps").terrain;
  const ModelParams wc = with_extension(ToeExtension::kWhenClear);
  StepSimulator a(wc, ControlParams{}, t, integrator(IntegratorKind::kOdeint));
  StepSimulator b(wc, ControlParams{}, t, integrator(IntegratorKind::kCvode));
  int delayed = 0;
  for (const WalkerState& s : random_mesh_states(wc, t, 600, 5)) {
    const StepOutcome oa = a.step(s, {28 * kDeg, 2.0}), ob = b.step(s, {28 * kDeg, 2.0});
    if (oa.extension_time <= oa.gate_time || ob.extension_time <= ob.gate_time) continue;
    ++delayed;
    EXPECT_NEAR(oa.extension_time, ob.extension_time, 1e-5);
    EXPECT_EQ(oa.failure, ob.failure);
    if (oa.ok && ob.ok) EXPECT_NEAR(oa.next.x, ob.next.x, 1e-5);
  }
  EXPECT_GT(delayed, 30);
}

// A swing leg that passes the stance leg after vertical with the toe extended brings the toe to
// the stance toe's point, moving down at (90 deg - theta1) below the horizontal: it scuffs on
// level ground or a gentle drop, and clears where the ground ahead falls away more steeply.
TEST(ToeExtension, AtVerticalCrossingScuffsUnlessTheGroundAheadFallsAwayFaster) {
  const ModelParams av = with_extension(ToeExtension::kAtVertical);
  auto drop_at_1m = [](double angle) {  // level to x = 1, then down at `angle` by 0.5 m tan(angle)
    const double depth = 0.5 * std::tan(angle);
    return Terrain::from_knots({0.0, 1.0, 1.5, 5.0, 6.9}, {0.0, 0.0, -depth, -depth, 0.0}, 7.0);
  };
  const MeshCoords start{1.0, -0.75, -3.0, 1.633};
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    for (const auto& [terrain, clears] :
         {std::pair{Terrain::flat(), false}, {drop_at_1m(5 * kDeg), false}, {drop_at_1m(45 * kDeg), true}}) {
      StepSimulator sim(av, ControlParams{}, terrain, integrator(kind));
      const StepOutcome o = sim.step(WalkerState::from_mesh(av, terrain, start), {30 * kDeg, 0.0});
      EXPECT_TRUE(o.legs_crossed_after_gate);
      EXPECT_EQ(o.ok, clears) << to_string(o.failure);
      if (!clears) {
        EXPECT_EQ(o.failure, StepFailure::kScuff);
        EXPECT_NEAR(swing_toe(av, terrain, o.end).dx, 0.0, 1e-9);  // at the stance toe
      } else {
        EXPECT_GT(o.distance, 0.2);
        // The telescoping toe, extended at the same crossing, lands in the same place.
        StepSimulator wc(with_extension(ToeExtension::kWhenClear), ControlParams{}, terrain,
                         integrator(kind));
        const StepOutcome w = wc.step(WalkerState::from_mesh(av, terrain, start), {30 * kDeg, 0.0});
        ASSERT_TRUE(w.ok);
        EXPECT_NEAR(w.next.x, o.next.x, 1e-8);
        EXPECT_NEAR(w.next.dtheta1, o.next.dtheta1, 1e-6);
      }
    }
  }
}

TEST(ToeExtension, StanceLegPastHorizontalIsAFallNeverAStrike) {
  // A 3 m cliff 5 cm ahead of the stance toe: the swing toe cannot reach the ground below while
  // the stance leg is above horizontal.
  const Terrain cliff = Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {}, {{1.05, -3.0}, {5.0, 3.0}});
  for (ToeExtension option : {ToeExtension::kAtVertical, ToeExtension::kWhenClear}) {
    const ModelParams p = with_extension(option);
    StepSimulator sim(p, ControlParams{}, cliff);
    int forward = 0;
    for (double x2 : {-0.3, -0.5, -0.7})
      for (double d1 : {-1.0, -1.5, -2.5})
        for (double d2 : {0.5, 3.0, 5.0})
          for (double alpha : {20.0, 30.0, 45.0}) {
            const StepOutcome o =
                sim.step(WalkerState::from_mesh(p, cliff, {1.0, x2, d1, d2}), {alpha * kDeg, 0.0});
            if (o.ok) {
              EXPECT_GT(o.end.theta1, 0.0);
              EXPECT_LT(o.next.x, 1.05);  // any strike is on the upper level
            }
            if (o.failure == StepFailure::kFellForward) {
              ++forward;
              EXPECT_NEAR(o.end.theta1, 0.0, 1e-9);
            }
          }
    EXPECT_GT(forward, 30) << to_string(option);
  }
  EXPECT_EQ(to_string(StepFailure::kFellForward), "fell_forward");
}

TEST(ToeExtension, AStrikeRightAfterTheExtensionIsFoundByBothIntegrators) {
  // The toe extends and comes down again within one integrator step: the strike must be located
  // from a clearance that starts at rounding level, not taken at the restart (regression: odeint
  // reported a scuff at dx ~ 1e-13 here, CVODE a step).
  const ModelParams wc = with_extension(ToeExtension::kWhenClear);
  const Terrain t = terrain_preset("piecewise_gaps").terrain;
  const WalkerState s = WalkerState::from_mesh(wc, t, {4.9515, -0.3682, -2.8396, 4.9205});
  StepSimulator a(wc, ControlParams{}, t, integrator(IntegratorKind::kOdeint));
  StepSimulator b(wc, ControlParams{}, t, integrator(IntegratorKind::kCvode));
  const StepOutcome oa = a.step(s, {0.7444, 0.0}), ob = b.step(s, {0.7444, 0.0});
  ASSERT_TRUE(oa.ok) << to_string(oa.failure);
  ASSERT_TRUE(ob.ok) << to_string(ob.failure);
  EXPECT_NEAR(oa.duration, ob.duration, 1e-6);
  EXPECT_NEAR(oa.next.x, ob.next.x, 1e-6);
}
