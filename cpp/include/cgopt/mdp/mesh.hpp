#pragma once
/// @file
/// The mesh over the four post-collision meshing variables (paper, Section II-B) and barycentric
/// interpolation on its Kuhn (Freudenthal) triangulation; or, for another walker (walker.hpp),
/// over the first `dims` (1 .. 4) of its mesh coordinates, none of them periodic.
///
/// Each dimension d has `count[d]` evenly spaced nodes. Dimension 0 (X1m, the stance-toe x) is
/// periodic with the terrain's period P: nodes at 0, P/n, ..., P (n-1)/n, and the last node
/// neighbours the first. The other dimensions span [min, max] with nodes at both ends. This is
/// how the paper's table of "elements" maps to nodes: 140 over [0, 7) m (spacing 0.05 m, wrapping),
/// 15 over [-0.85, -0.15] m (0.05 m), 14 over [-3, -0.4] rad/s (0.2), 14 over [-0.1, 5.1] rad/s (0.4).
///
/// Node index: i0 + n0 (i1 + n1 (i2 + n2 i3)) (X1m fastest). A point outside [min, max] in a
/// non-periodic dimension has no interpolation: it belongs to the absorbing fall state.
///
/// With dims = D < 4 only dimensions 0 .. D-1 exist (counts, ranges, node indices, fractions); the
/// simplex has D + 1 vertices and the slots beyond hold the last vertex with weight 0. The default
/// (dims = 4, dimension 0 periodic) computes exactly as the 4-D mesh always has.
///
/// Barycentric interpolation: in the cell with lower corner i and fractions f in [0, 1]^4, sort the
/// dimensions so f_p1 >= f_p2 >= f_p3 >= f_p4; the simplex holding the point has vertices
/// v0 = i, v_k = v_{k-1} + e_pk, with weights 1 - f_p1, f_p1 - f_p2, ..., f_p4. The weights are
/// non-negative, sum to one, reproduce affine functions exactly and are continuous across cells.

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

inline constexpr int kMeshDims = 4;
inline constexpr int kSimplexVertices = kMeshDims + 1;
static_assert(kMeshDims == kMaxWalkerDims, "a walker's state must fit the mesh");

struct MeshSpec {
  std::array<int, kMeshDims> count{140, 15, 14, 14};
  std::array<double, kMeshDims> min{0.0, -0.85, -3.0, -0.1};
  std::array<double, kMeshDims> max{kPaperPeriod, -0.15, -0.4, 5.1};  ///< max[0] is the period (excluded)
  int dims = kMeshDims;  ///< dimensions used: 0 .. dims-1 (not an INI key: the walker's)
  bool periodic = true;  ///< dimension 0 wraps with period max[0] - min[0] (the compass gait's X1m)

  /// The INI keys of [mesh]: counts and ranges of X2m..X4m, the count of X1m (its range is the
  /// terrain period).
  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = MeshSpec;
    visit([](S& s) -> int& { return s.count[0]; },
          Field{"x1_count", "nodes along X1m, the stance-toe x over one terrain period (wraps)"}.between(
              1, 100000));
    visit([](S& s) -> int& { return s.count[1]; },
          Field{"x2_count", "nodes along X2m, swing-toe x relative to the stance toe"}.between(2, 100000));
    visit([](S& s) -> double& { return s.min[1]; }, Field{"x2_min", "X2m lower end", "m"}.at_most(0));
    visit([](S& s) -> double& { return s.max[1]; }, Field{"x2_max", "X2m upper end", "m"}.at_most(0));
    visit([](S& s) -> int& { return s.count[2]; },
          Field{"dtheta1_count", "nodes along X3m, the stance-leg angular velocity"}.between(2, 100000));
    visit([](S& s) -> double& { return s.min[2]; }, Field{"dtheta1_min", "X3m lower end", "rad/s"});
    visit([](S& s) -> double& { return s.max[2]; }, Field{"dtheta1_max", "X3m upper end", "rad/s"});
    visit([](S& s) -> int& { return s.count[3]; },
          Field{"dtheta2_count", "nodes along X4m, the swing-leg relative angular velocity"}.between(2,
                                                                                                     100000));
    visit([](S& s) -> double& { return s.min[3]; }, Field{"dtheta2_min", "X4m lower end", "rad/s"});
    visit([](S& s) -> double& { return s.max[3]; }, Field{"dtheta2_max", "X4m upper end", "rad/s"});
  }

  /// The paper's table (411,600 nodes).
  static MeshSpec paper();
  /// A 1-D mesh of `count` nodes over [lo, hi], not periodic (the rimless wheel's omega).
  static MeshSpec line(int count, double lo, double hi);
  /// A 2-D mesh: `periodic_count` nodes over [0, period) along dimension 0 (wraps), then `count`
  /// nodes over [lo, hi] (the rimless wheel on a terrain: contact x, omega).
  static MeshSpec periodic_and_line(int periodic_count, double period, int count, double lo, double hi);
  /// Dimension 0 spans one terrain period: min[0] = 0, max[0] = period.
  double period() const { return max[0] - min[0]; }
  std::int64_t num_nodes() const;
  /// Throws std::invalid_argument naming the dimension when a count is < 2 (< 1 for a periodic X1m),
  /// a range is empty or not finite, min[0] != 0 for a periodic X1m, or dims is not in 1 .. 4.
  void validate() const;
  /// Canonical text for identifying transition files (a mesh other than 4-D with periodic X1m
  /// begins with "dims=D;" and closes dimension 0 with "]").
  std::string describe() const;
};

/// A point's simplex: up to five nodes and their weights (weights of unused slots are 0).
struct Barycentric {
  std::array<std::int32_t, kSimplexVertices> node{};
  std::array<double, kSimplexVertices> weight{};
};

/// The Kuhn simplex of a point whose fractions in its box (cell) are f (in [0, 1] along each of
/// the first `dims` dimensions), as the file's comment describes: the dimensions sorted by
/// decreasing fraction (ties by index), the weights 1 - f_p1, f_p1 - f_p2, ..., f_pD. `first` is
/// the box's lower corner node; up(d) moves a running vertex (starting at that corner) one box
/// edge up along d and returns its node. Slots beyond dims repeat the last vertex with weight 0.
/// Mesh and VariableMesh (variable_mesh.hpp) both interpolate with it.
template <class Up>
void kuhn_simplex(const std::array<double, kMeshDims>& f, int dims, std::int32_t first, Up&& up,
                  Barycentric& out) {
  std::array<int, kMeshDims> order{0, 1, 2, 3};
  std::sort(order.begin(), order.begin() + dims,
            [&f](int a, int b) { return f[a] > f[b] || (f[a] == f[b] && a < b); });
  out.node[0] = first;
  out.weight[0] = 1.0 - f[order[0]];
  for (int k = 0; k < dims; ++k) {
    const int d = order[k];
    out.node[k + 1] = up(d);
    out.weight[k + 1] = f[d] - (k + 1 < dims ? f[order[k + 1]] : 0.0);
  }
  for (int k = dims + 1; k < kSimplexVertices; ++k) {  // a mesh of fewer dimensions: empty slots
    out.node[k] = out.node[dims];
    out.weight[k] = 0.0;
  }
}

class Mesh {
 public:
  explicit Mesh(const MeshSpec& spec);

  const MeshSpec& spec() const { return spec_; }
  std::int64_t num_nodes() const { return num_nodes_; }
  double spacing(int d) const { return h_[d]; }
  int dims() const { return dims_; }

  /// Mesh coordinates of node k.
  MeshCoords node_coords(std::int64_t k) const;
  /// Mesh coordinates of node k as a point (entries beyond dims are 0).
  WalkerPoint node_point(std::int64_t k) const;
  /// Per-dimension indices of node k.
  std::array<int, kMeshDims> node_indices(std::int64_t k) const;
  std::int64_t node_index(const std::array<int, kMeshDims>& i) const;

  /// Barycentric interpolation of point x (X1m wrapped by the period). Returns false if x lies
  /// outside the mesh in a non-periodic dimension (or is not finite): the fall state.
  bool interpolate(const std::array<double, kMeshDims>& x, Barycentric& out) const;
  /// The cell holding x (per-dimension lower-corner indices) and x's fractions in it, as
  /// interpolate() finds them; false outside the mesh.
  bool locate(const std::array<double, kMeshDims>& x, std::array<int, kMeshDims>& cell,
              std::array<double, kMeshDims>& frac) const;
  bool interpolate(const MeshCoords& m, Barycentric& out) const {
    return interpolate(std::array<double, kMeshDims>{m.x1, m.x2, m.dtheta1, m.dtheta2}, out);
  }
  /// The node nearest to x, or -1 outside the mesh: each coordinate rounds to the closer of its
  /// cell's two nodes, a coordinate exactly half-way to the upper one; in X1m the upper half of
  /// the last cell goes to node 0 (the wrap).
  std::int64_t nearest_node(const std::array<double, kMeshDims>& x) const;

 private:
  MeshSpec spec_;
  int dims_ = kMeshDims;
  std::int64_t num_nodes_;
  std::array<double, kMeshDims> h_{};
  std::array<std::int64_t, kMeshDims> stride_{};
};

}  // namespace cgopt
