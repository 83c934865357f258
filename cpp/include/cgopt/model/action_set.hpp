#pragma once
/// @file
/// The high-level actions of the MDP: a grid of PD set points alpha_des times a set of toe-off
/// impulse magnitudes. Action index = i_alpha + n_alpha * i_impulse.
///
/// Default: alpha_des from 15 to 45 deg in 1.5 deg steps (21 values, around the paper's nominal
/// 28 deg; at 2 kg m/s the flat-ground period-one gaits of this model lie at 26-34 deg with the
/// telescoping toe and at 30-34 deg with the toe extended at vertical, and rough terrain needs both
/// shorter and longer steps), with the paper's constant impulse of 2 kg m/s. The paper's
/// first setting, 21 impulses from 0 to 2, is ActionSet::with_impulse_grid(21, 0, 2).

#include <string>
#include <vector>

#include "cgopt/model/action.hpp"
#include "cgopt/model/model_params.hpp"

namespace cgopt {

struct ActionSet {
  std::vector<double> alpha_des;  ///< [rad], strictly increasing
  std::vector<double> impulse;    ///< [kg m/s], >= 0, strictly increasing

  static ActionSet paper_default();
  /// n evenly spaced values from lo to hi (inclusive), n >= 1.
  static std::vector<double> linspace(double lo, double hi, int n);

  int num_alpha() const { return static_cast<int>(alpha_des.size()); }
  int num_impulse() const { return static_cast<int>(impulse.size()); }
  int size() const { return num_alpha() * num_impulse(); }
  Action action(int index) const;
  void validate() const;
  std::string describe() const;
};

}  // namespace cgopt
