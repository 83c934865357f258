#pragma once
/// @file
/// An advisory lock (flock) that a process holds on a file for as long as the FileLock lives, so
/// that two runs never write one run folder (or one transitions cache) at the same time. The lock
/// file holds the holder's PID and host ("pid 1234 on host"); it is left in place when the lock
/// is released (removing it would let two processes lock two different files of the same name).
/// The kernel releases the lock when its holder dies (kill -9 included): a stale lock file never
/// blocks a later run. flock works between processes of one machine, and over NFS where the
/// kernel maps it to POSIX locks (Linux >= 2.6.12).

#include <stdexcept>
#include <string>

namespace cgopt {

/// Another process holds the lock; the message names it (its PID, from the lock file).
class LockHeld : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FileLock {
 public:
  /// Takes the lock on `path` (created if missing) without waiting, and writes this process's PID
  /// into it. `what` names the locked thing in messages ("the run folder runs/x"). Throws LockHeld
  /// if another process (or another FileLock of this one) holds it, FileWriteError if the lock file
  /// cannot be created.
  FileLock(std::string path, const std::string& what);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace cgopt
