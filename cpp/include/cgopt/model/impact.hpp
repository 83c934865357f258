#pragma once
/// @file
/// The heel strike and the axial toe-off impulse (paper, Sections II-A and II-D-2).
///
/// A heel strike is perfectly inelastic: the swing toe becomes the new stance toe, and two angular
/// momenta are conserved through it: the whole walker's about the striking toe, and the trailing
/// leg's about the hip. The legs swap: theta1+ = theta1 + theta2 - pi, theta2+ = 2 pi - theta2
/// (so alpha+ = -alpha-). This configuration swap is an involution, and rewind() inverts the
/// velocity map, so rewind(heel_strike(s)) == s.
///
/// The toe-off is an impulse of magnitude P applied at the trailing toe along its leg (toe -> hip)
/// just before the strike, with the walker free of the ground. It passes through the hip, so it
/// leaves the trailing leg's momentum about the hip unchanged and adds (r_trail - r_lead) x P e(theta1)
/// to the whole walker's about the leading toe. toe_off.hpp solves the same event on the free walker,
/// with its impulses, energies and the airborne tests.

#include <Eigen/Core>

#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker_state.hpp"

namespace cgopt {

/// The heel strike without toe-off: pre-collision state -> post-collision state (new stance toe at
/// the old swing toe's x).
WalkerState heel_strike(const ModelParams& p, const WalkerState& pre);
/// The heel strike preceded by a toe-off impulse P >= 0 [kg m/s] at the trailing toe.
WalkerState heel_strike(const ModelParams& p, const WalkerState& pre, double impulse);
/// The pre-collision state whose strike without toe-off gives `post`.
WalkerState rewind(const ModelParams& p, const WalkerState& post);

}  // namespace cgopt
