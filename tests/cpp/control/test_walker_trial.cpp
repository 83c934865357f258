// Trials of a Walker: the recorded steps are the walker's closed-form map iterated, the trial's
// time is the steps' durations summed and stops the trial, a fall or a mesh exit ends it, and a
// policy is looked up at the nearest node with a periodic X1m wrapped.
#include <cmath>

#include <gtest/gtest.h>

#include "cgopt/control/walker_trial.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/rimless_wheel.hpp"
#include "cgopt/model/rimless_wheel_on_terrain.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::invalid_argument_message;

TEST(WalkerTrial, ReproducesTheClosedFormMapStepByStep) {
  const RimlessWheel wheel(RimlessWheelParams{});
  const double gamma = 8.0 * kDeg;
  TrialParams params;
  params.duration = 20.0;
  const WalkerTrialResult r = run_walker_trial(wheel, WalkerPoint{0.8}, WalkerWalkPolicy{}, params, -gamma);
  ASSERT_FALSE(r.fell);
  double omega = 0.8, t = 0.0, distance = 0.0;
  for (const WalkerTrialStep& s : r.steps) {
    EXPECT_EQ(s.start[0], omega);
    EXPECT_EQ(s.t_start, t);
    const RimlessStepDetail d = wheel.step_detail(omega, 0.0, gamma);
    ASSERT_TRUE(d.vaults);
    EXPECT_EQ(s.step.next[0], d.omega_next);
    EXPECT_EQ(s.step.duration, d.duration);
    omega = d.omega_next;
    t += d.duration;
    distance += s.step.distance;
  }
  EXPECT_EQ(r.time, t);
  EXPECT_EQ(r.distance, distance);
  // The trial ends with the first step that reaches the duration.
  EXPECT_GE(r.time, params.duration);
  EXPECT_LT(r.time - r.steps.back().step.duration, params.duration);
  EXPECT_NEAR(omega, wheel.fixed_point(gamma), 1e-6);  // converging to the fixed point
}

TEST(WalkerTrial, AFallEndsTheTrialWithTheWalkersCode) {
  const RimlessWheel wheel(RimlessWheelParams{});
  // Uphill the passive wheel slows down step after step until it cannot vault.
  const WalkerTrialResult r =
      run_walker_trial(wheel, WalkerPoint{2.0}, WalkerWalkPolicy{}, TrialParams{}, 2.0 * kDeg);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.failure, 1);
  EXPECT_EQ(walker_trial_failure_name(wheel, r.failure), "fell_backward");
  EXPECT_FALSE(r.steps.back().step.ok);
  EXPECT_EQ(r.successful_steps(), static_cast<long>(r.steps.size()) - 1);
}

TEST(WalkerTrial, LeavingTheMeshBoxIsAFallThatEarnsNothingWhenAsked) {
  const RimlessWheel wheel(RimlessWheelParams{});
  WalkerWalkPolicy policy;
  policy.mesh = MeshSpec::line(11, 0.0, 1.2);  // below the 8 deg fixed point 1.4456 rad/s
  TrialParams params;
  params.duration = 30.0;
  const WalkerTrialResult kept = run_walker_trial(wheel, WalkerPoint{1.0}, policy, params, -8.0 * kDeg);
  EXPECT_FALSE(kept.fell);
  const WalkerTrialResult left = run_walker_trial(wheel, WalkerPoint{1.0}, policy, params, -8.0 * kDeg, true);
  ASSERT_TRUE(left.fell);
  EXPECT_EQ(left.failure, kLeftMesh);
  EXPECT_EQ(walker_trial_failure_name(wheel, left.failure), "left_mesh");
  EXPECT_GT(left.steps.back().step.next[0], 1.2);
  double distance = 0.0;
  for (std::size_t i = 0; i + 1 < left.steps.size(); ++i) distance += left.steps[i].step.distance;
  EXPECT_EQ(left.distance, distance);
}

TEST(WalkerTrial, APolicyIsReadAtTheNearestNodeWithThePeriodicXWrapped) {
  RimlessWheelParams p;
  p.push_max = 1.0;
  p.push_count = 2;
  const RimlessWheelOnTerrain w(p, Terrain::flat(7.0));
  WalkerWalkPolicy policy;
  policy.mesh.dims = 2;
  policy.mesh.count = {7, 3, 1, 1};
  policy.mesh.min = {0.0, 0.0, 0.0, 0.0};
  policy.mesh.max = {7.0, 4.0, 0.0, 0.0};
  policy.policy.assign(21, 0);
  for (int j = 0; j < 3; ++j) policy.policy[0 + 7 * j] = 1;  // push only at x nodes 0 (x = 0, 7, 14, ...)
  const WalkerPolicyLookup lookup(w, policy, false);
  EXPECT_EQ(lookup.action(WalkerPoint{0.2, 1.0}), 1);
  EXPECT_EQ(lookup.action(WalkerPoint{6.8, 1.0}), 1);   // wraps to node 0
  EXPECT_EQ(lookup.action(WalkerPoint{14.1, 9.0}), 1);  // omega clamped, x wrapped
  EXPECT_EQ(lookup.action(WalkerPoint{3.0, 1.0}), 0);
  EXPECT_TRUE(lookup.inside(WalkerPoint{100.0, 1.0}));
  EXPECT_FALSE(lookup.inside(WalkerPoint{1.0, 4.5}));
}

TEST(WalkerTrial, BadInputsAreNamed) {
  const RimlessWheel wheel(RimlessWheelParams{});
  EXPECT_NE(invalid_argument_message([&] {
              run_walker_trial(wheel, WalkerPoint{std::nan("")}, WalkerWalkPolicy{}, TrialParams{});
            }).find("not finite"),
            std::string::npos);
  WalkerWalkPolicy bad;
  bad.fixed_action = 3;
  EXPECT_NE(invalid_argument_message([&] {
              run_walker_trial(wheel, WalkerPoint{1.0}, bad, TrialParams{});
            }).find("fixed action 3"),
            std::string::npos);
  TrialParams params;
  params.duration = -1.0;
  EXPECT_NE(invalid_argument_message([&] {
              run_walker_trial(wheel, WalkerPoint{1.0}, WalkerWalkPolicy{}, params);
            }).find("duration"),
            std::string::npos);
}
