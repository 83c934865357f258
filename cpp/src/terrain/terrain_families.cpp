#include "cgopt/terrain/terrain_families.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "cgopt/core/message.hpp"
#include "cgopt/core/units.hpp"

namespace cgopt {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("terrain family: " + what); }

using detail::cat;

void require(bool ok, const char* field, double value, const char* allowed) {
  if (!ok) fail(cat(field, " = ", value, " is not allowed: ", allowed));
}

/// A family makes about period / length knots, steps or gaps: at most this many, so that a tiny
/// length (or a huge period) is refused before it allocates the machine's memory.
constexpr double kMaxElements = 1e6;
void require_elements(const FamilySpec& s, const char* field, double length) {
  require(s.period / length <= kMaxElements, field, length,
          "at least period / 1e6 (a family makes at most a million knots, steps or gaps per period)");
}

/// std::mt19937_64 with portable transforms: uniform() has 53 random bits in [0, 1); normal() is
/// Box-Muller on two uniforms (one normal per pair: the sequence does not depend on call parity).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  /// Uniform integer in [lo, hi].
  int integer(int lo, int hi) {
    const int v = lo + static_cast<int>(uniform() * (hi - lo + 1));
    return std::min(v, hi);
  }

 private:
  std::mt19937_64 engine_;
};

std::size_t sample_count(const FamilySpec& s) {
  return std::max<std::size_t>(16, static_cast<std::size_t>(std::lround(s.period / s.sample_spacing)));
}

/// Values at x_i = i P / n of a periodic Gaussian random field with covariance
/// exp(-d^2 / (2 ell^2)) (up to scale): Fourier modes k = 1..K with normal coefficients of SD
/// exp(-(omega_k ell)^2 / 4), omega_k = 2 pi k / P, cut where that falls below 1e-4 or at Nyquist.
std::vector<double> gaussian_field(Rng& rng, double period, double ell, std::size_t n) {
  std::vector<double> h(n, 0.0);
  const std::size_t k_nyquist = n / 2;
  for (std::size_t k = 1; k < k_nyquist; ++k) {
    const double w = 2.0 * M_PI * static_cast<double>(k) / period;
    const double c = std::exp(-(w * ell) * (w * ell) / 4.0);
    if (c < 1e-4) break;
    const double a = c * rng.normal(), b = c * rng.normal();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = period * static_cast<double>(i) / static_cast<double>(n);
      h[i] += a * std::cos(w * x) + b * std::sin(w * x);
    }
  }
  return h;
}

std::vector<double> grid(double period, std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = period * static_cast<double>(i) / static_cast<double>(n);
  return x;
}

void check_sampling(const FamilySpec& s) {
  require(std::isfinite(s.sample_spacing) && s.sample_spacing > 0.0 && s.sample_spacing <= s.period / 16,
          "sample_spacing", s.sample_spacing, "in (0, period / 16] m");
  require_elements(s, "sample_spacing", s.sample_spacing);
}

Terrain flat_family(const FamilySpec& s) { return Terrain::flat(s.period); }

Terrain slope_family(const FamilySpec& s) {
  return Terrain::constant_slope(std::atan(s.scale * std::tan(s.grade_deg * kDeg)), s.period);
}

Terrain piecewise_slopes_family(const FamilySpec& s) {
  require(std::isfinite(s.segment_length) && s.segment_length > 0.0 && s.segment_length <= s.period / 4,
          "segment_length", s.segment_length, "in (0, period / 4] m");
  require_elements(s, "segment_length", s.segment_length);
  Rng rng(s.seed);
  std::vector<double> d;
  double total = 0.0;
  while (total < s.period) {
    d.push_back(s.segment_length * (0.5 + rng.uniform()));
    total += d.back();
  }
  for (double& v : d) v *= s.period / total;
  // Independent normal knot heights: the slopes between them are random and, the profile being
  // periodic, there is no net slope.
  std::vector<double> xs(d.size()), hs(d.size());
  double x = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    xs[i] = x;
    hs[i] = rng.normal();
    x += d[i];
  }
  return with_detrended_sd(Terrain::from_knots(xs, hs, s.period), s.scale * s.height_sd);
}

Terrain bumpy_grade_family(const FamilySpec& s) {
  check_sampling(s);
  Rng rng(s.seed);
  const std::size_t n = sample_count(s);
  const Terrain t =
      Terrain::from_knots(grid(s.period, n), gaussian_field(rng, s.period, s.correlation_length, n), s.period,
                          std::tan(s.grade_deg * kDeg));
  return with_detrended_sd(t, s.scale * s.height_sd);
}

Terrain rolling_bumps_family(const FamilySpec& s) {
  require(s.max_cycles >= s.min_cycles, "max_cycles", s.max_cycles, ">= min_cycles");
  require(s.waves >= 1 && s.waves <= s.max_cycles - s.min_cycles + 1, "waves", s.waves,
          "in [1, max_cycles - min_cycles + 1] (distinct cycle counts)");
  check_sampling(s);
  Rng rng(s.seed);
  std::vector<int> pool(static_cast<std::size_t>(s.max_cycles - s.min_cycles + 1));
  std::iota(pool.begin(), pool.end(), s.min_cycles);
  const std::size_t n = sample_count(s);
  require(static_cast<std::size_t>(2 * s.max_cycles) < n, "max_cycles", s.max_cycles,
          "< period / (2 sample_spacing): every wave needs several knots per cycle");
  const std::vector<double> xs = grid(s.period, n);
  std::vector<double> hs(n, 0.0);
  for (int w = 0; w < s.waves; ++w) {
    const int pick = rng.integer(w, static_cast<int>(pool.size()) - 1);  // partial Fisher-Yates
    std::swap(pool[static_cast<std::size_t>(w)], pool[static_cast<std::size_t>(pick)]);
    const double k = pool[static_cast<std::size_t>(w)];
    const double amplitude = 0.5 + 0.5 * rng.uniform();
    const double phase = 2.0 * M_PI * rng.uniform();
    for (std::size_t i = 0; i < n; ++i)
      hs[i] += amplitude * std::sin(2.0 * M_PI * k * xs[i] / s.period + phase);
  }
  return with_detrended_sd(Terrain::from_knots(xs, hs, s.period), s.scale * s.height_sd);
}

Terrain steps_family(const FamilySpec& s) {
  require(std::isfinite(s.tread) && s.tread > 0.0 && s.tread <= s.period / 4, "tread", s.tread,
          "in (0, period / 4] m");
  require_elements(s, "tread", s.tread);
  Rng rng(s.seed);
  std::vector<Step> steps;
  for (double x = s.tread * (0.5 + rng.uniform()); x < s.period; x += s.tread * (0.5 + rng.uniform()))
    steps.push_back({x, rng.normal()});
  double mean = 0.0;
  for (const Step& st : steps) mean += st.jump / static_cast<double>(steps.size());
  double var = 0.0;
  for (Step& st : steps) {
    st.jump -= mean;  // the jumps sum to zero: the profile closes without a slope
    var += st.jump * st.jump / static_cast<double>(steps.size());
  }
  const double target = s.scale * s.step_height;
  if (target == 0.0) return Terrain::flat(s.period);
  for (Step& st : steps) st.jump *= target / std::sqrt(var);
  return Terrain::from_knots({0.0}, {0.0}, s.period, 0.0, {}, std::move(steps));
}

Terrain stairs_family(const FamilySpec& s) {
  require(std::isfinite(s.tread) && s.tread > 0.0 && s.tread <= s.period / 8, "tread", s.tread,
          "in (0, period / 8] m");
  require_elements(s, "tread", s.tread);
  Rng rng(s.seed);
  std::vector<Step> steps;
  const double rise = s.scale * s.step_height;
  double pos = s.tread * (1.0 + rng.uniform());  // the first landing
  while (true) {
    const int m = rng.integer(1, s.flight);
    std::vector<double> up(static_cast<std::size_t>(m)), down(static_cast<std::size_t>(m));
    for (double& t : up) t = s.tread * (0.8 + 0.4 * rng.uniform());
    for (double& t : down) t = s.tread * (0.8 + 0.4 * rng.uniform());
    const double top = s.tread * (1.5 + 1.5 * rng.uniform());
    const double bottom = s.tread * (1.5 + 1.5 * rng.uniform());
    double need = top + bottom;
    for (int j = 0; j + 1 < m; ++j)
      need += up[static_cast<std::size_t>(j)] + down[static_cast<std::size_t>(j)];
    if (pos + need > s.period) break;
    for (int j = 0; j < m; ++j) {
      steps.push_back({pos, rise});
      pos += j + 1 < m ? up[static_cast<std::size_t>(j)] : top;
    }
    for (int j = 0; j < m; ++j) {
      steps.push_back({pos, -rise});
      pos += j + 1 < m ? down[static_cast<std::size_t>(j)] : bottom;
    }
  }
  if (steps.empty())
    fail(cat("no flight of stairs fits in the period ", s.period, " m with tread ", s.tread, " m"));
  if (rise == 0.0) return Terrain::flat(s.period);
  return Terrain::from_knots({0.0}, {0.0}, s.period, 0.0, {}, std::move(steps));
}

Terrain rough_family(const FamilySpec& s) {
  check_sampling(s);
  Rng rng(s.seed);
  const std::size_t n = sample_count(s);
  const Terrain t = Terrain::from_knots(grid(s.period, n),
                                        gaussian_field(rng, s.period, s.correlation_length, n), s.period);
  return with_detrended_sd(t, s.scale * s.height_sd);
}

}  // namespace

Terrain with_detrended_sd(const Terrain& t, double target, const StatsOptions& options) {
  const double sd = terrain_stats(t, options).detrended.sd;
  if (!(sd > 0.0)) fail("the generated profile is flat: cannot rescale it to an SD");
  return t.scaled_profile(target / sd);
}

std::string to_string(TerrainFamily family) { return enum_name(family); }

std::vector<std::string> terrain_family_names() { return enum_names<TerrainFamily>(); }

TerrainFamily terrain_family_from_string(const std::string& name) {
  try {
    return enum_from_name<TerrainFamily>(name);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("unknown terrain family '" + name +
                                "' (allowed: " + enum_names_joined<TerrainFamily>() + ")");
  }
}

Terrain make_terrain(TerrainFamily family, const FamilySpec& spec) {
  spec.validate();
  switch (family) {
    case TerrainFamily::kFlat:
      return flat_family(spec);
    case TerrainFamily::kSlope:
      return slope_family(spec);
    case TerrainFamily::kPiecewiseSlopes:
      return piecewise_slopes_family(spec);
    case TerrainFamily::kGaps:
      return add_random_gaps(Terrain::flat(spec.period), spec);
    case TerrainFamily::kBumpyGrade:
      return bumpy_grade_family(spec);
    case TerrainFamily::kRollingBumps:
      return rolling_bumps_family(spec);
    case TerrainFamily::kSteps:
      return steps_family(spec);
    case TerrainFamily::kStairs:
      return stairs_family(spec);
    case TerrainFamily::kRough:
      return rough_family(spec);
  }
  fail("unknown family");
}

Terrain make_terrain(const std::string& family, const FamilySpec& spec) {
  return make_terrain(terrain_family_from_string(family), spec);
}

Terrain add_random_gaps(const Terrain& base, const FamilySpec& s) {
  s.validate();
  if (base.period() != s.period)
    fail(cat("the gaps' period ", s.period, " differs from the terrain's ", base.period()));
  require(std::isfinite(s.gap_max) && s.gap_max >= s.gap_mean, "gap_max", s.gap_max, ">= gap_mean");
  require(std::isfinite(s.gap_end) && s.gap_end > s.gap_begin && s.gap_end <= s.period, "gap_end", s.gap_end,
          "in (gap_begin, period] m");
  const double region = s.gap_end - s.gap_begin;
  require_elements(s, "gap_spacing + gap_mean", s.gap_spacing + s.gap_mean);
  const auto n = static_cast<std::size_t>(std::floor(region / (s.gap_spacing + s.gap_mean)));
  const bool spread = s.gap_max > s.gap_mean;
  if (n < (spread ? 2u : 1u))
    fail(cat("the region [", s.gap_begin, ", ", s.gap_end, ") holds ", n, " gap(s) of mean width ",
             s.gap_mean, " m spaced ", s.gap_spacing, " m apart; ", spread ? 2 : 1,
             " are needed for the given mean and max widths"));
  Rng rng(s.seed);
  // Widths lo + (max - lo) u^k have mean `gap_mean`; an affine map then makes the sample mean and
  // maximum exactly gap_mean and gap_max.
  std::vector<double> w(n, s.gap_mean);
  if (spread) {
    const double lo = std::max(2.0 * s.gap_mean - s.gap_max, 0.25 * s.gap_mean);
    const double k = (s.gap_max - lo) / (s.gap_mean - lo) - 1.0;
    for (double& v : w) v = lo + (s.gap_max - lo) * std::pow(rng.uniform(), k);
    const double mean = std::accumulate(w.begin(), w.end(), 0.0) / static_cast<double>(n);
    const double top = *std::max_element(w.begin(), w.end());
    if (!(top - mean > 1e-12 * s.gap_max)) fail("could not draw gap widths (all equal)");
    for (double& v : w) v = s.gap_mean + (v - mean) * (s.gap_max - s.gap_mean) / (top - mean);
    const double least = *std::min_element(w.begin(), w.end());
    if (!(least > 0.0))
      fail(cat("gap widths with mean ", s.gap_mean, " m and max ", s.gap_max,
               " m came out non-positive for seed ", s.seed, "; choose a gap_max closer to the mean"));
  }
  std::vector<double> solid(n + 1);
  double weights = 0.0;
  for (double& v : solid) {
    v = 0.5 + rng.uniform();
    weights += v;
  }
  if (s.scale == 0.0) return base;
  double widths = 0.0;
  for (double& v : w) widths += (v *= s.scale);
  const double room = region - widths;
  if (!(room > 0.0))
    fail(cat("gaps of total width ", widths, " m do not fit in [", s.gap_begin, ", ", s.gap_end,
             ") at scale ", s.scale));
  std::vector<Gap> gaps;
  double x = s.gap_begin;
  for (std::size_t i = 0; i < n; ++i) {
    x += room * solid[i] / weights;
    gaps.push_back({x, x + w[i]});
    x += w[i];
  }
  gaps.back().end = std::min(gaps.back().end, s.gap_end);
  return base.with_gaps(gaps);
}

}  // namespace cgopt
