#pragma once
/// @file
/// ProcessGroup (process_group.hpp) on MPI: MPI_COMM_WORLD of a program started by mpirun.
/// Built only when CMake finds MPI (CGOPT_MPI) and linked into cg_solve only: the core library and
/// the Python module do not depend on MPI.

#include <memory>

#include "cgopt/parallel/process_group.hpp"

namespace cgopt {

class MpiProcessGroup final : public ProcessGroup {
 public:
  /// Initialises MPI (MPI_THREAD_FUNNELED: only the main thread calls MPI; OpenMP threads build)
  /// if this process was started by an MPI launcher (mpirun, mpiexec, srun: their environment
  /// variables say so), and returns the group; returns null for a program started on its own,
  /// which then never touches MPI. MPI is finalised when the group is destroyed.
  static std::unique_ptr<MpiProcessGroup> from_launcher(int* argc, char*** argv);
  ~MpiProcessGroup() override;
  MpiProcessGroup(const MpiProcessGroup&) = delete;
  MpiProcessGroup& operator=(const MpiProcessGroup&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  bool broadcast(bool value) const override;
  int max_over_ranks(int value) const override;
  void broadcast_bytes(void* data, std::int64_t bytes, int root) const override;
  std::vector<std::vector<double>> gather(const std::vector<double>& values) const override;
  Transitions gather_rows(Transitions mine, const std::vector<std::int64_t>& ranges) const override;
  std::vector<std::int32_t> scatter(const std::vector<std::int32_t>& whole,
                                    const std::vector<std::int64_t>& ranges) const override;

  /// Ends every rank with exit status `code` (MPI_Abort): what a rank that failed alone does, so
  /// that no other rank waits for it forever.
  [[noreturn]] void abort(int code) const;

 private:
  MpiProcessGroup();
  int rank_ = 0, size_ = 1;
};

}  // namespace cgopt
