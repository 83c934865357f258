#include "cgopt/mdp/stochastic/walker_chain.hpp"

#include <sstream>
#include <stdexcept>

#include "chunked_build.hpp"
#include "walker_rows.hpp"

namespace cgopt {

namespace {
std::string identity_text(const Walker& walker, const std::vector<TerrainSample>& samples,
                          const std::string& mesh) {
  std::ostringstream s;
  s.precision(17);
  s << "cgopt walker chain\nwalker " << walker.name() << "\n"
    << walker.identity() << "mesh " << mesh << "\nsamples ";
  for (std::size_t i = 0; i < samples.size(); ++i)
    s << (i ? "," : "") << samples[i].value << ":" << samples[i].weight;
  s << "\n";
  return s.str();
}

/// Throws std::invalid_argument unless the mesh has the walker's dimension and the samples are
/// usable; returns actions x samples, the columns of a node.
int check_chain_inputs(const Walker& walker, const std::vector<TerrainSample>& samples,
                       const MeshSpec& spec) {
  if (spec.dims != walker.state_dims())
    throw std::invalid_argument("walker chain: the mesh has " + std::to_string(spec.dims) +
                                " dimensions, the " + walker.name() + "'s state " +
                                std::to_string(walker.state_dims()));
  if (samples.empty()) throw std::invalid_argument("walker chain: no terrain samples");
  for (const TerrainSample& s : samples)
    if (!(s.weight >= 0.0) || !std::isfinite(s.value))
      throw std::invalid_argument(
          "walker chain: a terrain sample with a negative weight or a non-finite value");
  const int K = static_cast<int>(samples.size());
  const int actions = walker.num_actions();
  if (static_cast<long>(actions) * K > kMaxActions)
    throw std::invalid_argument("walker chain: actions x samples = " + std::to_string(long{actions} * K) +
                                " exceeds " + std::to_string(kMaxActions));
  return actions * K;
}
}  // namespace

std::string walker_transitions_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                        const MeshSpec& mesh) {
  return identity_text(walker, samples, mesh.describe());
}

std::string walker_transitions_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                        const VariableMesh& mesh) {
  return identity_text(walker, samples, mesh.describe());
}

StochasticTransitions build_walker_transitions(const Walker& walker,
                                               const std::vector<TerrainSample>& samples,
                                               const MeshSpec& spec, const BuildOptions& options) {
  check_chain_inputs(walker, samples, spec);
  const int K = static_cast<int>(samples.size());
  const int actions = walker.num_actions();
  const Mesh mesh(spec);
  StochasticTransitions out;
  out.terrain = samples;
  out.num_actions = actions;
  Transitions& T = out.samples;
  detail::size_for_build(T, mesh.num_nodes(), actions * K, options);
  T.identity = walker_transitions_identity(walker, samples, spec);
  detail::build_walker_rows(walker, samples, mesh, options, T);
  return out;
}

const std::vector<TerrainSample>& deterministic_walker_samples() {
  static const std::vector<TerrainSample> one{TerrainSample{0.0, 1.0}};
  return one;
}

Transitions build_deterministic_walker_transitions(const Walker& walker, const MeshSpec& mesh,
                                                   const BuildOptions& options) {
  return build_walker_transitions(walker, deterministic_walker_samples(), mesh, options).samples;
}

std::int64_t simulate_walker_landings(const Walker& walker, const std::vector<TerrainSample>& samples,
                                      const VariableMesh& mesh, Landings& landings, int threads,
                                      const RowSharing* sharing) {
  const int columns = check_chain_inputs(walker, samples, mesh.spec());
  if (landings.num_nodes == 0) landings.num_columns = columns;
  if (landings.num_columns != columns)
    throw std::invalid_argument("walker chain: the landings have " + std::to_string(landings.num_columns) +
                                " columns, the walker and samples " + std::to_string(columns));
  return detail::simulate_walker_rows(walker, samples, mesh, landings, threads, nullptr, sharing);
}

StochasticTransitions walker_transitions(const Walker& walker, const std::vector<TerrainSample>& samples,
                                         const VariableMesh& mesh, const Landings& landings, int threads) {
  check_chain_inputs(walker, samples, mesh.spec());
  StochasticTransitions out;
  out.terrain = samples;
  out.num_actions = walker.num_actions();
  out.samples = interpolate_landings(landings, mesh, threads);
  out.samples.identity = walker_transitions_identity(walker, samples, mesh);
  return out;
}

}  // namespace cgopt
