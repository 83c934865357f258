#include "cgopt/model/toe_off.hpp"

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "cgopt/model/impact.hpp"

namespace cgopt {

std::string to_string(AirborneReason reason) {
  switch (reason) {
    case AirborneReason::kNone:
      return "none";
    case AirborneReason::kLeadingToeLeaves:
      return "leading_toe_leaves";
    case AirborneReason::kGroundPulls:
      return "ground_pulls";
    case AirborneReason::kTrailingToeStays:
      return "trailing_toe_stays";
  }
  return "unknown";
}

namespace {
using Jacobian = Eigen::Matrix<double, 2, 4>;

/// The free walker at a configuration: floating-base mass matrix and the toes' Jacobians.
struct FloatingBase {
  Eigen::Matrix4d M;
  Jacobian J_trail, J_lead;
};

FloatingBase floating_base(const ModelParams& p, const WalkerState& s) {
  const double l = p.leg_length();
  const double t1 = s.theta1, phi = s.theta1 + s.theta2;
  const Eigen::Vector2d e1p(-std::sin(t1), std::cos(t1)), efp(-std::sin(phi), std::cos(phi));
  Jacobian J[3];  // stance-leg mass, hip, swing-leg mass
  J[0] << 1, 0, p.a * e1p.x(), 0, 0, 1, p.a * e1p.y(), 0;
  J[1] << 1, 0, l * e1p.x(), 0, 0, 1, l * e1p.y(), 0;
  J[2] << 1, 0, l * e1p.x() + p.b * efp.x(), p.b * efp.x(), 0, 1, l * e1p.y() + p.b * efp.y(), p.b * efp.y();
  const double mass[3] = {p.m, p.mh, p.m};
  FloatingBase f;
  f.M.setZero();
  for (int i = 0; i < 3; ++i) f.M += mass[i] * J[i].transpose() * J[i];
  // Leg spin (uniform rods): the stance leg turns at dtheta1, the swing leg at dtheta1 + dtheta2.
  const double inertia = p.leg_inertia();
  if (inertia != 0.0) {
    const Eigen::Vector4d stance_rate(0, 0, 1, 0), swing_rate(0, 0, 1, 1);
    f.M += inertia * (stance_rate * stance_rate.transpose() + swing_rate * swing_rate.transpose());
  }
  f.J_trail << 1, 0, 0, 0, 0, 1, 0, 0;
  f.J_lead << 1, 0, l * e1p.x() + l * efp.x(), l * efp.x(), 0, 1, l * e1p.y() + l * efp.y(), l * efp.y();
  return f;
}

/// v' = v- + M^-1 J_t' P e1: the free walker just after the push.
Eigen::Vector4d velocity_after_push(const FloatingBase& f, const Eigen::LDLT<Eigen::Matrix4d>& M,
                                    const WalkerState& pre, double impulse) {
  Eigen::Vector4d v(0.0, 0.0, pre.dtheta1, pre.dtheta2);
  const Eigen::Vector2d push = impulse * Eigen::Vector2d(std::cos(pre.theta1), std::sin(pre.theta1));
  return v + M.solve(f.J_trail.transpose() * push);
}
}  // namespace

ToeOffStrike toe_off_strike(const ModelParams& p, const WalkerState& pre, double impulse,
                            const Eigen::Vector2d& lead_normal, const Eigen::Vector2d& trail_normal) {
  const FloatingBase f = floating_base(p, pre);
  const Eigen::LDLT<Eigen::Matrix4d> M(f.M);
  const Eigen::Vector4d v_push = velocity_after_push(f, M, pre, impulse);
  // The leading toe's impulse stops it: L = -(J_l M^-1 J_l')^-1 J_l v'.
  const Eigen::Matrix<double, 4, 2> MinvJl = M.solve(f.J_lead.transpose());
  const Eigen::Matrix2d A = f.J_lead * MinvJl;
  ToeOffStrike out;
  out.lead_velocity_after_push = f.J_lead * v_push;
  out.ground_impulse = -A.ldlt().solve(out.lead_velocity_after_push);
  out.velocity_after = v_push + MinvJl * out.ground_impulse;
  out.trail_velocity_after = f.J_trail * out.velocity_after;
  // The push's work: P e1 times the mean of the trailing toe's velocity before (at rest) and after.
  const Eigen::Vector2d e1(std::cos(pre.theta1), std::sin(pre.theta1));
  out.toe_off_work = 0.5 * impulse * e1.dot(f.J_trail * v_push);
  const Eigen::Vector4d jump = v_push - out.velocity_after;
  out.collision_loss = 0.5 * jump.dot(f.M * jump);
  out.post = heel_strike(p, pre, impulse);
  switch (p.toe_off) {
    case ToeOffModel::kSequential:
      if (out.lead_velocity_after_push.dot(lead_normal) >= 0.0)
        out.airborne = AirborneReason::kLeadingToeLeaves;
      break;
    case ToeOffModel::kSimultaneous:
      if (out.ground_impulse.dot(lead_normal) <= 0.0)
        out.airborne = AirborneReason::kGroundPulls;
      else if (out.trail_velocity_after.dot(trail_normal) <= 0.0)
        out.airborne = AirborneReason::kTrailingToeStays;
      break;
    case ToeOffModel::kUnchecked:
      break;
  }
  return out;
}

ToeOffStrike toe_off_after_strike(const ModelParams& p, const WalkerState& post, double impulse,
                                  const Eigen::Vector2d& stance_normal, const Eigen::Vector2d& trail_normal) {
  // floating_base's "trailing" toe is the base (x, y): here the stance toe, which the ground holds;
  // its "leading" toe is the swing toe, which pushes.
  const FloatingBase f = floating_base(p, post);
  const Eigen::LDLT<Eigen::Matrix4d> M(f.M);
  const double phi = post.theta1 + post.theta2;
  const Eigen::Vector2d toward_hip(-std::cos(phi), -std::sin(phi));  // the swing leg, toe -> hip
  const Eigen::Vector4d v_before(0.0, 0.0, post.dtheta1, post.dtheta2);
  const Eigen::Vector4d v_push = v_before + M.solve(f.J_lead.transpose() * (impulse * toward_hip));
  const Eigen::Matrix<double, 4, 2> MinvJs = M.solve(f.J_trail.transpose());
  const Eigen::Matrix2d A = f.J_trail * MinvJs;
  ToeOffStrike out;
  out.lead_velocity_after_push = f.J_trail * v_push;  // the stance toe, were it free
  out.ground_impulse = -A.ldlt().solve(out.lead_velocity_after_push);
  out.velocity_after = v_push + MinvJs * out.ground_impulse;
  out.trail_velocity_after = f.J_lead * out.velocity_after;
  // The push's work: the impulse times the mean of the swing toe's velocity before and after (the
  // stance toe is at rest before and after, so its ground impulse does no work).
  out.toe_off_work = 0.5 * impulse * toward_hip.dot(f.J_lead * v_before + out.trail_velocity_after);
  out.collision_loss = 0.0;
  out.post = post;
  out.post.dtheta1 = out.velocity_after[2];
  out.post.dtheta2 = out.velocity_after[3];
  // The stance toe is a bilateral pin here: a push along the trailing leg stretches the stance leg
  // whenever the legs are less than 90 deg apart, so a unilateral contact would always be launched
  // (the ground impulse pulls; it is reported, not tested). Only the pushing toe is tested.
  (void)stance_normal;
  if (p.toe_off != ToeOffModel::kUnchecked && out.trail_velocity_after.dot(trail_normal) <= 0.0)
    out.airborne = AirborneReason::kTrailingToeStays;
  return out;
}

Eigen::Vector2d leading_toe_velocity_after_toe_off(const ModelParams& p, const WalkerState& pre,
                                                   double impulse) {
  const FloatingBase f = floating_base(p, pre);
  return f.J_lead * velocity_after_push(f, Eigen::LDLT<Eigen::Matrix4d>(f.M), pre, impulse);
}

}  // namespace cgopt
