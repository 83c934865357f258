#pragma once
/// @file
/// A trial of any Walker (walker.hpp): the walker's own step-to-step map from a start state, step
/// after step, the action at every post-collision state chosen by a WalkerWalkPolicy (a fixed
/// action, or a solved policy at the nearest node: walker_policy.hpp), every step recorded. The
/// walker-generic counterpart of run_trial (trial.hpp), which integrates the compass gait's swing.
///
/// The trial ends after a failed step (`failure` its code), once the walker's time reaches
/// params.duration (the steps' durations summed; a walker whose steps have no duration walks
/// params.max_steps steps), after params.max_steps steps, or, with `mesh_exit_is_fall`, at a state
/// outside the policy's mesh box (failure kLeftMesh: the box as a limit the controller must keep;
/// that last step counts as the fall, its distance and time not added, as the MDP's fall row).
/// Every step is taken on the terrain sample `terrain_value` (a walker on a deterministic terrain
/// ignores it; the rimless wheel of rimless_wheel.hpp reads it as the slope, negative downhill).

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/control/trial.hpp"
#include "cgopt/control/walker_policy.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

struct WalkerTrialStep {
  double t_start = 0.0;  ///< walker time at the start of the step [s]
  WalkerPoint start{};   ///< the post-collision state the step starts from
  int action = 0;
  WalkerStep step;  ///< what the step did (its next state, distance, duration or failure)
};

struct WalkerTrialResult {
  std::vector<WalkerTrialStep> steps;  ///< every step taken, a failed last one included
  bool fell = false;
  std::uint8_t failure = 0;  ///< the walker's failure code, or kLeftMesh (0 when it did not fall)
  double time = 0.0;         ///< walker time walked [s]
  double distance = 0.0;     ///< sum of the successful steps' distances [m]
  long successful_steps() const;
};

/// Throws std::invalid_argument for bad parameters (params.validate(), a policy the walker cannot
/// use: WalkerPolicyLookup), or a start state that is not finite.
WalkerTrialResult run_walker_trial(const Walker& walker, const WalkerPoint& start,
                                   const WalkerWalkPolicy& policy, const TrialParams& params,
                                   double terrain_value = 0.0, bool mesh_exit_is_fall = false);

/// The name of a trial's failure code: left_mesh for kLeftMesh, else Walker::failure_name.
std::string walker_trial_failure_name(const Walker& walker, std::uint8_t code);

/// The trial as CSV, one row per step: step, t_start [s], the start state (a column per
/// Walker::state_names), action, ok, failure (Walker::failure_name), distance [m], duration [s].
std::string walker_trial_csv(const Walker& walker, const WalkerTrialResult& trial);

}  // namespace cgopt
