#pragma once
/// @file
/// The action a walker (walker.hpp) takes at a post-collision state in its walks (walker_walks.hpp)
/// and trials (walker_trial.hpp): a fixed action, or a solved policy's action at the nearest node of
/// the walker's mesh, and whether a state lies in that mesh's box.

#include <cstdint>
#include <memory>
#include <vector>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

/// A fixed action, or a policy's action at the nearest node of `mesh` or of its refinement (a
/// periodic X1m wrapped, the other coordinates clamped into the mesh box).
struct WalkerWalkPolicy {
  int fixed_action = 0;
  MeshSpec mesh;                     ///< the walker's mesh (dims = state_dims()), for `policy` and
                                     ///< mesh_exit_is_fall
  std::vector<std::int32_t> policy;  ///< per node; empty: always fixed_action
  /// The refined mesh `policy` is of (chain_refinement.hpp), whose spec must be `mesh`; null: `mesh`.
  std::shared_ptr<const VariableMesh> refined;
};

/// A WalkerWalkPolicy checked against its walker, ready to look actions up.
class WalkerPolicyLookup {
 public:
  /// `needs_mesh`: inside() will be asked (mesh_exit_is_fall). Throws std::invalid_argument for a
  /// fixed action out of range, a mesh of another dimension than the walker's state, or a policy
  /// not of the mesh's size or with actions out of range. Keeps a reference to `policy`.
  WalkerPolicyLookup(const Walker& walker, const WalkerWalkPolicy& policy, bool needs_mesh);
  /// Whether x lies in the mesh box (a periodic X1m always does).
  bool inside(const WalkerPoint& x) const;
  /// The action at x.
  int action(const WalkerPoint& x) const;

 private:
  const WalkerWalkPolicy& p_;
  int dims_;
  std::unique_ptr<Mesh> mesh_;
};

}  // namespace cgopt
