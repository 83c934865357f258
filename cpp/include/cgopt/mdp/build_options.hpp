#pragma once
/// @file
/// What a transition build is asked to do and what it reports besides its rows: threads,
/// progress and cancellation, the checkpoint, the node range of a distributed build
/// (transition_builder.hpp and stochastic_transitions.hpp take them; build_checkpoint.hpp is the
/// checkpoint's file).

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

namespace cgopt {

/// Thrown when the progress callback asks to stop (after the checkpoint, if any, is written).
class BuildCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Nodes per unit of work (and per checkpoint record).
inline constexpr std::int64_t kBuildChunkNodes = 16;

/// What a build did besides its rows.
struct BuildReport {
  std::int64_t resumed_nodes = 0;       ///< nodes taken from the checkpoint
  std::int64_t built_nodes = 0;         ///< nodes simulated by this call
  std::int64_t checkpoint_records = 0;  ///< records appended to the checkpoint by this call
  std::int64_t checkpoint_nodes = 0;    ///< nodes the checkpoint holds when the call returns or throws
  std::string checkpoint;               ///< what happened to the checkpoint ("" if none was asked)
  std::int64_t exceptions = 0;          ///< (node, impulse) pairs whose simulation threw
  std::int64_t first_failure_row =
      -1;  ///< lowest row (node * actions + action) built here that failed in the integrator
  std::string first_failure_message;  ///< its message
};

/// The most OpenMP threads a build takes (cg_solve -j, BuildOptions::threads).
inline constexpr int kMaxThreads = 1024;

struct BuildOptions {
  int threads = 0;  ///< 0: OpenMP's default (at most kMaxThreads)
  /// Called from the calling thread about every `progress_interval` seconds with (rows done,
  /// rows total); return false to stop the build (BuildCancelled is thrown after the checkpoint,
  /// if any, has been written). An exception it throws stops the build and is rethrown.
  std::function<bool(std::int64_t, std::int64_t)> progress;
  double progress_interval = 0.5;  ///< [s]
  /// Checkpoint file ("" for none): resumed from if it matches, appended to while building.
  std::string checkpoint_path;
  double checkpoint_interval = 30.0;  ///< [s] between checkpoint writes
  /// [s] before the first checkpoint write; the intervals then double up to checkpoint_interval
  /// (writes at 1, 3, 7, 15, 31, 61, ... s by default), so that a kill early in a long build keeps
  /// most of the work done (all rows are written once either way: only the number of writes grows).
  double first_checkpoint_interval = 1.0;
  /// Delete the checkpoint when the build completes. The pipeline keeps it until the cache file
  /// is written, so that no moment exists at which neither holds the work.
  bool remove_checkpoint = true;
  /// Messages about the checkpoint, from the calling thread (optional).
  std::function<void(const std::string&)> log;
  /// Called from the calling thread after each chunk it finishes (after the progress callback and
  /// the checkpoint write, if due) with the nodes this build has finished so far (on every thread)
  /// and the checkpoint records it has appended; return false to stop the build as the progress
  /// callback does. It lets a caller act at a known point of a build: cg_solve's test hold
  /// (CGOPT_TEST_HOLD_BUILD, docs/cg_solve.md) waits in it for a signal. Optional.
  std::function<bool(std::int64_t nodes_built, std::int64_t checkpoint_records)> after_chunk;
  BuildReport* report = nullptr;  ///< filled in if given
  /// Build only the nodes [first_node, end_node) (end_node -1: to the last node); the other rows
  /// stay falls. One process's share of a distributed build (process_group.hpp). Each end must be
  /// a multiple of kBuildChunkNodes or the node count, so that the range is whole chunks (and
  /// checkpoint records); else std::invalid_argument.
  std::int64_t first_node = 0;
  std::int64_t end_node = -1;
};

}  // namespace cgopt
