// The pipeline's build stage: transitions from the cache, or built with a checkpoint and cached.
#include <algorithm>
#include <chrono>
#include <ostream>
#include <string>
#include <system_error>

#include <sys/resource.h>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/core/memory_budget.hpp"
#include "cgopt/mdp/build_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/parallel/process_group.hpp"

#include "pipeline_stages.hpp"
#include "progress_reporter.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;
using json = nlohmann::json;

std::string transitions_cache_path(const Config& c, const fs::path& dir) {
  if (c.transitions_cache == "none") return "";
  if (c.transitions_cache == "auto") return (dir / "transitions.trn").string();
  return c.transitions_cache;
}

namespace {
/// Whether the cache file is there (an error to find out, e.g. a folder it may not read: no).
bool cache_exists(const std::string& cache) {
  std::error_code ec;
  return fs::exists(cache, ec);
}

/// The largest resident set of this process so far [bytes] (getrusage; 0 where unknown).
double max_rss_bytes() {
  rusage u{};
  return getrusage(RUSAGE_SELF, &u) == 0 ? 1024.0 * static_cast<double>(u.ru_maxrss) : 0.0;
}

/// Removes what builds of this cache left beside it: the checkpoints "<cache>.partial" and
/// "<cache>.partial.<rank>of<R>" (an interrupted run with another number of ranks, say), and the
/// shards "<cache>.shard.<rank>of<R>" of an earlier distributed build other than `keep` (if
/// `shards`: the cache was just written).
void remove_stale_files(const std::string& cache, bool shards, const std::vector<std::string>& keep = {}) {
  const fs::path path(cache);
  const std::string partial = path.filename().string() + ".partial",
                    shard = path.filename().string() + ".shard.";
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const bool kept = std::any_of(keep.begin(), keep.end(), [&](const std::string& k) {
      return fs::path(k).filename().string() == name;
    });
    std::error_code ignored;
    if (name == partial || name.rfind(partial + ".", 0) == 0 ||
        (shards && name.rfind(shard, 0) == 0 && !kept))
      fs::remove(it->path(), ignored);
  }
}

/// Before a build: the file system of the cache must hold the cache (or this rank's shard) and the
/// checkpoint together, since the checkpoint is deleted only once the cache is written; what the
/// checkpoint already holds is on the disk already. In a distributed run rank 0 checks the sum
/// over the ranks (their files share a folder); every rank throws AgreedStop(1) alike. Throws
/// FileWriteError (one process).
void require_space_for_build(const std::string& cache, const std::string& checkpoint,
                             const TransitionsRecipe& recipe, const std::vector<std::int64_t>& ranges,
                             const ProcessGroup* group) {
  const int rank = group ? group->rank() : 0;
  const std::int64_t nodes = ranges[rank + 1] - ranges[rank];
  std::error_code ec;
  const auto existing = static_cast<double>(fs::exists(checkpoint, ec) ? fs::file_size(checkpoint, ec) : 0);
  const double file =
      Transitions::bytes_for(nodes, recipe.columns) + static_cast<double>(recipe.identity.size()) + 64;
  const double partial = static_cast<double>(
      BuildCheckpoint::bytes_for(nodes, recipe.columns, kBuildChunkNodes, recipe.identity.size()));
  double need = std::max(0.0, file + partial - (ec ? 0.0 : existing));
  if (group && group->size() > 1) {
    const auto all = group->gather({need});
    need = 0.0;
    for (const auto& v : all) need += v[0];
  }
  const fs::path folder = fs::path(cache).has_parent_path() ? fs::path(cache).parent_path() : fs::path(".");
  std::string refused;
  if (rank == 0) {
    try {
      require_free_space(folder.string(), static_cast<std::uint64_t>(need),
                         "the transitions cache " + cache + " and its build checkpoint");
    } catch (const FileWriteError& e) {
      if (!group || group->size() == 1) throw;
      refused = e.what();
    }
  }
  stop_alike_if_refused(group, refused, "stopped: rank 0 found too little free disk space");
}

/// What a distributed build's ranks did, on rank 0: summary["transitions"]["ranks"], the summed
/// counts, and the lowest integrator-failure row over the ranks. Collective.
void gather_rank_reports(const ProcessGroup& group, const std::vector<std::int64_t>& ranges,
                         const BuildReport& report, int columns, double seconds, json& info) {
  const auto all =
      group.gather({static_cast<double>(report.resumed_nodes), static_cast<double>(report.built_nodes),
                    static_cast<double>(report.exceptions), static_cast<double>(report.first_failure_row),
                    seconds, max_rss_bytes()});
  if (group.rank() != 0) return;
  json ranks = json::array();
  std::int64_t resumed = 0, built = 0, exceptions = 0;
  for (int r = 0; r < group.size(); ++r) {
    const auto& v = all[r];
    ranks.push_back({{"rank", r},
                     {"first_node", ranges[r]},
                     {"end_node", ranges[r + 1]},
                     {"resumed_nodes", static_cast<std::int64_t>(v[0])},
                     {"built_nodes", static_cast<std::int64_t>(v[1])},
                     {"build_seconds", v[4]},
                     {"max_rss_bytes", static_cast<std::int64_t>(v[5])}});
    resumed += static_cast<std::int64_t>(v[0]);
    built += static_cast<std::int64_t>(v[1]);
    exceptions += static_cast<std::int64_t>(v[2]);
    // Ranks hold ascending node ranges: the first rank with a failure has the lowest row.
    const auto failure = static_cast<std::int64_t>(v[3]);
    if (failure >= 0 && !info.contains("first_integrator_failure"))
      info["first_integrator_failure"] = {{"node", failure / columns},
                                          {"action", failure % columns},
                                          {"rank", r},
                                          {"message", "on rank " + std::to_string(r) + " (not gathered)"}};
  }
  double slowest = 0.0;
  for (const auto& v : all) slowest = std::max(slowest, v[4]);
  info["build_seconds"] = slowest;
  info["processes"] = group.size();
  info["ranks"] = ranks;
  info["resumed_nodes"] = resumed;
  info["built_nodes"] = built;
  if (exceptions > 0) info["exceptions"] = exceptions;
}

/// Writes the cache: one file from one process (or rank); in a distributed run every rank its
/// shard and rank 0 the manifest once every shard is in place (collective). Returns the shards'
/// names.
std::vector<std::string> save_cache(const Transitions& T, const std::string& cache, const ProcessGroup* group,
                                    const std::vector<std::int64_t>& ranges) {
  if (!group || group->size() == 1) {
    T.save(cache);
    return {};
  }
  const int rank = group->rank(), ranks = group->size();
  std::string error;
  try {
    T.save(shard_path(cache, rank, ranks));
  } catch (const TransitionsFileError& e) {
    error = e.what();
  }
  if (group->max_over_ranks(error.empty() ? 0 : 1) != 0)
    throw AgreedStop(1, (error.empty() ? "another rank could not write its shard of " + cache : error) +
                            "; the checkpoints are kept");
  std::vector<std::string> shards;
  for (int r = 0; r < ranks; ++r) shards.push_back(shard_path(cache, r, ranks));
  if (rank == 0) {
    // The manifest names the shards from rank 0's side: they must be in a folder it sees too.
    for (const std::string& shard : shards) {
      std::error_code ec;
      if (error.empty() && !fs::exists(shard, ec))
        error = "rank 0 cannot see the shard " + shard +
                " another rank wrote: the cache must be on a file system every rank shares";
    }
    try {
      if (error.empty()) save_shard_manifest(cache, T.identity, T.num_nodes, T.num_actions, ranges, shards);
    } catch (const TransitionsFileError& e) {
      error = e.what();
    }
  }
  if (group->max_over_ranks(error.empty() ? 0 : 1) != 0)
    throw AgreedStop(1, (error.empty() ? "rank 0 could not write the manifest " + cache : error) +
                            "; the checkpoints are kept");
  return shards;
}

/// The transitions: from the cache when it matches, else built (and cached). In a distributed run
/// (opt.processes) every rank builds its node range; with `place` kRanks each rank keeps its block
/// (from the cache: reads it), with kRoot rank 0 gets every row (from the cache: reads them alone)
/// and the other ranks' result is empty.
Transitions obtain_transitions(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                               const fs::path& dir, std::ostream& log, json& summary, bool may_build,
                               RowsPlace place) {
  const ProcessGroup* group = opt.processes.get();
  const int rank = group ? group->rank() : 0, ranks = group ? group->size() : 1;
  const bool blocks = group && place == RowsPlace::kRanks;  // every rank keeps its own
  const std::vector<std::int64_t> ranges = partition_nodes(recipe.nodes, ranks);
  const std::string& identity = recipe.identity;
  const std::string cache = transitions_cache_path(c, dir);
  // An interrupted build leaves its finished nodes here (build_checkpoint.hpp); kept until the
  // cache file is written, so a kill at any moment loses at most checkpoint_interval of work.
  // Each rank of a distributed build keeps its own.
  const std::string checkpoint =
      cache.empty() ? ""
      : ranks == 1  ? cache + ".partial"
                    : cache + ".partial." + std::to_string(rank) + "of" + std::to_string(ranks);
  json& info = summary["transitions"];
  // Before allocating anything: this process's rows must fit in its memory (rank 0 of a
  // distributed run gathers every row for an in-process solver).
  {
    const std::int64_t held =
        place == RowsPlace::kRoot && rank == 0 ? recipe.nodes : ranges[rank + 1] - ranges[rank];
    std::string refused;
    try {
      Transitions::require_memory_for(held, recipe.columns);
    } catch (const OutOfMemory& e) {
      const std::string what = std::string(e.what()) +
                               " (the nodes are the product of the [mesh] counts, the actions those of "
                               "[actions], times [stochastic] samples on stochastic terrain)";
      if (!group || group->size() == 1) throw OutOfMemory(what);
      refused = what;
    }
    stop_alike_if_refused(group, refused, "stopped: another rank has too little memory for its rows");
  }
  Transitions T;
  bool loaded = false;
  std::string rejected;
  double load_seconds = 0.0;
  if ((blocks || rank == 0) && !cache.empty() && cache_exists(cache)) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      T = blocks ? Transitions::load(cache, identity, ranges[rank], ranges[rank + 1])
                 : Transitions::load(cache, identity, 0, recipe.nodes);
      loaded = true;
      load_seconds = seconds_since(t0);
    } catch (const TransitionsFileError& e) {
      rejected = e.what();
    }
  }
  // Used only if every rank that reads found its rows.
  if (group) loaded = blocks ? group->max_over_ranks(loaded ? 0 : 1) == 0 : group->broadcast(loaded);
  if (rank == 0 && loaded) {
    info["source"] = "cache";
    info["load_seconds"] = load_seconds;
    if (opt.verbosity > 0) log << "transitions: loaded " << cache << "\n";
  } else if (rank == 0 && !cache.empty() && cache_exists(cache)) {
    if (rejected.empty()) rejected = "another rank could not read its rows from " + cache;
    info["cache_rejected"] = rejected;
    if (opt.verbosity > 0 && may_build)
      log << "transitions: cache not used (" << rejected << "), rebuilding\n";
  }
  if (loaded) {
    if (rank == 0) remove_stale_files(cache, false);  // of a finished build
    return T;
  }
  T = Transitions{};
  if (!may_build) {
    if (cache.empty())
      throw std::runtime_error(
          "[output] transitions_cache = none: this stage needs the transitions, and "
          "there is no cache to read them from (run the whole job, --stage all)");
    if (!rejected.empty())
      throw std::runtime_error("the transitions cache " + cache + " cannot be used (" + rejected +
                               "): run the build stage first (it builds the transitions again)");
    throw std::runtime_error("no transitions cache at " + cache + ": run the build stage first");
  }
  if (!cache.empty()) require_space_for_build(cache, checkpoint, recipe, ranges, group);
  ProgressReporter progress(
      log,
      ranks == 1 ? "build" : "build (rank " + std::to_string(rank) + " of " + std::to_string(ranks) + ")",
      opt.progress_bar, opt.verbosity);
  BuildReport report;
  BuildOptions bo;
  bo.threads = opt.threads;
  bo.first_node = ranges[rank];
  bo.end_node = ranges[rank + 1];
  bo.progress = [&](std::int64_t done, std::int64_t total) {
    const std::int64_t resumed = report.resumed_nodes * recipe.columns;  // set before the first call
    progress.update(static_cast<double>(done - resumed), static_cast<double>(total - resumed), "steps");
    return !(opt.interrupted && opt.interrupted());
  };
  bo.checkpoint_path = checkpoint;
  bo.checkpoint_interval = opt.checkpoint_interval;
  bo.after_chunk = opt.after_build_chunk;
  bo.remove_checkpoint = false;
  bo.log = [&](const std::string& m) {
    if (opt.verbosity > 0) log << "transitions: " << m << "\n";
  };
  bo.report = &report;
  const auto t0 = std::chrono::steady_clock::now();
  // A distributed build: every rank finishes or stops its own share (Ctrl-C reaches every rank)
  // before the ranks compare notes, so that each rank's finished nodes are in its checkpoint
  // whatever happened on the others, and all ranks stop alike (AgreedStop).
  enum BuildStatus { kBuilt = 0, kCancelled = 1, kInvalid = 2, kFailed = 3 };
  int status = kBuilt;
  std::string error_text;
  try {
    T = recipe.build(bo);
  } catch (const BuildCancelled&) {
    status = kCancelled;
  } catch (const std::invalid_argument& e) {
    if (!group) throw;
    status = kInvalid;
    error_text = e.what();
  } catch (const std::exception& e) {
    if (!group) throw;
    status = kFailed;
    error_text = e.what();
  }
  progress.done();
  const int worst = group ? group->max_over_ranks(status) : status;
  if (worst != kBuilt) {
    const std::string saved =
        report.checkpoint_nodes > 0
            ? std::to_string(report.checkpoint_nodes) + " of " + std::to_string(bo.end_node - bo.first_node) +
                  " nodes are saved in the checkpoint " + checkpoint + " (the next run resumes from it)"
            : std::string("nothing was saved");
    if (!group) throw RunInterrupted("interrupted during the transition build; " + saved);
    const std::string what = status == kCancelled ? "interrupted during the transition build"
                             : status != kBuilt   ? "the transition build failed: " + error_text
                                                  : "stopped: another rank was interrupted or failed";
    throw AgreedStop(worst == kCancelled ? 130 : worst == kInvalid ? 2 : 1, what + "; " + saved);
  }
  const double build_secs = seconds_since(t0);
  info["source"] = report.resumed_nodes > 0 ? "resumed" : "built";
  info["built_nodes"] = report.built_nodes;
  info["resumed_nodes"] = report.resumed_nodes;
  if (report.exceptions > 0) info["exceptions"] = report.exceptions;
  if (report.first_failure_row >= 0)
    info["first_integrator_failure"] = {{"node", report.first_failure_row / T.num_actions},
                                        {"action", report.first_failure_row % T.num_actions},
                                        {"message", report.first_failure_message}};
  if (!report.checkpoint.empty()) info["checkpoint"] = report.checkpoint;
  if (group) gather_rank_reports(*group, ranges, report, T.num_actions, build_secs, info);
  if (!group) info["build_seconds"] = build_secs;  // distributed: the slowest rank's (gather_rank_reports)
  if (rank == 0) {
    if (info["resumed_nodes"].get<std::int64_t>() > 0) info["source"] = "resumed";
    info["steps_per_second"] = static_cast<double>(info["built_nodes"].get<std::int64_t>()) * T.num_actions /
                               info["build_seconds"].get<double>();
  }
  if (!cache.empty()) {
    const auto t_save = std::chrono::steady_clock::now();
    const std::vector<std::string> shards = save_cache(T, cache, group, ranges);
    if (rank == 0) {
      info["cache"] = cache;
      info["save_seconds"] = seconds_since(t_save);
      if (!shards.empty()) info["shards"] = shards;
    }
    // Every checkpoint goes once the cache holds the work (rank 0 says when).
    if (group) group->broadcast(true);
    std::error_code ec;
    fs::remove(checkpoint, ec);
    if (rank == 0) remove_stale_files(cache, true, shards);
  }
  if (group && place == RowsPlace::kRoot) {
    const auto t_gather = std::chrono::steady_clock::now();
    T = group->gather_rows(std::move(T), ranges);
    if (rank == 0) info["gather_seconds"] = seconds_since(t_gather);
  }
  return T;
}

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
  TransitionsRecipe recipe;
  recipe.identity = transitions_identity(c.model, c.control, terrain, c.simulator, c.mesh, c.actions);
  recipe.nodes = c.mesh.num_nodes();
  recipe.columns = c.actions.size();
  recipe.build = [&](const BuildOptions& bo) {
    return build_transitions(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, bo);
  };
  return transitions_stage(c, recipe, opt, dir, log, summary, may_build, place);
}

Transitions transitions_stage(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                              const fs::path& dir, std::ostream& log, json& summary, bool may_build,
                              RowsPlace place) {
  Transitions T = obtain_transitions(c, recipe, opt, dir, log, summary, may_build, place);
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
