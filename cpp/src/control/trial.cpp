#include "cgopt/control/trial.hpp"

#include <cmath>
#include <stdexcept>

namespace cgopt {

Controller fixed_action(const Action& action) {
  action.validate();
  return [action](const WalkerState&) { return action; };
}

TrialResult run_trial(StepSimulator& simulator, const WalkerState& initial, const Controller& controller,
                      const TrialParams& params) {
  params.validate();
  // The ledger needs the hip work; restore the simulator's setting however the trial ends.
  struct HipWorkOn {
    StepSimulator& sim;
    bool was;
    ~HipWorkOn() { sim.set_measure_hip_work(was); }
  } restore{simulator, simulator.measure_hip_work()};
  simulator.set_measure_hip_work(true);
  TrialResult result;
  WalkerState s = initial;
  Trajectory step_samples;
  step_samples.dt = params.trajectory_dt;
  while (result.time < params.duration && static_cast<long>(result.steps.size()) < params.max_steps) {
    TrialStep step;
    step.t_start = result.time;
    step.action = controller(s);
    step.action.validate();
    step_samples.clear();
    step.outcome = simulator.step(s, step.action, params.record_trajectory ? &step_samples : nullptr);
    step.energy = step_energy(simulator.model(), simulator.terrain(), step.outcome, step.action.impulse);
    result.time += step.outcome.duration;
    if (params.record_trajectory) {
      for (std::size_t i = 0; i < step_samples.t.size(); ++i) {
        result.trajectory.t.push_back(step.t_start + step_samples.t[i]);
        result.trajectory.y.push_back(step_samples.y[i]);
        result.trajectory.torque.push_back(step_samples.torque[i]);
        result.trajectory_stance_x.push_back(s.x);
      }
    }
    const bool ok = step.outcome.ok;
    if (ok) s = step.outcome.next;
    result.steps.push_back(std::move(step));
    if (!ok) {
      result.fell = true;
      result.failure = result.steps.back().outcome.failure;
      break;
    }
  }
  result.trajectory.dt = params.trajectory_dt;
  result.distance = s.x - initial.x;
  return result;
}

}  // namespace cgopt
