#pragma once
/// @file
/// The rimless wheel (McGeer 1990; Coleman, Chatterjee & Ruina 1997; Byl & Tedrake, "Metastable
/// walking machines", IJRR 2009, Section 3): n massless spokes of length l about a hub carrying a
/// point mass, rolling down a slope; the walker whose step-to-step map is closed form
/// (docs/rimless_wheel.md derives it and states the conventions).
///
/// Conventions: the slope angle gamma > 0 downhill (the terrain sample of a slope-model
/// StochasticTerrainParams is -gamma: negative downhill); the half-angle between spokes is
/// alpha = pi / n; the stance spoke's angle theta from the vertical is positive with the hub ahead
/// of (downhill from) the contact point. A step begins just after a collision with theta0 =
/// gamma - alpha and ends at the next collision at theta1 = gamma + alpha. The state is the stance
/// spoke's angular velocity omega >= 0 just after the collision (1-D mesh).
///
/// One step from omega with action a (energy e_a per unit mass injected just after the collision
/// that starts the step, an idealised push-off: docs/rimless_wheel.md; e_a = 0 is the passive wheel):
///   omega_+^2 = omega^2 + 2 e_a / l^2                          (the push)
///   fails (code 1, "fell_backward") if the hub cannot reach the top of its path: with
///   theta_top = clamp(0, theta0, theta1), omega_+^2 <= (2 g / l)(cos theta_top - cos theta0)
///   whenever theta_top > theta0 (on the slopes of interest, gamma < alpha: (2g/l)(1 - cos(gamma - alpha)));
///   omega_-^2 = omega_+^2 + (2 g / l)(cos theta0 - cos theta1) = omega_+^2 + (4 g / l) sin alpha sin gamma
///                                                              (energy conserved between strikes)
///   omega'    = cos(2 alpha) omega_-                            (angular momentum about the new contact)
/// The reward is the contact point's advance along +x, 2 l sin(alpha) cos(gamma). The step's time,
/// from theta0 to theta1 on the inverted pendulum theta'' = (g / l) sin(theta), is closed form in
/// incomplete elliptic integrals of the first kind (docs/rimless_wheel.md derives it).

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

struct RimlessWheelParams {
  int spokes = 8;           ///< n >= 3
  double leg_length = 1.0;  ///< l [m]
  double gravity = 9.81;    ///< g [m/s^2]
  double push_min = 0.0;    ///< smallest energy injected per step, per unit mass [J/kg]
  double push_max = 0.0;    ///< largest [J/kg]
  int push_count = 1;       ///< actions: push energies evenly spaced over [push_min, push_max] (1: push_min)

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = RimlessWheelParams;
    visit(&P::spokes, Field{"spokes", "number of spokes n (half-angle pi / n)"}.between(3, 1000));
    visit(&P::leg_length, Field{"leg_length", "spoke length l", "m"}.positive());
    visit(&P::gravity, Field{"gravity", "gravitational acceleration g", "m/s^2"}.positive());
    visit(
        &P::push_min,
        Field{"push_min", "smallest energy injected per step just after a collision", "J/kg"}.non_negative());
    visit(&P::push_max, Field{"push_max", "largest energy injected per step", "J/kg"}.non_negative());
    visit(&P::push_count,
          Field{"push_count", "actions: push energies evenly spaced over [push_min, push_max] (1: push_min)"}
              .between(1, 1000));
  }
  /// Throws std::invalid_argument naming a field out of range, or push_count > 1 without
  /// push_max > push_min.
  void validate() const;
  /// pi / spokes [rad].
  double half_angle() const;
};

/// The quantities of one step, for tests and the docs (RimlessWheel::step returns the map's result).
struct RimlessStepDetail {
  double theta_start = 0.0;          ///< theta0 = gamma - alpha [rad]
  double theta_end = 0.0;            ///< theta1 = gamma + alpha [rad]
  double omega_pushed = 0.0;         ///< omega_+ after the push [rad/s]
  double vault_omega_squared = 0.0;  ///< the omega_+^2 the hub needs to pass the top (0 if none)
  bool vaults = false;
  double omega_before_strike = 0.0;  ///< omega_- [rad/s] (when it vaults)
  double omega_next = 0.0;           ///< omega' [rad/s] (when it vaults)
  double duration = 0.0;             ///< time from theta0 to theta1 [s] (when it vaults)
};

class RimlessWheel final : public Walker {
 public:
  /// Validates `params` (std::invalid_argument).
  explicit RimlessWheel(const RimlessWheelParams& params);

  const RimlessWheelParams& params() const { return p_; }
  /// The push energy of action a [J/kg].
  double push_energy(int action) const;

  /// The step from omega with push energy e on slope gamma (> 0 downhill) [rad].
  RimlessStepDetail step_detail(double omega, double push_energy, double gamma) const;
  /// The omega^2 needed to vault the stance spoke on slope gamma (0 if none).
  double vault_omega_squared(double gamma) const;
  /// The fixed point of the map on a constant slope gamma with push energy e:
  /// omega*^2 = cos^2(2 alpha) (2 e / l^2 + (4 g / l) sin alpha sin gamma) / (1 - cos^2(2 alpha)),
  /// or NaN where that is negative or the fixed point does not vault.
  double fixed_point(double gamma, double push_energy = 0.0) const;

  std::string name() const override { return "rimless_wheel"; }
  int state_dims() const override { return 1; }
  std::vector<std::string> state_names() const override { return {"omega"}; }
  int num_actions() const override { return p_.push_count; }
  /// x[0] = omega; terrain_value = -gamma (negative downhill).
  WalkerStep step(const WalkerPoint& x, int action, double terrain_value) const override;
  std::string failure_name(std::uint8_t code) const override;
  std::string identity() const override;

 private:
  RimlessWheelParams p_;
  double alpha_, cos2a_, g_over_l_;
  std::vector<double> pushes_;  ///< the push energy of each action [J/kg]
};

}  // namespace cgopt
