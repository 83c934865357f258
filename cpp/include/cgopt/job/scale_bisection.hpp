#pragma once
/// @file
/// The terrain scan's bisection on the terrain's scale (paper, Section III: each terrain "scaled
/// up until the value iteration failed to converge on a stable walking policy"), over any
/// predicate "the walker walks at this scale": cg_solve's `--stage scan` (run_scan, pipeline.hpp)
/// judges one trial of the configured controller; the paper's scan study its own criterion.
///
/// 1. Scale 0 is probed first; if the walker falls there the answer is 0, and 0 is the first
///    failing scale.
/// 2. Then `max_scale`; if the walker walks there the answer is `max_scale`, with no failing scale
///    (with `grow`: the upper end is doubled while the walker walks there, up to kScanGrowLimit,
///    so that terrains walkable beyond max_scale are bracketed).
/// 3. Else `iterations` halvings of the bracket [last walking, first failing]: the midpoint
///    replaces the end whose verdict it shares; the answer is the lower end, the first failing
///    scale the upper one.

#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace cgopt {

/// The largest upper end the bracket grows to (grow = true).
inline constexpr double kScanGrowLimit = 16.0;

struct ScaleBracket {
  double largest_walking = 0.0;                 ///< the answer
  std::optional<double> first_failing;          ///< none if the walker walks at the largest scale probed
  std::vector<std::pair<double, bool>> probes;  ///< (scale, walks) in probe order
};

/// The bisection above; `walks` is called once per probe, in order. Throws std::invalid_argument
/// for max_scale <= 0 or iterations < 0; what `walks` throws propagates.
ScaleBracket bisect_scale(const std::function<bool(double)>& walks, double max_scale, int iterations,
                          bool grow = false);

}  // namespace cgopt
