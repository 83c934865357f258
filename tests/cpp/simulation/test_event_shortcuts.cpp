// The event location's shortcuts change no result: one event function evaluated alone
// (SwingSystem::event) equals it among all (events), and the graze samples skipped under
// SwingSystem::graze_rate_bound (IntegratorParams::bound_grazes) change no step's outcome, bit for
// bit, because the bound holds along real swings.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/swing_system.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "event_location.hpp"
#include "test_helpers.hpp"

using namespace cgopt;

namespace {

using test_support::random_mesh_states;

/// The rough preset with two steps added (a riser up and one down): the bound must step aside.
Terrain rough_with_steps() {
  const Terrain r = terrain_preset("rough").terrain;
  return Terrain::from_knots(r.knot_x(), r.knot_h(), r.period(), r.grade(), {},
                             {{1.005, 0.03}, {4.503, -0.04}});
}

std::vector<Terrain> terrains() {
  return {Terrain::flat(),
          terrain_preset("rough").terrain,
          terrain_preset("mild_bumps").terrain,
          terrain_preset("downhill").terrain,
          terrain_preset("piecewise_gaps").terrain,
          rough_with_steps()};
}

SimulatorParams odeint(bool bound_grazes) {
  SimulatorParams sp = test_support::with_integrator(IntegratorKind::kOdeint);
  sp.integrator.bound_grazes = bound_grazes;
  return sp;
}

}  // namespace

TEST(GrazeBound, SkippingSamplesChangesNoOutcomeBitForBit) {
  int compared = 0, ok = 0;
  for (ToeExtension extension : {ToeExtension::kWhenClear, ToeExtension::kAtVertical}) {
    ModelParams p;
    p.toe_extension = extension;
    for (const Terrain& t : terrains()) {
      StepSimulator with(p, ControlParams{}, t, odeint(true)), without(p, ControlParams{}, t, odeint(false));
      with.set_measure_hip_work(true);
      without.set_measure_hip_work(true);
      for (const WalkerState& s : random_mesh_states(p, t, 120, 11)) {
        for (double impulse : {0.0, 2.0}) {
          for (double alpha_deg : {15.0, 30.0, 45.0}) {
            const Action a{alpha_deg * kDeg, impulse};
            const StepOutcome x = with.step(s, a), y = without.step(s, a);
            ++compared;
            ok += x.ok;
            ASSERT_EQ(x.ok, y.ok);
            ASSERT_EQ(x.failure, y.failure);
            EXPECT_TRUE(test_support::bit_identical(x.end, y.end));
            EXPECT_TRUE(test_support::bit_identical(x.next, y.next));
            EXPECT_EQ(x.duration, y.duration);
            EXPECT_EQ(x.extension_time, y.extension_time);
            EXPECT_EQ(x.hip_work, y.hip_work);
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 2 * 6 * 120 * 6);
  EXPECT_GT(ok, compared / 10);  // a comparison of failures only would prove little
}

TEST(GrazeBound, BoundsTheGrazeFunctionsRateAlongRealSwings) {
  // Along swings sampled every millisecond, over windows up to 50 ms (the largest internal step),
  // every sample's graze function stays within rate_bound * (t - t_start) of its value at the
  // window's start and within rate_bound * (t_end - t) of its value at the end: what the skip uses.
  ModelParams p;
  int windows = 0;
  for (const Terrain& t : terrains()) {
    StepSimulator sim(p, ControlParams{}, t, odeint(true));
    for (const WalkerState& s : random_mesh_states(p, t, 40, 5)) {
      Trajectory tr;
      tr.dt = 1e-3;
      const StepOutcome o = sim.step(s, {30 * kDeg, 2.0}, &tr);
      if (o.gate_time < 0.0) continue;
      SwingSystem sys;
      sys.model = &p;
      const ControlParams control;
      sys.control = &control;
      sys.terrain = &t;
      sys.toe_x = s.x;
      sys.toe_y = t.height(s.x);
      sys.alpha_des = 30 * kDeg;
      for (SwingPhase phase : {SwingPhase::kRetracted, SwingPhase::kControlled}) {
        sys.phase = phase;
        const std::size_t n = tr.t.size();
        for (std::size_t i = 0; i + 1 < n; i += 7) {
          if (tr.t[i] < o.gate_time) continue;  // the passive phase has no graze function
          for (std::size_t k : {i + 1, i + 10, i + 50}) {
            if (k >= n) break;
            const double bound = sys.graze_rate_bound(tr.y[i], tr.y[k], tr.t[k] - tr.t[i]);
            if (!(bound < HUGE_VAL)) continue;  // a riser in reach: no bound is claimed
            ++windows;
            const double ga = sys.graze_function(tr.y[i]), gb = sys.graze_function(tr.y[k]);
            for (std::size_t j = i + 1; j < k; ++j) {
              const double g = sys.graze_function(tr.y[j]);
              EXPECT_LE(std::abs(g - ga), bound * (tr.t[j] - tr.t[i]) + 1e-12) << "window " << i << ".." << k;
              EXPECT_LE(std::abs(g - gb), bound * (tr.t[k] - tr.t[j]) + 1e-12) << "window " << i << ".." << k;
            }
          }
        }
      }
    }
  }
  EXPECT_GT(windows, 1000);
}

TEST(GrazeBound, NoBoundWithARiserInReachOrANonFiniteState) {
  ModelParams p;
  const ControlParams control;
  const Terrain t = rough_with_steps();
  SwingSystem sys;
  sys.model = &p;
  sys.control = &control;
  sys.terrain = &t;
  sys.phase = SwingPhase::kControlled;
  // Legs 30 deg apart about the vertical, the swing toe l (2 sin 15 deg) = 0.518 m ahead of the
  // stance toe, moving at 2 m/s at most (the bound's speed) for 10 ms: reach 2 cm.
  const SwingVector y{M_PI / 2 - M_PI / 12, M_PI + M_PI / 6, -1.0, 1.0};
  const double dx = p.leg_length() * 2 * std::sin(M_PI / 12);
  sys.toe_x = 1.005 - dx - 0.01;  // the riser at 1.005 lies 1 cm ahead of the swing toe
  EXPECT_EQ(sys.graze_rate_bound(y, y, 0.01), HUGE_VAL);
  sys.toe_x = 1.005 - dx - 0.05;  // 5 cm behind it: out of reach
  sys.toe_y = t.height(sys.toe_x);
  const double bound = sys.graze_rate_bound(y, y, 0.01);
  // Speed 2 l (|dtheta1| + |dtheta1 + dtheta2|) = 2 m/s, times 1 + the steepest slope.
  EXPECT_DOUBLE_EQ(bound, 2.0 * p.leg_length() * (1.0 + t.max_abs_slope()));
  EXPECT_GT(t.max_abs_slope(), 0.1);
  SwingVector bad = y;
  bad[2] = NAN;
  EXPECT_EQ(sys.graze_rate_bound(y, bad, 0.01), HUGE_VAL);
}

TEST(SwingSystemEvent, EqualsTheFunctionAmongAllBitForBit) {
  ModelParams p;
  const ControlParams control;
  int compared = 0;
  for (const Terrain& t : terrains()) {
    SwingSystem sys;
    sys.model = &p;
    sys.control = &control;
    sys.terrain = &t;
    test_support::RandomMeshCoords random(9);
    for (int i = 0; i < 200; ++i) {
      const MeshCoords m = random.over(t.period());
      sys.toe_x = m.x1;
      sys.toe_y = t.height(m.x1);
      const SwingVector y{0.3 + 2.5 * (i % 17) / 17.0, M_PI + m.x2, m.dtheta1, m.dtheta2};
      for (SwingPhase phase : {SwingPhase::kPassive, SwingPhase::kRetracted, SwingPhase::kControlled}) {
        for (bool crossing : {true, false}) {
          sys.phase = phase;
          sys.watch_crossing = crossing;
          sys.gate_angle = crossing ? M_PI / 2 : 1.9;  // the gate, or a torque window opening before it
          std::array<double, SwingSystem::kNumEvents> g{};
          sys.events(y, g);
          for (int e = 0; e < SwingSystem::kNumEvents; ++e) {
            EXPECT_EQ(sys.event(e, y), g[e]) << "event " << e;
            ++compared;
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 6 * 200 * 3 * 2 * 5);
}

TEST(GrazeBound, SkipsTheSamplesItKeepsClearAndEvaluatesThemWhereTheNextFires) {
  // locate_graze on a stand-in dense output (the state linear in t), counting its evaluations.
  ModelParams p;
  const ControlParams control;
  const Terrain t = Terrain::flat();
  SwingSystem sys;
  sys.model = &p;
  sys.control = &control;
  sys.terrain = &t;
  sys.phase = SwingPhase::kControlled;
  const double dt = 0.01;
  // Stance leg 10 deg past vertical, swing leg 35 deg from it: the toe 7.9 cm up.
  const SwingVector ya{M_PI / 2 - 10 * kDeg, M_PI + 35 * kDeg, -1.0, 0.0};
  int evaluations = 0;
  const auto run = [&](const SwingVector& yb, double bound) {
    evaluations = 0;
    auto interp = [&](double time, SwingVector& y) {
      ++evaluations;
      for (int i = 0; i < 4; ++i) y[i] = ya[i] + (yb[i] - ya[i]) * time / dt;
    };
    return locate_graze(sys, 0.0, sys.graze_function(ya), dt, sys.graze_function(yb), bound, 2, interp);
  };
  // Consistent with its rates and clear of the ground: the bound skips both samples.
  SwingVector yb = ya;
  yb[0] -= dt;
  const double bound = sys.graze_rate_bound(ya, yb, dt);
  ASSERT_LT(bound * dt / 3, sys.graze_function(ya));
  EXPECT_FALSE(run(yb, bound).has_value());
  EXPECT_EQ(evaluations, 0);
  EXPECT_FALSE(run(yb, HUGE_VAL).has_value());
  EXPECT_EQ(evaluations, 2);
  // The legs close (the toe dips below the ground by the second sample; the clearance is 1.9 cm at
  // the first). With a rate bound that keeps only the first sample clear, the second fires and
  // the first is evaluated after all as the bracket's start: the root every sample gives, bit for bit.
  SwingVector closing = ya;
  closing[1] = M_PI + 5 * kDeg;
  const auto full = run(closing, HUGE_VAL);
  ASSERT_TRUE(full.has_value());
  const double g0 = sys.graze_function(ya), h = dt / 3;
  const auto lazy = run(closing, 0.75 * g0 / h);  // g0 > B h, g0 < 2 B h: sample 1 skipped only
  ASSERT_TRUE(lazy.has_value());
  EXPECT_EQ(lazy->t, full->t);
  EXPECT_EQ(lazy->event, full->event);
  // A bound that wrongly skips a sample already in the ground: the step is sampled again in full.
  SwingVector deep = ya;
  deep[1] = M_PI - 10 * kDeg;
  const auto full_deep = run(deep, HUGE_VAL);
  const auto wrong = run(deep, 0.75 * g0 / h);
  ASSERT_TRUE(full_deep.has_value() && wrong.has_value());
  EXPECT_EQ(wrong->t, full_deep->t);
}
