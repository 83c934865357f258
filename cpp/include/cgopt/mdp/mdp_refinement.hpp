#pragma once
/// @file
/// Refinement of the compass gait's deterministic MDP (transition_builder.hpp) on a
/// variable-resolution mesh (variable_mesh.hpp), after Munos & Moore: value iteration on the
/// current tree's transitions (value_iteration.hpp, unchanged: it sees only Transitions), then
/// the leaf boxes to split are those whose corners
/// - **policy**: disagree on the greedy action (a decision boundary crosses the box), or
/// - **fall**: disagree on falling (some corners' greedy rows are falls, others not: the edge of
///   the walking set crosses the box);
/// `policy_and_fall` takes both. Marked boxes are split in decreasing spread of the value over
/// their corners (max - min; ties: the coarser box, then the lower id) along their coarsest
/// dimension, until the round has added `growth` x the nodes it began with or the node budget is
/// reached. Or, Munos & Moore's influence x variance,
/// - **value**: every leaf the greedy policy's chain visits from the `starts` is scored by its
///   influence (the discounted expected landings in it: the occupation of the chain from the
///   starts, each of weight 1, through the rows' stored landings) times the value's interpolation
///   error at its centre (|max over actions of the simulated step's reward + gamma V(landing) - V
///   interpolated at the centre|; a centre is stepped once, kept across rounds); leaves are split
///   in decreasing score. Only the nodes a round adds are simulated (build_landings); every other row is
/// re-located on the refined tree from its stored landing (landing_transitions). Stops at the
/// budget, after `rounds` rounds, or when no box is marked.
///
/// With rounds = 0 the result is the uniform build and its solution, bit for bit.
///
/// A refinement stopped in a round (interrupted, killed) resumes from its checkpoint
/// (refinement_checkpoint.hpp): the tree, every stepped row, the value criterion's centre steps and
/// the rounds so far, saved once the round's new nodes were stepped (the `stepped` hook). Resumed,
/// it steps nothing again and ends with the uninterrupted refinement's tree, rows, value and
/// policy, bit for bit (only the rounds' seconds differ).
///
/// Over the processes of a distributed run (`sharing`, row_sharing.hpp), each process steps its
/// slice of each round's new nodes and of the value criterion's centres, and every process then
/// holds every row; one process solves each round's MDP (`solver.progress` is polled there alone)
/// and shares the solution, and every process marks and splits from it. They are checked to agree
/// after each round's solve (the tree and the value, refinement_fingerprint). The result is the
/// one-process refinement's on every process, bit for bit.
///
/// A `solve` hook replaces that in-process solve by a distributed one (cg_solve's [solver]
/// method = petsc, parallel/petsc_solver.hpp): every process then takes part in each round's solve
/// and gets its solution, and the result depends on the number of processes as the solve does.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

enum class MdpRefineCriterion { kPolicy, kFall, kPolicyAndFall, kValue };
template <>
struct EnumNames<MdpRefineCriterion> {
  static constexpr std::pair<MdpRefineCriterion, const char*> kNames[] = {
      {MdpRefineCriterion::kPolicy, "policy"},
      {MdpRefineCriterion::kFall, "fall"},
      {MdpRefineCriterion::kPolicyAndFall, "policy_and_fall"},
      {MdpRefineCriterion::kValue, "value"}};
};

/// One round: the MDP on the mesh as it was, and what its splits did.
struct MdpRefineRound {
  std::int64_t nodes = 0, leaves = 0;
  std::int64_t rows_simulated = 0;   ///< rows of new nodes stepped before this solve
  std::int64_t rows_reweighted = 0;  ///< rows of existing nodes re-located without stepping
  std::int64_t marked = 0;           ///< leaf boxes the criterion marked
  std::int64_t splits = 0;           ///< boxes split after the solve
  std::int64_t centre_steps = 0;     ///< value: steps simulated from new leaves' centres for the scores
  int solver_iterations = 0;
  double seconds = 0.0;
};

struct RefinedMdp;
/// What a refinement resumes from: `state`'s tree, rows (landings), centre steps and finished
/// rounds (its transitions and solution unused), and `round`, the round in progress, whose new
/// nodes are already stepped (its rows simulated and re-weighted).
struct MdpRefineCheckpoint;

struct MdpRefineParams {
  MdpRefineCriterion criterion = MdpRefineCriterion::kPolicyAndFall;
  std::int64_t budget_nodes = 0;  ///< stop at this many nodes (0: twice the uniform mesh's)
  int rounds = 10;                ///< at most this many rounds of splits
  double growth = 0.25;           ///< a round adds at most this fraction of the nodes it began with
  int threads = 0;                ///< OpenMP threads of the builds (0: OpenMP's default)
  /// value: the states (mesh coordinates) whose occupation weights the leaves; needed (non-empty,
  /// inside the mesh) for it, unused by the other criteria.
  std::vector<WalkerPoint> starts;
  /// Called with each round's record once the round is over (its splits counted): progress reports.
  std::function<void(const MdpRefineRound&)> after_round;
  /// Polled after each round's solve, except the last one's: true stops the refinement there,
  /// before that round marks or splits (stopped = "interrupted"). A round's build is not polled.
  std::function<bool()> interrupted;
  /// Called in each round once its new nodes are stepped, before its solve, with the refinement's
  /// state (tree, rows, centre steps, finished rounds) and the round so far: what a checkpoint
  /// saves (write_refinement_checkpoint).
  std::function<void(const RefinedMdp& state, const MdpRefineRound& round)> stepped;
  /// Go on from a checkpoint of this refinement (same problem and parameters) instead of the
  /// uniform mesh; its state is moved from (the rows are not copied). Null: start afresh.
  MdpRefineCheckpoint* resume = nullptr;
  /// The processes that share the steps (above); null: this process steps every row.
  const RowSharing* sharing = nullptr;
  /// Each round's solve, if not value_iteration on the solving process (above): called on every
  /// process with the round's MDP, it returns the solution on every process (collective), or, if
  /// it was interrupted, an empty one on every process: the refinement then stops in that round
  /// (stopped = "interrupted").
  std::function<Solution(const Transitions&, const SolverParams&)> solve;
};

struct RefinedMdp {
  VariableMesh mesh;
  Landings landings;
  Transitions transitions;
  Solution solution;
  std::vector<MdpRefineRound> rounds;
  std::string stopped;  ///< "budget", "rounds", "no marked box" or "interrupted"
  CentreSteps centres;  ///< the value criterion's (empty for the others)
};

struct MdpRefineCheckpoint {
  RefinedMdp state;
  MdpRefineRound round;
};

/// The leaves a criterion marks and each one's score (the larger is split first): for policy,
/// fall and policy_and_fall the value spread over its corners, for value its influence x error.
struct MarkedLeaves {
  std::vector<std::int32_t> leaf;
  std::vector<double> score;
};
/// For policy, fall and policy_and_fall: the leaves whose corners disagree (per `criterion`)
/// under the solution's greedy policy, scored by the value spread over their corners.
MarkedLeaves mark_leaves(const VariableMesh& mesh, const Transitions& transitions, const Solution& solution,
                         MdpRefineCriterion criterion);

/// The greedy policy's discounted occupation from `starts` (each start's barycentric weights, one
/// in all per start inside the mesh): sum over k of gamma^k (P^T)^k d0 on the policy's rows,
/// summed until a sweep adds less than 1e-12 of the starts' mass (at most 100 000 sweeps).
std::vector<double> policy_occupation(const VariableMesh& mesh, const Transitions& transitions,
                                      const std::vector<std::int32_t>& policy, double gamma,
                                      const std::vector<WalkerPoint>& starts);

/// What a refinement's result depends on, as text (a checkpoint's identity): the uniform build's
/// transitions_identity, the criterion, budget, rounds and growth, the value criterion's starts, and
/// the solver's parameters (not its threads, nor the processes: an in-process solve's result
/// depends on neither; cg_solve adds a PETSc solve's ranks).
std::string mdp_refinement_identity(const ModelParams& model, const ControlParams& control,
                                    const Terrain& terrain, const SimulatorParams& simulator,
                                    const MeshSpec& spec, const ActionSet& actions,
                                    const SolverParams& solver, const MdpRefineParams& params);

/// Builds the MDP on the uniform mesh `spec` and refines it (above). Throws std::invalid_argument
/// for a budget below the uniform mesh's nodes, growth <= 0, rounds < 0, criterion value without a
/// start inside the mesh, a checkpoint to resume of another mesh or whose rows do not cover its
/// tree, and what build_transitions and value_iteration throw.
RefinedMdp refine_mdp(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                      const SimulatorParams& simulator, const MeshSpec& spec, const ActionSet& actions,
                      const SolverParams& solver, const MdpRefineParams& params);

}  // namespace cgopt
