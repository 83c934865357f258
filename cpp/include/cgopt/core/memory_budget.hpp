#pragma once
/// @file
/// Refusing a large allocation that cannot fit before it is made, saying how much it needs.
///
/// The limit is the smaller of this machine's physical memory and the process's address-space and
/// data-segment limits (RLIMIT_AS, RLIMIT_DATA: `ulimit -v`, `ulimit -d`). An estimate above it
/// throws OutOfMemory at once instead of a bare std::bad_alloc minutes later (or the kernel's
/// out-of-memory killer); one below it may still fail when other processes hold the memory, and
/// then the allocation's std::bad_alloc is rethrown as OutOfMemory with the same message.

#include <cstdint>
#include <new>
#include <string>
#include <utility>

namespace cgopt {

/// An allocation too large for this process; what() names what needed how much, and the limit.
/// A std::bad_alloc, so Python sees MemoryError.
class OutOfMemory : public std::bad_alloc {
 public:
  explicit OutOfMemory(std::string message) : message_(std::move(message)) {}
  const char* what() const noexcept override { return message_.c_str(); }

 private:
  std::string message_;
};

/// The most memory this process may allocate [bytes] (the file comment), and what sets it
/// ("physical memory", "RLIMIT_AS (ulimit -v)" or "RLIMIT_DATA (ulimit -d)").
struct MemoryLimit {
  double bytes = 0.0;
  std::string source;
};
MemoryLimit memory_limit();

/// "<what> needs <N> of memory; this process may use at most <limit> (<source>)", the message of
/// OutOfMemory (for an estimate within the limit: that the allocation failed all the same).
std::string out_of_memory_message(double bytes, const std::string& what);

/// Throws OutOfMemory unless `bytes` fit within memory_limit(). `what` names the allocation
/// ("the transitions of 2147483647 nodes x 21 actions").
void require_memory(double bytes, const std::string& what);

}  // namespace cgopt
