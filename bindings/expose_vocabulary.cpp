// The vocabularies: every enumeration with a name table (cgopt/core/enum_names.hpp), as
// _core.VOCABULARIES = {"ToeExtension": ["at_vertical", "when_clear"], ...}, from which
// python/cgopt/vocabulary.py makes one Python enum each (cgopt.ToeExtension, ...). The tables are
// the C++ ones, so a name is written once.
#include <string>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cgopt/control/controller_kind.hpp"
#include "cgopt/job/terrain_type.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/simulation/swing_integrator.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"
#include "cgopt/terrain/terrain_families.hpp"

#include "expose.hpp"

namespace cgopt::python {

namespace py = pybind11;

namespace {
template <class E>
void add(py::dict& d, const char* name) {
  d[name] = enum_names<E>();
}
template <class E>
void add_aliases(py::dict& d, const char* name) {
  py::dict aliases;
  for (const auto& [alias, value] : EnumAliases<E>::kAliases)
    if (alias != nullptr) aliases[alias] = enum_name(value);
  d[name] = aliases;
}
}  // namespace

void expose_vocabulary(py::module_& m) {
  py::dict d;
  add<ToeExtension>(d, "ToeExtension");
  add<ToeOffModel>(d, "ToeOffModel");
  add<LegMass>(d, "LegMass");
  add<HipTorqueForces>(d, "HipTorqueForces");
  add<ToeOffTiming>(d, "ToeOffTiming");
  add<CollisionModel>(d, "CollisionModel");
  add<TorqueWindow>(d, "TorqueWindow");
  add<TerrainType>(d, "TerrainType");
  add<TerrainFamily>(d, "TerrainFamily");
  add<StochasticModel>(d, "StochasticModel");
  add<TerrainQuadrature>(d, "TerrainQuadrature");
  add<StochasticObjective>(d, "StochasticObjective");
  add<SolverMethod>(d, "SolverMethod");
  add<WalkingRule>(d, "WalkingRule");
  add<ControllerKind>(d, "ControllerKind");
  add<IntegratorKind>(d, "IntegratorKind");
  add<StepFailure>(d, "StepFailure");
  add<WalkerKind>(d, "WalkerKind");
  add<ChainSolver>(d, "ChainSolver");
  m.attr("VOCABULARIES") = d;
  py::dict aliases;  // deprecated names, accepted with a DeprecationWarning
  add_aliases<SolverMethod>(aliases, "SolverMethod");
  m.attr("VOCABULARY_ALIASES") = aliases;
}

}  // namespace cgopt::python
