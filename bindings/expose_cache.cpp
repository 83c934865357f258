// The transitions cache (transitions_cache.hpp) for the Python studies: the same load-or-build as
// cg_solve's build stage, with its log lines sent to a Python callable.
#include <ostream>
#include <streambuf>
#include <string>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "cgopt/core/file_lock.hpp"
#include "cgopt/job/transitions_cache.hpp"

#include "expose.hpp"
#include "progress_hook.hpp"

namespace py = pybind11;

namespace cgopt::python {

namespace {
/// A stream buffer that hands each finished line (without its newline) to a Python callable,
/// taking the GIL for the call; the call's exception is kept for after the C++ work.
class PythonLineSink : public std::streambuf {
 public:
  explicit PythonLineSink(py::object callback) : callback_(std::move(callback)) {}
  void rethrow() {
    if (error_) std::rethrow_exception(error_);
  }

 protected:
  int overflow(int c) override {
    if (c == traits_type::eof()) return c;
    if (c == '\n') {
      emit();
    } else {
      line_.push_back(static_cast<char>(c));
    }
    return c;
  }
  int sync() override { return 0; }

 private:
  void emit() {
    py::gil_scoped_acquire gil;
    if (!error_) try {
        callback_(line_);
      } catch (...) {
        error_ = std::current_exception();
      }
    line_.clear();
  }
  py::object callback_;
  std::string line_;
  std::exception_ptr error_;
};
}  // namespace

void expose_cache(py::module_& m) {
  m.def(
      "obtain_transitions",
      [](const ModelParams& model, const ControlParams& control, const Terrain& terrain, const MeshSpec& mesh,
         const ActionSet& actions, const SimulatorParams& simulator, py::object cache, int threads,
         double checkpoint_interval, bool may_build, py::object log) {
        const std::string path = path_or_empty(cache);
        RunOptions opt;
        opt.threads = threads;
        opt.checkpoint_interval = checkpoint_interval;
        opt.verbosity = log.is_none() ? 0 : 1;
        opt.interrupted = [] {
          py::gil_scoped_acquire gil;
          return PyErr_CheckSignals() != 0;
        };
        PythonLineSink sink(log);
        std::ostream out(&sink);
        nlohmann::json info = nlohmann::json::object();
        Transitions T;
        {
          // Two processes never build or write one cache file at once (cg_solve locks it alike).
          std::unique_ptr<FileLock> lock;
          if (!path.empty())
            lock = std::make_unique<FileLock>(path + ".lock", "the transitions cache " + path);
          const TransitionsRecipe recipe =
              deterministic_recipe(model, control, terrain, simulator, mesh, actions);
          py::gil_scoped_release release;
          try {
            T = obtain_transitions(recipe, path, opt, out, info, may_build);
          } catch (const RunInterrupted&) {
            py::gil_scoped_acquire gil;
            if (PyErr_Occurred()) throw py::error_already_set();
            throw;
          }
        }
        sink.rethrow();
        return py::make_tuple(std::move(T), py::module_::import("json").attr("loads")(info.dump()));
      },
      py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("mesh"), py::arg("actions"),
      py::arg("simulator") = SimulatorParams{}, py::arg("cache") = py::none(), py::arg("threads") = 0,
      py::arg("checkpoint_interval") = 30.0, py::arg("may_build") = true, py::arg("log") = py::none(),
      "(Transitions, info): the transitions from the file `cache` when its identity "
      "(transitions_identity) matches and it is intact, else built (if may_build; else RuntimeError) "
      "with the checkpoint '<cache>.partial' and written to `cache` (None: no file). cg_solve's build "
      "stage (transitions_cache.hpp): the same memory and disk checks, the lock '<cache>.lock', and "
      "info is its summary.json 'transitions' (source: cache | built | resumed). log(line) gets "
      "progress and cache messages (None: quiet). Ctrl-C stops the build; the checkpoint keeps its "
      "finished nodes.");
}

}  // namespace cgopt::python
