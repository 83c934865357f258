#include "cgopt/mpi_process_group.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <mpi.h>

namespace cgopt {
namespace {
void check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw std::runtime_error(std::string("MPI: ") + what + " failed: " + std::string(text, length));
}

/// MPI counts are int, and some transports mishandle messages over 2 GiB: arrays are sent in
/// pieces of at most 1 GiB.
constexpr std::int64_t kPieceBytes = std::int64_t{1} << 30;

/// `count` elements from rank `from`'s `source` to rank `to`'s `target` (a copy when from == to);
/// other ranks do nothing.
template <typename Element>
void transfer(const Element* source, Element* target, std::int64_t count, MPI_Datatype type, int from, int to,
              int rank, int tag) {
  if (from == to) {
    if (rank == from && source != target) std::copy(source, source + count, target);
    return;
  }
  constexpr std::int64_t kPiece = kPieceBytes / static_cast<std::int64_t>(sizeof(Element));
  for (std::int64_t p = 0; p < count; p += kPiece) {
    const int n = static_cast<int>(std::min(kPiece, count - p));
    if (rank == from)
      check(MPI_Send(source + p, n, type, to, tag, MPI_COMM_WORLD), "MPI_Send");
    else if (rank == to)
      check(MPI_Recv(target + p, n, type, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  }
}
}  // namespace

std::unique_ptr<MpiProcessGroup> MpiProcessGroup::from_launcher(int* argc, char*** argv) {
  // OpenMPI's mpirun, PMIx and PMI launchers (MPICH's hydra, Slurm) set these for every rank.
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") ||
                        std::getenv("PMI_SIZE") || std::getenv("PMI_RANK");
  if (!launched) return nullptr;
  int provided = 0;
  check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("MPI: the library does not support MPI_THREAD_FUNNELED (OpenMP threads)");
  }
  return std::unique_ptr<MpiProcessGroup>(new MpiProcessGroup());
}

MpiProcessGroup::MpiProcessGroup() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiProcessGroup::~MpiProcessGroup() { MPI_Finalize(); }

bool MpiProcessGroup::broadcast(bool value) const {
  int v = value ? 1 : 0;
  check(MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return v != 0;
}

int MpiProcessGroup::max_over_ranks(int value) const {
  int out = 0;
  check(MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return out;
}

std::vector<std::vector<double>> MpiProcessGroup::gather(const std::vector<double>& values) const {
  const int n = static_cast<int>(values.size());
  std::vector<double> all(rank_ == 0 ? static_cast<std::size_t>(n) * size_ : 0);
  check(MPI_Gather(values.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, 0, MPI_COMM_WORLD), "MPI_Gather");
  std::vector<std::vector<double>> out;
  for (int r = 0; rank_ == 0 && r < size_; ++r)
    out.emplace_back(all.begin() + r * n, all.begin() + (r + 1) * n);
  return out;
}

void MpiProcessGroup::gather_rows(Transitions& T, const std::vector<std::int64_t>& ranges) const {
  if (static_cast<int>(ranges.size()) != size_ + 1)
    throw std::invalid_argument("gather_rows: needs " + std::to_string(size_ + 1) + " range boundaries");
  const std::int64_t A = T.num_actions;
  for (int r = 1; r < size_; ++r) {
    if (rank_ != 0 && rank_ != r) continue;
    const std::int64_t r0 = ranges[r] * A, r1 = ranges[r + 1] * A;              // rows
    const std::int64_t v0 = kSimplexVertices * r0, v1 = kSimplexVertices * r1;  // vertex slots
    transfer(T.successor.data() + v0, T.successor.data() + v0, v1 - v0, MPI_INT32_T, r, 0, rank_, 1);
    transfer(T.weight.data() + v0, T.weight.data() + v0, v1 - v0, MPI_FLOAT, r, 0, rank_, 2);
    transfer(T.reward.data() + r0, T.reward.data() + r0, r1 - r0, MPI_DOUBLE, r, 0, rank_, 3);
    transfer(T.outcome.data() + r0, T.outcome.data() + r0, r1 - r0, MPI_UINT8_T, r, 0, rank_, 4);
  }
}

RowBlock MpiProcessGroup::scatter_rows(const Transitions& T, const std::vector<std::int64_t>& ranges) const {
  if (static_cast<int>(ranges.size()) != size_ + 1)
    throw std::invalid_argument("scatter_rows: needs " + std::to_string(size_ + 1) + " range boundaries");
  std::int64_t shape[2] = {T.num_nodes, T.num_actions};  // rank 0's
  check(MPI_Bcast(shape, 2, MPI_INT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
  if (shape[0] != ranges.back())
    throw std::invalid_argument("scatter_rows: the ranges cover " + std::to_string(ranges.back()) +
                                " nodes, the transitions have " + std::to_string(shape[0]));
  RowBlock mine;
  if (rank_ != 0) mine.resize(shape[0], static_cast<int>(shape[1]), ranges[rank_], ranges[rank_ + 1]);
  for (int r = 1; r < size_; ++r) {
    if (rank_ != 0 && rank_ != r) continue;
    const std::int64_t r0 = ranges[r] * shape[1], r1 = ranges[r + 1] * shape[1];  // rows
    const std::int64_t v0 = kSimplexVertices * r0, v1 = kSimplexVertices * r1;
    const bool root = rank_ == 0;
    transfer(root ? T.successor.data() + v0 : nullptr, mine.successor.data(), v1 - v0, MPI_INT32_T, 0, r,
             rank_, 5);
    transfer(root ? T.weight.data() + v0 : nullptr, mine.weight.data(), v1 - v0, MPI_FLOAT, 0, r, rank_, 6);
    transfer(root ? T.reward.data() + r0 : nullptr, mine.reward.data(), r1 - r0, MPI_DOUBLE, 0, r, rank_, 7);
  }
  return mine;
}

void MpiProcessGroup::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::abort();  // MPI_Abort does not return
}

}  // namespace cgopt
