#pragma once
/// @file
/// RowSharing (mdp/row_sharing.hpp) over the ranks of a distributed run: a refinement's steps
/// split into R contiguous slices as equal as possible (rank r steps [count r / R, count (r + 1) / R)),
/// each rank's slice then broadcast to every rank, so every rank holds the rows a one-process
/// refinement steps, bit for bit; rank 0 solves the refined MDP and broadcasts its solution. Ranks
/// that disagree (agree, or the nodes of an exchange) stop alike (AgreedStop, status 1).

#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/parallel/process_group.hpp"

namespace cgopt {

class RankRowSharing final : public RowSharing {
 public:
  explicit RankRowSharing(const ProcessGroup& group) : group_(group) {}
  std::pair<std::int64_t, std::int64_t> part(std::int64_t count) const override;
  void share(Landings& rows, std::int64_t first, std::int64_t count) const override;
  bool solves() const override { return group_.rank() == 0; }
  void share(Solution& solution) const override;
  void agree(std::uint64_t fingerprint, const std::string& what) const override;

 private:
  /// Rank r's slice of `count` items.
  std::pair<std::int64_t, std::int64_t> slice(std::int64_t count, int r) const;
  const ProcessGroup& group_;
};

}  // namespace cgopt
