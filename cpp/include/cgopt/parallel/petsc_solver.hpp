#pragma once
/// @file
/// The MDP solved on PETSc over the MPI ranks of cg_solve ([solver] method = petsc, docs/mpi.md):
/// inexact policy iteration, as madupite does.
///
/// Each rank owns a contiguous range of nodes (its RowSpan, every action's rows). An iteration:
///  1. greedy step, rank-local: J's values at the block's successors arrive by a PETSc scatter
///     (VecScatter) from the distributed J, then every owned node takes
///     (T J)(s) = max_a [ r(s, a) + gamma sum_k w_k J(s'_k) ], ties to the lowest action, as
///     value_iteration's Jacobi sweep computes it; the Bellman residual max_s |(T J)(s) - J(s)| is
///     reduced over the ranks;
///  2. if it is above tol: the greedy policy's matrix A = I - gamma P (MatMPIAIJ) and a Krylov solve
///     (KSP, GMRES with block-Jacobi ILU(0) unless PETSC_OPTIONS says otherwise) of A J = r from the
///     previous J, stopped when its unpreconditioned residual's 2-norm is krylov_rtol times the
///     initial one, which is the Bellman residual's 2-norm (tol is on its max-norm).
/// It stops where value_iteration does (residual <= tol, or max_iterations greedy steps), and
/// returns the last greedy step's values T J and policy (on rank 0; empty elsewhere), every
/// residual, and the Krylov iterations in evaluation_steps. Converged, these are what
/// value_iteration returns (the same fixed point; values within gamma / (1 - gamma) * tol of it
/// each way); stopped at max_iterations they differ (mpi returns values after its evaluation sweeps).
/// Memory per rank besides the rows it is given: a 4-byte index per row vertex (20 B a row), a
/// 4-byte map over all nodes, the policy matrix (at most 6 entries a node), the ILU(0) factor and
/// GMRES's 30 basis vectors over the rank's nodes.
///
/// Built only when CMake finds PETSc (CGOPT_PETSC) and linked into cg_solve only, like MPI.

#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/value_iteration.hpp"

namespace cgopt {

/// PETSc for the life of the object, started on first use: PetscInitialize (which initialises MPI
/// itself when no launcher did) without PETSc's signal handlers, so that cg_solve's own Ctrl-C and
/// SIGTERM handling stays in charge; PetscFinalize at destruction, which must come before MPI's.
/// One per process: PETSc cannot start again once finalised (solve() then throws std::logic_error).
class PetscSolver {
 public:
  PetscSolver() = default;
  ~PetscSolver();
  PetscSolver(const PetscSolver&) = delete;
  PetscSolver& operator=(const PetscSolver&) = delete;

  /// Solves the MDP whose rows are spread over the ranks of MPI_COMM_WORLD, `mine` being this
  /// rank's (collective: every rank calls it, with the blocks of consecutive ranks adjacent and
  /// covering every node). params.progress is called on every rank after each greedy step that did
  /// not converge; if it returns false on any rank, every rank throws AgreedStop(130) after the
  /// same step (not inside a Krylov solve: Ctrl-C waits for the current one). Blocks that do not
  /// tile the nodes: AgreedStop(2) on every rank; a Krylov solve that diverges other than by its
  /// iteration limit: AgreedStop(1); a failing PETSc call: std::runtime_error on its rank.
  Solution solve(const RowSpan& mine, const SolverParams& params);

 private:
  /// Initialises PETSc in this process, once (PETSC_OPTIONS read; PETSc's BLAS on one thread).
  void start();
  bool started_ = false;
};

}  // namespace cgopt
