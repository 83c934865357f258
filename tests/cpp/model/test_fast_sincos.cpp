// fast_sincos against glibc's sin and cos: error below 2 max(|value|, 1/2) 2^-52 everywhere a
// walker's angles go; exact fallbacks outside; the quadrant boundaries handled.
// Compiled with the same floating-point flags as the swing's files that use it (CMakeLists.txt).
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "fast_sincos.hpp"

using cgopt::fast_sincos;

namespace {
constexpr double kUlp1 = std::numeric_limits<double>::epsilon();  // 2^-52

/// Error in units of max(|true value|, 1/2) * 2^-52: relative where the value is large, absolute
/// (1.1e-16 per unit) near a zero of sin or cos, which is all a sum with O(1) terms keeps.
double error_units(double got, double want) {
  const double unit = std::max(std::abs(want), 0.5) * kUlp1;
  return std::abs(got - want) / unit;
}
}  // namespace

/// The largest error_units of sin and cos over n angles drawn uniformly from [-bound, bound].
static double worst_error(double bound, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(-bound, bound);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = angle(rng);
    double s, c;
    fast_sincos(x, s, c);
    worst = std::max({worst, error_units(s, std::sin(x)), error_units(c, std::cos(x))});
  }
  return worst;
}

TEST(FastSincos, ErrorBelowTwoEpsilonOverTheWalkersRange) {
  EXPECT_LE(worst_error(4.0 * M_PI, 2'000'000, 7), 2.0);
}

TEST(FastSincos, ErrorBelowTwoEpsilonUpToTheFallback) { EXPECT_LE(worst_error(1e5, 200'000, 11), 2.0); }

TEST(FastSincos, QuadrantBoundariesAndSmallArguments) {
  for (int k = -8; k <= 8; ++k) {
    for (double d : {-1e-9, -1e-15, 0.0, 1e-15, 1e-9}) {
      const double x = k * M_PI / 4 + d;
      double s, c;
      fast_sincos(x, s, c);
      EXPECT_LE(error_units(s, std::sin(x)), 2.0) << x;
      EXPECT_LE(error_units(c, std::cos(x)), 2.0) << x;
    }
  }
  double s, c;
  fast_sincos(1e-300, s, c);
  EXPECT_EQ(s, 1e-300);
  EXPECT_EQ(c, 1.0);
  fast_sincos(-0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
}

TEST(FastSincos, FallsBackToLibmForHugeAndNonFiniteArguments) {
  for (double x : {1e6, -3.7e12, 1e300}) {
    double s, c;
    fast_sincos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
  double s, c;
  fast_sincos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  fast_sincos(std::numeric_limits<double>::infinity(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}
