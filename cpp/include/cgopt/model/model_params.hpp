#pragma once
/// @file
/// Physical parameters of the compass gait walker and its low-level controller.
///
/// The model is the one of Byl & Tedrake, "Approximate Optimal Control of the Compass Gait on Rough
/// Terrain" (ICRA 2008), Section II-A, itself from Goswami, Espiau & Keramane (1996): two rigid legs
/// of length l = a + b, a point mass m on each leg at distance a from its toe (b from the hip), and a
/// point mass mh at the hip. Defaults are the paper's values.

#include <string>

#include "cgopt/core/parameter_fields.hpp"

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
template <>
struct EnumNames<ToeExtension> {
  static constexpr std::pair<ToeExtension, const char*> kNames[] = {
      {ToeExtension::kAtVertical, "at_vertical"}, {ToeExtension::kWhenClear, "when_clear"}};
};
inline std::string to_string(ToeExtension option) { return enum_name(option); }
/// Throws std::invalid_argument naming the allowed values.
inline ToeExtension toe_extension_from_string(const std::string& name) {
  return enum_from_name<ToeExtension>(name);
}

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
template <>
struct EnumNames<ToeOffModel> {
  static constexpr std::pair<ToeOffModel, const char*> kNames[] = {
      {ToeOffModel::kSequential, "sequential"},
      {ToeOffModel::kSimultaneous, "simultaneous"},
      {ToeOffModel::kUnchecked, "unchecked"}};
};
inline std::string to_string(ToeOffModel model) { return enum_name(model); }
/// Throws std::invalid_argument naming the allowed values.
inline ToeOffModel toe_off_model_from_string(const std::string& name) {
  return enum_from_name<ToeOffModel>(name);
}

/// Masses, lengths and gravity (SI units), and the two contact conventions of the model.
struct ModelParams {
  double m = 2.0;
  double mh = 2.0;
  double a = 0.5;
  double b = 0.5;
  double g = 9.81;
  ToeExtension toe_extension = ToeExtension::kWhenClear;
  ToeOffModel toe_off = ToeOffModel::kSequential;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&ModelParams::m,
          Field{"m", "mass of each leg, a point at distance a from its toe", "kg"}.positive());
    visit(&ModelParams::mh, Field{"mh", "hip mass", "kg"}.positive());
    visit(&ModelParams::a, Field{"a", "toe to leg mass", "m"}.positive());
    visit(&ModelParams::b, Field{"b", "leg mass to hip", "m"}.positive());
    visit(&ModelParams::g, Field{"g", "gravitational acceleration", "m/s^2"}.positive());
    visit(&ModelParams::toe_extension, Field{"toe_extension", "when the swing toe extends (docs/model.md)"});
    visit(&ModelParams::toe_off, Field{"toe_off", "the toe-off's impulse model (docs/model.md)"});
  }

  double leg_length() const { return a + b; }
  double total_mass() const { return 2.0 * m + mh; }
  /// The classical passive walker of Goswami et al. (m = 5, mh = 10, a = b = 0.5).
  static ModelParams goswami();
  /// Throws std::invalid_argument naming the field when a value is outside its description.
  void validate() const { validate_fields(*this, "model"); }
};

/// Gains of the PD hip torque of the paper's Eq. 2: tau = kp (alpha_des - alpha) - kd alpha_dot,
/// applied only once the stance leg has passed vertical (theta1 < pi/2). kp = kd = 0 is the
/// "toe-off only" walker of Section III-B.
struct ControlParams {
  double kp = 100.0;
  double kd = 10.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&ControlParams::kp, Field{"kp", "PD proportional gain", "N m/rad"}.non_negative());
    visit(&ControlParams::kd, Field{"kd", "PD derivative gain", "N m s/rad"}.non_negative());
  }

  /// No hip torque at all (the paper's impulse-only strategy).
  static ControlParams passive() { return ControlParams{0.0, 0.0}; }
  bool hip_torque_enabled() const { return kp != 0.0 || kd != 0.0; }
  void validate() const { validate_fields(*this, "control"); }
};

}  // namespace cgopt
