#include "cgopt/job/pipeline.hpp"

#include <chrono>
#include <memory>
#include <ostream>

#include "cgopt/core/parameter_json.hpp"
#include "cgopt/core/run_files.hpp"
#include "cgopt/core/version.hpp"
#include "cgopt/model/rimless_wheel_on_terrain.hpp"

#include "pipeline_stages.hpp"
#include "stopwatch.hpp"

namespace cgopt {

void RunOptions::select_stages(const std::string& stage) {
  if (stage != "all" && stage != "build" && stage != "solve" && stage != "simulate")
    throw std::invalid_argument("stage must be all, build, solve or simulate, got '" + stage + "'");
  build = stage == "all" || stage == "build";
  solve = stage == "all" || stage == "solve";
  simulate = stage == "all" || stage == "simulate";
}
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace detail {

namespace {
/// Refuses (std::invalid_argument) a run folder that is a file, and an explicit transitions cache
/// that is a folder or lies in a folder that does not exist: before anything is written.
void check_output_paths(const Config& c, const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::invalid_argument("the run folder " + dir.string() + " exists and is not a folder");
  if (c.transitions_cache == "auto" || c.transitions_cache == "none") return;
  const fs::path cache(c.transitions_cache);
  if (fs::is_directory(cache, ec))
    throw std::invalid_argument("[output] transitions_cache = " + cache.string() +
                                " is a folder: name a file in it (or use auto, <dir>/transitions.trn)");
  const fs::path folder = cache.has_parent_path() ? cache.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec))
    throw std::invalid_argument("[output] transitions_cache = " + cache.string() + ": its folder " +
                                folder.string() + " does not exist (create it first, or use auto)");
}
}  // namespace

void stop_alike_if_refused(const ProcessGroup* group, const std::string& refused,
                           const std::string& elsewhere) {
  if (group && group->size() > 1 && group->max_over_ranks(refused.empty() ? 0 : 1) != 0)
    throw AgreedStop(1, refused.empty() ? elsewhere : refused);
}

RunFolder prepare_run_folder(const Config& c, const RunOptions& opt, bool uses_cache) {
  RunFolder run;
  run.dir = opt.output_dir.empty() ? c.output_dir : opt.output_dir;
  check_output_paths(c, run.dir);
  fs::create_directories(run.dir);  // by every rank: each may keep its build checkpoint there
  const ProcessGroup* group = opt.processes.get();
  const std::string cache =
      uses_cache && c.transitions_cache != "auto" ? transitions_cache_path(c, run.dir) : "";
  // Rank 0 locks for the whole run: the other ranks belong to it (and write only their own files).
  std::string refused;
  if (is_root(group)) {
    try {
      run.locks.push_back(
          std::make_unique<FileLock>((run.dir / "run.lock").string(), "the run folder " + run.dir.string()));
      if (!cache.empty())
        run.locks.push_back(std::make_unique<FileLock>(cache + ".lock", "the transitions cache " + cache));
    } catch (const std::runtime_error& e) {
      if (!group || group->size() == 1) throw;
      refused = e.what();
    }
  }
  stop_alike_if_refused(group, refused, "stopped: rank 0 could not lock the run folder");
  if (!is_root(group)) return run;
  // Under the locks no other run writes here: a temporary file of a process that is gone is debris.
  remove_stale_temporaries(run.dir.string());
  if (!cache.empty()) {
    const fs::path p(cache);
    remove_stale_temporaries(p.has_parent_path() ? p.parent_path().string() : ".", p.filename().string());
  }
  Config resolved = c;
  resolved.output_dir = run.dir.string();  // the folder actually used (-o), so a rerun writes here
  write_file_atomically((run.dir / "config.resolved.ini").string(), resolved.to_ini());
  return run;
}

namespace {
/// What every summary.json holds besides the stages' parts.
json summary_header(const Config& c, const RunOptions& opt) {
  json summary;
  summary["cgopt_version"] = kVersion;
  summary["stages"] = {{"build", opt.build}, {"solve", opt.solve}, {"simulate", opt.simulate}};
  if (c.walker == WalkerKind::kRimlessWheel) {  // the compass gait's sections do not apply
    summary["model"] = fields_json(c.rimless);
    summary["model"]["walker"] = enum_name(c.walker);
    return summary;
  }
  summary["model"] = fields_json(c.model);
  summary["control"] = fields_json(c.control);
  return summary;
}

/// Summary: the run's time, then summary.json; returns its text.
std::string summary_stage(json& summary, std::chrono::steady_clock::time_point t_run, const fs::path& dir,
                          const RunOptions& opt, std::ostream& log) {
  summary["seconds"] = seconds_since(t_run);
  const std::string text = summary.dump(2) + "\n";
  write_file_atomically((dir / "summary.json").string(), text);
  if (opt.verbosity > 0) log << "run folder: " << dir.string() << "\n";
  return text;
}
}  // namespace
}  // namespace detail

std::string run_pipeline(const Config& c, const RunOptions& opt, std::ostream& log) {
  const detail::RunFolder folder = detail::prepare_run_folder(c, opt);
  const fs::path& dir = folder.dir;
  json summary = detail::summary_header(c, opt);
  const auto t_run = std::chrono::steady_clock::now();
  if (c.walker == WalkerKind::kRimlessWheel && !c.walker_on_terrain()) {
    detail::walker_stages(c, opt, dir, log, summary);
    if (!is_root(opt.processes.get())) return "";
    return detail::summary_stage(summary, t_run, dir, opt, log);
  }
  if (c.terrain.stochastic()) {
    detail::stochastic_stages(c, opt, dir, log, summary);
    if (!is_root(opt.processes.get())) return "";
    return detail::summary_stage(summary, t_run, dir, opt, log);
  }
  const bool petsc = c.solver.method == SolverMethod::kPetsc;
  if (petsc && !opt.petsc_solver)
    throw std::invalid_argument(
        "[solver] method = petsc needs cg_solve built with PETSc (docs/mpi.md); this one was not");
  const Terrain terrain = c.terrain.build();
  // The rimless wheel on this terrain (Config::walker_on_terrain), or none: the compass gait.
  std::unique_ptr<const Walker> walker;
  if (c.walker == WalkerKind::kRimlessWheel)
    walker = std::make_unique<RimlessWheelOnTerrain>(c.rimless, terrain);

  const bool policy_needed =
      opt.solve || (opt.simulate && (needs_policy(c.controller) || c.start_from_best_node));
  if (c.refined()) {  // the compass gait's MDP: the build and the solve are one refinement
    std::shared_ptr<const PolicyTable> table;
    if (opt.build || policy_needed) table = detail::refined_mdp_stages(c, terrain, opt, dir, log, summary);
    if (!is_root(opt.processes.get())) return "";  // the other ranks only step the refinement's rows
    if (opt.simulate) detail::simulate_stage(c, terrain, table, opt, dir, log, summary);
    return detail::summary_stage(summary, t_run, dir, opt, log);
  }
  std::shared_ptr<const Solution> sol;
  if (opt.build || policy_needed) {  // the transitions are freed before the trial
    // A distributed run keeps each rank's rows where they were built, unless an in-process
    // solver needs them all on rank 0.
    const auto place = petsc || !policy_needed ? RowsPlace::kRanks : RowsPlace::kRoot;
    const Transitions T =
        walker ? detail::walker_transitions_stage(c, *walker, opt, dir, log, summary, opt.build, place)
               : detail::transitions_stage(c, terrain, opt, dir, log, summary, opt.build, place);
    // Rank 0 alone runs the later stages, but every rank takes part in a PETSc solve.
    if (!is_root(opt.processes.get()) && !(petsc && policy_needed)) return "";
    if (policy_needed) sol = detail::solve_stage(c, T, opt, dir, log, summary);
    if (sol && !walker && opt.simulate && needs_policy(c.controller) && T.whole() &&
        is_root(opt.processes.get()))
      detail::predict_stage(c, terrain, T, *sol, opt, log, summary);
  }
  if (!is_root(opt.processes.get())) return "";  // no build: nothing for the other ranks
  // A trial alone (a fixed controller, no solve): its steps.csv is the run folder's only output.
  if (opt.simulate && !sol)
    detail::remove_other_runs_files(dir, detail::RunOutputs{detail::RunKind::kMdp, /*solve=*/false});
  if (opt.simulate && walker) detail::walker_trial_stage(c, *walker, sol, opt, dir, log, summary);
  if (opt.simulate && !walker)
    detail::simulate_stage(c, terrain, sol ? detail::compass_gait_policy(c, *sol) : nullptr, opt, dir, log,
                           summary);
  return detail::summary_stage(summary, t_run, dir, opt, log);
}

}  // namespace cgopt
