#pragma once
// Internal (namespace detail): building error messages from mixed parts; used by the terrain layer.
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

}  // namespace cgopt::detail
