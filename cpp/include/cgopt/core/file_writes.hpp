#pragma once
/// @file
/// Writing files so that a failure is named and leaves nothing behind.
///
/// A file is replaced atomically: its bytes go to a temporary file beside it, named uniquely for
/// this process and call ("<path>.tmp.<pid>.<8 hex digits>", so two processes writing the same
/// file never share one), which is renamed onto `path` once every byte is written and the file
/// closed; `path` is whole or absent (or still the old file) at every moment. A write that fails
/// (a full disk, a quota, a file size limit, a folder that cannot be written) removes the
/// temporary file and throws FileWriteError with the file's name and the system's reason
/// (strerror: "No space left on device"). A temporary file left by a process that was killed
/// (kill -9 during a save) is removed by remove_stale_temporaries.
///
/// Before a write whose size is known, require_free_space says whether the file system can hold
/// it, with how much is needed and how much is free.

#include <cstdint>
#include <stdexcept>
#include <string>

namespace cgopt {

/// A write, rename or free-space check that failed; the message names the file and the reason.
class FileWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file written through a temporary file and a rename (see the file comment).
class AtomicFile {
 public:
  /// Creates the temporary file beside `path`; throws FileWriteError (e.g. the folder is missing,
  /// read-only, or `path` is a folder).
  explicit AtomicFile(std::string path);
  /// Removes the temporary file unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Appends n bytes (buffered); throws FileWriteError (the temporary file is removed).
  void write(const void* data, std::size_t n);
  /// Writes what is buffered, closes the file and renames it onto path(); throws FileWriteError
  /// (the temporary file is removed).
  void commit();

  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return tmp_; }

 private:
  void flush();
  [[noreturn]] void fail(const std::string& action, int error);

  std::string path_, tmp_;
  int fd_ = -1;
  std::string buffer_;
  bool committed_ = false;
};

/// Writes `bytes` to `path` atomically (AtomicFile). Throws FileWriteError.
void write_file_atomically(const std::string& path, const std::string& bytes);

/// Appends n bytes at the end of the open file `fd` (named `path` in messages) with as many
/// write() calls as it takes. On failure the file is cut back to its length before the call (no
/// partial record is left) and FileWriteError names the reason.
void append_or_undo(int fd, const std::string& path, const void* data, std::size_t n);

/// Bytes free for this user on the file system holding `folder` (statvfs; -1 if unknown).
std::int64_t free_bytes(const std::string& folder);

/// Throws FileWriteError("<what> needs <N> MB on <folder>, <M> MB are free") unless the file
/// system of `folder` has at least `bytes` free for this user (nothing is checked where the free
/// space is unknown).
void require_free_space(const std::string& folder, std::uint64_t bytes, const std::string& what);

/// Removes the temporary files "<name>.tmp.<pid>.<hex>" in `folder` (only those of names starting
/// with `prefix`, if given) whose process <pid> no longer runs on this machine (killed during a
/// write); returns how many were removed. Call it only where no process of another machine writes.
int remove_stale_temporaries(const std::string& folder, const std::string& prefix = "");

}  // namespace cgopt
