#pragma once
/// @file
/// Unit conversions used across the project.

#include <cmath>

namespace cgopt {

/// One degree in radians.
constexpr double kDeg = M_PI / 180.0;

}  // namespace cgopt
