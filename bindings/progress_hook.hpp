#pragma once
// Progress and Ctrl-C for long C++ work run with the GIL released (the transition builds).

#include <cstdint>
#include <exception>

#include <Python.h>
#include <pybind11/pybind11.h>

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

}  // namespace cgopt::python
