// cgopt._core: the pybind11 module. Each area is exposed by its own expose_<area>.cpp.
#include <pybind11/pybind11.h>

#include "cgopt/core/version.hpp"

#include "expose.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "cgopt C++ core: compass gait step simulator, terrain, and the step-to-step MDP";
  m.attr("__version__") = cgopt::kVersion;
  cgopt::python::expose_model(m);
  cgopt::python::expose_terrain(m);
  cgopt::python::expose_step(m);
  cgopt::python::expose_trial(m);
  cgopt::python::expose_mdp(m);
  cgopt::python::expose_config(m);
  cgopt::python::expose_analysis(m);
  cgopt::python::expose_footstep(m);
  cgopt::python::expose_stochastic(m);
  cgopt::python::expose_walker(m);
  cgopt::python::expose_refinement(m);
  cgopt::python::expose_vocabulary(m);
  cgopt::python::expose_cache(m);
}
