#pragma once
/// @file
/// sin and cos of one angle together, inline, for the swing's right-hand side and event functions.
///
/// Why not std::sin / std::cos: a swing step evaluates about 350 sines and cosines, and glibc's
/// out-of-line sincos was a third of a step's time (perf, docs/benchmarks.md). No vectorised or
/// inline math library is packaged for Debian 12 (SLEEF, VDT), so this is the classic fdlibm scheme:
/// Cody-Waite reduction by pi/2 with a two-part pi/2 (exact head products for |k| < 2^20), then the
/// fdlibm kernel polynomials on [-pi/4, pi/4]. For |x| <= 1e5 the error is below
/// 2 max(|value|, 1/2) 2^-52 (tested against glibc in tests/cpp/test_fast_sincos.cpp; measured:
/// below 1.2e-16 absolute, 1.5 ulp relative on [-4 pi, 4 pi] away from the zeros of sin and cos,
/// where the relative error is large but no sum with O(1) terms can see it). sin(-0) is +0. Outside |x| <=
/// 1e5 (never reached by a walker's angles) or for non-finite x it falls back to the library.

#include <cmath>

namespace cgopt {

/// Always inlined: each call site is compiled with its own file's floating-point flags (the swing's
/// files contract multiply-adds, the rest do not), so no out-of-line copy is shared between them.
[[gnu::always_inline]] inline void fast_sincos(double x, double& s, double& c) {
  if (!(std::abs(x) <= 1e5)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // k = nearest integer to x / (pi/2): adding and subtracting 1.5 * 2^52 rounds to nearest under
  // the default rounding mode (|x * 2/pi| < 2^51), without a call to libm's nearbyint.
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kRoundShift = 6755399441055744.0;
  const double k = (x * kTwoOverPi + kRoundShift) - kRoundShift;
  // pi/2 as a 33-bit head (k * head is exact for |k| < 2^20) and its tail (fdlibm's pio2_1, pio2_1t).
  const double r = (x - k * 1.57079632673412561417e+00) - k * 6.07710050650619224932e-11;
  const double z = r * r, z2 = z * z, z4 = z2 * z2;
  // fdlibm __kernel_sin / __kernel_cos polynomials (minimax on [-pi/4, pi/4]), evaluated in
  // Estrin's scheme: a step's stages are a chain of dependent right-hand sides, so latency counts.
  const double ps = (-1.66666666666666324348e-01 + z * 8.33333333332248946124e-03) +
                    z2 * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +
                    z4 * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
  const double pc = (4.16666666666666019037e-02 + z * -1.38888888888741095749e-03) +
                    z2 * (2.48015872894767294178e-05 + z * -2.75573143513906633035e-07) +
                    z4 * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11);
  const double sr = r + (r * z) * ps;
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  const double cr = w + (((1.0 - w) - hz) + z2 * pc);  // fdlibm's compensated 1 - z/2 + z^2 pc
  switch (static_cast<long>(k) & 3) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

}  // namespace cgopt
