#pragma once
#include <pybind11/pybind11.h>

namespace cgopt::python {
void expose_model(pybind11::module_& m);
void expose_terrain(pybind11::module_& m);
void expose_step(pybind11::module_& m);
void expose_trial(pybind11::module_& m);
void expose_mdp(pybind11::module_& m);
void expose_config(pybind11::module_& m);
void expose_analysis(pybind11::module_& m);
void expose_footstep(pybind11::module_& m);
void expose_stochastic(pybind11::module_& m);
void expose_vocabulary(pybind11::module_& m);
void expose_cache(pybind11::module_& m);
}  // namespace cgopt::python
