#include "cgopt/impact.hpp"

#include <cmath>

#include <Eigen/Dense>

#include "cgopt/compass_gait.hpp"

namespace cgopt {
namespace {
double cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

/// Configuration after the legs swap roles (an involution).
Eigen::Vector2d swapped_configuration(const Eigen::Vector2d& q) {
  return {q[0] + q[1] - M_PI, 2.0 * M_PI - q[1]};
}
}  // namespace

WalkerState heel_strike(const ModelParams& p, const WalkerState& pre) { return heel_strike(p, pre, 0.0); }

WalkerState heel_strike(const ModelParams& p, const WalkerState& pre, double impulse) {
  const Eigen::Vector2d q_pre = pre.q();
  Eigen::Vector2d momenta = pre_strike_momentum_map(p, q_pre) * pre.dq();
  if (impulse != 0.0) {
    const double l = p.leg_length();
    const Eigen::Vector2d e1(std::cos(pre.theta1), std::sin(pre.theta1));
    const Eigen::Vector2d lead = l * e1 + l * Eigen::Vector2d(std::cos(pre.theta1 + pre.theta2),
                                                              std::sin(pre.theta1 + pre.theta2));
    // Trailing toe at the origin; the impulse acts along e1, through the hip.
    momenta[0] += cross(-lead, impulse * e1);
  }
  const Eigen::Vector2d q_post = swapped_configuration(q_pre);
  const Eigen::Vector2d dq_post = post_strike_momentum_map(p, q_post).partialPivLu().solve(momenta);
  return {pre.x + pre.swing_toe_dx(p), q_post[0], q_post[1], dq_post[0], dq_post[1]};
}

WalkerState rewind(const ModelParams& p, const WalkerState& post) {
  const Eigen::Vector2d q_pre = swapped_configuration(post.q());
  const Eigen::Vector2d momenta = post_strike_momentum_map(p, post.q()) * post.dq();
  const Eigen::Vector2d dq_pre = pre_strike_momentum_map(p, q_pre).partialPivLu().solve(momenta);
  WalkerState pre{post.x, q_pre[0], q_pre[1], dq_pre[0], dq_pre[1]};
  pre.x = post.x - pre.swing_toe_dx(p);
  return pre;
}

Eigen::Vector2d leading_toe_velocity_after_toe_off(const ModelParams& p, const WalkerState& pre,
                                                   double impulse) {
  // Floating base: generalized coordinates (x_toe, y_toe, theta1, theta2), toe initially at rest.
  const double l = p.leg_length();
  const double t1 = pre.theta1, phi = pre.theta1 + pre.theta2;
  const Eigen::Vector2d e1p(-std::sin(t1), std::cos(t1)), efp(-std::sin(phi), std::cos(phi));
  Eigen::Matrix<double, 2, 4> J[3];
  J[0] << 1, 0, p.a * e1p.x(), 0, 0, 1, p.a * e1p.y(), 0;
  J[1] << 1, 0, l * e1p.x(), 0, 0, 1, l * e1p.y(), 0;
  J[2] << 1, 0, l * e1p.x() + p.b * efp.x(), p.b * efp.x(), 0, 1, l * e1p.y() + p.b * efp.y(),
      p.b * efp.y();
  const double mass[3] = {p.m, p.mh, p.m};
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 3; ++i) M += mass[i] * J[i].transpose() * J[i];
  Eigen::Vector4d v(0.0, 0.0, pre.dtheta1, pre.dtheta2);
  Eigen::Vector4d generalized_impulse(impulse * std::cos(t1), impulse * std::sin(t1), 0.0, 0.0);
  v += M.ldlt().solve(generalized_impulse);
  Eigen::Matrix<double, 2, 4> J_lead;
  J_lead << 1, 0, l * e1p.x() + l * efp.x(), l * efp.x(), 0, 1, l * e1p.y() + l * efp.y(), l * efp.y();
  return J_lead * v;
}

}  // namespace cgopt
