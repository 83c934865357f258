#pragma once
/// @file
/// What a solved policy's chain predicts of its walks besides its value: the expected discounted
/// distance and positive actuator work from every node, and so the cost of transport a trial of
/// the policy should measure (docs/actuation.md, "Cost of transport").
///
/// Each node's policy row keeps its successors and weights from the transitions; its distance and
/// work come from the walker's own step under the policy's action (the walker measures the work:
/// a CompassGaitWalker whose control charges work, control_measuring_work). A row that falls, or
/// left the mesh, earns nothing, as in value iteration. Both sums are evaluations of the same
/// linear chain, so for objective = cost_of_transport the value is distance - work_weight * work /
/// (M g) exactly, to the evaluation's tolerance.
///
/// On stochastic terrain (stochastic_policy_ledger) each node's step is averaged over the chain's
/// terrain samples, and the sums run to the fall (gamma = 1): the expected distance and work of a
/// walk, whose ratio is what Monte Carlo walks of the policy measure pooled
/// (WalkSummary::cost_of_transport).

#include <cstdint>
#include <vector>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

struct PolicyLedger {
  std::vector<double> distance;    ///< per node: expected discounted distance [m]
  std::vector<double> work;        ///< per node: expected discounted positive actuator work [J]
  int sweeps = 0;                  ///< evaluation sweeps until the residual fell below tol (0: LU)
  std::int64_t stepped_nodes = 0;  ///< walker steps simulated: a node's policy step, per terrain sample
};

/// The discounted values v = r + gamma P v of per-node rewards r on a policy's chain (the
/// one-action rows of policy_rows; a fall row earns its reward and stops). Jacobi sweeps until
/// max |v_new - v| <= tol, over every node, or over `nodes` only if given (a set closed under the
/// chain's successors, as reachable_nodes returns; the other values stay 0). Throws
/// std::invalid_argument for a block that is not whole, rows that are not one action per node, a
/// reward per node of the wrong size, gamma outside (0, 1) or tol <= 0, and std::runtime_error
/// after max_sweeps.
std::vector<double> evaluate_chain(const Transitions& chain, const std::vector<double>& reward, double gamma,
                                   double tol, int* sweeps = nullptr, int max_sweeps = 1000000,
                                   const std::vector<std::int64_t>& nodes = {});

/// The nodes a chain reaches from `from` (themselves included) along successors of weight > 0,
/// in increasing order. Throws std::invalid_argument for a node out of range.
std::vector<std::int64_t> reachable_nodes(const Transitions& chain, const std::vector<std::int64_t>& from);

/// The ledger of `policy` (an action per node of the whole transitions T, built on `mesh` for the
/// deterministic `walker`, terrain sample 0): its distance and work per node, evaluated at discount
/// gamma to tol. With `from` given, only at the nodes the policy's chain reaches from them (the
/// rest 0): what a prediction at a state interpolated on `from` needs, at a fraction of the steps.
PolicyLedger policy_ledger(const Walker& walker, const Mesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol = 1e-9,
                           int threads = 0, const std::vector<std::int64_t>& from = {});
/// The same on a refined mesh: T built on `mesh`'s nodes (refine_mdp's transitions).
PolicyLedger policy_ledger(const Walker& walker, const VariableMesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol = 1e-9,
                           int threads = 0, const std::vector<std::int64_t>& from = {});

/// The ledger of a stochastic chain's `policy`: T the chain's sample rows, built for `walker` on
/// `mesh` with the samples T.terrain (build_walker_transitions; for the compass gait a
/// CompassGaitOnStochasticTerrain whose control measures the work), and mdp their merge
/// (merge_terrain_samples). Each node's distance and work are its policy step's, averaged over the
/// samples with their weights (a sample row that falls or leaves the mesh earns nothing), summed
/// along the policy's chain Q by (I - gamma Q) v = r (chain_values: gamma = 1 sums to the fall).
/// Throws std::invalid_argument for inputs of mismatched sizes or a bad policy, and as
/// chain_values.
PolicyLedger stochastic_policy_ledger(const Walker& walker, const Mesh& mesh, const StochasticTransitions& T,
                                      const StochasticMdp& mdp, const std::vector<std::int32_t>& policy,
                                      double gamma = 1.0, ChainSolver solver = ChainSolver::kSparseLU,
                                      int threads = 0);

/// The same control with each step's positive work measured: objective = cost_of_transport at its
/// work_weight, or at 0 (rewards unchanged) if it was distance.
ControlParams control_measuring_work(ControlParams control);

/// What the ledger predicts at a state interpolated with weights `b`: W / (M g D), the discounted
/// work per weight and distance (NaN where D <= 0).
struct LedgerPrediction {
  double distance = 0.0;           ///< [m]
  double work = 0.0;               ///< [J]
  double cost_of_transport = 0.0;  ///< work / (M g distance)
};
LedgerPrediction predict_at(const PolicyLedger& ledger, const Barycentric& b, const ModelParams& model);

}  // namespace cgopt
