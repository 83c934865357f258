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

/// Elements [begin, end) of `data`, from rank `source` to rank 0 (rank 0 receives in place).
template <typename Element>
void send_to_root(Element* data, std::int64_t begin, std::int64_t end, MPI_Datatype type, int source,
                  int rank, int tag) {
  constexpr std::int64_t kPiece = kPieceBytes / static_cast<std::int64_t>(sizeof(Element));
  for (std::int64_t p = begin; p < end; p += kPiece) {
    const int count = static_cast<int>(std::min(kPiece, end - p));
    if (rank == source)
      check(MPI_Send(data + p, count, type, 0, tag, MPI_COMM_WORLD), "MPI_Send");
    else
      check(MPI_Recv(data + p, count, type, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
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
    const std::int64_t r0 = ranges[r] * A, r1 = ranges[r + 1] * A;  // rows
    send_to_root(T.successor.data(), kSimplexVertices * r0, kSimplexVertices * r1, MPI_INT32_T, r, rank_, 1);
    send_to_root(T.weight.data(), kSimplexVertices * r0, kSimplexVertices * r1, MPI_FLOAT, r, rank_, 2);
    send_to_root(T.reward.data(), r0, r1, MPI_DOUBLE, r, rank_, 3);
    send_to_root(T.outcome.data(), r0, r1, MPI_UINT8_T, r, rank_, 4);
  }
}

void MpiProcessGroup::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::abort();  // MPI_Abort does not return
}

}  // namespace cgopt
