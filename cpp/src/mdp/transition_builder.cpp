#include "cgopt/mdp/transition_builder.hpp"

#include <cmath>
#include <sstream>

#include "cgopt/core/version.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "chunked_build.hpp"
#include "walker_rows.hpp"

namespace cgopt {

namespace {
std::string identity_text(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                          const SimulatorParams& sim, const std::string& mesh, const ActionSet& actions) {
  std::ostringstream s;
  s.precision(17);
  s << "cgopt-transitions format=1 cgopt=" << kVersion << "\n";
  s << "model " << fields_text(model) << "\n";
  s << "control " << fields_text(control) << "\n";
  s << "terrain " << terrain.describe() << "\n";
  s << "simulator " << fields_text(sim.integrator) << " " << fields_text(sim) << "\n";
  s << "mesh " << mesh << "\n";
  s << "actions " << actions.describe() << "\n";
  return s.str();
}

/// Validates the inputs of a build on `spec` (std::invalid_argument naming what is wrong).
void check_build_inputs(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                        const SimulatorParams& simulator, const MeshSpec& mesh_spec,
                        const ActionSet& actions) {
  model.validate();
  control.validate();
  simulator.validate();
  actions.validate();
  mesh_spec.validate();
  if (std::abs(mesh_spec.period() - terrain.period()) > 1e-12 * terrain.period()) {
    std::ostringstream s;
    s << "mesh x1 range [0, " << mesh_spec.period() << ") must equal the terrain period " << terrain.period();
    throw std::invalid_argument(s.str());
  }
}
}  // namespace

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim, const MeshSpec& mesh,
                                 const ActionSet& actions) {
  return identity_text(model, control, terrain, sim, mesh.describe(), actions);
}

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim, const VariableMesh& mesh,
                                 const ActionSet& actions) {
  return identity_text(model, control, terrain, sim, mesh.describe(), actions);
}

Transitions build_transitions(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                              const SimulatorParams& simulator, const MeshSpec& mesh_spec,
                              const ActionSet& actions, const BuildOptions& options) {
  check_build_inputs(model, control, terrain, simulator, mesh_spec, actions);
  const CompassGaitOnTerrain walker(model, control, terrain, simulator, actions);
  const Mesh mesh(mesh_spec);
  Transitions T;
  detail::size_for_build(T, mesh.num_nodes(), actions.size(), options);
  T.identity = transitions_identity(model, control, terrain, simulator, mesh_spec, actions);
  detail::build_walker_rows(walker, deterministic_walker_samples(), mesh, options, T);
  return T;
}

std::int64_t build_landings(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                            const SimulatorParams& simulator, const VariableMesh& mesh,
                            const ActionSet& actions, Landings& landings, int threads, BuildReport* report,
                            const RowSharing* sharing) {
  check_build_inputs(model, control, terrain, simulator, mesh.spec(), actions);
  if (landings.num_nodes == 0) landings.num_columns = actions.size();
  if (landings.num_columns != actions.size())
    throw std::invalid_argument("build_landings: the landings have " + std::to_string(landings.num_columns) +
                                " columns, the actions " + std::to_string(actions.size()));
  const CompassGaitOnTerrain walker(model, control, terrain, simulator, actions);
  return detail::simulate_walker_rows(walker, deterministic_walker_samples(), mesh, landings, threads, report,
                                      sharing);
}

Transitions landing_transitions(const ModelParams& model, const ControlParams& control,
                                const Terrain& terrain, const SimulatorParams& simulator,
                                const VariableMesh& mesh, const ActionSet& actions, const Landings& landings,
                                int threads) {
  Transitions T = interpolate_landings(landings, mesh, threads);
  T.identity = transitions_identity(model, control, terrain, simulator, mesh, actions);
  return T;
}

std::vector<std::int64_t> outcome_counts(const Transitions& t) {
  std::vector<std::int64_t> counts(256, 0);
  for (std::uint8_t o : t.outcome) ++counts[o];
  return counts;
}

}  // namespace cgopt
