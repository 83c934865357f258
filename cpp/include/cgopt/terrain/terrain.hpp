#pragma once
/// @file
/// The ground under the walker: a height profile that repeats every `period` metres, plus a
/// constant grade, plus bottomless no-go intervals (gaps) and discontinuities (steps).
///
///   h(x) = profile(x mod P) + grade * x
///
/// `profile` is piecewise linear through knots (x_i, h_i), 0 = x_0 < x_1 < ... < x_{n-1} < P, and
/// jumps by `jump` at each step (s_j, jump_j), 0 <= s_j < P: it is right-continuous, so at a step
/// h(s_j) is the height after the jump and the left limit h(s_j^-) = h(s_j) - jump_j. A knot's
/// h_i is the ground height at x_i (after the jump when a step sits on the knot). Between two knots
/// the profile is linear except for the jumps of the steps strictly between them. The profile
/// closes periodically: the piece after the last knot runs to h(P^-) = h_0 - (the jump at x = 0, if
/// any), so that h(P^-) = h(0^-). A knot at exactly x = P may be passed to check that closure: it
/// must equal h(P^-), else the profile "does not close" and is refused; it is not stored.
///
/// The walker's dynamics do not depend on absolute height, so a terrain with a grade is still
/// periodic for the mesh: the state seen from the stance toe repeats every P.
///
/// Cost (n knots + steps, g gaps, k steps):
///   wrap() O(1); height(), height_left(), slope() O(1) on evenly spread knots (a bucket table
///   over the merged knot/step breakpoints, then two comparisons; a binary search bracketed by
///   the neighbouring buckets where knots cluster); in_gap() O(log g);
///   riser_near() and riser_between() O(log k). These sit inside the heel-strike root function
///   and do not allocate (measured: 5-40 ns for height(), docs/terrain.md).
///   gaps_between(), outline() and sample() allocate their output: O(output + log n).
///   Construction is O(n log n).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cgopt {

/// The paper's terrains repeat every 7 m (its mesh's X1m range): every default period.
inline constexpr double kPaperPeriod = 7.0;

/// A half-open interval [start, end) of x, in one period's coordinates (0 <= start < end <= P).
struct Gap {
  double start = 0.0;
  double end = 0.0;
  double width() const { return end - start; }
};

/// A discontinuity of the profile at x (one period's coordinates, 0 <= x < P): the height jumps by
/// `jump` [m] (> 0: a step up when walking toward +x) and is right-continuous there.
struct Step {
  double x = 0.0;
  double jump = 0.0;
};

/// A step's riser at an absolute position: the vertical face between `lower` and `upper`.
struct Riser {
  double x = 0.0;      ///< absolute x of the discontinuity [m]
  double jump = 0.0;   ///< height after minus height before [m]
  double left = 0.0;   ///< h(x^-), absolute [m]
  double right = 0.0;  ///< h(x), absolute [m]
  double lower() const { return left < right ? left : right; }
  double upper() const { return left < right ? right : left; }
};

/// Exact vertices of the profile over an interval (a step gives two vertices at the same x).
struct Polyline {
  std::vector<double> x;  ///< [m], non-decreasing
  std::vector<double> h;  ///< [m]
};

class Terrain {
 public:
  /// Flat ground at height 0.
  static Terrain flat(double period = kPaperPeriod);
  /// Constant slope: h(x) = x tan(angle). angle in rad; negative is downhill (walking is toward
  /// +x).
  static Terrain constant_slope(double angle, double period = kPaperPeriod);
  /// Periodic piecewise-linear profile through knots, plus grade (dh/dx), gaps and steps. Gaps
  /// and steps may come in any order (they are sorted). Throws std::invalid_argument naming the
  /// problem for: a non-positive or non-finite period; NaN or infinite values; knot arrays of
  /// different lengths; no knot at x = 0; unsorted or duplicate knots; knots outside [0, period)
  /// (except a closing knot at x = period, see the file comment); a profile that does not close;
  /// gaps that are empty, overlap or leave [0, period]; steps outside [0, period), two steps at one
  /// x, or a zero jump.
  static Terrain from_knots(std::vector<double> xs, std::vector<double> hs, double period, double grade = 0.0,
                            std::vector<Gap> gaps = {}, std::vector<Step> steps = {});

  double period() const { return period_; }
  double grade() const { return grade_; }
  /// Knots of the profile in [0, period) (heights exclude the grade).
  const std::vector<double>& knot_x() const { return xs_; }
  const std::vector<double>& knot_h() const { return hs_; }
  /// Gaps sorted by start, one period's coordinates.
  const std::vector<Gap>& gaps() const { return gaps_; }
  /// Steps sorted by x, one period's coordinates.
  const std::vector<Step>& steps() const { return steps_; }

  // The queries below take absolute x [m] and throw std::invalid_argument for a NaN or infinite
  // x (and a height that overflows), never returning NaN silently.

  /// Canonical text of the terrain (period, grade, knots, gaps, steps; 17 digits): the identity a
  /// transitions file records of it.
  std::string describe() const;
  /// x reduced to [0, period).
  double wrap(double x) const;
  /// Ground height at x [m] (right-continuous at a step).
  double height(double x) const;
  /// height(x) without the checks, for the integrators' event functions (the swing's hot loop):
  /// they see a non-finite x only on the way to an integrator failure, and then get NaN back (a
  /// throw would cross CVODE's C code). Same value as height(x) for every finite x.
  double height_unchecked(double x) const;
  /// Left limit h(x^-) [m]: differs from height(x) only exactly at a step.
  double height_left(double x) const;
  /// dh/dx at x (right derivative at a knot or step).
  double slope(double x) const;
  /// The largest |dh/dx| anywhere (grade included; risers, which are vertical, excluded): bounds
  /// how fast a clearance above the ground can change (the integrators' graze checks).
  double max_abs_slope() const { return max_abs_slope_; }
  /// Whether x lies in a no-go gap.
  bool in_gap(double x) const;
  /// The gaps meeting [x_begin, x_end], in absolute x, clipped to it, in order. O(log g + output).
  std::vector<Gap> gaps_between(double x_begin, double x_end) const;

  /// The step whose riser is nearest to x if it lies within `tol` [m] of x (periodic distance).
  std::optional<Riser> riser_near(double x, double tol) const;
  /// The first step's riser at absolute s with x_a < s <= x_b, if any (x_a <= x_b).
  std::optional<Riser> riser_between(double x_a, double x_b) const;

  /// Exact vertices of h over [x_begin, x_end] (absolute x, grade included): the ends, every knot
  /// and, at each step, its left limit then its right value.
  Polyline outline(double x_begin, double x_end) const;
  /// One period [0, period] as exact vertices: outline(0, period).
  Polyline one_period() const { return outline(0.0, period_); }
  /// h at n evenly spaced x in [x_begin, x_end] (both included; n >= 2).
  Polyline sample(double x_begin, double x_end, std::size_t n) const;

  /// A copy whose profile heights and step jumps are multiplied by `factor` (grade and gaps kept):
  /// rescales the detrended profile.
  Terrain scaled_profile(double factor) const;
  /// A copy with these gaps added to the existing ones (validated as in from_knots).
  Terrain with_gaps(const std::vector<Gap>& extra) const;
  /// A copy with another grade.
  Terrain with_grade(double grade) const;

 private:
  Terrain() = default;
  /// wrap() without the check.
  double reduce(double x) const;
  /// Index k of the linear piece [b_k, b_{k+1}) holding the wrapped coordinate u.
  std::size_t piece(double u) const;
  /// Riser of step j placed at absolute x = s_abs.
  Riser riser(std::size_t j, double s_abs) const;

  double period_ = kPaperPeriod;
  double grade_ = 0.0;
  std::vector<double> xs_{0.0};
  std::vector<double> hs_{0.0};
  std::vector<Gap> gaps_;
  std::vector<Step> steps_;
  // Derived: linear pieces between the merged breakpoints (knots and steps), b_0 = 0.
  std::vector<double> bx_{0.0};          ///< breakpoint x
  std::vector<double> bv_{0.0};          ///< profile value just right of the breakpoint
  std::vector<double> bs_{0.0};          ///< slope of the piece starting there (without the grade)
  std::vector<double> bj_{0.0};          ///< jump of the step at the breakpoint (0: a knot only)
  std::vector<double> step_x_;           ///< steps_[j].x, for binary search
  std::vector<std::size_t> step_piece_;  ///< breakpoint index of step j
  // Bucketed piece lookup: the piece holding x = b * period / buckets narrows the search to a few
  // pieces (a binary search over all 700 knots was a tenth of a rough terrain's transition build).
  std::vector<std::uint32_t> bucket_piece_;
  double bucket_scale_ = 0.0;   ///< buckets / period
  double max_abs_slope_ = 0.0;  ///< max |bs_k + grade|
  /// The derived pieces from the knots, steps and the jump of a step at x = 0 (from_knots).
  void build_pieces(double jump0);
  /// Throws if heights over one period leave the range of double.
  void check_bounds() const;
  void index_pieces();
};

}  // namespace cgopt
