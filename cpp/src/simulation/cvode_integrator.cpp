// SUNDIALS CVODE: Adams-Moulton with fixed-point iteration and CVODE's own root-finding for the
// events; the swing-toe clearance is also checked inside each step on CVODE's dense output.
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "cgopt/simulation/swing_integrator.hpp"

#include "event_location.hpp"

namespace cgopt {
namespace {

int cvode_rhs(sunrealtype, N_Vector y, N_Vector dy, void* data) {
  const auto* sys = static_cast<const SwingSystem*>(data);
  const sunrealtype* yv = N_VGetArrayPointer(y);
  SwingVector in{yv[0], yv[1], yv[2], yv[3]}, out{};
  sys->rhs(in, out);
  sunrealtype* dv = N_VGetArrayPointer(dy);
  bool finite = true;
  for (int i = 0; i < 4; ++i) {
    dv[i] = out[i];
    finite = finite && std::isfinite(out[i]);
  }
  return finite ? 0 : 1;  // recoverable: CVODE retries with a smaller step, then reports it
}

int cvode_roots(sunrealtype, N_Vector y, sunrealtype* g, void* data) {
  const auto* sys = static_cast<const SwingSystem*>(data);
  const sunrealtype* yv = N_VGetArrayPointer(y);
  std::array<double, SwingSystem::kNumEvents> gv{};
  sys->events(SwingVector{yv[0], yv[1], yv[2], yv[3]}, gv);
  bool finite = true;
  for (int i = 0; i < SwingSystem::kNumEvents; ++i) {
    g[i] = gv[i];
    finite = finite && std::isfinite(gv[i]);
  }
  return finite ? 0 : -1;  // CVODE stops with CV_RTFUNC_FAIL
}

void cvode_silent_errors(int, const char* module, const char* function, char* msg, void* data) {
  *static_cast<std::string*>(data) = std::string(module) + "/" + function + ": " + msg;
}

/// One CVODE instance with its context, vector and nonlinear solver; reused with CVodeReInit.
class CvodeIntegrator final : public SwingIntegrator {
 public:
  explicit CvodeIntegrator(const IntegratorParams& p) : params_(p) {
    check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    y_ = N_VNew_Serial(4, ctx_);
    dky_ = N_VNew_Serial(4, ctx_);
    mem_ = CVodeCreate(CV_ADAMS, ctx_);
    if (!y_ || !dky_ || !mem_) throw std::runtime_error("CVODE: allocation failed");
    N_VConst(0.0, y_);
    check(CVodeInit(mem_, cvode_rhs, 0.0, y_), "CVodeInit");
    check(CVodeSetErrHandlerFn(mem_, cvode_silent_errors, &last_error_), "CVodeSetErrHandlerFn");
    check(CVodeSStolerances(mem_, p.rtol, p.atol), "CVodeSStolerances");
    check(CVodeRootInit(mem_, SwingSystem::kNumEvents, cvode_roots), "CVodeRootInit");
    int dirs[SwingSystem::kNumEvents];
    for (int i = 0; i < SwingSystem::kNumEvents; ++i) dirs[i] = SwingSystem::kDirections[i];
    check(CVodeSetRootDirection(mem_, dirs), "CVodeSetRootDirection");
    check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    check(CVodeSetMaxStep(mem_, p.max_step), "CVodeSetMaxStep");
    check(CVodeSetMaxNumSteps(mem_, p.max_internal_steps), "CVodeSetMaxNumSteps");
  }
  ~CvodeIntegrator() override {
    CVodeFree(&mem_);
    SUNNonlinSolFree(nls_);
    N_VDestroy(dky_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  PhaseResult integrate(const SwingSystem& sys, double t0, const SwingVector& y0, double t_end,
                        Trajectory* trajectory) override {
    sunrealtype* yv = N_VGetArrayPointer(y_);
    for (int i = 0; i < 4; ++i) yv[i] = y0[i];
    PhaseResult result;
    // Every CVODE error in the step path ends the phase as an integrator failure (never a
    // throw): the flag's name and CVODE's own message go into the step's message.
    auto fail = [&](const char* what, int flag) {
      result.end = PhaseResult::End::kIntegratorFailure;
      char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS: the caller frees it
      result.message = std::string("cvode: ") + what + " returned " + (name ? name : "?") +
                       (last_error_.empty() ? "" : " (" + last_error_ + ")");
      std::free(name);
      return result;
    };
    last_error_.clear();
    if (int f = CVodeReInit(mem_, t0, y_); f < 0) return fail("CVodeReInit", f);
    if (int f = CVodeSetUserData(mem_, const_cast<SwingSystem*>(&sys)); f < 0)
      return fail("CVodeSetUserData", f);
    if (int f = CVodeSetStopTime(mem_, t_end); f < 0) return fail("CVodeSetStopTime", f);

    int dky_flag = CV_SUCCESS;  // the first failure of the dense output, if any
    auto interp = [this, &dky_flag](double t, SwingVector& y) {
      const int f = CVodeGetDky(mem_, t, 0, dky_);
      if (f < 0 && dky_flag == CV_SUCCESS) dky_flag = f;
      const sunrealtype* d = N_VGetArrayPointer(dky_);
      y = {d[0], d[1], d[2], d[3]};
    };
    if (trajectory && trajectory->t.empty()) {
      trajectory->t.push_back(t0);
      trajectory->y.push_back(y0);
      trajectory->torque.push_back(sys.torque(y0));
    }
    std::array<double, SwingSystem::kNumEvents> ga{};
    sys.events(y0, ga);
    double ta = t0;
    for (long n = 0;; ++n) {
      if (n >= params_.max_internal_steps) {
        result.end = PhaseResult::End::kIntegratorFailure;
        result.message = "cvode: more than max_internal_steps steps in one phase";
        result.t = ta;
        return result;
      }
      sunrealtype t = ta;
      const int flag = CVode(mem_, t_end, y_, &t, CV_ONE_STEP);
      if (flag < 0) {
        result.t = ta;
        return fail("CVode", flag);
      }
      if (!std::isfinite(yv[0] + yv[1] + yv[2] + yv[3])) {
        result.end = PhaseResult::End::kIntegratorFailure;
        result.message = "cvode: non-finite state";
        result.t = t;
        return result;
      }
      // A toe that dips into the ground and out again inside this step.
      const int graze_event = sys.graze_event();
      auto graze = graze_event < 0 ? std::nullopt
                                   : locate_graze(sys, ta, ga[graze_event], t, 0.0, HUGE_VAL,
                                                  params_.graze_samples, interp);
      if (dky_flag != CV_SUCCESS) {
        result.t = ta;
        return fail("CVodeGetDky", dky_flag);
      }
      if (graze) {
        if (trajectory) sample_trajectory(sys, ta, graze->t, *trajectory, interp);
        if (sys.measure_hip_work) add_hip_work(result, hip_work(sys, ta, graze->t, interp));
        result.end = PhaseResult::End::kEvent;
        result.event = graze->event;
        result.t = graze->t;
        result.y = graze->y;
        return result;
      }
      if (trajectory) sample_trajectory(sys, ta, t, *trajectory, interp);
      if (sys.measure_hip_work) add_hip_work(result, hip_work(sys, ta, t, interp));
      result.t = t;
      result.y = {yv[0], yv[1], yv[2], yv[3]};
      if (flag == CV_ROOT_RETURN) {
        int info[SwingSystem::kNumEvents];
        CVodeGetRootInfo(mem_, info);
        for (int i = 0; i < SwingSystem::kNumEvents; ++i)
          if (info[i] != 0) {
            result.end = PhaseResult::End::kEvent;
            result.event = i;
            return result;
          }
      }
      if (flag == CV_TSTOP_RETURN || t >= t_end) {
        result.end = PhaseResult::End::kTimeLimit;
        return result;
      }
      sys.events(result.y, ga);
      ta = t;
    }
  }

 private:
  static void check(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string("CVODE setup failed in ") + what);
  }
  IntegratorParams params_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector dky_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  std::string last_error_;
};
}  // namespace

std::unique_ptr<SwingIntegrator> make_cvode_integrator(const IntegratorParams& p) {
  return std::make_unique<CvodeIntegrator>(p);
}

}  // namespace cgopt
