// The variable-resolution mesh (variable_mesh.hpp): bit-identical to Mesh at depth 0, node sharing
// and append-only ids when boxes split, locating on split faces and across the periodic seam,
// partition of unity and affine reproduction inside every leaf, and the hanging-node discontinuity.
#include <cmath>
#include <cstring>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "cgopt/mdp/variable_mesh.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::invalid_argument_message;

namespace {

MeshSpec spec_2d() {
  MeshSpec s = test_support::small_4d_mesh_spec();
  s.dims = 2;
  s.count = {4, 3, 1, 1};
  return s;
}

/// A random point of the box of s, a tenth of it beyond each end (outside non-periodic ranges, and
/// wrapped along a periodic X1m); one point in eight lies on a lattice of eighths of the spacing,
/// so that points on cell and box faces are drawn too.
std::array<double, 4> random_point(const MeshSpec& s, std::mt19937_64& rng) {
  std::array<double, 4> x{};
  for (int d = 0; d < s.dims; ++d) {
    const double span = s.max[d] - s.min[d];
    const int cells = d == 0 && s.periodic ? s.count[d] : s.count[d] - 1;
    if (rng() % 8 == 0) {
      const int k = std::uniform_int_distribution<int>(-cells, 9 * cells)(rng);
      x[d] = s.min[d] + span * (k / (8.0 * cells));
    } else {
      x[d] = std::uniform_real_distribution<double>(s.min[d] - 0.1 * span, s.max[d] + 0.1 * span)(rng);
    }
  }
  return x;
}

bool same_bits(const Barycentric& a, const Barycentric& b) {
  return a.node == b.node && std::memcmp(a.weight.data(), b.weight.data(), sizeof(a.weight)) == 0;
}

void expect_depth_zero_is_mesh(const MeshSpec& spec, std::uint64_t seed) {
  const Mesh mesh(spec);
  const VariableMesh tree(spec);
  ASSERT_EQ(tree.num_nodes(), mesh.num_nodes());
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) ASSERT_EQ(tree.node_point(k), mesh.node_point(k));
  std::mt19937_64 rng(seed);
  int inside = 0;
  for (int n = 0; n < 20000; ++n) {
    const std::array<double, 4> x = random_point(spec, rng);
    Barycentric a, b;
    const bool in_mesh = mesh.interpolate(x, a);
    ASSERT_EQ(tree.interpolate(x, b), in_mesh);
    ASSERT_EQ(tree.nearest_node(x), mesh.nearest_node(x));
    if (!in_mesh) continue;
    ++inside;
    ASSERT_TRUE(same_bits(a, b)) << "point " << n;
  }
  EXPECT_GT(inside, 5000);
}

double affine(const WalkerPoint& x) { return 0.3 + 1.5 * x[0] - 2.0 * x[1] + 0.7 * x[2] + 0.25 * x[3]; }

/// Splits `splits` random leaves of the tree, each along a random dimension.
void split_randomly(VariableMesh& tree, int splits, std::mt19937_64& rng) {
  for (int s = 0; s < splits; ++s) {
    const std::vector<std::int32_t> leaves = tree.leaves();
    const std::int32_t b = leaves[rng() % leaves.size()];
    tree.split(b, static_cast<int>(rng() % static_cast<unsigned>(tree.dims())));
  }
}
}  // namespace

TEST(VariableMesh, DepthZeroIsTheUniformMeshBitForBit) {
  expect_depth_zero_is_mesh(MeshSpec::line(13, 0.0, 4.0), 1);
  expect_depth_zero_is_mesh(test_support::small_4d_mesh_spec(), 2);
  expect_depth_zero_is_mesh(spec_2d(), 3);
  MeshSpec one_cell = spec_2d();  // a periodic X1m of one node: its only cell wraps onto itself
  one_cell.count[0] = 1;
  expect_depth_zero_is_mesh(one_cell, 4);
  MeshSpec open = test_support::small_4d_mesh_spec();
  open.periodic = false;
  expect_depth_zero_is_mesh(open, 5);
}

TEST(VariableMesh, RootBoxesAreTheUniformCells) {
  const MeshSpec spec = test_support::small_4d_mesh_spec();
  const VariableMesh tree(spec);
  EXPECT_EQ(tree.num_root_boxes(), 7 * 4 * 3 * 5);  // periodic X1m: 7 cells of 7 nodes
  EXPECT_EQ(tree.num_leaves(), tree.num_root_boxes());
  const Mesh mesh(spec);
  std::array<std::int32_t, kMaxBoxCorners> corners{};
  // The last X1m cell wraps: its upper corners are the nodes at X1m = 0.
  const std::int32_t b = 6 + 7 * (1 + 4 * (2 + 3 * 4));
  ASSERT_EQ(tree.box_corners(b, corners), 16);
  EXPECT_EQ(corners[0], mesh.node_index({6, 1, 2, 4}));
  EXPECT_EQ(corners[1], mesh.node_index({0, 1, 2, 4}));
  EXPECT_EQ(corners[15], mesh.node_index({0, 2, 3, 5}));
  EXPECT_NEAR(tree.box_upper(b)[0], 7.0, 1e-12);
  EXPECT_NEAR(tree.box_centre(b)[0], 6.5, 1e-12);
  EXPECT_NEAR(tree.box_centre(b)[3], -0.1 + 4.5 * 1.04, 1e-12);  // X4m spacing 5.2 / 5
}

TEST(VariableMesh, SplitsShareMidpointsAndAppendNodeIds) {
  VariableMesh tree(spec_2d());  // 4 x 3 nodes, X1m periodic: 4 x 2 boxes
  const std::int64_t n0 = tree.num_nodes();
  ASSERT_EQ(n0, 12);
  // Box 0 halved along X1m adds the midpoints of its two X1m edges.
  const std::vector<std::int32_t> a = tree.split(0, 0);
  ASSERT_EQ(a, (std::vector<std::int32_t>{12, 13}));
  EXPECT_NEAR(tree.node_point(12)[0], 0.875, 1e-15);  // spacing 1.75
  EXPECT_NEAR(tree.node_point(12)[1], -0.85, 1e-15);
  EXPECT_NEAR(tree.node_point(13)[1], -0.5, 1e-15);
  // Box 4 (the one above box 0 along X2m) shares the edge X2m = -0.5: one new midpoint.
  const std::vector<std::int32_t> b = tree.split(4, 0);
  ASSERT_EQ(b, (std::vector<std::int32_t>{14}));
  EXPECT_NEAR(tree.node_point(14)[1], -0.15, 1e-15);
  EXPECT_EQ(tree.num_leaves(), 10);
  EXPECT_EQ(tree.num_boxes(), 12);
  // The children: lower and upper halves; their corners include the shared midpoint 13.
  const MeshBox& parent = tree.box(4);
  EXPECT_FALSE(parent.leaf());
  std::array<std::int32_t, kMaxBoxCorners> lo{}, hi{};
  tree.box_corners(parent.child, lo);
  tree.box_corners(parent.child + 1, hi);
  EXPECT_EQ(lo[1], 13);  // lower child, upper end along X1m, lower along X2m
  EXPECT_EQ(hi[0], 13);
  EXPECT_EQ(tree.box(parent.child).depth(), 1);
  // A split of the last X1m cell puts its midpoints near the period, and a point there locates in it.
  const std::vector<std::int32_t> c = tree.split(3, 0);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR(tree.node_point(c[0])[0], 6.125, 1e-15);
  std::array<double, 4> f{};
  const std::int32_t leaf = tree.locate({6.9, -0.8, 0.0, 0.0}, &f);
  EXPECT_EQ(leaf, tree.box(3).child + 1);
  EXPECT_NEAR(f[0], (6.9 - 6.125) / 0.875, 1e-12);
}

TEST(VariableMesh, LocatesPointsOnSplitFacesAndAcrossThePeriodicSeam) {
  VariableMesh tree(MeshSpec::line(3, 0.0, 2.0));
  tree.split(0, 0);                      // node 3 at 0.5
  tree.split(tree.box(0).child + 1, 0);  // node 4 at 0.75
  std::array<double, 4> f{};
  // On the face at 0.5: the upper child, fraction 0, all the weight on node 3.
  const std::int32_t b = tree.locate({0.5, 0, 0, 0}, &f);
  EXPECT_EQ(b, tree.box(tree.box(0).child + 1).child);
  EXPECT_EQ(f[0], 0.0);
  Barycentric w;
  ASSERT_TRUE(tree.interpolate(WalkerPoint{0.5, 0, 0, 0}, w));
  EXPECT_EQ(w.node[0], 3);
  EXPECT_EQ(w.weight[0], 1.0);
  ASSERT_TRUE(tree.interpolate(WalkerPoint{0.625, 0, 0, 0}, w));
  EXPECT_EQ(w.node[0], 3);
  EXPECT_EQ(w.node[1], 4);
  EXPECT_DOUBLE_EQ(w.weight[1], 0.5);
  ASSERT_TRUE(tree.interpolate(WalkerPoint{2.0, 0, 0, 0}, w));  // the upper end
  EXPECT_EQ(w.node[1], 2);
  EXPECT_EQ(w.weight[1], 1.0);
  EXPECT_FALSE(tree.interpolate(WalkerPoint{2.0 + 1e-12, 0, 0, 0}, w));
  EXPECT_EQ(tree.locate({-1e-12, 0, 0, 0}), -1);
  EXPECT_EQ(tree.nearest_node({0.7, 0, 0, 0}), 4);

  // Periodic: the seam X1m = period is X1m = 0; just below it is the wrapping last cell.
  VariableMesh ring(spec_2d());
  ring.split(3, 0);
  const std::int32_t at_seam = ring.locate({7.0, -0.85, 0, 0}, &f);
  EXPECT_EQ(at_seam, 0);
  EXPECT_EQ(f[0], 0.0);
  EXPECT_EQ(ring.locate({-1e-9, -0.85, 0, 0}), ring.box(3).child + 1);
  EXPECT_EQ(ring.locate({14.0 - 0.1, -0.85, 0, 0}), ring.box(3).child + 1);
  ASSERT_TRUE(ring.interpolate(WalkerPoint{7.0 - 1e-12, -0.85, 0, 0}, w));
  double on_node0 = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v)
    if (w.node[v] == 0) on_node0 += w.weight[v];
  EXPECT_NEAR(on_node0, 1.0, 1e-9);
}

TEST(VariableMesh, WeightsArePartitionsOfUnityAndReproduceAffineFunctionsInEveryLeaf) {
  for (const MeshSpec& spec : {test_support::small_4d_mesh_spec(), spec_2d(), MeshSpec::line(9, -1.0, 3.0)}) {
    VariableMesh tree(spec);
    std::mt19937_64 rng(11);
    split_randomly(tree, 300, rng);
    EXPECT_GT(tree.num_nodes(), tree.num_uniform_nodes());
    int checked = 0;
    for (int n = 0; n < 20000; ++n) {
      std::array<double, 4> x = random_point(spec, rng);
      Barycentric b;
      if (!tree.interpolate(x, b)) continue;
      const WalkerPoint lo = tree.box_lower(tree.locate(x));
      if (spec.periodic && lo[0] >= spec.max[0] - tree.uniform().spacing(0) - 1e-12) continue;  // wraps
      x[0] = spec.periodic ? std::fmod(std::fmod(x[0], spec.max[0]) + spec.max[0], spec.max[0]) : x[0];
      double sum = 0.0, g = 0.0;
      for (int v = 0; v < kSimplexVertices; ++v) {
        ASSERT_GE(b.weight[v], 0.0);
        ASSERT_GE(b.node[v], 0);
        ASSERT_LT(b.node[v], tree.num_nodes());
        sum += b.weight[v];
        g += b.weight[v] * affine(tree.node_point(b.node[v]));
      }
      WalkerPoint p{};
      for (int d = 0; d < spec.dims; ++d) p[d] = x[d];
      ASSERT_NEAR(sum, 1.0, 1e-12);
      ASSERT_NEAR(g, affine(p), 1e-9) << "point " << n;
      ++checked;
    }
    EXPECT_GT(checked, 5000);
  }
}

TEST(VariableMesh, EveryLeafCornerIsANodeAndNodesAreUnique) {
  VariableMesh tree(test_support::small_4d_mesh_spec());
  std::mt19937_64 rng(3);
  split_randomly(tree, 200, rng);
  std::array<std::int32_t, kMaxBoxCorners> corners{};
  for (std::int32_t b : tree.leaves()) {
    const int n = tree.box_corners(b, corners);
    for (int j = 0; j < n; ++j) ASSERT_GE(corners[j], 0);
  }
  std::set<std::array<double, 4>> points;
  for (std::int64_t k = 0; k < tree.num_nodes(); ++k) points.insert(tree.node_point(k));
  EXPECT_EQ(static_cast<std::int64_t>(points.size()), tree.num_nodes());
}

TEST(VariableMesh, AHangingNodeMakesTheInterpolantJumpAcrossItsFace) {
  // Box 0 halved along X1m has a midpoint on its upper X2m face; box 4 beyond that face does not use it.
  VariableMesh tree(spec_2d());
  tree.split(0, 0);
  const std::int32_t hanging = 13;  // (0.875, -0.5)
  ASSERT_NEAR(tree.node_point(hanging)[1], -0.5, 1e-15);
  std::vector<double> value(static_cast<std::size_t>(tree.num_nodes()), 0.0);
  value[hanging] = 1.0;
  const auto at = [&](double x1, double x2) {
    Barycentric b;
    EXPECT_TRUE(tree.interpolate(WalkerPoint{x1, x2, 0, 0}, b));
    double v = 0.0;
    for (int k = 0; k < kSimplexVertices; ++k) v += b.weight[k] * value[b.node[k]];
    return v;
  };
  EXPECT_NEAR(at(0.875, -0.5 - 1e-12), 1.0, 1e-9);  // the split side sees the node
  EXPECT_EQ(at(0.875, -0.5), 0.0);                  // the face belongs to box 4, which does not
  EXPECT_EQ(at(0.875, -0.5 + 1e-12), 0.0);
}

TEST(VariableMesh, SplitRefusesWhatCannotBeSplit) {
  VariableMesh tree(MeshSpec::line(3, 0.0, 2.0));
  tree.split(0, 0);
  EXPECT_NE(invalid_argument_message([&] { tree.split(0, 0); }).find("not a leaf"), std::string::npos);
  EXPECT_NE(invalid_argument_message([&] { tree.split(1, 1); }).find("dimension"), std::string::npos);
  EXPECT_NE(invalid_argument_message([&] { tree.split(99, 0); }).find("does not exist"), std::string::npos);
  std::int32_t b = 1;
  for (int level = 0; level < VariableMesh::kMaxLevel; ++level) {
    tree.split(b, 0);
    b = tree.box(b).child;
  }
  EXPECT_NE(invalid_argument_message([&] { tree.split(b, 0); }).find("the most"), std::string::npos);
  EXPECT_EQ(tree.coarsest_dim(b), 0);
}

TEST(VariableMesh, SplitsReplayedFromTheSpecRebuildTheSameTree) {
  // Splits made out of box order (a leaf made late split before one made early), so that replaying
  // in box order would number the children differently: splits() must give the order they were made.
  const MeshSpec spec = test_support::small_4d_mesh_spec();
  VariableMesh tree(spec);
  std::mt19937_64 rng(11);
  split_randomly(tree, 40, rng);
  tree.split(3, 1);
  const std::vector<VariableMesh::Split> history = tree.splits();
  ASSERT_EQ(static_cast<std::int64_t>(history.size()), (tree.num_boxes() - tree.num_root_boxes()) / 2);
  EXPECT_EQ(history.back().box, 3);
  const VariableMesh again = VariableMesh::from_splits(spec, history);
  ASSERT_EQ(again.num_nodes(), tree.num_nodes());
  ASSERT_EQ(again.num_boxes(), tree.num_boxes());
  EXPECT_EQ(again.describe(), tree.describe());
  for (std::int64_t k = 0; k < tree.num_nodes(); ++k) ASSERT_EQ(again.node_point(k), tree.node_point(k));
  for (int n = 0; n < 2000; ++n) {
    const std::array<double, 4> x = random_point(spec, rng);
    Barycentric a, b;
    const bool inside = tree.interpolate(x, a);
    ASSERT_EQ(again.interpolate(x, b), inside);
    if (inside) ASSERT_TRUE(same_bits(a, b)) << "point " << n;
  }
  // A history that does not fit the spec names the split that fails.
  std::vector<VariableMesh::Split> bad = history;
  bad.push_back({history.front().box, 0});  // no longer a leaf
  EXPECT_NE(invalid_argument_message([&] {
              VariableMesh::from_splits(spec, bad);
            }).find("split " + std::to_string(history.size()) + " of"),
            std::string::npos);
}
