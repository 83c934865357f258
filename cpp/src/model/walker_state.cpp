#include "cgopt/model/walker_state.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cgopt/model/model_params.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

double WalkerState::alpha() const { return theta2 - M_PI; }

double WalkerState::swing_toe_dx(const ModelParams& model) const {
  const double l = model.leg_length();
  return l * (std::cos(theta1) + std::cos(theta1 + theta2));
}

WalkerState WalkerState::from_mesh(const ModelParams& model, const Terrain& terrain, const MeshCoords& m) {
  if (!std::isfinite(m.x1) || !std::isfinite(m.x2) || !std::isfinite(m.dtheta1) || !std::isfinite(m.dtheta2))
    throw std::invalid_argument("mesh coordinates must be finite");
  if (m.x2 >= 0.0)
    throw std::invalid_argument("mesh coordinate x2 (swing toe relative to stance toe) must be < 0, got " +
                                std::to_string(m.x2));
  const double l = model.leg_length();
  const double dh = terrain.height(m.x1 + m.x2) - terrain.height(m.x1);
  const double d = std::hypot(m.x2, dh);
  if (d >= 2.0 * l) {
    std::ostringstream s;
    s << "toes " << d << " m apart cannot both touch the ground with legs of " << l << " m";
    throw std::invalid_argument(s.str());
  }
  // Isosceles triangle toe-hip-toe: the stance leg leans back from the base direction by gamma.
  double beta = std::atan2(dh, m.x2);  // stance toe -> swing toe, near pi
  if (beta < 0.0) beta += 2.0 * M_PI;
  const double gamma = std::acos(0.5 * d / l);
  WalkerState s;
  s.x = m.x1;
  s.theta1 = beta - gamma;
  // The hip -> swing-toe direction is beta + gamma, so theta2 = 2 gamma and alpha = 2 gamma - pi < 0.
  s.theta2 = 2.0 * gamma;
  s.dtheta1 = m.dtheta1;
  s.dtheta2 = m.dtheta2;
  return s;
}

MeshCoords WalkerState::to_mesh(const ModelParams& model, const Terrain& terrain) const {
  require_finite();
  return {terrain.wrap(x), swing_toe_dx(model), dtheta1, dtheta2};
}

void WalkerState::require_finite(const char* name) const {
  if (std::isfinite(x) && std::isfinite(theta1) && std::isfinite(theta2) && std::isfinite(dtheta1) &&
      std::isfinite(dtheta2))
    return;
  std::ostringstream m;
  m << name << " must be finite, got x = " << x << ", theta1 = " << theta1 << ", theta2 = " << theta2
    << ", dtheta1 = " << dtheta1 << ", dtheta2 = " << dtheta2;
  throw std::invalid_argument(m.str());
}

}  // namespace cgopt
