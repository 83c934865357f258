#include "cgopt/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cgopt {

Terrain Terrain::flat(double period) { return from_knots({0.0}, {0.0}, period); }

Terrain Terrain::constant_slope(double angle, double period) {
  if (!std::isfinite(angle) || std::abs(angle) >= M_PI / 2)
    throw std::invalid_argument("terrain slope angle must be finite with |angle| < pi/2 rad");
  return from_knots({0.0}, {0.0}, period, std::tan(angle));
}

Terrain Terrain::from_knots(std::vector<double> xs, std::vector<double> hs, double period,
                            double grade, std::vector<Gap> gaps) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("terrain: " + what); };
  if (!std::isfinite(period) || period <= 0.0) fail("period must be finite and > 0");
  if (!std::isfinite(grade)) fail("grade must be finite");
  if (xs.empty()) fail("at least one knot is needed");
  if (xs.size() != hs.size()) fail("knot x and h arrays differ in length");
  if (xs.front() != 0.0) fail("the first knot must be at x = 0 (the profile is periodic)");
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!std::isfinite(xs[i]) || !std::isfinite(hs[i])) {
      std::ostringstream s;
      s << "knot " << i << " is not finite";
      fail(s.str());
    }
    if (xs[i] >= period) {
      std::ostringstream s;
      s << "knot " << i << " at x = " << xs[i] << " is not inside [0, period = " << period << ")";
      fail(s.str());
    }
    if (i > 0 && xs[i] <= xs[i - 1]) {
      std::ostringstream s;
      s << "knots must be strictly increasing: x[" << i << "] = " << xs[i] << " <= x[" << i - 1
        << "] = " << xs[i - 1];
      fail(s.str());
    }
  }
  std::sort(gaps.begin(), gaps.end(), [](const Gap& p, const Gap& q) { return p.start < q.start; });
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    const Gap& gp = gaps[i];
    if (!std::isfinite(gp.start) || !std::isfinite(gp.end) || gp.start < 0.0 ||
        gp.end > period || gp.end <= gp.start) {
      std::ostringstream s;
      s << "gap [" << gp.start << ", " << gp.end << ") must satisfy 0 <= start < end <= period";
      fail(s.str());
    }
    if (i > 0 && gp.start < gaps[i - 1].end) {
      std::ostringstream s;
      s << "gaps [" << gaps[i - 1].start << ", " << gaps[i - 1].end << ") and [" << gp.start
        << ", " << gp.end << ") overlap";
      fail(s.str());
    }
  }
  Terrain t;
  t.period_ = period;
  t.grade_ = grade;
  t.xs_ = std::move(xs);
  t.hs_ = std::move(hs);
  t.gaps_ = std::move(gaps);
  return t;
}

double Terrain::wrap(double x) const {
  double u = std::fmod(x, period_);
  if (u < 0.0) u += period_;
  if (u >= period_) u = 0.0;  // fmod rounding at the top edge
  return u;
}

std::size_t Terrain::segment(double u) const {
  auto it = std::upper_bound(xs_.begin(), xs_.end(), u);
  return static_cast<std::size_t>(it - xs_.begin()) - 1;
}

double Terrain::slope(double x) const {
  if (xs_.size() == 1) return grade_;
  const std::size_t i = segment(wrap(x));
  const bool last = i + 1 == xs_.size();
  const double x1 = last ? period_ : xs_[i + 1];
  const double h1 = last ? hs_[0] : hs_[i + 1];
  return (h1 - hs_[i]) / (x1 - xs_[i]) + grade_;
}

double Terrain::height(double x) const {
  if (xs_.size() == 1) return hs_[0] + grade_ * x;
  const double u = wrap(x);
  const std::size_t i = segment(u);
  const bool last = i + 1 == xs_.size();
  const double x1 = last ? period_ : xs_[i + 1];
  const double h1 = last ? hs_[0] : hs_[i + 1];
  return hs_[i] + (h1 - hs_[i]) * (u - xs_[i]) / (x1 - xs_[i]) + grade_ * x;
}

bool Terrain::in_gap(double x) const {
  if (gaps_.empty()) return false;
  const double u = wrap(x);
  auto it = std::upper_bound(gaps_.begin(), gaps_.end(), u,
                             [](double v, const Gap& gp) { return v < gp.start; });
  if (it == gaps_.begin()) return false;
  --it;
  return u < it->end;
}

}  // namespace cgopt
