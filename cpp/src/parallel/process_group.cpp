#include "cgopt/parallel/process_group.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "cgopt/mdp/build_options.hpp"

namespace cgopt {

std::vector<std::int64_t> partition_nodes(std::int64_t nodes, int ranks) {
  if (nodes < 0 || ranks < 1)
    throw std::invalid_argument("partition_nodes: needs nodes >= 0 and ranks >= 1, got " +
                                std::to_string(nodes) + " nodes and " + std::to_string(ranks) + " ranks");
  // Whole chunks, spread as evenly as possible: the last `extra` ranks get one chunk more, so the
  // last chunk, which may be short, goes to a rank with more chunks (sizes then differ by at most
  // one chunk); the last boundary is clamped to the node count.
  const std::int64_t chunks = (nodes + kBuildChunkNodes - 1) / kBuildChunkNodes;
  const std::int64_t base = chunks / ranks, extra = chunks % ranks;
  std::vector<std::int64_t> b(static_cast<std::size_t>(ranks) + 1, 0);
  for (int r = 0; r < ranks; ++r) {
    const std::int64_t c = base + (r >= ranks - extra ? 1 : 0);
    b[r + 1] = std::min(nodes, b[r] + c * kBuildChunkNodes);
  }
  return b;
}

}  // namespace cgopt
