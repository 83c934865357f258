#include "cgopt/mdp/row_sharing.hpp"

#include "fnv1a.hpp"

namespace cgopt {

std::uint64_t refinement_fingerprint(const VariableMesh& mesh, const std::vector<double>& values) {
  detail::Fnv1a h;
  const std::int64_t nodes = mesh.num_nodes();
  h.add(&nodes, sizeof nodes);
  for (const VariableMesh::Split& s : mesh.splits()) {
    const std::int32_t box = s.box, dim = s.dim;
    h.add(&box, sizeof box);
    h.add(&dim, sizeof dim);
  }
  h.add(values.data(), values.size() * sizeof(double));
  return h.h;
}

}  // namespace cgopt
