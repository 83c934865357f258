/// @file
/// Value-iteration sweep benchmark: the time of one Jacobi Bellman sweep of
/// cgopt::value_iteration on a transitions file, on 1 and 2 threads, against the memory-bandwidth
/// bound (bytes a sweep has to move divided by a measured copy bandwidth).
///
/// Sweep time: value_iteration(method = jacobi, tol = 0) run for 1 and for 1 + K greedy sweeps;
/// (best time of the long run - best time of the short one) / K is the marginal time of one sweep
/// (the solver's set-up, its allocations and the first touch of its vectors fall out). K is chosen
/// so that the long run lasts about 0.3 s unless --sweeps is given. Medians reported too.
///
/// Copy bandwidth: dst[i] = src[i] over two arrays of --bandwidth-mb each (far beyond the
/// last-level cache), the OpenMP threads each copying a contiguous part; bytes counted as STREAM
/// does (read + write, 2 x size per copy). Read bandwidth: an integer sum over one array. Best of
/// --reps each.
///
/// Bytes per sweep (printed and in the JSON, see docs/benchmarks.md):
///  - all_rows: every row's 5 successors (int32) and 5 weights (float32) and its reward (double),
///    plus the values read (once: J fits in the last-level cache at the paper's size) and written
///    and the policy written: 48 B per row + 20 B per node. The layout's full size.
///  - live_rows: the same for the rows that do not fall only (48 B per live row + 20 B per node):
///    what a sweep has to read at the least, since a fall row contributes 0.
///
/// Output: a table on stdout and JSON (--json, default: none). `bench_sweep --help` lists the
/// options (CLI11).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <omp.h>

#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/value_iteration.hpp"

#include "bench_util.hpp"

namespace {
using cgopt_bench::json_number;
using cgopt_bench::median;

struct Options {
  std::string transitions;
  std::vector<int> threads{1, 2};
  int sweeps = 0;  // K; 0: auto (the long run lasts about 0.3 s)
  int reps = 5;
  double bandwidth_mb = 512.0;
  std::string json;
};

Options parse_options(int argc, char** argv) {
  Options o;
  CLI::App app{"bench_sweep: the time of one Jacobi Bellman sweep against the memory-bandwidth bound"};
  app.option_defaults()->always_capture_default();
  app.add_option("--transitions", o.transitions,
                 "a transitions file (Transitions::save, e.g. written by run_benchmarks.py)")
      ->required();
  app.add_option("--threads", o.threads, "thread counts to time: a,b,...")->delimiter(',');
  app.add_option("--sweeps", o.sweeps,
                 "greedy sweeps K in the long run; marginal = (t(1+K) - t(1)) / K (0: chosen so that the "
                 "long run lasts about 0.3 s)");
  app.add_option("--reps", o.reps, "repetitions, best taken");
  app.add_option("--bandwidth-mb", o.bandwidth_mb, "size of each copy array [MB]");
  app.add_option("--json", o.json, "also write the results as JSON (default: none)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::exit(app.exit(e));
  }
  if (o.threads.empty()) throw std::invalid_argument("--threads needs at least one value");
  for (int t : o.threads)
    if (t < 1) throw std::invalid_argument("--threads: counts must be >= 1");
  if (o.sweeps < 0 || o.reps < 1) throw std::invalid_argument("--sweeps must be >= 0, --reps >= 1");
  if (!(o.bandwidth_mb >= 1.0)) throw std::invalid_argument("--bandwidth-mb must be >= 1");
  return o;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Best copy bandwidth [B/s, read + write] on `threads` threads.
double copy_bandwidth(std::vector<double>& src, std::vector<double>& dst, int threads, int reps) {
  const auto n = static_cast<std::int64_t>(src.size());
  double best = 1e300;
  for (int r = 0; r < reps + 1; ++r) {  // the first pass warms up (page faults in dst)
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num(), nt = omp_get_num_threads();
      const std::int64_t lo = n * t / nt, hi = n * (t + 1) / nt;
      std::memcpy(dst.data() + lo, src.data() + lo, static_cast<std::size_t>(hi - lo) * sizeof(double));
    }
    const double s = seconds_since(t0);
    if (r > 0) best = std::min(best, s);
  }
  return 2.0 * static_cast<double>(n) * sizeof(double) / best;
}

/// Best read bandwidth [B/s] on `threads` threads (integer sum, vectorized).
double read_bandwidth(const std::vector<double>& src, int threads, int reps, std::uint64_t& sink) {
  const auto n = static_cast<std::int64_t>(src.size());
  const auto* p = reinterpret_cast<const std::uint64_t*>(src.data());
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    std::uint64_t sum = 0;
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static) reduction(+ : sum) num_threads(threads)
    for (std::int64_t i = 0; i < n; ++i) sum += p[i];
    best = std::min(best, seconds_since(t0));
    sink += sum;
  }
  return static_cast<double>(n) * sizeof(double) / best;
}

/// FNV-1a over the bytes of v: shows whether two builds give bit-identical values.
template <class T>
std::uint64_t fnv1a(const std::vector<T>& v) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(T); ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

struct SweepTiming {
  int threads = 0;
  double best = 0.0, median = 0.0;                // marginal seconds per sweep
  double one_call_best = 0.0;                     // value_iteration with one sweep, all included
  std::uint64_t value_hash = 0, policy_hash = 0;  // after 1 + K sweeps
  int sweeps = 0;                                 // K
};

/// `sweeps` (K): 0 chooses it (and sets it, so the next thread count uses the same K).
SweepTiming time_sweeps(const cgopt::Transitions& T, int threads, int& sweeps, int reps) {
  cgopt::SolverParams p;
  p.method = cgopt::SolverMethod::kJacobi;
  p.tol = 1e-300;  // never converged: exactly max_iterations sweeps
  p.threads = threads;
  auto run = [&](int iterations, double& seconds) {
    p.max_iterations = iterations;
    const auto t0 = std::chrono::steady_clock::now();
    cgopt::Solution s = cgopt::value_iteration(T, p);
    seconds = seconds_since(t0);
    return s;
  };
  SweepTiming out;
  out.threads = threads;
  double t1 = 0.0, tk = 0.0;
  run(1, t1);  // warm up
  run(11, tk);
  if (sweeps <= 0) {  // auto: the long run lasts about 0.3 s
    const double per = std::max((tk - t1) / 10.0, 1e-6);
    sweeps = static_cast<int>(std::clamp(0.3 / per, 10.0, 2000.0));
  }
  out.sweeps = sweeps;
  std::vector<double> one, many;
  for (int r = 0; r < reps; ++r) {
    run(1, t1);
    const cgopt::Solution sk = run(1 + sweeps, tk);
    if (r == 0) {
      out.value_hash = fnv1a(sk.value);
      out.policy_hash = fnv1a(sk.policy);
    }
    one.push_back(t1);
    many.push_back(tk);
  }
  // Best of each run length, then the difference: robust to a slow repetition of either.
  out.one_call_best = *std::min_element(one.begin(), one.end());
  out.best = (*std::min_element(many.begin(), many.end()) - out.one_call_best) / sweeps;
  out.median = (median(many) - median(one)) / sweeps;
  return out;
}

std::string hex(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "\"%016llx\"", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

int main(int argc, char** argv) try {
  const Options opt = parse_options(argc, argv);
  auto t0 = std::chrono::steady_clock::now();
  const cgopt::Transitions T = cgopt::Transitions::load(opt.transitions);
  const double load_s = seconds_since(t0);
  const std::int64_t rows = T.num_rows(), nodes = T.num_nodes;
  std::int64_t live = 0;
  for (std::int64_t r = 0; r < rows; ++r) live += T.falls(r) ? 0 : 1;
  constexpr double kRowBytes = 5 * 4 + 5 * 4 + 8;  // successors, weights, reward
  constexpr double kNodeBytes = 8 + 8 + 4;         // J read, J written, policy written
  const double bytes_all = kRowBytes * static_cast<double>(rows) + kNodeBytes * static_cast<double>(nodes);
  const double bytes_live = kRowBytes * static_cast<double>(live) + kNodeBytes * static_cast<double>(nodes);

  std::printf("bench_sweep: %s (loaded in %.2f s)\n", opt.transitions.c_str(), load_s);
  std::printf("  %lld nodes x %d actions = %lld rows, %lld live (%.1f %%), %.1f MB of transitions\n",
              static_cast<long long>(nodes), T.num_actions, static_cast<long long>(rows),
              static_cast<long long>(live), 100.0 * static_cast<double>(live) / static_cast<double>(rows),
              static_cast<double>(T.memory_bytes()) / 1e6);
  std::printf("  bytes per sweep: all rows %.1f MB, live rows %.1f MB\n", bytes_all / 1e6, bytes_live / 1e6);

  const auto n = static_cast<std::size_t>(opt.bandwidth_mb * 1e6 / sizeof(double));
  std::vector<double> src(n, 1.0), dst(n, 0.0);
  std::uint64_t sink = 0;
  std::vector<double> copy_bw, read_bw;
  for (int th : opt.threads) {
    copy_bw.push_back(copy_bandwidth(src, dst, th, opt.reps));
    read_bw.push_back(read_bandwidth(src, th, opt.reps, sink));
  }
  src.clear();
  src.shrink_to_fit();
  dst.clear();
  dst.shrink_to_fit();

  std::vector<SweepTiming> timings;
  int sweeps = opt.sweeps;
  for (int th : opt.threads) timings.push_back(time_sweeps(T, th, sweeps, opt.reps));

  std::printf("\n  %7s %10s %10s %10s %10s %10s %10s %10s %10s\n", "threads", "copy GB/s", "read GB/s",
              "sweep ms", "median ms", "1-call ms", "bound ms", "x bound", "live GB/s");
  for (std::size_t i = 0; i < timings.size(); ++i) {
    const SweepTiming& s = timings[i];
    const double bound = bytes_all / copy_bw[i];
    std::printf("  %7d %10.2f %10.2f %10.3f %10.3f %10.3f %10.3f %10.2f %10.2f\n", s.threads,
                copy_bw[i] / 1e9, read_bw[i] / 1e9, s.best * 1e3, s.median * 1e3, s.one_call_best * 1e3,
                bound * 1e3, s.best / bound, bytes_live / s.best / 1e9);
  }
  std::printf(
      "\n  sweep ms: marginal time of one Jacobi greedy sweep, best of %d; bound: all-rows bytes "
      "/\n"
      "  copy bandwidth at the same thread count; x bound: sweep / bound (< 1: faster than "
      "streaming\n"
      "  every row); live GB/s: live-row bytes / sweep time. Values after %d sweeps: hash "
      "%016llx\n",
      opt.reps, 1 + timings.front().sweeps, static_cast<unsigned long long>(timings.front().value_hash));
  for (const SweepTiming& s : timings)
    if (s.value_hash != timings.front().value_hash || s.policy_hash != timings.front().policy_hash)
      std::printf("  NOTE: %d threads gave different values or policy than %d\n", s.threads,
                  timings.front().threads);

  if (!opt.json.empty()) {
    std::ostringstream j;
    j << "{\n  \"benchmark\": \"bench_sweep\",\n  \"transitions\": {\"nodes\": " << nodes
      << ", \"actions\": " << T.num_actions << ", \"rows\": " << rows << ", \"live_rows\": " << live
      << ", \"memory_bytes\": " << T.memory_bytes() << "},\n"
      << "  \"bytes_per_sweep\": {\"all_rows\": " << json_number(bytes_all)
      << ", \"live_rows\": " << json_number(bytes_live) << ", \"row_bytes\": " << json_number(kRowBytes)
      << ", \"node_bytes\": " << json_number(kNodeBytes) << "},\n"
      << "  \"sweeps\": " << timings.front().sweeps << ", \"reps\": " << opt.reps
      << ", \"bandwidth_array_mb\": " << json_number(opt.bandwidth_mb) << ",\n  \"results\": [\n";
    for (std::size_t i = 0; i < timings.size(); ++i) {
      const SweepTiming& s = timings[i];
      j << "    {\"threads\": " << s.threads << ", \"copy_bandwidth_Bps\": " << json_number(copy_bw[i])
        << ", \"read_bandwidth_Bps\": " << json_number(read_bw[i])
        << ", \"sweep_s_best\": " << json_number(s.best) << ", \"sweep_s_median\": " << json_number(s.median)
        << ", \"one_call_s_best\": " << json_number(s.one_call_best)
        << ", \"bound_all_rows_s\": " << json_number(bytes_all / copy_bw[i])
        << ", \"bound_live_rows_s\": " << json_number(bytes_live / copy_bw[i])
        << ", \"value_hash\": " << hex(s.value_hash) << ", \"policy_hash\": " << hex(s.policy_hash) << "}"
        << (i + 1 < timings.size() ? ",\n" : "\n");
    }
    j << "  ],\n  \"sink\": " << (sink % 1000) << "\n}\n";
    const std::filesystem::path path(opt.json);
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
    std::ofstream(opt.json) << j.str();
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_sweep: %s\n", e.what());
  return 1;
}
