#pragma once
#include <vector>

#include <pybind11/pybind11.h>

namespace cgopt {
struct WalkOutcome;
}

namespace cgopt::python {
/// Monte Carlo walks as Python sees them: a dict of arrays steps_to_fall, distance, time, end
/// (expose_stochastic.cpp; run_stochastic_walks and run_walker_walks return it).
pybind11::dict walks_dict(const std::vector<WalkOutcome>& walks);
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
void expose_walker(pybind11::module_& m);
void expose_refinement(pybind11::module_& m);
}  // namespace cgopt::python
