#pragma once
/// @file
/// One interface over the integrators that carry a swing phase to its first event.
///
/// Two implementations: CVODE (SUNDIALS; Adams with fixed-point iteration, its own root-finding,
/// the accuracy reference) and Boost.Odeint's dense-output Dormand-Prince 5(4) with the events
/// located on its dense output (the fast default). Both check the swing-toe clearance inside each
/// step on the dense output, so a toe that dips into a bump and out again within one integrator
/// step is caught (a graze).

#include <memory>
#include <string>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/model/swing_system.hpp"

namespace cgopt {

enum class IntegratorKind { kOdeint, kCvode };
template <>
struct EnumNames<IntegratorKind> {
  static constexpr std::pair<IntegratorKind, const char*> kNames[] = {{IntegratorKind::kOdeint, "odeint"},
                                                                      {IntegratorKind::kCvode, "cvode"}};
};
/// "odeint" or "cvode"; throws std::invalid_argument otherwise.
inline IntegratorKind integrator_kind_from_string(const std::string& name) {
  return enum_from_name<IntegratorKind>(name);
}
inline std::string to_string(IntegratorKind kind) { return enum_name(kind); }

struct IntegratorParams {
  IntegratorKind kind = IntegratorKind::kOdeint;
  // Defaults: the cheapest odeint setting whose step error stays below 1e-6 with no outcome
  // mismatch (single steps: planners, limit cycles, the gym environment); the MDP alone needs only
  // rtol <= 3e-7 (docs/benchmarks.md, "The accuracy the MDP needs").
  double rtol = 5e-8;
  double atol = 5e-9;
  double max_step = 0.05;
  int graze_samples = 2;
  long max_internal_steps = 100000;
  /// Odeint: skip the graze samples SwingSystem::graze_rate_bound keeps clear of the ground
  /// (event_location.hpp). Not an INI key nor part of the transitions' identity: it changes no
  /// result, only the work (tests compare both settings bit for bit).
  bool bound_grazes = true;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = IntegratorParams;
    visit(&P::kind, Field{"kind", "the integrator (docs/benchmarks.md)"});
    visit(&P::rtol, Field{"rtol", "relative tolerance"}.strictly_between(0, 1));
    visit(&P::atol, Field{"atol", "absolute tolerance", "rad, rad/s"}.strictly_between(0, 1));
    visit(&P::max_step, Field{"max_step", "largest internal step", "s"}.positive());
    visit(&P::graze_samples,
          Field{"graze_samples", "interior clearance checks per internal step (0: off)"}.between(0, 1000));
    visit(
        &P::max_internal_steps,
        Field{"max_internal_steps", "internal steps per phase before an integrator failure"}.between(1, 1e9));
  }
  void validate() const { validate_fields(*this, "integrator"); }
};

/// Samples of a swing for plots: time [s], state, hip torque [N m].
struct Trajectory {
  std::vector<double> t;
  std::vector<SwingVector> y;
  std::vector<double> torque;
  double dt = 0.005;  ///< sampling interval [s]
  void clear() {
    t.clear();
    y.clear();
    torque.clear();
  }
};

struct PhaseResult {
  enum class End { kEvent, kTimeLimit, kIntegratorFailure };
  End end = End::kTimeLimit;
  int event = -1;                  ///< index of the event that fired (SwingSystem's numbering)
  double t = 0.0;                  ///< time at the end [s]
  SwingVector y{};                 ///< state at the end
  double hip_work = 0.0;           ///< work of the hip torque over the phase [J] (if measure_hip_work)
  double hip_positive_work = 0.0;  ///< its positive part: the integral of max(power, 0) [J] (the same)
  std::string message;             ///< integrator diagnostics on failure
};

class SwingIntegrator {
 public:
  virtual ~SwingIntegrator() = default;
  /// Integrate `system` from (t0, y0) until its first event or t_end. If `trajectory` is given,
  /// append samples every trajectory->dt (and the end point).
  virtual PhaseResult integrate(const SwingSystem& system, double t0, const SwingVector& y0, double t_end,
                                Trajectory* trajectory) = 0;
};

std::unique_ptr<SwingIntegrator> make_integrator(const IntegratorParams& params);

}  // namespace cgopt
