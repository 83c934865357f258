// The hip torque's options: its generalised forces (with the stance leg's reaction, or the
// swing-leg-only diagnostic), its saturation, and its window.
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/swing_system.hpp"

using namespace cgopt;

namespace {
/// A swing system of the given model, gains and phase, set point 0.5 rad (no terrain: torques only).
SwingSystem swing(const ModelParams& p, const ControlParams& c, SwingPhase phase) {
  SwingSystem sys;
  sys.model = &p;
  sys.control = &c;
  sys.phase = phase;
  sys.alpha_des = 0.5;
  return sys;
}
}  // namespace

TEST(HipTorqueForces, AccelerationsSolveTheEquationsOfMotionWithTheirGeneralisedForces) {
  for (HipTorqueForces forces : {HipTorqueForces::kWithReaction, HipTorqueForces::kSwingLegOnly}) {
    ModelParams p;
    p.hip_torque_forces = forces;
    const Eigen::Vector2d expected_q =
        forces == HipTorqueForces::kWithReaction ? Eigen::Vector2d(0.0, 7.0) : Eigen::Vector2d(7.0, 7.0);
    EXPECT_EQ(hip_torque_forces(p, 7.0), expected_q);
    const Eigen::Vector2d q(1.7, 3.6), dq(-1.2, 2.4);
    double dd1, dd2;
    accelerations(p, q[0], q[1], dq[0], dq[1], 7.0, dd1, dd2);
    const Eigen::Vector2d ddq =
        mass_matrix(p, q[1]).lu().solve(hip_torque_forces(p, 7.0) - dynamics_bias(p, q, dq));
    EXPECT_NEAR(dd1, ddq[0], 1e-6);  // accelerations() uses the polynomial sincos (~1e-9 relative)
    EXPECT_NEAR(dd2, ddq[1], 1e-6);
  }
}

TEST(HipTorqueForces, PowerIsTheGeneralisedForcesTimesTheRates) {
  ModelParams p;
  const ControlParams c;
  const SwingSystem sys = swing(p, c, SwingPhase::kControlled);
  const SwingVector y{1.4, 3.3, -1.1, 2.0};
  const double tau = sys.torque(y);
  EXPECT_NE(tau, 0.0);
  EXPECT_EQ(sys.hip_power(y), tau * y[3]);
  p.hip_torque_forces = HipTorqueForces::kSwingLegOnly;
  EXPECT_EQ(sys.hip_power(y), tau * (y[2] + y[3]));
}

TEST(HipTorqueLimit, SaturationBoundsTheTorqueAndIsThePdLawWhenUnsaturated) {
  ControlParams free, limited;
  limited.torque_limit = 5.0;
  int saturated = 0, unsaturated = 0;
  for (double alpha = -0.8; alpha <= 0.8; alpha += 0.05)
    for (double dalpha = -4.0; dalpha <= 4.0; dalpha += 0.25) {
      const double pd = free.pd_torque(0.4, alpha, dalpha);
      EXPECT_EQ(pd, free.kp * (0.4 - alpha) - free.kd * dalpha);  // no limit: the paper's Eq. 2
      const double tau = limited.pd_torque(0.4, alpha, dalpha);
      EXPECT_LE(std::abs(tau), 5.0);
      if (std::abs(pd) <= 5.0) {
        EXPECT_EQ(tau, pd);
        ++unsaturated;
      } else {
        EXPECT_EQ(tau, std::copysign(5.0, pd));
        ++saturated;
      }
    }
  EXPECT_GT(saturated, 10);
  EXPECT_GT(unsaturated, 10);
}

TEST(HipTorqueWindow, OpensAtTheStanceAngleOfItsOption) {
  ControlParams c;
  EXPECT_EQ(c.torque_on_theta1(), M_PI / 2);
  EXPECT_FALSE(c.torque_before_vertical());
  c.torque_window = TorqueWindow::kFromStrike;
  EXPECT_EQ(c.torque_on_theta1(), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(c.torque_before_vertical());
  c.torque_window = TorqueWindow::kFromStanceAngle;
  c.torque_on_angle = 110 * kDeg;
  EXPECT_EQ(c.torque_on_theta1(), 110 * kDeg);
  EXPECT_TRUE(c.torque_before_vertical());
  c.kp = c.kd = 0.0;  // no torque at all: nothing opens
  EXPECT_FALSE(c.torque_before_vertical());
  ControlParams bad;
  bad.torque_on_angle = 80 * kDeg;  // later than vertical is not an option
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(HipTorqueWindow, PassivePhaseTorqueOnlyWhenTheWindowIsOpenBeforeTheGate) {
  const ModelParams p;
  const ControlParams c;
  SwingSystem sys = swing(p, c, SwingPhase::kPassive);
  const SwingVector y{1.8, 3.3, -1.1, 2.0};
  EXPECT_EQ(sys.torque(y), 0.0);
  EXPECT_FALSE(sys.torque_acts());
  sys.torque_before_gate = true;
  EXPECT_TRUE(sys.torque_acts());
  EXPECT_EQ(sys.torque(y), c.pd_torque(0.5, y[1] - M_PI, y[3]));
}
