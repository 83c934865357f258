#pragma once
/// @file
/// Builds the MDP's transitions: for every mesh node and action, one simulated step.
///
/// OpenMP over nodes (dynamic schedule), one StepSimulator (so one integrator) per thread. Every
/// row depends only on its node and action, so the result is identical for any number of threads.
/// The swing up to the PD gate does not depend on alpha_des: it is integrated once per node and
/// impulse (StepSimulator::begin) and continued for each alpha_des (StepSimulator::finish).
///
/// How nodes that no heel strike can produce are treated: a node is a post-collision state with
/// both toes on the ground; with impulse P = 0 its step is simulated from it as it is. With P > 0
/// the toe-off is applied to the rewound pre-collision state, and a node whose leading toe then
/// moves away from the ground is a fall (airborne) for that impulse. Nodes whose toes cannot both
/// touch the ground (farther apart than two legs) are falls for every action (kInvalidNode).
///
/// Faults: a step the integrator cannot finish is a kIntegratorFailure row (never an abort), and
/// so is a step whose simulation throws (counted in BuildReport::exceptions); nothing thrown inside
/// the parallel loop escapes it. The report names the lowest such row and its message.
///
/// Checkpoints (BuildOptions::checkpoint_path, see build_checkpoint.hpp): nodes are built in
/// chunks of kBuildChunkNodes; every checkpoint_interval seconds, when the build is cancelled and
/// when it ends, the chunks finished since the last write are appended to the checkpoint. A build
/// that finds a checkpoint of the same identity builds only the nodes it lacks; rows depend only
/// on their node and action, so a resumed build is bit-identical to an uninterrupted one.
///
/// Inside (cpp/src): a node's rows are transition_rows.hpp, the chunks, threads, checkpoint writes
/// and progress around them chunked_build.hpp.

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "cgopt/action_set.hpp"
#include "cgopt/mesh.hpp"
#include "cgopt/model_params.hpp"
#include "cgopt/step_simulator.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/transitions.hpp"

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

struct BuildOptions {
  int threads = 0;  ///< 0: OpenMP's default (at most 1024)
  /// Called from the calling thread about every `progress_interval` seconds with (rows done,
  /// rows total); return false to stop the build (BuildCancelled is thrown after the checkpoint,
  /// if any, has been written). An exception it throws stops the build and is rethrown.
  std::function<bool(std::int64_t, std::int64_t)> progress;
  double progress_interval = 0.5;  ///< [s]
  /// Checkpoint file ("" for none): resumed from if it matches, appended to while building.
  std::string checkpoint_path;
  double checkpoint_interval = 30.0;  ///< [s] between checkpoint writes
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

/// Canonical text naming everything a set of transitions depends on (stored in their files).
std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& simulator,
                                 const MeshSpec& mesh, const ActionSet& actions);

Transitions build_transitions(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                              const SimulatorParams& simulator, const MeshSpec& mesh,
                              const ActionSet& actions, const BuildOptions& options = {});

/// Number of rows per outcome code (index: StepFailure code, kLeftMesh, kInvalidNode; size 256).
std::vector<std::int64_t> outcome_counts(const Transitions& transitions);

}  // namespace cgopt
