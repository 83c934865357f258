// The rimless wheel's closed-form step: energy conserved between strikes, the impact's kinetic
// energy factor cos^2(2 alpha), the vault condition from the hub's height, the fixed point on a
// constant slope, the push, and the errors for bad parameters.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/rimless_wheel.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::invalid_argument_message;

namespace {
/// Energy per unit mass of the hub on a spoke at angle theta from the vertical, spinning at omega,
/// with the contact point at height 0 [J/kg].
double energy(const RimlessWheelParams& p, double omega, double theta) {
  return 0.5 * p.leg_length * p.leg_length * omega * omega + p.gravity * p.leg_length * std::cos(theta);
}
}  // namespace

TEST(RimlessWheel, EnergyIsConservedBetweenStrikes) {
  for (int spokes : {4, 8, 12})
    for (double gamma_deg : {-5.0, 0.0, 3.0, 8.0, 15.0})
      for (double margin : {0.05, 1.0, 2.5}) {
        RimlessWheelParams p;
        p.spokes = spokes;
        p.leg_length = 0.7;
        const RimlessWheel w(p);
        const double omega = std::sqrt(w.vault_omega_squared(gamma_deg * kDeg)) + margin;
        const RimlessStepDetail d = w.step_detail(omega, 0.0, gamma_deg * kDeg);
        ASSERT_TRUE(d.vaults) << spokes << " " << gamma_deg << " " << omega;
        ASSERT_FALSE(w.step_detail(omega - margin - 1e-9, 0.0, gamma_deg * kDeg).vaults);
        EXPECT_NEAR(energy(p, d.omega_before_strike, d.theta_end), energy(p, omega, d.theta_start), 1e-12);
        // The closed form of the issue: omega_-^2 = omega^2 + (4 g / l) sin(alpha) sin(gamma).
        EXPECT_NEAR(d.omega_before_strike * d.omega_before_strike,
                    omega * omega +
                        4.0 * p.gravity / p.leg_length * std::sin(M_PI / spokes) * std::sin(gamma_deg * kDeg),
                    1e-12);
      }
}

TEST(RimlessWheel, StrikeKeepsCosSquaredTwoAlphaOfTheKineticEnergy) {
  for (int spokes : {3, 6, 8, 20}) {
    RimlessWheelParams p;
    p.spokes = spokes;
    const RimlessWheel w(p);
    const RimlessStepDetail d =
        w.step_detail(std::sqrt(w.vault_omega_squared(5.0 * kDeg)) + 1.0, 0.0, 5.0 * kDeg);
    ASSERT_TRUE(d.vaults);
    const double kept = (d.omega_next * d.omega_next) / (d.omega_before_strike * d.omega_before_strike);
    EXPECT_NEAR(kept, std::pow(std::cos(2.0 * M_PI / spokes), 2), 1e-14);
    // Angular momentum about the new contact: the hub's velocity (perpendicular to the old spoke)
    // has the component cos(2 alpha) perpendicular to the new one.
    EXPECT_NEAR(d.omega_next, std::cos(2.0 * M_PI / spokes) * d.omega_before_strike, 1e-14);
  }
}

TEST(RimlessWheel, VaultNeedsTheEnergyToLiftTheHubOverTheTop) {
  RimlessWheelParams p;  // 8 spokes, l = 1
  const RimlessWheel w(p);
  const double alpha = M_PI / 8;
  for (double gamma_deg : {-10.0, 0.0, 8.0, 20.0}) {
    const double gamma = gamma_deg * kDeg;
    // The hub rises from l cos(gamma - alpha) to l at the vertical: (1/2) l^2 omega^2 >= g l (1 - cos).
    const double need = 2.0 * p.gravity / p.leg_length * (1.0 - std::cos(gamma - alpha));
    EXPECT_NEAR(w.vault_omega_squared(gamma), need, 1e-14);
    const double edge = std::sqrt(need);
    EXPECT_TRUE(w.step_detail(edge * (1 + 1e-9), 0.0, gamma).vaults);
    EXPECT_FALSE(w.step_detail(edge * (1 - 1e-9), 0.0, gamma).vaults);
    EXPECT_FALSE(w.step({edge * 0.99}, 0, -gamma).ok);
    EXPECT_EQ(w.step({edge * 0.99}, 0, -gamma).failure, 1);
    EXPECT_EQ(w.failure_name(1), "fell_backward");
  }
  // Past the vertical at the start (gamma > alpha): any forward speed rolls on, even none.
  EXPECT_EQ(w.vault_omega_squared(30.0 * kDeg), 0.0);
  EXPECT_TRUE(w.step_detail(0.0, 0.0, 30.0 * kDeg).vaults);
  // So steep uphill that the next spoke lands before the top (gamma < -alpha): the top of the
  // path is the next strike, theta1 = gamma + alpha.
  const double g = -30.0 * kDeg;
  EXPECT_NEAR(w.vault_omega_squared(g), 2.0 * p.gravity * (std::cos(g + alpha) - std::cos(g - alpha)), 1e-14);
  // A backward-rolling or non-finite state does not step.
  EXPECT_FALSE(w.step({-1.0}, 0, -0.1).ok);
  EXPECT_FALSE(w.step({std::nan("")}, 0, -0.1).ok);
}

TEST(RimlessWheel, FixedPointOnAConstantSlopeIsTheMapsOwn) {
  const RimlessWheel w(RimlessWheelParams{});
  const double alpha = M_PI / 8, gamma = 8.0 * kDeg, c2 = std::pow(std::cos(2 * alpha), 2);
  const double formula = std::sqrt(4.0 * 9.81 * std::sin(alpha) * std::sin(gamma) * c2 / (1.0 - c2));
  EXPECT_NEAR(w.fixed_point(gamma), formula, 1e-14);
  EXPECT_NEAR(w.step({formula}, 0, -gamma).next[0], formula, 1e-13);
  // Iterating the map from elsewhere converges to it (the map contracts by cos^2(2 alpha) in omega^2).
  for (double omega : {0.9, 3.0}) {
    WalkerPoint x{omega};
    for (int i = 0; i < 200; ++i) {
      const WalkerStep s = w.step(x, 0, -gamma);
      ASSERT_TRUE(s.ok);
      x = s.next;
    }
    EXPECT_NEAR(x[0], formula, 1e-12);
  }
  // Level ground: no passive fixed point but omega = 0, which does not vault.
  EXPECT_TRUE(std::isnan(w.fixed_point(0.0)));
}

TEST(RimlessWheel, PushAddsItsEnergyAtTheStartOfTheStep) {
  RimlessWheelParams p;
  p.leg_length = 0.8;
  p.push_min = 0.0;
  p.push_max = 2.0;
  p.push_count = 5;
  const RimlessWheel w(p);
  EXPECT_EQ(w.num_actions(), 5);
  EXPECT_DOUBLE_EQ(w.push_energy(0), 0.0);
  EXPECT_DOUBLE_EQ(w.push_energy(2), 1.0);
  EXPECT_DOUBLE_EQ(w.push_energy(4), 2.0);
  const RimlessStepDetail d = w.step_detail(1.0, 1.0, 2.0 * kDeg);
  EXPECT_NEAR(0.5 * 0.64 * d.omega_pushed * d.omega_pushed, 0.5 * 0.64 * 1.0 + 1.0, 1e-14);
  // A push lets the wheel walk on level ground: the fixed point with push e.
  const double fp = w.fixed_point(0.0, 1.0);
  ASSERT_TRUE(std::isfinite(fp));
  EXPECT_NEAR(w.step({fp}, 2, 0.0).next[0], fp, 1e-13);
  // Distance: the contact point moves 2 l sin(alpha) along the slope.
  EXPECT_NEAR(w.step({fp}, 2, -0.1).distance, 2 * 0.8 * std::sin(M_PI / 8) * std::cos(0.1), 1e-15);
}

TEST(RimlessWheel, BadParametersAreNamed) {
  auto message = [](RimlessWheelParams p) { return invalid_argument_message([&] { RimlessWheel w(p); }); };
  RimlessWheelParams p;
  p.spokes = 2;
  EXPECT_NE(message(p).find("rimless_wheel.spokes"), std::string::npos) << message(p);
  p = {};
  p.leg_length = 0.0;
  EXPECT_NE(message(p).find("rimless_wheel.leg_length"), std::string::npos) << message(p);
  p = {};
  p.gravity = -1.0;
  EXPECT_NE(message(p).find("rimless_wheel.gravity"), std::string::npos) << message(p);
  p = {};
  p.push_count = 3;
  EXPECT_NE(message(p).find("push_max"), std::string::npos) << message(p);
  p = {};
  p.push_min = 1.0;
  p.push_max = 0.5;
  p.push_count = 2;
  EXPECT_NE(message(p).find("push_max"), std::string::npos) << message(p);
  EXPECT_NE(
      invalid_argument_message([] { RimlessWheel(RimlessWheelParams{}).push_energy(1); }).find("action 1"),
      std::string::npos);
}
