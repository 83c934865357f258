#pragma once
/// @file
/// The toe-off impulse and the heel strike it precedes, as one impulsive event on the free walker
/// (paper, Section II-D-2), under the three ToeOffModel variants.
///
/// Floating base: generalized coordinates (x, y, theta1, theta2) with (x, y) the trailing toe and
/// mass matrix M (4x4). Before the event the trailing toe is at rest: v- = (0, 0, dtheta1,
/// dtheta2). The push P acts at the trailing toe along its leg, e1 = (cos theta1, sin theta1); the
/// ground impulse L at the leading toe makes the leading toe stop (perfectly inelastic):
///
///   M (v+ - v-) = J_t' P e1 + J_l' L,    J_l v+ = 0,
///
/// with J_t, J_l the Jacobians of the trailing and leading toe. This linear system has one
/// solution, whether the push comes first (sequential: v' = v- + M^-1 J_t' P e1, then the strike
/// from v') or both act together (simultaneous), so every variant gives the same post-collision
/// state, the one heel_strike(p, pre, P) gives from the two conserved angular momenta. The
/// variants differ only in the test that calls the step airborne:
///   sequential:   J_l v' . n_lead >= 0 (after the push the leading toe no longer moves into the
///                 ground: it would not strike);
///   simultaneous: L . n_lead <= 0 (the ground would have to pull on the leading toe), or
///                 J_t v+ . n_trail <= 0 (the trailing toe does not leave the ground);
///   unchecked:    never (a diagnostic, not a physical model).
/// Energies: the push's work is 1/2 P e1 . J_t v' (the toe starts at rest); the strike's loss is
/// 1/2 (v' - v+)' M (v' - v+) (Carnot's theorem for a plastic impact). Both are computed from the
/// impulses, independently of the energies before and after, so a ledger built on them checks.

#include <Eigen/Core>

#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker_state.hpp"

namespace cgopt {

/// Why a toe-off sends the walker airborne (kNone: it does not, or the model does not test).
enum class AirborneReason {
  kNone = 0,
  kLeadingToeLeaves,  ///< sequential: after the push the leading toe moves away from the ground
  kGroundPulls,       ///< simultaneous: the ground impulse at the leading toe is not compressive
  kTrailingToeStays,  ///< simultaneous: the trailing toe does not leave the ground
};
/// "none", "leading_toe_leaves", "ground_pulls" or "trailing_toe_stays".
std::string to_string(AirborneReason reason);

/// The toe-off and heel strike from a pre-collision state, with every impulse and energy.
struct ToeOffStrike {
  WalkerState post;  ///< s+(P): the post-collision state, as heel_strike(p, pre, P)
  AirborneReason airborne = AirborneReason::kNone;  ///< the model's test (kNone: it passes)
  Eigen::Vector2d lead_velocity_after_push = Eigen::Vector2d::Zero();  ///< J_l v' [m/s]
  Eigen::Vector2d ground_impulse = Eigen::Vector2d::Zero();            ///< L at the leading toe [N s]
  Eigen::Vector2d trail_velocity_after = Eigen::Vector2d::Zero();      ///< J_t v+ [m/s]
  Eigen::Vector4d velocity_after = Eigen::Vector4d::Zero();            ///< v+ (floating base) [m/s, rad/s]
  double toe_off_work = 0.0;                                           ///< energy the push adds [J], >= 0
  double collision_loss = 0.0;  ///< kinetic energy the strike removes [J], >= 0
};

/// The toe-off P >= 0 [kg m/s] and heel strike from pre-collision state `pre` (both toes on the
/// ground, the leading one striking), tested under p.toe_off. lead_normal and trail_normal are
/// the terrain's upward normals at the leading and trailing toe (any length).
ToeOffStrike toe_off_strike(const ModelParams& p, const WalkerState& pre, double impulse,
                            const Eigen::Vector2d& lead_normal, const Eigen::Vector2d& trail_normal);

/// ToeOffTiming::kAfterStrike: the push P >= 0 [kg m/s] at the trailing (swing) toe along its leg
/// (toe -> hip) just after the strike that gave the post-collision state `post`, the stance toe held
/// by the ground as a bilateral pin. In the result, `post` is the state after the push (x and angles
/// of `post`), `ground_impulse` the impulse at the stance toe, `trail_velocity_after` the pushing
/// toe's velocity after it, `toe_off_work` = 1/2 P u . (v_toe before + after) (= the kinetic energy
/// gained), and collision_loss = 0. The ground impulse is not tested: a push along the trailing leg
/// stretches the stance leg whenever the legs are less than 90 deg apart, so it always pulls (a
/// unilateral contact would always be launched; tested). Unless p.toe_off is kUnchecked, airborne
/// (kTrailingToeStays) when the pushing toe still moves into the ground. stance_normal (kept for
/// symmetry with toe_off_strike, unused), trail_normal: the terrain's upward normals at the stance
/// and the swing toe.
ToeOffStrike toe_off_after_strike(const ModelParams& p, const WalkerState& post, double impulse,
                                  const Eigen::Vector2d& stance_normal, const Eigen::Vector2d& trail_normal);

/// Velocity [m/s] of the leading (swing) toe just after a toe-off impulse P applied to the
/// pre-collision state `pre`, the walker being free of the ground (floating base, 4 DOF).
Eigen::Vector2d leading_toe_velocity_after_toe_off(const ModelParams& p, const WalkerState& pre,
                                                   double impulse);

}  // namespace cgopt
