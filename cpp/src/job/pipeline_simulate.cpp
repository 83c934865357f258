// The pipeline's simulate stage: the configured trial and steps.csv.
#include <algorithm>
#include <chrono>
#include <ostream>

#include "cgopt/control/trial_metrics.hpp"
#include "cgopt/core/run_files.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/job/controller_factory.hpp"

#include "pipeline_stages.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {

MeshCoords trial_start(const Config& c, const std::vector<double>& value, const VariableMesh* tree) {
  if (!c.start_from_best_node) return c.initial;
  const std::int64_t best = std::max_element(value.begin(), value.end()) - value.begin();
  if (!tree) return Mesh(c.mesh).node_coords(best);
  const WalkerPoint x = tree->node_point(best);
  return MeshCoords{x[0], x[1], x[2], x[3]};
}

void simulate_stage(const Config& c, const Terrain& terrain, const std::shared_ptr<const PolicyTable>& table,
                    const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                    nlohmann::json& summary) {
  StepSimulator sim(c.model, c.control, terrain, c.simulator);
  const Controller controller = make_controller(c, sim, terrain, table);
  const MeshCoords start = trial_start(c, c.start_from_best_node ? table->value : std::vector<double>{},
                                       table ? table->refined.get() : nullptr);
  if (c.start_from_best_node)
    summary["trial"]["start_node"] =
        std::max_element(table->value.begin(), table->value.end()) - table->value.begin();
  const WalkerState s0 = WalkerState::from_mesh(c.model, terrain, start);
  const auto t0 = std::chrono::steady_clock::now();
  const TrialResult r = run_trial(sim, s0, controller, c.trial);
  write_file_atomically((dir / "steps.csv").string(), steps_csv(trial_table(r, c.model, terrain)));
  const TrialMetrics tm = trial_metrics(r, terrain);
  summary["trial"].update({{"controller", to_string(c.controller)},
                           {"time", r.time},
                           {"steps", r.successful_steps()},
                           {"distance", r.distance},
                           {"fell", r.fell},
                           {"failure", to_string(r.failure)},
                           {"speed", tm.speed},
                           {"step_height_sd", tm.step_height_sd},
                           {"step_length_mean", tm.step_length_mean},
                           {"alpha_sd", tm.alpha_sd},
                           {"alpha_des_mean", tm.alpha_des_mean},
                           {"alpha_des_sd", tm.alpha_des_sd},
                           {"positive_work", tm.positive_work},
                           {"cost_of_transport", cost_of_transport(tm, c.model)},
                           {"seconds", seconds_since(t0)}});
  if (opt.verbosity > 1)
    for (std::size_t i = 0; i < r.steps.size(); ++i) {
      const auto& st = r.steps[i];
      log << "step " << i << " t=" << st.t_start << " x=" << st.outcome.start.x
          << " len=" << st.outcome.distance << " alpha_des=" << st.action.alpha_des / kDeg << " deg "
          << (st.outcome.ok ? "ok" : to_string(st.outcome.failure)) << "\n";
    }
  if (opt.verbosity > 0)
    log << "trial (" << to_string(c.controller) << "): walked " << r.time << " s, " << r.successful_steps()
        << " steps, " << r.distance << " m" << (r.fell ? ", fell: " + to_string(r.failure) : ", did not fall")
        << "\n";
}

}  // namespace cgopt::detail
