#pragma once
/// @file
/// How the processes of a distributed run share a refinement's steps (mdp_refinement.hpp,
/// chain_refinement.hpp): the rows of each round's new nodes, and of the box centres its scores
/// step. Each process steps its part of them, one contiguous slice, and then every process holds
/// them all; so every process goes on with the same rows, and the solve, the scores and the
/// splits that follow depend on nothing else: each process computes them alike, and the
/// refinement checks once a round that they agree (refinement_fingerprint). No sharing (a null
/// pointer, the default): one process steps every row. The implementation over the ranks of an
/// MPI run is the parallel layer's (parallel/rank_row_sharing.hpp).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/variable_mesh.hpp"

namespace cgopt {

class RowSharing {
 public:
  virtual ~RowSharing() = default;
  /// This process's slice [begin, end) of `count` items to step (the slices of the processes
  /// cover [0, count) in process order).
  virtual std::pair<std::int64_t, std::int64_t> part(std::int64_t count) const = 0;
  /// Once every process has stepped its slice, part(count), of the nodes [first, first + count)
  /// of `rows`: every process's slices in every process's `rows` (collective).
  virtual void share(Landings& rows, std::int64_t first, std::int64_t count) const = 0;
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

/// What a refinement's processes must agree on after a round: the tree (VariableMesh::describe,
/// which hashes every split) and `values`, bit for bit (FNV-1a, 64 bit).
std::uint64_t refinement_fingerprint(const VariableMesh& mesh, const std::vector<double>& values);

}  // namespace cgopt
