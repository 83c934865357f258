// What a transition row is (transitions.hpp, docs/transitions.md): for node k and action a,
// the step StepSimulator::step takes from the node's post-collision state under a; its reward the
// distance that step walked; its successors and weights the barycentric interpolation of where it
// lands; its outcome the step's failure, kLeftMesh or kInvalidNode. Recomputed here row by row
// from the simulator and the mesh, on a bumpy terrain so that X1m matters.
#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/mdp/transition_builder.hpp"

using namespace cgopt;

TEST(TransitionRows, EachRowIsItsNodesStepUnderItsAction) {
  const ModelParams model;
  const ControlParams control;
  const Terrain terrain = Terrain::from_knots({0.0, 0.5, 1.0, 1.5}, {0.0, 0.03, -0.02, 0.01}, 2.0);
  const MeshSpec spec{{8, 5, 4, 4}, {0.0, -0.85, -3.0, -0.1}, {2.0, -0.15, -0.4, 5.1}};
  const ActionSet actions{{22.0 * kDeg, 30.0 * kDeg, 38.0 * kDeg}, {0.0, 2.0}};
  const Transitions T = build_transitions(model, control, terrain, SimulatorParams{}, spec, actions);
  const Mesh mesh(spec);
  StepSimulator sim(model, control, terrain);
  int walked = 0, left = 0, invalid = 0, failed = 0;
  for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
    WalkerState s;
    try {
      s = WalkerState::from_mesh(model, terrain, mesh.node_coords(k));
    } catch (const std::invalid_argument&) {
      for (int a = 0; a < actions.size(); ++a) EXPECT_EQ(T.outcome[T.row(k, a)], kInvalidNode) << k;
      invalid += actions.size();
      continue;
    }
    for (int a = 0; a < actions.size(); ++a) {
      const std::int64_t r = T.row(k, a);
      const StepOutcome o = sim.step(s, actions.action(a));
      if (!o.ok) {
        EXPECT_EQ(T.outcome[r], static_cast<std::uint8_t>(o.failure)) << k << " " << a;
        EXPECT_EQ(T.reward[r], 0.0);
        ++failed;
        continue;
      }
      Barycentric b;
      if (!mesh.interpolate(o.next.to_mesh(model, terrain), b)) {
        EXPECT_EQ(T.outcome[r], kLeftMesh) << k << " " << a;
        ++left;
        continue;
      }
      ASSERT_EQ(T.outcome[r], 0) << k << " " << a;
      EXPECT_EQ(T.reward[r], o.distance) << k << " " << a;  // the stance toe's advance
      for (int v = 0; v < kSimplexVertices; ++v) {
        EXPECT_EQ(T.successor[kSimplexVertices * r + v], b.node[v]);
        EXPECT_EQ(T.weight[kSimplexVertices * r + v], static_cast<float>(b.weight[v]));
      }
      ++walked;
    }
  }
  // The mesh covers all four kinds of row.
  EXPECT_GT(walked, 20);
  EXPECT_GT(failed, 0);
  EXPECT_GT(left + invalid, 0);
}
