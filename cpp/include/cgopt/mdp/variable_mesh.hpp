#pragma once
/// @file
/// A variable-resolution mesh (Munos & Moore, "Variable resolution discretization in optimal
/// control", Machine Learning 49, 2002; the paper's reference [13]): a kd-trie of boxes over the
/// mesh dimensions of a MeshSpec (1 .. 4, X1m periodic when the spec says so).
///
/// - **Roots.** The uniform mesh's cells are the depth-0 boxes: root box c is the cell whose lower
///   corner is uniform node c (per-dimension cell counts count[d] - 1, or count[0] along a periodic
///   X1m, whose last cell wraps to node 0), numbered as Mesh numbers nodes (dimension 0 fastest).
/// - **Splitting** a leaf box halves it along one dimension into a lower and an upper child. The
///   box's corners are nodes; a split adds the 2^(D-1) midpoints of the box's edges along that
///   dimension that are not nodes yet (shared with any box already holding them). Node ids are
///   append-only: the uniform mesh's nodes keep Mesh's ids 0 .. uniform - 1 and every new node
///   takes the next id, so the nodes added by a split are a contiguous range at the end.
/// - **Coordinates.** A corner is a point of an integer lattice of spacing h_d / 2^kMaxLevel
///   (h_d the uniform spacing); a node's coordinates are min_d + h_d (c_d / 2^kMaxLevel), exactly
///   Mesh's min_d + h_d i_d for a uniform node.
/// - **Interpolation.** A point is located as Mesh locates it (cell and fractions in the root
///   box), then down the tree: at a box split along d, fraction f_d < 1/2 goes to the lower child
///   with fraction 2 f_d, else to the upper with 2 f_d - 1 (both exact in binary floating point;
///   a point on the split face belongs to the upper child, as Mesh's floor puts a point on a
///   cell face into the upper cell). In its leaf it is weighted with the Kuhn triangulation on the
///   leaf's own corners (kuhn_simplex, mesh.hpp: the same formula and tie-breaks as Mesh). With no
///   split, interpolate() returns exactly Mesh::interpolate's nodes and weights, bit for bit.
///
/// **Hanging nodes** (non-conforming faces). Where a split box meets an unsplit neighbour, the
/// split's midpoint on their shared face is a node of the split side only: the neighbour
/// interpolates on its own corners, ignoring it. Across such a face the interpolant is
/// discontinuous (the split side uses the midpoint's value, the other side the average of the
/// face's end corners along the split dimension). Munos & Moore accept this: each leaf's
/// interpolation is a partition of unity, non-negative and exact for affine functions, so the
/// chain built on it is a proper Markov chain; the discontinuity is of the size of the
/// interpolation error the split was made to reduce. In one dimension there are no hanging nodes.
///
/// Not thread-safe to split while another thread interpolates; interpolate, locate and the
/// accessors are const and may run on many threads.

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "cgopt/mdp/mesh.hpp"

namespace cgopt {

/// A box of the tree. Its lower corner and extent are lattice coordinates (units h_d / 2^kMaxLevel).
struct MeshBox {
  std::array<std::int64_t, kMeshDims> lower{};  ///< the lower corner on the lattice
  std::array<std::int8_t, kMeshDims> level{};   ///< halvings along each dimension from the root
  std::int32_t parent = -1;                     ///< -1 for a root box
  std::int32_t child = -1;                      ///< the lower child (child + 1 the upper), -1 for a leaf
  std::int8_t split_dim = -1;                   ///< the dimension the box was halved along (-1: leaf)
  bool leaf() const { return child < 0; }
  /// Total halvings (the depth in the tree).
  int depth() const;
};

/// The most corners a box has (2^kMeshDims).
inline constexpr int kMaxBoxCorners = 1 << kMeshDims;

class VariableMesh {
 public:
  /// Halvings allowed along each dimension (the lattice is 2^kMaxLevel times finer than the root).
  static constexpr int kMaxLevel = 20;
  using Lattice = std::array<std::int64_t, kMeshDims>;

  /// The depth-0 tree of `spec` (validated: MeshSpec::validate).
  explicit VariableMesh(const MeshSpec& spec);

  const MeshSpec& spec() const { return uniform_.spec(); }
  /// The depth-0 mesh.
  const Mesh& uniform() const { return uniform_; }
  int dims() const { return uniform_.dims(); }
  std::int64_t num_nodes() const { return uniform_.num_nodes() + static_cast<std::int64_t>(extra_.size()); }
  std::int64_t num_uniform_nodes() const { return uniform_.num_nodes(); }
  std::int64_t num_boxes() const { return static_cast<std::int64_t>(boxes_.size()); }
  std::int64_t num_root_boxes() const { return roots_; }
  std::int64_t num_leaves() const { return leaves_; }
  const MeshBox& box(std::int32_t b) const { return boxes_.at(static_cast<std::size_t>(b)); }
  /// The leaf boxes, in box order.
  std::vector<std::int32_t> leaves() const;

  /// Mesh coordinates of node k (entries beyond dims are 0).
  WalkerPoint node_point(std::int64_t k) const;
  MeshCoords node_coords(std::int64_t k) const;
  /// The node at lattice point c (wrapped along a periodic X1m), or -1 if there is none.
  std::int32_t node_at(Lattice c) const;

  /// Box b's lower and upper corners and centre in mesh coordinates (entries beyond dims are 0).
  WalkerPoint box_lower(std::int32_t b) const;
  WalkerPoint box_upper(std::int32_t b) const;
  WalkerPoint box_centre(std::int32_t b) const;
  /// Box b's 2^dims corner nodes: corner j has the upper end along dimension d where bit d of j
  /// is set. Returns the number of corners.
  int box_corners(std::int32_t b, std::array<std::int32_t, kMaxBoxCorners>& nodes) const;

  /// The leaf box holding x, or -1 outside the mesh (as Mesh::interpolate); `frac`, if given,
  /// receives x's fractions in [0, 1] within the leaf.
  std::int32_t locate(const std::array<double, kMeshDims>& x,
                      std::array<double, kMeshDims>* frac = nullptr) const;
  /// Barycentric interpolation of x on its leaf's Kuhn simplex. Returns false outside the mesh.
  bool interpolate(const std::array<double, kMeshDims>& x, Barycentric& out) const;
  bool interpolate(const MeshCoords& m, Barycentric& out) const {
    return interpolate(std::array<double, kMeshDims>{m.x1, m.x2, m.dtheta1, m.dtheta2}, out);
  }
  /// The corner of x's leaf nearest to x (each fraction rounds up at 1/2, as Mesh::nearest_node),
  /// or -1 outside the mesh. At depth 0 it is Mesh::nearest_node.
  std::int64_t nearest_node(const std::array<double, kMeshDims>& x) const;

  /// The dimension a split of box b halves by default: the one it has been halved along least
  /// often (ties: the lowest index), so that repeated splits keep boxes of the root's proportions.
  int coarsest_dim(std::int32_t b) const;
  /// Halves leaf box b along dimension `dim` (0 .. dims-1). Returns the ids of the nodes it added
  /// (0 .. 2^(dims-1) of them: midpoints already made by a neighbour's split are shared). Throws
  /// std::invalid_argument if b is not a leaf, dim is out of range or b was halved kMaxLevel times
  /// along it.
  std::vector<std::int32_t> split(std::int32_t b, int dim);

  /// One split of the tree's history: leaf `box` halved along `dim`.
  struct Split {
    std::int32_t box = 0;
    int dim = 0;
  };
  /// Every split made, in the order made (children are numbered in that order, so sorting the
  /// split boxes by their first child recovers it): from_splits(spec(), splits()) rebuilds this
  /// tree with the same box and node ids.
  std::vector<Split> splits() const;
  /// The tree of `spec` after `splits` in order (split() for each; what it throws, naming the
  /// split's position).
  static VariableMesh from_splits(const MeshSpec& spec, const std::vector<Split>& splits);

  /// Canonical text of the mesh for transitions' identities: MeshSpec::describe() at depth 0; after
  /// splits followed by ";tree nodes=N boxes=B fnv1a=H", H the FNV-1a hash of every box's split
  /// dimension in box order (which, with the spec, determines the tree).
  std::string describe() const;

 private:
  struct LatticeHash {
    std::size_t operator()(const Lattice& c) const;
  };
  /// Lattice point c wrapped along a periodic X1m.
  Lattice wrap(Lattice c) const;
  std::int64_t extent(const MeshBox& box, int d) const {
    return std::int64_t{1} << (kMaxLevel - box.level[d]);
  }
  /// The node at lattice point c, made if it does not exist (appended to `added`).
  std::int32_t node_or_add(const Lattice& c, std::vector<std::int32_t>& added);

  Mesh uniform_;
  std::array<std::int64_t, kMeshDims> cells_{};  ///< root boxes along each dimension
  std::int64_t roots_ = 0;
  std::int64_t leaves_ = 0;
  std::vector<MeshBox> boxes_;
  std::vector<Lattice> extra_;  ///< lattice points of the nodes beyond the uniform mesh's
  std::unordered_map<Lattice, std::int32_t, LatticeHash> extra_ids_;
};

/// v (one value per node) interpolated at x on the mesh's leaves into `out`; false (out untouched)
/// outside the mesh.
bool interpolate_value(const VariableMesh& mesh, const std::vector<double>& v, const WalkerPoint& x,
                       double& out);

/// Checks that `entries` values, one per node, of `what` (a policy, a value) are of the uniform
/// mesh `spec`, or of `refined` (non-null) when it is a tree of `spec`. Throws
/// std::invalid_argument "<who>: the refined mesh is of ..., the mesh is ..." or "<who>: <what>
/// has P entries, the mesh N nodes (refined)". For the tables and walks that look a policy up.
void require_node_entries(const std::string& who, const MeshSpec& spec, const VariableMesh* refined,
                          std::size_t entries, const std::string& what);

}  // namespace cgopt
