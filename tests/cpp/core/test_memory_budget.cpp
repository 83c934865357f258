// Allocations checked against the memory this process may use before they are made
// (memory_budget.hpp): the transitions of a mesh that needs terabytes are refused at once, naming
// what they need; under `ulimit -v` (RLIMIT_AS) the limit is named too.
#include <algorithm>
#include <fstream>
#include <new>
#include <string>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include "cgopt/core/memory_budget.hpp"
#include "cgopt/mdp/transitions.hpp"

using namespace cgopt;

namespace {
/// While alive, this process's address space is capped at `bytes` (RLIMIT_AS, `ulimit -v`).
class AddressSpaceLimit {
 public:
  explicit AddressSpaceLimit(rlim_t bytes) {
    getrlimit(RLIMIT_AS, &saved_);
    rlimit r = saved_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_AS, &r);
  }
  ~AddressSpaceLimit() { setrlimit(RLIMIT_AS, &saved_); }

 private:
  rlimit saved_{};
};

/// The address space this process holds now [bytes] (/proc/self/statm).
std::size_t address_space_bytes() {
  std::ifstream in("/proc/self/statm");
  std::size_t pages = 0;
  in >> pages;
  return pages * static_cast<std::size_t>(sysconf(_SC_PAGE_SIZE));
}

std::string out_of_memory(std::int64_t nodes, int actions) {
  Transitions T;
  try {
    T.resize(nodes, actions);
  } catch (const OutOfMemory& e) {
    EXPECT_TRUE(T.successor.empty());  // nothing was allocated
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MemoryBudget, TransitionsNeedingTerabytesAreRefusedBeforeAllocating) {
  // The largest mesh MeshSpec allows, with the default 21 actions: 2.2 TB.
  const std::string message = out_of_memory(kMaxNodes, 21);
  EXPECT_NE(message.find("the transitions of 2147483647 nodes x 21 actions (49 bytes per row) needs 2.21 TB "
                         "of memory; this process may use at most"),
            std::string::npos)
      << message;
  EXPECT_TRUE(memory_limit().bytes > 0.0);
}

TEST(MemoryBudget, TheAddressSpaceLimitIsNamedWhenItIsTheSmaller) {
  AddressSpaceLimit limit(rlim_t{1} << 30);  // 1 GB
  EXPECT_EQ(memory_limit().source, "RLIMIT_AS (ulimit -v)");
  const std::string message = out_of_memory(2000000, 21);  // 2.06 GB
  EXPECT_NE(
      message.find("needs 2.06 GB of memory; this process may use at most 1.07 GB (RLIMIT_AS (ulimit -v))"),
      std::string::npos)
      << message;
  // An estimate within the limit is allocated as before.
  Transitions T;
  T.resize(1000, 21);
  EXPECT_EQ(T.num_rows(), 21000);
}

TEST(MemoryBudget, AnAllocationThatFailsWithinTheLimitIsReportedWithItsSize) {
  // A limit at or above the estimate (400 MB) but below what the process already holds plus the
  // estimate: the check passes, the allocation fails, and its std::bad_alloc comes back named.
  const double held = static_cast<double>(address_space_bytes());
  ASSERT_GT(held, 0.0);
  const double estimate = Transitions::bytes_for(8163265, 1);  // 400 MB
  AddressSpaceLimit limit(static_cast<rlim_t>(std::max(held + 100e6, estimate + 1e6)));
  std::string message;
  Transitions T;
  try {
    T.resize(8163265, 1);
  } catch (const OutOfMemory& e) {
    message = e.what();
  } catch (const std::bad_alloc&) {
    message = "a bare std::bad_alloc";
  }
  EXPECT_NE(message.find("needs 400 MB of memory, which could not be allocated"), std::string::npos)
      << message;
  EXPECT_TRUE(T.successor.empty());
}
