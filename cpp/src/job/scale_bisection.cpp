#include "cgopt/job/scale_bisection.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cgopt {

ScaleBracket bisect_scale(const std::function<bool(double)>& walks, double max_scale, int iterations,
                          bool grow) {
  if (!(std::isfinite(max_scale) && max_scale > 0.0))
    throw std::invalid_argument("bisect_scale: max_scale must be finite and > 0, got " +
                                std::to_string(max_scale));
  if (iterations < 0)
    throw std::invalid_argument("bisect_scale: iterations must be >= 0, got " + std::to_string(iterations));
  ScaleBracket b;
  const auto probe = [&](double scale) {
    const bool ok = walks(scale);
    b.probes.emplace_back(scale, ok);
    return ok;
  };
  if (!probe(0.0)) {
    b.first_failing = 0.0;
    return b;
  }
  double lo = 0.0, hi = max_scale;
  while (probe(hi)) {
    if (!grow || 2.0 * hi > kScanGrowLimit) {
      b.largest_walking = hi;
      return b;
    }
    lo = hi;
    hi *= 2.0;
  }
  for (int i = 0; i < iterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    (probe(mid) ? lo : hi) = mid;
  }
  b.largest_walking = lo;
  b.first_failing = hi;
  return b;
}

}  // namespace cgopt
