#pragma once
/// @file
/// Refinement of a walker's stochastic chain (walker_chain.hpp) on a variable-resolution mesh
/// (variable_mesh.hpp), after Munos & Moore ("Variable resolution discretization in optimal
/// control", 2002): split the leaf boxes where the chain's MFPT is least well represented and where
/// the probability flows, re-simulating only the rows of the nodes the splits add (landings.hpp).
///
/// The chain is the policy's: the only action of a walker with one, else the policy maximising
/// the expected steps before the fall (solve_stochastic_policy, objective steps, kStepsDiscount).
/// m is its per-node MFPT; the objective is m at the start state (interpolated on the mesh).
///
/// Scores of a leaf box b (ChainRefineCriterion):
/// - **influence** (Munos & Moore's): the expected number of steps from the start that land in b
///   before the fall, sum over nodes n, samples s of nu_n w_s [the policy's step from n on s lands
///   in b], with nu = the start's barycentric weights (I - Q)^-1, the chain's expected visits
///   (expected_visits, first_passage.hpp); the start's own interpolation counts one landing;
/// - **mfpt**: influence x |m_sim(c) - m_int(c)| at the box centre c, where m_int interpolates m
///   on b's corners and m_sim = 1 + sum_s w_s m_int(landing of c on s) (the policy's action at c
///   being the best for the steps objective) is what one simulated step from c says: the error
///   the interpolation makes at c, the estimate of b's contribution to the error of the MFPT;
/// - **fall**: influence x sum_s w_s [b's corners disagree on whether the step on s falls] x
///   m_int(c): where a sample's survival switches inside b the MFPT jumps by about w_s m, which no
///   interpolation between b's corners resolves;
/// - **mfpt_and_fall**: the larger of the two.
///
/// Each round splits leaves in decreasing score (along VariableMesh::coarsest_dim) until the
/// round has added growth x the nodes it began with or the budget is reached; leaves of score 0
/// are never split. Stopping rule: the node budget, the rounds, or an estimated relative error
/// (sum of the leaves' mfpt scores / m at the start) at most `tolerance`. With rounds = 0 the result is the
/// uniform chain, row for row the uniform build's (build_walker_transitions).
///
/// Over the processes of a distributed run (`sharing`, row_sharing.hpp), each process steps its
/// slice of each round's new nodes and of the scores' box centres; every process then holds every
/// row and runs the same analysis, scores and splits, checked to agree after each round's
/// analysis (the tree and the MFPT, refinement_fingerprint): the one-process result on every
/// process, bit for bit.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

namespace cgopt {

enum class ChainRefineCriterion { kMfpt, kFall, kMfptAndFall };
template <>
struct EnumNames<ChainRefineCriterion> {
  static constexpr std::pair<ChainRefineCriterion, const char*> kNames[] = {
      {ChainRefineCriterion::kMfpt, "mfpt"},
      {ChainRefineCriterion::kFall, "fall"},
      {ChainRefineCriterion::kMfptAndFall, "mfpt_and_fall"}};
};

/// One round: the chain on the mesh as it was, and what the round's splits did.
struct ChainRefineRound {
  std::int64_t nodes = 0, leaves = 0;  ///< of the mesh the round analysed
  double mfpt_start = 0.0;             ///< m interpolated at the start [steps]
  double mfpt_qsd = 0.0;               ///< 1 / (1 - lambda_2) [steps]
  /// sum of the leaves' mfpt scores / mfpt_start (NaN in a last round, which stops before scoring)
  double estimated_error = std::numeric_limits<double>::quiet_NaN();
  std::int64_t rows_simulated = 0;     ///< rows of new nodes stepped before this analysis
  std::int64_t rows_reweighted = 0;    ///< rows of existing nodes re-located without stepping
  std::int64_t rows_renormalised = 0;  ///< rows re-weighted off unreachable nodes (if asked)
  std::int64_t centre_steps = 0;       ///< steps from box centres for the scores
  std::int64_t splits = 0;             ///< boxes split after the analysis (0 in the last round)
  double seconds = 0.0;                ///< wall time of the round
};

struct RefinedChain;
struct ChainRefineCheckpoint;

struct ChainRefineParams {
  ChainRefineCriterion criterion = ChainRefineCriterion::kMfptAndFall;
  std::int64_t budget_nodes = 0;  ///< stop at this many nodes (0: four times the uniform mesh's)
  int rounds = 50;                ///< at most this many rounds of splits
  double growth = 0.25;           ///< a round adds at most this fraction of the nodes it began with
  double tolerance = 0.0;         ///< stop once the estimated relative error of m(start) is at most this
  WalkerPoint start{};            ///< the start state whose MFPT is the objective
  ChainSolver solver = ChainSolver::kIterative;
  int threads = 0;  ///< OpenMP threads (0: OpenMP's default)
  /// Nodes no step ends in (Walker::strike_produces) as no information in every row's
  /// interpolation, not as falls (unreachable_nodes.hpp); the scores' box centres keep them.
  bool unreachable_as_no_information = false;
  /// Called with each round's record once the round is over (its splits counted): progress reports.
  std::function<void(const ChainRefineRound&)> after_round;
  /// Polled after each round's analysis, except the last one's: true stops the refinement there,
  /// before that round scores or splits (stopped = "interrupted"). A round's build is not polled.
  std::function<bool()> interrupted;
  /// Called in each round once its new nodes are stepped, before its analysis, with the
  /// refinement's state (tree, rows, centre steps, finished rounds) and the round so far: what a
  /// checkpoint saves (refinement_checkpoint.hpp).
  std::function<void(const RefinedChain& state, const ChainRefineRound& round)> stepped;
  /// Go on from a checkpoint of this refinement (same walker, samples, mesh and parameters)
  /// instead of the uniform mesh; its state is moved from. Null: start afresh. Resumed, the
  /// refinement steps nothing again and ends with the uninterrupted one's tree, rows and analysis.
  ChainRefineCheckpoint* resume = nullptr;
  /// The processes that share the steps (above); null: this process steps every row.
  const RowSharing* sharing = nullptr;

  /// The keys of cg_solve's [mesh] section (docs/configuration.md); the criterion is [mesh] refine.
  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = ChainRefineParams;
    visit(&P::budget_nodes,
          Field{"refine_budget_nodes", "refine: stop at this many nodes (0: four times the uniform mesh's)"}
              .between(0, 2e9)
              .omitted_at_default());
    visit(&P::rounds, Field{"refine_rounds", "refine: at most this many rounds of splits"}
                          .between(0, 100000)
                          .omitted_at_default());
    visit(&P::growth, Field{"refine_growth", "refine: a round adds at most this fraction of its nodes"}
                          .above(0, 1000)
                          .omitted_at_default());
    visit(&P::tolerance,
          Field{"refine_tolerance",
                "refine (a stochastic chain): stop once the estimated relative error of the MFPT "
                "at [initial] is at most this (0: never)"}
              .non_negative()
              .omitted_at_default());
    visit(&P::unreachable_as_no_information,
          Field{"refine_unreachable",
                "refine (a stochastic chain): nodes no strike produces, as falls or as no information"}
              .words("fall", "no_information")
              .omitted_at_default());
    visit(&P::solver,
          Field{"refine_chain_solver",
                "refine (a stochastic chain): its linear solves, iterative (GMRES) or sparse_lu (fills in)"}
              .omitted_at_default());
  }
};

struct RefinedChain {
  VariableMesh mesh;
  Landings landings;
  StochasticTransitions transitions;
  std::vector<std::int32_t> policy;
  ChainAnalysis analysis;
  double mfpt_start = 0.0;
  std::vector<ChainRefineRound> rounds;  ///< one per analysis; the last is the result's
  std::string stopped;  ///< why it stopped: "budget", "rounds", "tolerance", "no score" or "interrupted"
  CentreSteps centres;  ///< the scores' steps from box centres
};

/// What a refinement resumes from: `state`'s tree, rows (landings), centre steps and finished
/// rounds (its transitions and analysis unused), and `round`, the round in progress, whose new
/// nodes are already stepped.
struct ChainRefineCheckpoint {
  RefinedChain state;
  ChainRefineRound round;
};

/// The leaves' scores (the criterion's, see above) and their influence, for the chain `chain` of
/// policy `policy` with per-node MFPT m and expected visits nu. Box centres are stepped once and
/// kept in `centres` (grown as needed); `centre_steps` counts the steps made (with `sharing`, by
/// every process: each steps its slice of the new centres).
struct LeafScores {
  std::vector<std::int32_t> leaf;
  std::vector<double> influence, mfpt, fall;
};
LeafScores score_leaves(const Walker& walker, const std::vector<TerrainSample>& samples,
                        const VariableMesh& mesh, const Landings& landings,
                        const std::vector<std::int32_t>& policy, const std::vector<double>& m,
                        const std::vector<double>& nu, const WalkerPoint& start, CentreSteps& centres,
                        std::int64_t& centre_steps, int threads = 0, const RowSharing* sharing = nullptr);

/// What a refinement's result depends on, as text (a checkpoint's identity): the uniform chain's
/// walker_transitions_identity (the walker, the samples, the mesh), the criterion, the [mesh]
/// refine_* parameters and the start (not the threads, nor the processes).
std::string chain_refinement_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                      const MeshSpec& spec, const ChainRefineParams& params);

/// Builds the chain on the uniform mesh `spec` and refines it (see above). Throws
/// std::invalid_argument for bad parameters (growth <= 0, budget below the uniform mesh's nodes,
/// a start outside the mesh, a checkpoint to resume of another mesh or whose rows do not cover its
/// tree) and what build_walker_transitions and analyse_chain throw.
RefinedChain refine_walker_chain(const Walker& walker, const std::vector<TerrainSample>& samples,
                                 const MeshSpec& spec, const ChainRefineParams& params);

}  // namespace cgopt
