// The transitions cache (transitions_cache.hpp): load-or-build by identity, with a checkpoint,
// the memory and disk checks, and a distributed run's shards.
#include "cgopt/job/transitions_cache.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <ostream>
#include <string>
#include <system_error>
#include <vector>

#include <sys/resource.h>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/core/memory_budget.hpp"
#include "cgopt/mdp/build_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/parallel/process_group.hpp"

#include "pipeline_stages.hpp"
#include "progress_reporter.hpp"
#include "stopwatch.hpp"

namespace cgopt {
namespace fs = std::filesystem;
using json = nlohmann::json;
using detail::stop_alike_if_refused;

TransitionsRecipe deterministic_recipe(const ModelParams& model, const ControlParams& control,
                                       const Terrain& terrain, const SimulatorParams& simulator,
                                       const MeshSpec& mesh, const ActionSet& actions) {
  TransitionsRecipe recipe;
  recipe.identity = transitions_identity(model, control, terrain, simulator, mesh, actions);
  recipe.nodes = mesh.num_nodes();
  recipe.columns = actions.size();
  recipe.build = [&model, &control, &terrain, &simulator, &mesh, &actions](const BuildOptions& bo) {
    return build_transitions(model, control, terrain, simulator, mesh, actions, bo);
  };
  return recipe;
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

/// One obtain_transitions call: its inputs, and who this process is in a distributed run.
struct CacheRequest {
  const TransitionsRecipe& recipe;
  const std::string& cache;
  const RunOptions& opt;
  std::ostream& log;
  json& info;
  const ProcessGroup* group;
  int rank, ranks;
  std::vector<std::int64_t> ranges;  ///< partition_nodes: rank r builds [ranges[r], ranges[r + 1])
  /// An interrupted build leaves its finished nodes here (build_checkpoint.hpp); kept until the
  /// cache file is written, so a kill at any moment loses at most checkpoint_interval of work.
  /// Each rank of a distributed build keeps its own.
  std::string checkpoint;

  CacheRequest(const TransitionsRecipe& r, const std::string& c, const RunOptions& o, std::ostream& l,
               json& i)
      : recipe(r),
        cache(c),
        opt(o),
        log(l),
        info(i),
        group(o.processes.get()),
        rank(group ? group->rank() : 0),
        ranks(group ? group->size() : 1),
        ranges(partition_nodes(r.nodes, ranks)),
        checkpoint(c.empty()    ? ""
                   : ranks == 1 ? c + ".partial"
                                : c + ".partial." + std::to_string(rank) + "of" + std::to_string(ranks)) {}
  bool verbose() const { return opt.verbosity > 0; }
};

/// Before allocating anything: this process's rows must fit in its memory (rank 0 of a
/// distributed run gathers every row for an in-process solver).
void require_memory_for_rows(const CacheRequest& q, RowsPlace place) {
  const std::int64_t held =
      place == RowsPlace::kRoot && q.rank == 0 ? q.recipe.nodes : q.ranges[q.rank + 1] - q.ranges[q.rank];
  std::string refused;
  try {
    Transitions::require_memory_for(held, q.recipe.columns);
  } catch (const OutOfMemory& e) {
    const std::string what = std::string(e.what()) +
                             " (the nodes are the product of the [mesh] counts, the actions those of "
                             "[actions], times [stochastic] samples on stochastic terrain)";
    if (!q.group || q.group->size() == 1) throw OutOfMemory(what);
    refused = what;
  }
  stop_alike_if_refused(q.group, refused, "stopped: another rank has too little memory for its rows");
}

/// The rows from the cache file, if every rank that reads found them (`blocks`: each rank reads its
/// own, else rank 0 every row); else false, with `rejected` saying why a file there was not used.
bool load_from_cache(const CacheRequest& q, bool blocks, Transitions& T, std::string& rejected) {
  bool loaded = false;
  double load_seconds = 0.0;
  if ((blocks || q.rank == 0) && !q.cache.empty() && cache_exists(q.cache)) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      T = blocks ? Transitions::load(q.cache, q.recipe.identity, q.ranges[q.rank], q.ranges[q.rank + 1])
                 : Transitions::load(q.cache, q.recipe.identity, 0, q.recipe.nodes);
      loaded = true;
      load_seconds = detail::seconds_since(t0);
    } catch (const TransitionsFileError& e) {
      rejected = e.what();
    }
  }
  if (q.group) loaded = blocks ? q.group->max_over_ranks(loaded ? 0 : 1) == 0 : q.group->broadcast(loaded);
  if (q.rank == 0 && loaded) {
    q.info["source"] = "cache";
    q.info["load_seconds"] = load_seconds;
    if (q.verbose()) q.log << "transitions: loaded " << q.cache << "\n";
    remove_stale_files(q.cache, false);  // of a finished build
  } else if (q.rank == 0 && !q.cache.empty() && cache_exists(q.cache)) {
    if (rejected.empty()) rejected = "another rank could not read its rows from " + q.cache;
    q.info["cache_rejected"] = rejected;
  }
  return loaded;
}

/// What a stage that may not build says when the cache does not hold its rows.
[[noreturn]] void refuse_without_build(const std::string& cache, const std::string& rejected) {
  if (cache.empty())
    throw std::runtime_error(
        "[output] transitions_cache = none: this stage needs the transitions, and "
        "there is no cache to read them from (run the whole job, --stage all)");
  if (!rejected.empty())
    throw std::runtime_error("the transitions cache " + cache + " cannot be used (" + rejected +
                             "): run the build stage first (it builds the transitions again)");
  throw std::runtime_error("no transitions cache at " + cache + ": run the build stage first");
}

/// This process's share of the build, with progress and the checkpoint. A distributed build: every
/// rank finishes or stops its own share (Ctrl-C reaches every rank) before the ranks compare notes,
/// so that each rank's finished nodes are in its checkpoint whatever happened on the others, and
/// all ranks stop alike (AgreedStop).
Transitions build_share(const CacheRequest& q, BuildReport& report) {
  const RunOptions& opt = q.opt;
  detail::ProgressReporter progress(
      q.log,
      q.ranks == 1 ? "build"
                   : "build (rank " + std::to_string(q.rank) + " of " + std::to_string(q.ranks) + ")",
      opt.progress_bar, opt.verbosity);
  BuildOptions bo;
  bo.threads = opt.threads;
  bo.first_node = q.ranges[q.rank];
  bo.end_node = q.ranges[q.rank + 1];
  bo.progress = [&](std::int64_t done, std::int64_t total) {
    const std::int64_t resumed = report.resumed_nodes * q.recipe.columns;  // set before the first call
    progress.update(static_cast<double>(done - resumed), static_cast<double>(total - resumed), "steps");
    return !(opt.interrupted && opt.interrupted());
  };
  bo.checkpoint_path = q.checkpoint;
  bo.checkpoint_interval = opt.checkpoint_interval;
  bo.after_chunk = opt.after_build_chunk;
  bo.remove_checkpoint = false;
  bo.log = [&](const std::string& m) {
    if (q.verbose()) q.log << "transitions: " << m << "\n";
  };
  bo.report = &report;
  enum BuildStatus { kBuilt = 0, kCancelled = 1, kInvalid = 2, kFailed = 3 };
  int status = kBuilt;
  std::string error_text;
  Transitions T;
  try {
    T = q.recipe.build(bo);
  } catch (const BuildCancelled&) {
    status = kCancelled;
  } catch (const std::invalid_argument& e) {
    if (!q.group) throw;
    status = kInvalid;
    error_text = e.what();
  } catch (const std::exception& e) {
    if (!q.group) throw;
    status = kFailed;
    error_text = e.what();
  }
  progress.done();
  const int worst = q.group ? q.group->max_over_ranks(status) : status;
  if (worst == kBuilt) return T;
  const std::string saved =
      report.checkpoint_nodes > 0
          ? std::to_string(report.checkpoint_nodes) + " of " + std::to_string(bo.end_node - bo.first_node) +
                " nodes are saved in the checkpoint " + q.checkpoint + " (the next run resumes from it)"
          : std::string("nothing was saved");
  if (!q.group) throw RunInterrupted("interrupted during the transition build; " + saved);
  const std::string what = status == kCancelled ? "interrupted during the transition build"
                           : status != kBuilt   ? "the transition build failed: " + error_text
                                                : "stopped: another rank was interrupted or failed";
  throw AgreedStop(worst == kCancelled ? 130 : worst == kInvalid ? 2 : 1, what + "; " + saved);
}

/// The build's report in `info` (in a distributed run summed over the ranks, on rank 0).
void record_build(const CacheRequest& q, const BuildReport& report, int num_actions, double build_secs) {
  json& info = q.info;
  info["source"] = report.resumed_nodes > 0 ? "resumed" : "built";
  info["built_nodes"] = report.built_nodes;
  info["resumed_nodes"] = report.resumed_nodes;
  if (report.exceptions > 0) info["exceptions"] = report.exceptions;
  if (report.first_failure_row >= 0)
    info["first_integrator_failure"] = {{"node", report.first_failure_row / num_actions},
                                        {"action", report.first_failure_row % num_actions},
                                        {"message", report.first_failure_message}};
  if (!report.checkpoint.empty()) info["checkpoint"] = report.checkpoint;
  if (q.group) gather_rank_reports(*q.group, q.ranges, report, num_actions, build_secs, info);
  if (!q.group) info["build_seconds"] = build_secs;  // distributed: the slowest rank's (gather_rank_reports)
  if (q.rank == 0) {
    if (info["resumed_nodes"].get<std::int64_t>() > 0) info["source"] = "resumed";
    info["steps_per_second"] = static_cast<double>(info["built_nodes"].get<std::int64_t>()) * num_actions /
                               info["build_seconds"].get<double>();
  }
}

/// Writes the built rows to the cache, then removes every checkpoint and stale shard (collective).
void write_cache(const CacheRequest& q, const Transitions& T) {
  const auto t_save = std::chrono::steady_clock::now();
  const std::vector<std::string> shards = save_cache(T, q.cache, q.group, q.ranges);
  if (q.rank == 0) {
    q.info["cache"] = q.cache;
    q.info["save_seconds"] = detail::seconds_since(t_save);
    if (!shards.empty()) q.info["shards"] = shards;
  }
  // Every checkpoint goes once the cache holds the work (rank 0 says when).
  if (q.group) q.group->broadcast(true);
  std::error_code ec;
  fs::remove(q.checkpoint, ec);
  if (q.rank == 0) remove_stale_files(q.cache, true, shards);
}
}  // namespace

Transitions obtain_transitions(const TransitionsRecipe& recipe, const std::string& cache,
                               const RunOptions& opt, std::ostream& log, json& info, bool may_build,
                               RowsPlace place) {
  const CacheRequest q(recipe, cache, opt, log, info);
  const bool blocks = q.group && place == RowsPlace::kRanks;  // every rank keeps its own
  require_memory_for_rows(q, place);
  Transitions T;
  std::string rejected;
  if (load_from_cache(q, blocks, T, rejected)) return T;
  T = Transitions{};
  if (!may_build) refuse_without_build(cache, rejected);
  if (q.rank == 0 && q.verbose() && !rejected.empty())
    log << "transitions: cache not used (" << rejected << "), rebuilding\n";
  if (!cache.empty()) require_space_for_build(cache, q.checkpoint, recipe, q.ranges, q.group);
  BuildReport report;
  const auto t0 = std::chrono::steady_clock::now();
  T = build_share(q, report);
  record_build(q, report, T.num_actions, detail::seconds_since(t0));
  if (!cache.empty()) write_cache(q, T);
  if (q.group && place == RowsPlace::kRoot) {
    const auto t_gather = std::chrono::steady_clock::now();
    T = q.group->gather_rows(std::move(T), q.ranges);
    if (q.rank == 0) info["gather_seconds"] = detail::seconds_since(t_gather);
  }
  return T;
}

}  // namespace cgopt
