// The step's model and control options (issues 28, 30): the torque window keeps a passive phase
// passive and the shared part of a step valid; the torque limit holds along a swing; every toe-off
// timing applies its push where it says and P = 0 is no toe-off; the collision's double-support
// test; and the energy ledger closes under every option.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/control/trial.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/simulation/action_steps.hpp"
#include "cgopt/simulation/energy_ledger.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "test_helpers.hpp"

using namespace cgopt;
using test_support::bit_identical;

namespace {
/// The 28 deg flat-ground gait's post-collision state (tests/cpp/simulation/test_energy_ledger.cpp).
const MeshCoords kGaitStart{0.0, -0.465, -1.0659, 0.6028};

std::vector<WalkerState> mesh_states(const ModelParams& p, const Terrain& t, int n, unsigned seed) {
  test_support::RandomMeshCoords random(seed);
  std::vector<WalkerState> out;
  for (int i = 0; i < n; ++i) out.push_back(WalkerState::from_mesh(p, t, random.at(0.0)));
  return out;
}

bool same_outcome(const StepOutcome& a, const StepOutcome& b) {
  return a.ok == b.ok && a.failure == b.failure && a.duration == b.duration && bit_identical(a.end, b.end) &&
         (!a.ok || bit_identical(a.next, b.next)) && bit_identical(a.launch, b.launch);
}

/// A model or control variant, named.
struct Variant {
  std::string name;
  ModelParams model;
  ControlParams control;
};

std::vector<Variant> every_option() {
  std::vector<Variant> v;
  auto add = [&v](const std::string& name, const std::function<void(ModelParams&, ControlParams&)>& set) {
    Variant x{name, {}, {}};
    set(x.model, x.control);
    v.push_back(x);
  };
  add("defaults", [](ModelParams&, ControlParams&) {});
  add("uniform_rod", [](ModelParams& m, ControlParams&) { m.legs = LegMass::kUniformRod; });
  add("goswami masses", [](ModelParams& m, ControlParams&) { m = ModelParams::goswami(); });
  add("mh/m = 4, a/l = 0.3",
      [](ModelParams& m, ControlParams&) { m = ModelParams::with_mass_distribution(4, 0.3); });
  add("swing_leg_only",
      [](ModelParams& m, ControlParams&) { m.hip_torque_forces = HipTorqueForces::kSwingLegOnly; });
  add("after_strike", [](ModelParams& m, ControlParams&) { m.toe_off_timing = ToeOffTiming::kAfterStrike; });
  add("before_next_strike",
      [](ModelParams& m, ControlParams&) { m.toe_off_timing = ToeOffTiming::kBeforeNextStrike; });
  add("trailing_toe_lifts",
      [](ModelParams& m, ControlParams&) { m.collision = CollisionModel::kTrailingToeLifts; });
  add("from_strike", [](ModelParams&, ControlParams& c) { c.torque_window = TorqueWindow::kFromStrike; });
  add("from_stance_angle 100", [](ModelParams&, ControlParams& c) {
    c.torque_window = TorqueWindow::kFromStanceAngle;
    c.torque_on_angle = 100 * kDeg;
  });
  add("torque_limit 4", [](ModelParams&, ControlParams& c) { c.torque_limit = 4.0; });
  add("rods, from_strike, limit 8, after_strike", [](ModelParams& m, ControlParams& c) {
    m.legs = LegMass::kUniformRod;
    m.toe_off_timing = ToeOffTiming::kAfterStrike;
    c.torque_window = TorqueWindow::kFromStrike;
    c.torque_limit = 8.0;
  });
  return v;
}

SimulatorParams tight() { return test_support::with_integrator(IntegratorKind::kOdeint, 1e-11); }
}  // namespace

TEST(TorqueWindow, AfterVerticalLeavesThePassivePhaseBitForBit) {
  // The gains and the limit cannot change the swing before the gate: the state there is the
  // passive walker's to the last bit.
  const ModelParams p;
  const Terrain t = Terrain::flat();
  ControlParams limited;
  limited.torque_limit = 3.0;
  StepSimulator passive(p, ControlParams::passive(), t), pd(p, ControlParams{}, t), sat(p, limited, t);
  int gates = 0;
  for (const WalkerState& s : mesh_states(p, t, 40, 3)) {
    const PassiveSwing a = passive.begin(s, 2.0), b = pd.begin(s, 2.0), c = sat.begin(s, 2.0);
    ASSERT_EQ(a.reached_gate, b.reached_gate);
    EXPECT_FALSE(b.torque_on_before_gate);
    if (!a.reached_gate) continue;
    ++gates;
    EXPECT_EQ(a.outcome.gate_time, b.outcome.gate_time);
    EXPECT_EQ(a.gate_y, b.gate_y);
    EXPECT_EQ(a.gate_y, c.gate_y);
  }
  EXPECT_GT(gates, 10);
}

TEST(TorqueWindow, FromStrikeTheTorqueActsFromTheFirstInstant) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  ControlParams c;
  c.torque_window = TorqueWindow::kFromStrike;
  StepSimulator sim(p, c, t), paper(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, kGaitStart);
  const PassiveSwing begun = sim.begin(s, 2.0);
  EXPECT_TRUE(begun.torque_on_before_gate);
  EXPECT_EQ(begun.torque_on_time, 0.0);
  Trajectory tr;
  tr.dt = 0.002;
  const StepOutcome o = sim.step(s, {28 * kDeg, 2.0}, &tr);
  ASSERT_GT(tr.t.size(), 3u);
  EXPECT_EQ(tr.t[0], 0.0);
  EXPECT_EQ(tr.torque[0], c.pd_torque(28 * kDeg, o.launch.theta2 - M_PI, o.launch.dtheta2));
  EXPECT_NE(tr.torque[0], 0.0);
  EXPECT_GT(tr.y[0][0], M_PI / 2);  // before vertical
  const StepOutcome q = paper.step(s, {28 * kDeg, 2.0});
  EXPECT_NE(o.gate_time, q.gate_time);  // the torque changed the swing before the gate
}

TEST(TorqueWindow, FromStanceAngleSharesThePassiveSwingUpToThatAngle) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  ControlParams c;
  c.torque_window = TorqueWindow::kFromStanceAngle;
  c.torque_on_angle = 100 * kDeg;
  StepSimulator sim(p, c, t), paper(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, kGaitStart);
  ASSERT_GT(s.theta1, 100 * kDeg);
  const PassiveSwing begun = sim.begin(s, 2.0);
  ASSERT_TRUE(begun.torque_on_before_gate);
  EXPECT_NEAR(begun.torque_on_y[0], 100 * kDeg, 1e-10);
  EXPECT_GT(begun.torque_on_time, 0.0);
  Trajectory a, b;
  a.dt = b.dt = 0.002;
  sim.step(s, {28 * kDeg, 2.0}, &a);
  paper.step(s, {28 * kDeg, 2.0}, &b);
  int before = 0, powered = 0;
  for (std::size_t i = 0; i < a.t.size() && i < b.t.size(); ++i) {
    if (a.t[i] < begun.torque_on_time) {  // the passive prefix: the same integration, bit for bit
      EXPECT_EQ(a.y[i], b.y[i]);
      EXPECT_EQ(a.torque[i], 0.0);
      ++before;
    } else if (a.y[i][0] > M_PI / 2 && a.torque[i] != 0.0) {
      ++powered;  // between 100 and 90 deg: powered, where the paper's walker is passive
      if (b.y[i][0] > M_PI / 2) EXPECT_EQ(b.torque[i], 0.0);
    }
  }
  EXPECT_GT(before, 5);
  EXPECT_GT(powered, 5);
}

TEST(TorqueWindow, SharedStepsEqualSingleStepsUnderEveryWindow) {
  const ModelParams p;
  const Terrain t = terrain_preset("mild_bumps").terrain;
  const std::vector<double> alphas{20 * kDeg, 28 * kDeg, 36 * kDeg};
  for (TorqueWindow w :
       {TorqueWindow::kAfterVertical, TorqueWindow::kFromStrike, TorqueWindow::kFromStanceAngle}) {
    ControlParams c;
    c.torque_window = w;
    c.torque_on_angle = 105 * kDeg;
    StepSimulator shared(p, c, t), single(p, c, t);
    int ok = 0;
    for (const WalkerState& s : mesh_states(p, t, 25, 5))
      for (double impulse : {0.0, 2.0})
        for_each_alpha_step(shared, s, impulse, alphas, [&](int i, const StepOutcome& o) {
          EXPECT_TRUE(same_outcome(o, single.step(s, {alphas[i], impulse}))) << to_string(w);
          ok += o.ok;
        });
    EXPECT_GT(ok, 10) << to_string(w);
  }
}

TEST(TorqueLimit, HoldsAlongTheSwing) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  ControlParams c;
  c.torque_limit = 4.0;
  StepSimulator sim(p, c, t);
  Trajectory tr;
  tr.dt = 0.001;
  sim.step(WalkerState::from_mesh(p, t, {0.0, -0.7, -1.9, 3.6}), {40 * kDeg, 2.0}, &tr);
  double peak = 0.0;
  for (double tau : tr.torque) peak = std::max(peak, std::abs(tau));
  EXPECT_EQ(peak, 4.0);  // reached, never exceeded
}

TEST(ToeOffTiming, ZeroImpulseIsNoToeOffUnderEveryTiming) {
  const Terrain t = terrain_preset("mild_bumps").terrain;
  StepSimulator paper(ModelParams{}, ControlParams{}, t);
  for (ToeOffTiming timing : {ToeOffTiming::kAfterStrike, ToeOffTiming::kBeforeNextStrike}) {
    ModelParams p;
    p.toe_off_timing = timing;
    StepSimulator sim(p, ControlParams{}, t);
    for (const WalkerState& s : mesh_states(p, t, 30, 8))
      EXPECT_TRUE(same_outcome(sim.step(s, {28 * kDeg, 0.0}), paper.step(s, {28 * kDeg, 0.0})))
          << to_string(timing);
  }
}

TEST(ToeOffTiming, AfterStrikePushesTheTrailingLegAtTheStartOfTheSwing) {
  ModelParams p;
  p.toe_off_timing = ToeOffTiming::kAfterStrike;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, kGaitStart);
  const StepOutcome o = sim.step(s, {28 * kDeg, 2.0});
  ASSERT_NE(o.failure, StepFailure::kAirborne);
  EXPECT_EQ(o.launch.theta1, s.theta1);  // an impulse moves no angle
  EXPECT_EQ(o.launch.theta2, s.theta2);
  const ToeOffStrike push = toe_off_after_strike(p, s, 2.0, {0, 1}, {0, 1});
  EXPECT_TRUE(bit_identical(o.launch, push.post));
  // The push's work is the kinetic energy it adds (the held stance toe does no work).
  EXPECT_NEAR(kinetic_energy(p, o.launch) - kinetic_energy(p, s), push.toe_off_work, 1e-12);
  EXPECT_GT(push.toe_off_work, 0.0);
  // The stance toe's ground impulse pulls (the push stretches the stance leg): a bilateral pin.
  for (const WalkerState& w : mesh_states(p, t, 30, 4))
    EXPECT_LT(toe_off_after_strike(p, w, 2.0, {0, 1}, {0, 1}).ground_impulse.y(), 0.0);
}

TEST(ToeOffTiming, AfterStrikeLaunchesAsTheRewoundPushWhereNeitherIsAirborne) {
  // With the stance toe pinned either way, push-then-strike and strike-then-push solve one impulse
  // problem (the same applied impulse along the same leg, the same constraint at the leading toe):
  // the same launch state; the two timings differ in their airborne tests and in how the ledger
  // splits the push's work and the strike's loss.
  ModelParams after;
  after.toe_off_timing = ToeOffTiming::kAfterStrike;
  const Terrain t = Terrain::flat();
  StepSimulator a(after, ControlParams{}, t), r(ModelParams{}, ControlParams{}, t);
  int compared = 0;
  for (const WalkerState& s : mesh_states(after, t, 60, 12)) {
    const PassiveSwing x = a.begin(s, 2.0), y = r.begin(s, 2.0);
    if (x.outcome.failure == StepFailure::kAirborne || y.outcome.failure == StepFailure::kAirborne) continue;
    ++compared;
    EXPECT_NEAR(x.outcome.launch.dtheta1, y.outcome.launch.dtheta1, 1e-12);
    EXPECT_NEAR(x.outcome.launch.dtheta2, y.outcome.launch.dtheta2, 1e-12);
    EXPECT_NEAR(x.outcome.launch.theta1, y.outcome.launch.theta1, 1e-12);  // rewound swaps twice
  }
  EXPECT_GT(compared, 10);
}

TEST(ToeOffTiming, BeforeNextStrikePushesAtTheEndOfTheStep) {
  ModelParams p;
  p.toe_off_timing = ToeOffTiming::kBeforeNextStrike;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t), none(p, ControlParams{}, t);
  const WalkerState s = WalkerState::from_mesh(p, t, kGaitStart);
  const StepOutcome o = sim.step(s, {28 * kDeg, 2.0});
  const StepOutcome q = none.step(s, {28 * kDeg, 0.0});
  ASSERT_TRUE(o.ok && q.ok);
  EXPECT_TRUE(bit_identical(o.launch, s));   // no push at the start ...
  EXPECT_TRUE(bit_identical(o.end, q.end));  // ... the same swing ...
  const WalkerState pushed = heel_strike(p, o.end, 2.0);
  EXPECT_TRUE(bit_identical(o.next, pushed));  // ... and the push just before the strike
  EXPECT_FALSE(bit_identical(o.next, q.next));
}

TEST(Collision, TrailingToeLiftsFailsOnlyStrikesThatDriveTheTrailingToeIntoTheGround) {
  ModelParams p;
  p.collision = CollisionModel::kTrailingToeLifts;
  const Terrain t = Terrain::flat();
  StepSimulator checked(p, ControlParams{}, t), plastic(ModelParams{}, ControlParams{}, t);
  int stays = 0, lifts = 0;
  for (const WalkerState& s : mesh_states(p, t, 200, 21)) {
    const StepOutcome o = checked.step(s, {28 * kDeg, 0.0});
    const bool into_ground = swing_toe_velocity(p, s).y() < 0.0;
    if (into_ground) {
      EXPECT_EQ(o.failure, StepFailure::kTrailingToeStays);
      ++stays;
    } else {
      EXPECT_TRUE(same_outcome(o, plastic.step(s, {28 * kDeg, 0.0})));
      ++lifts;
    }
  }
  EXPECT_GT(stays, 5);
  EXPECT_GT(lifts, 5);
}

TEST(EnergyLedgerOptions, ClosesUnderEveryOption) {
  const Terrain t = terrain_preset("mild_bumps").terrain;
  for (const Variant& v : every_option()) {
    StepSimulator sim(v.model, v.control, t, tight());
    sim.set_measure_hip_work(true);
    int ok = 0, steps = 0;
    for (const WalkerState& s : mesh_states(v.model, t, 30, 2))
      for (double impulse : {0.0, 2.0, 4.0}) {
        const StepOutcome o = sim.step(s, {28 * kDeg, impulse});
        const StepEnergy e = step_energy(v.model, t, o, impulse);
        ++steps;
        ok += o.ok;
        // A saturating torque has kinks, where the hip work's quadrature loses its order.
        EXPECT_NEAR(e.residual(), 0.0, v.control.torque_limit > 0.0 ? 1e-6 : 1e-8)
            << v.name << " " << to_string(o.failure);
        EXPECT_NEAR(e.launch_kinetic + e.launch_potential,
                    v.model.toe_off_timing == ToeOffTiming::kBeforeNextStrike
                        ? e.pre_strike
                        : e.pre_strike + e.toe_off_work - e.collision_loss,
                    1e-9)
            << v.name;
        EXPECT_GE(e.toe_off_work, 0.0);
        EXPECT_GE(e.collision_loss, -1e-12);
      }
    EXPECT_GT(ok, steps / 20) << v.name;
  }
}

TEST(EnergyLedgerOptions, EachStepStartsWithTheEnergyThePreviousOneEndedUnderEveryTiming) {
  const Terrain t = Terrain::flat();
  for (ToeOffTiming timing :
       {ToeOffTiming::kRewound, ToeOffTiming::kAfterStrike, ToeOffTiming::kBeforeNextStrike}) {
    ModelParams p;
    p.toe_off_timing = timing;
    StepSimulator sim(p, ControlParams{}, t, tight());
    TrialParams tp;
    tp.duration = 6.0;
    const TrialResult r =
        run_trial(sim, WalkerState::from_mesh(p, t, kGaitStart), fixed_action({28 * kDeg, 2.0}), tp);
    ASSERT_GE(r.steps.size(), 3u) << to_string(timing) << " " << to_string(r.failure);
    for (std::size_t i = 0; i + 1 < r.steps.size(); ++i)
      EXPECT_NEAR(r.steps[i + 1].energy.pre_strike, r.steps[i].energy.end, 1e-10) << to_string(timing);
    for (const TrialStep& st : r.steps) EXPECT_NEAR(st.energy.residual(), 0.0, 1e-8) << to_string(timing);
  }
}

TEST(EnergyLedgerOptions, ALargerImpulseAddsTheWorkTheLedgerReports) {
  const Terrain t = Terrain::flat();
  for (ToeOffTiming timing : {ToeOffTiming::kRewound, ToeOffTiming::kAfterStrike}) {
    ModelParams p;
    p.toe_off = ToeOffModel::kUnchecked;  // larger pushes than the airborne test allows, too
    p.toe_off_timing = timing;
    StepSimulator sim(p, ControlParams{}, t, tight());
    sim.set_measure_hip_work(true);
    const WalkerState s = WalkerState::from_mesh(p, t, kGaitStart);
    const StepEnergy zero = step_energy(p, t, sim.step(s, {28 * kDeg, 0.0}), 0.0);
    double previous = 0.0;
    for (double impulse : {2.0, 3.0, 4.0, 6.0}) {
      const StepOutcome o = sim.step(s, {28 * kDeg, impulse});
      const StepEnergy e = step_energy(p, t, o, impulse);
      EXPECT_GT(e.toe_off_work, previous) << impulse;
      previous = e.toe_off_work;
      // The launch energy exceeds the push-free one by the push's work less the extra strike loss.
      const double launch = e.launch_kinetic + e.launch_potential;
      const double launch0 = zero.launch_kinetic + zero.launch_potential;
      EXPECT_NEAR(launch - launch0, e.toe_off_work - (e.collision_loss - zero.collision_loss), 1e-10);
      if (timing == ToeOffTiming::kAfterStrike) EXPECT_EQ(e.collision_loss, zero.collision_loss);
    }
  }
}
