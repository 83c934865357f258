#include "cgopt/mdp/stochastic/first_passage.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseLU>
#include <unsupported/Eigen/IterativeSolvers>

namespace cgopt {
namespace {
using ColMajor = Eigen::SparseMatrix<double>;
using LU = Eigen::SparseLU<ColMajor>;
/// Solves (sigma I - M) x = b: the factorised LU's solve, or the Krylov solvers'.
using Solve = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

/// sigma I - M.
ColMajor shifted(const ColMajor& M, double sigma) {
  ColMajor S(M.rows(), M.cols());
  S.setIdentity();
  return sigma * S - M;
}

/// ChainSolver::kIterative on S = sigma I - M: BiCGSTAB to a relative residual of 1e-13, and where
/// it breaks down or stalls, restarted GMRES (restart 200) to 1e-12; the answer is accepted only
/// if its true residual ||b - S x|| / ||b|| is at most 1e-8 (the tests compare it with the LU's),
/// else std::runtime_error naming `who`.
struct Krylov {
  Eigen::BiCGSTAB<ColMajor, Eigen::DiagonalPreconditioner<double>> bicgstab;
  Eigen::GMRES<ColMajor, Eigen::DiagonalPreconditioner<double>> gmres;
  const ColMajor* S = nullptr;
};
Solve krylov_solve(Krylov& k, const ColMajor& S, const char* who) {
  k.S = &S;
  k.bicgstab.setTolerance(1e-13);
  k.bicgstab.setMaxIterations(20000);
  k.bicgstab.compute(S);
  k.gmres.setTolerance(1e-12);
  k.gmres.setMaxIterations(20000);
  k.gmres.set_restart(200);
  k.gmres.compute(S);
  return [&k, who](const Eigen::VectorXd& b) {
    constexpr double kAccept = 1e-8;
    const auto residual = [&](const Eigen::VectorXd& x) { return (b - *k.S * x).norm() / b.norm(); };
    Eigen::VectorXd x = k.bicgstab.solve(b);
    if (k.bicgstab.info() == Eigen::Success && x.allFinite() && residual(x) <= kAccept) return x;
    x = k.gmres.solve(b);
    const double r = x.allFinite() ? residual(x) : std::numeric_limits<double>::infinity();
    if (!(r <= kAccept))
      throw std::runtime_error(std::string(who) +
                               ": the iterative solvers (BiCGSTAB, GMRES) stopped at relative " +
                               "residual " + std::to_string(r) + " (use the sparse LU)");
    return x;
  };
}

/// sigma I - M, factorised.
bool factorise(LU& lu, const ColMajor& M, double sigma) {
  ColMajor S(M.rows(), M.cols());
  S.setIdentity();
  S = sigma * S - M;
  lu.compute(S);
  return lu.info() == Eigen::Success;
}

/// The Perron vector of M (>= 0, sums to 1) by inverse iteration with the factorised sigma I - M;
/// returns the residual || M v - lambda v ||_1 of the returned v and sets lambda and the iteration
/// count. Stops at `tolerance`, or once 20 iterations in a row fail to lower the best residual by
/// 0.1 % (rounding's floor); the rate is (sigma - lambda) / |sigma - mu|, so rates up to 0.999 keep
/// going and 10 000 iterations reach 1e-12 for rates up to 0.997.
double inverse_iteration(const Solve& solve, const ColMajor& M, Eigen::VectorXd& v, double& lambda,
                         int& iterations, double tolerance) {
  const Eigen::Index n = M.rows();
  v = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n));
  Eigen::VectorXd best_v = v;
  double best = std::numeric_limits<double>::infinity(), best_lambda = 0.0;
  int stalled = 0;
  for (iterations = 1; iterations <= 10000; ++iterations) {
    Eigen::VectorXd w = solve(v);
    w = w.cwiseAbs();  // (sigma I - M)^-1 >= 0 for sigma > lambda_2: only rounding makes a sign
    const double sum = w.sum();
    if (!(sum > 0.0) || !std::isfinite(sum)) break;
    v = w / sum;
    const Eigen::VectorXd Mv = M * v;
    lambda = Mv.sum();
    const double residual = (Mv - lambda * v).lpNorm<1>();
    if (residual < 0.999 * best) {
      stalled = 0;
    } else if (++stalled >= 20) {
      break;
    }
    if (residual < best) best = residual, best_v = v, best_lambda = lambda;
    if (residual <= tolerance) break;
  }
  v = best_v;
  lambda = best_lambda;
  return best;
}

/// (I - M) x = b with `solver`; std::domain_error(never) where the LU finds I - M singular.
Eigen::VectorXd solve_identity_minus(const ColMajor& M, const Eigen::VectorXd& b, ChainSolver solver,
                                     const char* who, const char* never) {
  if (solver == ChainSolver::kIterative) {
    Krylov k;
    const ColMajor S = shifted(M, 1.0);
    return krylov_solve(k, S, who)(b);
  }
  LU lu;
  if (!factorise(lu, M, 1.0)) throw std::domain_error(never);
  Eigen::VectorXd x = lu.solve(b);
  if (lu.info() != Eigen::Success) throw std::domain_error(never);
  return x;
}

void check_gamma(double gamma, const char* who) {
  if (!(gamma > 0.0 && gamma <= 1.0))
    throw std::invalid_argument(std::string(who) + ": gamma must lie in (0, 1], got " +
                                std::to_string(gamma));
}
}  // namespace

void validate_chain(const SparseChain& Q) {
  if (Q.rows() != Q.cols())
    throw std::invalid_argument("chain: Q must be square, got " + std::to_string(Q.rows()) + " x " +
                                std::to_string(Q.cols()));
  for (Eigen::Index r = 0; r < Q.outerSize(); ++r) {
    double sum = 0.0;
    for (SparseChain::InnerIterator it(Q, r); it; ++it) {
      if (!(it.value() >= 0.0) || !std::isfinite(it.value()))
        throw std::invalid_argument("chain: Q has a negative or non-finite entry in row " +
                                    std::to_string(r));
      sum += it.value();
    }
    if (sum > 1.0 + 1e-9)
      throw std::invalid_argument("chain: row " + std::to_string(r) + " of Q sums to " + std::to_string(sum) +
                                  " > 1");
  }
}

namespace {
/// (I - gamma Q) v = b for `who`, after checking Q and gamma; std::domain_error naming "never fall"
/// where I - gamma Q is singular or v is not finite.
Eigen::VectorXd solve_chain(const SparseChain& Q, const Eigen::VectorXd& b, double gamma, ChainSolver solver,
                            const std::string& who) {
  validate_chain(Q);
  check_gamma(gamma, who.c_str());
  const ColMajor M = gamma * ColMajor(Q);
  const std::string never = who + ": I - Q is singular: some nodes never fall; use gamma < 1";
  Eigen::VectorXd v = solve_identity_minus(M, b, solver, who.c_str(), never.c_str());
  if (!v.allFinite()) throw std::domain_error(never);
  return v;
}
}  // namespace

std::vector<double> mfpt_per_state(const SparseChain& Q, double gamma, ChainSolver solver) {
  const Eigen::Index n = Q.rows();
  const Eigen::VectorXd m = solve_chain(Q, Eigen::VectorXd::Ones(n), gamma, solver, "mfpt");
  if (n > 0 && m.minCoeff() < 1.0 - 1e-9)
    throw std::domain_error("mfpt: I - Q is singular: some nodes never fall; use gamma < 1");
  return {m.data(), m.data() + n};
}

std::vector<double> chain_values(const SparseChain& Q, const std::vector<double>& reward, double gamma,
                                 ChainSolver solver) {
  const Eigen::Index n = Q.rows();
  if (static_cast<Eigen::Index>(reward.size()) != n)
    throw std::invalid_argument("chain_values: " + std::to_string(reward.size()) +
                                " rewards for a chain of " + std::to_string(n) + " nodes");
  bool zero = true;
  for (double r : reward) {
    if (!std::isfinite(r)) throw std::invalid_argument("chain_values: the rewards must be finite");
    zero = zero && r == 0.0;
  }
  // No reward, no value (and no relative residual for the Krylov solvers to test).
  if (zero) {
    validate_chain(Q);
    check_gamma(gamma, "chain_values");
    return std::vector<double>(reward.size(), 0.0);
  }
  const Eigen::VectorXd v =
      solve_chain(Q, Eigen::Map<const Eigen::VectorXd>(reward.data(), n), gamma, solver, "chain_values");
  return {v.data(), v.data() + n};
}

std::vector<double> expected_visits(const SparseChain& Q, const std::vector<double>& start, double gamma,
                                    ChainSolver solver) {
  validate_chain(Q);
  check_gamma(gamma, "expected_visits");
  const Eigen::Index n = Q.rows();
  if (static_cast<Eigen::Index>(start.size()) != n)
    throw std::invalid_argument("expected_visits: start has " + std::to_string(start.size()) +
                                " entries, Q " + std::to_string(n) + " nodes");
  for (double p : start)
    if (!(p >= 0.0) || !std::isfinite(p))
      throw std::invalid_argument("expected_visits: start must be finite and >= 0");
  const ColMajor M = gamma * ColMajor(Q.transpose());
  const char* never = "expected_visits: I - Q is singular: some nodes never fall; use gamma < 1";
  const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(start.data(), n);
  Eigen::VectorXd nu = solve_identity_minus(M, b, solver, "expected_visits", never);
  if (!nu.allFinite()) throw std::domain_error(never);
  nu = nu.cwiseMax(0.0);  // rounding's signs (the resolvent is >= 0)
  return {nu.data(), nu.data() + n};
}

double ChainSpectrum::mfpt() const {
  return lambda2 >= 1.0 ? std::numeric_limits<double>::infinity() : 1.0 / (1.0 - lambda2);
}

double ChainSpectrum::mixing_time() const {
  if (lambda3 <= 0.0) return 0.0;
  if (lambda3 >= lambda2) return std::numeric_limits<double>::infinity();
  return 1.0 / std::log(lambda2 / lambda3);
}

ChainSpectrum chain_spectrum(const SparseChain& Q, double tolerance, ChainSolver solver) {
  validate_chain(Q);
  ChainSpectrum out;
  const Eigen::Index n = Q.rows();
  if (n == 0) return out;
  const ColMajor Qc(Q);
  const ColMajor Qt(Q.transpose());
  // The shift: 1, or just above where lambda_2 = 1 makes I - Q singular (the LU); the Krylov solvers
  // take 1 + 1e-12, which bounds their condition number by ~1e12 where a set of nodes never falls.
  LU lu;
  Krylov k;
  ColMajor S;
  Solve solve;
  if (solver == ChainSolver::kIterative) {
    S = shifted(Qt, 1.0 + 1e-12);
    solve = krylov_solve(k, S, "chain_spectrum");
  } else {
    if (!factorise(lu, Qt, 1.0) && !factorise(lu, Qt, 1.0 + 1e-9))
      throw std::runtime_error("chain_spectrum: sigma I - Q is singular for sigma = 1 and 1 + 1e-9");
    solve = [&lu](const Eigen::VectorXd& b) -> Eigen::VectorXd { return lu.solve(b); };
  }
  Eigen::VectorXd u;  // the QSD
  out.residual = inverse_iteration(solve, Qt, u, out.lambda2, out.iterations, tolerance);
  if (!(out.residual <= std::sqrt(tolerance)))
    throw std::runtime_error("chain_spectrum: inverse iteration stopped at residual " +
                             std::to_string(out.residual) + " (tolerance " + std::to_string(tolerance) + ")");
  out.qsd.assign(u.data(), u.data() + n);
  if (n < 2) return out;
  // |lambda_3|: the growth rate of Q on {x : u . x = 0}, which Q maps into itself (u Q = lambda_2 u).
  // Rounding brings back a component along the Perron vector; it is projected out (along the
  // ones vector, u . 1 = 1) after every product.
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = std::sin(1.0 + 12.9898 * static_cast<double>(i));
  const auto project = [&](Eigen::VectorXd& y) { y.array() -= u.dot(y); };
  project(x);
  double norm = x.norm();
  if (!(norm > 0.0)) return out;
  x /= norm;
  std::vector<double> log_growth{0.0};  // cumulative sum of log growth
  double previous = -1.0;
  for (int k = 1; k <= 4096; ++k) {
    Eigen::VectorXd y = Qc * x;
    project(y);
    norm = y.norm();
    if (!(norm > 1e-300)) {  // Q is nilpotent on the complement
      out.lambda3 = 0.0;
      return out;
    }
    log_growth.push_back(log_growth.back() + std::log(norm));
    x = y / norm;
    if (k >= 2 && (k & (k - 1)) == 0) {  // k a power of two: the rate over the second half
      const double rate = std::exp((log_growth[k] - log_growth[k / 2]) / (k / 2));
      out.lambda3 = rate;
      if (previous >= 0.0 && std::abs(rate - previous) <= 1e-12 * rate) break;
      previous = rate;
    }
  }
  return out;
}

double ChainAnalysis::mfpt_qsd() const {
  double s = 0.0;
  for (std::size_t i = 0; i < mfpt.size(); ++i) s += spectrum.qsd[i] * mfpt[i];
  return s;
}

double ChainAnalysis::mfpt_max() const {
  double m = 0.0;
  for (double v : mfpt) m = std::max(m, v);
  return m;
}

double ChainAnalysis::fall_probability_qsd() const {
  double s = 0.0;
  for (std::size_t i = 0; i < fall.size(); ++i) s += spectrum.qsd[i] * fall[i];
  return s;
}

ChainAnalysis analyse_chain(const SparseChain& Q, double gamma, ChainSolver solver) {
  ChainAnalysis a;
  a.gamma = gamma;
  a.mfpt = mfpt_per_state(Q, gamma, solver);
  a.spectrum = chain_spectrum(Q, 1e-12, solver);
  a.fall.assign(static_cast<std::size_t>(Q.rows()), 0.0);
  for (Eigen::Index r = 0; r < Q.outerSize(); ++r) {
    double sum = 0.0;
    for (SparseChain::InnerIterator it(Q, r); it; ++it) sum += it.value();
    a.fall[r] = std::clamp(1.0 - sum, 0.0, 1.0);
  }
  return a;
}

ChainAnalysis analyse_chain_or_fall_back(const SparseChain& Q, ChainSolver& solver, double fallback_gamma,
                                         std::string* note) {
  const auto analyse = [&Q, fallback_gamma](ChainSolver s) {
    try {
      return analyse_chain(Q, 1.0, s);
    } catch (const std::domain_error&) {  // a set of nodes that never falls
      return analyse_chain(Q, fallback_gamma, s);
    }
  };
  try {
    return analyse(solver);
  } catch (const std::runtime_error& e) {  // the Krylov solvers did not converge: the LU is exact
    if (solver != ChainSolver::kIterative) throw;
    if (note) *note = std::string(e.what()) + ": the chain is analysed with the sparse LU instead";
    solver = ChainSolver::kSparseLU;
    return analyse(solver);
  }
}

}  // namespace cgopt
