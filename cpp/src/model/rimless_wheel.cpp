#include "cgopt/model/rimless_wheel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cgopt/model/action_set.hpp"

namespace cgopt {

void RimlessWheelParams::validate() const {
  validate_fields(*this, "rimless_wheel");
  if (push_count > 1 && !(push_max > push_min))
    throw std::invalid_argument("rimless_wheel.push_count = " + std::to_string(push_count) +
                                " needs push_max > push_min (the pushes span [push_min, push_max])");
}

double RimlessWheelParams::half_angle() const { return M_PI / spokes; }

RimlessWheel::RimlessWheel(const RimlessWheelParams& params) : p_(params) {
  p_.validate();
  alpha_ = p_.half_angle();
  cos2a_ = std::cos(2.0 * alpha_);
  g_over_l_ = p_.gravity / p_.leg_length;
  pushes_ = ActionSet::linspace(p_.push_min, p_.push_max, p_.push_count);
}

double RimlessWheel::push_energy(int action) const {
  if (action < 0 || action >= p_.push_count)
    throw std::invalid_argument("rimless wheel: action " + std::to_string(action) + " is not in [0, " +
                                std::to_string(p_.push_count) + ")");
  return pushes_[action];
}

double RimlessWheel::vault_omega_squared(double gamma) const {
  const double theta0 = gamma - alpha_, theta1 = gamma + alpha_;
  const double top = std::clamp(0.0, theta0, theta1);  // the hub's highest point on the way
  return top > theta0 ? 2.0 * g_over_l_ * (std::cos(top) - std::cos(theta0)) : 0.0;
}

RimlessStepDetail RimlessWheel::step_detail(double omega, double push_energy, double gamma) const {
  RimlessStepDetail d;
  d.theta_start = gamma - alpha_;
  d.theta_end = gamma + alpha_;
  const double l = p_.leg_length;
  const double pushed2 = omega * omega + 2.0 * push_energy / (l * l);
  d.omega_pushed = std::sqrt(pushed2);
  d.vault_omega_squared = vault_omega_squared(gamma);
  if (!(omega >= 0.0) || !std::isfinite(pushed2)) return d;  // not a forward-rolling state
  // Behind the vertical (theta0 < 0) the hub must pass the top of its arc; ahead of it, it rolls on
  // unless it balances on the vertical spoke at rest.
  d.vaults = d.theta_start < 0.0 ? pushed2 > d.vault_omega_squared : (pushed2 > 0.0 || d.theta_start > 0.0);
  if (!d.vaults) return d;
  // Energy per unit mass between the strikes: l^2 omega^2 / 2 + g l cos(theta) is constant.
  const double minus2 = pushed2 + 2.0 * g_over_l_ * (std::cos(d.theta_start) - std::cos(d.theta_end));
  d.omega_before_strike = std::sqrt(std::max(0.0, minus2));
  d.omega_next = cos2a_ * d.omega_before_strike;
  return d;
}

double RimlessWheel::fixed_point(double gamma, double push_energy) const {
  const double c2 = cos2a_ * cos2a_;
  const double l = p_.leg_length;
  const double w2 =
      c2 * (2.0 * push_energy / (l * l) + 4.0 * g_over_l_ * std::sin(alpha_) * std::sin(gamma)) / (1.0 - c2);
  if (!(w2 >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double w = std::sqrt(w2);
  return step_detail(w, push_energy, gamma).vaults ? w : std::numeric_limits<double>::quiet_NaN();
}

WalkerStep RimlessWheel::step(const WalkerPoint& x, int action, double terrain_value) const {
  WalkerStep s;
  const double gamma = -terrain_value;
  const RimlessStepDetail d = step_detail(x[0], push_energy(action), gamma);
  if (!d.vaults) {
    s.failure = 1;
    return s;
  }
  s.ok = true;
  s.next[0] = d.omega_next;
  s.distance = 2.0 * p_.leg_length * std::sin(alpha_) * std::cos(gamma);
  return s;
}

std::string RimlessWheel::failure_name(std::uint8_t code) const {
  if (code == 0) return "none";
  if (code == 1) return "fell_backward";
  return "code_" + std::to_string(code);
}

std::string RimlessWheel::identity() const {
  std::ostringstream s;
  s.precision(17);
  s << "rimless_wheel " << fields_text(p_) << "\n";
  return s.str();
}

}  // namespace cgopt
