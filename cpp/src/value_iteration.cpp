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

/// Below this many nodes a loop runs on one thread: OpenMP's fork and barrier would cost more.
constexpr std::int64_t kParallelMin = 4096;

/// The rows that do not fall, packed node by node in action order: all that a sweep has to read.
/// A fall row is worth 0 whatever J is, so a node's fall rows count as one candidate, 0 at its
/// lowest fall action. On the paper's mesh 70-80 % of the rows fall; skipping them (and the branch
/// on each) makes a sweep several times faster than a scan of every row, with the same arithmetic
/// in the same order, so the same values and policies to the last bit (docs/benchmarks.md).
struct LiveRows {
  std::vector<std::int64_t> begin;       ///< nodes + 1: node k's live rows are [begin[k], begin[k + 1])
  std::vector<std::int32_t> first_fall;  ///< per node: the lowest action whose row falls, -1 if none
  std::vector<std::int32_t> action;      ///< per live row: its action index
  std::vector<std::int32_t> successor;   ///< 5 per live row
  std::vector<float> weight;             ///< 5 per live row
  std::vector<double> reward;            ///< per live row
};

LiveRows pack_live_rows(const Transitions& T, int threads) {
  const std::int64_t n = T.num_nodes;
  const int A = T.num_actions;
  LiveRows L;
  L.begin.assign(static_cast<std::size_t>(n + 1), 0);
  L.first_fall.assign(static_cast<std::size_t>(n), -1);
#pragma omp parallel for schedule(static) num_threads(threads) if (n >= kParallelMin)
  for (std::int64_t k = 0; k < n; ++k) {
    std::int64_t live = 0;
    for (int a = 0; a < A; ++a) {
      if (!T.falls(T.row(k, a))) {
        ++live;
      } else if (L.first_fall[k] < 0) {
        L.first_fall[k] = a;
      }
    }
    L.begin[k + 1] = live;
  }
  for (std::int64_t k = 0; k < n; ++k) L.begin[k + 1] += L.begin[k];
  const auto live = static_cast<std::size_t>(L.begin[n]);
  L.action.resize(live);
  L.successor.resize(kSimplexVertices * live);
  L.weight.resize(kSimplexVertices * live);
  L.reward.resize(live);
#pragma omp parallel for schedule(static) num_threads(threads) if (n >= kParallelMin)
  for (std::int64_t k = 0; k < n; ++k) {
    std::int64_t i = L.begin[k];
    for (int a = 0; a < A; ++a) {
      const std::int64_t r = T.row(k, a);
      if (T.falls(r)) continue;
      L.action[i] = a;
      for (int v = 0; v < kSimplexVertices; ++v) {
        L.successor[kSimplexVertices * i + v] = T.successor[kSimplexVertices * r + v];
        L.weight[kSimplexVertices * i + v] = T.weight[kSimplexVertices * r + v];
      }
      L.reward[i] = T.reward[r];
      ++i;
    }
  }
  return L;
}

/// Node ranges, one per thread, with about equal work (live rows plus nodes). The Jacobi and
/// evaluation sweeps do not depend on the split; Gauss-Seidel keeps OpenMP's static split.
std::vector<std::int64_t> balanced_ranges(const LiveRows& L, int threads) {
  const auto n = static_cast<std::int64_t>(L.first_fall.size());
  const double total = static_cast<double>(L.begin[n] + n);
  std::vector<std::int64_t> bounds(threads + 1, n);
  bounds[0] = 0;
  std::int64_t k = 0;
  for (int t = 1; t < threads; ++t) {
    const double target = total * t / threads;
    while (k < n && static_cast<double>(L.begin[k] + k) < target) ++k;
    bounds[t] = k;
  }
  return bounds;
}

/// Plain load of J (Jacobi and evaluation sweeps read values nobody writes).
struct PlainLoad {
  const double* J;
  double operator()(std::int32_t s) const { return J[s]; }
};

/// Relaxed atomic load (Gauss-Seidel reads values other threads write).
struct RelaxedLoad {
  double* J;
  double operator()(std::int32_t s) const {
    double x;
#pragma omp atomic read relaxed
    x = J[s];
    return x;
  }
};

/// r(s, a) + gamma sum w J(s') for live row i.
template <class Load>
inline double live_value(const LiveRows& L, std::int64_t i, const Load& J, double gamma) {
  const std::int32_t* s = &L.successor[kSimplexVertices * i];
  const float* w = &L.weight[kSimplexVertices * i];
  double acc = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v) acc += static_cast<double>(w[v]) * J(s[v]);
  return L.reward[i] + gamma * acc;
}

/// max over node k's actions (its live rows and its fall candidate); ties go to the lowest action
/// index, as a scan over all the actions in order gives. best_action and best_row (the live row,
/// -1 for a fall) are left unchanged if no action beats -infinity.
template <class Load>
inline double greedy(const LiveRows& L, std::int64_t k, const Load& J, double gamma,
                     std::int32_t& best_action, std::int64_t& best_row) {
  double best = -std::numeric_limits<double>::infinity();
  const std::int32_t first_fall = L.first_fall[k];
  bool fall_pending = first_fall >= 0;
  for (std::int64_t i = L.begin[k]; i < L.begin[k + 1]; ++i) {
    if (fall_pending && L.action[i] > first_fall) {
      fall_pending = false;
      if (0.0 > best) {
        best = 0.0;
        best_action = first_fall;
        best_row = -1;
      }
    }
    const double q = live_value(L, i, J, gamma);
    if (q > best) {
      best = q;
      best_action = L.action[i];
      best_row = i;
    }
  }
  if (fall_pending && 0.0 > best) {
    best = 0.0;
    best_action = first_fall;
    best_row = -1;
  }
  return best;
}

/// One Jacobi greedy sweep J -> out; returns the residual. chosen[k]: the policy's live row.
double jacobi_sweep(const LiveRows& L, const std::vector<std::int64_t>& ranges, const std::vector<double>& J,
                    std::vector<double>& out, std::vector<std::int32_t>& policy,
                    std::vector<std::int64_t>& chosen, double gamma) {
  const int threads = static_cast<int>(ranges.size()) - 1;
  const PlainLoad load{J.data()};
  double residual = 0.0;
#pragma omp parallel num_threads(threads) reduction(max : residual)
  {
    const int t = omp_get_thread_num();
    for (std::int64_t k = ranges[t]; k < ranges[t + 1]; ++k) {
      out[k] = greedy(L, k, load, gamma, policy[k], chosen[k]);
      residual = std::max(residual, std::abs(out[k] - J[k]));
    }
  }
  return residual;
}

/// One in-place greedy sweep; returns the largest change.
double gauss_seidel_sweep(const LiveRows& L, std::vector<double>& J, std::vector<std::int32_t>& policy,
                          std::vector<std::int64_t>& chosen, double gamma, int threads) {
  const auto n = static_cast<std::int64_t>(J.size());
  double residual = 0.0;
  double* Jp = J.data();
  const RelaxedLoad load{Jp};
#pragma omp parallel for schedule(static) reduction(max : residual) num_threads(threads) if (n >= kParallelMin)
  for (std::int64_t k = 0; k < n; ++k) {
    const double best = greedy(L, k, load, gamma, policy[k], chosen[k]);
    double old;
#pragma omp atomic read relaxed
    old = Jp[k];
#pragma omp atomic write relaxed
    Jp[k] = best;
    residual = std::max(residual, std::abs(best - old));
  }
  return residual;
}

/// Policy evaluation sweep (Jacobi) J -> out under the fixed policy whose rows are `chosen`.
void evaluation_sweep(const LiveRows& L, const std::vector<std::int64_t>& ranges, const std::vector<double>& J,
                      std::vector<double>& out, const std::vector<std::int64_t>& chosen, double gamma) {
  const int threads = static_cast<int>(ranges.size()) - 1;
  const PlainLoad load{J.data()};
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    for (std::int64_t k = ranges[t]; k < ranges[t + 1]; ++k)
      out[k] = chosen[k] < 0 ? 0.0 : live_value(L, chosen[k], load, gamma);
  }
}
}  // namespace

Solution value_iteration(const Transitions& T, const SolverParams& p) {
  p.validate();
  if (T.num_nodes <= 0 || T.num_actions <= 0) throw std::invalid_argument("value_iteration: empty transitions");
  const auto start = std::chrono::steady_clock::now();
  const int threads = p.threads > 0 ? p.threads : omp_get_max_threads();
  const auto n = static_cast<std::size_t>(T.num_nodes);
  const LiveRows L = pack_live_rows(T, threads);
  const std::vector<std::int64_t> ranges = balanced_ranges(L, threads);
  Solution sol;
  sol.value.assign(n, 0.0);
  sol.policy.assign(n, 0);
  // The live row of each node's policy action (-1: it falls), kept in step with sol.policy.
  std::vector<std::int64_t> chosen(n);
  for (std::size_t k = 0; k < n; ++k)
    chosen[k] = L.first_fall[k] == 0 ? -1 : L.begin[k];  // action 0
  std::vector<double> next(n, 0.0);
  for (int it = 0; it < p.max_iterations; ++it) {
    double residual;
    if (p.method == SolverMethod::kGaussSeidel) {
      residual = gauss_seidel_sweep(L, sol.value, sol.policy, chosen, p.gamma, threads);
    } else {
      residual = jacobi_sweep(L, ranges, sol.value, next, sol.policy, chosen, p.gamma);
      sol.value.swap(next);
      if (p.method == SolverMethod::kModifiedPolicyIteration && residual > p.tol) {
        for (int e = 0; e < p.evaluation_sweeps; ++e) {
          evaluation_sweep(L, ranges, sol.value, next, chosen, p.gamma);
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
