// Interpolation that takes unreachable nodes as no information (unreachable_nodes.hpp): a landed
// row leaning on them is renormalised over its other corners; falls, rows without such corners and
// rows with nothing else are left alone; the walker's own test marks the nodes.
#include <gtest/gtest.h>

#include "cgopt/mdp/unreachable_nodes.hpp"
#include "cgopt/model/rimless_wheel.hpp"

using namespace cgopt;

TEST(UnreachableNodes, RowsLeaningOnThemAreRenormalisedOverTheRest) {
  Transitions T;
  T.resize(4, 1);  // every row a fall
  const auto set = [&](int r, std::array<std::int32_t, 5> s, std::array<float, 5> w) {
    for (int v = 0; v < kSimplexVertices; ++v) {
      T.successor[kSimplexVertices * r + v] = s[v];
      T.weight[kSimplexVertices * r + v] = w[v];
    }
    T.reward[r] = 1.0;
  };
  set(0, {1, 2, 3, 0, 0}, {0.5f, 0.3f, 0.2f, 0.0f, 0.0f});  // leans on node 1
  set(1, {2, 3, 0, 0, 0}, {0.6f, 0.4f, 0.0f, 0.0f, 0.0f});  // does not
  set(2, {1, 1, 1, 1, 1}, {0.2f, 0.2f, 0.2f, 0.2f, 0.2f});  // on node 1 only: left as it is
  const std::vector<char> unreachable{0, 1, 0, 0};
  Transitions before = T;
  EXPECT_EQ(drop_unreachable_successors(T, unreachable), 1);
  EXPECT_EQ(T.weight[0], 0.0f);
  EXPECT_FLOAT_EQ(T.weight[1], 0.6f);
  EXPECT_FLOAT_EQ(T.weight[2], 0.4f);
  for (int i = 5; i < 20; ++i) EXPECT_EQ(T.weight[i], before.weight[i]) << i;
  EXPECT_EQ(T.successor, before.successor);
  EXPECT_EQ(T.reward, before.reward);
  EXPECT_TRUE(T.falls(3));
  EXPECT_THROW(drop_unreachable_successors(T, {0, 1, 0}), std::invalid_argument);
}

TEST(UnreachableNodes, AWalkerWithoutSuchStatesMarksOnlyTheNonFinite) {
  const RimlessWheel wheel{RimlessWheelParams{}};
  const std::vector<WalkerPoint> points{{0.5, 0, 0, 0}, {2.0, 0, 0, 0}, {NAN, 0, 0, 0}};
  EXPECT_EQ(unreachable_nodes(wheel, points), (std::vector<char>{0, 0, 1}));
}
