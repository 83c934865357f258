#pragma once
/// @file
/// The transitions cache: load-or-build by identity, the one implementation that cg_solve's build
/// stage and the Python studies (cgopt.obtain_transitions) share.
///
/// A cache file is used only if its identity (transitions_identity: everything the rows depend on,
/// cgopt's version included) matches exactly and it is intact; a mismatching, truncated or
/// corrupted file is rebuilt, never loaded. A build keeps a checkpoint "<cache>.partial"
/// (build_checkpoint.hpp; "<cache>.partial.<rank>of<R>" per rank of a distributed build), so an
/// interrupted or killed build resumes from it with a bit-identical result; it is deleted once the
/// cache is written (atomically: one file, or a shard per rank and a manifest). Before anything is
/// allocated or written, the rows must fit in memory (memory_budget.hpp) and the cache and its
/// checkpoint on the disk.

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

#include "cgopt/job/pipeline.hpp"
#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// What to build: the transitions' identity (the cache's key), its nodes and columns per node
/// (for the memory and disk checks and for messages), and the builder.
struct TransitionsRecipe {
  std::string identity;
  std::int64_t nodes = 0;
  int columns = 0;
  std::function<Transitions(const BuildOptions&)> build;
};

/// The recipe of a deterministic terrain's transitions (build_transitions). The arguments are
/// referenced, not copied: they must outlive the recipe.
TransitionsRecipe deterministic_recipe(const ModelParams& model, const ControlParams& control,
                                       const Terrain& terrain, const SimulatorParams& simulator,
                                       const MeshSpec& mesh, const ActionSet& actions);

/// Where a distributed run (RunOptions::processes) wants the rows. One process gets every row
/// either way.
enum class RowsPlace {
  kRoot,   ///< every row on rank 0, none elsewhere: in-process solvers and analyses
  kRanks,  ///< each rank its block (partition_nodes): a PETSc solve, or a build alone
};

/// The transitions of `recipe`: from the file `cache` when it matches, else built (only if
/// `may_build`; else std::runtime_error saying what to run) and written to `cache` ("" : no file
/// and no checkpoint). From `opt` it uses threads, verbosity, progress_bar, interrupted,
/// checkpoint_interval, after_build_chunk and processes. `info` gets where the rows came from
/// ("source": cache | built | resumed), timings, what a rejected cache was ("cache_rejected"),
/// and the build's report (cg_solve's summary.json "transitions"). Throws OutOfMemory,
/// FileWriteError (no room on the disk), RunInterrupted (the build was stopped; its finished nodes
/// are in the checkpoint) and, in a distributed run, AgreedStop on every rank alike.
Transitions obtain_transitions(const TransitionsRecipe& recipe, const std::string& cache,
                               const RunOptions& opt, std::ostream& log, nlohmann::json& info,
                               bool may_build = true, RowsPlace place = RowsPlace::kRoot);

}  // namespace cgopt
