// The step simulator: strike location, agreement of the two integrators, every failure reason.
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/simulation/step_simulator.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {

using test_support::with_integrator;

SimulatorParams params(IntegratorKind kind, double rtol = 1e-8) { return with_integrator(kind, rtol); }

double swing_toe_clearance(const ModelParams& p, const Terrain& t, const WalkerState& s) {
  return test_support::swing_toe(p, t, s).clearance;
}

/// Random post-collision states over the paper's mesh ranges at X1m = 0 (seeded).
std::vector<MeshCoords> mesh_samples(int n, unsigned seed) {
  test_support::RandomMeshCoords random(seed);
  std::vector<MeshCoords> out;
  for (int i = 0; i < n; ++i) out.push_back(random.at(0.0));
  return out;
}
}  // namespace

TEST(StepSimulator, HeelStrikeLiesOnTheTerrain) {
  const ModelParams p;
  for (const Terrain& t :
       {Terrain::flat(), Terrain::constant_slope(-4 * kDeg), Terrain::constant_slope(3 * kDeg)})
    for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
      StepSimulator sim(p, ControlParams{}, t, params(kind));
      int strikes = 0;
      for (const MeshCoords& m : mesh_samples(60, 1)) {
        const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, m), Action{30 * kDeg, 2.0});
        if (!o.ok) continue;
        ++strikes;
        EXPECT_NEAR(swing_toe_clearance(p, t, o.end), 0.0, 1e-10);
        EXPECT_GT(o.distance, 0.0);
        // The next state is a post-collision state with both toes on the ground.
        EXPECT_NEAR(swing_toe_clearance(p, t, o.next), 0.0, 1e-10);
        EXPECT_NEAR(o.next.x - o.start.x, o.end.swing_toe_dx(p), 1e-12);
      }
      EXPECT_GT(strikes, 5) << to_string(kind);
    }
}

TEST(StepSimulator, IntegratorsAgreeOnOutcomesAndNextStates) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator fast(p, ControlParams{}, t, params(IntegratorKind::kOdeint, 1e-9));
  StepSimulator ref(p, ControlParams{}, t, params(IntegratorKind::kCvode, 1e-11));
  int ok = 0, compared = 0;
  for (const MeshCoords& m : mesh_samples(150, 7))
    for (double impulse : {0.0, 2.0})
      for (double alpha : {20 * kDeg, 35 * kDeg}) {
        const WalkerState s = WalkerState::from_mesh(p, t, m);
        const StepOutcome a = fast.step(s, {alpha, impulse});
        const StepOutcome b = ref.step(s, {alpha, impulse});
        ++compared;
        ASSERT_EQ(a.failure, b.failure) << "x2=" << m.x2 << " d1=" << m.dtheta1 << " d2=" << m.dtheta2;
        if (!a.ok) continue;
        ++ok;
        EXPECT_NEAR(a.next.x, b.next.x, 1e-6);
        EXPECT_NEAR(a.next.theta1, b.next.theta1, 1e-6);
        EXPECT_NEAR(a.next.theta2, b.next.theta2, 1e-6);
        EXPECT_NEAR(a.next.dtheta1, b.next.dtheta1, 1e-6);
        EXPECT_NEAR(a.next.dtheta2, b.next.dtheta2, 1e-6);
        EXPECT_NEAR(a.duration, b.duration, 1e-6);
      }
  EXPECT_GT(ok, compared / 10);
}

TEST(StepSimulator, ZeroImpulseStartsFromTheMeshStateItself) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, {0.0, -0.5, -1.5, 3.0});
  const StepOutcome o = sim.step(s, {30 * kDeg, 0.0});
  EXPECT_EQ(o.launch.theta1, s.theta1);
  EXPECT_EQ(o.launch.dtheta2, s.dtheta2);
  const StepOutcome with = sim.step(s, {30 * kDeg, 2.0});
  EXPECT_LT(with.launch.dtheta1, s.dtheta1);  // the toe-off speeds the stance leg forward
}

TEST(StepSimulator, TorqueIsZeroUntilTheStanceLegIsVertical) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  Trajectory tr;
  tr.dt = 0.002;
  const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, {0.0, -0.7, -1.9, 3.6}), {30 * kDeg, 2.0}, &tr);
  ASSERT_TRUE(o.ok) << to_string(o.failure);
  ASSERT_GT(o.gate_time, 0.0);
  bool torque_after_gate = false;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    if (i > 0) EXPECT_GT(tr.t[i], tr.t[i - 1]);
    if (tr.t[i] < o.gate_time - 1e-9) {
      EXPECT_EQ(tr.torque[i], 0.0);
      EXPECT_GT(tr.y[i][0], M_PI / 2 - 1e-9);
    } else if (tr.torque[i] != 0.0) {
      torque_after_gate = true;
    }
  }
  EXPECT_TRUE(torque_after_gate);
  EXPECT_NEAR(tr.t.back(), o.duration, 1e-12);
}

// --- every failure reason, provoked ---

TEST(StepFailures, FellBackwardWhenTooSlowToPassVertical) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, {0.0, -0.6, -0.4, 0.0}), {0.5, 0.0});
  EXPECT_EQ(o.failure, StepFailure::kFellBackward);
  EXPECT_LT(o.gate_time, 0.0);
}

TEST(StepFailures, HipHitsTheGroundWhenTheSwingLegIsHeldBehind) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{400, 40}, t);
  const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, {0.0, -0.2, -1.5, -0.1}), {-0.5, 0.0});
  EXPECT_EQ(o.failure, StepFailure::kHipHitGround);
  const WalkerPoints w = walker_points(p, o.end, 0.0);
  EXPECT_NEAR(w.hip.y(), 0.0, 1e-9);
}

TEST(StepFailures, TimeLimit) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  SimulatorParams sp;
  sp.max_step_time = 0.05;
  StepSimulator sim(p, ControlParams{}, t, sp);
  const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, {0.0, -0.5, -1.5, 3.0}), {0.5, 2.0});
  EXPECT_EQ(o.failure, StepFailure::kTimeLimit);
  EXPECT_NEAR(o.duration, 0.05, 1e-12);
}

TEST(StepFailures, LandedInGap) {
  const ModelParams p;
  const Terrain flat = Terrain::flat();
  StepSimulator probe(p, ControlParams{}, flat);
  const WalkerState s = WalkerState::from_mesh(p, flat, {1.0, -0.7, -1.9, 3.6});
  const StepOutcome ok = probe.step(s, {30 * kDeg, 2.0});
  ASSERT_TRUE(ok.ok);
  const double land = ok.next.x;
  const Terrain gappy = Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {{land - 0.05, land + 0.05}});
  StepSimulator sim(p, ControlParams{}, gappy);
  EXPECT_EQ(sim.step(s, {30 * kDeg, 2.0}).failure, StepFailure::kLandedInGap);
}

TEST(StepFailures, ScuffWhenTheLegsCrossAfterTheGate) {
  ModelParams p;
  p.toe_extension = ToeExtension::kAtVertical;  // the toe is extended as the legs cross
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, {0.0, -0.5, -1.8, 3.0});
  const StepOutcome o = sim.step(s, {0.49, 2.0});
  EXPECT_EQ(o.failure, StepFailure::kScuff);
  EXPECT_GT(o.gate_time, 0.0);
  EXPECT_LE(o.end.swing_toe_dx(p), 1e-6);  // the toe met the ground at the stance toe
  // A telescoping toe passes the stance toe retracted.
  p.toe_extension = ToeExtension::kWhenClear;
  StepSimulator telescoping(p, ControlParams{}, t);
  EXPECT_NE(telescoping.step(s, {0.49, 2.0}).failure, StepFailure::kScuff);
}

TEST(StepFailures, ScuffWhenTheToeExtendsIntoTheGround) {
  // A bump under the swing toe's path, higher than the toe when the stance leg passes vertical.
  ModelParams p;
  p.toe_extension = ToeExtension::kAtVertical;
  const Terrain flat = Terrain::flat();
  StepSimulator probe(p, ControlParams{}, flat);
  const WalkerState s = WalkerState::from_mesh(p, flat, {1.0, -0.7, -1.9, 3.6});
  Trajectory tr;
  const StepOutcome o = probe.step(s, {30 * kDeg, 2.0}, &tr);
  ASSERT_TRUE(o.ok);
  // Where is the swing toe at the gate?
  PassiveSwing ps = probe.begin(s, 2.0);
  ASSERT_TRUE(ps.reached_gate);
  const WalkerState gate{s.x, ps.gate_y[0], ps.gate_y[1], ps.gate_y[2], ps.gate_y[3]};
  const WalkerPoints w = walker_points(p, gate, 0.0);
  const double xt = flat.wrap(w.swing_toe.x()), ht = w.swing_toe.y();
  const double half_width = 0.5 * std::abs(xt - s.x);
  ASSERT_GT(half_width, 0.002);
  const Terrain bump =
      Terrain::from_knots({0.0, xt - half_width, xt, xt + half_width}, {0.0, 0.0, ht + 0.05, 0.0}, 7.0);
  ASSERT_NEAR(bump.height(s.x), 0.0, 1e-12);
  StepSimulator sim(p, ControlParams{}, bump);
  EXPECT_EQ(sim.step(s, {30 * kDeg, 2.0}).failure, StepFailure::kScuff);
  // A telescoping toe waits until it is clear of the bump.
  p.toe_extension = ToeExtension::kWhenClear;
  StepSimulator telescoping(p, ControlParams{}, bump);
  const StepOutcome later = telescoping.step(s, {30 * kDeg, 2.0});
  EXPECT_GT(later.extension_time, later.gate_time);
}

TEST(StepFailures, AirborneAfterAHugeToeOff) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, {0.0, -0.6, -1.6, 4.0});
  EXPECT_TRUE(sim.step(s, {0.5, 2.0}).ok);
  EXPECT_EQ(sim.step(s, {0.5, 100.0}).failure, StepFailure::kAirborne);
  // Whenever a step is airborne, the leading toe really moves up off flat ground after the toe-off.
  for (const MeshCoords& m : mesh_samples(200, 3)) {
    const WalkerState x = WalkerState::from_mesh(p, t, m);
    const bool airborne = sim.step(x, {0.5, 2.0}).failure == StepFailure::kAirborne;
    EXPECT_EQ(airborne, leading_toe_velocity_after_toe_off(p, rewind(p, x), 2.0).y() >= 0.0);
  }
}

TEST(StepFailures, IntegratorFailureIsReportedNotThrown) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    SimulatorParams sp = params(kind);
    sp.integrator.max_internal_steps = 2;
    sp.integrator.max_step = 1e-3;
    StepSimulator sim(p, ControlParams{}, t, sp);
    const StepOutcome o = sim.step(WalkerState::from_mesh(p, t, {0.0, -0.5, -1.5, 3.0}), {0.5, 2.0});
    EXPECT_EQ(o.failure, StepFailure::kIntegratorFailure) << to_string(kind);
    EXPECT_FALSE(o.message.empty());
  }
}

TEST(StepFailures, NamesAreDistinct) {
  std::set<std::string> names;
  for (int i = 0; i < kNumStepFailures; ++i) names.insert(to_string(static_cast<StepFailure>(i)));
  EXPECT_EQ(static_cast<int>(names.size()), kNumStepFailures);
}
