// Boost.Odeint's dense-output Dormand-Prince 5(4) with the events located on its dense output.
#include <cmath>

#include <boost/numeric/odeint.hpp>

#include "cgopt/simulation/swing_integrator.hpp"

#include "event_location.hpp"

namespace cgopt {
namespace {
namespace odeint = boost::numeric::odeint;

class OdeintIntegrator final : public SwingIntegrator {
 public:
  explicit OdeintIntegrator(const IntegratorParams& p)
      : params_(p),
        stepper_(odeint::make_dense_output(p.atol, p.rtol, p.max_step,
                                           odeint::runge_kutta_dopri5<SwingVector>())) {}

  // flatten: inline the right-hand side, events and stepper into this loop (with LTO, across files).
  [[gnu::flatten]] PhaseResult integrate(const SwingSystem& sys, double t0, const SwingVector& y0,
                                         double t_end, Trajectory* trajectory) override {
    auto rhs = [&sys](const SwingVector& y, SwingVector& dy, double) { sys.rhs(y, dy); };
    auto interp = [this](double t, SwingVector& y) { stepper_.calc_state(t, y); };
    std::array<double, SwingSystem::kNumEvents> ga{}, gb{};
    sys.events(y0, ga);
    SwingVector ya = y0;
    stepper_.initialize(y0, t0, std::min(1e-2, params_.max_step));
    if (trajectory && trajectory->t.empty()) {
      trajectory->t.push_back(t0);
      trajectory->y.push_back(y0);
      trajectory->torque.push_back(sys.torque(y0));
    }
    PhaseResult result;
    for (long n = 0; n < params_.max_internal_steps; ++n) {
      const auto [ta, tb] = stepper_.do_step(rhs);
      const SwingVector& yb = stepper_.current_state();
      if (!std::isfinite(yb[0] + yb[1] + yb[2] + yb[3])) {
        result.end = PhaseResult::End::kIntegratorFailure;
        result.message = "odeint: non-finite state";
        result.t = tb;
        return result;
      }
      sys.events(yb, gb);
      if (!std::isfinite(gb[0] + gb[1] + gb[2] + gb[3] + gb[4])) {
        result.end = PhaseResult::End::kIntegratorFailure;
        result.message = "odeint: non-finite event function";
        result.t = tb;
        return result;
      }
      const double graze_bound =
          params_.bound_grazes && sys.graze_event() >= 0 ? sys.graze_rate_bound(ya, yb, tb - ta) : HUGE_VAL;
      if (auto hit = locate_first_event(sys, ta, ga, tb, gb, graze_bound, params_.graze_samples, interp);
          hit && hit->t <= t_end) {
        if (trajectory) sample_trajectory(sys, ta, hit->t, *trajectory, interp);
        if (sys.measure_hip_work) add_hip_work(result, hip_work(sys, ta, hit->t, interp));
        result.end = PhaseResult::End::kEvent;
        result.event = hit->event;
        result.t = hit->t;
        result.y = hit->y;
        return result;
      }
      if (tb >= t_end) {
        if (trajectory) sample_trajectory(sys, ta, t_end, *trajectory, interp);
        if (sys.measure_hip_work) add_hip_work(result, hip_work(sys, ta, t_end, interp));
        result.end = PhaseResult::End::kTimeLimit;
        result.t = t_end;
        interp(t_end, result.y);
        return result;
      }
      if (trajectory) sample_trajectory(sys, ta, tb, *trajectory, interp);
      if (sys.measure_hip_work) add_hip_work(result, hip_work(sys, ta, tb, interp));
      ga = gb;
      ya = yb;
    }
    result.end = PhaseResult::End::kIntegratorFailure;
    result.message = "odeint: more than max_internal_steps steps in one phase";
    result.t = stepper_.current_time();
    result.y = stepper_.current_state();
    return result;
  }

 private:
  IntegratorParams params_;
  odeint::result_of::make_dense_output<odeint::runge_kutta_dopri5<SwingVector>>::type stepper_;
};
}  // namespace

std::unique_ptr<SwingIntegrator> make_odeint_integrator(const IntegratorParams& p) {
  return std::make_unique<OdeintIntegrator>(p);
}

}  // namespace cgopt
