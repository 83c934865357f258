#pragma once
/// @file
/// The swing phase as an ODE with event functions, shared by every integrator.
///
/// A swing has three phases.
///   Passive: the stance leg has not yet passed vertical (theta1 > pi/2), no hip torque (unless
///     `torque_before_gate`: a torque window that opens before vertical, ControlParams::
///     torque_window), and the swing toe is retracted (it cannot touch the ground). Its event 0
///     fires at theta1 = `gate_angle`: pi/2 (the gate), or where such a window opens.
///   Retracted: theta1 < pi/2, the PD hip torque of the paper's Eq. 2 acts, and the swing toe is
///     still retracted (ToeExtension::kWhenClear only: until it is ahead of the stance toe and clear
///     of the terrain).
///   Controlled: theta1 < pi/2, the PD torque acts and the swing toe is extended.
/// Each phase has five event functions; an event fires when its function crosses zero in the
/// given direction (-1: decreasing, +1: increasing). An inactive event is a constant.
///
///   passive:    0 theta1 - gate_angle (-1): the gate opens (or the torque turns on)
///               1 dtheta1 (+1): falls backward
///               2 hip clearance (-1): hip hits the ground 3 (inactive)
///               4 pi - theta1 (-1): the stance leg passes horizontal backward
///   retracted:  0 (inactive)                             1 theta1 - pi/2 (+1): falls backward
///               2 hip clearance (-1)
///               3 extension margin min(swing-toe dx, swing-toe clearance) (+1): the toe extends
///               4 theta1 (-1): the stance leg passes horizontal forward (a fall)
///   controlled: 0 swing-toe clearance (-1): heel strike or scuff
///               1 theta1 - pi/2 (+1): falls backward     2 hip clearance (-1)
///               3 alpha = theta2 - pi (+1): the legs cross with the toe extended (inactive once
///                 `watch_crossing` is false). With equal legs the swing toe is then exactly at the
///                 stance toe: a scuff unless the ground bends down there more steeply than the
///                 toe's path (a convex edge; StepSimulator decides).
///               4 theta1 (-1): the stance leg passes horizontal forward (a fall)
/// The graze function, checked by the integrators inside each step, is the phase's contact
/// event: the clearance (event 0) when extended, the extension margin (event 3) when retracted.

#include <array>

#include "cgopt/model/model_params.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

enum class SwingPhase { kPassive, kRetracted, kControlled };

/// Integrator state vector (theta1, theta2, dtheta1, dtheta2).
using SwingVector = std::array<double, 4>;

struct SwingSystem {
  static constexpr int kNumEvents = 5;
  static constexpr int kStrikeEvent = 0;      ///< controlled: the swing toe reaches the ground
  static constexpr int kBackwardEvent = 1;    ///< falls backward
  static constexpr int kHipEvent = 2;         ///< the hip reaches the ground
  static constexpr int kCrossingEvent = 3;    ///< controlled: the legs cross
  static constexpr int kExtensionEvent = 3;   ///< retracted: the toe extends
  static constexpr int kHorizontalEvent = 4;  ///< the stance leg passes horizontal

  const ModelParams* model = nullptr;
  const ControlParams* control = nullptr;
  const Terrain* terrain = nullptr;
  double toe_x = 0.0;  ///< stance toe, absolute [m]
  double toe_y = 0.0;
  double alpha_des = 0.0;  ///< PD set point [rad]
  SwingPhase phase = SwingPhase::kPassive;
  bool watch_crossing = true;       ///< controlled phase: whether event 3 (legs cross) is active
  bool measure_hip_work = false;    ///< integrators add up the hip torque's work (PhaseResult)
  bool torque_before_gate = false;  ///< passive phase: the PD torque acts (a window open before vertical)
  double gate_angle = M_PI / 2;     ///< passive phase: event 0 fires at theta1 = this [rad]

  /// Hip torque [N m] at state y: ControlParams::pd_torque (saturated), zero in the passive phase
  /// unless torque_before_gate.
  double torque(const SwingVector& y) const;
  /// Whether the torque acts in this phase.
  bool torque_acts() const { return phase != SwingPhase::kPassive || torque_before_gate; }
  /// Power of the hip torque [W] at y: Q(tau) . dq (hip_torque_forces(): tau dtheta2, or with the
  /// diagnostic swing_leg_only forces tau (dtheta1 + dtheta2)).
  double hip_power(const SwingVector& y) const;
  /// dy/dt.
  void rhs(const SwingVector& y, SwingVector& dy) const;
  /// The phase's event functions at y.
  void events(const SwingVector& y, std::array<double, kNumEvents>& g) const;
  /// Event function e alone at y: events(y, g)[e], bit for bit, at the cost of that one (the root
  /// refinement's inner loop).
  double event(int e, const SwingVector& y) const;
  /// Root directions of the events (the same in both phases).
  static constexpr std::array<int, kNumEvents> kDirections{-1, +1, -1, +1, -1};
  /// Swing-toe height above the terrain [m] (vertical distance).
  double swing_toe_clearance(const SwingVector& y) const;
  /// Swing-toe x minus stance-toe x [m].
  double swing_toe_dx(const SwingVector& y) const;
  /// Retracted phase: min(swing-toe dx, clearance) [m]; the toe extends as it turns positive.
  double extension_margin(const SwingVector& y) const;
  /// The event checked inside each integrator step (-1 in the passive phase: none).
  int graze_event() const;
  /// That event's function at y.
  double graze_function(const SwingVector& y) const;
  /// A bound on how fast graze_function can change [1/s x its unit] over an integrator step of
  /// length dt whose end states are ya and yb, or +infinity where it gives none (a step riser
  /// within the swing toe's reach, or a non-finite state). The integrators skip the interior graze
  /// samples this bound already keeps on the event's armed side (event_location.hpp).
  double graze_rate_bound(const SwingVector& ya, const SwingVector& yb, double dt) const;
  /// Whether event `e` of this phase fires between values g0 -> g1.
  bool fires(int e, double g0, double g1) const;
};

}  // namespace cgopt
