#include "cgopt/model/impact.hpp"

#include <cmath>

#include <Eigen/Dense>

#include "cgopt/model/compass_gait.hpp"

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
    const Eigen::Vector2d lead =
        l * e1 + l * Eigen::Vector2d(std::cos(pre.theta1 + pre.theta2), std::sin(pre.theta1 + pre.theta2));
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

}  // namespace cgopt
