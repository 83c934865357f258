// cg_solve: run the cgopt pipeline from a configuration file.
//
//   cg_solve config.ini                  build (or reuse) transitions, solve, simulate the trial
//   cg_solve config.ini --stage build    one stage alone (build | solve | simulate)
//
// Exit status: 0 success, 2 bad configuration or input (nothing written), 130 interrupted
// (Ctrl-C or SIGTERM; nothing half-written, a build's finished nodes stay in its checkpoint and
// the next run resumes from them), 1 any other error.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "cgopt/config.hpp"
#include "cgopt/pipeline.hpp"
#include "cgopt/version.hpp"

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void on_sigint(int) { g_interrupted = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cg_solve: approximate optimal control of the compass gait walker on rough terrain (cgopt)\n"
      "Runs the configured job and writes a run folder (see docs/cg_solve.md)."};
  app.set_version_flag("--version", std::string("cg_solve (cgopt) ") + cgopt::kVersion);
  std::string config_path, out_dir, stage = "all";
  int threads = 0, verbose = 0;
  double checkpoint_interval = 30.0;
  bool quiet = false;
  bool print_defaults = false, print_resolved = false;
  app.add_option("config", config_path, "configuration file (INI); every key: docs/configuration.md")
      ->check(CLI::ExistingFile);
  app.add_flag("--defaults", print_defaults, "print every key with its default value and unit, then exit");
  app.add_flag("--resolved", print_resolved, "print the configuration with every value resolved, then exit");
  app.add_option("--stage", stage, "all | build | solve | simulate | scan (bisection on the terrain scale)")
      ->check(CLI::IsMember({"all", "build", "solve", "simulate", "scan"}));
  app.add_option("-o,--output", out_dir, "run folder (default: [output] dir of the configuration)");
  app.add_option("-j,--threads", threads, "OpenMP threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--checkpoint-interval", checkpoint_interval,
                 "seconds between writes of the build checkpoint <cache>.partial (default 30)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-v,--verbose", verbose, "more output (-v: every solver sweep and trial step)");
  app.add_flag("-q,--quiet", quiet, "only errors");
  CLI11_PARSE(app, argc, argv);

  if (print_defaults) {
    std::cout << cgopt::Config::parse("", "<defaults>").to_ini();
    return 0;
  }
  if (config_path.empty()) {
    std::fprintf(stderr, "cg_solve: a configuration file is required (see --help)\n");
    return 2;
  }
  cgopt::Config cfg;
  try {
    cfg = cgopt::Config::load(config_path);
  } catch (const cgopt::ConfigError& e) {
    std::fprintf(stderr, "cg_solve: configuration error: %s\n", e.what());
    return 2;
  }
  if (print_resolved) {
    std::cout << cfg.to_ini();
    return 0;
  }
  cgopt::RunOptions opt;
  opt.output_dir = out_dir.empty() ? cfg.output_dir : out_dir;
  opt.threads = threads;
  opt.verbosity = quiet ? 0 : 1 + verbose;
  opt.progress_bar = isatty(fileno(stderr)) != 0;
  if (stage != "scan") opt.select_stages(stage);
  opt.interrupted = [] { return g_interrupted.load(); };
  opt.checkpoint_interval = checkpoint_interval;
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);  // kill: stop as for Ctrl-C, writing the checkpoint first
  try {
    if (stage == "scan")
      cgopt::run_scan(cfg, opt, std::cerr);
    else
      cgopt::run_pipeline(cfg, opt, std::cerr);
    return 0;
  } catch (const cgopt::RunInterrupted& e) {
    std::fprintf(stderr, "\ncg_solve: %s\n", e.what());
    return 130;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "cg_solve: invalid input: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cg_solve: error: %s\n", e.what());
    return 1;
  }
}
