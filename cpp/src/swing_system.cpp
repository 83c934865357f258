#include "cgopt/swing_system.hpp"

#include <cmath>

#include "cgopt/compass_gait.hpp"
#include "cgopt/fast_sincos.hpp"

namespace cgopt {

double SwingSystem::torque(const SwingVector& y) const {
  if (phase == SwingPhase::kPassive) return 0.0;
  const double alpha = y[1] - M_PI;
  return control->kp * (alpha_des - alpha) - control->kd * y[3];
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
/// The swing-toe clearance given sin and cos of theta1 (shared with the hip clearance in events()).
double swing_toe_clearance_with(const SwingSystem& sys, const SwingVector& y, double s1,
                                double c1) {
  const double l = sys.model->leg_length();
  double sphi, cphi;
  fast_sincos(y[0] + y[1], sphi, cphi);
  const double x = sys.toe_x + l * (c1 + cphi);
  const double h = sys.toe_y + l * (s1 + sphi);
  return h - sys.terrain->height(x);
}
}  // namespace

double SwingSystem::swing_toe_clearance(const SwingVector& y) const {
  double s1, c1;
  fast_sincos(y[0], s1, c1);
  return swing_toe_clearance_with(*this, y, s1, c1);
}

void SwingSystem::events(const SwingVector& y, std::array<double, kNumEvents>& g) const {
  const double l = model->leg_length();
  double s1, c1;  // one sincos for both clearances
  fast_sincos(y[0], s1, c1);
  const double hip_clearance = toe_y + l * s1 - terrain->height(toe_x + l * c1);
  if (phase == SwingPhase::kPassive) {
    g[0] = y[0] - M_PI / 2;
    g[1] = y[2];
    g[3] = 1.0;
  } else {
    g[0] = swing_toe_clearance_with(*this, y, s1, c1);
    g[1] = y[0] - M_PI / 2;
    g[3] = y[1] - M_PI;  // alpha: the swing leg passes the stance leg
  }
  g[2] = hip_clearance;
}

bool SwingSystem::fires(int e, double g0, double g1) const {
  return kDirections[e] < 0 ? (g0 >= 0.0 && g1 < 0.0) : (g0 <= 0.0 && g1 > 0.0);
}

}  // namespace cgopt
