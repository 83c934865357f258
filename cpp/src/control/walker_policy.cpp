#include "cgopt/control/walker_policy.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace cgopt {

WalkerPolicyLookup::WalkerPolicyLookup(const Walker& walker, const WalkerWalkPolicy& p, bool needs_mesh)
    : p_(p), dims_(walker.state_dims()) {
  if (p.fixed_action < 0 || p.fixed_action >= walker.num_actions())
    throw std::invalid_argument("walks: the fixed action " + std::to_string(p.fixed_action) +
                                " is not in [0, " + std::to_string(walker.num_actions()) + ")");
  if (p.policy.empty() && !needs_mesh) return;
  if (p.mesh.dims != dims_)
    throw std::invalid_argument("walks: the mesh has " + std::to_string(p.mesh.dims) + " dimensions, the " +
                                walker.name() + "'s state " + std::to_string(dims_));
  mesh_ = std::make_unique<Mesh>(p.mesh);
  if (p.policy.empty()) return;
  require_node_entries("walks", p.mesh, p.refined.get(), p.policy.size(), "the policy");
  for (std::int32_t a : p.policy)
    if (a < 0 || a >= walker.num_actions())
      throw std::invalid_argument("walks: policy action " + std::to_string(a) + " is not in [0, " +
                                  std::to_string(walker.num_actions()) + ")");
}

bool WalkerPolicyLookup::inside(const WalkerPoint& x) const {
  const MeshSpec& s = mesh_->spec();
  for (int d = s.periodic ? 1 : 0; d < dims_; ++d)
    if (!(x[d] >= s.min[d] && x[d] <= s.max[d])) return false;
  return true;
}

int WalkerPolicyLookup::action(const WalkerPoint& x) const {
  if (p_.policy.empty()) return p_.fixed_action;
  const MeshSpec& s = mesh_->spec();
  WalkerPoint c = x;  // nearest_node wraps a periodic X1m itself
  for (int d = s.periodic ? 1 : 0; d < dims_; ++d) c[d] = std::clamp(c[d], s.min[d], s.max[d]);
  const std::int64_t node = p_.refined ? p_.refined->nearest_node(c) : mesh_->nearest_node(c);
  return node < 0 ? p_.fixed_action : p_.policy[node];  // a non-finite state has no node
}

}  // namespace cgopt
