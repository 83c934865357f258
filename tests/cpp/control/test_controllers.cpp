// The policy at mesh coordinates (policy_action) is the policy controller's action at any state with
// those coordinates, to the bit, in every interpolation mode; outside the mesh it is the fallback.
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "cgopt/control/controllers.hpp"
#include "cgopt/core/units.hpp"

using namespace cgopt;

namespace {

/// A small mesh with a random policy, and a value that is 0 at about a third of the nodes (the
/// barycentric mode leaves those out).
std::shared_ptr<PolicyTable> random_table() {
  auto table = std::make_shared<PolicyTable>();
  table->mesh = MeshSpec{{7, 4, 4, 4}, {0.0, -0.85, -3.0, -0.1}, {2.0, -0.15, -0.4, 5.1}};
  table->actions = ActionSet{{20.0 * kDeg, 28.0 * kDeg, 36.0 * kDeg}, {1.0, 2.0}};
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> action(0, table->actions.size() - 1);
  std::uniform_real_distribution<double> value(-0.5, 1.0);
  for (std::int64_t k = 0; k < table->mesh.num_nodes(); ++k) {
    table->policy.push_back(action(rng));
    table->value.push_back(std::max(0.0, value(rng)));
  }
  return table;
}

}  // namespace

TEST(PolicyAction, IsThePolicyControllersActionAtTheStatesMeshCoordinates) {
  const ModelParams model;
  const Terrain terrain = Terrain::from_knots({0.0, 0.5, 1.0, 1.5}, {0.0, 0.04, -0.03, 0.02}, 2.0, -0.02);
  const auto table = random_table();
  const Mesh mesh(table->mesh);
  const Action fallback{30.0 * kDeg, 0.5};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x1(-5.0, 9.0), x2(-0.8, -0.2), d1(-2.9, -0.5), d2(0.0, 5.0);
  for (ControllerKind mode : {ControllerKind::kPolicyBarycentric, ControllerKind::kPolicyBarycentricRaw,
                              ControllerKind::kPolicyNearest}) {
    const Controller controller = policy_controller(model, terrain, table, mode, fallback);
    for (int i = 0; i < 200; ++i) {
      const WalkerState s = WalkerState::from_mesh(model, terrain, {x1(rng), x2(rng), d1(rng), d2(rng)});
      const MeshCoords m = s.to_mesh(model, terrain);
      const Action expected = controller(s);
      const Action a = policy_action(mesh, *table, mode, fallback, {m.x1, m.x2, m.dtheta1, m.dtheta2});
      EXPECT_EQ(a.alpha_des, expected.alpha_des);
      EXPECT_EQ(a.impulse, expected.impulse);
      EXPECT_GE(a.alpha_des, 20.0 * kDeg - 1e-12);
      EXPECT_LE(a.alpha_des, 36.0 * kDeg + 1e-12);
    }
  }
}

TEST(PolicyAction, OutsideTheMeshIsTheFallback) {
  const auto table = random_table();
  const Mesh mesh(table->mesh);
  const Action fallback{30.0 * kDeg, 0.5};
  for (ControllerKind mode : {ControllerKind::kPolicyBarycentric, ControllerKind::kPolicyNearest}) {
    const Action a = policy_action(mesh, *table, mode, fallback, {0.3, -0.5, -3.5, 1.0});  // X3m < min
    EXPECT_EQ(a.alpha_des, fallback.alpha_des);
    EXPECT_EQ(a.impulse, fallback.impulse);
  }
}
