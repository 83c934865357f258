// Mesh indexing and barycentric interpolation on the Kuhn triangulation.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "cgopt/mdp/mesh.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;

namespace {

std::array<double, 4> random_point(const MeshSpec& s, std::mt19937_64& rng) {
  std::array<double, 4> x{};
  for (int d = 0; d < 4; ++d) x[d] = std::uniform_real_distribution<double>(s.min[d], s.max[d])(rng);
  return x;
}

double affine(const std::array<double, 4>& x) {
  return 0.3 + 1.5 * x[0] - 2.0 * x[1] + 0.7 * x[2] + 0.25 * x[3];
}
}  // namespace

TEST(Mesh, PaperTableHas411600Nodes) {
  EXPECT_EQ(MeshSpec::paper().num_nodes(), 411600);
  const Mesh mesh(MeshSpec::paper());
  EXPECT_NEAR(mesh.spacing(0), 0.05, 1e-15);
  EXPECT_NEAR(mesh.spacing(1), 0.05, 1e-15);
  EXPECT_NEAR(mesh.spacing(2), 0.2, 1e-15);
  EXPECT_NEAR(mesh.spacing(3), 0.4, 1e-15);
  const MeshCoords last = mesh.node_coords(mesh.num_nodes() - 1);
  EXPECT_NEAR(last.x1, 6.95, 1e-12);
  EXPECT_NEAR(last.x2, -0.15, 1e-12);
  EXPECT_NEAR(last.dtheta2, 5.1, 1e-12);
}

TEST(Mesh, NodeIndexRoundTrips) {
  const Mesh mesh(test_support::small_4d_mesh_spec());
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) EXPECT_EQ(mesh.node_index(mesh.node_indices(k)), k);
}

TEST(Mesh, WeightsAreAPartitionOfUnityAndReproduceAffineFunctions) {
  const MeshSpec spec = test_support::small_4d_mesh_spec();
  const Mesh mesh(spec);
  std::mt19937_64 rng(5);
  for (int n = 0; n < 2000; ++n) {
    std::array<double, 4> x = random_point(spec, rng);
    x[0] = std::uniform_real_distribution<double>(0.0, 6.0)(rng);  // away from the wrap for affinity
    Barycentric b;
    ASSERT_TRUE(mesh.interpolate(x, b));
    double sum = 0.0, f = 0.0;
    std::array<double, 4> centroid{};
    for (int v = 0; v < kSimplexVertices; ++v) {
      EXPECT_GE(b.weight[v], -1e-15);
      sum += b.weight[v];
      const MeshCoords c = mesh.node_coords(b.node[v]);
      const std::array<double, 4> xv{c.x1, c.x2, c.dtheta1, c.dtheta2};
      f += b.weight[v] * affine(xv);
      for (int d = 0; d < 4; ++d) centroid[d] += b.weight[v] * xv[d];
    }
    EXPECT_NEAR(sum, 1.0, 1e-14);
    EXPECT_NEAR(f, affine(x), 1e-12);
    for (int d = 0; d < 4; ++d) EXPECT_NEAR(centroid[d], x[d], 1e-12);
  }
}

TEST(Mesh, NodesInterpolateToThemselves) {
  const Mesh mesh(test_support::small_4d_mesh_spec());
  for (std::int64_t k = 0; k < mesh.num_nodes(); k += 7) {
    const MeshCoords c = mesh.node_coords(k);
    Barycentric b;
    ASSERT_TRUE(mesh.interpolate(c, b));
    double wk = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v)
      if (b.node[v] == k) wk += b.weight[v];
    EXPECT_NEAR(wk, 1.0, 1e-12);
  }
}

TEST(Mesh, X1WrapsWithThePeriod) {
  const MeshSpec spec = test_support::small_4d_mesh_spec();
  const Mesh mesh(spec);
  // The same point three periods ahead and one period behind: the same simplex and weights (to
  // the rounding of x1 + 21 and x1 - 7).
  Barycentric a;
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.3, -0.5, -1.0, 2.0}, a));
  for (double shift : {3 * 7.0, -7.0}) {
    Barycentric b;
    ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.3 + shift, -0.5, -1.0, 2.0}, b)) << shift;
    for (int v = 0; v < kSimplexVertices; ++v) {
      EXPECT_EQ(a.node[v], b.node[v]) << shift;
      EXPECT_NEAR(a.weight[v], b.weight[v], 1e-12) << shift;
    }
  }
  // Between the last node (x1 = 6) and the first (x1 = 0 = 7): weights on both ends.
  Barycentric c;
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{6.75, -0.5, -1.0, 2.0}, c));
  double w_last = 0.0, w_first = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v) {
    const int i0 = mesh.node_indices(c.node[v])[0];
    if (i0 == 6) w_last += c.weight[v];
    if (i0 == 0) w_first += c.weight[v];
  }
  EXPECT_NEAR(w_last, 0.25, 1e-12);
  EXPECT_NEAR(w_first, 0.75, 1e-12);
}

TEST(Mesh, OutsideTheRangeIsTheFallStateNotClamped) {
  const Mesh mesh(test_support::small_4d_mesh_spec());
  Barycentric b;
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.9, -1.0, 2.0}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.5, -0.3, 2.0}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.5, -1.0, 5.2}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{NAN, -0.5, -1.0, 2.0}, b));
  EXPECT_TRUE(mesh.interpolate(std::array<double, 4>{1.0, -0.15, -0.4, 5.1}, b));  // the upper corner
  EXPECT_EQ(mesh.nearest_node({1.0, -0.9, -1.0, 2.0}), -1);
}

TEST(Mesh, InterpolationIsContinuousAcrossCells) {
  const Mesh mesh(test_support::small_4d_mesh_spec());
  std::mt19937_64 rng(11);
  std::vector<double> f(mesh.num_nodes());
  for (double& v : f) v = std::uniform_real_distribution<double>(-1, 1)(rng);
  auto interp = [&](std::array<double, 4> x) {
    Barycentric b;
    EXPECT_TRUE(mesh.interpolate(x, b));
    double s = 0.0;
    for (int v = 0; v < kSimplexVertices; ++v) s += b.weight[v] * f[b.node[v]];
    return s;
  };
  // Across a cell face in X2m (node at -0.675) and across the X1m wrap.
  const double face = -0.85 + 0.175;
  EXPECT_NEAR(interp({1.3, face - 1e-10, -1.7, 2.2}), interp({1.3, face + 1e-10, -1.7, 2.2}), 1e-8);
  EXPECT_NEAR(interp({7.0 - 1e-10, -0.5, -1.7, 2.2}), interp({1e-10, -0.5, -1.7, 2.2}), 1e-8);
}

TEST(Mesh, BadSpecsAreRefused) {
  MeshSpec s = test_support::small_4d_mesh_spec();
  s.count[2] = 1;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
  s = test_support::small_4d_mesh_spec();
  s.min[1] = 0.0;
  s.max[1] = -1.0;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
  s = test_support::small_4d_mesh_spec();
  s.min[0] = 1.0;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Policy execution looks nodes up with these two functions (controllers.cpp: the "nearest" and
// "barycentric" columns of every results table), so their answers are checked against numbers
// worked out by hand on a mesh whose spacings are powers of two (every coordinate below is exact
// in binary, so "exactly half-way" is exactly half-way).

namespace {
/// 4 x 3 x 3 x 3 nodes: X1m periodic over [0, 2) (nodes 0, 0.5, 1, 1.5; spacing 0.5), X2m over
/// [-1, 0] (-1, -0.5, 0), X3m over [-3, -1] (-3, -2, -1), X4m over [0, 4] (0, 2, 4).
/// Node index i0 + 4 (i1 + 3 (i2 + 3 i3)).
MeshSpec binary_spec() { return MeshSpec{{4, 3, 3, 3}, {0.0, -1.0, -3.0, 0.0}, {2.0, 0.0, -1.0, 4.0}}; }
std::int64_t binary_node(int i0, int i1, int i2, int i3) { return i0 + 4 * (i1 + 3 * (i2 + 3 * i3)); }
}  // namespace

TEST(MeshNearestNode, IsEveryNodeItselfIncludingTheUpperEnds) {
  // At a node the fraction is 0 (lower end of its cell) or, at a non-periodic upper end, 1 (the
  // last cell's upper corner): both must give the node itself.
  const Mesh mesh(binary_spec());
  ASSERT_EQ(mesh.spacing(0), 0.5);
  ASSERT_EQ(mesh.spacing(3), 2.0);
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
    const MeshCoords c = mesh.node_coords(k);
    EXPECT_EQ(mesh.nearest_node({c.x1, c.x2, c.dtheta1, c.dtheta2}), k) << k;
  }
  EXPECT_EQ(mesh.nearest_node({1.5, 0.0, -1.0, 4.0}), binary_node(3, 2, 2, 2));  // the last node
}

TEST(MeshNearestNode, RoundsEachCoordinateToTheCloserNode) {
  const Mesh mesh(binary_spec());
  // In spacings from the first node: 0.7, 0.3, 1.4, 1.7: up, down, down, up.
  EXPECT_EQ(mesh.nearest_node({0.35, -0.85, -1.6, 3.4}), binary_node(1, 0, 1, 2));
  // 2.3, 0.7, 0.6, 0.2: down, up, up, down.
  EXPECT_EQ(mesh.nearest_node({1.15, -0.65, -2.4, 0.4}), binary_node(2, 1, 1, 0));
}

TEST(MeshNearestNode, ExactlyHalfWayGoesToTheUpperNode) {
  // mesh.hpp: a coordinate exactly half-way between two nodes goes to the upper one.
  const Mesh mesh(binary_spec());
  EXPECT_EQ(mesh.nearest_node({0.25, -0.75, -2.5, 1.0}), binary_node(1, 1, 1, 1));
  EXPECT_EQ(mesh.nearest_node({0.75, -0.25, -1.5, 3.0}), binary_node(2, 2, 2, 2));
  // Just below half-way: the lower one.
  EXPECT_EQ(mesh.nearest_node({0.2499, -0.7501, -2.5001, 0.9999}), binary_node(0, 0, 0, 0));
}

TEST(MeshNearestNode, X1WrapsAcrossThePeriod) {
  const Mesh mesh(binary_spec());
  const auto at = [&](double x1) { return mesh.nearest_node({x1, -1.0, -3.0, 0.0}); };
  EXPECT_EQ(at(1.6), binary_node(3, 0, 0, 0));   // 0.2 spacings above the last node (1.5)
  EXPECT_EQ(at(1.75), binary_node(0, 0, 0, 0));  // half-way from the last node to 2 = 0: upper, node 0
  EXPECT_EQ(at(1.9), binary_node(0, 0, 0, 0));
  EXPECT_EQ(at(2.0), binary_node(0, 0, 0, 0));    // one period
  EXPECT_EQ(at(-0.1), binary_node(0, 0, 0, 0));   // = 1.9
  EXPECT_EQ(at(-0.4), binary_node(3, 0, 0, 0));   // = 1.6
  EXPECT_EQ(at(2.35), binary_node(1, 0, 0, 0));   // = 0.35: 0.7 of a spacing
  EXPECT_EQ(at(-1.65), binary_node(1, 0, 0, 0));  // = 0.35
  EXPECT_EQ(at(6.6), binary_node(1, 0, 0, 0));    // = 0.6 (three periods on): 1.2 spacings
}

TEST(MeshBarycentric, WeightsOfAPointAreTheKuhnSimplexWorkedOutByHand) {
  const Mesh mesh(binary_spec());
  // Fractions in cell (0, 0, 0, 0): f = (0.5, 0.25, 0.75, 0.125), i.e. x = (0.25, -0.875, -2.25, 0.25).
  // Sorted: f2 > f0 > f1 > f3, so the simplex walks +e2, +e0, +e1, +e3 from the cell's corner:
  //   v0 = (0,0,0,0)  weight 1 - f2     = 0.25   node 0
  //   v1 = (0,0,1,0)  weight f2 - f0    = 0.25   node 12
  //   v2 = (1,0,1,0)  weight f0 - f1    = 0.25   node 13
  //   v3 = (1,1,1,0)  weight f1 - f3    = 0.125  node 17
  //   v4 = (1,1,1,1)  weight f3         = 0.125  node 53
  Barycentric b;
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.25, -0.875, -2.25, 0.25}, b));
  const std::array<std::int32_t, 5> nodes{0, 12, 13, 17, 53};
  const std::array<double, 5> weights{0.25, 0.25, 0.25, 0.125, 0.125};
  for (int v = 0; v < kSimplexVertices; ++v) {
    EXPECT_EQ(b.node[v], nodes[v]) << v;
    EXPECT_EQ(b.weight[v], weights[v]) << v;  // exact: every fraction is a power of two
  }
  // Across the X1m wrap: x1 = 1.75 is half-way from the last node (1.5, i0 = 3) to node 0 (at 2).
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{1.75, -1.0, -3.0, 0.0}, b));
  EXPECT_EQ(b.node[0], binary_node(3, 0, 0, 0));
  EXPECT_EQ(b.weight[0], 0.5);
  EXPECT_EQ(b.node[1], binary_node(0, 0, 0, 0));
  EXPECT_EQ(b.weight[1], 0.5);
  for (int v = 2; v < kSimplexVertices; ++v) EXPECT_EQ(b.weight[v], 0.0) << v;
}

TEST(MeshBarycentric, APointOnAnUpperEndHasEveryVertexInsideTheMesh) {
  // x = (0.25, 0, -1, 4): X2m, X3m and X4m at their upper ends, X1m half-way between nodes 0 and 1.
  // Its cell is the last one in those dimensions, (0, 1, 1, 1), with fractions (0.5, 1, 1, 1); the
  // simplex walks +e1, +e2, +e3 (weights 1 - 1 = 0, 0, 0) to (0, 2, 2, 2) (weight 1 - 0.5) and +e0
  // to (1, 2, 2, 2) (weight 0.5). Every vertex, weighted or not, must be a node of the mesh:
  // transition rows store all five, and value iteration reads J at each.
  const Mesh mesh(binary_spec());
  Barycentric b;
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.25, 0.0, -1.0, 4.0}, b));
  const std::array<std::int64_t, 5> nodes{binary_node(0, 1, 1, 1), binary_node(0, 2, 1, 1),
                                          binary_node(0, 2, 2, 1), binary_node(0, 2, 2, 2),
                                          binary_node(1, 2, 2, 2)};
  const std::array<double, 5> weights{0.0, 0.0, 0.0, 0.5, 0.5};
  for (int v = 0; v < kSimplexVertices; ++v) {
    EXPECT_EQ(b.node[v], nodes[v]) << v;
    EXPECT_EQ(b.weight[v], weights[v]) << v;
  }
  // The same for points on other upper ends and corners: every vertex a node within one spacing.
  for (const std::array<double, 4>& x :
       {std::array<double, 4>{1.3, 0.0, -2.2, 0.7}, std::array<double, 4>{0.6, -0.3, -1.0, 2.9},
        std::array<double, 4>{1.9, -0.8, -2.6, 4.0}, std::array<double, 4>{1.5, 0.0, -1.0, 4.0}}) {
    ASSERT_TRUE(mesh.interpolate(x, b));
    for (int v = 0; v < kSimplexVertices; ++v) {
      ASSERT_GE(b.node[v], 0);
      ASSERT_LT(b.node[v], mesh.num_nodes());
      const MeshCoords c = mesh.node_coords(b.node[v]);
      EXPECT_LE(std::abs(c.x2 - x[1]), mesh.spacing(1)) << v;
      EXPECT_LE(std::abs(c.dtheta1 - x[2]), mesh.spacing(2)) << v;
      EXPECT_LE(std::abs(c.dtheta2 - x[3]), mesh.spacing(3)) << v;
    }
  }
}
