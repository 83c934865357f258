#pragma once
// The processes of a run as a refinement stage sees them (pipeline_refined_mdp.cpp,
// pipeline_stochastic.cpp): one process, or the ranks of a distributed run, which share the
// refinement's steps (RankRowSharing) and so must agree on when it stops: an interruption
// anywhere stops every rank at the same point of the refinement. And what both stages say of
// their checkpoint.
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>

#include "cgopt/job/pipeline.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/parallel/process_group.hpp"
#include "cgopt/parallel/rank_row_sharing.hpp"

namespace cgopt::detail {

class RefinementRanks {
 public:
  explicit RefinementRanks(const RunOptions& opt) : opt_(opt) {
    if (opt.processes && opt.processes->size() > 1) sharing_.emplace(*opt.processes);
  }
  /// The steps' sharing over the ranks; null for one process.
  const RowSharing* sharing() const { return sharing_ ? &*sharing_ : nullptr; }
  /// Whether this is rank 0 (or the only process): it alone reports, saves and writes.
  bool root() const { return is_root(opt_.processes.get()); }
  /// Whether the run is interrupted here or, over ranks, on any rank (collective: every rank calls
  /// it at the same point).
  bool interrupted() const {
    const bool here = opt_.interrupted && opt_.interrupted();
    return sharing_ ? opt_.processes->max_over_ranks(here ? 1 : 0) != 0 : here;
  }
  /// Stops the run with `what` as interrupted (status 130), every rank alike.
  [[noreturn]] void stop_interrupted(const std::string& what) const {
    if (sharing_) throw AgreedStop(130, what);
    throw RunInterrupted(what);
  }

 private:
  const RunOptions& opt_;
  std::optional<RankRowSharing> sharing_;
};

/// A refinement stage's checkpoint, <dir>/refine.partial (refinement_checkpoint.hpp), read by every
/// rank and saved by rank 0, whose failed saves `log` is told of (verbosity > 0); say_found() then
/// tells it whether the refinement resumes.
template <class Checkpoint>
class StageCheckpoint : public RefinementCheckpointFile<Checkpoint> {
 public:
  StageCheckpoint(const std::filesystem::path& dir, std::string identity, const MeshSpec& spec, int columns,
                  const RunOptions& opt, const RefinementRanks& ranks, std::ostream& log)
      : RefinementCheckpointFile<Checkpoint>(
            (dir / "refine.partial").string(), std::move(identity), spec, columns, opt.checkpoint_interval,
            ranks.root(), ranks.sharing(), [&log, say = opt.verbosity > 0](const std::string& why) {
              if (say)
                log << "refine: warning: the checkpoint was not saved (" << why << "); going on without it\n";
            }) {
    if (opt.verbosity > 0 && !this->found().empty()) log << "refine: " << this->found() << "\n";
  }
};

}  // namespace cgopt::detail
