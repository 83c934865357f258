#include "cgopt/terrain/terrain_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cgopt/core/units.hpp"

namespace cgopt {
namespace {

/// Exact integrals of a piecewise-linear function, piece by piece, relative to a reference value
/// (to keep h^2 sums well conditioned on a long grade).
struct Accumulator {
  double ref = std::numeric_limits<double>::quiet_NaN();
  double length = 0.0, s1 = 0.0, s2 = 0.0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();

  void add(double d, double v0, double v1) {
    if (std::isnan(ref)) ref = v0;
    const double a = v0 - ref, b = v1 - ref;
    length += d;
    s1 += d * (a + b) / 2.0;
    s2 += d * (a * a + a * b + b * b) / 3.0;
    lo = std::min({lo, v0, v1});
    hi = std::max({hi, v0, v1});
  }
  HeightStats result() const {
    HeightStats h;
    const double m = s1 / length;
    h.mean = ref + m;
    h.sd = std::sqrt(std::max(0.0, s2 / length - m * m));
    h.min = lo;
    h.max = hi;
    h.max_to_min = hi - lo;
    return h;
  }
};

std::vector<Gap> merged(std::vector<Gap> v) {
  std::sort(v.begin(), v.end(), [](const Gap& p, const Gap& q) { return p.start < q.start; });
  std::vector<Gap> out;
  for (const Gap& g : v) {
    if (!out.empty() && g.start <= out.back().end)
      out.back().end = std::max(out.back().end, g.end);
    else
      out.push_back(g);
  }
  return out;
}

}  // namespace

TerrainStats terrain_stats(const Terrain& terrain, const StatsOptions& options) {
  const double a = options.begin;
  const double b = options.end ? *options.end : a + terrain.period();
  if (!std::isfinite(a) || !std::isfinite(b) || !(b > a)) {
    std::ostringstream s;
    s << "terrain stats: the interval [" << a << ", " << b << ") must be finite and non-empty";
    throw std::invalid_argument(s.str());
  }
  std::vector<Gap> excluded;
  if (options.exclude_gaps) excluded = terrain.gaps_between(a, b);
  if (!options.exclude.empty()) {
    Terrain mask = Terrain::flat(terrain.period());
    try {
      mask = mask.with_gaps(options.exclude);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("terrain stats: bad exclude interval: ") + e.what());
    }
    const std::vector<Gap> more = mask.gaps_between(a, b);
    excluded.insert(excluded.end(), more.begin(), more.end());
  }
  excluded = merged(std::move(excluded));

  const Polyline line = terrain.outline(a, b);
  const double grade = terrain.grade();
  Accumulator raw, flat;
  std::size_t k = 0;
  for (std::size_t i = 0; i + 1 < line.x.size(); ++i) {
    const double p = line.x[i], q = line.x[i + 1];
    if (!(q > p)) continue;  // the riser of a step
    const double hp = line.h[i], hq = line.h[i + 1];
    auto at = [&](double x) { return hp + (hq - hp) * (x - p) / (q - p); };
    double cur = p;
    while (cur < q) {
      while (k < excluded.size() && excluded[k].end <= cur) ++k;
      if (k < excluded.size() && excluded[k].start <= cur) {
        cur = std::min(excluded[k].end, q);
        continue;
      }
      const double next = k < excluded.size() ? std::min(excluded[k].start, q) : q;
      const double v0 = cur == p ? hp : at(cur);
      const double v1 = next == q ? hq : at(next);
      raw.add(next - cur, v0, v1);
      flat.add(next - cur, v0 - grade * cur, v1 - grade * next);
      cur = next;
    }
  }
  if (!(raw.length > 0.0))
    throw std::invalid_argument("terrain stats: the exclusions leave nothing to measure");

  TerrainStats st;
  st.length = raw.length;
  st.net_slope = grade;
  st.net_slope_deg = std::atan(grade) / kDeg;
  st.height = raw.result();
  st.detrended = flat.result();
  const std::vector<Gap>& gaps = terrain.gaps();
  st.gap_count = gaps.size();
  if (!gaps.empty()) {
    double sum = 0.0;
    st.gap_min = std::numeric_limits<double>::infinity();
    for (const Gap& g : gaps) {
      sum += g.width();
      st.gap_min = std::min(st.gap_min, g.width());
      st.gap_max = std::max(st.gap_max, g.width());
    }
    st.gap_mean = sum / static_cast<double>(gaps.size());
    st.gap_fraction = sum / terrain.period();
  }
  return st;
}

FootholdStats foothold_stats(const Terrain& terrain, const std::vector<double>& footholds) {
  if (footholds.size() < 2)
    throw std::invalid_argument("foothold stats: at least two footholds (one step) are needed");
  for (std::size_t i = 0; i < footholds.size(); ++i)
    if (!std::isfinite(footholds[i])) {
      std::ostringstream s;
      s << "foothold stats: foothold " << i << " is not finite";
      throw std::invalid_argument(s.str());
    }
  FootholdStats f;
  f.steps = footholds.size() - 1;
  const double n = static_cast<double>(f.steps);
  double sh = 0.0, sh2 = 0.0, sl = 0.0, sl2 = 0.0;
  for (std::size_t i = 0; i < f.steps; ++i) {
    const double dh = terrain.height(footholds[i + 1]) - terrain.height(footholds[i]);
    const double dl = footholds[i + 1] - footholds[i];
    sh += dh;
    sl += dl;
  }
  f.step_height_mean = sh / n;
  f.step_length_mean = sl / n;
  for (std::size_t i = 0; i < f.steps; ++i) {
    const double dh = terrain.height(footholds[i + 1]) - terrain.height(footholds[i]) - f.step_height_mean;
    const double dl = footholds[i + 1] - footholds[i] - f.step_length_mean;
    sh2 += dh * dh;
    sl2 += dl * dl;
  }
  f.step_height_sd = std::sqrt(sh2 / n);
  f.step_length_sd = std::sqrt(sl2 / n);
  return f;
}

}  // namespace cgopt
