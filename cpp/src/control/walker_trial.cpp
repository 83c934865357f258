#include "cgopt/control/walker_trial.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cgopt/mdp/transitions.hpp"

namespace cgopt {

long WalkerTrialResult::successful_steps() const { return static_cast<long>(steps.size()) - (fell ? 1 : 0); }

WalkerTrialResult run_walker_trial(const Walker& walker, const WalkerPoint& start,
                                   const WalkerWalkPolicy& policy, const TrialParams& params,
                                   double terrain_value, bool mesh_exit_is_fall) {
  params.validate();
  for (int d = 0; d < walker.state_dims(); ++d)
    if (!std::isfinite(start[d])) throw std::invalid_argument("walker trial: the start state is not finite");
  const WalkerPolicyLookup lookup(walker, policy, mesh_exit_is_fall);
  WalkerTrialResult r;
  WalkerPoint x = start;
  while (r.time < params.duration && static_cast<long>(r.steps.size()) < params.max_steps) {
    WalkerTrialStep st;
    st.t_start = r.time;
    st.start = x;
    st.action = lookup.action(x);
    st.step = walker.step(x, st.action, terrain_value);
    r.steps.push_back(st);
    if (!st.step.ok) {
      r.fell = true;
      r.failure = st.step.failure;
      break;
    }
    if (mesh_exit_is_fall && !lookup.inside(st.step.next)) {  // the MDP's fall row: it earns nothing
      r.fell = true;
      r.failure = kLeftMesh;
      break;
    }
    r.time += st.step.duration;
    r.distance += st.step.distance;
    x = st.step.next;
  }
  return r;
}

std::string walker_trial_failure_name(const Walker& walker, std::uint8_t code) {
  return code == kLeftMesh ? "left_mesh" : walker.failure_name(code);
}

std::string walker_trial_csv(const Walker& walker, const WalkerTrialResult& trial) {
  std::ostringstream csv;
  csv.precision(17);
  csv << "step,t_start";
  for (const std::string& name : walker.state_names()) csv << "," << name;
  csv << ",action,ok,failure,distance,duration\n";
  for (std::size_t i = 0; i < trial.steps.size(); ++i) {
    const WalkerTrialStep& s = trial.steps[i];
    csv << i << "," << s.t_start;
    for (int d = 0; d < walker.state_dims(); ++d) csv << "," << s.start[d];
    csv << "," << s.action << "," << (s.step.ok ? 1 : 0) << "," << walker.failure_name(s.step.failure) << ","
        << s.step.distance << "," << s.step.duration << "\n";
  }
  return csv.str();
}

}  // namespace cgopt
