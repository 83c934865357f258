#include "cgopt/swing_integrator.hpp"

#include <cmath>
#include <stdexcept>

namespace cgopt {

std::unique_ptr<SwingIntegrator> make_odeint_integrator(const IntegratorParams& p);
std::unique_ptr<SwingIntegrator> make_cvode_integrator(const IntegratorParams& p);

IntegratorKind integrator_kind_from_string(const std::string& name) {
  if (name == "odeint") return IntegratorKind::kOdeint;
  if (name == "cvode") return IntegratorKind::kCvode;
  throw std::invalid_argument("integrator must be 'odeint' or 'cvode', got '" + name + "'");
}

std::string to_string(IntegratorKind kind) { return kind == IntegratorKind::kOdeint ? "odeint" : "cvode"; }

void IntegratorParams::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(rtol) || rtol >= 1.0) throw std::invalid_argument("integrator.rtol must be in (0, 1)");
  if (!positive(atol)) throw std::invalid_argument("integrator.atol must be > 0");
  if (!positive(max_step)) throw std::invalid_argument("integrator.max_step must be > 0 s");
  if (graze_samples < 0) throw std::invalid_argument("integrator.graze_samples must be >= 0");
  if (max_internal_steps <= 0) throw std::invalid_argument("integrator.max_internal_steps must be > 0");
}

std::unique_ptr<SwingIntegrator> make_integrator(const IntegratorParams& params) {
  params.validate();
  return params.kind == IntegratorKind::kOdeint ? make_odeint_integrator(params)
                                                : make_cvode_integrator(params);
}

}  // namespace cgopt
