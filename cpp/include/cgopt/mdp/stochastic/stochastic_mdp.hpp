#pragma once
/// @file
/// The stochastic MDP with its terrain samples merged, and its policies (docs/metastability.md).
///
/// StochasticTransitions (stochastic_transitions.hpp) hold K sample rows per (node, action); here
/// each (node, action) becomes one sparse row over the mesh nodes, sum_k w_k (sample row k) with
/// duplicate successors summed, plus the probability of the absorbing fall state and the expected
/// distance of the step. A policy's rows form the substochastic step-to-step chain Q whose first
/// passage to the fall first_passage.hpp analyses.
///
/// Policies: policy iteration on the merged rows (each evaluation a sparse LU solve of
/// (I - gamma Q_pi) v = r_pi), maximising the expected discounted distance (the paper's objective)
/// or the expected number of steps before the fall (reward 1 per step, the falling step included:
/// with gamma -> 1 the value is the policy's per-state MFPT). The deterministic value iteration
/// (value_iteration.hpp) works on 5-slot rows; merged rows have up to 5 K successors.

#include <cstdint>
#include <vector>

#include <Eigen/SparseCore>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"

namespace cgopt {

/// Row-major sparse matrix of probabilities (scipy's csr_matrix in Python).
using SparseChain = Eigen::SparseMatrix<double, Eigen::RowMajor>;

struct StochasticMdp {
  SparseChain P;                 ///< (nodes * actions) x nodes; row node * actions + action
  std::vector<double> fall;      ///< nodes * actions: probability of the absorbing fall state
  std::vector<double> distance;  ///< nodes * actions: expected reward of the step [m] (its distance, less
                                 ///< what objective = cost_of_transport charges for its work)
  std::int64_t num_nodes = 0;
  int num_actions = 0;
};

/// Merges the K sample rows of each (node, action). Each sample row's barycentric weights (float32
/// in the file) are renormalised to sum to 1 in double, so a row's probabilities and its fall
/// probability sum to 1 to rounding. Throws std::invalid_argument beyond 2^31 - 1 nonzeros.
StochasticMdp merge_terrain_samples(const StochasticTransitions& transitions);

/// Q: the rows of a policy (an action per node), the policy's substochastic chain over the nodes.
/// Throws std::invalid_argument for a policy of the wrong size or an action out of range.
SparseChain policy_chain(const StochasticMdp& mdp, const std::vector<std::int32_t>& policy);

enum class StochasticObjective { kDistance, kSteps };
template <>
struct EnumNames<StochasticObjective> {
  static constexpr std::pair<StochasticObjective, const char*> kNames[] = {
      {StochasticObjective::kDistance, "distance"}, {StochasticObjective::kSteps, "steps"}};
};

/// The discount of objective = steps in cg_solve: 1 - 1e-9 makes every evaluation solvable (a set
/// of nodes that never falls is worth 1e9 steps) and changes an MFPT m by a relative m 1e-9 at
/// most (< 1e-4 below 1e5 steps).
inline constexpr double kStepsDiscount = 1.0 - 1e-9;

struct StochasticPolicy {
  std::vector<std::int32_t> policy;  ///< an action per node
  std::vector<double> value;         ///< expected discounted distance [m], or steps
  int iterations = 0;                ///< policy evaluations
};

/// Policy iteration from `initial` (empty: the action of largest one-step reward). A node changes
/// action only if that improves its value by more than 1e-10 max(1, max |v|); ties keep the current
/// action, then go to the lowest index. Throws std::invalid_argument for gamma outside (0, 1] or a
/// bad initial policy, std::domain_error (Python: ValueError) if an evaluation is singular (nodes
/// that never fall at gamma = 1), std::runtime_error (RuntimeError) if there is no convergence in
/// max_iterations.
StochasticPolicy solve_stochastic_policy(const StochasticMdp& mdp, StochasticObjective objective,
                                         double gamma, const std::vector<std::int32_t>& initial = {},
                                         int max_iterations = 200);

}  // namespace cgopt
