#include "cgopt/value_iteration.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cgopt {

SolverMethod solver_method_from_string(const std::string& name) {
  if (name == "jacobi") return SolverMethod::kJacobi;
  if (name == "gauss_seidel") return SolverMethod::kGaussSeidel;
  if (name == "mpi") return SolverMethod::kModifiedPolicyIteration;
  throw std::invalid_argument("solver method must be jacobi, gauss_seidel or mpi, got '" + name + "'");
}

std::string to_string(SolverMethod m) {
  switch (m) {
    case SolverMethod::kJacobi: return "jacobi";
    case SolverMethod::kGaussSeidel: return "gauss_seidel";
    case SolverMethod::kModifiedPolicyIteration: return "mpi";
  }
  return "unknown";
}

void SolverParams::validate() const {
  if (!(gamma > 0.0 && gamma < 1.0)) throw std::invalid_argument("solver.gamma must be in (0, 1)");
  if (!(tol > 0.0) || !std::isfinite(tol)) throw std::invalid_argument("solver.tol must be > 0");
  if (max_iterations < 1) throw std::invalid_argument("solver.max_iterations must be >= 1");
  if (evaluation_sweeps < 0) throw std::invalid_argument("solver.evaluation_sweeps must be >= 0");
}

namespace {

/// r(s, a) + gamma sum w J(s') for one row (0 for a fall row).
inline double row_value(const Transitions& T, std::int64_t r, const double* J, double gamma) {
  const std::int32_t* s = &T.successor[kSimplexVertices * r];
  if (s[0] == kFall) return 0.0;
  const float* w = &T.weight[kSimplexVertices * r];
  double acc = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v) acc += static_cast<double>(w[v]) * J[s[v]];
  return T.reward[r] + gamma * acc;
}

/// max over actions; ties go to the lowest action index.
inline double greedy(const Transitions& T, std::int64_t k, const double* J, double gamma, std::int32_t& best_action) {
  double best = -std::numeric_limits<double>::infinity();
  const std::int64_t first = T.row(k, 0);
  for (int a = 0; a < T.num_actions; ++a) {
    const double q = row_value(T, first + a, J, gamma);
    if (q > best) {
      best = q;
      best_action = a;
    }
  }
  return best;
}

/// One Jacobi greedy sweep J -> out; returns the residual.
double jacobi_sweep(const Transitions& T, const std::vector<double>& J, std::vector<double>& out,
                    std::vector<std::int32_t>& policy, double gamma, int threads) {
  const std::int64_t n = T.num_nodes;
  double residual = 0.0;
#pragma omp parallel for schedule(static) reduction(max : residual) num_threads(threads)
  for (std::int64_t k = 0; k < n; ++k) {
    out[k] = greedy(T, k, J.data(), gamma, policy[k]);
    residual = std::max(residual, std::abs(out[k] - J[k]));
  }
  return residual;
}

/// One in-place greedy sweep; returns the largest change.
double gauss_seidel_sweep(const Transitions& T, std::vector<double>& J, std::vector<std::int32_t>& policy,
                          double gamma, int threads) {
  const std::int64_t n = T.num_nodes;
  double residual = 0.0;
  double* Jp = J.data();
#pragma omp parallel for schedule(static) reduction(max : residual) num_threads(threads)
  for (std::int64_t k = 0; k < n; ++k) {
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t best_a = 0;
    const std::int64_t first = T.row(k, 0);
    for (int a = 0; a < T.num_actions; ++a) {
      const std::int64_t r = first + a;
      const std::int32_t* s = &T.successor[kSimplexVertices * r];
      double q = 0.0;
      if (s[0] != kFall) {
        const float* w = &T.weight[kSimplexVertices * r];
        double acc = 0.0;
        for (int v = 0; v < kSimplexVertices; ++v) {
          double x;
#pragma omp atomic read relaxed
          x = Jp[s[v]];
          acc += static_cast<double>(w[v]) * x;
        }
        q = T.reward[r] + gamma * acc;
      }
      if (q > best) {
        best = q;
        best_a = a;
      }
    }
    double old;
#pragma omp atomic read relaxed
    old = Jp[k];
#pragma omp atomic write relaxed
    Jp[k] = best;
    policy[k] = best_a;
    residual = std::max(residual, std::abs(best - old));
  }
  return residual;
}

/// Policy evaluation sweep (Jacobi) J -> out under a fixed policy.
void evaluation_sweep(const Transitions& T, const std::vector<double>& J, std::vector<double>& out,
                      const std::vector<std::int32_t>& policy, double gamma, int threads) {
  const std::int64_t n = T.num_nodes;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t k = 0; k < n; ++k) out[k] = row_value(T, T.row(k, policy[k]), J.data(), gamma);
}
}  // namespace

Solution value_iteration(const Transitions& T, const SolverParams& p) {
  p.validate();
  if (T.num_nodes <= 0 || T.num_actions <= 0) throw std::invalid_argument("value_iteration: empty transitions");
  const auto start = std::chrono::steady_clock::now();
  const int threads = p.threads > 0 ? p.threads : omp_get_max_threads();
  const auto n = static_cast<std::size_t>(T.num_nodes);
  Solution sol;
  sol.value.assign(n, 0.0);
  sol.policy.assign(n, 0);
  std::vector<double> next(n, 0.0);
  for (int it = 0; it < p.max_iterations; ++it) {
    double residual;
    if (p.method == SolverMethod::kGaussSeidel) {
      residual = gauss_seidel_sweep(T, sol.value, sol.policy, p.gamma, threads);
    } else {
      residual = jacobi_sweep(T, sol.value, next, sol.policy, p.gamma, threads);
      sol.value.swap(next);
      if (p.method == SolverMethod::kModifiedPolicyIteration && residual > p.tol) {
        for (int e = 0; e < p.evaluation_sweeps; ++e) {
          evaluation_sweep(T, sol.value, next, sol.policy, p.gamma, threads);
          sol.value.swap(next);
        }
      }
    }
    sol.residuals.push_back(residual);
    sol.iterations = it + 1;
    if (residual <= p.tol) {
      sol.converged = true;
      break;
    }
    if (p.progress && !p.progress(it + 1, residual)) break;
  }
  sol.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sol;
}

std::vector<bool> walking_set(const Transitions& T, const std::vector<std::int32_t>& policy, WalkingRule rule) {
  const std::int64_t n = T.num_nodes;
  if (static_cast<std::int64_t>(policy.size()) != n)
    throw std::invalid_argument("walking_set: policy has " + std::to_string(policy.size()) +
                                " entries, the transitions " + std::to_string(n) + " nodes");
  // Predecessor lists (CSR) of the policy's rows, over successors with positive weight.
  std::vector<std::int64_t> start(n + 1, 0);
  auto for_each_successor = [&](std::int64_t k, auto&& f) {
    const std::int64_t r = T.row(k, policy[k]);
    if (T.falls(r)) return;
    const float* w = &T.weight[kSimplexVertices * r];
    const std::int32_t* s = &T.successor[kSimplexVertices * r];
    if (rule == WalkingRule::kMostLikely) {
      int best = 0;  // the first of equal weights
      for (int v = 1; v < kSimplexVertices; ++v)
        if (w[v] > w[best]) best = v;
      f(s[best]);
      return;
    }
    for (int v = 0; v < kSimplexVertices; ++v)
      if (w[v] > 0.0f) f(s[v]);
  };
  for (std::int64_t k = 0; k < n; ++k) for_each_successor(k, [&](std::int32_t s) { ++start[s + 1]; });
  for (std::int64_t k = 0; k < n; ++k) start[k + 1] += start[k];
  std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
  std::vector<std::int32_t> pred(static_cast<std::size_t>(start[n]));
  for (std::int64_t k = 0; k < n; ++k)
    for_each_successor(k, [&](std::int32_t s) { pred[fill[s]++] = static_cast<std::int32_t>(k); });
  // Remove falling nodes, then everything that can reach a removed node.
  std::vector<bool> in(n, true);
  std::vector<std::int64_t> queue;
  for (std::int64_t k = 0; k < n; ++k)
    if (T.falls(T.row(k, policy[k]))) {
      in[k] = false;
      queue.push_back(k);
    }
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const std::int64_t u = queue[q];
    for (std::int64_t e = start[u]; e < start[u + 1]; ++e) {
      const std::int32_t p = pred[e];
      if (in[p]) {
        in[p] = false;
        queue.push_back(p);
      }
    }
  }
  return in;
}

}  // namespace cgopt
