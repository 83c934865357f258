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
/// the results are kept (remove()). A save that fails (a full disk, a read-only folder) does not
/// stop the refinement: `on_save_failure` is told why, and the refinement goes on without it, as
/// a transition build does. Over the processes of a distributed run (`sharing`), every process
/// reads the file (they share the run folder) and they check that they resume the same one; only
/// the process that `writes` (rank 0) saves.
template <class Checkpoint>
class RefinementCheckpointFile {
 public:
  using State = decltype(Checkpoint::state);
  using Round = decltype(Checkpoint::round);

  /// Reads `path` if it is a checkpoint of `identity` on `spec` with rows of `columns` columns
  /// (why_not_resumed() says why not, "" if there is no file).
  RefinementCheckpointFile(std::string path, std::string identity, const MeshSpec& spec, int columns,
                           double interval, bool writes = true, const RowSharing* sharing = nullptr,
                           std::function<void(const std::string&)> on_save_failure = {})
      : path_(std::move(path)),
        identity_(std::move(identity)),
        interval_(interval),
        writes_(writes),
        on_save_failure_(std::move(on_save_failure)),
        last_save_(std::chrono::steady_clock::now()) {
    saved_ = read_refinement_checkpoint<Checkpoint>(path_, identity_, spec, columns, why_);
    used_ = saved_.has_value();
    if (sharing) {
      std::uint64_t fingerprint = 0;  // no checkpoint
      if (saved_) {
        const State& s = saved_->state;
        fingerprint = refinement_fingerprint(s.mesh, s.landings.reward) ^
                      static_cast<std::uint64_t>(s.rounds.size() * 31 + s.centres.steps.num_nodes);
      }
      sharing->agree(fingerprint, "the refinement checkpoint to resume: the ranks read different files at " +
                                      path_ +
                                      " (run them on a folder they share, or remove it to start afresh)");
    }
  }
  RefinementCheckpointFile(const RefinementCheckpointFile&) = delete;  // stepped_hook() holds `this`
  RefinementCheckpointFile& operator=(const RefinementCheckpointFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& why_not_resumed() const { return why_; }
  /// What a log says of the file found: "resuming from ...: N rounds done, M nodes stepped", "...
  /// is <why>: not used, starting afresh", or "" (no file).
  std::string found() const {
    if (saved_)
      return "resuming from " + path_ + ": " + std::to_string(saved_->state.rounds.size()) +
             " rounds done, " + std::to_string(saved_->state.mesh.num_nodes()) + " nodes stepped";
    return why_.empty() ? "" : path_ + " is " + why_ + ": not used, starting afresh";
  }
  /// The checkpoint to resume (the refinement's `resume`: moved from by it), or null.
  Checkpoint* resume() { return saved_ ? &*saved_ : nullptr; }
  /// The refinement's `stepped` hook: saves at most every `interval` seconds.
  std::function<void(const State&, const Round&)> stepped_hook() {
    return [this](const State& state, const Round& round) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_save_).count() < interval_)
        return;
      try_save(state, round);
      last_save_ = std::chrono::steady_clock::now();
    };
  }
  /// An interrupted refinement `r`: saves it with the round it stopped in (its new nodes stepped,
  /// r's last record) as in progress, and returns the message that says what is kept.
  std::string save_interrupted(State& r) {
    const Round in_progress = r.rounds.back();
    r.rounds.pop_back();
    const std::string what = std::to_string(r.rounds.size()) + " finished rounds and " +
                             std::to_string(r.landings.num_rows()) + " stepped rows";
    if (!writes_) return "interrupted during the refinement: rank 0 saves its " + what + " in " + path_;
    if (const std::string failed = try_save(r, in_progress); !failed.empty())
      return "interrupted during the refinement: its " + what + " could not be saved (" + failed +
             "); running again starts afresh";
    return "interrupted during the refinement: its " + what + " are saved in " + path_ +
           "; running again resumes there";
  }
  /// Removes the file once the results are kept: if this run resumed from it or saved it, or
  /// (`any`) whatever it holds.
  void remove(bool any = false) const {
    if (!used_ && !any) return;
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }

 private:
  /// Saves `state` with `round` in progress (if this process writes), after checking that the disk
  /// has room for it; returns "" or why it failed (also told to on_save_failure).
  std::string try_save(const State& state, const Round& round) {
    if (!writes_) return "";
    try {
      const std::filesystem::path folder = std::filesystem::path(path_).parent_path();
      require_free_space(folder.empty() ? "." : folder.string(),
                         refinement_checkpoint_bytes(state, identity_.size()), "the refinement checkpoint");
      write_refinement_checkpoint(path_, identity_, state, round);
      used_ = true;
      return "";
    } catch (const FileWriteError& e) {  // no room, or the write failed
      if (on_save_failure_) on_save_failure_(e.what());
      return e.what();
    }
  }

  std::string path_, identity_, why_;
  double interval_;
  bool writes_;
  bool used_ = false;  ///< resumed from or saved by this run
  std::function<void(const std::string&)> on_save_failure_;
  std::chrono::steady_clock::time_point last_save_;
  std::optional<Checkpoint> saved_;
};

}  // namespace cgopt
