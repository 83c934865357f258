#pragma once
/// @file
/// One step of the walker: from a post-collision state and an action to the next post-collision
/// state (the paper's step-to-step map, Sections II-A and II-D; docs/model.md, "One transition").
///
/// 1. With impulse P > 0, rewind s to its pre-collision state s-, apply the toe-off at the trailing
///    toe, check the leading toe still moves into the ground (else: airborne), and strike again:
///    s+(P). With P = 0, s+ = s exactly. (ModelParams::toe_off_timing: after_strike pushes at s's
///    trailing toe instead, no rewind; before_next_strike pushes at the end of step 3, just before
///    the strike of step 4. ModelParams::collision = trailing_toe_lifts: the strike that launches
///    the swing must leave the trailing toe moving off the ground, else kTrailingToeStays.)
/// 2. Passive phase from s+ until the stance leg is vertical (theta1 = pi/2); the swing toe is
///    retracted (with a torque window open before vertical, ControlParams::torque_window, the PD
///    torque acts from where the window opens). Then the PD torque acts, and the toe extends
///    (ModelParams::toe_extension): at_vertical: at once (if it is then below the ground: scuff); when_clear:
///    at once if it is ahead of the stance toe and above the terrain, else at the first instant it is (an
///    event).
/// 3. Controlled phase until the extended swing toe crosses the ground downward. Ahead of the
///    stance toe it is a heel strike (in a gap: failure; against a step's riser below its top
///    edge: a trip); behind or at it, a scuff. If the legs cross with the toe extended, the toe
///    passes through the stance toe's point: a scuff unless the ground bends down there (a convex
///    edge) more steeply than the toe's path (then the swing goes on).
/// 4. The heel strike without toe-off gives the next mesh state s'; distance = x(s') - x(s).
/// A stance leg that leaves (0, pi) (past horizontal) is a fall, never a heel strike.
///
/// Input: a step starts from a post-collision state with both feet on the ground. step() and
/// begin() refuse (std::invalid_argument) a state with a non-finite value or whose swing toe is
/// more than kGroundTolerance off the terrain (the stance toe is on the ground by construction).
/// WalkerState::from_mesh gives such states, and the simulator's own next states satisfy the check
/// to the event location's accuracy (~1e-10 m), so a trial can pass them back in.

#include <iterator>
#include <memory>
#include <string>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/model/action.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/simulation/swing_integrator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// Why a step did not complete. Names (to_string) are stable: files and Python use them.
enum class StepFailure {
  kNone = 0,
  kFellBackward,  ///< the stance leg did not pass vertical (or came back over it)
  kHipHitGround,  ///< the hip reached the terrain
  kTimeLimit,     ///< no heel strike within SimulatorParams::max_step_time
  kLandedInGap,   ///< the heel strike lies in a no-go gap
  kScuff,         ///< the swing toe extended into the ground or swept through it at/behind the stance toe
  kAirborne,      ///< after the toe-off impulse the leading toe moves away from the ground
  kIntegratorFailure,  ///< the integrator reported an error
  kTrip,               ///< the swing toe met a step's riser below its top edge
  kFellForward,        ///< the stance leg passed horizontal (theta1 <= 0) before a heel strike
  kTrailingToeStays,   ///< collision = trailing_toe_lifts: after the strike the trailing toe moves into the
                       ///< ground
};
template <>
struct EnumNames<StepFailure> {
  static constexpr std::pair<StepFailure, const char*> kNames[] = {
      {StepFailure::kNone, "none"},
      {StepFailure::kFellBackward, "fell_backward"},
      {StepFailure::kHipHitGround, "hip_hit_ground"},
      {StepFailure::kTimeLimit, "time_limit"},
      {StepFailure::kLandedInGap, "landed_in_gap"},
      {StepFailure::kScuff, "scuff"},
      {StepFailure::kAirborne, "airborne"},
      {StepFailure::kIntegratorFailure, "integrator_failure"},
      {StepFailure::kTrip, "trip"},
      {StepFailure::kFellForward, "fell_forward"},
      {StepFailure::kTrailingToeStays, "trailing_toe_stays"},
  };
};
inline constexpr int kNumStepFailures = static_cast<int>(std::size(EnumNames<StepFailure>::kNames));
/// How far the swing toe of a step's start state may be off the terrain [m].
inline constexpr double kGroundTolerance = 1e-6;
inline std::string to_string(StepFailure failure) { return enum_name(failure); }

struct SimulatorParams {
  IntegratorParams integrator;  ///< described on its own (the [integrator] section)
  double max_step_time = 3.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&SimulatorParams::max_step_time,
          Field{"max_step_time", "a step longer than this fails", "s"}.positive());
  }
  void validate() const {
    integrator.validate();
    validate_fields(*this, "simulator");
  }
};

struct StepOutcome {
  bool ok = false;  ///< the step ended in a heel strike
  StepFailure failure = StepFailure::kNone;
  WalkerState start;             ///< s: the post-collision state the step began from (mesh state)
  WalkerState launch;            ///< s+(P): the state after toe-off and re-strike, where the swing starts
  WalkerState end;               ///< the state where the step ended (pre-collision state on success)
  WalkerState next;              ///< s': post-collision state after the strike (valid if ok)
  double gate_time = -1.0;       ///< time the stance leg passed vertical [s], -1 if never
  double extension_time = -1.0;  ///< time the swing toe extended [s], -1 if never
  bool legs_crossed_after_gate = false;  ///< the swing leg was behind the stance leg at the gate
  double hip_work = 0.0;           ///< work of the hip torque over the step [J] (if measured, see below)
  double hip_positive_work = 0.0;  ///< its positive part, the work the actuator puts in [J] (the same)
  double duration = 0.0;           ///< [s]
  double distance = 0.0;           ///< x(s') - x(s) [m], 0 unless ok
  std::string message;             ///< integrator diagnostics, if any
};

/// The walker swing up to the gate (theta1 = pi/2), which does not depend on alpha_des: computed
/// once and continued with several set points by StepSimulator::finish(). With a torque window that
/// opens before vertical (ControlParams::torque_before_vertical) only the swing up to where the
/// torque turns on is shared: begin() stops there and finish() carries the powered swing to the gate.
struct PassiveSwing {
  StepOutcome outcome;  ///< filled as far as the gate; outcome.failure set if it failed already
  SwingVector gate_y{};
  bool reached_gate = false;
  bool torque_on_before_gate = false;  ///< begin() stopped where the torque turns on, before the gate
  SwingVector torque_on_y{};           ///< the state there
  double torque_on_time = 0.0;         ///< [s]
  double closing_impulse = 0.0;  ///< toe_off_timing = before_next_strike: the push before the next strike
};

class StepSimulator {
 public:
  StepSimulator(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                const SimulatorParams& params = {});

  /// One step from post-collision state s under action a; trajectory samples if requested.
  StepOutcome step(const WalkerState& s, const Action& a, Trajectory* trajectory = nullptr);
  /// Steps 1-2 only: toe-off and passive swing up to the gate (or up to where the torque turns on).
  PassiveSwing begin(const WalkerState& s, double impulse, Trajectory* trajectory = nullptr);
  /// Steps 3-4 from the gate with set point alpha_des.
  StepOutcome finish(const PassiveSwing& passive, double alpha_des, Trajectory* trajectory = nullptr);
  /// Throws std::invalid_argument (naming the value) unless s can start a step: every value
  /// finite and the swing toe on the terrain within kGroundTolerance (on either side of a step's
  /// riser, or on the riser itself).
  void check_start_state(const WalkerState& s) const;

  const ModelParams& model() const { return model_; }
  const ControlParams& control() const { return control_; }
  const Terrain& terrain() const { return terrain_; }
  const SimulatorParams& params() const { return params_; }
  /// Whether steps add up the hip torque's work (StepOutcome::hip_work; for energy ledgers).
  /// Off by default: the quadrature costs time and changes no outcome.
  void set_measure_hip_work(bool on) { measure_hip_work_ = on; }
  bool measure_hip_work() const { return measure_hip_work_; }

 private:
  SwingSystem system(double toe_x, SwingPhase phase, double alpha_des) const;
  /// Whether an extended toe that reaches the stance toe's point as the legs cross (state y)
  /// passes above the ground: it came down onto the point from above and the ground ahead falls
  /// away more steeply than it moves down (a convex edge).
  bool toe_clears_at_crossing(const SwingSystem& sys, const SwingVector& y) const;

  ModelParams model_;
  ControlParams control_;
  Terrain terrain_;
  SimulatorParams params_;
  std::unique_ptr<SwingIntegrator> integrator_;
  bool measure_hip_work_ = false;
};

}  // namespace cgopt
