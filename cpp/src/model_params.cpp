#include "cgopt/model_params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cgopt {
namespace {
void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0)
    throw std::invalid_argument(std::string(name) + " must be a finite positive number, got " +
                                std::to_string(value));
}
void require_finite_nonnegative(double value, const char* name) {
  if (!std::isfinite(value) || value < 0.0)
    throw std::invalid_argument(std::string(name) + " must be finite and >= 0, got " +
                                std::to_string(value));
}
}  // namespace

std::string to_string(ToeExtension option) {
  return option == ToeExtension::kAtVertical ? "at_vertical" : "when_clear";
}

ToeExtension toe_extension_from_string(const std::string& name) {
  if (name == "at_vertical") return ToeExtension::kAtVertical;
  if (name == "when_clear") return ToeExtension::kWhenClear;
  throw std::invalid_argument("model.toe_extension must be 'at_vertical' or 'when_clear', got '" +
                              name + "'");
}

std::string to_string(ToeOffModel model) {
  switch (model) {
    case ToeOffModel::kSequential: return "sequential";
    case ToeOffModel::kSimultaneous: return "simultaneous";
    case ToeOffModel::kUnchecked: return "unchecked";
  }
  return "unknown";
}

ToeOffModel toe_off_model_from_string(const std::string& name) {
  if (name == "sequential") return ToeOffModel::kSequential;
  if (name == "simultaneous") return ToeOffModel::kSimultaneous;
  if (name == "unchecked") return ToeOffModel::kUnchecked;
  throw std::invalid_argument(
      "model.toe_off must be 'sequential', 'simultaneous' or 'unchecked', got '" + name + "'");
}

ModelParams ModelParams::goswami() {
  ModelParams p;
  p.m = 5.0;
  p.mh = 10.0;
  return p;
}

void ModelParams::validate() const {
  require_positive(m, "model.m");
  require_positive(mh, "model.mh");
  require_positive(a, "model.a");
  require_positive(b, "model.b");
  require_positive(g, "model.g");
}

void ControlParams::validate() const {
  require_finite_nonnegative(kp, "control.kp");
  require_finite_nonnegative(kd, "control.kd");
}

void Action::validate() const {
  if (!std::isfinite(alpha_des) || std::abs(alpha_des) >= M_PI)
    throw std::invalid_argument("action.alpha_des must be finite with |alpha_des| < pi rad, got " +
                                std::to_string(alpha_des));
  require_finite_nonnegative(impulse, "action.impulse");
}

}  // namespace cgopt
