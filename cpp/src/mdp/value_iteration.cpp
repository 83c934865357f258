#include "cgopt/mdp/value_iteration.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

#include <omp.h>
#include <sys/mman.h>  // madvise

#include "cgopt/core/memory_budget.hpp"

namespace cgopt {

namespace {

/// Below this many nodes a loop runs on one thread: OpenMP's fork and barrier would cost more.
constexpr std::int64_t kParallelMin = 4096;
/// Nodes (or policy rows) per chunk of the dynamically scheduled sweeps. On a shared machine a
/// thread may be descheduled for milliseconds; a static split then waits for its whole half.
constexpr std::int64_t kChunk = 1024;
/// Below this much work per sweep (live rows + nodes) the Jacobi and evaluation sweeps run on one
/// thread: such a sweep takes well under a millisecond, while on a loaded machine each parallel
/// region can wait milliseconds for its second thread (a 5120-node Jacobi solve, 137 sweeps, took
/// 1 s on 2 threads there, 0.04 s on one). Their results do not depend on the number of threads.
constexpr std::int64_t kParallelWork = std::int64_t{1} << 17;

/// Allocator of the packed arrays: resize() leaves new elements uninitialized (they are filled in
/// parallel right after; zeroing them first, on one thread, only costs time), and a large block is
/// 2 MB-aligned and marked for transparent huge pages where Linux offers them, so that first
/// touching it costs a few dozen page faults instead of tens of thousands (~40 ms per solve on the
/// paper's mesh in a virtual machine).
template <class T>
struct PackedAllocator {
  using value_type = T;
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  PackedAllocator() = default;
  template <class U>
  PackedAllocator(const PackedAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < 4 * kHugePage) return std::allocator<T>{}.allocate(n);
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without huge pages the block still works
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < 4 * kHugePage) {
      std::allocator<T>{}.deallocate(p, n);
    } else {
      std::free(p);
    }
  }
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;  // default-initialized: no zeroing
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const PackedAllocator&, const PackedAllocator&) { return true; }
  friend bool operator!=(const PackedAllocator&, const PackedAllocator&) { return false; }
};
template <class T>
using PackedArray = std::vector<T, PackedAllocator<T>>;

/// The rows that do not fall, packed node by node in action order: all that a sweep has to read.
/// A fall row is worth 0 whatever J is, so a node's fall rows count as one candidate, 0 at its
/// lowest fall action. On the paper's mesh 70-80 % of the rows fall; skipping them (and the branch
/// on each) makes a sweep several times faster than a scan of every row, with the same arithmetic
/// in the same order, so the same values and policies to the last bit (docs/benchmarks.md).
struct LiveRows {
  std::vector<std::int64_t> begin;       ///< nodes + 1: node k's rows: [begin[k], begin[k + 1])
  std::vector<std::int32_t> first_fall;  ///< per node: its lowest action whose row falls, or -1
  PackedArray<std::int32_t> action;      ///< per live row: its action index
  PackedArray<std::int32_t> successor;   ///< 5 per live row
  PackedArray<float> weight;             ///< 5 per live row
  PackedArray<double> reward;            ///< per live row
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
  // The packed copy of the live rows: checked before it is allocated (memory_budget.hpp).
  constexpr double kPackedRowBytes =
      sizeof(std::int32_t) + kSimplexVertices * (sizeof(std::int32_t) + sizeof(float)) + sizeof(double);
  require_memory(static_cast<double>(live) * kPackedRowBytes,
                 "value iteration's packed copy of " + std::to_string(live) + " live rows (52 bytes each)");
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

/// Node ranges, one per thread, with about equal work (live rows plus nodes), for packing the
/// policy's rows in node order.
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

/// One Jacobi greedy sweep J -> out; returns the residual. chosen[k]: the policy's live row. The
/// result does not depend on the threads or the schedule (each node is independent; max is exact).
double jacobi_sweep(const LiveRows& L, const std::vector<double>& J, std::vector<double>& out,
                    std::vector<std::int32_t>& policy, std::vector<std::int64_t>& chosen, double gamma,
                    int threads) {
  const auto n = static_cast<std::int64_t>(J.size());
  const PlainLoad load{J.data()};
  double residual = 0.0;
#pragma omp parallel for schedule(dynamic, kChunk) reduction(max         \
                                                             : residual) \
    num_threads(threads) if (n >= kParallelMin)
  for (std::int64_t k = 0; k < n; ++k) {
    out[k] = greedy(L, k, load, gamma, policy[k], chosen[k]);
    residual = std::max(residual, std::abs(out[k] - J[k]));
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
#pragma omp parallel for schedule(static) reduction(max \
                                                    : residual) num_threads(threads) if (n >= kParallelMin)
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

/// The policy's live rows, one per node whose policy action does not fall, in node order, split
/// by thread: all that an evaluation sweep reads (nodes whose policy falls are worth 0 under it).
struct PolicyRows {
  std::vector<std::int32_t> node;
  std::vector<std::int32_t> successor;  ///< 5 per entry
  std::vector<float> weight;            ///< 5 per entry
  std::vector<double> reward;
  std::vector<std::int64_t> ranges;  ///< entries packed by thread t: [ranges[t], ranges[t + 1])
};

/// Packs the rows `chosen` (-1: the policy falls) and sets out[k] = 0 where the policy falls, so
/// that evaluation sweeps into `out` need to write the other nodes only.
void pack_policy_rows(const LiveRows& L, const std::vector<std::int64_t>& node_ranges,
                      const std::vector<std::int64_t>& chosen, std::vector<double>& out, PolicyRows& P) {
  const int threads = static_cast<int>(node_ranges.size()) - 1;
  P.ranges.assign(threads + 1, 0);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    std::int64_t count = 0;
    for (std::int64_t k = node_ranges[t]; k < node_ranges[t + 1]; ++k) {
      if (chosen[k] >= 0) {
        ++count;
      } else {
        out[k] = 0.0;
      }
    }
    P.ranges[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (int u = 0; u < threads; ++u) P.ranges[u + 1] += P.ranges[u];
      const auto m = static_cast<std::size_t>(P.ranges[threads]);
      P.node.resize(m);
      P.successor.resize(kSimplexVertices * m);
      P.weight.resize(kSimplexVertices * m);
      P.reward.resize(m);
    }
    std::int64_t j = P.ranges[t];
    for (std::int64_t k = node_ranges[t]; k < node_ranges[t + 1]; ++k) {
      const std::int64_t i = chosen[k];
      if (i < 0) continue;
      P.node[j] = static_cast<std::int32_t>(k);
      for (int v = 0; v < kSimplexVertices; ++v) {
        P.successor[kSimplexVertices * j + v] = L.successor[kSimplexVertices * i + v];
        P.weight[kSimplexVertices * j + v] = L.weight[kSimplexVertices * i + v];
      }
      P.reward[j] = L.reward[i];
      ++j;
    }
  }
}

/// Policy evaluation sweep (Jacobi) J -> out under the policy packed in P; out must already hold 0
/// where the policy falls (pack_policy_rows sets it; the greedy sweep leaves 0 there in J).
void evaluation_sweep(const PolicyRows& P, const std::vector<double>& J, std::vector<double>& out,
                      double gamma, int threads) {
  const auto m = static_cast<std::int64_t>(P.node.size());
  const double* Jp = J.data();
#pragma omp parallel for schedule(dynamic, kChunk) num_threads(threads) if (m >= kParallelMin)
  for (std::int64_t i = 0; i < m; ++i) {
    const std::int32_t* s = &P.successor[kSimplexVertices * i];
    const float* w = &P.weight[kSimplexVertices * i];
    double acc = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v) acc += static_cast<double>(w[v]) * Jp[s[v]];
    out[P.node[i]] = P.reward[i] + gamma * acc;
  }
}
}  // namespace

Solution value_iteration(const Transitions& T, const SolverParams& p) {
  p.validate();
  if (T.num_nodes <= 0 || T.num_actions <= 0)
    throw std::invalid_argument("value_iteration: empty transitions");
  T.require_whole("value_iteration");
  if (p.method == SolverMethod::kPetsc)
    throw std::invalid_argument(
        "value_iteration: method petsc runs in cg_solve built with PETSc (docs/mpi.md); use mpi here");
  const auto start = std::chrono::steady_clock::now();
  const int threads = p.threads > 0 ? p.threads : omp_get_max_threads();
  const auto n = static_cast<std::size_t>(T.num_nodes);
  const LiveRows L = pack_live_rows(T, threads);
  const int sweep_threads = L.begin[T.num_nodes] + T.num_nodes >= kParallelWork ? threads : 1;
  // Node ranges for packing the policy's rows: one per sweep thread.
  const std::vector<std::int64_t> ranges = balanced_ranges(L, sweep_threads);
  Solution sol;
  sol.value.assign(n, 0.0);
  sol.policy.assign(n, 0);
  // The live row of each node's policy action (-1: it falls), kept in step with sol.policy.
  std::vector<std::int64_t> chosen(n);
  for (std::size_t k = 0; k < n; ++k) chosen[k] = L.first_fall[k] == 0 ? -1 : L.begin[k];  // action 0
  std::vector<double> next(n, 0.0);
  PolicyRows policy_rows;
  for (int it = 0; it < p.max_iterations; ++it) {
    double residual;
    if (p.method == SolverMethod::kGaussSeidel) {
      residual = gauss_seidel_sweep(L, sol.value, sol.policy, chosen, p.gamma, threads);
    } else {
      residual = jacobi_sweep(L, sol.value, next, sol.policy, chosen, p.gamma, sweep_threads);
      sol.value.swap(next);
      if (p.method == SolverMethod::kModifiedPolicyIteration && residual > p.tol && p.evaluation_sweeps > 0) {
        // The greedy sweep left 0 in sol.value where the policy falls; packing puts 0 in next.
        pack_policy_rows(L, ranges, chosen, next, policy_rows);
        for (int e = 0; e < p.evaluation_sweeps; ++e) {
          evaluation_sweep(policy_rows, sol.value, next, p.gamma, sweep_threads);
          sol.value.swap(next);
        }
        sol.evaluation_steps += p.evaluation_sweeps;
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

std::vector<bool> walking_set(const Transitions& T, const std::vector<std::int32_t>& policy,
                              WalkingRule rule) {
  T.require_whole("walking_set");
  const std::int64_t n = T.num_nodes;
  if (static_cast<std::int64_t>(policy.size()) != n)
    throw std::invalid_argument("walking_set: policy has " + std::to_string(policy.size()) +
                                " entries, the transitions " + std::to_string(n) + " nodes");
  for (std::int64_t k = 0; k < n; ++k)
    if (policy[k] < 0 || policy[k] >= T.num_actions)
      throw std::invalid_argument("walking_set: policy[" + std::to_string(k) +
                                  "] = " + std::to_string(policy[k]) + " is not an action index in [0, " +
                                  std::to_string(T.num_actions) + ")");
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
