#include "cgopt/core/memory_budget.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include "cgopt/core/message.hpp"

namespace cgopt {

MemoryLimit memory_limit() {
  MemoryLimit m;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  m.bytes = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 1e300;
  m.source = "physical memory";
  const std::pair<int, const char*> limits[] = {{RLIMIT_AS, "RLIMIT_AS (ulimit -v)"},
                                                {RLIMIT_DATA, "RLIMIT_DATA (ulimit -d)"}};
  for (const auto& [resource, name] : limits) {
    rlimit r{};
    if (::getrlimit(resource, &r) == 0 && r.rlim_cur != RLIM_INFINITY &&
        static_cast<double>(r.rlim_cur) < m.bytes) {
      m.bytes = static_cast<double>(r.rlim_cur);
      m.source = name;
    }
  }
  return m;
}

std::string out_of_memory_message(double bytes, const std::string& what) {
  const MemoryLimit m = memory_limit();
  const std::string limit = detail::byte_text(m.bytes) + " (" + m.source + ")";
  if (bytes <= m.bytes)
    return what + " needs " + detail::byte_text(bytes) +
           " of memory, which could not be allocated (other processes hold the rest of at most " + limit +
           ")";
  return what + " needs " + detail::byte_text(bytes) + " of memory; this process may use at most " + limit;
}

void require_memory(double bytes, const std::string& what) {
  if (!(bytes <= memory_limit().bytes)) throw OutOfMemory(out_of_memory_message(bytes, what));
}

}  // namespace cgopt
