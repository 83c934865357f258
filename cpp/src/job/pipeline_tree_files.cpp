// The run-folder files of a refined mesh, shared by the refined stochastic chain and the refined
// deterministic MDP.
#include <vector>

#include "cgopt/core/run_files.hpp"

#include "pipeline_stages.hpp"

namespace cgopt::detail {
namespace fs = std::filesystem;

void write_tree_files(const VariableMesh& mesh, const fs::path& dir) {
  const std::vector<VariableMesh::Split> history = mesh.splits();
  std::vector<std::int32_t> splits;
  for (const VariableMesh::Split& sp : history) splits.insert(splits.end(), {sp.box, sp.dim});
  write_file_atomically((dir / "mesh_splits.npy").string(),
                        npy_bytes(splits, {static_cast<std::int64_t>(history.size()), 2}));
  std::vector<double> nodes;
  nodes.reserve(static_cast<std::size_t>(mesh.num_nodes()) * kMeshDims);
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
    const WalkerPoint x = mesh.node_point(k);
    nodes.insert(nodes.end(), x.begin(), x.end());
  }
  write_file_atomically((dir / "mesh_nodes.npy").string(), npy_bytes(nodes, {mesh.num_nodes(), kMeshDims}));
}

}  // namespace cgopt::detail
