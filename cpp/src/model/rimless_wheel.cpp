#include "cgopt/model/rimless_wheel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cgopt/model/action_set.hpp"

namespace cgopt {

namespace {
/// The time [s] the inverted pendulum theta'' = k sin(theta) takes from theta0 up to theta1, starting
/// at theta' = omega >= 0 and moving forward all the way (|theta| < pi). With phi = theta / 2 and
/// c = omega^2 - 4 k sin^2(phi0), the speed at the vertical squared, theta'^2 = c + 4 k sin^2(phi):
///   c > 0: t = 2 / sqrt(c + 4 k) [F(beta1, m) - F(beta0, m)], m = sqrt(n / (1 + n)), n = 4 k / c,
///          sin(beta) = sqrt(1 + n) sin(phi) / sqrt(1 + n sin^2(phi))  (imaginary-modulus transformation);
///   c < 0 (the hub starts past the vertical, theta0 > 0, and never had that speed):
///          t = [F(beta0, m) - F(beta1, m)] / sqrt(k), m = sqrt(1 + c / (4 k)), sin(beta) = cos(phi) / m;
///   c = 0: t = [ln tan(phi1 / 2) - ln tan(phi0 / 2)] / sqrt(k).
/// F(beta, m) = std::ellint_1(m, beta), the incomplete elliptic integral of the first kind of modulus m.
double pendulum_time(double k, double omega, double theta0, double theta1) {
  const double phi0 = 0.5 * theta0, phi1 = 0.5 * theta1;
  const double s0 = std::sin(phi0);
  const double c = omega * omega - 4.0 * k * s0 * s0;
  if (c > 0.0) {
    const double n = 4.0 * k / c;
    const double m = std::min(1.0, std::sqrt(n / (1.0 + n)));
    const auto F = [&](double phi) {
      const double s = std::sin(phi);
      return std::ellint_1(
          m, std::asin(std::clamp(std::sqrt(1.0 + n) * s / std::sqrt(1.0 + n * s * s), -1.0, 1.0)));
    };
    return 2.0 / std::sqrt(c + 4.0 * k) * (F(phi1) - F(phi0));
  }
  if (c < 0.0) {
    const double m = std::sqrt(1.0 + c / (4.0 * k));
    const auto F = [&](double phi) { return std::ellint_1(m, std::asin(std::min(1.0, std::cos(phi) / m))); };
    return (F(phi0) - F(phi1)) / std::sqrt(k);
  }
  return (std::log(std::tan(0.5 * phi1)) - std::log(std::tan(0.5 * phi0))) / std::sqrt(k);
}
}  // namespace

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
  d.duration = pendulum_time(g_over_l_, d.omega_pushed, d.theta_start, d.theta_end);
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
  s.duration = d.duration;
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
