#include "cgopt/job/pipeline.hpp"

#include <chrono>
#include <memory>
#include <ostream>

#include "cgopt/core/parameter_json.hpp"
#include "cgopt/core/run_files.hpp"
#include "cgopt/core/version.hpp"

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

fs::path prepare_run_folder(const Config& c, const RunOptions& opt) {
  const fs::path dir(opt.output_dir.empty() ? c.output_dir : opt.output_dir);
  fs::create_directories(dir);  // by every rank: each may keep its build checkpoint there
  if (is_root(opt.processes.get())) write_file_atomically((dir / "config.resolved.ini").string(), c.to_ini());
  return dir;
}

namespace {
/// What every summary.json holds besides the stages' parts.
json summary_header(const Config& c, const RunOptions& opt) {
  json summary;
  summary["cgopt_version"] = kVersion;
  summary["stages"] = {{"build", opt.build}, {"solve", opt.solve}, {"simulate", opt.simulate}};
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
  const fs::path dir = detail::prepare_run_folder(c, opt);
  json summary = detail::summary_header(c, opt);
  const auto t_run = std::chrono::steady_clock::now();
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

  const bool policy_needed =
      opt.solve || (opt.simulate && (needs_policy(c.controller) || c.start_from_best_node));
  std::shared_ptr<PolicyTable> table;
  if (opt.build || policy_needed) {  // the transitions are freed before the trial
    // A distributed run keeps each rank's rows where they were built, unless an in-process
    // solver needs them all on rank 0.
    const auto place = petsc || !policy_needed ? detail::RowsPlace::kRanks : detail::RowsPlace::kRoot;
    const Transitions T = detail::transitions_stage(c, terrain, opt, dir, log, summary, opt.build, place);
    // Rank 0 alone runs the later stages, but every rank takes part in a PETSc solve.
    if (!is_root(opt.processes.get()) && !(petsc && policy_needed)) return "";
    if (policy_needed) table = detail::solve_stage(c, T, opt, dir, log, summary);
  }
  if (!is_root(opt.processes.get())) return "";  // no build: nothing for the other ranks
  if (opt.simulate) detail::simulate_stage(c, terrain, table, opt, dir, log, summary);
  return detail::summary_stage(summary, t_run, dir, opt, log);
}

}  // namespace cgopt
