#pragma once
/// @file
/// The checkpoint of a transition build: an append-only file of completed nodes' rows, so that an
/// interrupted build (Ctrl-C, kill -9, a crash) resumes where it stopped instead of starting over.
///
/// Layout (native byte order, as Transitions files):
///   header   "CGOPTCKP", u32 format, u64 identity length, identity text, i64 nodes, i32 actions,
///            u64 FNV-1a checksum of the header bytes before it
///   records  any number, in any order: u32 record tag, i64 first node, i64 node count, then the
///            rows of those nodes array by array (successor 5 x i32, weight 5 x f32, reward f64,
///            outcome u8 per row), then the u64 FNV-1a checksum of the record's bytes before it
/// The header is written under a temporary name and renamed into place; each record is appended
/// and flushed with one write, so a process killed at any moment leaves at worst a partial last
/// record. Opening reads records in order up to the first truncated or corrupted one (bad tag,
/// range, checksum, or rows that fail Transitions::validate()); that record and everything after
/// it are discarded (the file is cut back to the last good record) and their nodes are built
/// again. A checkpoint whose header is unreadable, or whose identity or shape differs from the
/// build's, is replaced by a new one: a checkpoint is never used for another configuration.
/// Records protect against the process dying, not against power loss (no fsync).

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/mdp/transitions.hpp"

namespace cgopt {

class BuildCheckpoint {
 public:
  /// Opens (or creates) the checkpoint at `path` for the transitions T, whose identity and shape
  /// must already be set. The rows of every valid record (of the nodes of T's block) are copied
  /// into T and their nodes set to 1 in `done` (resized to T.num_nodes). `message` says what was found (one
  /// line, for the log). Throws TransitionsFileError if the file cannot be created or written.
  BuildCheckpoint(std::string path, Transitions& T, std::vector<std::uint8_t>& done, std::string& message);
  ~BuildCheckpoint();
  BuildCheckpoint(const BuildCheckpoint&) = delete;
  BuildCheckpoint& operator=(const BuildCheckpoint&) = delete;

  /// Appends the rows of nodes [first, first + count) of T as one record with one write. Throws
  /// TransitionsFileError naming the system's reason ("No space left on device"); the file is then
  /// cut back to its last whole record.
  void append(const Transitions& T, std::int64_t first, std::int64_t count);
  /// Closes and deletes the file (after the build's result is safely stored).
  void remove();

  const std::string& path() const { return path_; }
  /// The length [bytes] of a checkpoint holding every node of `nodes` x `actions` rows in records
  /// of `record_nodes` nodes, whose identity text has `identity_bytes` bytes.
  static std::uint64_t bytes_for(std::int64_t nodes, int actions, std::int64_t record_nodes,
                                 std::size_t identity_bytes);
  std::int64_t records_written() const { return records_written_; }

 private:
  std::string path_;
  int fd_ = -1;  // open for appending
  std::int64_t records_written_ = 0;
};

}  // namespace cgopt
