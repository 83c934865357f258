#include "cgopt/core/file_writes.hpp"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <utility>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include "cgopt/core/message.hpp"

namespace cgopt {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

std::string reason(int error) { return std::strerror(error); }

/// "<path>.tmp.<pid>.<8 hex digits>": the process id and a random number, so that no two writers
/// (processes, or calls of one process) share a temporary file.
std::string temporary_name(const std::string& path) {
  static std::atomic<unsigned> calls{0};
  thread_local std::mt19937 random{std::random_device{}()};
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "%08x", static_cast<unsigned>(random() ^ (calls++ * 2654435761u)));
  return path + ".tmp." + std::to_string(::getpid()) + "." + suffix;
}

/// Writes n bytes with as many write() calls as it takes; 0 or the errno of the failure.
int write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    const ssize_t k = ::write(fd, data, n);
    if (k < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (k == 0) return EIO;
    data += k;
    n -= static_cast<std::size_t>(k);
  }
  return 0;
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  std::error_code ec;
  if (fs::is_directory(path_, ec))
    throw FileWriteError("cannot write " + path_ + ": it is a folder (" + reason(EISDIR) + ")");
  for (int attempt = 0; attempt < 8 && fd_ < 0; ++attempt) {
    tmp_ = temporary_name(path_);
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) break;
  }
  if (fd_ < 0) throw FileWriteError("cannot create " + tmp_ + " (to write " + path_ + "): " + reason(errno));
  buffer_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (fd_ >= 0) ::close(fd_);
  ::unlink(tmp_.c_str());
}

void AtomicFile::fail(const std::string& action, int error) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  throw FileWriteError("cannot " + action + " " + path_ + ": " + reason(error) + " (the temporary file " +
                       tmp_ + " was removed)");
}

void AtomicFile::flush() {
  if (const int error = write_all(fd_, buffer_.data(), buffer_.size())) fail("write", error);
  buffer_.clear();
}

void AtomicFile::write(const void* data, std::size_t n) {
  if (fd_ < 0) throw FileWriteError("cannot write " + path_ + ": the file is already closed");
  const char* bytes = static_cast<const char*>(data);
  if (buffer_.size() + n > kBufferBytes) {
    flush();
    if (n >= kBufferBytes) {  // large arrays go straight to the file
      if (const int error = write_all(fd_, bytes, n)) fail("write", error);
      return;
    }
  }
  buffer_.append(bytes, n);
}

void AtomicFile::commit() {
  if (fd_ < 0) throw FileWriteError("cannot write " + path_ + ": the file is already closed");
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("write", errno);  // e.g. a network file system's delayed error
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail("rename " + tmp_ + " to", errno);
  committed_ = true;
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  AtomicFile f(path);
  f.write(bytes.data(), bytes.size());
  f.commit();
}

void append_or_undo(int fd, const std::string& path, const void* data, std::size_t n) {
  const off_t before = ::lseek(fd, 0, SEEK_END);
  if (before < 0) throw FileWriteError("cannot append to " + path + ": " + reason(errno));
  if (const int error = write_all(fd, static_cast<const char*>(data), n)) {
    const bool undone = ::ftruncate(fd, before) == 0;
    throw FileWriteError("cannot append to " + path + ": " + reason(error) +
                         (undone ? " (the partial record was removed)" : ""));
  }
}

std::int64_t free_bytes(const std::string& folder) {
  struct statvfs s {};
  if (::statvfs(folder.empty() ? "." : folder.c_str(), &s) != 0) return -1;
  return static_cast<std::int64_t>(s.f_bavail) * static_cast<std::int64_t>(s.f_frsize);
}

void require_free_space(const std::string& folder, std::uint64_t bytes, const std::string& what) {
  const std::int64_t free = free_bytes(folder);
  if (free < 0 || static_cast<std::uint64_t>(free) >= bytes) return;
  throw FileWriteError(what + " needs " + detail::byte_text(static_cast<double>(bytes)) + " on " +
                       (folder.empty() ? "." : folder) + ", but only " +
                       detail::byte_text(static_cast<double>(free)) + " are free there (" + reason(ENOSPC) +
                       "): free some space or choose another folder");
}

int remove_stale_temporaries(const std::string& folder, const std::string& prefix) {
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(folder.empty() ? "." : folder, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    // <name>.tmp.<pid>.<8 hex>
    const std::size_t tmp = name.rfind(".tmp.");
    if (tmp == std::string::npos) continue;
    const std::string tail = name.substr(tmp + 5);
    const std::size_t dot = tail.find('.');
    if (dot == std::string::npos || dot == 0 || tail.size() - dot - 1 != 8) continue;
    const std::string pid_text = tail.substr(0, dot), hex = tail.substr(dot + 1);
    if (pid_text.find_first_not_of("0123456789") != std::string::npos ||
        hex.find_first_not_of("0123456789abcdef") != std::string::npos || pid_text.size() > 9)
      continue;
    const auto pid = static_cast<pid_t>(std::stol(pid_text));
    if (pid <= 0 || ::kill(pid, 0) == 0 || errno != ESRCH) continue;  // still running (or not ours to know)
    std::error_code ignored;
    if (fs::remove(it->path(), ignored)) ++removed;
  }
  return removed;
}

}  // namespace cgopt
