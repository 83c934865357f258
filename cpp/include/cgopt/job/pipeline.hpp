#pragma once
/// @file
/// The whole job behind cg_solve, stage by stage, writing a run folder:
///   build     transitions for the configured model, terrain, mesh and actions (or reuse the cache
///             file when its identity matches; a cache that does not match, or is corrupted, is
///             rebuilt, never loaded). With a cache configured, the build keeps a checkpoint
///             "<cache>.partial" (build_checkpoint.hpp): an interrupted or killed build resumes
///             from it; it is deleted once the cache is written.
///   solve     value iteration -> value.npy, policy.npy, walking.npy, residuals.npy (with
///             method = petsc over every rank of a distributed run)
///   simulate  the configured trial -> steps.csv
/// Every run writes config.resolved.ini and summary.json (metrics, timings, versions). All files
/// are written atomically (temporary name + rename).
/// Each stage is one function in a file of its own (cpp/src/job/pipeline_stages.hpp lists them); the
/// scan is scan.cpp.

#include <functional>
#include <iosfwd>
#include <memory>
#include <string>

#include "cgopt/job/config.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/parallel/process_group.hpp"

namespace cgopt {

struct RunOptions {
  std::string output_dir;  ///< the run folder
  bool build = true, solve = true, simulate = true;
  int threads = 0;                    ///< 0: OpenMP's default
  int verbosity = 1;                  ///< 0 quiet, 1 progress and summary, 2 every trial step
  bool progress_bar = false;          ///< a redrawn bar (terminal) instead of periodic lines
  std::function<bool()> interrupted;  ///< polled during long work; true stops the run
  double checkpoint_interval = 30.0;  ///< [s] between writes of the build checkpoint
  /// Passed to the transition build as BuildOptions::after_chunk (this process's share of it).
  std::function<bool(std::int64_t nodes_built, std::int64_t checkpoint_records)> after_build_chunk;
  /// The processes of a distributed run (cg_solve under mpirun; null: this one). Every rank calls
  /// run_pipeline; each builds its share of the transitions (with its own checkpoint
  /// "<cache>.partial.<rank>of<R>") and writes its shard of the cache, rank 0 the manifest; rank 0
  /// alone writes the run folder and runs the later stages (the other ranks return after the build,
  /// or after a PETSc solve, with ""), gathering every row first for an in-process solver. The
  /// scan is one process.
  std::shared_ptr<const ProcessGroup> processes;
  /// The solver of [solver] method = petsc (set by cg_solve built with PETSc, petsc_solver.hpp;
  /// empty: that method is refused before the build). Every rank calls it with its own rows (the
  /// node range of partition_nodes it built or read from the cache) and takes part in the solve;
  /// rank 0 alone gets the values and the policy, and runs the later stages.
  std::function<Solution(const RowSpan&, const SolverParams&)> petsc_solver;

  /// The stages to run: "all", "build", "solve" or "simulate" (the scan is run_scan); throws
  /// std::invalid_argument naming the allowed values.
  void select_stages(const std::string& stage);
};

/// Thrown when `interrupted` stopped the run (nothing half-written is left behind; a build's
/// finished nodes are in its checkpoint).
class RunInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The terrain scan ([scan] section): bisection on the terrain's scale for the largest scale at
/// which the solved policy, started from the node of largest value, walks the whole trial. Scale 0
/// is probed first (if it fails, the answer is 0), then [scan] max_scale, then `iterations`
/// halvings. Each probe is a full run (build, solve, simulate) in <dir>/scan/scale_<s>/; scan.csv
/// and scan.json in <dir> list every probe with the terrain's statistics. Returns scan.json's text.
std::string run_scan(const Config& config, const RunOptions& options, std::ostream& log);

/// Runs the stages; returns the summary JSON text that it also writes to summary.json ("" on a
/// rank other than 0 of a distributed run).
std::string run_pipeline(const Config& config, const RunOptions& options, std::ostream& log);

}  // namespace cgopt
