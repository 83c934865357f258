#pragma once
/// @file
/// The stages of run_pipeline (pipeline.hpp), one function each, and the run folder they share.
/// Each stage writes its files into the run folder `dir` and its part of summary.json into
/// `summary`; `log` gets what RunOptions::verbosity asks for.

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cgopt/control/controllers.hpp"
#include "cgopt/core/file_lock.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/job/pipeline.hpp"
#include "cgopt/job/transitions_cache.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt::detail {

/// The path of the transitions cache ([output] transitions_cache: auto is <dir>/transitions.trn;
/// "" for none).
std::string transitions_cache_path(const Config& c, const std::filesystem::path& dir);

/// In a distributed run, throws AgreedStop(1) on every rank if any rank's `refused` is not empty:
/// with the rank's own message, or `elsewhere` on a rank that found nothing wrong (collective).
/// Nothing for one process (which throws its error itself).
void stop_alike_if_refused(const ProcessGroup* group, const std::string& refused,
                           const std::string& elsewhere);

/// A run folder being written, and the locks (file_lock.hpp) that keep other runs out of it until
/// the run ends.
struct RunFolder {
  std::filesystem::path dir;
  std::vector<std::unique_ptr<FileLock>> locks;
};

/// The run folder (RunOptions::output_dir, else the configuration's). First, before anything is
/// written, refuses (std::invalid_argument) a folder path that is a file and a transitions_cache
/// that is a folder or whose folder does not exist. Then creates the folder (every rank: each may
/// keep its checkpoint there) and, on rank 0 (or the one process): locks it (<dir>/run.lock) and,
/// if `uses_cache`, an explicit transitions_cache (<cache>.lock), for as long as the RunFolder
/// lives (another run holding either: LockHeld, in a distributed run AgreedStop(1) on every rank);
/// removes the temporary files that killed runs left there; writes config.resolved.ini with this
/// folder as its [output] dir, so that running it writes here again.
RunFolder prepare_run_folder(const Config& c, const RunOptions& opt, bool uses_cache = true);

/// Build: obtain_transitions (transitions_cache.hpp) with the configured cache. Returns the rows
/// `place` asks for. summary["transitions"]: where they came from, timings, size and outcome
/// counts of every row.
Transitions transitions_stage(const Config& c, const TransitionsRecipe& recipe, const RunOptions& opt,
                              const std::filesystem::path& dir, std::ostream& log, nlohmann::json& summary,
                              bool may_build, RowsPlace place);
/// The build stage for the configured deterministic terrain.
Transitions transitions_stage(const Config& c, const Terrain& terrain, const RunOptions& opt,
                              const std::filesystem::path& dir, std::ostream& log, nlohmann::json& summary,
                              bool may_build, RowsPlace place);

/// type = stochastic ([stochastic], docs/metastability.md): the stochastic build (through the build
/// stage); the policy (solve_stochastic_policy; controller = fixed: the [action]) and its
/// first-passage analysis -> value.npy, policy.npy (not for a fixed action), mfpt.npy, qsd.npy,
/// fall.npy, mfpt.json; the Monte Carlo walks of [walks] from [initial] -> walks.csv.
/// summary["transitions"], ["stochastic"], ["mfpt"], ["walks"]. With [mesh] refine the build and
/// the solve are one refinement (refine_walker_chain: no cache; under mpirun the ranks share its
/// steps; its checkpoint is refine.partial), which adds
/// mesh_splits.npy, mesh_nodes.npy and summary["refine"] (no value.npy, no summary["transitions"]),
/// and the walks look the policy up on the refined mesh.
void stochastic_stages(const Config& c, const RunOptions& opt, const std::filesystem::path& dir,
                       std::ostream& log, nlohmann::json& summary);
/// walker = rimless_wheel: the same stages for a Walker (walker_chain.hpp, walker_walks.hpp): its
/// chain on the 1-D mesh of [rimless_wheel] through the build stage, the policy (controller =
/// fixed: its one push) and the first-passage analysis with the MFPT at [initial] omega, the walks
/// of the closed-form map. The same files and summary entries as stochastic_stages.
void walker_stages(const Config& c, const RunOptions& opt, const std::filesystem::path& dir,
                   std::ostream& log, nlohmann::json& summary);

/// The solvers' progress (SolverParams::progress) of a run: each greedy sweep logged at -v, and
/// false (stop) once the run is interrupted.
std::function<bool(int, double)> solve_progress(const RunOptions& opt, std::ostream& log);

/// Solve: value iteration on T (any walker's transitions) -> value.npy, policy.npy, walking.npy,
/// residuals.npy; summary["solve"]. Returns the solution. With [solver] method = petsc in a
/// distributed run every rank calls it with its block (RowsPlace::kRanks) and the other ranks get
/// null after the solve; otherwise T holds every row.
std::shared_ptr<const Solution> solve_stage(const Config& c, const Transitions& T, const RunOptions& opt,
                                            const std::filesystem::path& dir, std::ostream& log,
                                            nlohmann::json& summary);
/// The solve stage's files and report of a solution on `walking` (its walking set, one entry per
/// node): value.npy, policy.npy, walking.npy, residuals.npy; summary["solve"].
void write_solution_files(const Config& c, const Solution& sol, const std::vector<bool>& walking,
                          const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                          nlohmann::json& summary);
/// The compass gait's policy table of a solution (the controllers' input): [mesh], [actions], and
/// the refined mesh the solution is of (null: the uniform [mesh]).
std::shared_ptr<PolicyTable> compass_gait_policy(const Config& c, const Solution& sol,
                                                 std::shared_ptr<const VariableMesh> refined = nullptr);

/// [mesh] refine on a deterministic terrain: the build and solve stages are one refinement
/// (refine_mdp, mdp_refinement.hpp: no cache; under mpirun the ranks share its steps; its checkpoint
/// refine.partial, saved on the way and when interrupted, is resumed by the next run) -> the solve
/// stage's files on the refined mesh (write_solution_files), the tree (write_tree_files) and
/// summary["refine"]. Returns the policy table on the tree (rank 0; null on the other ranks, which
/// write nothing).
std::shared_ptr<const PolicyTable> refined_mdp_stages(const Config& c, const Terrain& terrain,
                                                      const RunOptions& opt, const std::filesystem::path& dir,
                                                      std::ostream& log, nlohmann::json& summary);

/// A refined run's tree: mesh_splits.npy (the splits in order, rows box, dim:
/// VariableMesh::from_splits of the uniform mesh rebuilds it) and mesh_nodes.npy (each node's
/// mesh coordinates, (nodes, 4)).
void write_tree_files(const VariableMesh& mesh, const std::filesystem::path& dir);
/// The two kinds of run: a deterministic terrain's MDP and a stochastic terrain's chain.
enum class RunKind { kMdp, kChain };
/// What a run writes into its run folder (run_outputs.cpp): its trial's file (steps.csv; a chain's
/// walks.csv) and, unless it is a trial alone, its solve's (an MDP's value, policy, walking and
/// residuals; a chain's mfpt, qsd, fall and mfpt.json, with a solved policy its policy and, on the
/// uniform mesh, its value; on a refined mesh the tree, write_tree_files). A solve without the
/// simulate stage keeps the trial of an earlier run of its kind (the next simulate replaces it).
struct RunOutputs {
  RunKind kind = RunKind::kMdp;
  bool solve = true;     ///< the solve's files (false: a trial alone)
  bool refined = false;  ///< the solve is on a refined mesh
  bool policy = true;    ///< a chain's solved policy (false: the fixed action)
};
/// Removes from `dir` every run output that `run` does not write: an earlier run of the other kind
/// or on the other mesh left it (or, before a trial alone, any solve), and it would describe that
/// run beside this one.
void remove_other_runs_files(const std::filesystem::path& dir, const RunOutputs& run);

/// walker = rimless_wheel on a deterministic terrain (Config::walker_on_terrain): the build stage
/// of the walker's transitions (one sample of weight 1, walker_chain.hpp) on
/// Config::walker_terrain_mesh.
Transitions walker_transitions_stage(const Config& c, const Walker& walker, const RunOptions& opt,
                                     const std::filesystem::path& dir, std::ostream& log,
                                     nlohmann::json& summary, bool may_build, RowsPlace place);
/// Its simulate stage: run_walker_trial (walker_trial.hpp) from [initial] (x1, omega) with the
/// fixed action 0 or the solution's policy at the nearest node -> steps.csv (walker_trial_csv);
/// summary["trial"].
void walker_trial_stage(const Config& c, const Walker& walker, const std::shared_ptr<const Solution>& sol,
                        const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                        nlohmann::json& summary);

/// Where the configured trial starts: [initial], or the node of largest value (start = best_node)
/// of the uniform [mesh] or of the refined mesh `tree` the value is of.
MeshCoords trial_start(const Config& c, const std::vector<double>& value, const VariableMesh* tree = nullptr);
/// Predict: the solved policy's ledger (policy_ledger.hpp) at the trial's start -> summary["prediction"]
/// (the discounted distance and positive work, and their cost of transport, which the trial's
/// measured one is compared with). T holds every row, of the uniform [mesh] or of the refined
/// mesh `tree`.
void predict_stage(const Config& c, const Terrain& terrain, const Transitions& T, const Solution& sol,
                   const RunOptions& opt, std::ostream& log, nlohmann::json& summary,
                   const VariableMesh* tree = nullptr);

/// Simulate: the configured trial -> steps.csv; summary["trial"]. `table` is the solved policy
/// (null if the controller needs none and the trial starts from [initial]).
void simulate_stage(const Config& c, const Terrain& terrain, const std::shared_ptr<const PolicyTable>& table,
                    const RunOptions& opt, const std::filesystem::path& dir, std::ostream& log,
                    nlohmann::json& summary);

}  // namespace cgopt::detail
