// cg_solve: run the cgopt pipeline from a configuration file.
//
// Today the pipeline is the walk job: the walker on the configured terrain under the configured
// fixed action, step after step, for [trial] duration seconds; every step is printed and the run
// folder receives the resolved configuration and the steps as CSV.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cgopt/cgopt.hpp"
#include "cgopt/config.hpp"

namespace fs = std::filesystem;

namespace {
/// Writes `text` to `path` through a temporary file and a rename, so a reader never sees half a file.
void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << text;
    if (!out.flush()) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

int run_walk(const cgopt::Config& cfg, const fs::path& out_dir, bool quiet) {
  const cgopt::Terrain terrain = cfg.terrain.build();
  cgopt::StepSimulator sim(cfg.model, cfg.control, terrain, cfg.simulator);
  const cgopt::WalkerState s0 = cgopt::WalkerState::from_mesh(cfg.model, terrain, cfg.initial);
  const cgopt::TrialResult r = cgopt::run_trial(sim, s0, cgopt::fixed_action(cfg.action), cfg.trial);

  std::ostringstream csv;
  csv << "step,t_start,duration,x,step_length,alpha_des,impulse,ok,failure,x2,dtheta1,dtheta2\n";
  csv.precision(10);
  if (!quiet) std::printf("%5s %9s %9s %9s %9s  %s\n", "step", "t [s]", "x [m]", "len [m]", "T [s]", "status");
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    const auto& st = r.steps[i];
    const auto& o = st.outcome;
    const cgopt::MeshCoords mc = o.ok ? o.next.to_mesh(cfg.model, terrain) : cgopt::MeshCoords{};
    csv << i << "," << st.t_start << "," << o.duration << "," << o.start.x << "," << o.distance << ","
        << st.action.alpha_des << "," << st.action.impulse << "," << (o.ok ? 1 : 0) << ","
        << cgopt::to_string(o.failure) << "," << mc.x2 << "," << mc.dtheta1 << "," << mc.dtheta2 << "\n";
    if (!quiet)
      std::printf("%5zu %9.3f %9.4f %9.4f %9.4f  %s\n", i, st.t_start, o.start.x, o.distance,
                  o.duration, o.ok ? "ok" : cgopt::to_string(o.failure).c_str());
  }
  fs::create_directories(out_dir);
  write_atomically(out_dir / "config.resolved.ini", cfg.to_ini());
  write_atomically(out_dir / "steps.csv", csv.str());
  std::printf("walked %.2f s: %ld steps, %.4f m%s%s\n", r.time, r.successful_steps(), r.distance,
              r.fell ? ", fell: " : "", r.fell ? cgopt::to_string(r.failure).c_str() : "");
  std::printf("run folder: %s\n", out_dir.string().c_str());
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cg_solve: optimal control of the compass gait walker on rough terrain (cgopt)"};
  app.set_version_flag("--version", std::string("cg_solve (cgopt) ") + cgopt::kVersion);
  std::string config_path;
  std::string out_dir;
  bool quiet = false;
  app.add_option("config", config_path, "configuration file (INI); see docs/configuration.md")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-o,--output", out_dir, "run folder (default: [output] dir of the configuration)");
  app.add_flag("-q,--quiet", quiet, "print only the summary");
  CLI11_PARSE(app, argc, argv);
  try {
    const cgopt::Config cfg = cgopt::Config::load(config_path);
    return run_walk(cfg, out_dir.empty() ? fs::path(cfg.output_dir) : fs::path(out_dir), quiet);
  } catch (const cgopt::ConfigError& e) {
    std::fprintf(stderr, "cg_solve: configuration error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "cg_solve: invalid input: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cg_solve: error: %s\n", e.what());
    return 1;
  }
}
