#pragma once
/// @file
/// Elapsed wall-clock time, for the timings of run folders and progress reports.

#include <chrono>

namespace cgopt::detail {

/// Seconds of steady-clock time since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace cgopt::detail
