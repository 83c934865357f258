#pragma once
// Where a refinement (refine_mdp, refine_walker_chain) resumes from its checkpoint: the checks on
// it, the round it was saved in, and that round's counts, which the resumed round carries over.
// (Private to the mdp layer.)
#include <cstdint>
#include <stdexcept>

#include "cgopt/mdp/mesh.hpp"

namespace cgopt::detail {

template <class Checkpoint>
struct Resumption {
  using Round = decltype(Checkpoint::round);
  int round = -1;  ///< the round the checkpoint was saved in (its new nodes stepped); -1: none
  Round record{};  ///< that round's record as saved

  /// Of `resume` (null: start afresh), checked to be of `spec` with rows covering its tree
  /// (std::invalid_argument otherwise).
  Resumption(const Checkpoint* resume, const MeshSpec& spec) {
    if (!resume) return;
    if (resume->state.mesh.spec().describe() != spec.describe() ||
        resume->state.landings.num_nodes != resume->state.mesh.num_nodes())
      throw std::invalid_argument(
          "refine: the checkpoint to resume is of another mesh, or its rows do not cover its tree");
    round = static_cast<int>(resume->state.rounds.size());
    record = resume->round;
  }

  /// Starts round `r` number `round_number`, whose refinement holds `rows` stepped rows so far:
  /// the resumed round carries over what it had stepped and re-weighted before the save; any
  /// other round re-weights every row held. Returns whether it is the resumed round (saved already).
  bool start(Round& r, int round_number, std::int64_t rows) const {
    if (round_number != round) {
      r.rows_reweighted = rows;
      return false;
    }
    r.rows_simulated = record.rows_simulated;
    r.rows_reweighted = record.rows_reweighted;
    r.centre_steps = record.centre_steps;
    return true;
  }
};

}  // namespace cgopt::detail
