#include "cgopt/parallel/mpi_process_group.hpp"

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

void MpiProcessGroup::broadcast_bytes(void* data, std::int64_t bytes, int root) const {
  auto* p = static_cast<char*>(data);
  for (std::int64_t at = 0; at < bytes; at += kPieceBytes)
    check(MPI_Bcast(p + at, static_cast<int>(std::min(kPieceBytes, bytes - at)), MPI_BYTE, root,
                    MPI_COMM_WORLD),
          "MPI_Bcast");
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

namespace {
void check_ranges(const std::vector<std::int64_t>& ranges, int ranks, const char* who) {
  if (static_cast<int>(ranges.size()) != ranks + 1)
    throw std::invalid_argument(std::string(who) + ": needs " + std::to_string(ranks + 1) +
                                " range boundaries");
}
}  // namespace

Transitions MpiProcessGroup::gather_rows(Transitions mine, const std::vector<std::int64_t>& ranges) const {
  check_ranges(ranges, size_, "gather_rows");
  if (mine.first_node != ranges[rank_] || mine.end_node != ranges[rank_ + 1])
    throw std::invalid_argument("gather_rows: rank " + std::to_string(rank_) + " holds the nodes [" +
                                std::to_string(mine.first_node) + ", " + std::to_string(mine.end_node) +
                                "), its range is [" + std::to_string(ranges[rank_]) + ", " +
                                std::to_string(ranges[rank_ + 1]) + ")");
  if (size_ == 1) return mine;  // already the whole: no copy
  Transitions T;
  if (rank_ == 0) {
    T.resize(mine.num_nodes, mine.num_actions);
    T.identity = mine.identity;
  }
  const std::int64_t A = mine.num_actions;
  for (int r = 0; r < size_; ++r) {
    if (rank_ != 0 && rank_ != r) continue;
    const std::int64_t rows = (ranges[r + 1] - ranges[r]) * A, at = ranges[r] * A;
    const std::int64_t V = kSimplexVertices;
    const bool root = rank_ == 0;
    transfer(mine.successor.data(), root ? T.successor.data() + V * at : nullptr, V * rows, MPI_INT32_T, r, 0,
             rank_, 1);
    transfer(mine.weight.data(), root ? T.weight.data() + V * at : nullptr, V * rows, MPI_FLOAT, r, 0, rank_,
             2);
    transfer(mine.reward.data(), root ? T.reward.data() + at : nullptr, rows, MPI_DOUBLE, r, 0, rank_, 3);
    transfer(mine.outcome.data(), root ? T.outcome.data() + at : nullptr, rows, MPI_UINT8_T, r, 0, rank_, 4);
  }
  return T;  // `mine` goes here
}

std::vector<std::int32_t> MpiProcessGroup::scatter(const std::vector<std::int32_t>& whole,
                                                   const std::vector<std::int64_t>& ranges) const {
  check_ranges(ranges, size_, "scatter");
  if (rank_ == 0 && static_cast<std::int64_t>(whole.size()) != ranges.back())
    throw std::invalid_argument("scatter: " + std::to_string(whole.size()) + " values for " +
                                std::to_string(ranges.back()) + " nodes");
  std::vector<int> counts(size_), offsets(size_);  // nodes < 2^31 (kMaxNodes)
  for (int r = 0; r < size_; ++r) {
    counts[r] = static_cast<int>(ranges[r + 1] - ranges[r]);
    offsets[r] = static_cast<int>(ranges[r]);
  }
  std::vector<std::int32_t> part(static_cast<std::size_t>(counts[rank_]));
  check(MPI_Scatterv(whole.data(), counts.data(), offsets.data(), MPI_INT32_T, part.data(), counts[rank_],
                     MPI_INT32_T, 0, MPI_COMM_WORLD),
        "MPI_Scatterv");
  return part;
}

void MpiProcessGroup::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::abort();  // MPI_Abort does not return
}

}  // namespace cgopt
