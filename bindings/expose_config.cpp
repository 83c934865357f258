// The configuration and the cg_solve pipeline from Python: the same INI file, the same run folder.
#include <iostream>
#include <sstream>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "cgopt/core/file_lock.hpp"
#include "cgopt/core/file_writes.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/job/pipeline.hpp"
#include "cgopt/job/scale_bisection.hpp"

#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {

void expose_config(py::module_& m) {
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  // A write that failed (the system's reason in the message; file_writes.hpp) and a run folder or
  // cache that another run holds (its PID in the message; file_lock.hpp).
  py::register_exception<FileWriteError>(m, "FileWriteError", PyExc_OSError);
  py::register_exception<LockHeld>(m, "LockHeld", PyExc_RuntimeError);

  py::class_<Config>(m, "Config", "A parsed cg_solve configuration (docs/configuration.md).")
      .def_static("load", &Config::load, py::arg("path"), "Parse an INI file (raises ConfigError).")
      .def_static("parse", &Config::parse, py::arg("text"), py::arg("source") = "<string>",
                  "Parse INI text (raises ConfigError naming the line and key).")
      .def("to_ini", &Config::to_ini, py::arg("every_key") = false,
           "Every key with its resolved value (the options at their defaults left out unless every_key).")
      .def_readwrite("model", &Config::model)
      .def_readwrite("control", &Config::control)
      .def_readwrite("simulator", &Config::simulator)
      .def_readwrite("mesh", &Config::mesh)
      .def_readonly("actions", &Config::actions)
      .def_readwrite("solver", &Config::solver)
      .def_readwrite("trial", &Config::trial)
      .def_readwrite("initial", &Config::initial)
      .def_readwrite("stochastic", &Config::stochastic)
      .def_readwrite("walks", &Config::walks)
      .def_readwrite("action", &Config::action, "[action]: the fixed action of controller = fixed")
      .def_readonly("mesh_refine", &Config::mesh_refine,
                    "[mesh] refine: none, or the criterion of the refined chain (mfpt, fall, mfpt_and_fall)")
      .def_readwrite("output_dir", &Config::output_dir)
      .def_readonly("warnings", &Config::warnings,
                    "What parsing accepted but found deprecated, each with file:line.")
      .def_readonly("keys_set", &Config::keys_set, "how many keys the text set (0: all defaults)")
      .def(
          "terrain", [](const Config& c) { return c.terrain.build(); }, "The configured terrain.");

  m.attr("SCAN_GROW_LIMIT") = kScanGrowLimit;
  m.def(
      "bisect_scale",
      [](const std::function<bool(double)>& walks, double max_scale, int iterations, bool grow) {
        const ScaleBracket b = bisect_scale(walks, max_scale, iterations, grow);
        return py::make_tuple(b.largest_walking,
                              b.first_failing ? py::cast(*b.first_failing) : py::object(py::none()),
                              b.probes);
      },
      py::arg("walks"), py::arg("max_scale"), py::arg("iterations"), py::arg("grow") = false,
      "(largest walking scale, first failing scale or None, [(scale, walks), ...] in probe order): the "
      "terrain scan's bisection (scale_bisection.hpp; cg_solve --stage scan's, with grow=False) over "
      "walks(scale) -> bool, called once per probe. grow=True doubles the upper end while the walker "
      "walks there, up to SCAN_GROW_LIMIT.");
  m.def(
      "run_config",
      [](const Config& c, const std::string& output_dir, const std::string& stage, int threads,
         int verbosity) {
        RunOptions o;
        o.output_dir = output_dir;
        o.select_stages(stage);
        o.threads = threads;
        o.verbosity = verbosity;
        o.interrupted = [] {
          py::gil_scoped_acquire gil;
          return PyErr_CheckSignals() != 0;
        };
        std::string summary;
        try {
          py::gil_scoped_release release;
          std::ostringstream log;
          summary = run_pipeline(c, o, verbosity > 0 ? std::cerr : log);
        } catch (const RunInterrupted&) {
          throw py::error_already_set();
        }
        return summary;
      },
      py::arg("config"), py::arg("output_dir") = "", py::arg("stage") = "all", py::arg("threads") = 0,
      py::arg("verbosity") = 0,
      "Run cg_solve's pipeline on a Config into a run folder (default: the configuration's); returns "
      "summary.json's text. Ctrl-C stops it.");
}

}  // namespace cgopt::python
