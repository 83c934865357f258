#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"

#include <memory>
#include <sstream>

#include <omp.h>

#include "cgopt/mdp/transition_builder.hpp"

#include "chunked_build.hpp"
#include "transition_rows.hpp"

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
  model.validate();
  control.validate();
  terrain.validate();
  simulator.validate();
  actions.validate();
  if (2.0 * model.leg_length() >= kStepGroundReach) {
    std::ostringstream s;
    s << "stochastic terrain: legs of " << model.leg_length() << " m reach beyond the step ground's "
      << kStepGroundReach << " m";
    throw std::invalid_argument(s.str());
  }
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

  BuildReport local_report;
  BuildReport& report = options.report ? *options.report : local_report;
  report = BuildReport{};
  detail::ChunkedBuild chunks(T, options, report);

  // Each node and sample is its own ground (the node's behind, the sample's ahead), so each gets
  // its own simulator: a few microseconds against the ~0.3 ms of its actions' steps.
  std::vector<GroundProfile> ahead;
  std::vector<double> next_x1;
  for (const TerrainSample& s : out.terrain) {
    ahead.push_back(ground_ahead(terrain, s.value));
    next_x1.push_back(history_coordinate(terrain, s.value));
  }
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const detail::NodeRows rows(model, mesh, actions, T);
  detail::build_node_rows(chunks, report, threads, [&](int, std::int64_t k, detail::RowFaults& faults) {
    const MeshCoords c = mesh.node_coords(k);
    const GroundProfile behind = node_ground_behind(terrain, history_value(terrain, c.x1), c.x2);
    for (int s = 0; s < K; ++s) {
      StepSimulator sim(model, control, step_terrain(behind, ahead[s]), simulator);
      rows.build(sim, k, faults, detail::RowLayout{K, s, true, next_x1[s]});
    }
  });
  return out;
}

}  // namespace cgopt
