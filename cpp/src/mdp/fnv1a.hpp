#pragma once
// FNV-1a, 64 bit, over a running byte stream: the checksum of transitions and checkpoint files.
// (Private to the mdp layer, cpp/src/mdp; not part of the public headers.)
#include <cstddef>
#include <cstdint>

namespace cgopt::detail {

struct Fnv1a {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
};

}  // namespace cgopt::detail
