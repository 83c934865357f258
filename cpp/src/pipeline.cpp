#include "cgopt/pipeline.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <ostream>
#include <sstream>

#include "cgopt/controllers.hpp"
#include "cgopt/run_files.hpp"
#include "cgopt/terrain_stats.hpp"
#include "cgopt/transition_builder.hpp"
#include "cgopt/trial_metrics.hpp"
#include "cgopt/version.hpp"

namespace cgopt {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Progress of a long loop: a redrawn bar on a terminal, a plain line every few seconds otherwise.
class ProgressReporter {
 public:
  ProgressReporter(std::ostream& log, std::string what, bool bar, int verbosity)
      : log_(log), what_(std::move(what)), bar_(bar), quiet_(verbosity == 0) {}
  void update(double done, double total, const char* unit) {
    if (quiet_) return;
    const double t = seconds_since(start_);
    if (!bar_ && t - last_line_ < 5.0 && done < total) return;
    last_line_ = t;
    const double rate = t > 0 ? done / t : 0.0;
    const double left = rate > 0 ? (total - done) / rate : 0.0;
    const double frac = total > 0 ? done / total : 1.0;
    std::ostringstream s;
    s << what_ << " " << std::fixed << std::setprecision(1) << 100.0 * frac << "% " << std::setprecision(0)
      << rate << " " << unit << "/s, " << std::setprecision(0) << left << " s left";
    if (bar_) {
      const int width = 30, filled = static_cast<int>(frac * width);
      log_ << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << s.str() << "   "
           << std::flush;
    } else {
      log_ << s.str() << "\n" << std::flush;
    }
  }
  void done() {
    if (!quiet_ && bar_) log_ << "\n";
  }

 private:
  std::ostream& log_;
  std::string what_;
  bool bar_, quiet_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  double last_line_ = -1e9;
};

std::string transitions_cache_path(const Config& c, const fs::path& dir) {
  if (c.transitions_cache == "none") return "";
  if (c.transitions_cache == "auto") return (dir / "transitions.trn").string();
  return c.transitions_cache;
}

/// The transitions: from the cache when it matches, else built (and cached).
Transitions obtain_transitions(const Config& c, const Terrain& terrain, const RunOptions& opt,
                               const fs::path& dir, std::ostream& log, json& summary, bool may_build) {
  const std::string identity = transitions_identity(c.model, c.control, terrain, c.simulator, c.mesh, c.actions);
  const std::string cache = transitions_cache_path(c, dir);
  // An interrupted build leaves its finished nodes here (build_checkpoint.hpp); kept until the
  // cache file is written, so a kill at any moment loses at most checkpoint_interval of work.
  const std::string checkpoint = cache.empty() ? "" : cache + ".partial";
  json& info = summary["transitions"];
  if (!cache.empty() && fs::exists(cache)) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      Transitions T = Transitions::load(cache, identity);
      info["source"] = "cache";
      info["load_seconds"] = seconds_since(t0);
      if (opt.verbosity > 0) log << "transitions: loaded " << cache << "\n";
      std::error_code ec;
      fs::remove(checkpoint, ec);  // a stale checkpoint of a finished build
      return T;
    } catch (const TransitionsFileError& e) {
      info["cache_rejected"] = e.what();
      if (opt.verbosity > 0) log << "transitions: cache not used (" << e.what() << "), rebuilding\n";
    }
  }
  if (!may_build) throw std::runtime_error("no transitions cache matching this configuration at '" + cache +
                                           "': run the build stage first");
  ProgressReporter progress(log, "build", opt.progress_bar, opt.verbosity);
  BuildReport report;
  BuildOptions bo;
  bo.threads = opt.threads;
  bo.progress = [&](std::int64_t done, std::int64_t total) {
    const std::int64_t resumed = report.resumed_nodes * c.actions.size();  // set before the first call
    progress.update(static_cast<double>(done - resumed), static_cast<double>(total - resumed), "steps");
    return !(opt.interrupted && opt.interrupted());
  };
  bo.checkpoint_path = checkpoint;
  bo.checkpoint_interval = opt.checkpoint_interval;
  bo.remove_checkpoint = false;
  bo.log = [&](const std::string& m) {
    if (opt.verbosity > 0) log << "transitions: " << m << "\n";
  };
  bo.report = &report;
  const auto t0 = std::chrono::steady_clock::now();
  Transitions T;
  try {
    T = build_transitions(c.model, c.control, terrain, c.simulator, c.mesh, c.actions, bo);
  } catch (const BuildCancelled&) {
    progress.done();
    throw RunInterrupted(
        "interrupted during the transition build; " +
        (report.checkpoint_nodes > 0 ? std::to_string(report.checkpoint_nodes) + " of " +
                                           std::to_string(c.mesh.num_nodes()) + " nodes are saved in the checkpoint " +
                                           checkpoint + " (the next run resumes from it)"
                                     : std::string("nothing was saved")));
  }
  progress.done();
  const double secs = seconds_since(t0);
  info["source"] = report.resumed_nodes > 0 ? "resumed" : "built";
  info["build_seconds"] = secs;
  info["steps_per_second"] = static_cast<double>(report.built_nodes) * T.num_actions / secs;
  info["built_nodes"] = report.built_nodes;
  info["resumed_nodes"] = report.resumed_nodes;
  if (!report.checkpoint.empty()) info["checkpoint"] = report.checkpoint;
  if (report.exceptions > 0) info["exceptions"] = report.exceptions;
  if (report.first_failure_row >= 0)
    info["first_integrator_failure"] = {{"node", report.first_failure_row / T.num_actions},
                                        {"action", report.first_failure_row % T.num_actions},
                                        {"message", report.first_failure_message}};
  if (!cache.empty()) {
    T.save(cache);
    info["cache"] = cache;
    std::error_code ec;
    fs::remove(checkpoint, ec);
  }
  return T;
}

json outcome_summary(const Transitions& T) {
  const std::vector<std::int64_t> counts = outcome_counts(T);
  json j;
  for (int i = 0; i < kNumStepFailures; ++i)
    if (counts[i]) j[to_string(static_cast<StepFailure>(i))] = counts[i];
  if (counts[kLeftMesh]) j["left_mesh"] = counts[kLeftMesh];
  if (counts[kInvalidNode]) j["invalid_node"] = counts[kInvalidNode];
  return j;
}

Controller make_controller(const Config& c, const StepSimulator& sim, const Terrain& terrain,
                           std::shared_ptr<const PolicyTable> table) {
  switch (c.controller) {
    case ControllerKind::kPolicyBarycentric:
      return policy_controller(c.model, terrain, table, PolicyInterpolation::kBarycentric, c.action);
    case ControllerKind::kPolicyBarycentricRaw:
      return policy_controller(c.model, terrain, table, PolicyInterpolation::kBarycentricRaw, c.action);
    case ControllerKind::kPolicyNearest:
      return policy_controller(c.model, terrain, table, PolicyInterpolation::kNearest, c.action);
    case ControllerKind::kValueLookahead: return value_lookahead_controller(sim, table);
    case ControllerKind::kOneStep:
      return one_step_planner(sim, paper_one_step_sequence(c.one_step_nominal_deg, c.one_step_spread_deg),
                              c.action.impulse);
    case ControllerKind::kNStep: return n_step_planner(sim, c.actions, c.planner_horizon);
    case ControllerKind::kFixed: return fixed_action(c.action);
  }
  throw std::logic_error("unknown controller");
}

std::string steps_csv(const TrialResult& r, const ModelParams& model, const Terrain& terrain) {
  std::ostringstream csv;
  csv.precision(12);
  csv << "step,t_start,duration,x,foothold_h,step_length,alpha_des,impulse,ok,failure,x2,dtheta1,"
         "dtheta2,energy_pre_strike,toe_off_work,collision_loss,launch_kinetic,launch_potential,"
         "hip_work,energy_end,rise,ledger_residual\n";
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const TrialStep& st = r.steps[i];
    const StepOutcome& o = st.outcome;
    const StepEnergy& e = st.energy;
    const MeshCoords m = o.start.to_mesh(model, terrain);
    csv << i << "," << st.t_start << "," << o.duration << "," << o.start.x << "," << terrain.height(o.start.x)
        << "," << o.distance << "," << st.action.alpha_des << "," << st.action.impulse << "," << (o.ok ? 1 : 0)
        << "," << to_string(o.failure) << "," << m.x2 << "," << m.dtheta1 << "," << m.dtheta2 << ","
        << e.pre_strike << "," << e.toe_off_work << "," << e.collision_loss << "," << e.launch_kinetic
        << "," << e.launch_potential << "," << e.hip_work << "," << e.end << "," << e.rise << ","
        << e.residual() << "\n";
  }
  return csv.str();
}
}  // namespace

std::string run_pipeline(const Config& c, const RunOptions& opt, std::ostream& log) {
  const fs::path dir(opt.output_dir.empty() ? c.output_dir : opt.output_dir);
  fs::create_directories(dir);
  write_file_atomically((dir / "config.resolved.ini").string(), c.to_ini());
  const Terrain terrain = c.terrain.build();
  json summary;
  summary["cgopt_version"] = kVersion;
  summary["stages"] = {{"build", opt.build}, {"solve", opt.solve}, {"simulate", opt.simulate}};
  summary["model"] = {{"toe_extension", to_string(c.model.toe_extension)},
                      {"toe_off", to_string(c.model.toe_off)}};
  const auto t_run = std::chrono::steady_clock::now();

  const bool policy_needed =
      opt.solve || (opt.simulate && (needs_policy(c.controller) || c.start_from_best_node));
  std::shared_ptr<PolicyTable> table;
  if (opt.build || policy_needed) {
    const Transitions T = obtain_transitions(c, terrain, opt, dir, log, summary, opt.build);
    summary["transitions"]["rows"] = T.num_rows();
    summary["transitions"]["memory_bytes"] = T.memory_bytes();
    summary["transitions"]["outcomes"] = outcome_summary(T);
    if (policy_needed) {
      SolverParams sp = c.solver;
      sp.threads = opt.threads;
      sp.progress = [&](int it, double residual) {
        if (opt.verbosity > 1) log << "solve: sweep " << it << " residual " << residual << "\n";
        return !(opt.interrupted && opt.interrupted());
      };
      const Solution sol = value_iteration(T, sp);
      if (opt.interrupted && opt.interrupted()) throw RunInterrupted("interrupted during value iteration");
      const std::vector<bool> walking = walking_set(T, sol.policy);
      std::vector<std::uint8_t> walking_u8(walking.begin(), walking.end());
      const auto n = static_cast<std::int64_t>(sol.value.size());
      write_file_atomically((dir / "value.npy").string(), npy_bytes(sol.value, {n}));
      write_file_atomically((dir / "policy.npy").string(), npy_bytes(sol.policy, {n}));
      write_file_atomically((dir / "walking.npy").string(), npy_bytes(walking_u8, {n}));
      write_file_atomically((dir / "residuals.npy").string(),
                            npy_bytes(sol.residuals, {static_cast<std::int64_t>(sol.residuals.size())}));
      std::int64_t walking_count = 0;
      for (bool w : walking) walking_count += w;
      double vmax = 0.0;
      for (double v : sol.value) vmax = std::max(vmax, v);
      summary["solve"] = {{"method", to_string(c.solver.method)}, {"iterations", sol.iterations},
                          {"converged", sol.converged}, {"residual", sol.residuals.empty() ? 0.0 : sol.residuals.back()},
                          {"seconds", sol.seconds}, {"walking_nodes", walking_count}, {"value_max", vmax}};
      if (opt.verbosity > 0)
        log << "solve: " << to_string(c.solver.method) << " " << sol.iterations << " sweeps, residual "
            << (sol.residuals.empty() ? 0.0 : sol.residuals.back()) << (sol.converged ? " (converged)" : " (NOT converged)")
            << ", " << walking_count << " walking nodes, " << sol.seconds << " s\n";
      table = std::make_shared<PolicyTable>(PolicyTable{c.mesh, c.actions, sol.policy, sol.value, c.solver.gamma});
    }
  }

  if (opt.simulate) {
    StepSimulator sim(c.model, c.control, terrain, c.simulator);
    const Controller controller = make_controller(c, sim, terrain, table);
    MeshCoords start = c.initial;
    if (c.start_from_best_node) {
      const auto best = std::max_element(table->value.begin(), table->value.end()) - table->value.begin();
      start = Mesh(c.mesh).node_coords(best);
      summary["trial"]["start_node"] = best;
    }
    const WalkerState s0 = WalkerState::from_mesh(c.model, terrain, start);
    const auto t0 = std::chrono::steady_clock::now();
    const TrialResult r = run_trial(sim, s0, controller, c.trial);
    write_file_atomically((dir / "steps.csv").string(), steps_csv(r, c.model, terrain));
    const TrialMetrics tm = trial_metrics(r, terrain);
    summary["trial"].update({{"controller", to_string(c.controller)}, {"time", r.time}, {"steps", r.successful_steps()},
                        {"distance", r.distance}, {"fell", r.fell}, {"failure", to_string(r.failure)},
                        {"speed", tm.speed}, {"step_height_sd", tm.step_height_sd},
                        {"step_length_mean", tm.step_length_mean}, {"alpha_sd", tm.alpha_sd},
                        {"alpha_des_mean", tm.alpha_des_mean}, {"alpha_des_sd", tm.alpha_des_sd},
                        {"seconds", seconds_since(t0)}});
    if (opt.verbosity > 1)
      for (std::size_t i = 0; i < r.steps.size(); ++i) {
        const auto& st = r.steps[i];
        log << "step " << i << " t=" << st.t_start << " x=" << st.outcome.start.x << " len=" << st.outcome.distance
            << " alpha_des=" << st.action.alpha_des * 180 / M_PI << " deg " << (st.outcome.ok ? "ok" : to_string(st.outcome.failure))
            << "\n";
      }
    if (opt.verbosity > 0)
      log << "trial (" << to_string(c.controller) << "): walked " << r.time << " s, " << r.successful_steps()
          << " steps, " << r.distance << " m" << (r.fell ? ", fell: " + to_string(r.failure) : ", did not fall") << "\n";
  }
  summary["seconds"] = seconds_since(t_run);
  const std::string text = summary.dump(2) + "\n";
  write_file_atomically((dir / "summary.json").string(), text);
  if (opt.verbosity > 0) log << "run folder: " << dir.string() << "\n";
  return text;
}

std::string run_scan(const Config& c, const RunOptions& opt, std::ostream& log) {
  const fs::path dir(opt.output_dir.empty() ? c.output_dir : opt.output_dir);
  fs::create_directories(dir);
  write_file_atomically((dir / "config.resolved.ini").string(), c.to_ini());
  json probes = json::array();
  std::ostringstream csv;
  csv.precision(10);
  csv << "scale,walks,time,steps,failure,value_max,height_sd,max_to_min,gap_mean,gap_max\n";
  // One probe: a full run at this scale, judged by the trial from the best node.
  auto walks_at = [&](double scale) {
    Config cc = c;
    cc.terrain.family.scale = scale;
    cc.start_from_best_node = true;
    std::ostringstream name;
    name << "scale_" << scale;
    RunOptions o = opt;
    o.output_dir = (dir / "scan" / name.str()).string();
    o.build = o.solve = o.simulate = true;
    o.verbosity = std::max(0, opt.verbosity - 1);
    const json summary = json::parse(run_pipeline(cc, o, log));
    const TerrainStats st = terrain_stats(cc.terrain.build());
    const json& trial = summary["trial"];
    const bool walks = !trial["fell"].get<bool>();
    probes.push_back({{"scale", scale}, {"walks", walks}, {"time", trial["time"]}, {"steps", trial["steps"]},
                      {"failure", trial["failure"]}, {"value_max", summary["solve"]["value_max"]},
                      {"height_sd", st.detrended.sd}, {"max_to_min", st.detrended.max_to_min},
                      {"gap_mean", st.gap_mean}, {"gap_max", st.gap_max}});
    csv << scale << "," << walks << "," << trial["time"].get<double>() << "," << trial["steps"].get<long>() << ","
        << trial["failure"].get<std::string>() << "," << summary["solve"]["value_max"].get<double>() << ","
        << st.detrended.sd << "," << st.detrended.max_to_min << "," << st.gap_mean << "," << st.gap_max << "\n";
    if (opt.verbosity > 0)
      log << "scan: scale " << scale << (walks ? " walks" : " falls") << " (" << trial["time"].get<double>() << " s)\n";
    return walks;
  };
  double best = 0.0, first_fail = -1.0;
  if (!walks_at(0.0)) {
    first_fail = 0.0;
  } else if (walks_at(c.scan_max_scale)) {
    best = c.scan_max_scale;
  } else {
    double lo = 0.0, hi = c.scan_max_scale;
    for (int i = 0; i < c.scan_iterations; ++i) {
      const double mid = 0.5 * (lo + hi);
      (walks_at(mid) ? lo : hi) = mid;
    }
    best = lo;
    first_fail = hi;
  }
  json out = {{"cgopt_version", kVersion}, {"terrain_type", c.terrain.type}, {"largest_walking_scale", best},
              {"first_failing_scale", first_fail < 0 ? json(nullptr) : json(first_fail)}, {"probes", probes}};
  const std::string text = out.dump(2) + "\n";
  write_file_atomically((dir / "scan.csv").string(), csv.str());
  write_file_atomically((dir / "scan.json").string(), text);
  if (opt.verbosity > 0) log << "scan: largest walking scale " << best << "; run folder " << dir.string() << "\n";
  return text;
}

}  // namespace cgopt
