// The pipeline's build stage: the configured cache's transitions (transitions_cache.hpp) and the
// outcome counts of every row.
#include <algorithm>
#include <string>

#include "cgopt/parallel/process_group.hpp"

#include "pipeline_stages.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string transitions_cache_path(const Config& c, const fs::path& dir) {
  if (c.transitions_cache == "none") return "";
  if (c.transitions_cache == "auto") return (dir / "transitions.trn").string();
  return c.transitions_cache;
}

namespace {
json outcome_summary(const std::vector<std::int64_t>& counts) {
  json j;
  for (int i = 0; i < kNumStepFailures; ++i)
    if (counts[i]) j[to_string(static_cast<StepFailure>(i))] = counts[i];
  if (counts[kLeftMesh]) j["left_mesh"] = counts[kLeftMesh];
  if (counts[kInvalidNode]) j["invalid_node"] = counts[kInvalidNode];
  return j;
}
}  // namespace

Transitions transitions_stage(const Config& c, const Terrain& terrain, const RunOptions& opt,
                              const fs::path& dir, std::ostream& log, json& summary, bool may_build,
                              RowsPlace place) {
  const TransitionsRecipe recipe =
      deterministic_recipe(c.model, c.control, terrain, c.simulator, c.mesh, c.actions);
  return transitions_stage(c, recipe, opt, dir, log, summary, may_build, place);
}

Transitions transitions_stage(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                              const fs::path& dir, std::ostream& log, json& summary, bool may_build,
                              RowsPlace place) {
  Transitions T = obtain_transitions(recipe, transitions_cache_path(c, dir), opt, log, summary["transitions"],
                                     may_build, place);
  // Counts of every row: rank 0's own when it holds them all, else summed over the ranks' blocks.
  const ProcessGroup* group = opt.processes.get();
  std::vector<std::int64_t> counts = outcome_counts(T);
  double bytes = static_cast<double>(T.memory_bytes());
  if (group && place == RowsPlace::kRanks) {
    std::vector<double> mine(counts.begin(), counts.end());
    mine.push_back(bytes);
    const auto all = group->gather(mine);  // counts below 2^53: exact
    if (group->rank() != 0) return T;
    std::fill(counts.begin(), counts.end(), 0);
    bytes = 0.0;
    for (const auto& r : all) {
      for (std::size_t i = 0; i < counts.size(); ++i) counts[i] += static_cast<std::int64_t>(r[i]);
      bytes += r.back();
    }
  }
  summary["transitions"]["rows"] = recipe.nodes * recipe.columns;
  summary["transitions"]["memory_bytes"] = static_cast<std::int64_t>(bytes);
  summary["transitions"]["outcomes"] = outcome_summary(counts);
  return T;
}

}  // namespace cgopt::detail
