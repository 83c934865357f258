#include "cgopt/model/compass_gait.hpp"

#include <cmath>

#include "fast_sincos.hpp"

namespace cgopt {
namespace {
Eigen::Vector2d unit(double t) {
  double s, c;
  fast_sincos(t, s, c);
  return {c, s};
}
Eigen::Vector2d unit_perp(double t) {  // d unit(t) / dt
  double s, c;
  fast_sincos(t, s, c);
  return {-s, c};
}
double cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

/// The legs' spin in the kinetic energy, per unit of leg inertia: 1/2 I (dtheta1^2 + (dtheta1 +
/// dtheta2)^2) = 1/2 dq' (I kLegSpin) dq.
const Eigen::Matrix2d kLegSpin = (Eigen::Matrix2d() << 2.0, 1.0, 1.0, 1.0).finished();

/// Adds each leg's spin I omega to an angular-momentum row (I = leg_inertia; nothing for point
/// masses: a separate statement, so that the point-mass arithmetic stays as it was, bit for bit).
void add_leg_spin(const ModelParams& p, Eigen::RowVector2d& row) {
  if (const double inertia = p.leg_inertia(); inertia != 0.0) row += inertia * kLegSpin.row(0);  // (2 I, I)
}

/// Positions relative to the stance toe and velocity Jacobians (columns: d/dtheta1, d/dtheta2) of
/// the three point masses.
struct MassKinematics {
  Eigen::Vector2d r[3];
  Eigen::Matrix2d J[3];
  double mass[3];
  Eigen::Vector2d swing_toe;
};

MassKinematics mass_kinematics(const ModelParams& p, const Eigen::Vector2d& q) {
  const double l = p.leg_length();
  const Eigen::Vector2d e1 = unit(q[0]), e1p = unit_perp(q[0]);
  const Eigen::Vector2d ef = unit(q[0] + q[1]), efp = unit_perp(q[0] + q[1]);
  MassKinematics k;
  k.r[0] = p.a * e1;
  k.J[0] << p.a * e1p, Eigen::Vector2d::Zero();
  k.r[1] = l * e1;
  k.J[1] << l * e1p, Eigen::Vector2d::Zero();
  k.r[2] = l * e1 + p.b * ef;
  k.J[2] << l * e1p + p.b * efp, p.b * efp;
  k.mass[0] = p.m;
  k.mass[1] = p.mh;
  k.mass[2] = p.m;
  k.swing_toe = l * e1 + l * ef;
  return k;
}

/// Row vector L such that the walker's angular momentum about point c (relative to the stance toe)
/// is L dq: the point masses' moments plus each leg's spin I omega about its mass centre (leg_inertia
/// I; the stance leg turns at dtheta1, the swing leg at dtheta1 + dtheta2).
Eigen::RowVector2d whole_momentum_row(const ModelParams& p, const MassKinematics& k,
                                      const Eigen::Vector2d& c) {
  Eigen::RowVector2d row = Eigen::RowVector2d::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) row[j] += k.mass[i] * cross(k.r[i] - c, k.J[i].col(j));
  add_leg_spin(p, row);
  return row;
}
}  // namespace

Eigen::Matrix2d mass_matrix(const ModelParams& p, double theta2) {
  const double l = p.leg_length();
  const double c2 = std::cos(theta2);
  Eigen::Matrix2d M;
  M(0, 0) = p.m * p.a * p.a + (p.mh + p.m) * l * l + p.m * p.b * p.b + 2.0 * p.m * l * p.b * c2;
  M(0, 1) = M(1, 0) = p.m * p.b * p.b + p.m * l * p.b * c2;
  M(1, 1) = p.m * p.b * p.b;
  if (const double inertia = p.leg_inertia(); inertia != 0.0) M += inertia * kLegSpin;
  return M;
}

Eigen::Vector2d dynamics_bias(const ModelParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
  const double l = p.leg_length();
  const double h = -p.m * l * p.b * std::sin(q[1]);
  const double cphi = std::cos(q[0] + q[1]);
  Eigen::Vector2d bias;
  bias[0] = h * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]) +
            p.g * ((p.m * p.a + p.mh * l + p.m * l) * std::cos(q[0]) + p.m * p.b * cphi);
  bias[1] = -h * dq[0] * dq[0] + p.g * p.m * p.b * cphi;
  return bias;
}

void accelerations(const ModelParams& p, double theta1, double theta2, double dtheta1, double dtheta2,
                   double tau, double& ddtheta1, double& ddtheta2) {
  const double l = p.leg_length();
  double s1, c1, s2, c2;
  fast_sincos(theta1, s1, c1);
  fast_sincos(theta2, s2, c2);
  const double cphi = c1 * c2 - s1 * s2;  // cos(theta1 + theta2) without another cos
  const double mlb = p.m * l * p.b, mbb = p.m * p.b * p.b;
  double M11 = p.m * p.a * p.a + (p.mh + p.m) * l * l + mbb + 2.0 * mlb * c2;
  double M12 = mbb + mlb * c2;
  double M22 = mbb;
  // Separate statements, skipped for point masses: this file contracts to fused multiply-adds, and
  // the paper's model must keep its arithmetic bit for bit.
  if (const double inertia = p.leg_inertia(); inertia != 0.0) {
    M11 += 2.0 * inertia;
    M12 += inertia;
    M22 += inertia;
  }
  const double h = -mlb * s2;
  double f1 = -(h * (2.0 * dtheta1 * dtheta2 + dtheta2 * dtheta2) +
                p.g * ((p.m * p.a + p.mh * l + p.m * l) * c1 + p.m * p.b * cphi));
  if (p.hip_torque_forces == HipTorqueForces::kSwingLegOnly) f1 += tau;  // the diagnostic's Q1 = tau
  const double f2 = tau - (-h * dtheta1 * dtheta1 + p.g * p.m * p.b * cphi);
  const double inv_det = 1.0 / (M11 * M22 - M12 * M12);
  ddtheta1 = (M22 * f1 - M12 * f2) * inv_det;
  ddtheta2 = (M11 * f2 - M12 * f1) * inv_det;
}

WalkerPoints walker_points(const ModelParams& p, const WalkerState& s, double toe_y) {
  const MassKinematics k = mass_kinematics(p, s.q());
  const Eigen::Vector2d toe(s.x, toe_y);
  return {toe, toe + k.r[0], toe + k.r[1], toe + k.r[2], toe + k.swing_toe};
}

double kinetic_energy(const ModelParams& p, const WalkerState& s) {
  const Eigen::Vector2d dq = s.dq();
  return 0.5 * dq.dot(mass_matrix(p, s.theta2) * dq);
}

double potential_energy(const ModelParams& p, const WalkerState& s, double toe_y) {
  const MassKinematics k = mass_kinematics(p, s.q());
  double v = 0.0;
  for (int i = 0; i < 3; ++i) v += k.mass[i] * p.g * (toe_y + k.r[i].y());
  return v;
}

Eigen::Matrix2d pre_strike_momentum_map(const ModelParams& p, const Eigen::Vector2d& q) {
  const MassKinematics k = mass_kinematics(p, q);
  Eigen::Matrix2d H;
  H.row(0) = whole_momentum_row(p, k, k.swing_toe);
  // Stance leg about the hip: its mass sits at -b e(theta1) from the hip, moving with a dtheta1;
  // plus its spin.
  H.row(1) << -p.m * p.a * p.b, 0.0;
  if (const double inertia = p.leg_inertia(); inertia != 0.0) H(1, 0) += inertia;
  return H;
}

Eigen::Matrix2d post_strike_momentum_map(const ModelParams& p, const Eigen::Vector2d& q) {
  const MassKinematics k = mass_kinematics(p, q);
  const double l = p.leg_length();
  Eigen::Matrix2d H;
  H.row(0) = whole_momentum_row(p, k, Eigen::Vector2d::Zero());
  // Swing leg about the hip: m (b e(phi)) x (l e'(theta1) dtheta1 + b e'(phi) dphi), plus its spin.
  H.row(1) << p.m * p.b * (l * std::cos(q[1]) + p.b), p.m * p.b * p.b;
  if (const double inertia = p.leg_inertia(); inertia != 0.0)
    H.row(1) += Eigen::RowVector2d(inertia, inertia);
  return H;
}

Eigen::Vector2d hip_torque_forces(const ModelParams& p, double tau) {
  return {p.hip_torque_forces == HipTorqueForces::kSwingLegOnly ? tau : 0.0, tau};
}

Eigen::Vector2d swing_toe_velocity(const ModelParams& p, const WalkerState& s,
                                   const Eigen::Vector2d& toe_velocity) {
  const double l = p.leg_length();
  const double phi = s.theta1 + s.theta2;
  return toe_velocity + l * unit_perp(s.theta1) * s.dtheta1 + l * unit_perp(phi) * (s.dtheta1 + s.dtheta2);
}

}  // namespace cgopt
