#pragma once
/// @file
/// What the benchmark programs share: medians and JSON numbers.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace cgopt_bench {

/// Median of v (the mean of the two middle values for an even count); v must not be empty.
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// v as a JSON number with 6 significant digits ("null" if not finite).
inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace cgopt_bench
