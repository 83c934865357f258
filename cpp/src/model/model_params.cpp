#include "cgopt/model/model_params.hpp"

#include <stdexcept>

namespace cgopt {

ModelParams ModelParams::goswami() {
  ModelParams p;
  p.m = 5.0;
  p.mh = 10.0;
  return p;
}

ModelParams ModelParams::uniform_rods() {
  ModelParams p;
  p.legs = LegMass::kUniformRod;
  return p;
}

ModelParams ModelParams::with_mass_distribution(double ratio, double a_over_l) {
  if (!(ratio > 0.0) || !std::isfinite(ratio))
    throw std::invalid_argument("with_mass_distribution: ratio mh / m must be finite and > 0");
  if (!(a_over_l > 0.0 && a_over_l < 1.0))
    throw std::invalid_argument("with_mass_distribution: a_over_l must lie in (0, 1)");
  ModelParams p;
  const double total = p.total_mass(), l = p.leg_length();
  p.m = total / (2.0 + ratio);
  p.mh = total - 2.0 * p.m;
  p.a = a_over_l * l;
  p.b = l - p.a;
  return p;
}

void ModelParams::validate() const {
  validate_fields(*this, "model");
  if (legs == LegMass::kUniformRod && a != b)
    throw std::invalid_argument(
        "model.legs = uniform_rod: a uniform rod's mass centre is at l/2, so a = b is "
        "needed (got a = " +
        std::to_string(a) + ", b = " + std::to_string(b) + ")");
}

}  // namespace cgopt
