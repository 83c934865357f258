#pragma once
/// @file
/// The high-level action of the paper, chosen once per step at a post-collision state.

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/core/units.hpp"

namespace cgopt {

struct Action {
  double alpha_des = 28.0 * kDeg;  ///< the paper's nominal 28 deg
  double impulse = 2.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    visit(&Action::alpha_des, Field{"alpha_des", "PD set point of the inter-leg angle", "rad"}
                                  .strictly_between(-M_PI, M_PI)
                                  .in_degrees());
    visit(&Action::impulse,
          Field{"impulse", "axial toe-off impulse before the next heel strike", "kg m/s"}.non_negative());
  }
  void validate() const { validate_fields(*this, "action"); }
};

}  // namespace cgopt
