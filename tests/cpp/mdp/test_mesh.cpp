// Mesh indexing and barycentric interpolation on the Kuhn triangulation.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "cgopt/mdp/mesh.hpp"

using namespace cgopt;

namespace {
MeshSpec small_spec() {
  MeshSpec s;
  s.count = {7, 5, 4, 6};
  s.min = {0.0, -0.85, -3.0, -0.1};
  s.max = {7.0, -0.15, -0.4, 5.1};
  return s;
}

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
  const Mesh mesh(small_spec());
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) EXPECT_EQ(mesh.node_index(mesh.node_indices(k)), k);
}

TEST(Mesh, WeightsAreAPartitionOfUnityAndReproduceAffineFunctions) {
  const MeshSpec spec = small_spec();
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
  const Mesh mesh(small_spec());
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
  const MeshSpec spec = small_spec();
  const Mesh mesh(spec);
  Barycentric a, b;
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.3, -0.5, -1.0, 2.0}, a));
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.3 + 3 * 7.0, -0.5, -1.0, 2.0}, b));
  ASSERT_TRUE(mesh.interpolate(std::array<double, 4>{0.3 - 7.0, -0.5, -1.0, 2.0}, b));
  for (int v = 0; v < kSimplexVertices; ++v) {
    EXPECT_EQ(a.node[v], b.node[v]);
    EXPECT_NEAR(a.weight[v], b.weight[v], 1e-12);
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
  const Mesh mesh(small_spec());
  Barycentric b;
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.9, -1.0, 2.0}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.5, -0.3, 2.0}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{1.0, -0.5, -1.0, 5.2}, b));
  EXPECT_FALSE(mesh.interpolate(std::array<double, 4>{NAN, -0.5, -1.0, 2.0}, b));
  EXPECT_TRUE(mesh.interpolate(std::array<double, 4>{1.0, -0.15, -0.4, 5.1}, b));  // the upper corner
  EXPECT_EQ(mesh.nearest_node({1.0, -0.9, -1.0, 2.0}), -1);
}

TEST(Mesh, InterpolationIsContinuousAcrossCells) {
  const Mesh mesh(small_spec());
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
  MeshSpec s = small_spec();
  s.count[2] = 1;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
  s = small_spec();
  s.min[1] = 0.0;
  s.max[1] = -1.0;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
  s = small_spec();
  s.min[0] = 1.0;
  EXPECT_THROW(Mesh{s}, std::invalid_argument);
}
