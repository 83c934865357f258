#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"

#include <sstream>

#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "chunked_build.hpp"
#include "walker_rows.hpp"

namespace cgopt {

MeshSpec stochastic_mesh(const MeshSpec& spec, int history_nodes) {
  MeshSpec m = spec;
  m.count[0] = history_nodes;
  m.min[0] = 0.0;
  m.max[0] = history_nodes;
  return m;
}

Terrain reference_step_terrain(const StochasticTerrainParams& p) {
  return step_terrain(reference_ground_behind(p), ground_ahead(p, p.mean()));
}

std::string stochastic_transitions_identity(const ModelParams& model, const ControlParams& control,
                                            const StochasticTerrainParams& terrain,
                                            const SimulatorParams& simulator, const MeshSpec& mesh,
                                            const ActionSet& actions) {
  StochasticTerrainParams described = terrain;
  described.seed = 0;  // the walks' seed does not change the transitions
  std::ostringstream s;
  s.precision(17);
  s << transitions_identity(model, control, reference_step_terrain(terrain), simulator,
                            stochastic_mesh(mesh, terrain.history_nodes), actions);
  s << "stochastic " << fields_text(described) << " values=";
  const std::vector<TerrainSample> samples = terrain_samples(terrain);
  for (std::size_t i = 0; i < samples.size(); ++i)
    s << (i ? "," : "") << samples[i].value << ":" << samples[i].weight;
  s << "\n";
  return s.str();
}

StochasticTransitions build_stochastic_transitions(const ModelParams& model, const ControlParams& control,
                                                   const StochasticTerrainParams& terrain,
                                                   const SimulatorParams& simulator,
                                                   const MeshSpec& mesh_spec, const ActionSet& actions,
                                                   const BuildOptions& options) {
  // Validates every input; each (node, sample) gets a simulator on its own ground (the node's
  // behind, the sample's ahead): a few microseconds against the ~0.3 ms of its actions' steps.
  const CompassGaitOnStochasticTerrain walker(model, control, terrain, simulator, actions);
  const int K = terrain.samples;
  if (static_cast<long>(actions.size()) * K > kMaxActions)
    throw std::invalid_argument("stochastic transitions: actions x samples = " +
                                std::to_string(static_cast<long>(actions.size()) * K) + " exceeds " +
                                std::to_string(kMaxActions));
  const Mesh mesh(stochastic_mesh(mesh_spec, terrain.history_nodes));
  StochasticTransitions out;
  out.terrain = terrain_samples(terrain);
  out.num_actions = actions.size();
  Transitions& T = out.samples;
  detail::size_for_build(T, mesh.num_nodes(), actions.size() * K, options);
  T.identity = stochastic_transitions_identity(model, control, terrain, simulator, mesh_spec, actions);
  detail::build_walker_rows(walker, out.terrain, mesh, options, T);
  return out;
}

}  // namespace cgopt
