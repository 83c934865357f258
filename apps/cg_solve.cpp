// cg_solve: run the cgopt pipeline from a configuration file.
//
//   cg_solve config.ini                  build (or reuse) transitions, solve, simulate the trial
//   cg_solve config.ini --stage build    one stage alone (build | solve | simulate)
//
//   mpirun -n R cg_solve config.ini      the build split over R processes, and with
//                                        [solver] method = petsc the solve too (docs/mpi.md)
//
// Exit status: 0 success, 2 bad configuration, command line or input (nothing written), 130 interrupted
// (Ctrl-C or SIGTERM; nothing half-written, a build's finished nodes stay in its checkpoint and
// the next run resumes from them), 1 any other error. Under mpirun the ranks stop alike when one is
// interrupted or fails during the build (each writes its checkpoint first); a rank that fails
// alone elsewhere ends every rank (MPI_Abort) with its status.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <unistd.h>

#include "cgopt/core/version.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/job/pipeline.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#ifdef CGOPT_WITH_MPI
#include "cgopt/parallel/mpi_process_group.hpp"
#endif
#ifdef CGOPT_WITH_PETSC
#include "cgopt/parallel/petsc_solver.hpp"
#endif

namespace {
/// --checkpoint-interval: finite seconds in [0, 1e6] (CLI11's NonNegativeNumber lets NaN through and
/// prints its bound, the largest double, with 309 digits).
const CLI::Validator kSeconds(
    [](std::string& text) -> std::string {
      double v = 0.0;
      if (!CLI::detail::lexical_cast(text, v) || !(v >= 0.0 && v <= 1e6))
        return "must be a number of seconds from 0 to 1e6, got '" + text + "'";
      return "";
    },
    "SECONDS in [0, 1e6]");

std::atomic<bool> g_interrupted{false};
extern "C" void on_sigint(int) { g_interrupted = true; }
/// Whether a failure happened alike on every rank (the command line, the configuration, an
/// AgreedStop), so that every rank exits by itself; any other failure under mpirun ends every rank
/// (MPI_Abort), lest the others wait for it forever.
bool g_failed_alike = false;

/// The test hold (docs/cg_solve.md, "Testing interrupts"): with CGOPT_TEST_HOLD_BUILD set to
/// "nodes:N" or "records:N", this rank's transition build stops, on its calling thread, once it
/// has finished N nodes or appended N checkpoint records; it writes "<nodes> <records>" to
/// "$CGOPT_TEST_HOLD_READY.<rank>" and waits for SIGINT or SIGTERM (at most 10 minutes), then
/// stops the build as Ctrl-C does. CGOPT_TEST_HOLD_RANK=r holds rank r only. Tests use it to kill
/// or interrupt a build at a known point instead of after a guessed delay. Empty when unset.
std::function<bool(std::int64_t, std::int64_t)> test_hold_from_environment(int rank) {
  const char* spec = std::getenv("CGOPT_TEST_HOLD_BUILD");
  if (!spec || !*spec) return {};
  const std::string s(spec);
  const auto colon = s.find(':');
  const std::string kind = s.substr(0, colon);
  long long n = 0;
  try {
    n = colon == std::string::npos ? 0 : std::stoll(s.substr(colon + 1));
  } catch (const std::exception&) {
    n = 0;
  }
  const char* ready = std::getenv("CGOPT_TEST_HOLD_READY");
  if ((kind != "nodes" && kind != "records") || n < 1 || !ready || !*ready)
    throw std::invalid_argument(
        "CGOPT_TEST_HOLD_BUILD must be nodes:N or records:N (N >= 1), with "
        "CGOPT_TEST_HOLD_READY naming the file to write; got '" +
        s + "'");
  if (const char* only = std::getenv("CGOPT_TEST_HOLD_RANK"); only && *only && std::atoi(only) != rank)
    return {};
  const std::string path = std::string(ready) + "." + std::to_string(rank);
  const bool by_nodes = kind == "nodes";
  auto held = std::make_shared<bool>(false);
  return [by_nodes, n, path, held](std::int64_t nodes, std::int64_t records) {
    if (*held || (by_nodes ? nodes : records) < n) return true;
    *held = true;
    {
      std::ofstream f(path + ".tmp");
      f << nodes << " " << records << "\n";
    }
    std::rename((path + ".tmp").c_str(), path.c_str());
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(10);
    while (!g_interrupted.load() && std::chrono::steady_clock::now() < give_up) usleep(10000);
    return !g_interrupted.load();
  };
}
}  // namespace

/// What this cg_solve can do beyond one process (--version).
constexpr const char* kMpiSupport =
#ifdef CGOPT_WITH_MPI
    "MPI: yes (mpirun -n R cg_solve config.ini)";
#else
    "MPI: no (built without MPI)";
#endif
constexpr const char* kPetscSupport =
#ifdef CGOPT_WITH_PETSC
    "PETSc: yes ([solver] method = petsc)";
#else
    "PETSc: no (built without PETSc)";
#endif

/// `petsc_solver`: the solver of [solver] method = petsc (empty: refused).
int run(
    int argc, char** argv, const std::shared_ptr<const cgopt::ProcessGroup>& group,
    const std::function<cgopt::Solution(const cgopt::RowSpan&, const cgopt::SolverParams&)>& petsc_solver) {
  const int rank = group ? group->rank() : 0;
  // Messages: every rank's errors (prefixed by the rank under mpirun), rank 0's progress.
  const std::string who =
      group && group->size() > 1 ? "cg_solve (rank " + std::to_string(rank) + ")" : "cg_solve";
  CLI::App app{
      "cg_solve: approximate optimal control of the compass gait walker on rough terrain (cgopt)\n"
      "Runs the configured job and writes a run folder (see docs/cg_solve.md)."};
  app.set_version_flag("--version", std::string("cg_solve (cgopt) ") + cgopt::kVersion + "\n" + kMpiSupport +
                                        "\n" + kPetscSupport);
  std::string config_path, out_dir, stage = "all";
  int threads = 0, verbose = 0;
  double checkpoint_interval = 30.0;
  bool quiet = false;
  bool print_defaults = false, print_resolved = false;
  // The file itself is checked by Config::load (exit 2 with the reason, like any input error).
  app.add_option("config", config_path, "configuration file (INI); every key: docs/configuration.md");
  app.add_flag("--defaults", print_defaults, "print every key with its default value and unit, then exit");
  app.add_flag("--resolved", print_resolved, "print the configuration with every value resolved, then exit");
  app.add_option("--stage", stage, "all | build | solve | simulate | scan (bisection on the terrain scale)")
      ->check(CLI::IsMember({"all", "build", "solve", "simulate", "scan"}));
  app.add_option("-o,--output", out_dir, "run folder (default: [output] dir of the configuration)");
  app.add_option("-j,--threads", threads, "OpenMP threads (default 0: all cores)")
      ->check(CLI::Range(0, cgopt::kMaxThreads));
  app.add_option("--checkpoint-interval", checkpoint_interval,
                 "seconds between writes of the build checkpoint <cache>.partial (under mpirun one per "
                 "rank, <cache>.partial.<rank>of<R>; default 30; the first come sooner, at intervals "
                 "of 1, 2, 4, ... s up to it)")
      ->check(kSeconds);
  app.add_flag("-v,--verbose", verbose, "more output (-v: every solver sweep and trial step)");
  app.add_flag("-q,--quiet", quiet, "only errors");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {  // --help, --version, or a bad option: the same on every rank
    g_failed_alike = true;
    // --help and --version succeed; anything else is bad input: 2 (not CLI11's own codes).
    const int code = rank == 0 ? app.exit(e) : e.get_exit_code();
    return code == 0 ? 0 : 2;
  }

  if (print_defaults) {
    if (rank != 0) return 0;
    std::cout << cgopt::Config::parse("", "<defaults>").to_ini(/*every_key=*/true);
    return 0;
  }
  if (config_path.empty()) {
    std::fprintf(stderr, "%s: a configuration file is required (see --help)\n", who.c_str());
    g_failed_alike = true;
    return 2;
  }
  cgopt::Config cfg;
  try {
    cfg = cgopt::Config::load(config_path);
  } catch (const cgopt::ConfigError& e) {
    std::fprintf(stderr, "%s: configuration error: %s\n", who.c_str(), e.what());
    g_failed_alike = true;
    return 2;
  }
  if (rank == 0)  // deprecated but accepted (even with -q: the file should be changed)
    for (const std::string& w : cfg.warnings)
      std::fprintf(stderr, "%s: warning: %s\n", who.c_str(), w.c_str());
  if (cfg.solver.method == cgopt::SolverMethod::kPetsc && !petsc_solver && !cfg.terrain.stochastic()) {
    std::fprintf(stderr,
                 "%s: configuration error: %s: [solver] method = petsc needs cg_solve built with PETSc "
                 "(docs/mpi.md)\n",
                 who.c_str(), config_path.c_str());
    g_failed_alike = true;
    return 2;
  }
  if (print_resolved) {
    if (rank != 0) return 0;
    std::cout << cfg.to_ini();
    return 0;
  }
  if (cfg.keys_set == 0 && rank == 0 && !quiet) {
    const double rows = static_cast<double>(cfg.mesh.num_nodes()) * cfg.actions.size();
    std::fprintf(stderr,
                 "%s: warning: %s sets no key: every key takes its built-in default (%.3g million "
                 "transitions to build; cg_solve --defaults lists every key)\n",
                 who.c_str(), config_path.c_str(), rows / 1e6);
  }
  cgopt::RunOptions opt;
  opt.output_dir = out_dir.empty() ? cfg.output_dir : out_dir;
  opt.threads = threads;
  opt.verbosity = quiet || rank != 0 ? 0 : 1 + verbose;
  opt.processes = group;
  opt.petsc_solver = petsc_solver;
  opt.progress_bar = isatty(fileno(stderr)) != 0;
  if (stage != "scan") opt.select_stages(stage);
  opt.interrupted = [] { return g_interrupted.load(); };
  opt.checkpoint_interval = checkpoint_interval;
  try {
    opt.after_build_chunk = test_hold_from_environment(rank);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", who.c_str(), e.what());
    g_failed_alike = true;
    return 2;
  }
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);  // kill: stop as for Ctrl-C, writing the checkpoint first
  try {
    if (stage == "scan")
      cgopt::run_scan(cfg, opt, std::cerr);
    else
      cgopt::run_pipeline(cfg, opt, std::cerr);
    return 0;
  } catch (const cgopt::AgreedStop& e) {
    std::fprintf(stderr, "\n%s: %s\n", who.c_str(), e.what());
    g_failed_alike = true;
    return e.status;
  } catch (const cgopt::RunInterrupted& e) {
    std::fprintf(stderr, "\n%s: %s\n", who.c_str(), e.what());
    return 130;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: invalid input: %s\n", who.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", who.c_str(), e.what());
    return 1;
  }
}

int main(int argc, char** argv) {
  std::function<cgopt::Solution(const cgopt::RowSpan&, const cgopt::SolverParams&)> petsc_solver;
#ifdef CGOPT_WITH_MPI
  std::shared_ptr<cgopt::MpiProcessGroup> mpi;
  try {
    mpi = cgopt::MpiProcessGroup::from_launcher(&argc, &argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cg_solve: %s\n", e.what());
    return 1;
  }
#ifdef CGOPT_WITH_PETSC
  cgopt::PetscSolver petsc;  // after mpi: PETSc is finalised before MPI
  petsc_solver = [&petsc](const cgopt::RowSpan& mine, const cgopt::SolverParams& p) {
    return petsc.solve(mine, p);
  };
#endif
  const int status = run(argc, argv, mpi, petsc_solver);
  // A rank that stops alone would leave the others waiting in the build's collectives.
  if (status != 0 && !g_failed_alike && mpi && mpi->size() > 1) mpi->abort(status);
  return status;
#else
  return run(argc, argv, nullptr, petsc_solver);
#endif
}
