// Equations of motion: consistency of mass matrix, bias and accelerations; energy conservation.
#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cgopt/model/compass_gait.hpp"
#include "cgopt/simulation/step_simulator.hpp"

using namespace cgopt;

namespace {
WalkerState sample_state() { return {0.3, 1.8, 2.7, -1.3, 0.9}; }

double total_energy(const ModelParams& p, const WalkerState& s, double toe_y) {
  return kinetic_energy(p, s) + potential_energy(p, s, toe_y);
}
}  // namespace

TEST(CompassGait, MassMatrixIsSymmetricPositiveDefinite) {
  const ModelParams p;
  for (double t2 = 0.1; t2 < 2 * M_PI; t2 += 0.3) {
    const Eigen::Matrix2d M = mass_matrix(p, t2);
    EXPECT_DOUBLE_EQ(M(0, 1), M(1, 0));
    EXPECT_GT(M(0, 0), 0.0);
    EXPECT_GT(M.determinant(), 0.0);
  }
}

TEST(CompassGait, KineticEnergyMatchesPointMassVelocities) {
  // T from the mass matrix equals sum 1/2 m v^2 with velocities from finite differences of positions.
  const ModelParams p;
  const WalkerState s = sample_state();
  const double h = 1e-7;
  WalkerState sp = s, sm = s;
  sp.theta1 += h * s.dtheta1;
  sp.theta2 += h * s.dtheta2;
  sm.theta1 -= h * s.dtheta1;
  sm.theta2 -= h * s.dtheta2;
  const WalkerPoints a = walker_points(p, sp, 0.0), b = walker_points(p, sm, 0.0);
  const double T = 0.5 * p.m * ((a.stance_mass - b.stance_mass) / (2 * h)).squaredNorm() +
                   0.5 * p.mh * ((a.hip - b.hip) / (2 * h)).squaredNorm() +
                   0.5 * p.m * ((a.swing_mass - b.swing_mass) / (2 * h)).squaredNorm();
  EXPECT_NEAR(kinetic_energy(p, s), T, 1e-7);
}

TEST(CompassGait, AccelerationsSolveTheEquationsOfMotion) {
  const ModelParams p;
  const WalkerState s = sample_state();
  const double tau = 3.7;
  double dd1, dd2;
  accelerations(p, s.theta1, s.theta2, s.dtheta1, s.dtheta2, tau, dd1, dd2);
  const Eigen::Vector2d lhs =
      mass_matrix(p, s.theta2) * Eigen::Vector2d(dd1, dd2) + dynamics_bias(p, s.q(), s.dq());
  EXPECT_NEAR(lhs[0], 0.0, 1e-12);
  EXPECT_NEAR(lhs[1], tau, 1e-12);
}

TEST(CompassGait, PositiveHipTorqueOpensTheInterLegAngleFromRest) {
  // Static check that pins down the torque sign: from rest with legs vertical-symmetric, tau > 0
  // accelerates theta2 (and so alpha) upward.
  const ModelParams p;
  double dd1, dd2, dd1_0, dd2_0;
  accelerations(p, M_PI / 2 + 0.2, M_PI - 0.4, 0.0, 0.0, 5.0, dd1, dd2);
  accelerations(p, M_PI / 2 + 0.2, M_PI - 0.4, 0.0, 0.0, 0.0, dd1_0, dd2_0);
  EXPECT_GT(dd2, dd2_0);
}

TEST(CompassGait, PassiveSwingConservesEnergy) {
  // Integrate a passive swing (no torque) tightly and check the energy along the trajectory.
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    const ModelParams p;
    ControlParams passive = ControlParams::passive();
    const Terrain flat = Terrain::flat();
    SimulatorParams sp;
    sp.integrator.kind = kind;
    sp.integrator.rtol = 1e-12;
    sp.integrator.atol = 1e-13;
    StepSimulator sim(p, passive, flat, sp);
    const WalkerState s = WalkerState::from_mesh(p, flat, {0.0, -0.6, -1.6, 2.5});
    Trajectory tr;
    tr.dt = 0.002;
    const StepOutcome o = sim.step(s, Action{0.0, 0.0}, &tr);
    ASSERT_GT(tr.t.size(), 20u) << to_string(kind);
    const double e0 = total_energy(p, s, 0.0);
    double worst = 0.0;
    for (const SwingVector& y : tr.y) {
      const WalkerState w{0.0, y[0], y[1], y[2], y[3]};
      worst = std::max(worst, std::abs(total_energy(p, w, 0.0) - e0) / std::abs(e0));
    }
    EXPECT_LT(worst, 1e-8) << to_string(kind) << " outcome " << to_string(o.failure);
  }
}
