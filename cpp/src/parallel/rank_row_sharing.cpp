#include "cgopt/parallel/rank_row_sharing.hpp"

#include <stdexcept>

namespace cgopt {
namespace {
/// Rank 0's `v` (its size first) in every rank's.
template <class T>
void broadcast_vector(const ProcessGroup& group, std::vector<T>& v) {
  auto n = static_cast<std::int64_t>(v.size());
  group.broadcast_bytes(&n, sizeof n, 0);
  v.resize(static_cast<std::size_t>(n));
  group.broadcast_bytes(v.data(), n * static_cast<std::int64_t>(sizeof(T)), 0);
}
}  // namespace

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
  // Ranks whose refinements went apart would send each other broadcasts of different sizes.
  std::uint64_t shape = 1469598103934665603ull;  // FNV-1a over whole words
  for (std::int64_t v : {first, count, static_cast<std::int64_t>(rows.num_columns)})
    shape = (shape ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
  agree(shape, "the rows to exchange (nodes " + std::to_string(first) + " + " + std::to_string(count) +
                   " on rank " + std::to_string(group_.rank()) + ")");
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

void RankRowSharing::share(Solution& s) const {
  broadcast_vector(group_, s.value);
  broadcast_vector(group_, s.policy);
  broadcast_vector(group_, s.residuals);
  std::int64_t counts[2] = {s.iterations, s.evaluation_steps};
  group_.broadcast_bytes(counts, sizeof counts, 0);
  s.iterations = static_cast<int>(counts[0]);
  s.evaluation_steps = counts[1];
  double numbers[2] = {s.converged ? 1.0 : 0.0, s.seconds};
  group_.broadcast_bytes(numbers, sizeof numbers, 0);
  s.converged = numbers[0] != 0.0;
  s.seconds = numbers[1];
}

void RankRowSharing::agree(std::uint64_t fingerprint, const std::string& what) const {
  std::uint64_t root = fingerprint;
  group_.broadcast_bytes(&root, sizeof root, 0);
  if (group_.max_over_ranks(root != fingerprint ? 1 : 0) != 0)
    throw AgreedStop(1, "the ranks disagree on " + what +
                            " (each rank computes it from the same rows: are the ranks running the same "
                            "cg_solve on machines of the same arithmetic?)");
}

}  // namespace cgopt
