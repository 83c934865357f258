// The pipeline of a Walker on a deterministic terrain (walker = rimless_wheel with a terrain other
// than stochastic and slope): its transitions (one sample of weight 1 per action, walker_chain.hpp)
// through the build stage, value iteration through the solve stage (as the compass gait's), and a
// trial of the walker's own map (walker_trial.hpp) -> steps.csv.
#include <chrono>
#include <ostream>

#include "cgopt/control/walker_trial.hpp"
#include "cgopt/core/file_writes.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"

#include "pipeline_stages.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {

Transitions walker_transitions_stage(const Config& c, const Walker& walker, const RunOptions& opt,
                                     const std::filesystem::path& dir, std::ostream& log,
                                     nlohmann::json& summary, bool may_build, RowsPlace place) {
  const MeshSpec mesh = c.walker_terrain_mesh();
  TransitionsRecipe recipe;
  recipe.identity = walker_transitions_identity(walker, deterministic_walker_samples(), mesh);
  recipe.nodes = mesh.num_nodes();
  recipe.columns = walker.num_actions();
  recipe.build = [&](const BuildOptions& bo) {
    return build_deterministic_walker_transitions(walker, mesh, bo);
  };
  return transitions_stage(c, recipe, opt, dir, log, summary, may_build, place);
}

void walker_trial_stage(const Config& c, const Walker& walker, const std::shared_ptr<const Solution>& sol,
                        const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                        nlohmann::json& summary) {
  WalkerWalkPolicy policy;
  policy.mesh = c.walker_terrain_mesh();
  if (needs_policy(c.controller)) policy.policy = sol->policy;
  const auto t0 = std::chrono::steady_clock::now();
  const WalkerTrialResult r =
      run_walker_trial(walker, WalkerPoint{c.initial.x1, c.initial_omega}, policy, c.trial);
  write_file_atomically((dir / "steps.csv").string(), walker_trial_csv(walker, r));
  summary["trial"] = {{"controller", to_string(c.controller)},
                      {"time", r.time},
                      {"steps", r.successful_steps()},
                      {"distance", r.distance},
                      {"fell", r.fell},
                      {"failure", walker_trial_failure_name(walker, r.failure)},
                      {"speed", r.time > 0.0 ? r.distance / r.time : 0.0},
                      {"seconds", seconds_since(t0)}};
  if (opt.verbosity > 0)
    log << "trial (" << to_string(c.controller) << "): walked " << r.time << " s, " << r.successful_steps()
        << " steps, " << r.distance << " m"
        << (r.fell ? ", fell: " + walker_trial_failure_name(walker, r.failure) : ", did not fall") << "\n";
}

}  // namespace cgopt::detail
