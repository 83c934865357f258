#pragma once
/// @file
/// The continuous outcome of every row of a transition build, before interpolation: where each
/// (node, column) step landed (its next post-collision state in mesh coordinates), its reward, or
/// why it failed. Kept beside a variable-resolution mesh (variable_mesh.hpp) so that refining the
/// mesh re-simulates only the rows of the nodes a split added, and re-weights every other row by
/// locating its stored landing on the refined tree (interpolate_landings), without integrating
/// again.
///
/// Layout as Transitions: row = node * num_columns + column, nodes 0 .. num_nodes - 1 (node ids of
/// a VariableMesh are append-only, so a refinement appends rows). A row's outcome is 0 when the
/// step succeeded (its landing point and reward are set; the row of the transitions is then
/// barycentric, or a fall with kLeftMesh when the landing lies outside the mesh) or the failure's
/// code (a fall row with that outcome).

#include <cstdint>
#include <vector>

#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

struct Landings {
  int num_columns = 0;                ///< rows per node (actions, or actions x terrain samples)
  std::int64_t num_nodes = 0;         ///< nodes whose rows are held: 0 .. num_nodes - 1
  std::vector<WalkerPoint> point;     ///< rows: the landing in mesh coordinates (when outcome is 0)
  std::vector<double> reward;         ///< rows: the step's reward [m] (0 on failure)
  std::vector<std::uint8_t> outcome;  ///< rows: 0 = landed, else the failure code (1 .. 249)

  std::int64_t num_rows() const { return num_nodes * num_columns; }
  std::int64_t row(std::int64_t node, int column) const { return node * num_columns + column; }
  /// Grows to `nodes` nodes; the new rows are failures with outcome kInvalidNode until set. Throws
  /// std::invalid_argument if nodes < num_nodes or num_columns < 1.
  void grow(std::int64_t nodes);
  /// Stores row r: a landing at `next` with reward `distance`, or a failure with code `failure`.
  void set(std::int64_t r, bool ok, std::uint8_t failure, const WalkerPoint& next, double distance);
};

/// A refinement's steps from leaf box centres (its scores: the interpolation error there), every
/// column's, once per box, kept across rounds.
struct CentreSteps {
  Landings steps;                       ///< a node per stepped centre, its columns the rows'
  std::vector<std::int64_t> centre_of;  ///< per box: its node in `steps`, -1 if not stepped
};

/// The transitions of the landings' rows on `mesh`: every row re-located and re-weighted
/// (VariableMesh::interpolate), a fall with the row's outcome where the step failed and with
/// kLeftMesh where its landing lies outside the mesh. Needs landings.num_nodes == mesh.num_nodes()
/// (else std::invalid_argument). OpenMP over nodes (threads 0: OpenMP's default). On a depth-0 tree
/// the rows are exactly those the uniform build stores from the same steps.
Transitions interpolate_landings(const Landings& landings, const VariableMesh& mesh, int threads = 0);

}  // namespace cgopt
