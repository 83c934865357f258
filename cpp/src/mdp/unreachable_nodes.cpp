#include "cgopt/mdp/unreachable_nodes.hpp"

#include <stdexcept>
#include <string>

#include <omp.h>

namespace cgopt {

std::vector<char> unreachable_nodes(const Walker& walker, const std::vector<WalkerPoint>& points,
                                    double terrain_value, int threads) {
  const auto n = static_cast<std::int64_t>(points.size());
  std::vector<char> out(points.size(), 0);
  const int t = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(t)
  for (std::int64_t k = 0; k < n; ++k)
    out[static_cast<std::size_t>(k)] =
        walker.strike_produces(points[static_cast<std::size_t>(k)], terrain_value) ? 0 : 1;
  return out;
}

std::int64_t drop_unreachable_successors(Transitions& T, const std::vector<char>& unreachable) {
  T.require_whole("drop_unreachable_successors");
  if (static_cast<std::int64_t>(unreachable.size()) != T.num_nodes)
    throw std::invalid_argument("drop_unreachable_successors: " + std::to_string(unreachable.size()) +
                                " flags for transitions of " + std::to_string(T.num_nodes) + " nodes");
  std::int64_t changed = 0;
  const std::int64_t rows = T.num_rows();
  for (std::int64_t r = 0; r < rows; ++r) {
    if (T.falls(r)) continue;
    std::int32_t* succ = &T.successor[kSimplexVertices * r];
    float* w = &T.weight[kSimplexVertices * r];
    double kept = 0.0, dropped = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v) {
      if (!(w[v] > 0.0f)) continue;
      (unreachable[static_cast<std::size_t>(succ[v])] ? dropped : kept) += w[v];
    }
    if (!(dropped > 0.0) || !(kept > 0.0)) continue;
    for (int v = 0; v < kSimplexVertices; ++v) {
      if (!(w[v] > 0.0f)) continue;
      w[v] = unreachable[static_cast<std::size_t>(succ[v])] ? 0.0f : static_cast<float>(w[v] / kept);
    }
    ++changed;
  }
  return changed;
}

}  // namespace cgopt
