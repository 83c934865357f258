// Trial metrics and the per-step table: hand-made trials whose numbers are known, and real trials
// checked against what each step recorded.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/control/trial.hpp"
#include "cgopt/control/trial_metrics.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

using namespace cgopt;

namespace {

/// A bumpy periodic terrain with a grade (period 2 m), so footholds have varied heights.
Terrain bumpy() { return Terrain::from_knots({0.0, 0.5, 1.0, 1.5}, {0.0, 0.04, -0.03, 0.02}, 2.0, -0.02); }

/// A trial of successful steps between the given footholds, with the given inter-leg angles
/// before each strike and commanded set points; optionally a failed last step.
TrialResult hand_made(const std::vector<double>& x, const std::vector<double>& alpha,
                      const std::vector<double>& alpha_des, bool fail_last) {
  TrialResult r;
  double t = 0.0;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) {
    TrialStep s;
    s.t_start = t;
    s.action = Action{alpha_des[i], 2.0};
    s.outcome.ok = true;
    s.outcome.start = WalkerState{x[i], 1.8, M_PI - 0.6, -1.0, 0.6};
    s.outcome.end = WalkerState{x[i], 1.3, M_PI + alpha[i], -1.4, 0.0};
    s.outcome.next = WalkerState{x[i + 1], 1.8, M_PI - alpha[i], -1.0, 0.6};
    s.outcome.duration = 0.5 + 0.01 * static_cast<double>(i);
    s.outcome.distance = x[i + 1] - x[i];
    t += s.outcome.duration;
    r.steps.push_back(s);
  }
  if (fail_last) {
    TrialStep s;
    s.t_start = t;
    s.action = Action{25.0 * kDeg, 2.0};
    s.outcome.ok = false;
    s.outcome.failure = StepFailure::kLandedInGap;
    s.outcome.start = WalkerState{x.back(), 1.8, M_PI - 0.6, -1.0, 0.6};
    s.outcome.end = WalkerState{x.back() + 0.3, 1.2, M_PI + 0.9, -1.0, 0.0};
    s.outcome.duration = 0.4;
    t += s.outcome.duration;
    r.steps.push_back(s);
    r.fell = true;
    r.failure = StepFailure::kLandedInGap;
  }
  r.time = t;
  r.distance = x.back() - x.front();
  return r;
}

/// Population SD computed the textbook way, as E[v^2] - E[v]^2.
double sd_by_moments(const std::vector<double>& v) {
  double s = 0.0, s2 = 0.0;
  for (double a : v) {
    s += a;
    s2 += a * a;
  }
  const double n = static_cast<double>(v.size());
  return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
}
}  // namespace

TEST(TrialMetrics, HandMadeTrialGivesTheDefinedStatistics) {
  const Terrain terrain = bumpy();
  const std::vector<double> x{0.1, 0.55, 1.02, 1.6, 2.05, 2.5, 3.1};
  const std::vector<double> alpha{0.4, 0.5, 0.6, 0.5, 0.45, 0.55};
  const std::vector<double> des{28 * kDeg, 28 * kDeg, 30 * kDeg, 26 * kDeg, 28 * kDeg, 28 * kDeg};
  const TrialResult trial = hand_made(x, alpha, des, false);
  const TrialMetrics m = trial_metrics(trial, terrain);

  EXPECT_EQ(m.steps, 6);
  EXPECT_FALSE(m.fell);
  EXPECT_EQ(m.failure, StepFailure::kNone);
  EXPECT_DOUBLE_EQ(m.time, trial.time);
  EXPECT_DOUBLE_EQ(m.distance, 3.0);
  EXPECT_DOUBLE_EQ(m.speed, 3.0 / trial.time);
  ASSERT_EQ(m.foothold_x.size(), x.size());
  std::vector<double> dh, dx;
  for (std::size_t k = 0; k < x.size(); ++k) {
    EXPECT_DOUBLE_EQ(m.foothold_x[k], x[k]);
    EXPECT_DOUBLE_EQ(m.foothold_h[k], terrain.height(x[k]));
    EXPECT_NEAR(m.foothold_phase[k], std::fmod(x[k], 2.0), 1e-12);
    if (k > 0) {
      dh.push_back(terrain.height(x[k]) - terrain.height(x[k - 1]));
      dx.push_back(x[k] - x[k - 1]);
    }
  }
  EXPECT_NEAR(m.step_height_sd, sd_by_moments(dh), 1e-12);
  EXPECT_GT(m.step_height_sd, 0.005);  // the terrain really is bumpy at these footholds
  EXPECT_NEAR(m.step_height_mean, (terrain.height(3.1) - terrain.height(0.1)) / 6.0, 1e-12);
  EXPECT_NEAR(m.step_length_mean, 0.5, 1e-12);
  EXPECT_NEAR(m.step_length_sd, sd_by_moments(dx), 1e-12);

  ASSERT_EQ(m.alpha_at_strike.size(), 6u);
  for (std::size_t i = 0; i < alpha.size(); ++i) EXPECT_NEAR(m.alpha_at_strike[i], alpha[i], 1e-12);
  EXPECT_NEAR(m.alpha_mean, 0.5, 1e-12);
  // Deviations -0.1, 0, 0.1, 0, -0.05, 0.05: variance 0.025 / 6.
  EXPECT_NEAR(m.alpha_sd, std::sqrt(0.025 / 6.0), 1e-12);
  ASSERT_EQ(m.alpha_des.size(), 6u);
  EXPECT_NEAR(m.alpha_des_mean, 28 * kDeg, 1e-12);
  // Deviations 0, 0, 2, -2, 0, 0 deg: variance 8/6 deg^2.
  EXPECT_NEAR(m.alpha_des_sd, std::sqrt(8.0 / 6.0) * kDeg, 1e-12);
}

TEST(TrialMetrics, FailedLastStepIsNotAFootholdButIsTheFailure) {
  const Terrain terrain = bumpy();
  const std::vector<double> x{0.0, 0.5, 1.0};
  const TrialResult trial = hand_made(x, {0.5, 0.7}, {28 * kDeg, 28 * kDeg}, true);
  const TrialMetrics m = trial_metrics(trial, terrain);
  EXPECT_EQ(m.steps, 2);
  EXPECT_TRUE(m.fell);
  EXPECT_EQ(m.failure, StepFailure::kLandedInGap);
  EXPECT_DOUBLE_EQ(m.time, trial.time);  // the failed step's time counts as walked
  ASSERT_EQ(m.foothold_x.size(), 3u);
  EXPECT_DOUBLE_EQ(m.foothold_x.back(), 1.0);
  ASSERT_EQ(m.alpha_at_strike.size(), 2u);
  EXPECT_NEAR(m.alpha_sd, 0.1, 1e-12);
  EXPECT_EQ(m.alpha_des.size(), 2u);  // the failed step's 25 deg is left out
  EXPECT_NEAR(m.alpha_des_sd, 0.0, 1e-15);

  const TrialTable t = trial_table(trial, ModelParams{}, terrain);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.ok[2], 0);
  EXPECT_EQ(t.failure[2], static_cast<int>(StepFailure::kLandedInGap));
  EXPECT_TRUE(std::isnan(t.step_length[2]));
  EXPECT_TRUE(std::isnan(t.alpha_at_strike[2]));
  EXPECT_DOUBLE_EQ(t.x[2], 1.0);
  EXPECT_DOUBLE_EQ(t.alpha_des[2], 25 * kDeg);
  EXPECT_EQ(t.ok[0], 1);
  EXPECT_DOUBLE_EQ(t.step_length[1], 0.5);
  EXPECT_NEAR(t.alpha_at_strike[1], 0.7, 1e-12);
}

TEST(TrialMetrics, OneStepHasZeroSpreadAndNoStepHasNaN) {
  const Terrain terrain = bumpy();
  const TrialMetrics one = trial_metrics(hand_made({0.2, 0.7}, {0.5}, {0.5}, false), terrain);
  EXPECT_EQ(one.steps, 1);
  EXPECT_DOUBLE_EQ(one.step_height_sd, 0.0);
  EXPECT_DOUBLE_EQ(one.alpha_sd, 0.0);
  EXPECT_NEAR(one.step_height_mean, terrain.height(0.7) - terrain.height(0.2), 1e-15);

  // Falls at the very first step: one foothold, no statistic.
  const TrialMetrics none = trial_metrics(hand_made({0.2}, {}, {}, true), terrain);
  EXPECT_EQ(none.steps, 0);
  EXPECT_TRUE(none.fell);
  ASSERT_EQ(none.foothold_x.size(), 1u);
  EXPECT_TRUE(std::isnan(none.step_height_sd));
  EXPECT_TRUE(std::isnan(none.alpha_sd));
  EXPECT_TRUE(std::isnan(none.alpha_des_sd));

  const TrialMetrics empty = trial_metrics(TrialResult{}, terrain);
  EXPECT_TRUE(empty.foothold_x.empty());
  EXPECT_EQ(empty.steps, 0);
  EXPECT_DOUBLE_EQ(empty.speed, 0.0);
}

TEST(TrialMetrics, RealTrialAgreesWithItsStepsAndTable) {
  const ModelParams model;
  const Terrain terrain = Terrain::flat();
  StepSimulator sim(model, ControlParams{}, terrain);
  const WalkerState s0 = WalkerState::from_mesh(model, terrain, {0.0, -0.49, -1.03, 0.65});
  TrialParams params;
  params.duration = 4.0;
  const TrialResult trial = run_trial(sim, s0, fixed_action(Action{30 * kDeg, 2.0}), params);
  ASSERT_FALSE(trial.fell) << to_string(trial.failure);
  const TrialMetrics m = trial_metrics(trial, terrain);
  const TrialTable t = trial_table(trial, model, terrain);

  EXPECT_EQ(m.steps, trial.successful_steps());
  EXPECT_GE(m.steps, 4);
  ASSERT_EQ(m.foothold_x.size(), static_cast<std::size_t>(m.steps) + 1);
  ASSERT_EQ(t.size(), trial.steps.size());
  EXPECT_DOUBLE_EQ(m.foothold_x.front(), s0.x);
  EXPECT_NEAR(m.foothold_x.back() - m.foothold_x.front(), trial.distance, 1e-12);
  EXPECT_NEAR(m.step_length_mean * static_cast<double>(m.steps), trial.distance, 1e-9);
  EXPECT_DOUBLE_EQ(m.step_height_sd, 0.0);  // flat ground
  double length_sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const StepOutcome& o = trial.steps[i].outcome;
    EXPECT_DOUBLE_EQ(t.t_start[i], trial.steps[i].t_start);
    EXPECT_DOUBLE_EQ(t.x[i], m.foothold_x[i]);
    EXPECT_NEAR(t.x[i] + t.step_length[i], m.foothold_x[i + 1], 1e-12);
    // Before the strike the leading leg is ahead: alpha > 0, and the strike mirrors it.
    EXPECT_GT(t.alpha_at_strike[i], 0.0);
    EXPECT_NEAR(t.alpha_at_strike[i], -o.next.alpha(), 1e-9);
    EXPECT_DOUBLE_EQ(t.alpha_at_strike[i], m.alpha_at_strike[i]);
    EXPECT_NEAR(t.x2[i], o.start.swing_toe_dx(model), 1e-15);
    EXPECT_DOUBLE_EQ(t.dtheta1[i], o.start.dtheta1);
    EXPECT_DOUBLE_EQ(t.alpha_des[i], 30 * kDeg);
    EXPECT_GE(t.x1[i], 0.0);
    EXPECT_LT(t.x1[i], terrain.period());
    length_sum += t.step_length[i];
  }
  EXPECT_NEAR(length_sum, trial.distance, 1e-9);
  EXPECT_DOUBLE_EQ(m.alpha_des_sd, 0.0);
}
