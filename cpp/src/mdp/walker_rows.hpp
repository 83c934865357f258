#pragma once
/// @file
/// The rows of one mesh node of a Walker's chain (walker.hpp): for each terrain sample s, one
/// step_all call steps every action a from the node's state, and row (node, a K + s) holds the
/// step's successors (its next state interpolated on the mesh), reward and outcome, or a fall and
/// why. The compass gait's deterministic and stochastic transitions (transition_builder.hpp,
/// stochastic_transitions.hpp) and every other walker's chain (walker_chain.hpp) are these rows.
/// Private to the transition builds; chunked_build.hpp runs them over the nodes.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

#include "chunked_build.hpp"

namespace cgopt::detail {

/// Faults met while building rows (one per thread): steps whose simulation threw, and the lowest
/// row whose step could not be simulated, with its message.
struct RowFaults {
  std::int64_t exceptions = 0;  ///< groups of steps whose simulation threw (NodeStepFaults::exceptions)
  std::int64_t first_row = -1;  ///< lowest integrator-failure row, -1 if none
  std::string first_message;
  /// Row `row` failed in the integrator with `message`.
  void note(std::int64_t row, const std::string& message);
  /// Adds `other`'s exceptions and keeps the lower of the two first rows.
  void merge(const RowFaults& other);
};

/// Fills the rows of mesh nodes into transitions T (sized by size_for_build, all falls), or the
/// landings of the nodes of a variable mesh (landings.hpp: the same steps, each next state stored
/// before interpolation). Every row depends only on its node, action and sample, so nodes may be
/// built in any order and on any thread, each thread with its own workspace.
class WalkerRows {
 public:
  WalkerRows(const Walker& walker, const std::vector<TerrainSample>& samples, const Mesh& mesh,
             Transitions& T)
      : walker_(walker), samples_(samples), mesh_(&mesh), T_(&T) {}
  /// Rows as landings of `tree`'s nodes, in `L` (grown to hold them).
  WalkerRows(const Walker& walker, const std::vector<TerrainSample>& samples, const VariableMesh& tree,
             Landings& L)
      : walker_(walker), samples_(samples), tree_(&tree), L_(&L) {}

  /// The rows of node k for every action and sample, stepped with `workspace` (the walker's
  /// make_workspace() of the calling thread). Throws only std::bad_alloc.
  void build(WalkerWorkspace* workspace, std::int64_t k, RowFaults& faults) const;

 private:
  /// Row r from one step: its successors and reward, or a fall and why.
  void store(std::int64_t r, const WalkerStep& step) const;

  const Walker& walker_;
  const std::vector<TerrainSample>& samples_;
  const Mesh* mesh_ = nullptr;          // with T_
  const VariableMesh* tree_ = nullptr;  // with L_
  Transitions* T_ = nullptr;
  Landings* L_ = nullptr;
};

/// One workspace per thread (Walker::make_workspace), made before the threads start so that a setup
/// error throws in the caller's thread.
std::vector<std::unique_ptr<WalkerWorkspace>> make_workspaces(const Walker& walker, int threads);

/// Builds the walker's chain into T, sized by size_for_build with its identity set: the nodes of
/// `options`' range on `mesh`, in chunks (checkpoints, progress, cancellation: ChunkedBuild) over
/// options.threads threads, the faults and counts in options.report if given. Throws what
/// ChunkedBuild::finish throws (BuildCancelled, or what stopped the build).
void build_walker_rows(const Walker& walker, const std::vector<TerrainSample>& samples, const Mesh& mesh,
                       const BuildOptions& options, Transitions& T);

/// The landings of the nodes [landings.num_nodes, mesh.num_nodes()) (landings grown to hold them,
/// num_columns set if it is 0), OpenMP over those nodes; with `sharing`, this process steps its
/// slice of them and then holds every process's (row_sharing.hpp). `report`, if given, receives
/// the faults and built_nodes of this process's slice. Returns the rows of the new nodes, stepped
/// here or elsewhere. The caller checks that the landings' columns are the walker's actions x samples.
std::int64_t simulate_walker_rows(const Walker& walker, const std::vector<TerrainSample>& samples,
                                  const VariableMesh& mesh, Landings& landings, int threads,
                                  BuildReport* report, const RowSharing* sharing = nullptr);

}  // namespace cgopt::detail
