#pragma once
/// @file
/// Solving the step-to-step MDP: maximise the expected discounted distance walked,
///   J(s) = max_a [ r(s, a) + gamma sum_k w_k J(s'_k) ],  J(fall) = 0,
/// with the barycentric weights w as transition probabilities (paper, Section II-B: the cost is
/// minus the distance of each successful step, zero forever once fallen).
///
/// Methods (all stop when the Bellman residual max_s |(T J)(s) - J(s)| <= tol, or at max_iterations
/// greedy sweeps; the residual of every greedy sweep is kept):
///  - kJacobi: value iteration, each sweep from the previous values; parallel over nodes and
///    deterministic for any number of threads.
///  - kGaussSeidel: value iteration updating in place, which propagates values within a sweep;
///    parallel over node blocks, so the result depends (within tol) on the number of threads.
///  - kModifiedPolicyIteration (default): a greedy Jacobi sweep, then `evaluation_sweeps` sweeps that
///    evaluate the greedy policy (1/num_actions of the work each). Deterministic. Same fixed point.
/// Policy extraction: the greedy action of the final values; ties go to the lowest action index.
/// Error bound: max |J - J*| <= gamma / (1 - gamma) * residual.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cgopt/transitions.hpp"

namespace cgopt {

enum class SolverMethod { kJacobi, kGaussSeidel, kModifiedPolicyIteration };
SolverMethod solver_method_from_string(const std::string& name);  ///< jacobi | gauss_seidel | mpi
std::string to_string(SolverMethod method);

struct SolverParams {
  double gamma = 0.99;  ///< discount per step (horizon ~ 1/(1-gamma) = 100 steps, ~50 m)
  double tol = 1e-6;    ///< Bellman residual to stop at [m]
  int max_iterations = 5000;  ///< greedy sweeps
  SolverMethod method = SolverMethod::kModifiedPolicyIteration;
  int evaluation_sweeps = 20;  ///< policy-evaluation sweeps per greedy sweep (MPI)
  int threads = 0;             ///< 0: OpenMP's default
  /// Called after each greedy sweep with (iteration, residual); return false to stop.
  std::function<bool(int, double)> progress;
  void validate() const;
};

struct Solution {
  std::vector<double> value;       ///< J per node [m]
  std::vector<std::int32_t> policy;  ///< greedy action index per node
  std::vector<double> residuals;   ///< Bellman residual after each greedy sweep
  int iterations = 0;              ///< greedy sweeps done
  bool converged = false;
  double seconds = 0.0;
};

Solution value_iteration(const Transitions& transitions, const SolverParams& params = {});

/// Which successors of a row count for the walking set.
enum class WalkingRule {
  kMostLikely,     ///< the successor with the largest weight (the nearest-vertex dynamics)
  kAllSuccessors,  ///< every successor with weight > 0 (walking with certainty on the chain)
};

/// The nodes from which the walker keeps walking under `policy` on the discretized dynamics: the
/// largest set whose policy rows are not falls and whose counted successors all lie in it. With
/// kAllSuccessors this is empty on the paper's mesh: interpolation spreads some weight onto
/// nodes that fall from almost every cell. kMostLikely follows the dominant vertex.
std::vector<bool> walking_set(const Transitions& transitions, const std::vector<std::int32_t>& policy,
                              WalkingRule rule = WalkingRule::kMostLikely);

}  // namespace cgopt
