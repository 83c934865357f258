#include "cgopt/mdp/row_sharing.hpp"

#include "fnv1a.hpp"

namespace cgopt {

std::uint64_t refinement_fingerprint(const VariableMesh& mesh, const std::vector<double>& values) {
  detail::Fnv1a h;
  const std::string tree = mesh.describe();
  h.add(tree.data(), tree.size());
  h.add(values.data(), values.size() * sizeof(double));
  return h.h;
}

}  // namespace cgopt
