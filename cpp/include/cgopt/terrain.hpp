#pragma once
/// @file
/// The ground under the walker: a height profile that repeats every `period` metres, plus a
/// constant grade, plus bottomless no-go intervals (gaps).
///
///   h(x) = profile(x mod P) + grade * x
///
/// `profile` is piecewise linear through knots (x_i, h_i), 0 = x_0 < x_1 < ... < x_{n-1} < P, and
/// closes periodically (the segment after the last knot runs to (P, h_0)). The walker's dynamics
/// do not depend on absolute height, so a terrain with a grade is still periodic for the mesh:
/// the state seen from the stance toe repeats every P.
///
/// Cost: height() and slope() are O(log n) (binary search over the knots); in_gap() is O(log g)
/// over the gaps. Both sit inside the heel-strike root function.

#include <utility>
#include <vector>

namespace cgopt {

/// A half-open interval [start, end) of x, in one period's coordinates (0 <= start < end <= P).
struct Gap {
  double start = 0.0;
  double end = 0.0;
};

class Terrain {
 public:
  /// Flat ground at height 0.
  static Terrain flat(double period = 7.0);
  /// Constant slope: h(x) = x tan(angle). angle in rad; negative is downhill (walking is toward +x).
  static Terrain constant_slope(double angle, double period = 7.0);
  /// Periodic piecewise-linear profile through knots, plus grade (dh/dx) and gaps. Throws
  /// std::invalid_argument naming the problem for unsorted or duplicate knots, knots outside
  /// [0, period), NaN, a non-positive period, or gaps that overlap or leave the period.
  static Terrain from_knots(std::vector<double> xs, std::vector<double> hs, double period,
                            double grade = 0.0, std::vector<Gap> gaps = {});

  double period() const { return period_; }
  double grade() const { return grade_; }
  const std::vector<double>& knot_x() const { return xs_; }
  const std::vector<double>& knot_h() const { return hs_; }
  const std::vector<Gap>& gaps() const { return gaps_; }

  /// x reduced to [0, period).
  double wrap(double x) const;
  /// Ground height at x [m].
  double height(double x) const;
  /// dh/dx at x (right derivative at a knot).
  double slope(double x) const;
  /// Whether x lies in a no-go gap.
  bool in_gap(double x) const;

 private:
  Terrain() = default;
  /// Index i of the profile segment [x_i, x_{i+1}) holding the wrapped coordinate u.
  std::size_t segment(double u) const;

  double period_ = 7.0;
  double grade_ = 0.0;
  std::vector<double> xs_{0.0};
  std::vector<double> hs_{0.0};
  std::vector<Gap> gaps_;
};

}  // namespace cgopt
