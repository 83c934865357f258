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
///  - kPetsc: inexact policy iteration on PETSc, over the MPI ranks of cg_solve (petsc_solver.hpp):
///    a greedy Jacobi sweep, then the greedy policy's values from a Krylov solve of
///    (I - gamma P) J = r stopped at `krylov_rtol` times the Bellman residual. Not in this
///    function: cg_solve built with PETSc runs it; value_iteration() refuses it.
/// Policy extraction: the greedy action of the final values; ties go to the lowest action index.
/// Error bound: max |J - J*| <= gamma / (1 - gamma) * residual.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/transitions.hpp"

namespace cgopt {

enum class SolverMethod { kJacobi, kGaussSeidel, kModifiedPolicyIteration, kPetsc };
template <>
struct EnumNames<SolverMethod> {
  static constexpr std::pair<SolverMethod, const char*> kNames[] = {
      {SolverMethod::kJacobi, "jacobi"},
      {SolverMethod::kGaussSeidel, "gauss_seidel"},
      {SolverMethod::kModifiedPolicyIteration, "modified_pi"},
      {SolverMethod::kPetsc, "petsc"}};
};
/// "mpi", its name until it was renamed: easily read as the message-passing library cg_solve also
/// runs under.
template <>
struct EnumAliases<SolverMethod> {
  static constexpr std::pair<const char*, SolverMethod> kAliases[] = {
      {"mpi", SolverMethod::kModifiedPolicyIteration}};
};
inline SolverMethod solver_method_from_string(const std::string& name) {
  return enum_from_name<SolverMethod>(name);
}
inline std::string to_string(SolverMethod method) { return enum_name(method); }

struct SolverParams {
  double gamma = 0.99;  // horizon ~ 1/(1-gamma) = 100 steps, ~50 m
  double tol = 1e-6;
  int max_iterations = 5000;
  SolverMethod method = SolverMethod::kModifiedPolicyIteration;
  int evaluation_sweeps = 20;
  double krylov_rtol = 0.1;
  int threads = 0;
  /// Called after each greedy sweep with (iteration, residual); return false to stop.
  std::function<bool(int, double)> progress;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = SolverParams;
    visit(&P::gamma, Field{"gamma", "discount per step"}.strictly_between(0, 1));
    // A normal double: a subnormal tol (1e-320) is refused by range; a tiny normal one (1e-300)
    // means "never converged: run max_iterations sweeps", as the sweep benchmarks use it.
    visit(&P::tol,
          Field{"tol", "Bellman residual to stop at", "m"}.at_least(std::numeric_limits<double>::min()));
    visit(&P::method, Field{"method",
                            "value iteration (jacobi, gauss_seidel), modified policy iteration "
                            "(modified_pi) or PETSc (petsc, docs/mpi.md)"});
    visit(&P::max_iterations, Field{"max_iterations", "greedy sweeps at most"}.between(1, 10000000));
    visit(&P::evaluation_sweeps,
          Field{"evaluation_sweeps", "policy-evaluation sweeps per greedy sweep (modified_pi)"}.between(
              0, 100000));
    visit(&P::krylov_rtol, Field{"krylov_rtol",
                                 "petsc: each policy evaluation's Krylov solve stops when its residual is "
                                 "this fraction of the Bellman residual (2-norms; tol is on the max-norm)"}
                               .strictly_between(0, 1));
    visit(&P::threads, Field{"threads", "OpenMP threads (0: all cores)"}.between(0, 1024).not_in_config());
  }
  void validate() const { validate_fields(*this, "solver"); }
};

struct Solution {
  std::vector<double> value;          ///< J per node [m]
  std::vector<std::int32_t> policy;   ///< greedy action index per node
  std::vector<double> residuals;      ///< Bellman residual after each greedy sweep
  int iterations = 0;                 ///< greedy sweeps done
  std::int64_t evaluation_steps = 0;  ///< policy-evaluation sweeps (modified_pi) or Krylov iterations (petsc)
  bool converged = false;
  double seconds = 0.0;
};

Solution value_iteration(const Transitions& transitions, const SolverParams& params = {});

/// Which successors of a row count for the walking set.
enum class WalkingRule {
  kMostLikely,     ///< the successor with the largest weight (the nearest-vertex dynamics)
  kAllSuccessors,  ///< every successor with weight > 0 (walking with certainty on the chain)
};
template <>
struct EnumNames<WalkingRule> {
  static constexpr std::pair<WalkingRule, const char*> kNames[] = {
      {WalkingRule::kMostLikely, "most_likely"}, {WalkingRule::kAllSuccessors, "all_successors"}};
};

/// The nodes from which the walker keeps walking under `policy` on the discretized dynamics: the
/// largest set whose policy rows are not falls and whose counted successors all lie in it. With
/// kAllSuccessors this is empty on the paper's mesh: interpolation spreads some weight onto
/// nodes that fall from almost every cell. kMostLikely follows the dominant vertex.
std::vector<bool> walking_set(const Transitions& transitions, const std::vector<std::int32_t>& policy,
                              WalkingRule rule = WalkingRule::kMostLikely);

}  // namespace cgopt
