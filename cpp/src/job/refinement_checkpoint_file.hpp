#pragma once
// A refinement stage's checkpoint in its run folder, refine.partial (refinement_checkpoint.hpp):
// read and resumed if it is this refinement's, saved by rank 0 in a round once the round's new
// nodes are stepped (at most every checkpoint_interval) and when the run is interrupted, and
// removed once the results are written. Every rank reads it (the ranks share the run folder, as
// they do for the build's checkpoints) and they check that they resume the same one.
// Used by both refined stages: the MDP's (pipeline_refined_mdp.cpp) and the chain's
// (pipeline_stochastic.cpp).
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <system_error>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/row_sharing.hpp"

#include "refinement_ranks.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {

template <class Checkpoint>
class RefinementCheckpointFile {
 public:
  using State = decltype(Checkpoint::state);
  using Round = decltype(Checkpoint::round);

  /// Reads <dir>/refine.partial if it is a checkpoint of `identity` on `spec` with rows of
  /// `columns` columns, saying in `log` (verbosity > 0) whether it resumes or why not.
  RefinementCheckpointFile(const std::filesystem::path& dir, std::string identity, const MeshSpec& spec,
                           int columns, const RunOptions& opt, const RefinementRanks& ranks,
                           std::ostream& log)
      : path_((dir / "refine.partial").string()),
        identity_(std::move(identity)),
        interval_(opt.checkpoint_interval),
        ranks_(ranks),
        last_save_(std::chrono::steady_clock::now()) {
    std::string why;
    saved_ = read_refinement_checkpoint<Checkpoint>(path_, identity_, spec, columns, why);
    if (saved_ && opt.verbosity > 0)
      log << "refine: resuming from " << path_ << ": " << saved_->state.rounds.size() << " rounds done, "
          << saved_->state.mesh.num_nodes() << " nodes stepped\n";
    else if (!why.empty() && opt.verbosity > 0)
      log << "refine: " << path_ << " is " << why << ": not used, starting afresh\n";
    if (ranks.sharing())
      ranks.sharing()->agree(
          saved_ ? refinement_fingerprint(saved_->state.mesh, {}) ^
                       static_cast<std::uint64_t>(saved_->state.landings.num_rows())
                 : 0,
          "the refinement checkpoint to resume, " + path_ +
              " (the ranks must share the run folder; without it, every rank starts afresh)");
  }

  const std::string& path() const { return path_; }
  /// The checkpoint to resume (the refinement's `resume`: moved from), or null.
  Checkpoint* resume() { return saved_ ? &*saved_ : nullptr; }
  /// The refinement's `stepped` hook: saves at most every checkpoint_interval.
  std::function<void(const State&, const Round&)> stepped_hook() {
    return [this](const State& state, const Round& round) {
      if (seconds_since(last_save_) < interval_) return;
      save(state, round);
      last_save_ = std::chrono::steady_clock::now();
    };
  }
  /// Saves `state` with `round` in progress (rank 0 alone), if the disk has room for it.
  void save(const State& state, const Round& round) const {
    if (!ranks_.root()) return;
    require_free_space(std::filesystem::path(path_).parent_path().string(),
                       refinement_checkpoint_bytes(state, identity_.size()), "the refinement checkpoint");
    write_refinement_checkpoint(path_, identity_, state, round);
  }
  /// An interrupted refinement `r`: saves it, the round it stopped in (its new nodes stepped) as in
  /// progress, and stops every rank alike, naming what is saved.
  [[noreturn]] void save_and_stop(State& r) const {
    const Round in_progress = r.rounds.back();
    r.rounds.pop_back();
    save(r, in_progress);
    ranks_.stop_interrupted("interrupted during the refinement: its " + std::to_string(r.rounds.size()) +
                            " finished rounds and " + std::to_string(r.landings.num_rows()) +
                            " stepped rows are saved in " + path_ + "; running again resumes there");
  }
  /// Removes the file: the results are written, nothing is left to resume.
  void remove() const {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }

 private:
  std::string path_, identity_;
  double interval_;
  const RefinementRanks& ranks_;
  std::chrono::steady_clock::time_point last_save_;
  std::optional<Checkpoint> saved_;
};

}  // namespace cgopt::detail
