#pragma once
/// @file
/// The rows of one mesh node of the transitions: one simulated step per action, the next state
/// interpolated on the mesh (transition_builder.hpp says how invalid nodes and faults are treated).
/// Private to the transition build; chunked_build.hpp runs it over the nodes.

#include <cstdint>
#include <functional>
#include <string>

#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

#include "chunked_build.hpp"

namespace cgopt::detail {

/// Faults met while building rows (one per thread): steps whose simulation threw, and the lowest
/// row that failed in the integrator, with its message.
struct RowFaults {
  std::int64_t exceptions = 0;  ///< (node, impulse) pairs whose simulation threw
  std::int64_t first_row = -1;  ///< lowest integrator-failure row, -1 if none
  std::string first_message;
  /// Row `row` failed in the integrator with `message`.
  void note(std::int64_t row, const std::string& message);
  /// Adds `other`'s exceptions and keeps the lower of the two first rows.
  void merge(const RowFaults& other);
};

/// Where an action's row sits among a node's rows, column action * stride + offset, and what
/// X1m means. The deterministic build uses stride 1 and X1m = the stance toe's x. The stochastic
/// build (stochastic_transitions.hpp) stores terrain sample s of action a in column a * K + s and
/// sets `relative`: every step's ground has its stance toe at x = 0, and X1m is the history
/// coordinate, of the node (ignored here: the simulator's ground already holds it) and of every
/// successor (`next_x1`, the coordinate of the sample this step was taken on).
struct RowLayout {
  int stride = 1;
  int offset = 0;
  bool relative = false;
  double next_x1 = 0.0;
};

/// Fills the rows of mesh nodes into transitions T (sized by Transitions::resize, all falls), or
/// the landings of the nodes of a variable mesh (landings.hpp: the same steps, each next state
/// stored before interpolation). Every row depends only on its node and action, so nodes may be
/// built in any order and on any thread, each with its own simulator.
class NodeRows {
 public:
  NodeRows(const ModelParams& model, const Mesh& mesh, const ActionSet& actions, Transitions& T)
      : model_(model), mesh_(&mesh), actions_(actions), T_(&T) {}
  /// Rows as landings of `tree`'s nodes, in `L` (grown to hold them).
  NodeRows(const ModelParams& model, const VariableMesh& tree, const ActionSet& actions, Landings& L)
      : model_(model), tree_(&tree), actions_(actions), L_(&L) {}

  /// The rows of node k for every action, stepped with `sim` (whose model is this builder's; the
  /// node's state stands on, and its successors are read on, the simulator's terrain), stored in
  /// the columns `layout` gives. Throws only std::bad_alloc.
  void build(StepSimulator& sim, std::int64_t k, RowFaults& faults, RowLayout layout = {}) const;

 private:
  /// Row r from the step's outcome: its successors and reward, or a fall and why.
  void store(std::int64_t r, const StepOutcome& o, const Terrain& terrain, const RowLayout& layout,
             RowFaults& faults) const;
  /// Row r as a fall of outcome `outcome`.
  void fail(std::int64_t r, std::uint8_t outcome) const;
  std::int64_t row(std::int64_t k, int column) const { return T_ ? T_->row(k, column) : L_->row(k, column); }

  const ModelParams& model_;
  const Mesh* mesh_ = nullptr;          // with T_
  const VariableMesh* tree_ = nullptr;  // with L_
  const ActionSet& actions_;
  Transitions* T_ = nullptr;
  Landings* L_ = nullptr;
};

/// Runs a build's nodes through `chunks` on `threads` threads, build_node(thread, node, faults)
/// filling each node's rows with its thread's RowFaults, then puts the merged faults into the
/// report and ends the build (ChunkedBuild::finish: may throw BuildCancelled or what stopped it).
void build_node_rows(ChunkedBuild& chunks, BuildReport& report, int threads,
                     const std::function<void(int, std::int64_t, RowFaults&)>& build_node);

}  // namespace cgopt::detail
