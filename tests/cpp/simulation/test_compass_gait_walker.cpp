// The compass gait behind the walker interface (compass_gait_walker.hpp): a node's actions stepped
// together (step_all, the swing before the gate shared, with or without the thread's workspace) are
// its actions stepped one by one, each StepSimulator's step; integrator failures are noted with the
// lowest action; a state no step starts from fails every action as kInvalidState.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"
#include "cgopt/simulation/energy_ledger.hpp"

using namespace cgopt;

namespace {
const Terrain kBumpy = Terrain::from_knots({0.0, 0.5, 1.0, 1.5}, {0.0, 0.03, -0.02, 0.01}, 2.0);
const ActionSet kActions{{22.0 * kDeg, 30.0 * kDeg, 38.0 * kDeg}, {0.0, 2.0}};

void expect_same(const WalkerStep& a, const WalkerStep& b) {
  EXPECT_EQ(a.ok, b.ok);
  EXPECT_EQ(a.failure, b.failure);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.duration, b.duration);
  for (int d = 0; d < 4; ++d) EXPECT_EQ(a.next[d], b.next[d]);
}
}  // namespace

TEST(CompassGaitWalker, StepAllIsEachActionsStepBitForBit) {
  const ModelParams model;
  const ControlParams control;
  const CompassGaitOnTerrain walker(model, control, kBumpy, SimulatorParams{}, kActions);
  const auto workspace = walker.make_workspace();
  ASSERT_NE(workspace, nullptr);
  StepSimulator sim(model, control, kBumpy);
  int walked = 0, failed = 0;
  for (const WalkerPoint& x : {WalkerPoint{0.25, -0.5, -1.5, 1.0}, WalkerPoint{1.1, -0.3, -1.0, 0.5},
                               WalkerPoint{0.6, -0.7, -2.5, 3.0}, WalkerPoint{1.9, -0.45, -0.6, 0.2}}) {
    std::vector<WalkerStep> shared(kActions.size()), own(kActions.size());
    NodeStepFaults faults;
    walker.step_all(x, 0.0, workspace.get(), shared.data(), faults);
    walker.step_all(x, 0.0, nullptr, own.data(), faults);  // a simulator of its own: the same steps
    EXPECT_EQ(faults.first_action, -1);
    const WalkerState s = WalkerState::from_mesh(model, kBumpy, {x[0], x[1], x[2], x[3]});
    for (int a = 0; a < kActions.size(); ++a) {
      expect_same(shared[a], own[a]);
      expect_same(shared[a], walker.step(x, a, 0.0));
      const StepOutcome o = sim.step(s, kActions.action(a));
      ASSERT_EQ(shared[a].ok, o.ok);
      if (!o.ok) {
        EXPECT_EQ(walker.failure_name(shared[a].failure), to_string(o.failure));
        ++failed;
        continue;
      }
      const MeshCoords m = o.next.to_mesh(model, kBumpy);
      EXPECT_EQ(shared[a].next[0], m.x1);
      EXPECT_EQ(shared[a].next[1], m.x2);
      EXPECT_EQ(shared[a].distance, o.distance);
      ++walked;
    }
  }
  EXPECT_GT(walked, 5);
  EXPECT_GT(failed, 0);
}

TEST(CompassGaitWalker, IntegratorFailuresAreNotedAtTheLowestAction) {
  SimulatorParams cvode;
  cvode.integrator.kind = IntegratorKind::kCvode;
  const ControlParams stiff{0.0, 1e100};  // a derivative gain no integrator can follow
  const CompassGaitOnTerrain walker(ModelParams{}, stiff, Terrain::flat(), cvode, kActions);
  std::vector<WalkerStep> out(kActions.size());
  NodeStepFaults faults;
  walker.step_all({0.0, -0.49, -1.03, 0.65}, 0.0, walker.make_workspace().get(), out.data(), faults);
  int first = -1;
  for (int a = 0; a < kActions.size() && first < 0; ++a)
    if (out[a].failure == static_cast<std::uint8_t>(StepFailure::kIntegratorFailure)) first = a;
  ASSERT_GE(first, 0);
  EXPECT_EQ(faults.first_action, first);
  EXPECT_NE(faults.first_message.find("CV_"), std::string::npos) << faults.first_message;
  EXPECT_EQ(faults.exceptions, 0);
}

TEST(CompassGaitWalker, AStateNoStepStartsFromFailsEveryAction) {
  const CompassGaitOnTerrain walker(ModelParams{}, ControlParams{}, kBumpy, SimulatorParams{}, kActions);
  StochasticTerrainParams slopes;
  slopes.slope_sd = 2.0 * kDeg;
  slopes.samples = 3;
  const CompassGaitOnStochasticTerrain stochastic(ModelParams{}, ControlParams{}, slopes, SimulatorParams{},
                                                  kActions);
  for (const CompassGaitWalker* w :
       {static_cast<const CompassGaitWalker*>(&walker), static_cast<const CompassGaitWalker*>(&stochastic)}) {
    // Toes farther apart than two legs; a coordinate that is not a number.
    for (const WalkerPoint& x :
         {WalkerPoint{0.0, -2.5, -1.0, 1.0}, WalkerPoint{0.0, std::nan(""), -1.0, 1.0}}) {
      std::vector<WalkerStep> out(kActions.size());
      NodeStepFaults faults;
      const auto workspace = w->make_workspace();
      w->step_all(x, 0.0, workspace.get(), out.data(), faults);
      for (const WalkerStep& s : out) EXPECT_EQ(s.failure, kInvalidState);
      EXPECT_EQ(w->step(x, 0, 0.0).failure, kInvalidState);
      EXPECT_EQ(faults.first_action, -1);
    }
    EXPECT_EQ(w->failure_name(kInvalidState), "invalid_node");
  }
}

TEST(CompassGaitWalker, AnActionOutOfRangeIsRefusedByName) {
  const CompassGaitOnTerrain walker(ModelParams{}, ControlParams{}, kBumpy, SimulatorParams{}, kActions);
  EXPECT_THROW(
      {
        try {
          walker.step({0.25, -0.5, -1.5, 1.0}, kActions.size(), 0.0);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("action 6 is not in [0, 6)"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
}

// Under objective = cost_of_transport a step is the same step (measuring the hip work reads the
// integrator's dense output only), and its reward is its distance less work_weight x its positive
// work per weight, the work being the energy ledger's toe-off work plus the hip's positive work.
TEST(CompassGaitWalker, TheCostOfTransportObjectiveChargesTheLedgersPositiveWork) {
  const ModelParams model;
  ControlParams charged;
  charged.objective = Objective::kCostOfTransport;
  charged.work_weight = 2.5;
  const CompassGaitOnTerrain plain(model, ControlParams{}, kBumpy, SimulatorParams{}, kActions);
  const CompassGaitOnTerrain walker(model, charged, kBumpy, SimulatorParams{}, kActions);
  EXPECT_NE(plain.identity(), walker.identity());
  EXPECT_NE(walker.identity().find("objective=cost_of_transport work_weight=2.5"), std::string::npos);
  StepSimulator sim(model, ControlParams{}, kBumpy);
  sim.set_measure_hip_work(true);
  const double weight = model.total_mass() * model.g;
  int charged_steps = 0;
  for (const WalkerPoint& x : {WalkerPoint{0.25, -0.5, -1.5, 1.0}, WalkerPoint{1.1, -0.3, -1.0, 0.5}}) {
    std::vector<WalkerStep> mine(kActions.size()), theirs(kActions.size());
    NodeStepFaults faults;
    walker.step_all(x, 0.0, walker.make_workspace().get(), mine.data(), faults);
    plain.step_all(x, 0.0, plain.make_workspace().get(), theirs.data(), faults);
    const WalkerState s = WalkerState::from_mesh(model, kBumpy, {x[0], x[1], x[2], x[3]});
    for (int a = 0; a < kActions.size(); ++a) {
      expect_same(mine[a], theirs[a]);
      EXPECT_EQ(theirs[a].work, 0.0);  // distance: no work measured, reward = distance
      EXPECT_EQ(theirs[a].reward(), theirs[a].distance);
      if (!mine[a].ok) continue;
      const Action act = kActions.action(a);
      const StepEnergy e = step_energy(model, kBumpy, sim.step(s, act), act.impulse);
      EXPECT_DOUBLE_EQ(mine[a].work, e.toe_off_work + e.hip_positive_work);
      EXPECT_DOUBLE_EQ(mine[a].reward(), mine[a].distance - 2.5 * mine[a].work / weight);
      EXPECT_EQ(mine[a].reward(), walker.step(x, a, 0.0).reward());
      if (act.impulse > 0.0) EXPECT_GT(e.toe_off_work, 0.0);
      charged_steps += mine[a].work > 0.0;
    }
  }
  EXPECT_GT(charged_steps, 4);
}
