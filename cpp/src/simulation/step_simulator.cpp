#include "cgopt/simulation/step_simulator.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"

namespace cgopt {

StepSimulator::StepSimulator(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                             const SimulatorParams& params)
    : model_(model), control_(control), terrain_(terrain), params_(params) {
  model_.validate();
  control_.validate();
  params_.validate();
  integrator_ = make_integrator(params_.integrator);
}

SwingSystem StepSimulator::system(double toe_x, SwingPhase phase, double alpha_des) const {
  SwingSystem sys;
  sys.model = &model_;
  sys.control = &control_;
  sys.terrain = &terrain_;
  sys.toe_x = toe_x;
  sys.toe_y = terrain_.height(toe_x);
  sys.alpha_des = alpha_des;
  sys.phase = phase;
  sys.measure_hip_work = measure_hip_work_;
  return sys;
}

namespace {
constexpr double kScuffTolerance = 1e-6;  // [m]
constexpr double kTripTolerance = 1e-6;   // [m] toe to riser distance, toe below the upper edge

constexpr double kHipTieTolerance = 1e-9;  // [m] hip clearance counted as touching the ground
constexpr double kSlopeProbe = 1e-9;       // [m] behind the stance toe: where its left-hand slope is read

/// The failure a phase of `sys` ended in, other than the events that continue the step.
StepFailure failure_of_phase_end(const SwingSystem& sys, const PhaseResult& r) {
  if (r.end == PhaseResult::End::kTimeLimit) return StepFailure::kTimeLimit;
  if (r.end == PhaseResult::End::kIntegratorFailure) return StepFailure::kIntegratorFailure;
  switch (r.event) {
    case SwingSystem::kBackwardEvent:
      return StepFailure::kFellBackward;
    case SwingSystem::kHipEvent:
      return StepFailure::kHipHitGround;
    case SwingSystem::kHorizontalEvent: {  // theta1 left (0, pi): forward past 0, or back past pi
      // On level ground the hip reaches the ground exactly as the leg is horizontal: call it that.
      std::array<double, SwingSystem::kNumEvents> g{};
      sys.events(r.y, g);
      if (g[SwingSystem::kHipEvent] <= kHipTieTolerance) return StepFailure::kHipHitGround;
      return r.y[0] < M_PI / 2 ? StepFailure::kFellForward : StepFailure::kFellBackward;
    }
    default:
      return StepFailure::kIntegratorFailure;  // not reached: the caller handles the rest
  }
}
/// Whether the toe-off `strike` sent the walker airborne; if so, `o` fails there, ending at `end`.
bool airborne(const ToeOffStrike& strike, const WalkerState& end, StepOutcome& o) {
  if (strike.airborne == AirborneReason::kNone) return false;
  o.failure = StepFailure::kAirborne;
  o.message = "airborne: " + to_string(strike.airborne);
  o.end = end;
  return true;
}
}  // namespace

void StepSimulator::check_start_state(const WalkerState& s) const {
  s.require_finite("state");
  // The stance toe is at (x, h(x)) by definition; the swing toe must be on the ground too.
  const double l = model_.leg_length();
  const double phi = s.theta1 + s.theta2;
  const double xt = s.x + l * (std::cos(s.theta1) + std::cos(phi));
  const double yt = terrain_.height(s.x) + l * (std::sin(s.theta1) + std::sin(phi));
  const double tol = kGroundTolerance;
  if (std::abs(yt - terrain_.height(xt)) <= tol || std::abs(yt - terrain_.height_left(xt)) <= tol) return;
  if (const auto riser = terrain_.riser_near(xt, tol))  // at a step: anywhere on its riser
    if (yt >= riser->lower() - tol && yt <= riser->upper() + tol) return;
  std::ostringstream m;
  m.precision(9);
  m << "state: the swing toe is " << yt - terrain_.height(xt) << " m "
    << (yt > terrain_.height(xt) ? "above" : "below") << " the ground at x = " << xt
    << "; a step starts from a post-collision state with both feet on the ground (within " << tol
    << " m), e.g. WalkerState::from_mesh";
  throw std::invalid_argument(m.str());
}

PassiveSwing StepSimulator::begin(const WalkerState& s, double impulse, Trajectory* trajectory) {
  if (!(impulse >= 0.0) || !std::isfinite(impulse))
    throw std::invalid_argument("impulse must be finite and >= 0 kg m/s");
  check_start_state(s);
  PassiveSwing out;
  StepOutcome& o = out.outcome;
  o.start = s;
  o.launch = s;
  const ToeOffTiming timing = model_.toe_off_timing;
  if (impulse > 0.0 && timing == ToeOffTiming::kBeforeNextStrike) out.closing_impulse = impulse;
  if (impulse > 0.0 && timing == ToeOffTiming::kRewound) {
    const WalkerState pre = rewind(model_, s);
    const Eigen::Vector2d lead_normal(-terrain_.slope(s.x), 1.0);
    const Eigen::Vector2d trail_normal(-terrain_.slope(pre.x), 1.0);
    const ToeOffStrike strike = toe_off_strike(model_, pre, impulse, lead_normal, trail_normal);
    if (airborne(strike, pre, o)) return out;
    o.launch = strike.post;
    o.launch.x = s.x;  // the strike point is s's stance toe by construction
  }
  if (model_.collision == CollisionModel::kTrailingToeLifts) {  // the strike that launches the swing
    const Eigen::Vector2d trail_normal(-terrain_.slope(s.x + o.launch.swing_toe_dx(model_)), 1.0);
    if (swing_toe_velocity(model_, o.launch).dot(trail_normal) < 0.0) {
      o.failure = StepFailure::kTrailingToeStays;
      o.end = o.launch;
      return out;
    }
  }
  if (impulse > 0.0 && timing == ToeOffTiming::kAfterStrike) {  // a push at the trailing toe, no rewind
    const Eigen::Vector2d stance_normal(-terrain_.slope(s.x), 1.0);
    const Eigen::Vector2d trail_normal(-terrain_.slope(s.x + s.swing_toe_dx(model_)), 1.0);
    const ToeOffStrike push = toe_off_after_strike(model_, s, impulse, stance_normal, trail_normal);
    if (airborne(push, s, o)) return out;
    o.launch = push.post;
  }
  const SwingVector y0{o.launch.theta1, o.launch.theta2, o.launch.dtheta1, o.launch.dtheta2};
  if (!(y0[0] > 0.0 && y0[0] < M_PI)) {  // the stance leg starts past horizontal
    o.failure = y0[0] >= M_PI ? StepFailure::kFellBackward : StepFailure::kFellForward;
    o.end = o.launch;
    return out;
  }
  if (y0[0] <= M_PI / 2) {  // already past vertical at the strike: the gate is open at once
    out.gate_y = y0;
    out.reached_gate = true;
    o.gate_time = 0.0;
    return out;
  }
  if (y0[2] >= 0.0) {  // rotating backward from the start
    o.failure = StepFailure::kFellBackward;
    o.end = o.launch;
    return out;
  }
  // A torque window open before vertical: the shared part ends where the torque turns on.
  const bool early_torque = control_.torque_before_vertical();
  const double torque_on = control_.torque_on_theta1();
  if (early_torque && y0[0] < torque_on) {  // on from the strike
    out.torque_on_before_gate = true;
    out.torque_on_y = y0;
    return out;
  }
  SwingSystem sys = system(s.x, SwingPhase::kPassive, 0.0);
  if (early_torque) sys.gate_angle = torque_on;
  const PhaseResult r = integrator_->integrate(sys, 0.0, y0, params_.max_step_time, trajectory);
  o.duration = r.t;
  o.end = WalkerState::from_y(s.x, Eigen::Vector4d(r.y[0], r.y[1], r.y[2], r.y[3]));
  o.message = r.message;
  if (r.end == PhaseResult::End::kEvent && r.event == 0 && early_torque) {  // the torque turns on
    out.torque_on_before_gate = true;
    out.torque_on_y = r.y;
    out.torque_on_time = r.t;
    return out;
  }
  if (r.end == PhaseResult::End::kEvent && r.event == 0) {  // the gate opens
    out.gate_y = r.y;
    out.reached_gate = true;
    o.gate_time = r.t;
    return out;
  }
  o.failure = failure_of_phase_end(sys, r);
  return out;
}

bool StepSimulator::toe_clears_at_crossing(const SwingSystem& sys, const SwingVector& y) const {
  // The swing toe sits at the stance toe (equal legs), so its velocity is that of a point of the
  // swing leg at the stance toe: -l dtheta2 e_perp(theta1), forward and down, perpendicular to
  // the stance leg. It clears only where the ground bends down at the stance toe (a convex edge): the
  // clearance fell as the toe came from behind (v_y - h'(x-) v_x <= 0) and grows ahead (v_y - h'(x+) v_x >
  // 0). On ground with one slope through the stance toe, a toe that "clears" ahead was already below the
  // ground just behind it (a graze an integrator step may hide): that is a scuff.
  const WalkerState w = WalkerState::from_y(sys.toe_x, Eigen::Vector4d(y[0], y[1], y[2], y[3]));
  const Eigen::Vector2d v = swing_toe_velocity(model_, w);
  const double slope_behind = terrain_.slope(sys.toe_x - kSlopeProbe);
  return v.y() - slope_behind * v.x() <= 0.0 && v.y() - terrain_.slope(sys.toe_x) * v.x() > 0.0;
}

StepOutcome StepSimulator::finish(const PassiveSwing& passive, double alpha_des, Trajectory* trajectory) {
  if (!std::isfinite(alpha_des)) throw std::invalid_argument("alpha_des must be finite");
  StepOutcome o = passive.outcome;
  if (!passive.reached_gate && !passive.torque_on_before_gate) return o;
  const double x = o.start.x;
  SwingVector gate_y = passive.gate_y;
  if (passive.torque_on_before_gate) {  // the powered swing from where the torque turned on to the gate
    SwingSystem powered = system(x, SwingPhase::kPassive, alpha_des);
    powered.torque_before_gate = true;
    const PhaseResult r = integrator_->integrate(powered, passive.torque_on_time, passive.torque_on_y,
                                                 params_.max_step_time, trajectory);
    o.hip_work += r.hip_work;
    o.hip_positive_work += r.hip_positive_work;
    o.duration = r.t;
    o.end = WalkerState::from_y(x, Eigen::Vector4d(r.y[0], r.y[1], r.y[2], r.y[3]));
    o.message = r.message;
    if (r.end != PhaseResult::End::kEvent || r.event != 0) {
      o.failure = failure_of_phase_end(powered, r);
      return o;
    }
    gate_y = r.y;
    o.gate_time = r.t;
  }
  SwingSystem sys = system(x, SwingPhase::kControlled, alpha_des);
  o.legs_crossed_after_gate = gate_y[1] < M_PI;
  // When the toe extends: at_vertical at the gate, when it must not be in the ground; when_clear
  // at the gate only if it is ahead of the stance toe and above the terrain, else later (event 3).
  if (model_.toe_extension == ToeExtension::kAtVertical) {
    if (sys.swing_toe_clearance(gate_y) < 0.0 && o.gate_time > 0.0) {
      o.failure = StepFailure::kScuff;
      o.end = WalkerState::from_y(x, Eigen::Vector4d(gate_y.data()));
      return o;
    }
  } else if (!(sys.extension_margin(gate_y) > 0.0)) {  // the retracted phase's own event function
    sys.phase = SwingPhase::kRetracted;
  }
  if (sys.phase == SwingPhase::kControlled) o.extension_time = o.gate_time;

  double t = o.gate_time;
  SwingVector y = gate_y;
  PhaseResult r;
  for (;;) {  // ends: each continue leaves kRetracted or turns watch_crossing off, once each
    r = integrator_->integrate(sys, t, y, params_.max_step_time, trajectory);
    o.hip_work += r.hip_work;
    o.hip_positive_work += r.hip_positive_work;
    t = r.t;
    y = r.y;
    if (r.end != PhaseResult::End::kEvent) break;
    if (sys.phase == SwingPhase::kRetracted && r.event == SwingSystem::kExtensionEvent) {
      sys.phase = SwingPhase::kControlled;  // ahead of the stance toe and clear: the toe extends
      sys.watch_crossing = false;           // the legs have crossed (dx > 0); going back is a scuff at dx = 0
      o.extension_time = t;
      continue;
    }
    // The legs cross with the toe extended: it passes the stance toe's point, where its clearance
    // touches zero too (so an integrator may report either event first, or both at once).
    const bool at_crossing = r.event == SwingSystem::kCrossingEvent ||
                             (r.event == SwingSystem::kStrikeEvent && sys.watch_crossing &&
                              std::abs(sys.swing_toe_dx(y)) <= kScuffTolerance);
    if (sys.phase == SwingPhase::kControlled && at_crossing && toe_clears_at_crossing(sys, y)) {
      sys.watch_crossing = false;  // the toe passed the stance toe above the falling ground
      continue;
    }
    break;
  }
  if (trajectory && (trajectory->t.empty() || trajectory->t.back() < r.t)) {  // the step's end point
    trajectory->t.push_back(r.t);
    trajectory->y.push_back(r.y);
    trajectory->torque.push_back(sys.torque(r.y));
  }
  o.duration = r.t;
  o.end = WalkerState::from_y(x, Eigen::Vector4d(r.y[0], r.y[1], r.y[2], r.y[3]));
  o.message = r.message;
  if (r.end == PhaseResult::End::kEvent && r.event == SwingSystem::kCrossingEvent) {
    o.failure = StepFailure::kScuff;  // the legs crossed and the toe entered the ground
    return o;
  }
  if (r.end != PhaseResult::End::kEvent || r.event != SwingSystem::kStrikeEvent) {
    o.failure = failure_of_phase_end(sys, r);
    return o;
  }
  // With equal legs, a swing toe that passes the stance leg after the gate sweeps through the
  // stance toe's own point while moving down: the crossing at (or behind) the stance toe is a scuff.
  const double dx = sys.swing_toe_dx(r.y);
  if (dx <= kScuffTolerance) {
    o.failure = StepFailure::kScuff;
    return o;
  }
  // At a riser the clearance jumps, so the located "strike" sits on the discontinuity: a toe
  // there below the step's upper edge hit the riser (a toe landing on the top is at clearance 0).
  if (const auto riser = terrain_.riser_near(x + dx, kTripTolerance)) {
    const double toe_y = sys.swing_toe_clearance(r.y) + terrain_.height(x + dx);
    if (toe_y < riser->upper() - kTripTolerance) {
      o.failure = StepFailure::kTrip;
      return o;
    }
  }
  if (terrain_.in_gap(x + dx)) {
    o.failure = StepFailure::kLandedInGap;
    return o;
  }
  if (passive.closing_impulse > 0.0) {  // toe_off_timing = before_next_strike: push, then strike
    const Eigen::Vector2d lead_normal(-terrain_.slope(x + dx), 1.0), trail_normal(-terrain_.slope(x), 1.0);
    const ToeOffStrike strike =
        toe_off_strike(model_, o.end, passive.closing_impulse, lead_normal, trail_normal);
    if (airborne(strike, o.end, o)) return o;
    o.next = strike.post;
  } else {
    o.next = heel_strike(model_, o.end);
  }
  o.ok = true;
  o.distance = o.next.x - o.start.x;
  return o;
}

StepOutcome StepSimulator::step(const WalkerState& s, const Action& a, Trajectory* trajectory) {
  if (!std::isfinite(a.alpha_des)) throw std::invalid_argument("alpha_des must be finite");
  return finish(begin(s, a.impulse, trajectory), a.alpha_des, trajectory);
}

}  // namespace cgopt
