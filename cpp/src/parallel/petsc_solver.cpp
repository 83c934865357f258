#include "cgopt/parallel/petsc_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <dlfcn.h>
#include <omp.h>
#include <petscksp.h>

#include "cgopt/parallel/process_group.hpp"

namespace cgopt {
namespace {

void check(PetscErrorCode code, const char* what) {
  if (code == 0) return;
  const char* text = nullptr;
  char* specific = nullptr;  // what the failing routine said, beyond the error class
  PetscErrorMessage(code, &text, &specific);
  const char* options = std::getenv("PETSC_OPTIONS");  // the likeliest cause of a failure here
  std::string message =
      std::string("PETSc: ") + what + " failed: " + (text ? text : "error " + std::to_string(code));
  if (specific && *specific) message += std::string(": ") + specific;
  if (options) message += std::string(" (PETSC_OPTIONS: ") + options + ")";
  throw std::runtime_error(message);
}

void check_mpi(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

/// A PETSc object destroyed with its scope (the solve may throw between creation and the end).
template <class Object, PetscErrorCode (*Destroy)(Object*)>
class Owned {
 public:
  Owned() = default;
  ~Owned() {
    if (object_) Destroy(&object_);
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  Object* out() {
    if (object_) Destroy(&object_);
    return &object_;
  }
  operator Object() const { return object_; }

 private:
  Object object_ = nullptr;
};
using OwnedVec = Owned<Vec, VecDestroy>;
using OwnedMat = Owned<Mat, MatDestroy>;
using OwnedKsp = Owned<KSP, KSPDestroy>;
using OwnedIs = Owned<IS, ISDestroy>;
using OwnedScatter = Owned<VecScatter, VecScatterDestroy>;

/// Every rank's (first_node, end_node) must tile [0, num_nodes) in rank order. Decided from the
/// gathered ranges, so every rank refuses alike (AgreedStop, status 2).
void check_blocks(const RowSpan& mine, int ranks) {
  const std::int64_t local[2] = {mine.first_node, mine.end_node};
  std::vector<std::int64_t> all(2 * static_cast<std::size_t>(ranks));
  check_mpi(MPI_Allgather(local, 2, MPI_INT64_T, all.data(), 2, MPI_INT64_T, PETSC_COMM_WORLD),
            "MPI_Allgather");
  std::int64_t expected = 0;
  for (int r = 0; r < ranks; ++r) {
    if (all[2 * r] != expected)
      throw AgreedStop(2, "petsc solve: rank " + std::to_string(r) + "'s nodes start at " +
                              std::to_string(all[2 * r]) + ", expected " + std::to_string(expected));
    expected = all[2 * r + 1];
  }
  if (expected != mine.num_nodes)
    throw AgreedStop(2, "petsc solve: the ranks' nodes end at " + std::to_string(expected) + " of " +
                            std::to_string(mine.num_nodes));
  if (mine.num_nodes > std::numeric_limits<PetscInt>::max())
    throw AgreedStop(2, "petsc solve: " + std::to_string(mine.num_nodes) +
                            " nodes exceed this PETSc's index type (32-bit PetscInt)");
}

/// The block's rows with their successors as indices into the scattered values `ghost_nodes`
/// (the distinct successors of the block's live rows, ascending).
struct LocalRows {
  std::vector<PetscInt> ghost_nodes;
  std::vector<std::int32_t> ghost_index;  ///< rows * 5; unused for fall rows
};

LocalRows local_rows(const RowSpan& b) {
  LocalRows L;
  std::vector<std::int32_t> slot(static_cast<std::size_t>(b.num_nodes), -1);
  const std::int64_t rows = b.num_rows();
  for (std::int64_t r = 0; r < rows; ++r) {
    const std::int32_t* s = &b.successor[kSimplexVertices * r];
    if (s[0] == kFall) continue;
    for (int v = 0; v < kSimplexVertices; ++v) slot[s[v]] = 0;
  }
  for (std::int64_t k = 0; k < b.num_nodes; ++k)
    if (slot[k] == 0) {
      slot[k] = static_cast<std::int32_t>(L.ghost_nodes.size());
      L.ghost_nodes.push_back(static_cast<PetscInt>(k));
    }
  L.ghost_index.assign(static_cast<std::size_t>(kSimplexVertices * rows), 0);
  for (std::int64_t r = 0; r < rows; ++r) {
    const std::int32_t* s = &b.successor[kSimplexVertices * r];
    if (s[0] == kFall) continue;
    for (int v = 0; v < kSimplexVertices; ++v) L.ghost_index[kSimplexVertices * r + v] = slot[s[v]];
  }
  return L;
}

/// One greedy step on the block: next[i] = (T J)(first_node + i) from J's scattered values, the
/// greedy action in policy; returns this block's max |next - J|.
double greedy_step(const RowSpan& b, const LocalRows& L, const PetscScalar* ghost, const PetscScalar* J,
                   double gamma, int threads, std::vector<double>& next, std::vector<std::int32_t>& policy) {
  const std::int64_t n = b.block_nodes();
  const int A = b.num_actions;
  double residual = 0.0;
#pragma omp parallel for schedule(dynamic, 1024) reduction(max : residual) num_threads(threads) if (n >= 4096)
  for (std::int64_t i = 0; i < n; ++i) {
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t best_action = 0;
    for (int a = 0; a < A; ++a) {
      const std::int64_t r = i * A + a;
      double q = 0.0;  // a fall: worth 0 whatever J is
      if (b.successor[kSimplexVertices * r] != kFall) {
        const float* w = &b.weight[kSimplexVertices * r];
        const std::int32_t* g = &L.ghost_index[kSimplexVertices * r];
        double acc = 0.0;
        for (int v = 0; v < kSimplexVertices; ++v) acc += static_cast<double>(w[v]) * ghost[g[v]];
        q = b.reward[r] + gamma * acc;
      }
      if (q > best) {
        best = q;
        best_action = a;
      }
    }
    next[i] = best;
    policy[i] = best_action;
    residual = std::max(residual, std::abs(best - J[i]));
  }
  return residual;
}

/// A = I - gamma P and b = r of the block's rows under `policy` (A's rows are this rank's).
void assemble_policy_system(const RowSpan& blk, const std::vector<std::int32_t>& policy, double gamma,
                            OwnedMat& A, Vec rhs) {
  const PetscInt n = static_cast<PetscInt>(blk.block_nodes());
  const PetscInt N = static_cast<PetscInt>(blk.num_nodes);
  // At most the diagonal and 5 successors per row, any of which may belong to another rank.
  check(MatCreateAIJ(PETSC_COMM_WORLD, n, n, N, N, kSimplexVertices + 1, nullptr, kSimplexVertices, nullptr,
                     A.out()),
        "MatCreateAIJ");
  check(MatSetOption(A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE), "MatSetOption");
  PetscScalar* b = nullptr;
  check(VecGetArray(rhs, &b), "VecGetArray");
  for (PetscInt i = 0; i < n; ++i) {
    const PetscInt row = static_cast<PetscInt>(blk.first_node) + i;
    const std::int64_t r = static_cast<std::int64_t>(i) * blk.num_actions + policy[i];
    PetscInt cols[kSimplexVertices + 1] = {row};
    PetscScalar vals[kSimplexVertices + 1] = {1.0};
    int count = 1;
    b[i] = 0.0;
    if (blk.successor[kSimplexVertices * r] != kFall) {
      b[i] = blk.reward[r];
      for (int v = 0; v < kSimplexVertices; ++v) {
        const float w = blk.weight[kSimplexVertices * r + v];
        if (w == 0.0f) continue;
        cols[count] = blk.successor[kSimplexVertices * r + v];
        vals[count++] = -gamma * static_cast<double>(w);
      }
    }
    check(MatSetValues(A, 1, &row, count, cols, vals, ADD_VALUES), "MatSetValues");
  }
  check(VecRestoreArray(rhs, &b), "VecRestoreArray");
  check(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  check(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
}

/// Every rank's `local` on rank 0, in rank order (empty elsewhere).
template <class Element>
std::vector<Element> gather_to_root(const std::vector<Element>& local, MPI_Datatype type, int rank,
                                    int ranks) {
  const int n = static_cast<int>(local.size());
  std::vector<int> counts(ranks), offsets(ranks, 0);
  check_mpi(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, PETSC_COMM_WORLD), "MPI_Gather");
  std::int64_t total = 0;
  for (int r = 0; r < ranks; ++r) {
    offsets[r] = static_cast<int>(total);
    total += counts[r];
  }
  std::vector<Element> all(rank == 0 ? static_cast<std::size_t>(total) : 0);
  check_mpi(MPI_Gatherv(local.data(), n, type, all.data(), counts.data(), offsets.data(), type, 0,
                        PETSC_COMM_WORLD),
            "MPI_Gatherv");
  return all;
}

/// The policy evaluation's Krylov solver: right-preconditioned GMRES stopped at `krylov_rtol` of
/// the unpreconditioned initial residual, from the previous J; PETSC_OPTIONS may override it.
void make_krylov_solver(double krylov_rtol, OwnedKsp& ksp) {
  check(KSPCreate(PETSC_COMM_WORLD, ksp.out()), "KSPCreate");
  check(KSPSetType(ksp, KSPGMRES), "KSPSetType");
  // The unpreconditioned residual, relative to the initial one, is the Bellman residual's share.
  check(KSPSetPCSide(ksp, PC_RIGHT), "KSPSetPCSide");
  check(KSPSetNormType(ksp, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType");
  check(KSPSetInitialGuessNonzero(ksp, PETSC_TRUE), "KSPSetInitialGuessNonzero");
  check(KSPSetTolerances(ksp, krylov_rtol, 0.0, PETSC_DEFAULT, 100000), "KSPSetTolerances");
  check(KSPConvergedDefaultSetUIRNorm(ksp), "KSPConvergedDefaultSetUIRNorm");
  check(KSPSetFromOptions(ksp), "KSPSetFromOptions");
}

/// One policy evaluation: J from (I - gamma P_policy) J = r by the Krylov solver, from the J it
/// holds; returns the Krylov iterations. A divergence other than the iteration limit stops every
/// rank alike (AgreedStop 1).
PetscInt evaluate_policy(const RowSpan& mine, const std::vector<std::int32_t>& policy, double gamma,
                         int greedy_step, OwnedKsp& ksp, OwnedVec& rhs, OwnedVec& J) {
  OwnedMat A;
  assemble_policy_system(mine, policy, gamma, A, rhs);
  check(KSPSetOperators(ksp, A, A), "KSPSetOperators");
  check(KSPSolve(ksp, rhs, J), "KSPSolve");  // from the previous J: its residual is T J - J
  PetscInt krylov = 0;
  check(KSPGetIterationNumber(ksp, &krylov), "KSPGetIterationNumber");
  KSPConvergedReason reason;
  check(KSPGetConvergedReason(ksp, &reason), "KSPGetConvergedReason");
  // The iteration limit leaves a usable J (the next greedy step measures it); any other
  // divergence may leave inf or NaN in it. The reason is the same on every rank.
  if (reason < 0 && reason != KSP_DIVERGED_ITS)
    throw AgreedStop(1, "PETSc: the policy evaluation's Krylov solve failed (" +
                            std::string(KSPConvergedReasons[reason]) + ") at greedy step " +
                            std::to_string(greedy_step));
  return krylov;
}

}  // namespace

PetscSolver::~PetscSolver() {
  if (started_) PetscFinalize();
}

void PetscSolver::start() {
  if (started_) return;
  PetscBool finalized = PETSC_FALSE;
  PetscFinalized(&finalized);
  if (finalized)
    throw std::logic_error("PetscSolver: PETSc was finalised in this process and cannot start again");
  // PETSc reads PETSC_OPTIONS (e.g. -ksp_type bcgs -pc_type jacobi); cg_solve's own arguments are
  // not PETSc's, so it sees these two.
  static char arg0[] = "cg_solve", arg1[] = "-no_signal_handler";
  char* args[] = {arg0, arg1, nullptr};
  int argc = 2;
  char** argv = args;
  check(PetscInitialize(&argc, &argv, nullptr, nullptr), "PetscInitialize");
  started_ = true;
  // PETSc's BLAS (Debian: OpenBLAS, pthreads) keeps a thread per core in every rank, and its idle
  // threads spin on sched_yield after each call, taking the cores from cgopt's OpenMP threads
  // (a fifth of a one-process solve's samples). PETSc's vector kernels are memory-bound: one
  // BLAS thread. (Other BLAS libraries lack the symbol and are left alone.)
  using SetThreads = void (*)(int);
  if (auto set_threads = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    set_threads(1);
  check(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr), "PetscPushErrorHandler");
}

Solution PetscSolver::solve(const RowSpan& mine, const SolverParams& p) {
  p.validate();
  if (p.method != SolverMethod::kPetsc)
    throw std::invalid_argument("PetscSolver: method is " + to_string(p.method) + ", not petsc");
  start();
  const auto began = std::chrono::steady_clock::now();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &ranks);
  check_blocks(mine, ranks);
  const int threads = p.threads > 0 ? p.threads : omp_get_max_threads();
  const PetscInt n = static_cast<PetscInt>(mine.block_nodes());
  const PetscInt N = static_cast<PetscInt>(mine.num_nodes);

  // J distributed as the blocks are; its values at the block's successors gathered by a scatter.
  OwnedVec J, rhs, ghost;
  check(VecCreateMPI(PETSC_COMM_WORLD, n, N, J.out()), "VecCreateMPI");
  check(VecSet(J, 0.0), "VecSet");
  check(VecDuplicate(J, rhs.out()), "VecDuplicate");
  const LocalRows L = local_rows(mine);
  const auto ghosts = static_cast<PetscInt>(L.ghost_nodes.size());
  check(VecCreateSeq(PETSC_COMM_SELF, ghosts, ghost.out()), "VecCreateSeq");
  OwnedIs from;
  check(ISCreateGeneral(PETSC_COMM_SELF, ghosts, L.ghost_nodes.data(), PETSC_USE_POINTER, from.out()),
        "ISCreateGeneral");
  OwnedScatter scatter;
  check(VecScatterCreate(J, from, ghost, nullptr, scatter.out()), "VecScatterCreate");

  OwnedKsp ksp;
  make_krylov_solver(p.krylov_rtol, ksp);

  Solution sol;
  std::vector<double> next(static_cast<std::size_t>(n), 0.0);
  std::vector<std::int32_t> policy(static_cast<std::size_t>(n), 0);
  for (int it = 0; it < p.max_iterations; ++it) {
    check(VecScatterBegin(scatter, J, ghost, INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
    check(VecScatterEnd(scatter, J, ghost, INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
    const PetscScalar *g = nullptr, *j = nullptr;
    check(VecGetArrayRead(ghost, &g), "VecGetArrayRead");
    check(VecGetArrayRead(J, &j), "VecGetArrayRead");
    const double local_residual = greedy_step(mine, L, g, j, p.gamma, threads, next, policy);
    check(VecRestoreArrayRead(J, &j), "VecRestoreArrayRead");
    check(VecRestoreArrayRead(ghost, &g), "VecRestoreArrayRead");
    double residual = 0.0;
    check_mpi(MPI_Allreduce(&local_residual, &residual, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD),
              "MPI_Allreduce");
    sol.residuals.push_back(residual);
    sol.iterations = it + 1;
    if (residual <= p.tol) {
      sol.converged = true;
      break;
    }
    const int stop_here = p.progress && !p.progress(it + 1, residual) ? 1 : 0;
    int stop = 0;
    check_mpi(MPI_Allreduce(&stop_here, &stop, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD), "MPI_Allreduce");
    if (stop) throw AgreedStop(130, "interrupted during the PETSc solve");
    if (it + 1 == p.max_iterations) break;  // the last greedy step's values are the result

    sol.evaluation_steps += evaluate_policy(mine, policy, p.gamma, it + 1, ksp, rhs, J);
  }
  sol.value = gather_to_root(next, MPI_DOUBLE, rank, ranks);
  sol.policy = gather_to_root(policy, MPI_INT32_T, rank, ranks);
  sol.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return sol;
}

}  // namespace cgopt
