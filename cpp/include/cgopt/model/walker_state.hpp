#pragma once
/// @file
/// The walker's state in the paper's coordinates, and its mesh coordinates.
///
/// theta1: absolute angle of the stance leg (toe -> hip), counter-clockwise from +x [rad];
///         theta1 > pi/2 just after heel strike, < pi/2 once the stance leg has passed vertical.
/// theta2: angle of the swing leg relative to the stance leg [rad]; the hip -> swing-toe direction
///         is theta1 + theta2. alpha = theta2 - pi is the inter-leg angle (< 0 just after a strike).
/// x:      absolute x of the stance toe [m]; the stance toe is on the ground, y = terrain.height(x).

#include <Eigen/Core>

#include "cgopt/core/parameter_fields.hpp"

namespace cgopt {

class Terrain;
struct ModelParams;

/// The paper's four meshing variables of a post-collision state (Section II-B).
struct MeshCoords {
  double x1 = 0.0;
  double x2 = -0.45;
  double dtheta1 = -1.4;
  double dtheta2 = 0.4;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&MeshCoords::x1, Field{"x1", "X1m: stance-toe x on the periodic terrain", "m"});
    visit(&MeshCoords::x2,
          Field{"x2", "X2m: swing-toe x relative to the stance toe (< 0: behind)", "m"}.at_most(0));
    visit(&MeshCoords::dtheta1, Field{"dtheta1", "X3m: stance-leg angular velocity", "rad/s"});
    visit(&MeshCoords::dtheta2, Field{"dtheta2", "X4m: swing-leg relative angular velocity", "rad/s"});
  }
};

struct WalkerState {
  double x = 0.0;        ///< stance-toe absolute x [m]
  double theta1 = 0.0;   ///< [rad]
  double theta2 = 0.0;   ///< [rad]
  double dtheta1 = 0.0;  ///< [rad/s]
  double dtheta2 = 0.0;  ///< [rad/s]

  double alpha() const;  ///< inter-leg angle theta2 - pi [rad]
  Eigen::Vector2d q() const { return {theta1, theta2}; }
  Eigen::Vector2d dq() const { return {dtheta1, dtheta2}; }
  /// (theta1, theta2, dtheta1, dtheta2), the integrator's state vector.
  Eigen::Vector4d y() const { return {theta1, theta2, dtheta1, dtheta2}; }
  static WalkerState from_y(double x, const Eigen::Vector4d& y) { return {x, y[0], y[1], y[2], y[3]}; }

  /// The post-collision state with both toes on the ground given by mesh coordinates. Throws
  /// std::invalid_argument if the toes are farther apart than two leg lengths, the swing toe is
  /// not behind the stance toe, or a value is not finite.
  static WalkerState from_mesh(const ModelParams& model, const Terrain& terrain, const MeshCoords& m);
  /// Mesh coordinates of this state (x1 wrapped into the terrain's period). Throws
  /// std::invalid_argument for a state with a NaN or infinite value (require_finite).
  MeshCoords to_mesh(const ModelParams& model, const Terrain& terrain) const;
  /// Swing-toe x minus stance-toe x [m]. (A geometric kernel of the step: no check, NaN gives NaN.)
  double swing_toe_dx(const ModelParams& model) const;
  /// Throws std::invalid_argument("<name> must be finite, got x = ..., ...") unless every value
  /// is finite: the check of the entry points that take a state.
  void require_finite(const char* name = "state") const;
};

}  // namespace cgopt
