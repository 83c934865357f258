#pragma once
/// @file
/// Equations of motion, kinematics, energy and angular momenta of the compass gait walker in the
/// paper's coordinates q = (theta1, theta2) with the stance toe pinned (see walker_state.hpp).
///
/// Positions relative to the stance toe, with e(t) = (cos t, sin t), phi = theta1 + theta2, l = a + b:
///   stance-leg mass  a e(theta1)            hip   l e(theta1)
///   swing-leg mass   l e(theta1) + b e(phi) swing toe  l e(theta1) + l e(phi)
/// Kinetic energy T = 1/2 dq' M(q) dq with
///   M11 = m a^2 + (mh + m) l^2 + m b^2 + 2 m l b cos(theta2),
///   M12 = m b^2 + m l b cos(theta2),  M22 = m b^2,
/// potential V = g [ (m a + mh l + m l) sin(theta1) + m b sin(phi) ] + g M_total y_toe.
/// Lagrange's equations give M(q) ddq + C(q, dq) dq + G(q) = B tau with B = (0, 1) (the hip
/// torque acts on the relative angle theta2) and, with h = -m l b sin(theta2),
///   (C dq)_1 = h (2 dtheta1 dtheta2 + dtheta2^2),   (C dq)_2 = -h dtheta1^2,
///   G_1 = g [ (m a + mh l + m l) cos(theta1) + m b cos(phi) ],   G_2 = g m b cos(phi).
///
/// Uniform-rod legs (ModelParams::legs; a = b = l/2): each leg also has the moment of inertia
/// I = m l^2 / 12 about its mass centre, which adds 1/2 I dtheta1^2 + 1/2 I (dtheta1 + dtheta2)^2
/// to T, i.e. I [[2, 1], [1, 1]] to M (C and G are unchanged: I is constant), and I omega of each
/// leg to every angular momentum (the impact maps below).
///
/// The hip torque's generalised forces are Q = B tau = (0, tau) (the torque acts between the legs,
/// so on theta2, its reaction on the stance leg included). The diagnostic
/// HipTorqueForces::kSwingLegOnly omits the reaction: Q = (tau, tau) (hip_torque_forces()).

#include <Eigen/Core>

#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker_state.hpp"

namespace cgopt {

/// Points of the walker in the plane, absolute [m].
struct WalkerPoints {
  Eigen::Vector2d stance_toe, stance_mass, hip, swing_mass, swing_toe;
};

/// Mass matrix M(q) (2x2); it depends on theta2 only.
Eigen::Matrix2d mass_matrix(const ModelParams& p, double theta2);
/// Dynamics bias C(q, dq) dq + G(q) (2-vector).
Eigen::Vector2d dynamics_bias(const ModelParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& dq);
/// Accelerations ddq under hip torque tau [N m] (2-vector), its generalised forces as
/// hip_torque_forces() gives them. Allocation-free, scalar arithmetic.
void accelerations(const ModelParams& p, double theta1, double theta2, double dtheta1, double dtheta2,
                   double tau, double& ddtheta1, double& ddtheta2);

/// Generalised forces Q (on theta1, theta2) of a hip torque tau [N m] under p.hip_torque_forces; its
/// power is Q . dq.
Eigen::Vector2d hip_torque_forces(const ModelParams& p, double tau);

/// Absolute positions of the walker's points, stance toe at (x, toe_y).
WalkerPoints walker_points(const ModelParams& p, const WalkerState& s, double toe_y);

double kinetic_energy(const ModelParams& p, const WalkerState& s);
/// Potential energy with the stance toe at height toe_y [J] (zero at y = 0).
double potential_energy(const ModelParams& p, const WalkerState& s, double toe_y);

/// Angular momentum of the whole walker about the swing toe (the point a heel strike pins) and of
/// the stance leg about the hip: the two quantities a heel strike conserves, as rows acting on dq.
Eigen::Matrix2d pre_strike_momentum_map(const ModelParams& p, const Eigen::Vector2d& q);
/// Angular momentum of the whole walker about the stance toe and of the swing leg about the hip,
/// as rows acting on dq: what the same two quantities are after the legs swap.
Eigen::Matrix2d post_strike_momentum_map(const ModelParams& p, const Eigen::Vector2d& q);

/// Velocity of the swing toe [m/s] in the plane for a walker whose stance toe moves with velocity
/// toe_velocity (zero when pinned).
Eigen::Vector2d swing_toe_velocity(const ModelParams& p, const WalkerState& s,
                                   const Eigen::Vector2d& toe_velocity = Eigen::Vector2d::Zero());

}  // namespace cgopt
