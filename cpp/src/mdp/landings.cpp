#include "cgopt/mdp/landings.hpp"

#include <stdexcept>
#include <string>

#include <omp.h>

namespace cgopt {

void Landings::grow(std::int64_t nodes) {
  if (num_columns < 1)
    throw std::invalid_argument("landings: num_columns must be >= 1, got " + std::to_string(num_columns));
  if (nodes < num_nodes)
    throw std::invalid_argument("landings: cannot shrink from " + std::to_string(num_nodes) + " to " +
                                std::to_string(nodes) + " nodes");
  num_nodes = nodes;
  const auto rows = static_cast<std::size_t>(num_rows());
  point.resize(rows, WalkerPoint{});
  reward.resize(rows, 0.0);
  outcome.resize(rows, kInvalidNode);
}

void Landings::set(std::int64_t r, bool ok, std::uint8_t failure, const WalkerPoint& next, double distance) {
  const auto i = static_cast<std::size_t>(r);
  point[i] = ok ? next : WalkerPoint{};
  reward[i] = ok ? distance : 0.0;
  outcome[i] = ok ? 0 : failure;
}

Transitions interpolate_landings(const Landings& landings, const VariableMesh& mesh, int threads) {
  if (landings.num_nodes != mesh.num_nodes())
    throw std::invalid_argument("landings: they hold the rows of " + std::to_string(landings.num_nodes) +
                                " nodes, the mesh has " + std::to_string(mesh.num_nodes()));
  Transitions T;
  T.resize(mesh.num_nodes(), landings.num_columns);
  const std::int64_t nodes = landings.num_nodes;
  const int columns = landings.num_columns;
  const int t = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(t)
  for (std::int64_t k = 0; k < nodes; ++k) {
    Barycentric b;
    for (int c = 0; c < columns; ++c) {
      const std::int64_t r = landings.row(k, c);
      const auto i = static_cast<std::size_t>(r);
      if (landings.outcome[i] != 0) {  // a failed step (as sized: successor kFall)
        T.outcome[i] = landings.outcome[i];
        continue;
      }
      if (!mesh.interpolate(landings.point[i], b)) {
        T.outcome[i] = kLeftMesh;
        continue;
      }
      for (int v = 0; v < kSimplexVertices; ++v) {
        T.successor[kSimplexVertices * i + v] = b.node[v];
        T.weight[kSimplexVertices * i + v] = static_cast<float>(b.weight[v]);
      }
      T.reward[i] = landings.reward[i];
    }
  }
  return T;
}

}  // namespace cgopt
