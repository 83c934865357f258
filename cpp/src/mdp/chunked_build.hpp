#pragma once
/// @file
/// The machinery of a transition build around its rows (transition_builder.hpp describes the
/// behaviour): nodes in chunks of kBuildChunkNodes spread over OpenMP threads (dynamic schedule),
/// the checkpoint (resumed from, appended to every checkpoint_interval seconds and at the end),
/// progress reports and cancellation from the calling thread, and the first exception that
/// escapes a chunk. What a node's rows are is not its business: walker_rows.hpp.

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cgopt/mdp/build_checkpoint.hpp"
#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/transitions.hpp"

namespace cgopt::detail {

/// Sizes T for a build of `options`' node range (first_node, end_node) of an MDP of nodes x
/// columns: the rows of that range only, all falls. Throws std::invalid_argument unless the range
/// lies in [0, nodes) and is whole chunks.
void size_for_build(Transitions& T, std::int64_t nodes, int columns, const BuildOptions& options);

class ChunkedBuild {
 public:
  /// Opens the checkpoint options.checkpoint_path, if one is asked for (the rows it holds are
  /// copied into T, whose identity and shape must be set by size_for_build; a checkpoint that
  /// cannot be opened only costs the ability to resume), and lists the chunks of T's node range
  /// with a node still to build; progress and counts are of that range. Sets
  /// report.checkpoint and report.resumed_nodes (the report is kept by reference). Throws
  /// std::invalid_argument for options out of range (threads, intervals).
  ChunkedBuild(Transitions& T, const BuildOptions& options, BuildReport& report);
  ~ChunkedBuild();

  /// Calls build_node(thread, node) for every node still to build, on `threads` threads (thread
  /// in [0, threads)), then appends what is not yet in the checkpoint and sets the report's
  /// counts. Returns when every chunk is built, or after the progress callback or after_chunk
  /// asked to stop or a chunk threw (the other threads stop at their next chunk); nothing thrown
  /// escapes it.
  void run(int threads, const std::function<void(int, std::int64_t)>& build_node);

  /// Ends the build: rethrows what stopped it, throws BuildCancelled if it was asked to stop,
  /// else reports completion to the progress callback and removes the checkpoint if asked.
  void finish();

  /// The MDP's row number of the block's first row (its first node's first action).
  std::int64_t first_row() const { return first_ * T_.num_actions; }

 private:
  void say(const std::string& message) const;
  /// Appends the chunks finished since the last call (thread 0 only); a failed write stops the
  /// checkpoint writes, not the build.
  void write_finished();

  Transitions& T_;
  const BuildOptions& options_;
  BuildReport& report_;
  std::int64_t nodes_ = 0;
  std::int64_t first_ = 0, end_ = 0;  // the nodes to build: [first_, end_)
  std::unique_ptr<BuildCheckpoint> checkpoint_;
  std::atomic<bool> checkpointing_{false};  // false once a write failed
  std::vector<std::int64_t> todo_;          // chunks with a node still to build
  std::vector<std::int64_t> finished_;      // chunks built since the last checkpoint write
  std::string checkpoint_error_;
  std::int64_t records_ = 0, nodes_written_ = 0;
  bool cancelled_ = false;
  std::exception_ptr error_;  // the first exception that escaped a chunk
};

}  // namespace cgopt::detail
