// The compass gait's deterministic MDP on a variable-resolution mesh (transition_builder.hpp's
// build_landings and landing_transitions, mdp_refinement.hpp): at depth 0 the uniform build's rows
// and solution bit for bit; after splits only the new nodes are stepped and the re-weighted rows
// equal a full rebuild; the refinement keeps its budget and marks exactly the boxes whose corners
// disagree; a checkpoint saved in a round resumes to the same refinement; the ledger on the tree.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/policy_ledger.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::expect_identical_transitions;
using cgopt::test_support::invalid_argument_message;

namespace {
struct Problem {
  ModelParams model;
  ControlParams control;
  Terrain terrain = Terrain::from_knots({0.0, 0.5, 1.0, 1.5}, {0.0, 0.03, -0.02, 0.01}, 2.0);
  MeshSpec spec{{8, 5, 4, 4}, {0.0, -0.85, -3.0, -0.1}, {2.0, -0.15, -0.4, 5.1}};
  ActionSet actions{{22.0 * kDeg, 30.0 * kDeg, 38.0 * kDeg}, {0.0, 2.0}};
  SimulatorParams sim;
};

}  // namespace

TEST(MdpRefinement, DepthZeroLandingsGiveTheUniformBuildsRowsAndSolutionBitForBit) {
  const Problem p;
  const Transitions uniform = build_transitions(p.model, p.control, p.terrain, p.sim, p.spec, p.actions);
  const VariableMesh mesh(p.spec);
  Landings landings;
  EXPECT_EQ(build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, landings),
            p.spec.num_nodes() * p.actions.size());
  const Transitions tree =
      landing_transitions(p.model, p.control, p.terrain, p.sim, mesh, p.actions, landings);
  expect_identical_transitions(tree, uniform);
  MdpRefineParams none;
  none.rounds = 0;
  const RefinedMdp r =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, none);
  const Solution s = value_iteration(uniform);
  EXPECT_EQ(r.solution.value, s.value);
  EXPECT_EQ(r.solution.policy, s.policy);
  EXPECT_EQ(r.stopped, "rounds");
}

namespace {
/// A process of a run over two whose partner never answers: it steps the first half of the nodes
/// it is given, and its exchanges and agreements are no-ops.
class FirstOfTwo final : public RowSharing {
 public:
  std::pair<std::int64_t, std::int64_t> part(std::int64_t count) const override { return {0, count / 2}; }
  void share(Landings&, std::int64_t first, std::int64_t count) const override {
    shared.emplace_back(first, count);
  }
  bool solves() const override { return true; }
  void share(Solution&) const override {}
  void agree(std::uint64_t, const std::string&) const override {}
  mutable std::vector<std::pair<std::int64_t, std::int64_t>> shared;
};

/// A sharing whose one process steps every row and counts the solutions shared and the agreements.
class Counting final : public RowSharing {
 public:
  std::pair<std::int64_t, std::int64_t> part(std::int64_t count) const override { return {0, count}; }
  void share(Landings&, std::int64_t, std::int64_t) const override {}
  bool solves() const override { return true; }
  void share(Solution&) const override { ++solutions; }
  void agree(std::uint64_t, const std::string&) const override { ++agreements; }
  mutable int solutions = 0, agreements = 0;
};
}  // namespace

TEST(MdpRefinement, WithSharingAProcessStepsOnlyItsSliceOfTheNewNodesThenExchangesThem) {
  const Problem p;
  const VariableMesh mesh(p.spec);
  Landings whole, half;
  build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, whole);
  const FirstOfTwo sharing;
  BuildReport report;
  const std::int64_t N = mesh.num_nodes(), A = p.actions.size();
  // Every new row counts (some process steps it); this process stepped the first half.
  EXPECT_EQ(build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, half, 0, &report, &sharing),
            N * A);
  EXPECT_EQ(report.built_nodes, N / 2);
  ASSERT_EQ(sharing.shared.size(), 1u);
  EXPECT_EQ(sharing.shared[0], std::make_pair(std::int64_t{0}, N));
  for (std::int64_t r = 0; r < N * A; ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (r < N / 2 * A) {
      EXPECT_EQ(half.outcome[i], whole.outcome[i]) << "row " << r;
      EXPECT_EQ(half.point[i], whole.point[i]) << "row " << r;
      EXPECT_EQ(half.reward[i], whole.reward[i]) << "row " << r;
    } else {
      EXPECT_EQ(half.outcome[i], kInvalidNode) << "row " << r << ": another process's";
    }
  }
}

TEST(MdpRefinement, SplitsStepOnlyTheNewNodesAndReweightedRowsEqualAFullRebuild) {
  const Problem p;
  VariableMesh mesh(p.spec);
  Landings landings;
  build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, landings);
  const std::int64_t before = mesh.num_nodes();
  for (std::int32_t b : {5, 17, 40, 41, 70}) mesh.split(b, mesh.coarsest_dim(b));
  mesh.split(mesh.box(17).child, 1);
  const std::int64_t added = mesh.num_nodes() - before;
  ASSERT_GT(added, 0);
  BuildReport report;
  EXPECT_EQ(build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, landings, 0, &report),
            added * p.actions.size());
  EXPECT_EQ(report.built_nodes, added);
  const Transitions after =
      landing_transitions(p.model, p.control, p.terrain, p.sim, mesh, p.actions, landings);
  Landings fresh;
  build_landings(p.model, p.control, p.terrain, p.sim, mesh, p.actions, fresh, 1);
  expect_identical_transitions(
      after, landing_transitions(p.model, p.control, p.terrain, p.sim, mesh, p.actions, fresh));
  after.validate();
  EXPECT_NE(after.identity, transitions_identity(p.model, p.control, p.terrain, p.sim, p.spec, p.actions));
}

TEST(MdpRefinement, MarksExactlyTheBoxesWhoseCornersDisagreeAndKeepsItsBudget) {
  const Problem p;
  MdpRefineParams params;
  params.rounds = 0;
  const RefinedMdp u =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  const MarkedLeaves policy = mark_leaves(u.mesh, u.transitions, u.solution, MdpRefineCriterion::kPolicy);
  const MarkedLeaves fall = mark_leaves(u.mesh, u.transitions, u.solution, MdpRefineCriterion::kFall);
  const MarkedLeaves both =
      mark_leaves(u.mesh, u.transitions, u.solution, MdpRefineCriterion::kPolicyAndFall);
  EXPECT_GT(policy.leaf.size(), 0u);
  EXPECT_GT(fall.leaf.size(), 0u);
  EXPECT_GE(both.leaf.size(), std::max(policy.leaf.size(), fall.leaf.size()));
  EXPECT_LE(both.leaf.size(), policy.leaf.size() + fall.leaf.size());
  // Recount the fall boundary by hand.
  std::size_t edges = 0;
  std::array<std::int32_t, kMaxBoxCorners> c{};
  for (std::int32_t b : u.mesh.leaves()) {
    const int n = u.mesh.box_corners(b, c);
    int falls = 0;
    for (int j = 0; j < n; ++j)
      falls += u.transitions.falls(u.transitions.row(c[j], u.solution.policy[c[j]]));
    edges += falls > 0 && falls < n;
  }
  EXPECT_EQ(fall.leaf.size(), edges);
  for (double s : both.score) EXPECT_GE(s, 0.0);

  params.rounds = 10;
  params.budget_nodes = 700;
  const RefinedMdp r =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  EXPECT_LE(r.mesh.num_nodes(), 700);
  EXPECT_GT(r.mesh.num_nodes(), p.spec.num_nodes());
  ASSERT_GE(r.rounds.size(), 2u);
  EXPECT_EQ(r.rounds[0].rows_simulated, p.spec.num_nodes() * p.actions.size());
  for (std::size_t i = 1; i < r.rounds.size(); ++i) {
    EXPECT_EQ(r.rounds[i].rows_simulated, (r.rounds[i].nodes - r.rounds[i - 1].nodes) * p.actions.size());
    EXPECT_EQ(r.rounds[i].rows_reweighted, r.rounds[i - 1].nodes * p.actions.size());
  }
  EXPECT_EQ(r.solution.value.size(), static_cast<std::size_t>(r.mesh.num_nodes()));
  params.budget_nodes = 10;
  EXPECT_NE(invalid_argument_message([&] {
              refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
            }).find("below"),
            std::string::npos);
}

TEST(MdpRefinement, TheRoundHooksReportEachRoundAndAnInterruptionStopsAfterASolve) {
  const Problem p;
  MdpRefineParams params;
  params.rounds = 3;
  std::vector<std::int64_t> reported;
  params.after_round = [&](const MdpRefineRound& r) { reported.push_back(r.nodes); };
  const RefinedMdp all =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  ASSERT_EQ(reported.size(), all.rounds.size());
  for (std::size_t i = 0; i < reported.size(); ++i) EXPECT_EQ(reported[i], all.rounds[i].nodes);
  int polls = 0;
  params.after_round = nullptr;
  params.interrupted = [&] { return ++polls == 2; };  // the second round's solve is the last
  const RefinedMdp stopped =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  EXPECT_EQ(stopped.stopped, "interrupted");
  ASSERT_EQ(stopped.rounds.size(), 2u);
  EXPECT_EQ(stopped.rounds[1].splits, 0);
  EXPECT_EQ(stopped.mesh.num_nodes(), all.rounds[1].nodes);  // the first round's splits, no more
}

TEST(MdpRefinement, ASolveHookSolvesEachRoundsMdpInPlaceOfTheInProcessSolve) {
  // cg_solve's PETSc solve is such a hook; here it is value_iteration itself, so the refinement
  // must be the one without it, bit for bit, having called it once a round on that round's MDP.
  const Problem p;
  MdpRefineParams params;
  params.rounds = 3;
  const RefinedMdp plain =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  std::vector<std::int64_t> solved;
  params.solve = [&](const Transitions& T, const SolverParams& s) {
    solved.push_back(T.num_nodes);
    return value_iteration(T, s);
  };
  const RefinedMdp hooked =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  ASSERT_EQ(solved.size(), plain.rounds.size());
  for (std::size_t i = 0; i < solved.size(); ++i) EXPECT_EQ(solved[i], plain.rounds[i].nodes);
  EXPECT_EQ(hooked.mesh.describe(), plain.mesh.describe());
  EXPECT_EQ(hooked.solution.value, plain.solution.value);
  EXPECT_EQ(hooked.solution.policy, plain.solution.policy);
  // A hook interrupted in the second round returns no solution: the refinement stops there.
  params.solve = [&](const Transitions& T, const SolverParams& s) {
    return T.num_nodes == plain.rounds[0].nodes ? value_iteration(T, s) : Solution{};
  };
  const RefinedMdp stopped =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  EXPECT_EQ(stopped.stopped, "interrupted");
  EXPECT_EQ(stopped.rounds.size(), 2u);
  // Under a sharing the refinement shares the solving process's solution itself, once a round,
  // but not a hook's (which shares it); it checks the agreement once a round either way.
  for (const bool hook : {false, true}) {
    const Counting sharing;
    params.sharing = &sharing;
    params.solve = nullptr;
    if (hook)
      params.solve = [](const Transitions& T, const SolverParams& s) { return value_iteration(T, s); };
    const RefinedMdp r =
        refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
    EXPECT_EQ(r.mesh.describe(), plain.mesh.describe()) << "hook " << hook;
    EXPECT_EQ(sharing.solutions, hook ? 0 : static_cast<int>(plain.rounds.size())) << "hook " << hook;
    EXPECT_EQ(sharing.agreements, static_cast<int>(plain.rounds.size())) << "hook " << hook;
  }
}

TEST(MdpRefinement, TheValueCriterionNeedsAStartInsideTheMesh) {
  const Problem p;
  MdpRefineParams params;
  params.criterion = MdpRefineCriterion::kValue;
  params.starts = {WalkerPoint{0.3, 5.0, -1.0, 0.6}};  // X2m outside [-0.85, -0.15]
  EXPECT_NE(invalid_argument_message([&] {
              refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
            }).find("criterion value needs a start inside the mesh"),
            std::string::npos);
}

TEST(MdpRefinement, TheLedgerOnTheTreeIsTheUniformOnesAtDepthZeroAndTheValueWhenRefined) {
  const Problem p;
  const CompassGaitOnTerrain walker(p.model, control_measuring_work(p.control), p.terrain, p.sim, p.actions);
  SolverParams solver;
  solver.tol = 1e-10;
  MdpRefineParams params;
  params.rounds = 0;
  const RefinedMdp flat = refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, solver, params);
  const PolicyLedger uniform =
      policy_ledger(walker, Mesh(p.spec), flat.transitions, flat.solution.policy, solver.gamma);
  const PolicyLedger tree =
      policy_ledger(walker, flat.mesh, flat.transitions, flat.solution.policy, solver.gamma);
  EXPECT_EQ(tree.distance, uniform.distance);
  EXPECT_EQ(tree.work, uniform.work);
  // Refined, the distance-optimal policy's discounted distance is its value at every node.
  params.rounds = 2;
  const RefinedMdp r = refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, solver, params);
  ASSERT_GT(r.mesh.num_nodes(), p.spec.num_nodes());
  const PolicyLedger refined = policy_ledger(walker, r.mesh, r.transitions, r.solution.policy, solver.gamma);
  ASSERT_EQ(refined.distance.size(), r.solution.value.size());
  for (std::size_t k = 0; k < refined.distance.size(); ++k)
    EXPECT_NEAR(refined.distance[k], r.solution.value[k], 1e-7) << "node " << k;
  EXPECT_GT(refined.stepped_nodes, 0);
}

TEST(MdpRefinement, ACheckpointSavedInARoundResumesToTheSameRefinementBitForBit) {
  const Problem p;
  MdpRefineParams params;
  params.criterion = MdpRefineCriterion::kValue;
  params.starts = {WalkerPoint{0.3, -0.5, -1.0, 0.6}};
  params.rounds = 3;
  const std::string path = testing::TempDir() + "mdp_refinement_test.partial";
  params.stepped = [&](const RefinedMdp& state, const MdpRefineRound& round) {
    if (state.rounds.size() == 2) write_refinement_checkpoint(path, "the problem", state, round);
  };
  const RefinedMdp whole =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  ASSERT_EQ(whole.rounds.size(), 4u);
  ASSERT_GT(whole.rounds[2].centre_steps, 0);
  std::string why;
  EXPECT_FALSE(read_refinement_checkpoint(path, "another problem", p.spec, p.actions.size(), why));
  EXPECT_EQ(why, "of another configuration");
  EXPECT_FALSE(read_refinement_checkpoint(path, "the problem", p.spec, p.actions.size() + 1, why));
  EXPECT_EQ(why, "damaged (rows of another action count)");
  std::optional<MdpRefineCheckpoint> saved =
      read_refinement_checkpoint(path, "the problem", p.spec, p.actions.size(), why);
  ASSERT_TRUE(saved) << why;
  EXPECT_EQ(saved->state.rounds.size(), 2u);
  EXPECT_EQ(saved->round.rows_simulated, whole.rounds[2].rows_simulated);
  params.stepped = nullptr;
  params.resume = &*saved;
  const RefinedMdp resumed =
      refine_mdp(p.model, p.control, p.terrain, p.sim, p.spec, p.actions, SolverParams{}, params);
  EXPECT_EQ(resumed.mesh.describe(), whole.mesh.describe());
  EXPECT_EQ(resumed.landings.point, whole.landings.point);
  EXPECT_EQ(resumed.landings.reward, whole.landings.reward);
  EXPECT_EQ(resumed.centres.steps.point, whole.centres.steps.point);
  EXPECT_EQ(resumed.solution.value, whole.solution.value);
  EXPECT_EQ(resumed.solution.policy, whole.solution.policy);
  test_support::expect_same_round_counts(resumed.rounds, whole.rounds);
  // A damaged file (one byte changed, or cut short) is refused, not used.
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  for (const std::string& damaged : {bytes.substr(0, bytes.size() - 9), [&] {
                                       std::string b = bytes;
                                       b[b.size() / 2] ^= 1;
                                       return b;
                                     }()}) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
    EXPECT_FALSE(read_refinement_checkpoint(path, "the problem", p.spec, p.actions.size(), why));
    EXPECT_EQ(why.rfind("damaged", 0), 0u) << why;
  }
  std::remove(path.c_str());
  EXPECT_FALSE(read_refinement_checkpoint(path, "the problem", p.spec, p.actions.size(), why));
  EXPECT_EQ(why, "");
}
