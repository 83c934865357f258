#include "cgopt/control/walker_walks.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

namespace cgopt {

namespace {

/// The action at state x: fixed, or the policy's at the nearest node.
class WalkerPolicyLookup {
 public:
  WalkerPolicyLookup(const Walker& walker, const WalkerWalkPolicy& p, bool needs_mesh)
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
    if (static_cast<std::int64_t>(p.policy.size()) != mesh_->num_nodes())
      throw std::invalid_argument("walks: the policy has " + std::to_string(p.policy.size()) +
                                  " entries, the mesh " + std::to_string(mesh_->num_nodes()) + " nodes");
    for (std::int32_t a : p.policy)
      if (a < 0 || a >= walker.num_actions())
        throw std::invalid_argument("walks: policy action " + std::to_string(a) + " is not in [0, " +
                                    std::to_string(walker.num_actions()) + ")");
  }
  bool inside(const WalkerPoint& x) const {
    for (int d = 0; d < dims_; ++d)
      if (!(x[d] >= mesh_->spec().min[d] && x[d] <= mesh_->spec().max[d])) return false;
    return true;
  }
  int action(const WalkerPoint& x) const {
    if (p_.policy.empty()) return p_.fixed_action;
    WalkerPoint c = x;
    for (int d = 0; d < dims_; ++d) c[d] = std::clamp(c[d], mesh_->spec().min[d], mesh_->spec().max[d]);
    return p_.policy[mesh_->nearest_node(c)];
  }

 private:
  const WalkerWalkPolicy& p_;
  int dims_;
  std::unique_ptr<Mesh> mesh_;
};

WalkOutcome walk(const Walker& walker, const StochasticTerrainParams& terrain, const WalkerPoint& start,
                 const WalkerPolicyLookup& lookup, const StochasticWalkParams& params, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  WalkerPoint x = start;
  WalkOutcome out;
  while (true) {
    if (out.steps_to_fall >= params.max_steps) {
      out.end = kWalkCensored;
      return out;
    }
    const WalkerStep s = walker.step(x, lookup.action(x), draw_terrain_value(terrain, rng));
    ++out.steps_to_fall;
    if (!s.ok) {
      out.end = s.failure;
      return out;
    }
    out.distance += s.distance;
    out.time += s.duration;
    if (params.mesh_exit_is_fall && !lookup.inside(s.next)) {
      out.end = kWalkLeftMesh;
      return out;
    }
    x = s.next;
  }
}

}  // namespace

std::vector<WalkOutcome> run_walker_walks(const Walker& walker, const StochasticTerrainParams& terrain,
                                          const WalkerPoint& start, const WalkerWalkPolicy& policy,
                                          const StochasticWalkParams& params) {
  terrain.validate();
  params.validate();
  if (params.reseat)
    throw std::invalid_argument("walks.reseat: the " + walker.name() +
                                "'s state carries no ground to reseat it on (set reseat = false)");
  for (int d = 0; d < walker.state_dims(); ++d)
    if (!std::isfinite(start[d])) throw std::invalid_argument("walks: the start state is not finite");
  const WalkerPolicyLookup lookup(walker, policy, params.mesh_exit_is_fall);
  return run_walks_in_parallel(params.walks, params.threads, [&](int w) {
    return walk(walker, terrain, start, lookup, params, walk_seed(terrain.seed, w));
  });
}

}  // namespace cgopt
