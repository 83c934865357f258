#pragma once
/// @file
/// Physical parameters of the compass gait walker, its low-level controller and the high-level action.
///
/// The model is the one of Byl & Tedrake, "Approximate Optimal Control of the Compass Gait on Rough
/// Terrain" (ICRA 2008), Section II-A, itself from Goswami, Espiau & Keramane (1996): two rigid legs
/// of length l = a + b, a point mass m on each leg at distance a from its toe (b from the hip), and a
/// point mass mh at the hip. Defaults are the paper's values.

#include <cmath>
#include <string>

namespace cgopt {

/// When the retracted swing toe extends (paper, Section II-A: "retracted once a ground collision
/// occurs and remains so until the stance leg reaches a vertical position, at which time it extends
/// instantaneously"). The sentence has two readings; both are options (docs/model.md).
enum class ToeExtension {
  /// The toe extends at the instant the stance leg is vertical (theta1 = pi/2), wherever it is: a
  /// toe then below the ground, or a swing leg that later sweeps its toe into the ground as it
  /// passes the stance leg, is a scuff.
  kAtVertical,
  /// A telescoping toe: after the stance leg is vertical it extends at the first instant at which
  /// the swing toe is ahead of the stance toe and the full-length toe is above the terrain; until
  /// then it cannot touch the ground.
  kWhenClear,
};
/// "at_vertical" or "when_clear".
std::string to_string(ToeExtension option);
/// Throws std::invalid_argument naming the allowed values.
ToeExtension toe_extension_from_string(const std::string& name);

/// How the toe-off impulse and the heel strike that follows it are modelled (toe_off.hpp). All
/// three give the same post-collision state; they differ in which steps they call airborne.
enum class ToeOffModel {
  /// The push acts on the free walker first, then the leading toe strikes; airborne when the
  /// leading toe's velocity after the push no longer points into the ground (the paper's test).
  kSequential,
  /// Push and heel strike in one instant, the leading toe in contact: airborne when the ground
  /// impulse at the leading toe would have to pull, or the trailing toe does not leave the ground.
  kSimultaneous,
  /// The same momentum balance with no airborne test at all: a diagnostic, not a physical model.
  kUnchecked,
};
/// "sequential", "simultaneous" or "unchecked".
std::string to_string(ToeOffModel model);
/// Throws std::invalid_argument naming the allowed values.
ToeOffModel toe_off_model_from_string(const std::string& name);

/// Masses, lengths and gravity (SI units), and the two contact conventions of the model.
struct ModelParams {
  double m = 2.0;    ///< mass of each leg [kg], a point at distance a from the toe
  double mh = 2.0;   ///< hip mass [kg]
  double a = 0.5;    ///< toe-to-leg-mass distance [m]
  double b = 0.5;    ///< leg-mass-to-hip distance [m]
  double g = 9.81;   ///< gravitational acceleration [m/s^2]
  ToeExtension toe_extension = ToeExtension::kWhenClear;  ///< when the swing toe extends
  ToeOffModel toe_off = ToeOffModel::kSequential;          ///< the toe-off's impulse model

  double leg_length() const { return a + b; }
  double total_mass() const { return 2.0 * m + mh; }
  /// The classical passive walker of Goswami et al. (m = 5, mh = 10, a = b = 0.5).
  static ModelParams goswami();
  /// Throws std::invalid_argument naming the field when a value is non-finite or non-positive.
  void validate() const;
};

/// Gains of the PD hip torque of the paper's Eq. 2: tau = kp (alpha_des - alpha) - kd alpha_dot,
/// applied only once the stance leg has passed vertical (theta1 < pi/2). kp = kd = 0 is the
/// "toe-off only" walker of Section III-B.
struct ControlParams {
  double kp = 100.0;  ///< proportional gain [N m / rad]
  double kd = 10.0;   ///< derivative gain [N m s / rad]

  /// No hip torque at all (the paper's impulse-only strategy).
  static ControlParams passive() { return ControlParams{0.0, 0.0}; }
  bool hip_torque_enabled() const { return kp != 0.0 || kd != 0.0; }
  void validate() const;
};

/// The high-level action chosen once per step, at a post-collision state.
struct Action {
  double alpha_des = 28.0 * M_PI / 180.0;  ///< desired inter-leg angle for the PD law [rad] (the paper's nominal 28 deg)
  double impulse = 2.0;       ///< axial toe-off impulse before the next heel strike [kg m/s], >= 0
  void validate() const;
};

}  // namespace cgopt
