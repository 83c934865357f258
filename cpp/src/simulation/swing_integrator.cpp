#include "cgopt/simulation/swing_integrator.hpp"

#include <cmath>
#include <stdexcept>

namespace cgopt {

std::unique_ptr<SwingIntegrator> make_odeint_integrator(const IntegratorParams& p);
std::unique_ptr<SwingIntegrator> make_cvode_integrator(const IntegratorParams& p);

std::unique_ptr<SwingIntegrator> make_integrator(const IntegratorParams& params) {
  params.validate();
  return params.kind == IntegratorKind::kOdeint ? make_odeint_integrator(params)
                                                : make_cvode_integrator(params);
}

}  // namespace cgopt
