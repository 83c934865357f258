#pragma once
/// @file
/// The energy ledger of a step: where the walker's mechanical energy goes between the heel strike
/// that opens a step and the one that closes it (all terms in J; potential energy with absolute
/// heights, so it includes the terrain's rise).
///
/// A step starts from a mesh state s, the post-collision state of a strike without toe-off. The
/// walker's physical history is: the pre-collision state s- = rewind(s) (energy `pre_strike`), the
/// toe-off push (`toe_off_work`), the strike (`collision_loss`), the swing from s+(P) (energy
/// `launch_kinetic + launch_potential`) with the hip torque doing `hip_work`, to the state where
/// the step ends (`end`: the pre-collision state of the next strike on success). The ledger closes:
///
///   end = pre_strike + toe_off_work - collision_loss + hip_work   (to the integrator's tolerance)
///
/// and the next step's pre_strike equals this step's end (to rounding). Under the other toe-off
/// timings (ModelParams::toe_off_timing) the same equation holds with: after_strike, the plain
/// strike's loss and then the push's work (launch = s after the push); before_next_strike, the step
/// opens at s itself (pre_strike = E(s) = launch, no opening strike) and closes with the push and the
/// strike at its end (toe_off_work, collision_loss of that strike; end = E(s') on success). The push's work
/// and the collision loss come from the impulses (toe_off.hpp), the hip work from a quadrature of tau *
/// dtheta2 along the swing (StepSimulator::set_measure_hip_work): none of them is a difference of the
/// energies they connect, so `residual()` is a real check.

#include <limits>

#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

struct StepEnergy {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double pre_strike = kNaN;         ///< E(s-), just before the step's opening strike [J]
  double toe_off_work = kNaN;       ///< energy the toe-off push adds [J] (0 with no push)
  double collision_loss = kNaN;     ///< kinetic energy the opening strike removes [J]
  double launch_kinetic = kNaN;     ///< kinetic energy after the opening strike [J]
  double launch_potential = kNaN;   ///< potential energy after the opening strike [J]
  double hip_work = kNaN;           ///< work of the hip torque over the swing [J]
  double hip_positive_work = kNaN;  ///< its positive part, the work the actuator puts in [J] (>= hip_work)
  double end = kNaN;                ///< E where the step ended [J]
  double rise = kNaN;               ///< height of the next stance toe minus this one's [m] (NaN if failed)
  /// end - (pre_strike + toe_off_work - collision_loss + hip_work) [J]: zero to the tolerance.
  double residual() const { return end - (pre_strike + toe_off_work - collision_loss + hip_work); }
};

/// The ledger of a simulated step: `outcome` of a step with toe-off `impulse` taken by a simulator
/// with hip-work measurement on, on `terrain`. A step that went airborne never struck: its push
/// and collision terms are 0 and it ends where it started (s-).
StepEnergy step_energy(const ModelParams& model, const Terrain& terrain, const StepOutcome& outcome,
                       double impulse);

}  // namespace cgopt
