/// @file
/// Single-step benchmark: how fast and how accurately each swing integrator carries the
/// paper walker through one step on flat ground, on one thread.
///
/// States: a fixed, seeded set of post-collision states (WalkerState::from_mesh), mesh coordinates
/// drawn uniformly from the paper's mesh ranges (x1 in [0, 7) m, x2 in [-0.85, -0.15] m,
/// dtheta1 in [-3, -0.4] rad/s, dtheta2 in [-0.1, 5.1] rad/s). Paper model and PD gains
/// (m = mh = 2 kg, a = b = 0.5 m, kp = 100, kd = 10); action alpha_des = 30 deg, impulse 2 kg m/s
/// (or --impulse).
///
/// Reference: CVODE at rtol = atol = 1e-12, cross-checked against Boost.Odeint at the same
/// tolerance. The error of a configuration is the largest max-abs difference, over the states
/// where both succeed, of the next post-collision state (x, theta1, theta2, dtheta1, dtheta2) from
/// the reference; an outcome mismatch is a state whose ok flag or failure reason differs.
///
/// Timing: std::chrono::steady_clock around one pass over the states, repeated (round-robin over
/// the configurations, so load from other processes hits all of them alike); best and median.
/// The headline time uses only the states whose reference step succeeds (a failed step ends early
/// and would flatter the timing); the all-states time is reported separately.
///
/// Output: a table on stdout and JSON (--json, default bench/results/bench_step.json, relative to
/// the current directory; its folder is created). `bench_step --help` lists the options (CLI11).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <boost/version.hpp>
#include <sundials/sundials_config.h>

#include "cgopt/cgopt.hpp"
#include "cgopt/core/units.hpp"

#include "bench_util.hpp"

namespace {
using cgopt::Action;
using cgopt::IntegratorKind;
using cgopt::SimulatorParams;
using cgopt::StepOutcome;
using cgopt::StepSimulator;
using cgopt::WalkerState;
using cgopt_bench::json_number;
using cgopt_bench::median;

constexpr double kTargetStepsPerSecond = 50000.0;  // the target: per core
constexpr double kTargetError = 1e-6;              // the target: next-state error

struct Options {
  cgopt::ToeExtension toe_extension = cgopt::ModelParams{}.toe_extension;
  int states = 200;
  std::uint64_t seed = 20080519;
  int reps = 15;
  double impulse = 2.0;     // [kg m/s]
  double alpha_deg = 30.0;  // [deg]
  double atol_ratio = 0.1;  // atol = rtol * atol_ratio
  double ref_tol = 1e-12;   // reference rtol = atol
  // graze checks per internal step of the timed configurations
  int graze_samples = cgopt::IntegratorParams{}.graze_samples;
  std::vector<double> rtols{1e-6, 1e-8, 1e-10};
  std::vector<IntegratorKind> kinds{IntegratorKind::kOdeint, IntegratorKind::kCvode};
  std::string json = "bench/results/bench_step.json";
};

Options parse_options(int argc, char** argv) {
  Options o;
  CLI::App app{"bench_step: speed and accuracy of the swing integrators over one step of the paper walker"};
  app.option_defaults()->always_capture_default();
  std::vector<std::string> integrators;
  for (IntegratorKind kind : o.kinds) integrators.push_back(cgopt::to_string(kind));
  std::string toe_extension = cgopt::to_string(o.toe_extension);
  app.add_option("--states", o.states, "number of post-collision states drawn");
  app.add_option("--seed", o.seed, "RNG seed of the states");
  app.add_option("--reps", o.reps, "timing repetitions per configuration");
  app.add_option("--impulse", o.impulse, "toe-off impulse [kg m/s] (0 allowed)");
  app.add_option("--alpha-deg", o.alpha_deg, "PD set point alpha_des [deg]");
  app.add_option("--rtols", o.rtols, "relative tolerances to time: a,b,...")->delimiter(',');
  app.add_option("--integrators", integrators, "integrators to time: odeint, cvode")->delimiter(',');
  app.add_option("--atol-ratio", o.atol_ratio, "atol = r * rtol");
  app.add_option("--ref-tol", o.ref_tol, "reference rtol = atol");
  app.add_option("--graze-samples", o.graze_samples,
                 "graze checks per internal step of the timed configurations (the reference keeps "
                 "IntegratorParams' default)");
  app.add_option("--json", o.json, "JSON output");
  app.add_option("--toe-extension", toe_extension, "at_vertical or when_clear (default: the model's)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::exit(app.exit(e));
  }
  o.kinds.clear();
  for (const std::string& name : integrators) o.kinds.push_back(cgopt::integrator_kind_from_string(name));
  o.toe_extension = cgopt::toe_extension_from_string(toe_extension);
  if (o.rtols.empty() || o.kinds.empty())
    throw std::invalid_argument("--rtols and --integrators need at least one value");
  if (o.states <= 0) throw std::invalid_argument("--states must be > 0");
  if (o.reps <= 0) throw std::invalid_argument("--reps must be > 0");
  if (!(o.impulse >= 0.0)) throw std::invalid_argument("--impulse must be >= 0");
  if (!(o.atol_ratio > 0.0)) throw std::invalid_argument("--atol-ratio must be > 0");
  if (o.graze_samples < 0) throw std::invalid_argument("--graze-samples must be >= 0");
  return o;
}

/// Uniform in [lo, hi) from the top 53 bits of a 64-bit Mersenne Twister draw. (std::mt19937_64's
/// sequence is fixed by the standard; std::uniform_real_distribution's mapping is not.)
double uniform(std::mt19937_64& rng, double lo, double hi) {
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

std::vector<WalkerState> draw_states(const cgopt::ModelParams& model, const cgopt::Terrain& terrain, int n,
                                     std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<WalkerState> states;
  states.reserve(n);
  for (int i = 0; i < n; ++i) {
    cgopt::MeshCoords m;
    m.x1 = uniform(rng, 0.0, terrain.period());
    m.x2 = uniform(rng, -0.85, -0.15);
    m.dtheta1 = uniform(rng, -3.0, -0.4);
    m.dtheta2 = uniform(rng, -0.1, 5.1);
    states.push_back(WalkerState::from_mesh(model, terrain, m));
  }
  return states;
}

struct Config {
  IntegratorKind kind = IntegratorKind::kOdeint;
  double rtol = 1e-8;
  double atol = 1e-9;
  bool is_default = false;  // the IntegratorParams defaults
};

SimulatorParams simulator_params(IntegratorKind kind, double rtol, double atol,
                                 int graze_samples = cgopt::IntegratorParams{}.graze_samples) {
  SimulatorParams p;
  p.integrator.kind = kind;
  p.integrator.rtol = rtol;
  p.integrator.atol = atol;
  p.integrator.graze_samples = graze_samples;
  return p;  // max_step, max_internal_steps: the defaults
}

std::vector<StepOutcome> run_all(StepSimulator& sim, const std::vector<WalkerState>& states,
                                 const Action& a) {
  std::vector<StepOutcome> out;
  out.reserve(states.size());
  for (const WalkerState& s : states) out.push_back(sim.step(s, a));
  return out;
}

double state_difference(const WalkerState& p, const WalkerState& q) {
  return std::max({std::abs(p.x - q.x), std::abs(p.theta1 - q.theta1), std::abs(p.theta2 - q.theta2),
                   std::abs(p.dtheta1 - q.dtheta1), std::abs(p.dtheta2 - q.dtheta2)});
}

struct Comparison {
  double max_error = 0.0;     // over states where both succeed
  double median_error = 0.0;  // the same, median
  int worst_state = -1;
  int compared = 0;
  int mismatches = 0;  // ok flag or failure reason differ
  struct Mismatch {
    int state;
    cgopt::StepFailure reference, test;
  };
  std::vector<Mismatch> mismatch_list;
};

std::string outcome_name(cgopt::StepFailure f) {
  return f == cgopt::StepFailure::kNone ? "ok" : cgopt::to_string(f);
}

Comparison compare(const std::vector<StepOutcome>& test, const std::vector<StepOutcome>& ref) {
  Comparison c;
  std::vector<double> errors;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (test[i].ok != ref[i].ok || test[i].failure != ref[i].failure) {
      ++c.mismatches;
      c.mismatch_list.push_back({static_cast<int>(i), ref[i].failure, test[i].failure});
      continue;
    }
    if (!ref[i].ok) continue;
    ++c.compared;
    const double e = state_difference(test[i].next, ref[i].next);
    errors.push_back(e);
    if (e > c.max_error || c.worst_state < 0) {
      c.max_error = std::max(c.max_error, e);
      c.worst_state = static_cast<int>(i);
    }
  }
  if (!errors.empty()) c.median_error = median(errors);
  return c;
}

/// Seconds for one pass over `states`; `sink` keeps the work observable.
double time_pass(StepSimulator& sim, const std::vector<WalkerState>& states, const Action& a, double& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const WalkerState& s : states) {
    const StepOutcome o = sim.step(s, a);
    sink += o.duration + o.next.dtheta1;
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(t1 - t0).count();
}

struct Timing {
  double best_us = 0.0;    // per step
  double median_us = 0.0;  // per step
};

Timing summarize(const std::vector<double>& pass_seconds, std::size_t steps) {
  Timing t;
  const double per = 1e6 / static_cast<double>(steps);
  t.best_us = *std::min_element(pass_seconds.begin(), pass_seconds.end()) * per;
  t.median_us = median(pass_seconds) * per;
  return t;
}

struct Result {
  Config config;
  Comparison error;
  Timing kept, all;
  /// The target: >= kTargetStepsPerSecond (best pass), error <= kTargetError, no mismatch.
  bool meets_target() const {
    return 1e6 / kept.best_us >= kTargetStepsPerSecond && error.max_error <= kTargetError &&
           error.mismatches == 0;
  }
};

// ---- machine and build info ----

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string v = line.substr(colon + 1);
        v.erase(0, v.find_first_not_of(" \t"));
        return v;
      }
    }
  return "unknown";
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  if (f >> a >> b >> c) return a + " " + b + " " + c;
  return "unknown";
}

std::string build_type() {
#if defined(__OPTIMIZE__) && defined(NDEBUG)
  return "optimized, NDEBUG (Release)";
#elif defined(__OPTIMIZE__)
  return "optimized, assertions on";
#else
  return "not optimized (Debug): timings are not meaningful";
#endif
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) try {
  const Options opt = parse_options(argc, argv);
  const std::string load_at_start = load_average();
  cgopt::ModelParams model;  // paper: m = mh = 2 kg, a = b = 0.5 m
  model.toe_extension = opt.toe_extension;
  const cgopt::ControlParams control;  // paper: kp = 100, kd = 10
  const cgopt::Terrain terrain = cgopt::Terrain::flat();
  Action action;
  action.alpha_des = opt.alpha_deg * cgopt::kDeg;
  action.impulse = opt.impulse;

  const std::vector<WalkerState> states = draw_states(model, terrain, opt.states, opt.seed);

  // Reference, and its cross-check with the other integrator at the same tolerance.
  StepSimulator ref_sim(model, control, terrain,
                        simulator_params(IntegratorKind::kCvode, opt.ref_tol, opt.ref_tol));
  const std::vector<StepOutcome> ref = run_all(ref_sim, states, action);
  StepSimulator check_sim(model, control, terrain,
                          simulator_params(IntegratorKind::kOdeint, opt.ref_tol, opt.ref_tol));
  const Comparison ref_check = compare(run_all(check_sim, states, action), ref);
  constexpr double kAgreement = 1e-9;  // the two integrators at ref_tol must agree to this
  const bool ref_agrees = ref_check.mismatches == 0 && ref_check.max_error <= kAgreement;

  std::vector<WalkerState> kept;
  std::vector<int> reason_counts(cgopt::kNumStepFailures, 0);
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (ref[i].ok) kept.push_back(states[i]);
    ++reason_counts[static_cast<int>(ref[i].failure)];
  }
  if (kept.empty()) throw std::runtime_error("no state's reference step succeeds: nothing to time");

  const cgopt::IntegratorParams defaults;
  std::vector<Config> configs;
  for (IntegratorKind kind : opt.kinds)
    for (double rtol : opt.rtols) {
      Config c;
      c.kind = kind;
      c.rtol = rtol;
      c.atol = rtol * opt.atol_ratio;
      c.is_default = kind == defaults.kind && c.rtol == defaults.rtol &&
                     std::abs(c.atol - defaults.atol) <= 1e-3 * defaults.atol &&
                     opt.graze_samples == defaults.graze_samples;
      configs.push_back(c);
    }

  // Accuracy, then timing round-robin over the configurations.
  std::vector<Result> results(configs.size());
  std::vector<std::unique_ptr<StepSimulator>> sims;
  for (std::size_t k = 0; k < configs.size(); ++k) {
    sims.push_back(std::make_unique<StepSimulator>(
        model, control, terrain,
        simulator_params(configs[k].kind, configs[k].rtol, configs[k].atol, opt.graze_samples)));
    results[k].config = configs[k];
    results[k].error = compare(run_all(*sims[k], states, action), ref);  // also warms up
  }
  std::vector<std::vector<double>> kept_s(configs.size()), all_s(configs.size());
  double sink = 0.0;
  for (int rep = 0; rep < opt.reps; ++rep)
    for (std::size_t k = 0; k < configs.size(); ++k) {
      kept_s[k].push_back(time_pass(*sims[k], kept, action, sink));
      all_s[k].push_back(time_pass(*sims[k], states, action, sink));
    }
  for (std::size_t k = 0; k < configs.size(); ++k) {
    results[k].kept = summarize(kept_s[k], kept.size());
    results[k].all = summarize(all_s[k], states.size());
  }

  // ---- human output ----
  const std::string cpu = cpu_model();
  const unsigned ncores = std::thread::hardware_concurrency();
  const std::string date = utc_now();
  std::printf("bench_step: one step of the paper walker, flat ground, one thread\n");
  std::printf("  %s | %u cores | %s | cgopt %s | SUNDIALS %s | Boost %s | %s\n", cpu.c_str(), ncores,
              build_type().c_str(), cgopt::kVersion, SUNDIALS_VERSION, BOOST_LIB_VERSION, date.c_str());
  std::printf("  load average at start: %s (timings are best of %d passes; other load makes them noisy)\n",
              load_at_start.c_str(), opt.reps);
  std::printf(
      "  %d states (seed %llu), alpha_des = %g deg, impulse = %g kg m/s, max_step = %g s, "
      "graze_samples = %d\n",
      opt.states, static_cast<unsigned long long>(opt.seed), opt.alpha_deg, opt.impulse, defaults.max_step,
      opt.graze_samples);
  std::printf("  reference outcomes (cvode %.0e):", opt.ref_tol);
  for (int f = 0; f < cgopt::kNumStepFailures; ++f)
    if (reason_counts[f])
      std::printf(" %s %d", outcome_name(static_cast<cgopt::StepFailure>(f)).c_str(), reason_counts[f]);
  std::printf("\n  timed: the %zu states whose reference step succeeds\n", kept.size());
  std::printf(
      "  reference check: odeint %.0e vs cvode %.0e: max next-state difference %.2e over %d "
      "steps, %d outcome mismatches: %s %.0e\n\n",
      opt.ref_tol, opt.ref_tol, ref_check.max_error, ref_check.compared, ref_check.mismatches,
      ref_agrees ? "they agree to" : "they DISAGREE: the reference is not trustworthy to", kAgreement);
  std::printf("  %-10s %7s %7s %8s %9s %8s %9s %9s %9s %5s %6s\n", "integrator", "rtol", "atol", "best us",
              "median us", "steps/s", "all-st us", "error", "med. err", "mism.", "target");
  for (const Result& r : results)
    std::printf("  %-10s %7.0e %7.0e %8.2f %9.2f %8.0f %9.2f %9.2e %9.2e %5d %6s%s\n",
                cgopt::to_string(r.config.kind).c_str(), r.config.rtol, r.config.atol, r.kept.best_us,
                r.kept.median_us, 1e6 / r.kept.best_us, r.all.best_us, r.error.max_error,
                r.error.median_error, r.error.mismatches, r.meets_target() ? "met" : "-",
                r.config.is_default ? "  (default)" : "");
  for (const Result& r : results)
    for (const Comparison::Mismatch& m : r.error.mismatch_list)
      std::printf("  mismatch: %s %.0e, state %d: reference %s, this %s\n",
                  cgopt::to_string(r.config.kind).c_str(), r.config.rtol, m.state,
                  outcome_name(m.reference).c_str(), outcome_name(m.test).c_str());
  std::printf(
      "\n  best/median us: per step over the timed states; steps/s: per core, best pass;\n"
      "  all-st us: per step over all %d states; error / med. err: max / median over the states\n"
      "  of the max-abs next-state difference from the reference; mism.: outcome mismatches;\n"
      "  target: >= %.0f steps/s per core, error <= %.0e and no mismatch\n",
      opt.states, kTargetStepsPerSecond, kTargetError);
  for (const Result& r : results)
    if (r.config.is_default)
      std::printf("  the default configuration %s the target\n",
                  r.meets_target() ? "meets" : "does NOT meet");

  // ---- JSON ----
  std::ostringstream j;
  j << "{\n  \"benchmark\": \"bench_step\",\n  \"date_utc\": " << json_string(date)
    << ",\n  \"target\": {\"steps_per_s_per_core\": " << json_number(kTargetStepsPerSecond)
    << ", \"max_error\": " << json_number(kTargetError) << ", \"mismatches\": 0}"
    << ",\n  \"machine\": {\"cpu_model\": " << json_string(cpu) << ", \"nproc\": " << ncores
    << ", \"load_average_at_start\": " << json_string(load_at_start) << "},\n"
    << "  \"build\": {\"type\": " << json_string(build_type())
    << ", \"compiler\": " << json_string(__VERSION__) << ", \"cgopt\": " << json_string(cgopt::kVersion)
    << ", \"sundials\": " << json_string(SUNDIALS_VERSION)
    << ", \"boost\": " << json_string(BOOST_LIB_VERSION) << "},\n"
    << "  \"setup\": {\"terrain\": \"flat\", \"model\": \"paper\", \"kp\": " << json_number(control.kp)
    << ", \"kd\": " << json_number(control.kd) << ", \"alpha_des_deg\": " << json_number(opt.alpha_deg)
    << ", \"impulse\": " << json_number(opt.impulse) << ", \"states\": " << opt.states
    << ", \"seed\": " << opt.seed << ", \"reps\": " << opt.reps << ", \"threads\": 1"
    << ", \"max_step\": " << json_number(defaults.max_step) << ", \"graze_samples\": " << opt.graze_samples
    << "},\n"
    << "  \"reference\": {\"integrator\": \"cvode\", \"rtol\": " << json_number(opt.ref_tol)
    << ", \"atol\": " << json_number(opt.ref_tol) << ", \"ok_states\": " << kept.size()
    << ", \"outcomes\": {";
  bool first = true;
  for (int f = 0; f < cgopt::kNumStepFailures; ++f)
    if (reason_counts[f]) {
      j << (first ? "" : ", ") << json_string(outcome_name(static_cast<cgopt::StepFailure>(f))) << ": "
        << reason_counts[f];
      first = false;
    }
  j << "},\n    \"check_against_odeint_same_tol\": {\"max_error\": " << json_number(ref_check.max_error)
    << ", \"mismatches\": " << ref_check.mismatches << ", \"agree\": " << (ref_agrees ? "true" : "false")
    << "}},\n  \"configurations\": [\n";
  for (std::size_t k = 0; k < results.size(); ++k) {
    const Result& r = results[k];
    j << "    {\"integrator\": " << json_string(cgopt::to_string(r.config.kind))
      << ", \"rtol\": " << json_number(r.config.rtol) << ", \"atol\": " << json_number(r.config.atol)
      << ", \"default\": " << (r.config.is_default ? "true" : "false")
      << ", \"meets_target\": " << (r.meets_target() ? "true" : "false")
      << ", \"us_per_step_best\": " << json_number(r.kept.best_us)
      << ", \"us_per_step_median\": " << json_number(r.kept.median_us)
      << ", \"steps_per_s_per_core_best\": " << json_number(1e6 / r.kept.best_us)
      << ", \"steps_per_s_per_core_median\": " << json_number(1e6 / r.kept.median_us)
      << ", \"all_states_us_per_step_best\": " << json_number(r.all.best_us)
      << ", \"all_states_us_per_step_median\": " << json_number(r.all.median_us)
      << ", \"max_error\": " << json_number(r.error.max_error)
      << ", \"median_error\": " << json_number(r.error.median_error)
      << ", \"worst_state\": " << r.error.worst_state << ", \"compared\": " << r.error.compared
      << ", \"mismatches\": " << r.error.mismatches << ", \"mismatch_states\": [";
    for (std::size_t m = 0; m < r.error.mismatch_list.size(); ++m) {
      const Comparison::Mismatch& mm = r.error.mismatch_list[m];
      j << (m ? ", " : "") << "{\"state\": " << mm.state
        << ", \"reference\": " << json_string(outcome_name(mm.reference))
        << ", \"this\": " << json_string(outcome_name(mm.test)) << "}";
    }
    j << "]}" << (k + 1 < results.size() ? ",\n" : "\n");
  }
  j << "  ],\n  \"sink\": " << json_number(sink) << "\n}\n";

  const std::filesystem::path path(opt.json);
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + opt.json);
  out << j.str();
  std::printf("  JSON: %s\n", opt.json.c_str());
  return 0;
} catch (const std::exception& e) {
  std::cerr << "bench_step: " << e.what() << "\n";
  return 1;
}
