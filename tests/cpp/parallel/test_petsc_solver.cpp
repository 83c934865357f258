// The PETSc solver (one process: PETSc starts MPI for itself) against the dense reference and the
// in-process solver; row spans. Built where cg_solve has PETSc (CGOPT_WITH_PETSC).
#include <gtest/gtest.h>

#include "cgopt/mdp/transitions.hpp"

#include "random_mdp.hpp"
#include "test_helpers.hpp"

#ifdef CGOPT_WITH_PETSC
#include "cgopt/parallel/petsc_solver.hpp"
#include "cgopt/parallel/process_group.hpp"
#endif

using namespace cgopt;

TEST(RowSpan, ViewsTheRowsOfANodeRange) {
  const Transitions T = test_support::random_mdp(10, 3, 4);
  const RowSpan b = row_span(T, 2, 7);
  EXPECT_EQ(b.num_nodes, 10);
  EXPECT_EQ(b.num_rows(), 15);
  for (std::int64_t i = 0; i < b.num_rows(); ++i) {
    const std::int64_t r = T.row(2, 0) + i;
    EXPECT_EQ(b.reward[i], T.reward[r]);
    for (int v = 0; v < kSimplexVertices; ++v) {
      EXPECT_EQ(b.successor[kSimplexVertices * i + v], T.successor[kSimplexVertices * r + v]);
      EXPECT_EQ(b.weight[kSimplexVertices * i + v], T.weight[kSimplexVertices * r + v]);
    }
  }
  EXPECT_EQ(row_span(T, 10, 10).num_rows(), 0);
  EXPECT_NE(test_support::invalid_argument_message([&] { row_span(T, 3, 11); }).find("[3, 11)"),
            std::string::npos);
  EXPECT_FALSE(test_support::invalid_argument_message([&] { row_span(T, 5, 4); }).empty());
  Transitions block;  // a rank's own rows
  block.resize(10, 3, 2, 7);
  const RowSpan own = row_span(block, 2, 7);
  EXPECT_EQ(own.num_rows(), 15);
  EXPECT_EQ(own.successor[0], kFall);
  EXPECT_EQ(row_span(block, 3, 5).successor, block.successor.data() + kSimplexVertices * 3);
  EXPECT_FALSE(test_support::invalid_argument_message([&] { row_span(block, 1, 5); }).empty());
}

#ifdef CGOPT_WITH_PETSC
namespace {
/// PETSc starts once per process: the tests share one solver.
PetscSolver& shared_solver() {
  static PetscSolver solver;
  return solver;
}
}  // namespace

TEST(PetscSolver, MatchesTheDenseReferenceAndTheInProcessSolver) {
  PetscSolver& petsc = shared_solver();
  for (unsigned seed : {1u, 2u, 3u}) {
    const Transitions T = test_support::random_mdp(60, 4, seed);
    SolverParams p;
    p.gamma = 0.95;
    p.tol = 1e-10;
    p.method = SolverMethod::kPetsc;
    const Solution s = petsc.solve(row_span(T, 0, T.num_nodes), p);
    ASSERT_TRUE(s.converged);
    EXPECT_GT(s.evaluation_steps, 0);
    EXPECT_EQ(s.residuals.size(), static_cast<std::size_t>(s.iterations));
    const Eigen::VectorXd J = test_support::dense_optimum(T, p.gamma);
    for (int k = 0; k < 60; ++k) EXPECT_NEAR(s.value[k], J[k], 1e-8) << "seed " << seed << " node " << k;
    p.method = SolverMethod::kModifiedPolicyIteration;
    EXPECT_EQ(s.policy, value_iteration(T, p).policy) << "seed " << seed;
  }
}

TEST(PetscSolver, RefusesBlocksThatDoNotCoverTheNodes) {
  PetscSolver& petsc = shared_solver();
  const Transitions T = test_support::random_mdp(20, 2, 5);
  SolverParams p;
  p.method = SolverMethod::kPetsc;
  try {
    petsc.solve(row_span(T, 0, 12), p);
    ADD_FAILURE() << "a block of 12 of 20 nodes was solved";
  } catch (const AgreedStop& e) {
    EXPECT_EQ(e.status, 2);
    EXPECT_NE(std::string(e.what()).find("end at 12 of 20"), std::string::npos) << e.what();
  }
  p.method = SolverMethod::kJacobi;
  EXPECT_NE(
      test_support::invalid_argument_message([&] { petsc.solve(row_span(T, 0, 20), p); }).find("not petsc"),
      std::string::npos);
}
#endif
