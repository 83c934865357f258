#pragma once
/// @file
/// How the processes of a distributed run share a refinement's work (mdp_refinement.hpp,
/// chain_refinement.hpp). The rows of each round's new nodes, and of the box centres its scores
/// step, are shared out: each process steps its part of them, one contiguous slice, and then every
/// process holds them all. The refined MDP's solve runs on one process (a threaded Gauss-Seidel
/// sweep need not give two processes the same bits) and its solution is shared, unless a
/// distributed solve takes every process (MdpRefineParams::solve, which shares it itself); the chain's
/// analysis, which is deterministic, runs on every process. So every process marks and splits
/// from the same numbers, and the refinement checks that they agree: once a round
/// (refinement_fingerprint), and before each exchange of rows (share). No sharing (a null pointer,
/// the default): one process does everything. The implementation over the ranks of an MPI run is
/// the parallel layer's (parallel/rank_row_sharing.hpp).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/mdp/variable_mesh.hpp"

namespace cgopt {

class RowSharing {
 public:
  virtual ~RowSharing() = default;
  /// This process's slice [begin, end) of `count` items to step (the slices of the processes
  /// cover [0, count) in process order).
  virtual std::pair<std::int64_t, std::int64_t> part(std::int64_t count) const = 0;
  /// Once every process has stepped its slice, part(count), of the nodes [first, first + count)
  /// of `rows`: every process's slices in every process's `rows` (collective; the processes first
  /// check that they exchange the same nodes, as agree()).
  virtual void share(Landings& rows, std::int64_t first, std::int64_t count) const = 0;
  /// Whether this process runs the refined MDP's solve (one process does).
  virtual bool solves() const = 0;
  /// The solving process's `solution` in every process's (collective).
  virtual void share(Solution& solution) const = 0;
  /// Returns if every process passes the same `fingerprint`; else throws on every process alike,
  /// naming `what` (collective).
  virtual void agree(std::uint64_t fingerprint, const std::string& what) const = 0;
};

/// The rows of the nodes [first, end) that this process steps: all of them without `sharing`.
inline std::pair<std::int64_t, std::int64_t> my_rows(const RowSharing* sharing, std::int64_t first,
                                                     std::int64_t end) {
  if (!sharing) return {first, end};
  const auto [b, e] = sharing->part(end - first);
  return {first + b, first + e};
}

/// What a refinement's processes must agree on after a round: the tree (every split made, in
/// order: VariableMesh::splits) and `values`, bit for bit (FNV-1a, 64 bit).
std::uint64_t refinement_fingerprint(const VariableMesh& mesh, const std::vector<double>& values);

}  // namespace cgopt
