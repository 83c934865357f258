#pragma once
/// @file
/// The processes of a distributed run (cg_solve under mpirun, docs/mpi.md), as the pipeline sees
/// them: R ranks, of which rank 0 is the one that writes the run folder and runs every stage after
/// the build. The transition build is split into R contiguous node ranges (partition_nodes), each
/// built, kept and cached (its shard of the transitions file) by its rank; a distributed solve
/// ([solver] method = petsc) works on those blocks where they are. Where rank 0 needs every row
/// (an in-process solver, the walking set's policy chain), gather_rows brings the blocks to it, bit
/// for bit, so the rows are those of a one-process build.
///
/// The core does not depend on MPI: this is the interface, MpiProcessGroup (mpi_process_group.hpp,
/// linked into cg_solve only) the implementation. A run without a group is one process.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/mdp/transitions.hpp"

namespace cgopt {

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Rank 0's `value`, on every rank (collective: every rank calls it).
  virtual bool broadcast(bool value) const = 0;
  /// The largest of the ranks' `value`s, on every rank (collective).
  virtual int max_over_ranks(int value) const = 0;
  /// Rank `root`'s `bytes` bytes at `data`, into `data` on every rank (collective; the ranks
  /// pass the same `bytes`).
  virtual void broadcast_bytes(void* data, std::int64_t bytes, int root) const = 0;
  /// Every rank's `values` (of the same length on every rank) on rank 0, in rank order; empty on
  /// the other ranks (collective).
  virtual std::vector<std::vector<double>> gather(const std::vector<double>& values) const = 0;
  /// Every rank's block `mine` (rank r's: the nodes [ranges[r], ranges[r + 1]) of the same MDP) as
  /// one whole Transitions on rank 0, with rank 0's identity (one rank: its block, moved); an
  /// empty one on the other ranks, whose block is freed when it returns (collective). Throws
  /// std::invalid_argument on a rank whose block is not its range.
  virtual Transitions gather_rows(Transitions mine, const std::vector<std::int64_t>& ranges) const = 0;
  /// Rank r's part [ranges[r], ranges[r + 1]) of rank 0's `whole` (one value per node; read on
  /// rank 0 alone), on every rank (collective).
  virtual std::vector<std::int32_t> scatter(const std::vector<std::int32_t>& whole,
                                            const std::vector<std::int64_t>& ranges) const = 0;
};

/// Thrown on every rank alike when the ranks agreed to stop: a rank was interrupted or failed during
/// the build, and every rank finished or stopped its own share (its finished nodes are in its
/// checkpoint) before they compared notes. Each rank then exits with `status` (130 interrupted,
/// 2 invalid input, 1 another error) and MPI ends normally: no rank is left waiting.
class AgreedStop : public std::runtime_error {
 public:
  AgreedStop(int status, const std::string& what) : std::runtime_error(what), status(status) {}
  int status;
};

/// The R + 1 boundaries of R contiguous node ranges of whole build chunks (kBuildChunkNodes),
/// as equal as possible (sizes differ by at most one chunk), covering [0, nodes): rank r builds
/// [b[r], b[r + 1]) (empty for the first ranks when there are fewer chunks than ranks).
/// Throws std::invalid_argument unless nodes >= 0 and ranks >= 1.
std::vector<std::int64_t> partition_nodes(std::int64_t nodes, int ranks);

/// Whether this process is rank 0 (or the only process: `group` null).
inline bool is_root(const ProcessGroup* group) { return group == nullptr || group->rank() == 0; }

}  // namespace cgopt
