// The pipeline's build stage: transitions from the cache, or built with a checkpoint and cached.
#include <chrono>
#include <ostream>
#include <string>
#include <system_error>

#include "cgopt/transition_builder.hpp"

#include "pipeline_stages.hpp"
#include "progress_reporter.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
std::string transitions_cache_path(const Config& c, const fs::path& dir) {
  if (c.transitions_cache == "none") return "";
  if (c.transitions_cache == "auto") return (dir / "transitions.trn").string();
  return c.transitions_cache;
}

/// The transitions: from the cache when it matches, else built (and cached).
Transitions obtain_transitions(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                               const fs::path& dir, std::ostream& log, json& summary, bool may_build) {
  const std::string& identity = recipe.identity;
  const std::string cache = transitions_cache_path(c, dir);
  // An interrupted build leaves its finished nodes here (build_checkpoint.hpp); kept until the
  // cache file is written, so a kill at any moment loses at most checkpoint_interval of work.
  const std::string checkpoint = cache.empty() ? "" : cache + ".partial";
  json& info = summary["transitions"];
  if (!cache.empty() && fs::exists(cache)) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      Transitions T = Transitions::load(cache, identity);
      info["source"] = "cache";
      info["load_seconds"] = seconds_since(t0);
      if (opt.verbosity > 0) log << "transitions: loaded " << cache << "\n";
      std::error_code ec;
      fs::remove(checkpoint, ec);  // a stale checkpoint of a finished build
      return T;
    } catch (const TransitionsFileError& e) {
      info["cache_rejected"] = e.what();
      if (opt.verbosity > 0) log << "transitions: cache not used (" << e.what() << "), rebuilding\n";
    }
  }
  if (!may_build)
    throw std::runtime_error("no transitions cache matching this configuration at '" + cache +
                             "': run the build stage first");
  ProgressReporter progress(log, "build", opt.progress_bar, opt.verbosity);
  BuildReport report;
  BuildOptions bo;
  bo.threads = opt.threads;
  bo.progress = [&](std::int64_t done, std::int64_t total) {
    const std::int64_t resumed = report.resumed_nodes * recipe.columns;  // set before the first call
    progress.update(static_cast<double>(done - resumed), static_cast<double>(total - resumed), "steps");
    return !(opt.interrupted && opt.interrupted());
  };
  bo.checkpoint_path = checkpoint;
  bo.checkpoint_interval = opt.checkpoint_interval;
  bo.remove_checkpoint = false;
  bo.log = [&](const std::string& m) {
    if (opt.verbosity > 0) log << "transitions: " << m << "\n";
  };
  bo.report = &report;
  const auto t0 = std::chrono::steady_clock::now();
  Transitions T;
  try {
    T = recipe.build(bo);
  } catch (const BuildCancelled&) {
    progress.done();
    throw RunInterrupted("interrupted during the transition build; " +
                         (report.checkpoint_nodes > 0
                              ? std::to_string(report.checkpoint_nodes) + " of " +
                                    std::to_string(recipe.nodes) + " nodes are saved in the checkpoint " +
                                    checkpoint + " (the next run resumes from it)"
                              : std::string("nothing was saved")));
  }
  progress.done();
  const double secs = seconds_since(t0);
  info["source"] = report.resumed_nodes > 0 ? "resumed" : "built";
  info["build_seconds"] = secs;
  info["steps_per_second"] = static_cast<double>(report.built_nodes) * T.num_actions / secs;
  info["built_nodes"] = report.built_nodes;
  info["resumed_nodes"] = report.resumed_nodes;
  if (!report.checkpoint.empty()) info["checkpoint"] = report.checkpoint;
  if (report.exceptions > 0) info["exceptions"] = report.exceptions;
  if (report.first_failure_row >= 0)
    info["first_integrator_failure"] = {{"node", report.first_failure_row / T.num_actions},
                                        {"action", report.first_failure_row % T.num_actions},
                                        {"message", report.first_failure_message}};
  if (!cache.empty()) {
    T.save(cache);
    info["cache"] = cache;
    std::error_code ec;
    fs::remove(checkpoint, ec);
  }
  return T;
}

json outcome_summary(const Transitions& T) {
  const std::vector<std::int64_t> counts = outcome_counts(T);
  json j;
  for (int i = 0; i < kNumStepFailures; ++i)
    if (counts[i]) j[to_string(static_cast<StepFailure>(i))] = counts[i];
  if (counts[kLeftMesh]) j["left_mesh"] = counts[kLeftMesh];
  if (counts[kInvalidNode]) j["invalid_node"] = counts[kInvalidNode];
  return j;
}
}  // namespace

Transitions transitions_stage(const Config& c, const Terrain& terrain, const RunOptions& opt,
                              const fs::path& dir, std::ostream& log, json& summary, bool may_build) {
  TransitionsRecipe recipe;
  recipe.identity = transitions_identity(c.model, c.control, terrain, c.simulator, c.mesh, c.actions);
  recipe.nodes = c.mesh.num_nodes();
  recipe.columns = c.actions.size();
  recipe.build = [&](const BuildOptions& bo) {
    return build_transitions(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, bo);
  };
  return transitions_stage(c, recipe, opt, dir, log, summary, may_build);
}

Transitions transitions_stage(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                              const fs::path& dir, std::ostream& log, json& summary, bool may_build) {
  Transitions T = obtain_transitions(c, recipe, opt, dir, log, summary, may_build);
  summary["transitions"]["rows"] = T.num_rows();
  summary["transitions"]["memory_bytes"] = T.memory_bytes();
  summary["transitions"]["outcomes"] = outcome_summary(T);
  return T;
}

}  // namespace cgopt::detail
