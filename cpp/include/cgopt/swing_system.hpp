#pragma once
/// @file
/// The swing phase as an ODE with event functions, shared by every integrator.
///
/// A swing has two phases. Passive: the stance leg has not yet passed vertical (theta1 > pi/2),
/// no hip torque, and the swing toe is retracted (it cannot touch the ground). Controlled: once
/// theta1 < pi/2 the PD hip torque of the paper's Eq. 2 acts and the swing toe is extended.
/// Each phase has four event functions; an event fires when its function crosses zero in the
/// given direction (-1: decreasing, +1: increasing).
///
///   passive:    0 theta1 - pi/2 (-1): the gate opens      1 dtheta1 (+1): falls backward
///               2 hip clearance (-1): hip hits the ground 3 (constant 1: never fires)
///   controlled: 0 swing-toe clearance (-1): heel strike or scuff
///               1 theta1 - pi/2 (+1): falls backward     2 hip clearance (-1)
///               3 alpha = theta2 - pi (+1): the legs cross after the gate. With equal legs the
///                 swing toe is then exactly at the stance toe, moving into the ground: a scuff,
///                 caught exactly here rather than by sampling the clearance.
/// The swing-toe clearance is also the graze function: integrators check it inside each step.

#include <array>

#include "cgopt/model_params.hpp"
#include "cgopt/terrain.hpp"

namespace cgopt {

enum class SwingPhase { kPassive, kControlled };

/// Integrator state vector (theta1, theta2, dtheta1, dtheta2).
using SwingVector = std::array<double, 4>;

struct SwingSystem {
  static constexpr int kNumEvents = 4;
  static constexpr int kGrazeEvent = 0;  ///< in the controlled phase

  const ModelParams* model = nullptr;
  const ControlParams* control = nullptr;
  const Terrain* terrain = nullptr;
  double toe_x = 0.0;      ///< stance toe, absolute [m]
  double toe_y = 0.0;
  double alpha_des = 0.0;  ///< PD set point [rad]
  SwingPhase phase = SwingPhase::kPassive;

  /// Hip torque [N m] at state y (zero in the passive phase).
  double torque(const SwingVector& y) const;
  /// dy/dt.
  void rhs(const SwingVector& y, SwingVector& dy) const;
  /// The phase's event functions at y.
  void events(const SwingVector& y, std::array<double, kNumEvents>& g) const;
  /// Root directions of the events (the same in both phases).
  static constexpr std::array<int, kNumEvents> kDirections{-1, +1, -1, +1};
  /// Swing-toe height above the terrain [m] (vertical distance).
  double swing_toe_clearance(const SwingVector& y) const;
  /// Swing-toe x minus stance-toe x [m].
  double swing_toe_dx(const SwingVector& y) const;
  /// Whether event `e` of this phase fires between values g0 -> g1.
  bool fires(int e, double g0, double g1) const;
};

}  // namespace cgopt
