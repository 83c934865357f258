// The rimless wheel's step time (closed form, elliptic integrals) against the swing integrated as an
// ODE: the hub an inverted pendulum on the contact point, theta'' = (g / l) sin(theta), from
// theta0 = gamma - alpha at the pushed speed to theta1 = gamma + alpha.
#include <cmath>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/rimless_wheel.hpp"

using namespace cgopt;

namespace {
/// The time the pendulum takes from theta0 at speed omega to theta1, by classical Runge-Kutta with
/// a fixed step and the crossing located by cubic Hermite interpolation of the last step.
double integrated_time(double k, double omega, double theta0, double theta1) {
  const double h = 1e-4;
  double t = 0.0, th = theta0, w = omega;
  const auto acc = [k](double a) { return k * std::sin(a); };
  while (true) {
    const double k1t = w, k1w = acc(th);
    const double k2t = w + 0.5 * h * k1w, k2w = acc(th + 0.5 * h * k1t);
    const double k3t = w + 0.5 * h * k2w, k3w = acc(th + 0.5 * h * k2t);
    const double k4t = w + h * k3w, k4w = acc(th + h * k3t);
    const double th1 = th + h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t);
    const double w1 = w + h / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
    if (th1 >= theta1) {  // the crossing inside [t, t + h]: bisect the Hermite cubic
      double lo = 0.0, hi = 1.0;
      for (int i = 0; i < 60; ++i) {
        const double s = 0.5 * (lo + hi);
        const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
        const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
        const double v = h00 * th + h10 * h * w + h01 * th1 + h11 * h * w1;
        (v < theta1 ? lo : hi) = s;
      }
      return t + 0.5 * (lo + hi) * h;
    }
    t += h;
    th = th1;
    w = w1;
  }
}
}  // namespace

TEST(RimlessStepTime, MatchesTheIntegratedSwingOnEverySideOfTheVertical) {
  RimlessWheelParams p;
  p.leg_length = 0.8;
  const RimlessWheel w(p);
  const double k = p.gravity / p.leg_length, alpha = p.half_angle();
  // 8 deg: the hub passes the vertical; -5 deg: uphill; 22.5 deg: the step starts at the vertical
  // (theta0 = 0); 30 deg: past it (theta0 > 0), where a slow wheel never has the speed it would
  // need at the vertical (the other elliptic form); 0.05 rad/s there starts almost at rest.
  for (double gamma_deg : {8.0, -5.0, 22.5, 30.0})
    for (double omega : {0.05, 0.6, 1.4456, 3.0}) {
      const double gamma = gamma_deg * kDeg;
      const RimlessStepDetail d = w.step_detail(omega, 0.0, gamma);
      if (!d.vaults) continue;
      EXPECT_NEAR(d.duration, integrated_time(k, omega, gamma - alpha, gamma + alpha), 1e-9)
          << gamma_deg << " deg, omega " << omega;
    }
}

TEST(RimlessStepTime, ThePushActsBeforeTheSwingAndTheStepReportsItsTime) {
  RimlessWheelParams p;
  p.push_max = 2.0;
  p.push_count = 2;
  const RimlessWheel w(p);
  const double gamma = 4.0 * kDeg, alpha = p.half_angle();
  const RimlessStepDetail d = w.step_detail(1.5, 2.0, gamma);
  ASSERT_TRUE(d.vaults);
  EXPECT_NEAR(d.duration,
              integrated_time(p.gravity / p.leg_length, d.omega_pushed, gamma - alpha, gamma + alpha), 1e-9);
  const WalkerStep s = w.step(WalkerPoint{1.5}, 1, -gamma);
  EXPECT_EQ(s.duration, d.duration);
  const WalkerStep passive = w.step(WalkerPoint{1.5}, 0, -gamma);
  ASSERT_TRUE(passive.ok);
  EXPECT_LT(s.duration, passive.duration);  // faster after the push
}

TEST(RimlessStepTime, AFailedStepHasNoTime) {
  const RimlessWheel w(RimlessWheelParams{});
  const WalkerStep s = w.step(WalkerPoint{0.1}, 0, -8.0 * kDeg);
  ASSERT_FALSE(s.ok);
  EXPECT_EQ(s.duration, 0.0);
}
