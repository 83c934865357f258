#include "cgopt/parallel/rank_row_sharing.hpp"

#include <stdexcept>

namespace cgopt {

std::pair<std::int64_t, std::int64_t> RankRowSharing::slice(std::int64_t count, int r) const {
  const std::int64_t R = group_.size();
  return {count * r / R, count * (r + 1) / R};
}

std::pair<std::int64_t, std::int64_t> RankRowSharing::part(std::int64_t count) const {
  return slice(count, group_.rank());
}

void RankRowSharing::share(Landings& rows, std::int64_t first, std::int64_t count) const {
  if (first < 0 || count < 0 || first + count > rows.num_nodes)
    throw std::invalid_argument("RankRowSharing::share: the nodes [" + std::to_string(first) + ", " +
                                std::to_string(first + count) + ") are not all held (" +
                                std::to_string(rows.num_nodes) + " nodes)");
  const std::int64_t C = rows.num_columns;
  for (int r = 0; r < group_.size(); ++r) {
    const auto [b, e] = slice(count, r);
    const auto at = static_cast<std::size_t>((first + b) * C);
    const std::int64_t n = (e - b) * C;
    group_.broadcast_bytes(rows.point.data() + at, n * static_cast<std::int64_t>(sizeof(WalkerPoint)), r);
    group_.broadcast_bytes(rows.reward.data() + at, n * static_cast<std::int64_t>(sizeof(double)), r);
    group_.broadcast_bytes(rows.outcome.data() + at, n, r);
  }
}

void RankRowSharing::agree(std::uint64_t fingerprint, const std::string& what) const {
  std::uint64_t root = fingerprint;
  group_.broadcast_bytes(&root, sizeof root, 0);
  if (group_.max_over_ranks(root != fingerprint ? 1 : 0) != 0)
    throw AgreedStop(1, "the ranks disagree on " + what +
                            " (each rank computes it from the same rows; a rank on another machine type or "
                            "build of cg_solve?)");
}

}  // namespace cgopt
