#include "cgopt/mdp/stochastic/walker_chain.hpp"

#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "chunked_build.hpp"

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

  BuildReport local_report;
  BuildReport& report = options.report ? *options.report : local_report;
  report = BuildReport{};
  detail::ChunkedBuild chunks(T, options, report);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  chunks.run(threads, [&](int, std::int64_t k) {
    const WalkerPoint x = mesh.node_point(k);
    Barycentric b;
    for (int a = 0; a < actions; ++a)
      for (int s = 0; s < K; ++s) {
        const std::int64_t r = T.row(k, a * K + s);
        std::int32_t* succ = &T.successor[kSimplexVertices * r];
        float* w = &T.weight[kSimplexVertices * r];
        const WalkerStep step = walker.step(x, a, samples[s].value);
        if (!step.ok || !mesh.interpolate(step.next, b)) {  // a fall row (as sized: successor kFall)
          T.outcome[r] = step.ok ? kLeftMesh : step.failure;
          continue;
        }
        for (int v = 0; v < kSimplexVertices; ++v) {
          succ[v] = b.node[v];
          w[v] = static_cast<float>(b.weight[v]);
        }
        T.reward[r] = step.distance;
        T.outcome[r] = 0;
      }
  });
  chunks.finish();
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
                                      const VariableMesh& mesh, Landings& landings, int threads) {
  const int columns = check_chain_inputs(walker, samples, mesh.spec());
  if (landings.num_nodes == 0) landings.num_columns = columns;
  if (landings.num_columns != columns)
    throw std::invalid_argument("walker chain: the landings have " + std::to_string(landings.num_columns) +
                                " columns, the walker and samples " + std::to_string(columns));
  const std::int64_t first = landings.num_nodes, end = mesh.num_nodes();
  landings.grow(end);
  const int K = static_cast<int>(samples.size());
  const int actions = walker.num_actions();
  const int t = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 16) num_threads(t)
  for (std::int64_t k = first; k < end; ++k) {
    const WalkerPoint x = mesh.node_point(k);
    for (int a = 0; a < actions; ++a)
      for (int s = 0; s < K; ++s) {
        const WalkerStep step = walker.step(x, a, samples[s].value);
        landings.set(landings.row(k, a * K + s), step.ok, step.failure, step.next, step.distance);
      }
  }
  return (end - first) * columns;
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
