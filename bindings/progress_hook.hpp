#pragma once
// Progress and Ctrl-C for long C++ work run with the GIL released (the transition builds).

#include <cstdint>
#include <exception>
#include <string>
#include <utility>

#include <Python.h>
#include <pybind11/pybind11.h>

#include "cgopt/mdp/transition_builder.hpp"

namespace cgopt::python {

/// Progress hook for long C++ work with the GIL released: checks Ctrl-C and calls the user's
/// callback from the calling (main) thread; never throws into OpenMP code.
struct ProgressHook {
  pybind11::object callback;
  bool interrupted = false;
  std::exception_ptr error;
  bool operator()(std::int64_t done, std::int64_t total) {
    pybind11::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      interrupted = true;
      return false;
    }
    if (callback.is_none()) return true;
    try {
      pybind11::object r = callback(done, total);
      return r.is_none() || r.cast<bool>();
    } catch (...) {
      error = std::current_exception();
      return false;
    }
  }
  void rethrow() {
    if (interrupted) throw pybind11::error_already_set();
    if (error) std::rethrow_exception(error);
  }
};

/// A path-like argument (or None) as a path ("" for None).
inline std::string path_or_empty(const pybind11::object& path) {
  if (path.is_none()) return "";
  return pybind11::module_::import("os").attr("fspath")(path).cast<std::string>();
}

/// The options of a build from Python's arguments: threads, checkpoint path (or None) and the two
/// intervals [s].
inline BuildOptions build_options(int threads, const pybind11::object& checkpoint, double checkpoint_interval,
                                  double progress_interval) {
  BuildOptions opts;
  opts.threads = threads;
  opts.checkpoint_path = path_or_empty(checkpoint);
  opts.checkpoint_interval = checkpoint_interval;
  opts.progress_interval = progress_interval;
  return opts;
}

/// Runs build(options), a transition build, with the GIL released: progress and Ctrl-C through
/// `progress` (a callable or None), the report into `report` (a BuildReport or None). A build the
/// callback stopped raises ValueError; an interrupted one re-raises KeyboardInterrupt.
template <class Build>
auto run_transition_build(BuildOptions options, const pybind11::object& progress,
                          const pybind11::object& report, Build&& build) {
  ProgressHook hook{progress};
  options.progress = [&hook](std::int64_t d, std::int64_t t) { return hook(d, t); };
  BuildReport local;
  options.report = report.is_none() ? &local : report.cast<BuildReport*>();
  decltype(build(options)) out;
  std::string cancelled;
  {
    pybind11::gil_scoped_release release;
    try {
      out = build(options);
    } catch (const BuildCancelled& e) {
      cancelled = e.what();
    }
  }
  hook.rethrow();
  if (!cancelled.empty())
    throw pybind11::value_error("transition build stopped by the progress callback (" + cancelled + ")");
  return out;
}

}  // namespace cgopt::python
