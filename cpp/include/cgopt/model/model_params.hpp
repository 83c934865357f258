#pragma once
/// @file
/// Physical parameters of the compass gait walker and its low-level controller.
///
/// The model is the one of Byl & Tedrake, "Approximate Optimal Control of the Compass Gait on Rough
/// Terrain" (ICRA 2008), Section II-A, itself from Goswami, Espiau & Keramane (1996): two rigid legs
/// of length l = a + b, a point mass m on each leg at distance a from its toe (b from the hip), and a
/// point mass mh at the hip. Defaults are the paper's values.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/core/units.hpp"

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

/// How each leg's mass is distributed (the paper's Fig. 1: a point mass m on each leg).
enum class LegMass {
  /// A point mass m at distance a from the toe (the paper, as printed).
  kPoint,
  /// A uniform rod of mass m and length l: centre at l/2 (needs a = b), moment of inertia m l^2 / 12
  /// about it. Changes M (not C or G, the inertia being constant) and the impact maps.
  kUniformRod,
};
template <>
struct EnumNames<LegMass> {
  static constexpr std::pair<LegMass, const char*> kNames[] = {{LegMass::kPoint, "point"},
                                                               {LegMass::kUniformRod, "uniform_rod"}};
};
inline std::string to_string(LegMass option) { return enum_name(option); }

/// Which generalised forces the hip torque produces (the torque acts between the legs, on the
/// relative angle theta2).
enum class HipTorqueForces {
  /// +tau on the swing leg and its reaction -tau on the stance leg: Q = (0, tau) in (theta1,
  /// theta2). Correct for a torque between the legs.
  kWithReaction,
  /// A DIAGNOSTIC, never a physical model: tau on the swing leg alone, its reaction on the stance
  /// leg omitted, Q = (tau, tau) (the slip of reusing equations written for absolute angles).
  kSwingLegOnly,
};
template <>
struct EnumNames<HipTorqueForces> {
  static constexpr std::pair<HipTorqueForces, const char*> kNames[] = {
      {HipTorqueForces::kWithReaction, "with_reaction"}, {HipTorqueForces::kSwingLegOnly, "swing_leg_only"}};
};
inline std::string to_string(HipTorqueForces option) { return enum_name(option); }

/// When the toe-off impulse chosen at a post-collision state acts (docs/model.md, "Toe-off timing").
enum class ToeOffTiming {
  /// The paper's text: rewind s to its pre-collision state, push at the trailing toe, strike again;
  /// the impulse acts on the step that begins at s.
  kRewound,
  /// At the start of the swing, just after the strike that gave s: a push along the trailing
  /// (swing) leg at its toe, the stance toe pinned.
  kAfterStrike,
  /// At the end of the step, at the pre-collision state of the strike that ends it, without
  /// rewinding: the impulse shapes the next step's post-collision state.
  kBeforeNextStrike,
};
template <>
struct EnumNames<ToeOffTiming> {
  static constexpr std::pair<ToeOffTiming, const char*> kNames[] = {
      {ToeOffTiming::kRewound, "rewound"},
      {ToeOffTiming::kAfterStrike, "after_strike"},
      {ToeOffTiming::kBeforeNextStrike, "before_next_strike"}};
};
inline std::string to_string(ToeOffTiming option) { return enum_name(option); }

/// Which conditions a heel strike must meet.
enum class CollisionModel {
  /// The paper's perfectly inelastic strike, no further condition.
  kPlastic,
  /// The same strike, with the double-support condition tested: after the strike that launches a
  /// swing the trailing toe must not move into the ground (velocity along the ground's upward
  /// normal >= 0), else the step fails (StepFailure::kTrailingToeStays).
  kTrailingToeLifts,
};
template <>
struct EnumNames<CollisionModel> {
  static constexpr std::pair<CollisionModel, const char*> kNames[] = {
      {CollisionModel::kPlastic, "plastic"}, {CollisionModel::kTrailingToeLifts, "trailing_toe_lifts"}};
};
inline std::string to_string(CollisionModel option) { return enum_name(option); }

/// Masses, lengths and gravity (SI units), and the contact and actuator conventions of the model.
/// The options after toe_off are variants for docs/forensics.md and the actuation study (issues
/// 28, 30); each defaults to the paper's reading and is omitted_at_default() (parameter_fields.hpp).
struct ModelParams {
  double m = 2.0;
  double mh = 2.0;
  double a = 0.5;
  double b = 0.5;
  double g = 9.81;
  ToeExtension toe_extension = ToeExtension::kWhenClear;
  ToeOffModel toe_off = ToeOffModel::kSequential;
  LegMass legs = LegMass::kPoint;
  HipTorqueForces hip_torque_forces = HipTorqueForces::kWithReaction;
  ToeOffTiming toe_off_timing = ToeOffTiming::kRewound;
  CollisionModel collision = CollisionModel::kPlastic;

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
    visit(&ModelParams::legs,
          Field{"legs", "leg mass: point (at a from the toe) or uniform_rod (needs a = b; docs/model.md)"}
              .omitted_at_default());
    visit(&ModelParams::hip_torque_forces,
          Field{"hip_torque_forces", "with_reaction (correct); swing_leg_only: a diagnostic, never a model"}
              .omitted_at_default());
    visit(&ModelParams::toe_off_timing,
          Field{"toe_off_timing", "when the chosen toe-off acts (docs/model.md)"}.omitted_at_default());
    visit(&ModelParams::collision,
          Field{"collision", "plastic, or also test that the trailing toe lifts (docs/model.md)"}
              .omitted_at_default());
  }

  double leg_length() const { return a + b; }
  double total_mass() const { return 2.0 * m + mh; }
  /// Moment of inertia of each leg about its own mass centre [kg m^2] (0 for point masses).
  double leg_inertia() const {
    return legs == LegMass::kUniformRod ? m * leg_length() * leg_length() / 12.0 : 0.0;
  }
  /// The classical passive walker of Goswami et al. (m = 5, mh = 10, a = b = 0.5).
  static ModelParams goswami();
  /// The paper's masses with uniform-rod legs (m = mh = 2 kg, l = 1 m, a = b = 0.5 m).
  static ModelParams uniform_rods();
  /// The paper's total mass and leg length with hip-to-leg mass ratio mh / m = `ratio` and the leg
  /// mass at `a_over_l` of the leg from the toe (the paper: ratio 1, a_over_l 0.5).
  static ModelParams with_mass_distribution(double ratio, double a_over_l);
  /// Throws std::invalid_argument naming the field when a value is outside its description, or
  /// when legs = uniform_rod has a != b.
  void validate() const;
};

/// When the PD hip torque acts (the paper's Eq. 2: only once the stance leg has passed vertical).
enum class TorqueWindow {
  kAfterVertical,    ///< theta1 < pi/2 (the paper)
  kFromStrike,       ///< always, from the strike that starts the swing
  kFromStanceAngle,  ///< once theta1 < ControlParams::torque_on_angle (between 90 and 180 deg)
};
template <>
struct EnumNames<TorqueWindow> {
  static constexpr std::pair<TorqueWindow, const char*> kNames[] = {
      {TorqueWindow::kAfterVertical, "after_vertical"},
      {TorqueWindow::kFromStrike, "from_strike"},
      {TorqueWindow::kFromStanceAngle, "from_stance_angle"}};
};
inline std::string to_string(TorqueWindow option) { return enum_name(option); }

/// What the optimal policy maximises, step by step: the reward of a transition row.
enum class Objective {
  kDistance,         ///< the distance walked [m] (the paper)
  kCostOfTransport,  ///< distance - work_weight * W+ / (M g) [m]: W+ the step's positive actuator work
};
template <>
struct EnumNames<Objective> {
  static constexpr std::pair<Objective, const char*> kNames[] = {
      {Objective::kDistance, "distance"}, {Objective::kCostOfTransport, "cost_of_transport"}};
};
inline std::string to_string(Objective option) { return enum_name(option); }

/// Gains of the PD hip torque of the paper's Eq. 2: tau = kp (alpha_des - alpha) - kd alpha_dot,
/// applied only once the stance leg has passed vertical (theta1 < pi/2; torque_window), saturated
/// at |tau| <= torque_limit when that is > 0. kp = kd = 0 is the "toe-off only" walker of Section
/// III-B. The fields after kd are options (issue 28) omitted_at_default() (parameter_fields.hpp).
struct ControlParams {
  double kp = 100.0;
  double kd = 10.0;
  TorqueWindow torque_window = TorqueWindow::kAfterVertical;
  double torque_on_angle = 100.0 * kDeg;  ///< torque_window = from_stance_angle: on once theta1 < this [rad]
  double torque_limit = 0.0;              ///< |tau| <= this [N m]; 0: no limit
  /// The reward the optimal controller maximises. It lives with the control because it defines the
  /// transitions the controller is built from, so it belongs in their identity (omitted at default).
  Objective objective = Objective::kDistance;
  /// objective = cost_of_transport: metres of distance one unit of cost of transport is worth. A step
  /// walking d with positive work W+ earns d - work_weight W+/(M g); its cost of transport is W+/(M g d).
  double work_weight = 0.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&ControlParams::kp, Field{"kp", "PD proportional gain", "N m/rad"}.non_negative());
    visit(&ControlParams::kd, Field{"kd", "PD derivative gain", "N m s/rad"}.non_negative());
    visit(&ControlParams::torque_window,
          Field{"torque_window", "when the hip torque acts (theta1: the stance leg's angle; docs/model.md)"}
              .omitted_at_default());
    visit(&ControlParams::torque_on_angle,
          Field{"torque_on_angle", "torque_window = from_stance_angle: on once theta1 < this", "rad"}
              .between(M_PI / 2, M_PI)
              .in_degrees()
              .omitted_at_default());
    visit(&ControlParams::torque_limit, Field{"torque_limit", "saturation |tau| <= this (0: no limit)", "N m"}
                                            .non_negative()
                                            .omitted_at_default());
    visit(&ControlParams::objective,
          Field{"objective",
                "what the optimal policy maximises per step: distance, or cost_of_transport "
                "(distance - work_weight * positive work / weight; docs/actuation.md)"}
              .omitted_at_default());
    visit(&ControlParams::work_weight,
          Field{"work_weight",
                "objective = cost_of_transport: the distance one unit of cost of transport costs", "m"}
              .non_negative()
              .omitted_at_default());
  }

  /// No hip torque at all (the paper's impulse-only strategy).
  static ControlParams passive() { return ControlParams{0.0, 0.0}; }
  bool hip_torque_enabled() const { return kp != 0.0 || kd != 0.0; }
  /// The stance angle [rad] below which the torque acts (pi/2 after vertical; +inf from the strike).
  double torque_on_theta1() const {
    switch (torque_window) {
      case TorqueWindow::kFromStrike:
        return std::numeric_limits<double>::infinity();
      case TorqueWindow::kFromStanceAngle:
        return torque_on_angle;
      case TorqueWindow::kAfterVertical:
        break;
    }
    return M_PI / 2;
  }
  /// Whether the torque can act before the stance leg is vertical (the swing's passive prefix then
  /// depends on the set point: StepSimulator::begin() stops where the torque turns on).
  bool torque_before_vertical() const { return hip_torque_enabled() && torque_on_theta1() > M_PI / 2; }
  /// The PD law of Eq. 2 at inter-leg angle alpha and rate dalpha, saturated.
  double pd_torque(double alpha_des, double alpha, double dalpha) const {
    const double tau = kp * (alpha_des - alpha) - kd * dalpha;
    return torque_limit > 0.0 ? std::clamp(tau, -torque_limit, torque_limit) : tau;
  }
  /// Whether a step's reward charges its work (the builders then measure it).
  bool charges_work() const { return objective == Objective::kCostOfTransport; }
  /// What the objective charges for `work` J of positive actuator work by a walker of weight
  /// `weight` N, in metres of distance (0 for objective = distance).
  double work_cost(double work, double weight) const {
    return charges_work() ? work_weight * work / weight : 0.0;
  }
  void validate() const {
    validate_fields(*this, "control");
    if (!charges_work() && work_weight != 0.0)
      throw std::invalid_argument("control: work_weight applies only to objective = cost_of_transport");
  }
};

}  // namespace cgopt
