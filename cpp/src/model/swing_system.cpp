#include "cgopt/model/swing_system.hpp"

#include <algorithm>
#include <cmath>

#include "cgopt/model/compass_gait.hpp"

#include "fast_sincos.hpp"

namespace cgopt {

double SwingSystem::torque(const SwingVector& y) const {
  if (phase == SwingPhase::kPassive && !torque_before_gate) return 0.0;
  return control->pd_torque(alpha_des, y[1] - M_PI, y[3]);  // alpha = theta2 - pi
}

double SwingSystem::hip_power(const SwingVector& y) const {
  const double tau = torque(y);
  return model->hip_torque_forces == HipTorqueForces::kSwingLegOnly ? tau * (y[2] + y[3]) : tau * y[3];
}

void SwingSystem::rhs(const SwingVector& y, SwingVector& dy) const {
  dy[0] = y[2];
  dy[1] = y[3];
  accelerations(*model, y[0], y[1], y[2], y[3], torque(y), dy[2], dy[3]);
}

double SwingSystem::swing_toe_dx(const SwingVector& y) const {
  const double l = model->leg_length();
  return l * (std::cos(y[0]) + std::cos(y[0] + y[1]));
}

namespace {
/// The swing toe relative to the stance toe: dx [m] and clearance above the terrain [m].
struct SwingToe {
  double dx, clearance;
};
/// The swing toe given sin and cos of theta1 (shared with the hip clearance in events()).
SwingToe swing_toe_with(const SwingSystem& sys, const SwingVector& y, double s1, double c1) {
  const double l = sys.model->leg_length();
  double sphi, cphi;
  fast_sincos(y[0] + y[1], sphi, cphi);
  const double dx = l * (c1 + cphi);
  const double h = sys.toe_y + l * (s1 + sphi);
  return {dx, h - sys.terrain->height_unchecked(sys.toe_x + dx)};
}
double swing_toe_clearance_with(const SwingSystem& sys, const SwingVector& y, double s1, double c1) {
  return swing_toe_with(sys, y, s1, c1).clearance;
}
double extension_margin_with(const SwingSystem& sys, const SwingVector& y, double s1, double c1) {
  const SwingToe toe = swing_toe_with(sys, y, s1, c1);
  return std::min(toe.dx, toe.clearance);
}
}  // namespace

double SwingSystem::swing_toe_clearance(const SwingVector& y) const {
  double s1, c1;
  fast_sincos(y[0], s1, c1);
  return swing_toe_clearance_with(*this, y, s1, c1);
}

double SwingSystem::extension_margin(const SwingVector& y) const {
  double s1, c1;
  fast_sincos(y[0], s1, c1);
  return extension_margin_with(*this, y, s1, c1);
}

int SwingSystem::graze_event() const {
  switch (phase) {
    case SwingPhase::kPassive:
      return -1;
    case SwingPhase::kRetracted:
      return kExtensionEvent;
    case SwingPhase::kControlled:
      return kStrikeEvent;
  }
  return -1;
}

double SwingSystem::graze_function(const SwingVector& y) const {
  return phase == SwingPhase::kRetracted ? extension_margin(y) : swing_toe_clearance(y);
}

namespace {
/// How much the bound on the swing toe's speed over an integrator step exceeds the estimate from the
/// step's ends (each angular rate at most its larger end value plus its change over the step).
/// Between the ends of an accepted step the rates are smooth to the step's error tolerance, so
/// the estimate already holds; the factor covers a rate that peaks inside the step.
constexpr double kSpeedBoundSafety = 2.0;
}  // namespace

double SwingSystem::graze_rate_bound(const SwingVector& ya, const SwingVector& yb, double dt) const {
  // The swing toe's velocity is l (dtheta1 e1 + (dtheta1 + dtheta2) e2) for unit vectors e1, e2
  // (along the legs' normals), so its speed is at most l (|dtheta1| + |dtheta1 + dtheta2|).
  const auto rate = [](double a, double b) { return std::max(std::abs(a), std::abs(b)) + std::abs(b - a); };
  const double speed =
      kSpeedBoundSafety * model->leg_length() * (rate(ya[2], yb[2]) + rate(ya[2] + ya[3], yb[2] + yb[3]));
  if (!std::isfinite(speed) || !std::isfinite(dt)) return HUGE_VAL;
  if (!terrain->steps().empty()) {  // the clearance jumps at a riser: no bound near one
    const double xa = toe_x + swing_toe_dx(ya), xb = toe_x + swing_toe_dx(yb);
    if (!std::isfinite(xa + xb)) return HUGE_VAL;
    const double reach = speed * dt + 1e-9;  // [m] a riser at the range's end counts
    if (terrain->riser_between(std::min(xa, xb) - reach, std::max(xa, xb) + reach)) return HUGE_VAL;
  }
  // The toe's dx changes at most at its speed; its clearance y - h(x), h Lipschitz with
  // max|h'| away from risers, at most (1 + max|h'|) times it; so does min(dx, clearance).
  return speed * (1.0 + terrain->max_abs_slope());
}

void SwingSystem::events(const SwingVector& y, std::array<double, kNumEvents>& g) const {
  const double l = model->leg_length();
  double s1, c1;  // one sincos for both clearances
  fast_sincos(y[0], s1, c1);
  const double hip_clearance = toe_y + l * s1 - terrain->height_unchecked(toe_x + l * c1);
  switch (phase) {
    case SwingPhase::kPassive:
      g[0] = y[0] - gate_angle;
      g[1] = y[2];
      g[3] = 1.0;
      g[4] = M_PI - y[0];
      break;
    case SwingPhase::kRetracted:
      g[0] = 1.0;
      g[1] = y[0] - M_PI / 2;
      g[3] = extension_margin_with(*this, y, s1, c1);
      g[4] = y[0];
      break;
    case SwingPhase::kControlled:
      g[0] = swing_toe_clearance_with(*this, y, s1, c1);
      g[1] = y[0] - M_PI / 2;
      g[3] = watch_crossing ? y[1] - M_PI : 1.0;  // alpha: the swing leg passes the stance leg
      g[4] = y[0];
      break;
  }
  g[2] = hip_clearance;
}

double SwingSystem::event(int e, const SwingVector& y) const {
  // The same expressions as events(), case by case (one sincos where a clearance needs it).
  const double l = model->leg_length();
  if (e == kHipEvent) {
    double s1, c1;
    fast_sincos(y[0], s1, c1);
    return toe_y + l * s1 - terrain->height_unchecked(toe_x + l * c1);
  }
  switch (phase) {
    case SwingPhase::kPassive:
      return e == 0 ? y[0] - gate_angle : e == 1 ? y[2] : e == 3 ? 1.0 : M_PI - y[0];
    case SwingPhase::kRetracted:
      if (e == kExtensionEvent) {
        double s1, c1;
        fast_sincos(y[0], s1, c1);
        return extension_margin_with(*this, y, s1, c1);
      }
      return e == 0 ? 1.0 : e == 1 ? y[0] - M_PI / 2 : y[0];
    case SwingPhase::kControlled:
      if (e == kStrikeEvent) {
        double s1, c1;
        fast_sincos(y[0], s1, c1);
        return swing_toe_clearance_with(*this, y, s1, c1);
      }
      return e == 1 ? y[0] - M_PI / 2 : e == 3 ? (watch_crossing ? y[1] - M_PI : 1.0) : y[0];
  }
  return 0.0;
}

bool SwingSystem::fires(int e, double g0, double g1) const {
  return kDirections[e] < 0 ? (g0 >= 0.0 && g1 < 0.0) : (g0 <= 0.0 && g1 > 0.0);
}

}  // namespace cgopt
