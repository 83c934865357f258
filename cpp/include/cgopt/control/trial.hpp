#pragma once
/// @file
/// A trial: the walker on the continuous dynamics, step after step, a high-level controller
/// choosing the action at every post-collision state, until a time limit or a fall.

#include <functional>
#include <vector>

#include "cgopt/simulation/energy_ledger.hpp"
#include "cgopt/simulation/step_simulator.hpp"

namespace cgopt {

/// Chooses the action at a post-collision (mesh) state.
using Controller = std::function<Action(const WalkerState&)>;

/// A controller that always returns the same action.
Controller fixed_action(const Action& action);

struct TrialParams {
  double duration = 60.0;
  long max_steps = 1000000;
  bool record_trajectory = false;
  double trajectory_dt = 0.01;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = TrialParams;
    visit(&P::duration, Field{"duration", "time to walk", "s"}.positive());
    visit(&P::max_steps, Field{"max_steps", "steps to walk at most"}.between(1, 9007199254740992.0));
    visit(&P::record_trajectory, Field{"record_trajectory", "sample the swing for plots"}.not_in_config());
    visit(&P::trajectory_dt, Field{"trajectory_dt", "sampling interval of the recorded trajectory", "s"}
                                 .positive()
                                 .not_in_config());
  }
  void validate() const { validate_fields(*this, "trial"); }
};

struct TrialStep {
  double t_start = 0.0;  ///< trial time at the start of the step [s]
  Action action;
  StepOutcome outcome;
  StepEnergy energy;  ///< the step's energy ledger (energy_ledger.hpp)
};

struct TrialResult {
  std::vector<TrialStep> steps;  ///< every step taken, the failed last one included
  bool fell = false;
  StepFailure failure = StepFailure::kNone;
  double time = 0.0;      ///< time walked [s]
  double distance = 0.0;  ///< x of the last stance toe minus x of the first [m]
  long successful_steps() const { return static_cast<long>(steps.size()) - (fell ? 1 : 0); }
  /// Samples with trial time (if recorded); the stance toe x of each sample is in `stance_x`.
  Trajectory trajectory;
  std::vector<double> trajectory_stance_x;
};

/// Walks from `initial` until params.duration or a fall. The simulator measures the hip work
/// during the trial (for the energy ledger) and is left as it was.
TrialResult run_trial(StepSimulator& simulator, const WalkerState& initial, const Controller& controller,
                      const TrialParams& params = {});

}  // namespace cgopt
