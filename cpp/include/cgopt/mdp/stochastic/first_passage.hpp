#pragma once
/// @file
/// First passage to the fall of a substochastic step-to-step chain Q (Q[s, s'] the probability that
/// a step from node s lands on s'; 1 - sum_s' Q[s, s'] that it falls). Byl & Tedrake, "Metastable
/// Walking Machines" (IJRR 2009); docs/metastability.md.
///
/// - Per-state MFPT m: expected steps until the fall, the falling step counted: (I - gamma Q) m = 1
///   (a sparse LU solve; gamma < 1 discounts the steps).
/// - lambda_2: the Perron root of Q, the chain's second eigenvalue (its first, 1, is the fall
///   state's); its left eigenvector is the quasi-stationary distribution (QSD). A walker that has
///   mixed falls with probability 1 - lambda_2 per step: MFPT = 1 / (1 - lambda_2) = qsd . m.
///   Found by inverse iteration on I - Q^T, which converges at the rate (1 - lambda_2) / |1 - mu|
///   over the other eigenvalues mu: fastest exactly when the MFPT is long.
/// - |lambda_3|: the modulus of the next eigenvalue, the growth rate of power iteration on Q
///   restricted to {x : qsd . x = 0} (invariant under Q, holding every eigenvector but the Perron
///   one); the mixing time 1 / ln(lambda_2 / |lambda_3|) is the e-folding time of a walk's memory
///   of where it started.
///
/// Errors: std::invalid_argument for a bad Q or gamma, std::domain_error (Python: ValueError) where
/// some nodes never fall, std::runtime_error where an iteration does not converge.
/// An MFPT near 1 / (n epsilon) is limited by rounding: a set of nodes whose rows sum to 1 within
/// rounding is a set that never falls, as far as float64 can tell.

#include <string>
#include <vector>

#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"

namespace cgopt {

/// How the linear systems (I - gamma Q) m = 1 and the inverse iteration's are solved: Eigen's sparse
/// LU (the default, the compass gait's; exact to rounding, but its fill-in grows with how far apart
/// a row's successors lie: a 1-D chain of 10^4 nodes whose steps reach across the mesh fills it
/// almost densely, ~100 s), or Krylov solvers (BiCGSTAB, then restarted GMRES where it stalls;
/// diagonal preconditioner), whose answer is accepted at a true relative residual <= 1e-8 (a
/// fraction of a second there: the eigenvalues of I - Q other than 1 - lambda_2 lie near 1 when
/// the chain mixes fast), else std::runtime_error. Tested to agree with the LU to 1e-7 on the
/// rimless wheel's chains.
enum class ChainSolver { kSparseLU, kIterative };
template <>
struct EnumNames<ChainSolver> {
  static constexpr std::pair<ChainSolver, const char*> kNames[] = {{ChainSolver::kSparseLU, "sparse_lu"},
                                                                   {ChainSolver::kIterative, "iterative"}};
};

/// Throws std::invalid_argument unless Q is square with entries >= 0 and rows summing to <= 1.
void validate_chain(const SparseChain& Q);

/// (I - gamma Q) m = 1. Throws std::invalid_argument for a bad Q or gamma outside (0, 1], and
/// std::domain_error naming "never fall" if I - gamma Q is singular or m is not finite and >= 1.
std::vector<double> mfpt_per_state(const SparseChain& Q, double gamma = 1.0,
                                   ChainSolver solver = ChainSolver::kSparseLU);

/// (I - gamma Q) v = r: the expected (at gamma < 1 discounted) sum of per-node rewards r earned
/// until the fall, from every node, each node's reward counted at every visit; mfpt_per_state is
/// r = 1. Throws as mfpt_per_state for a bad Q or gamma, std::invalid_argument for r not of Q's size
/// or not finite, and std::domain_error naming "never fall" if I - gamma Q is singular or v is not
/// finite.
std::vector<double> chain_values(const SparseChain& Q, const std::vector<double>& reward, double gamma = 1.0,
                                 ChainSolver solver = ChainSolver::kSparseLU);

/// Expected visits of each node before the fall, for a walk started from the distribution
/// `start` over the nodes (the step-0 visit counted): nu = start (I - gamma Q)^-1, i.e.
/// (I - gamma Q^T) nu = start; sum(nu) is the MFPT from `start` (at gamma = 1). Munos & Moore's
/// influence of a node (chain_refinement.hpp). Throws as mfpt_per_state, and std::invalid_argument
/// unless start has Q's size with entries >= 0.
std::vector<double> expected_visits(const SparseChain& Q, const std::vector<double>& start,
                                    double gamma = 1.0, ChainSolver solver = ChainSolver::kSparseLU);

struct ChainSpectrum {
  double lambda2 = 0.0;     ///< the Perron root of Q
  double lambda3 = 0.0;     ///< modulus of the next eigenvalue (0 if none)
  std::vector<double> qsd;  ///< quasi-stationary distribution (>= 0, sums to 1)
  double residual = 0.0;    ///< || qsd Q - lambda2 qsd ||_1 of the returned qsd
  int iterations = 0;       ///< inverse iterations for lambda_2

  /// 1 / (1 - lambda_2): steps to the fall from the QSD (infinite if lambda_2 >= 1).
  double mfpt() const;
  /// 1 / ln(lambda_2 / |lambda_3|) steps (0 if |lambda_3| = 0, infinite if >= lambda_2).
  double mixing_time() const;
};

/// lambda_2, |lambda_3| and the QSD of Q (validate_chain). The inverse iteration stops at residual
/// <= tolerance, or where rounding stops it from falling further; it throws std::runtime_error if
/// that floor is above sqrt(tolerance).
ChainSpectrum chain_spectrum(const SparseChain& Q, double tolerance = 1e-12,
                             ChainSolver solver = ChainSolver::kSparseLU);

/// A chain's first-passage analysis: per-node MFPT (at `gamma`), spectrum and one-step fall
/// probability, and what they give together.
struct ChainAnalysis {
  std::vector<double> mfpt;  ///< per node [steps]
  ChainSpectrum spectrum;
  std::vector<double> fall;  ///< per node: 1 - row sum, clamped to [0, 1]
  double gamma = 1.0;        ///< the discount mfpt was computed at

  double mfpt_qsd() const;              ///< qsd . m (= spectrum.mfpt() at gamma = 1)
  double mfpt_max() const;              ///< max over nodes of m
  double fall_probability_qsd() const;  ///< qsd . fall (= 1 - lambda_2)
};

/// mfpt_per_state, chain_spectrum and the fall probabilities of Q.
ChainAnalysis analyse_chain(const SparseChain& Q, double gamma = 1.0,
                            ChainSolver solver = ChainSolver::kSparseLU);

/// analyse_chain at gamma = 1 with the fallbacks a job needs: where a set of nodes never falls
/// (std::domain_error) at `fallback_gamma` instead; where the iterative solver does not converge
/// (std::runtime_error) with the sparse LU, `solver` then set to kSparseLU and `note` (if given)
/// told why. Other errors propagate.
ChainAnalysis analyse_chain_or_fall_back(const SparseChain& Q, ChainSolver& solver, double fallback_gamma,
                                         std::string* note = nullptr);

}  // namespace cgopt
