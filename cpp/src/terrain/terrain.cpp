#include "cgopt/terrain/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cgopt/core/message.hpp"

namespace cgopt {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("terrain: " + what); }

using detail::cat;

/// The coordinate queries refuse NaN and infinities (a NaN would give a NaN height silently).
void require_finite(const char* query, double x) {
  if (!std::isfinite(x)) fail(cat(query, " needs a finite x [m], got ", x));
}

/// The knots, period and grade: finite, the first knot at 0, sorted, distinct, inside the period
/// (the last may sit at x = period to close the profile).
void check_knots(const std::vector<double>& xs, const std::vector<double>& hs, double period, double grade) {
  if (!std::isfinite(period) || period <= 0.0) fail(cat("period must be finite and > 0, got ", period));
  if (!std::isfinite(grade)) fail("grade must be finite");
  if (xs.empty()) fail("at least one knot is needed");
  if (xs.size() != hs.size())
    fail(cat("knot x and h arrays differ in length (", xs.size(), " and ", hs.size(), ")"));
  for (std::size_t i = 0; i < xs.size(); ++i)
    if (!std::isfinite(xs[i]) || !std::isfinite(hs[i]))
      fail(cat("knot ", i, " is not finite (x = ", xs[i], ", h = ", hs[i], ")"));
  if (xs.front() != 0.0)
    fail(cat("the first knot must be at x = 0 (the profile is periodic), got x = ", xs.front()));
  for (std::size_t i = 1; i < xs.size(); ++i) {
    if (xs[i] == xs[i - 1])
      fail(cat("duplicate knot: x[", i, "] = x[", i - 1, "] = ", xs[i],
               " (give a discontinuity as a step (x, jump))"));
    if (xs[i] < xs[i - 1])
      fail(cat("knots are not sorted by x: x[", i, "] = ", xs[i], " < x[", i - 1, "] = ", xs[i - 1]));
  }
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const bool closing = i + 1 == xs.size() && i > 0 && xs[i] == period;
    if (xs[i] >= period && !closing)
      fail(cat("knot ", i, " at x = ", xs[i], " is not inside [0, period = ", period,
               ") (only the last knot may sit at x = period, to close the profile)"));
  }
}

/// Sorts the steps by x and checks them: finite, inside the period, distinct, non-zero.
void sort_and_check_steps(std::vector<Step>& steps, double period) {
  std::sort(steps.begin(), steps.end(), [](const Step& p, const Step& q) { return p.x < q.x; });
  for (std::size_t j = 0; j < steps.size(); ++j) {
    const Step& st = steps[j];
    if (!std::isfinite(st.x) || !std::isfinite(st.jump))
      fail(cat("step (x = ", st.x, ", jump = ", st.jump, ") is not finite"));
    if (st.x < 0.0 || st.x >= period)
      fail(cat("step at x = ", st.x, " is not inside [0, period = ", period, ")"));
    if (st.jump == 0.0) fail(cat("step at x = ", st.x, " has a zero jump"));
    if (j > 0 && st.x == steps[j - 1].x) fail(cat("two steps at x = ", st.x, " (merge their jumps)"));
  }
}

/// A closing knot at x = period is checked against h(0^-) and dropped (the profile is periodic).
void drop_closing_knot(std::vector<double>& xs, std::vector<double>& hs, double period, double jump0) {
  // It gives h(period^-), which must meet h(0^-) = h_0 - jump at 0.
  if (xs.size() > 1 && xs.back() == period) {
    const double want = hs.front() - jump0;
    const double got = hs.back();
    const double tol = 1e-9 * std::max({1.0, std::abs(want), std::abs(got)});
    if (!(std::abs(got - want) <= tol))
      fail(cat("the profile does not close over the period: the knot at x = period has h = ", got,
               " but h(0^-) = h(0) - (step at 0) = ", want,
               " (periodic profiles must meet; put a net slope in the grade or a jump in a step)"));
    xs.pop_back();
    hs.pop_back();
  }
}

/// Sorts the gaps by start and checks them: finite, inside the period, not overlapping.
void sort_and_check_gaps(std::vector<Gap>& gaps, double period) {
  std::sort(gaps.begin(), gaps.end(), [](const Gap& p, const Gap& q) { return p.start < q.start; });
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    const Gap& gp = gaps[i];
    if (!std::isfinite(gp.start) || !std::isfinite(gp.end))
      fail(cat("gap [", gp.start, ", ", gp.end, ") is not finite"));
    if (gp.start < 0.0 || gp.end > period || gp.end <= gp.start)
      fail(cat("gap [", gp.start, ", ", gp.end, ") must satisfy 0 <= start < end <= period = ", period));
    if (i > 0 && gp.start < gaps[i - 1].end)
      fail(cat("gaps [", gaps[i - 1].start, ", ", gaps[i - 1].end, ") and [", gp.start, ", ", gp.end,
               ") overlap"));
  }
}

}  // namespace

Terrain Terrain::flat(double period) { return from_knots({0.0}, {0.0}, period); }

Terrain Terrain::constant_slope(double angle, double period) {
  if (!std::isfinite(angle) || std::abs(angle) >= M_PI / 2)
    throw std::invalid_argument("terrain slope angle must be finite with |angle| < pi/2 rad");
  return from_knots({0.0}, {0.0}, period, std::tan(angle));
}

Terrain Terrain::from_knots(std::vector<double> xs, std::vector<double> hs, double period, double grade,
                            std::vector<Gap> gaps, std::vector<Step> steps) {
  check_knots(xs, hs, period, grade);
  sort_and_check_steps(steps, period);
  const double jump0 = !steps.empty() && steps.front().x == 0.0 ? steps.front().jump : 0.0;
  drop_closing_knot(xs, hs, period, jump0);
  sort_and_check_gaps(gaps, period);

  Terrain t;
  t.period_ = period;
  t.grade_ = grade;
  t.xs_ = std::move(xs);
  t.hs_ = std::move(hs);
  t.gaps_ = std::move(gaps);
  t.steps_ = std::move(steps);
  t.build_pieces(jump0);
  t.check_bounds();
  t.index_pieces();
  return t;
}

void Terrain::build_pieces(double jump0) {
  // Linear pieces. Between knots i and i+1 (knot n is (period, h_0) with the jump at 0) the
  // profile leaves h_i, jumps at the steps strictly between, and arrives at h_{i+1} minus the jump
  // of a step sitting on knot i+1: one slope for the whole interval.
  const std::size_t n = xs_.size();
  bx_.clear();
  bv_.clear();
  bs_.clear();
  bj_.clear();
  step_x_.clear();
  step_piece_.clear();
  std::size_t j = 0;  // next step
  for (std::size_t i = 0; i < n; ++i) {
    const double x0 = xs_[i];
    const double x1 = i + 1 < n ? xs_[i + 1] : period_;
    const double h1 = i + 1 < n ? hs_[i + 1] : hs_[0];
    double on_x0 = 0.0;  // jump of a step on knot i (already in h_i)
    if (j < steps_.size() && steps_[j].x == x0) {
      on_x0 = steps_[j].jump;
      step_x_.push_back(x0);
      step_piece_.push_back(bx_.size());
      ++j;
    }
    std::size_t j_end = j;
    double inside = 0.0;
    while (j_end < steps_.size() && steps_[j_end].x < x1) inside += steps_[j_end++].jump;
    double on_x1 = 0.0;
    if (i + 1 < n) {
      if (j_end < steps_.size() && steps_[j_end].x == x1) on_x1 = steps_[j_end].jump;
    } else {
      on_x1 = jump0;
    }
    const double s = (h1 - on_x1 - inside - hs_[i]) / (x1 - x0);
    bx_.push_back(x0);
    bv_.push_back(hs_[i]);
    bs_.push_back(s);
    bj_.push_back(on_x0);
    double v = hs_[i];
    double b = x0;
    for (; j < j_end; ++j) {
      const Step& st = steps_[j];
      v += s * (st.x - b) + st.jump;
      b = st.x;
      step_x_.push_back(st.x);
      step_piece_.push_back(bx_.size());
      bx_.push_back(st.x);
      bv_.push_back(v);
      bs_.push_back(s);
      bj_.push_back(st.jump);
    }
  }
}

void Terrain::check_bounds() const {
  // Heights over a period must stay far inside the range of double, or height() overflows.
  double bound = std::abs(grade_) * period_;
  for (std::size_t k = 0; k < bx_.size(); ++k) {
    if (!std::isfinite(bv_[k]) || !std::isfinite(bs_[k]))
      fail(cat("the profile near x = ", bx_[k], " overflows (heights or slopes beyond the range of double)"));
    bound = std::max(bound, std::abs(bv_[k]) + std::abs(bs_[k]) * period_ + std::abs(grade_) * period_);
  }
  if (!(bound <= 1e300)) fail("the profile overflows: heights over one period must stay within 1e300 m");
}

void Terrain::index_pieces() {
  max_abs_slope_ = 0.0;
  for (double s : bs_) max_abs_slope_ = std::max(max_abs_slope_, std::abs(s + grade_));
  bucket_piece_.clear();
  if (bx_.size() <= 1) return;
  const std::size_t buckets = 2 * bx_.size();
  bucket_scale_ = static_cast<double>(buckets) / period_;
  bucket_piece_.resize(buckets);
  for (std::size_t b = 0; b < buckets; ++b) {
    const double x = static_cast<double>(b) / bucket_scale_;
    bucket_piece_[b] =
        static_cast<std::uint32_t>(std::upper_bound(bx_.begin(), bx_.end(), x) - bx_.begin() - 1);
  }
}

double Terrain::wrap(double x) const {
  require_finite("wrap", x);
  return reduce(x);
}

double Terrain::reduce(double x) const {
  if (x >= 0.0 && x < period_) return x;  // the common case, without fmod (same result)
  double u = std::fmod(x, period_);
  if (u < 0.0) u += period_;
  if (u >= period_) u = 0.0;  // fmod rounding at the top edge
  return u;
}

std::size_t Terrain::piece(double u) const {
  // The last k with b_k <= u (u in [0, period)). u lies in bucket b = floor(u * scale), up to
  // rounding: the pieces of buckets b-1 .. b+1 bracket it, and a binary search over those few
  // pieces gives the same answer as one over all of them (clustered knots cost O(log) still).
  // A NaN u fails every comparison and lands on the last piece, as a full binary search would.
  if (bucket_piece_.empty()) return 0;
  const double f = u * bucket_scale_;
  const std::size_t last = bucket_piece_.size() - 1;  // also for a NaN u (no cast of NaN)
  const std::size_t b = f < static_cast<double>(last) ? (f > 0.0 ? static_cast<std::size_t>(f) : 0) : last;
  const std::size_t k = bucket_piece_[b];  // usually the answer: two comparisons
  if (bx_[k] <= u && (k + 1 == bx_.size() || u < bx_[k + 1])) return k;
  const std::size_t lo = bucket_piece_[b > 0 ? b - 1 : 0];
  const std::size_t hi = b + 2 <= last ? bucket_piece_[b + 2] + 1 : bx_.size();
  const auto it = std::upper_bound(bx_.begin() + static_cast<std::ptrdiff_t>(lo),
                                   bx_.begin() + static_cast<std::ptrdiff_t>(hi), u);
  return static_cast<std::size_t>(it - bx_.begin()) - 1;
}

std::string Terrain::describe() const {
  std::ostringstream s;
  s.precision(17);
  s << "period=" << period_ << " grade=" << grade_ << " knots=";
  for (std::size_t i = 0; i < xs_.size(); ++i) s << (i ? "," : "") << xs_[i] << ":" << hs_[i];
  s << " gaps=";
  for (std::size_t i = 0; i < gaps_.size(); ++i) s << (i ? "," : "") << gaps_[i].start << ":" << gaps_[i].end;
  s << " steps=";
  for (std::size_t i = 0; i < steps_.size(); ++i) s << (i ? "," : "") << steps_[i].x << ":" << steps_[i].jump;
  return s.str();
}

double Terrain::slope(double x) const {
  require_finite("slope", x);
  if (bx_.size() == 1) return bs_[0] + grade_;
  return bs_[piece(reduce(x))] + grade_;
}

double Terrain::height(double x) const {
  require_finite("height", x);
  const double h = height_unchecked(x);
  if (!std::isfinite(h))
    fail(cat("the height at x = ", x, " m overflows (the grade times x is beyond double)"));
  return h;
}

double Terrain::height_unchecked(double x) const {
  if (bx_.size() == 1 && bs_[0] == 0.0) return bv_[0] + grade_ * x;
  const double u = reduce(x);
  const std::size_t k = piece(u);
  return bv_[k] + bs_[k] * (u - bx_[k]) + grade_ * x;
}

double Terrain::height_left(double x) const {
  require_finite("height_left", x);
  const double u = reduce(x);
  const std::size_t k = piece(u);
  if (u != bx_[k] || bj_[k] == 0.0) return bv_[k] + bs_[k] * (u - bx_[k]) + grade_ * x;
  return bv_[k] - bj_[k] + grade_ * x;
}

bool Terrain::in_gap(double x) const {
  require_finite("in_gap", x);
  if (gaps_.empty()) return false;
  const double u = reduce(x);
  auto it =
      std::upper_bound(gaps_.begin(), gaps_.end(), u, [](double v, const Gap& gp) { return v < gp.start; });
  if (it == gaps_.begin()) return false;
  --it;
  return u < it->end;
}

namespace {
/// Queries that walk period by period refuse spans whose output would exceed this many vertices
/// or gaps (they would take too long or too much memory).
constexpr double kMaxOutput = 1e8;
}  // namespace

std::vector<Gap> Terrain::gaps_between(double x_begin, double x_end) const {
  std::vector<Gap> out;
  require_finite("gaps_between", x_begin);
  require_finite("gaps_between", x_end);
  if (gaps_.empty() || !(x_end >= x_begin)) return out;
  if ((x_end - x_begin) / period_ * static_cast<double>(gaps_.size()) > kMaxOutput)
    fail(cat("gaps_between needs finite x and at most ", kMaxOutput, " gaps, got [", x_begin, ", ", x_end,
             "]"));
  const double u = reduce(x_begin);
  double base = x_begin - u;
  // The first gap that ends after u.
  std::size_t i = static_cast<std::size_t>(
      std::upper_bound(gaps_.begin(), gaps_.end(), u, [](double v, const Gap& gp) { return v < gp.end; }) -
      gaps_.begin());
  while (true) {
    if (i == gaps_.size()) {
      i = 0;
      base += period_;
    }
    const double a = base + gaps_[i].start;
    const double b = base + gaps_[i].end;
    if (a > x_end) break;
    if (std::min(b, x_end) > std::max(a, x_begin)) out.push_back({std::max(a, x_begin), std::min(b, x_end)});
    ++i;
  }
  return out;
}

Riser Terrain::riser(std::size_t j, double s_abs) const {
  Riser r;
  r.x = s_abs;
  r.jump = steps_[j].jump;
  r.right = bv_[step_piece_[j]] + grade_ * s_abs;
  r.left = r.right - r.jump;
  return r;
}

std::optional<Riser> Terrain::riser_near(double x, double tol) const {
  require_finite("riser_near", x);
  if (std::isnan(tol)) fail("riser_near needs a tolerance tol [m], got nan");
  if (step_x_.empty()) return std::nullopt;
  const double u = reduce(x);
  const std::size_t k = step_x_.size();
  const std::size_t j =
      static_cast<std::size_t>(std::lower_bound(step_x_.begin(), step_x_.end(), u) - step_x_.begin());
  // Signed offsets (step - u) of the neighbours on either side, periodically.
  const std::size_t ja = j < k ? j : 0;
  const double da = j < k ? step_x_[j] - u : step_x_[0] + period_ - u;
  const std::size_t jb = j > 0 ? j - 1 : k - 1;
  const double db = j > 0 ? step_x_[j - 1] - u : step_x_[k - 1] - period_ - u;
  const bool a_nearer = std::abs(da) <= std::abs(db);
  const double d = a_nearer ? da : db;
  if (!(std::abs(d) <= tol)) return std::nullopt;
  return riser(a_nearer ? ja : jb, x + d);
}

std::optional<Riser> Terrain::riser_between(double x_a, double x_b) const {
  require_finite("riser_between", x_a);
  require_finite("riser_between", x_b);
  if (step_x_.empty() || !(x_b >= x_a)) return std::nullopt;
  const double u = reduce(x_a);
  const double base = x_a - u;
  std::size_t j =
      static_cast<std::size_t>(std::upper_bound(step_x_.begin(), step_x_.end(), u) - step_x_.begin());
  double s = j < step_x_.size() ? base + step_x_[j] : base + period_ + step_x_[0];
  if (j == step_x_.size()) j = 0;
  if (!(s > x_a)) {  // rounding of base + x: take the next one
    s += j + 1 < step_x_.size() ? step_x_[j + 1] - step_x_[j] : period_ + step_x_[0] - step_x_[j];
    j = j + 1 < step_x_.size() ? j + 1 : 0;
  }
  if (s > x_b) return std::nullopt;
  return riser(j, s);
}

Polyline Terrain::outline(double x_begin, double x_end) const {
  if (!std::isfinite(x_begin) || !std::isfinite(x_end) || x_end < x_begin)
    fail(cat("outline needs finite x_begin <= x_end, got [", x_begin, ", ", x_end, "]"));
  if ((x_end - x_begin) / period_ * static_cast<double>(2 * bx_.size() + 1) > kMaxOutput)
    fail(cat("outline over [", x_begin, ", ", x_end, "] would have more than ", kMaxOutput, " vertices"));
  Polyline out;
  out.x.push_back(x_begin);
  out.h.push_back(height(x_begin));
  const double u0 = reduce(x_begin);
  double base = x_begin - u0;
  std::size_t k = piece(u0);
  while (true) {
    // The next breakpoint after piece k, in absolute x.
    const bool last = k + 1 == bx_.size();
    const double b = base + (last ? period_ : bx_[k + 1]);
    if (b > x_end) break;
    const std::size_t next = last ? 0 : k + 1;
    const double left = bv_[k] + bs_[k] * ((last ? period_ : bx_[k + 1]) - bx_[k]) + grade_ * b;
    if (b > x_begin) {
      out.x.push_back(b);
      out.h.push_back(left);
      if (bj_[next] != 0.0) {
        out.x.push_back(b);
        out.h.push_back(bv_[next] + grade_ * b);
      }
    }
    if (last) base += period_;
    k = next;
  }
  if (out.x.back() < x_end) {
    out.x.push_back(x_end);
    out.h.push_back(height(x_end));
  }
  return out;
}

Polyline Terrain::sample(double x_begin, double x_end, std::size_t n) const {
  if (!std::isfinite(x_begin) || !std::isfinite(x_end) || x_end < x_begin || n < 2 || n > 100000000)
    fail(cat("sample needs finite x_begin <= x_end and 2 <= n <= 1e8, got [", x_begin, ", ", x_end,
             "], n = ", n));
  Polyline out;
  out.x.resize(n);
  out.h.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = i + 1 == n ? x_end : x_begin + (x_end - x_begin) * static_cast<double>(i) / (n - 1);
    out.x[i] = x;
    out.h[i] = height(x);
  }
  return out;
}

Terrain Terrain::scaled_profile(double factor) const {
  if (!std::isfinite(factor)) fail(cat("profile scale factor must be finite, got ", factor));
  std::vector<double> hs = hs_;
  for (double& h : hs) h *= factor;
  std::vector<Step> steps;
  if (factor != 0.0)
    for (Step st : steps_) steps.push_back({st.x, st.jump * factor});
  return from_knots(xs_, std::move(hs), period_, grade_, gaps_, std::move(steps));
}

Terrain Terrain::with_gaps(const std::vector<Gap>& extra) const {
  std::vector<Gap> gaps = gaps_;
  gaps.insert(gaps.end(), extra.begin(), extra.end());
  return from_knots(xs_, hs_, period_, grade_, std::move(gaps), steps_);
}

Terrain Terrain::with_grade(double grade) const {
  return from_knots(xs_, hs_, period_, grade, gaps_, steps_);
}

}  // namespace cgopt
