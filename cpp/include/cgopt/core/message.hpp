#pragma once
// Internal (namespace detail): building error messages from mixed parts; used by the terrain layer.
#include <cstdio>
#include <sstream>
#include <string>

namespace cgopt::detail {

/// The parts streamed one after another (numbers with 12 significant digits).
template <class... Parts>
std::string cat(const Parts&... parts) {
  std::ostringstream s;
  s.precision(12);
  (s << ... << parts);
  return s.str();
}

/// A byte count for messages, in decimal units with three significant digits: "512 B", "10.5 MB",
/// "2.2 TB".
inline std::string byte_text(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 999.5 && u < 6) {
    bytes /= 1000.0;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.3g %s", bytes, units[u]);
  return buf;
}

}  // namespace cgopt::detail
