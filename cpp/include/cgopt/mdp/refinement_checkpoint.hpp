#pragma once
/// @file
/// The checkpoint of a refinement, of a deterministic MDP (refine_mdp, mdp_refinement.hpp) or of a
/// walker's stochastic chain (refine_walker_chain, chain_refinement.hpp): one file holding what
/// the refinement has stepped, so that an interrupted or killed refinement resumes in the round it
/// stopped in instead of starting over.
///
/// Layout (native byte order, as the build checkpoint's):
///   "CGOPTRFN", u32 format, u64 identity length, identity text,
///   i64 splits, then per split i32 box, i32 dim (the tree: VariableMesh::from_splits),
///   the landings and the centre steps, each: i32 columns, i64 nodes, then per row 4 x f64 point,
///   array by array f64 reward and u8 outcome; i64 boxes, then per box i64 centre node,
///   i64 rounds, then per finished round and for the round in progress its record: an MDP's
///   i64 nodes, leaves, rows simulated, rows re-weighted, marked, splits, centre steps, i32 solver
///   iterations, f64 seconds; a chain's i64 nodes, leaves, rows simulated, re-weighted and
///   renormalised, centre steps, splits, f64 MFPT at the start, MFPT of the QSD, estimated error,
///   seconds;
///   u64 FNV-1a checksum of every byte before it.
/// Which of the two a file holds is part of its identity (the caller's: the problem it refines).
/// It is written whole under a temporary name and renamed into place (file_writes.hpp), so it is
/// the last whole save or absent. Read back only if its identity is the refinement's (the
/// problem, the mesh, the criterion and its parameters, the solver) and every check passes.

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <system_error>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"

namespace cgopt {

/// Writes `state`'s tree, landings, centre steps and rounds and `round` (in progress) to `path`
/// atomically. Throws FileWriteError naming the file and the system's reason.
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedMdp& state, const MdpRefineRound& round);
void write_refinement_checkpoint(const std::string& path, const std::string& identity,
                                 const RefinedChain& state, const ChainRefineRound& round);

/// The file's size [bytes] for `state` and an identity of `identity_bytes` bytes.
std::uint64_t refinement_checkpoint_bytes(const RefinedMdp& state, std::size_t identity_bytes);
std::uint64_t refinement_checkpoint_bytes(const RefinedChain& state, std::size_t identity_bytes);

/// The checkpoint at `path` (MdpRefineCheckpoint or ChainRefineCheckpoint) if it is a whole
/// checkpoint of `identity` on a tree over `spec` with rows of `columns` columns; else nothing,
/// with `why` saying what was found ("" if there is no file; "of another configuration";
/// "damaged (...)": cut short, a checksum, shape or tree that does not hold).
template <class Checkpoint = MdpRefineCheckpoint>
std::optional<Checkpoint> read_refinement_checkpoint(const std::string& path, const std::string& identity,
                                                     const MeshSpec& spec, int columns, std::string& why);

/// A refinement's checkpoint file as a run uses it (cg_solve's refine.partial, the Python API's
/// `checkpoint`): read on construction and resumed if it is this refinement's (resume()), saved in
/// a round once the round's new nodes are stepped, at most every `interval` seconds
/// (stepped_hook()), and when the refinement is interrupted (save_interrupted()), and removed once
/// the results are kept (remove()). Over the processes of a distributed run (`sharing`), every
/// process reads the file (they share the run folder) and they check that they resume the same
/// one; only the process that `writes` (rank 0) saves.
template <class Checkpoint>
class RefinementCheckpointFile {
 public:
  using State = decltype(Checkpoint::state);
  using Round = decltype(Checkpoint::round);

  /// Reads `path` if it is a checkpoint of `identity` on `spec` with rows of `columns` columns
  /// (why_not_resumed() says why not, "" if there is no file).
  RefinementCheckpointFile(std::string path, std::string identity, const MeshSpec& spec, int columns,
                           double interval, bool writes = true, const RowSharing* sharing = nullptr)
      : path_(std::move(path)),
        identity_(std::move(identity)),
        interval_(interval),
        writes_(writes),
        last_save_(std::chrono::steady_clock::now()) {
    saved_ = read_refinement_checkpoint<Checkpoint>(path_, identity_, spec, columns, why_);
    if (sharing)
      sharing->agree(saved_ ? refinement_fingerprint(saved_->state.mesh, {}) ^
                                  static_cast<std::uint64_t>(saved_->state.landings.num_rows())
                            : 0,
                     "the refinement checkpoint to resume, " + path_ +
                         " (the ranks must share the run folder; without it, every rank starts afresh)");
  }

  const std::string& path() const { return path_; }
  const std::string& why_not_resumed() const { return why_; }
  /// The checkpoint to resume (the refinement's `resume`: moved from by it), or null.
  Checkpoint* resume() { return saved_ ? &*saved_ : nullptr; }
  /// The refinement's `stepped` hook: saves at most every `interval` seconds.
  std::function<void(const State&, const Round&)> stepped_hook() {
    return [this](const State& state, const Round& round) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_save_).count() < interval_)
        return;
      save(state, round);
      last_save_ = std::chrono::steady_clock::now();
    };
  }
  /// Saves `state` with `round` in progress (if this process writes), after checking that the disk
  /// has room for it (FileWriteError otherwise, as for any failed write).
  void save(const State& state, const Round& round) const {
    if (!writes_) return;
    const std::filesystem::path folder = std::filesystem::path(path_).parent_path();
    require_free_space(folder.empty() ? "." : folder.string(),
                       refinement_checkpoint_bytes(state, identity_.size()), "the refinement checkpoint");
    write_refinement_checkpoint(path_, identity_, state, round);
  }
  /// An interrupted refinement `r`: saves it with the round it stopped in (its new nodes stepped,
  /// r's last record) as in progress, and returns the message that says what is saved.
  std::string save_interrupted(State& r) const {
    const Round in_progress = r.rounds.back();
    r.rounds.pop_back();
    save(r, in_progress);
    return "interrupted during the refinement: its " + std::to_string(r.rounds.size()) +
           " finished rounds and " + std::to_string(r.landings.num_rows()) + " stepped rows are saved in " +
           path_ + "; running again resumes there";
  }
  /// Removes the file: the results are kept, nothing is left to resume.
  void remove() const {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }

 private:
  std::string path_, identity_, why_;
  double interval_;
  bool writes_;
  std::chrono::steady_clock::time_point last_save_;
  std::optional<Checkpoint> saved_;
};

}  // namespace cgopt
