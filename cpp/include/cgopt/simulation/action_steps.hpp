#pragma once
/// @file
/// Stepping from one state with many actions, sharing the part of the step that does not depend
/// on alpha_des: for each impulse, StepSimulator::begin() once (toe-off and the passive swing up
/// to the gate), then StepSimulator::finish() for each alpha_des. The outcomes are those of
/// StepSimulator::step(s, {alpha_des, impulse}) for each action, 1.4-1.7 times faster.
///
/// The transition build, the value-lookahead controller and the planners all step this way.

#include <cstddef>
#include <type_traits>
#include <vector>

#include "cgopt/model/action_set.hpp"
#include "cgopt/simulation/step_simulator.hpp"

namespace cgopt {

/// Steps from post-collision state s with toe-off `impulse` and each of `alpha_des` in order,
/// calling visit(i, outcome) for alpha_des[i]. A visit that returns bool stops the loop by
/// returning false. Exceptions of begin(), finish() or visit propagate.
template <class Visit>
void for_each_alpha_step(StepSimulator& sim, const WalkerState& s, double impulse,
                         const std::vector<double>& alpha_des, Visit&& visit) {
  const PassiveSwing passive = sim.begin(s, impulse);
  for (std::size_t i = 0; i < alpha_des.size(); ++i) {
    const StepOutcome o = sim.finish(passive, alpha_des[i]);
    if constexpr (std::is_same_v<std::invoke_result_t<Visit&, int, const StepOutcome&>, bool>) {
      if (!visit(static_cast<int>(i), o)) return;
    } else {
      visit(static_cast<int>(i), o);
    }
  }
}

/// Steps from post-collision state s with every action of `actions`, impulse by impulse, calling
/// visit(i_alpha, i_impulse, outcome) (action index i_alpha + num_alpha * i_impulse) in that order.
template <class Visit>
void for_each_action_step(StepSimulator& sim, const WalkerState& s, const ActionSet& actions, Visit&& visit) {
  for (int j = 0; j < actions.num_impulse(); ++j)
    for_each_alpha_step(sim, s, actions.impulse[j], actions.alpha_des,
                        [&](int i, const StepOutcome& o) { visit(i, j, o); });
}

}  // namespace cgopt
