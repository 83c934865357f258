#pragma once
/// @file
/// What the integrators do with their dense output, shared by both: event location (sign changes
/// at the ends of a step, interior samples of the graze function, bracketed root refinement), the
/// hip torque's work, and trajectory samples.

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "cgopt/model/swing_system.hpp"
#include "cgopt/simulation/swing_integrator.hpp"

namespace cgopt {

/// Below this an event function's value at the start of a step is taken as zero (see at_start).
inline constexpr double kStartZero = 1e-12;

struct EventHit {
  int event = -1;
  double t = 0.0;
  SwingVector y{};
};

/// The root of event `e` in [ta, tb], where it fires between g(ta) = ga and g(tb) = gb, refined on
/// the interpolant `interp(t, y)` by the Illinois method, with a bisection whenever the bracket
/// fails to halve, until the bracket is below 1e-13 s (the hit is then its fired end) or g
/// vanishes to rounding at a point where the event has fired (the hit is that point; a point at
/// rounding level on the other side, as next to a phase restart, is not a root).
template <class Interpolate>
EventHit refine_event(const SwingSystem& sys, int e, double ta, double ga, double tb, double gb,
                      Interpolate&& interp) {
  SwingVector y{};
  int side = 0;
  double t_hit = tb;  // the fired end of the bracket, or a point where g vanished to rounding
  for (int it = 0; it < 200 && tb - ta > 1e-13; ++it) {
    const double width = tb - ta;
    double t = (ta * gb - tb * ga) / (gb - ga);
    if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
    interp(t, y);
    const double gt = sys.event(e, y);
    if (sys.fires(e, ga, gt)) {  // root in (ta, t]
      tb = t;
      gb = gt;
      if (side == -1) ga *= 0.5;
      side = -1;
    } else {
      ta = t;
      ga = gt;
      if (side == +1) gb *= 0.5;
      side = +1;
    }
    t_hit = tb;
    if (side == -1 && std::abs(gt) <= 1e-15) {  // g vanished to rounding on the fired side
      t_hit = t;
      break;
    }
    if (tb - ta > 0.5 * width) {  // slow progress: bisect once
      const double tm = 0.5 * (ta + tb);
      interp(tm, y);
      const double gm = sys.event(e, y);
      if (sys.fires(e, ga, gm)) {
        tb = tm;
        gb = gm;
      } else {
        ta = tm;
        ga = gm;
      }
      side = 0;
      t_hit = tb;
    }
  }
  EventHit hit;
  hit.event = e;
  hit.t = t_hit;
  interp(t_hit, hit.y);
  return hit;
}

/// An event value at rounding level counts as zero at the start of a step, so that a function
/// that starts on its root (a phase restarting on the ground) fires as soon as it crosses.
inline double at_start(double g) { return std::abs(g) <= kStartZero ? 0.0 : g; }

/// The first interior crossing of the phase's graze function (SwingSystem::graze_event: the
/// swing-toe clearance when the toe is extended, the extension margin when it is retracted) in
/// (ta, tb), found by `samples` evenly spaced checks given its values ga at ta and gb at tb;
/// refined as above. If ga is already past the event's side (e.g. a clearance a rounding error
/// below zero as a phase starts on the ground), the end-of-step test cannot fire, so the last
/// sample to tb is checked too.
///
/// `rate_bound` bounds |dg/dt| over the step (SwingSystem::graze_rate_bound; +infinity: none).
/// A sample it keeps strictly on the armed side of the event (from ga or from gb) cannot fire
/// and is not evaluated, unless the next sample fires: then it is evaluated after all, as the
/// start of the bracket, so the result is the one every sample evaluated would give. Should the
/// bound prove wrong there (the sample is not on the armed side), the step is checked again
/// sample by sample.
template <class Interpolate>
std::optional<EventHit> locate_graze(const SwingSystem& sys, double ta, double ga, double tb, double gb,
                                     double rate_bound, int samples, Interpolate&& interp) {
  const int e = sys.graze_event();
  if (e < 0 || samples <= 0 || !std::isfinite(ga)) return std::nullopt;
  ga = at_start(ga);
  const bool armed = SwingSystem::kDirections[e] < 0 ? ga >= 0.0 : ga <= 0.0;
  const double side = SwingSystem::kDirections[e] < 0 ? 1.0 : -1.0;  // sign of the armed side
  const double h = (tb - ta) / (samples + 1);
  // Where the bound leaves a sample's side open: from ga, sample j is on the armed side while
  // side * ga > rate_bound * j * h; from gb, while side * gb > rate_bound * (samples + 1 - j) * h.
  const bool bounded = armed && rate_bound < HUGE_VAL && std::isfinite(gb);
  SwingVector y{};
  double t_prev = ta, g_prev = ga;
  bool prev_skipped = false;
  for (int j = 1; j <= samples + (armed ? 0 : 1); ++j) {
    const double t = j <= samples ? ta + (tb - ta) * j / (samples + 1) : tb;
    if (bounded && (side * ga > rate_bound * j * h || side * gb > rate_bound * (samples + 1 - j) * h)) {
      t_prev = t;
      prev_skipped = true;
      continue;
    }
    interp(t, y);
    const double gt = sys.graze_function(y);
    // A skipped previous sample is strictly on the armed side, where fires() depends on gt alone.
    const double g_from = prev_skipped ? side : g_prev;
    if (sys.fires(e, g_from, gt)) {
      if (prev_skipped) {
        interp(t_prev, y);
        g_prev = sys.graze_function(y);
        if (!(side * g_prev > 0.0)) return locate_graze(sys, ta, ga, tb, gb, HUGE_VAL, samples, interp);
      }
      return refine_event(sys, e, t_prev, g_prev, t, gt, interp);
    }
    t_prev = t;
    g_prev = gt;
    prev_skipped = false;
  }
  return std::nullopt;
}

/// The earliest event in the step [ta, tb] with event values ga, gb at its ends; `graze_rate_bound`
/// as in locate_graze.
template <class Interpolate>
std::optional<EventHit> locate_first_event(const SwingSystem& sys, double ta,
                                           const std::array<double, SwingSystem::kNumEvents>& ga, double tb,
                                           const std::array<double, SwingSystem::kNumEvents>& gb,
                                           double graze_rate_bound, int graze_samples, Interpolate&& interp) {
  const int graze = sys.graze_event();
  std::optional<EventHit> best =
      graze < 0 ? std::nullopt
                : locate_graze(sys, ta, ga[graze], tb, gb[graze], graze_rate_bound, graze_samples, interp);
  for (int e = 0; e < SwingSystem::kNumEvents; ++e) {
    const double g0 = at_start(ga[e]);
    if (!sys.fires(e, g0, gb[e])) continue;
    EventHit hit = refine_event(sys, e, ta, g0, tb, gb[e], interp);
    if (!best || hit.t < best->t) best = hit;
  }
  return best;
}

/// Work of the hip torque over an interval [J]: all of it, and its positive part (the work the
/// actuator puts in, counted by the cost of transport; negative work is not recovered).
struct HipWork {
  double total = 0.0;
  double positive = 0.0;
};

/// Work of the hip torque over [ta, tb]: the integral of its power (SwingSystem::hip_power: tau *
/// dtheta2, the torque acting on the relative angle) by 3-point Gauss-Legendre quadrature on the dense output
/// (order 6 in the step; the integrand is a product of interpolants, so not integrated exactly, but its error
/// is far below the integrator's own: the ledger's residual shrinks with the tolerance, as tested). The
/// positive part integrates max(power, 0) with the same nodes: where the power changes sign inside a
/// step the integrand has a kink, and the rule is only first-order accurate there (measured against a
/// fine trapezoid of the recorded trajectory, tested).
template <class Interpolate>
HipWork hip_work(const SwingSystem& sys, double ta, double tb, Interpolate&& interp) {
  if (!sys.torque_acts() || !(tb > ta)) return {};
  static constexpr double kNode = 0.7745966692414834;  // sqrt(3/5)
  static constexpr double kWeight[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  const double mid = 0.5 * (ta + tb), half = 0.5 * (tb - ta);
  const double nodes[3] = {mid - half * kNode, mid, mid + half * kNode};
  SwingVector y{};
  double sum = 0.0, positive = 0.0;
  for (int i = 0; i < 3; ++i) {
    interp(nodes[i], y);
    // SwingSystem::hip_power, written out: the paper's model keeps its product w * tau * dtheta2
    // exactly as it was (this file's callers contract to fused multiply-adds).
    if (sys.model->hip_torque_forces == HipTorqueForces::kSwingLegOnly)
      sum += kWeight[i] * sys.torque(y) * (y[2] + y[3]);
    else
      sum += kWeight[i] * sys.torque(y) * y[3];
    positive += kWeight[i] * std::max(sys.hip_power(y), 0.0);
  }
  return {half * sum, half * positive};
}

/// Adds an interval's hip work to a phase's.
inline void add_hip_work(PhaseResult& result, const HipWork& w) {
  result.hip_work += w.total;
  result.hip_positive_work += w.positive;
}

/// Appends trajectory samples at multiples of trajectory.dt in (t_from, t_to].
template <class Interpolate>
void sample_trajectory(const SwingSystem& sys, double t_from, double t_to, Trajectory& trajectory,
                       Interpolate&& interp) {
  SwingVector y{};
  double next = trajectory.t.empty() ? t_from : trajectory.t.back() + trajectory.dt;
  for (; next <= t_to; next += trajectory.dt) {
    if (next < t_from) continue;
    interp(next, y);
    trajectory.t.push_back(next);
    trajectory.y.push_back(y);
    trajectory.torque.push_back(sys.torque(y));
  }
}

}  // namespace cgopt
