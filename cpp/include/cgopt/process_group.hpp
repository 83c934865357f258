#pragma once
/// @file
/// The processes of a distributed run (cg_solve under mpirun, docs/mpi.md), as the pipeline sees
/// them: R ranks, of which rank 0 is the one that writes the run folder and runs every stage after
/// the build. The transition build is split into R contiguous node ranges (partition_nodes), each
/// built by its rank with OpenMP and its own checkpoint; gather_rows then brings every rank's rows
/// to rank 0, bit for bit, so the transitions (and the cache file) are those of a one-process build.
///
/// The core does not depend on MPI: this is the interface, MpiProcessGroup (mpi_process_group.hpp,
/// linked into cg_solve only) the implementation. A run without a group is one process.

#include <cstdint>
#include <vector>

#include "cgopt/transitions.hpp"

namespace cgopt {

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Rank 0's `value`, on every rank (collective: every rank calls it; also a barrier).
  virtual bool broadcast(bool value) const = 0;
  /// Every rank's `values` (of the same length on every rank) on rank 0, in rank order; empty on
  /// the other ranks (collective).
  virtual std::vector<std::vector<double>> gather(const std::vector<double>& values) const = 0;
  /// Copies the rows of nodes [ranges[r], ranges[r + 1]) from rank r's T into rank 0's T, for every
  /// rank r > 0 (collective; T has the same shape on every rank). The other ranks' T are unchanged.
  virtual void gather_rows(Transitions& T, const std::vector<std::int64_t>& ranges) const = 0;
};

/// The R + 1 boundaries of R contiguous node ranges of whole build chunks (kBuildChunkNodes),
/// as equal as possible (sizes differ by at most one chunk), covering [0, nodes): rank r builds
/// [b[r], b[r + 1]) (empty for the first ranks when there are fewer chunks than ranks).
/// Throws std::invalid_argument unless nodes >= 0 and ranks >= 1.
std::vector<std::int64_t> partition_nodes(std::int64_t nodes, int ranks);

/// Whether this process is rank 0 (or the only process: `group` null).
inline bool is_root(const ProcessGroup* group) { return group == nullptr || group->rank() == 0; }

}  // namespace cgopt
