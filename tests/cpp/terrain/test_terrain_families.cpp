// Terrain statistics (against independent computations), the seeded families and the paper's
// presets (their statistics against the numbers printed in the paper).
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/terrain/terrain_families.hpp"
#include "cgopt/terrain/terrain_presets.hpp"
#include "cgopt/terrain/terrain_stats.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {
constexpr double kCm = 0.01;

/// Mean, SD, min and max of h over [a, b) by dense midpoint sampling, skipping `skip`(x).
struct Sampled {
  double mean = 0, sd = 0, min = 1e300, max = -1e300;
};
Sampled sample_stats(const std::function<double(double)>& h, double a, double b,
                     const std::function<bool(double)>& skip, int n = 400000) {
  Sampled s;
  double sum = 0, sum2 = 0;
  int used = 0;
  const double dx = (b - a) / n;
  for (int i = 0; i < n; ++i) {
    const double x = a + (i + 0.5) * dx;
    if (skip(x)) continue;
    const double v = h(x);
    sum += v;
    sum2 += v * v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
    ++used;
  }
  s.mean = sum / used;
  s.sd = std::sqrt(std::max(0.0, sum2 / used - s.mean * s.mean));
  return s;
}

Terrain test_terrain() {
  return Terrain::from_knots({0.0, 1.0, 2.5, 4.0, 5.5}, {0.0, 0.05, -0.02, 0.03, 0.01}, 7.0, -0.05,
                             {{3.0, 3.2}, {6.0, 6.5}}, {{2.5, 0.04}, {4.7, -0.06}});
}

bool same_terrain(const Terrain& a, const Terrain& b) {
  if (a.knot_x() != b.knot_x() || a.knot_h() != b.knot_h() || a.grade() != b.grade()) return false;
  if (a.steps().size() != b.steps().size() || a.gaps().size() != b.gaps().size()) return false;
  for (std::size_t i = 0; i < a.steps().size(); ++i)
    if (a.steps()[i].x != b.steps()[i].x || a.steps()[i].jump != b.steps()[i].jump) return false;
  for (std::size_t i = 0; i < a.gaps().size(); ++i)
    if (a.gaps()[i].start != b.gaps()[i].start || a.gaps()[i].end != b.gaps()[i].end) return false;
  return true;
}

std::string error_of(const std::function<void()>& f) { return test_support::invalid_argument_message(f); }
}  // namespace

// ------------------------------------------------------------------------------------------------
// Statistics

TEST(TerrainStats, HeightStatisticsAgreeWithDenseSampling) {
  const Terrain t = test_terrain();
  const TerrainStats st = terrain_stats(t);  // one period, gaps left out
  const Sampled raw =
      sample_stats([&](double x) { return t.height(x); }, 0.0, 7.0, [&](double x) { return t.in_gap(x); });
  const Sampled flat = sample_stats([&](double x) { return t.height(x) - t.grade() * x; }, 0.0, 7.0,
                                    [&](double x) { return t.in_gap(x); });
  EXPECT_NEAR(st.length, 7.0 - 0.2 - 0.5, 1e-12);
  EXPECT_NEAR(st.height.mean, raw.mean, 1e-6);
  EXPECT_NEAR(st.height.sd, raw.sd, 1e-6);
  EXPECT_NEAR(st.height.min, raw.min, 1e-5);
  EXPECT_NEAR(st.height.max, raw.max, 1e-5);
  EXPECT_NEAR(st.detrended.sd, flat.sd, 1e-6);
  EXPECT_NEAR(st.detrended.max_to_min, flat.max - flat.min, 1e-5);
  EXPECT_NEAR(st.net_slope, -0.05, 0.0);
  EXPECT_NEAR(st.net_slope_deg, std::atan(-0.05) / kDeg, 1e-12);
}

TEST(TerrainStats, IntervalsAndExclusionsAreHonoured) {
  const Terrain t = test_terrain();
  StatsOptions o;
  o.begin = -3.0;
  o.end = 12.0;
  o.exclude = {{1.0, 2.0}};
  o.exclude_gaps = true;
  const TerrainStats st = terrain_stats(t, o);
  auto skip = [&](double x) {
    const double u = t.wrap(x);
    return t.in_gap(x) || (u >= 1.0 && u < 2.0);
  };
  const Sampled s = sample_stats([&](double x) { return t.height(x) - t.grade() * x; }, -3.0, 12.0, skip);
  EXPECT_NEAR(st.detrended.sd, s.sd, 1e-6);
  EXPECT_NEAR(st.detrended.mean, s.mean, 1e-6);
  // The excluded stretch and the gaps, three times (parts of periods -1, 0, 1).
  EXPECT_NEAR(st.length, 15.0 - (2 * 1.0 + 0.2 * 2 + 0.5 * 2), 1e-9);
  o.exclude_gaps = false;
  EXPECT_GT(terrain_stats(t, o).length, st.length);
  o.exclude = {{0.0, 7.0}};
  EXPECT_NE(error_of([&] { terrain_stats(t, o); }).find("nothing to measure"), std::string::npos);
  o.exclude = {};
  o.end = -3.0;
  EXPECT_NE(error_of([&] { terrain_stats(t, o); }).find("non-empty"), std::string::npos);
}

TEST(TerrainStats, DetrendingRemovesExactlyTheGrade) {
  const Terrain t = test_terrain();
  const TerrainStats with = terrain_stats(t);
  const TerrainStats without = terrain_stats(t.with_grade(0.0));
  EXPECT_NEAR(with.detrended.sd, without.height.sd, 1e-14);
  EXPECT_NEAR(with.detrended.max_to_min, without.height.max_to_min, 1e-14);
  EXPECT_GT(with.height.max_to_min, without.height.max_to_min);
}

TEST(TerrainStats, GapWidths) {
  const Terrain t = Terrain::flat().with_gaps({{1.0, 1.1}, {2.0, 2.3}, {4.0, 4.2}});
  const TerrainStats st = terrain_stats(t);
  EXPECT_EQ(st.gap_count, 3u);
  EXPECT_NEAR(st.gap_mean, 0.2, 1e-12);
  EXPECT_NEAR(st.gap_max, 0.3, 1e-12);
  EXPECT_NEAR(st.gap_min, 0.1, 1e-12);
  EXPECT_NEAR(st.gap_fraction, 0.6 / 7.0, 1e-12);
  EXPECT_EQ(terrain_stats(Terrain::flat()).gap_count, 0u);
}

TEST(TerrainStats, FootholdStepHeightsMatchADirectComputation) {
  const Terrain t = test_terrain();
  std::vector<double> f{0.1};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> step(0.2, 0.6);
  for (int i = 0; i < 40; ++i) f.push_back(f.back() + step(rng));
  std::vector<double> dh;
  for (std::size_t i = 0; i + 1 < f.size(); ++i) dh.push_back(t.height(f[i + 1]) - t.height(f[i]));
  const double mean = std::accumulate(dh.begin(), dh.end(), 0.0) / dh.size();
  double var = 0;
  for (double v : dh) var += (v - mean) * (v - mean) / dh.size();
  const FootholdStats fs = foothold_stats(t, f);
  EXPECT_EQ(fs.steps, 40u);
  EXPECT_NEAR(fs.step_height_mean, mean, 1e-14);
  EXPECT_NEAR(fs.step_height_sd, std::sqrt(var), 1e-14);
  EXPECT_NEAR(fs.step_length_mean, (f.back() - f.front()) / 40, 1e-12);
  EXPECT_NE(error_of([&] { foothold_stats(t, {1.0}); }).find("at least two"), std::string::npos);
}

// ------------------------------------------------------------------------------------------------
// Families

TEST(TerrainFamilies, NamesRoundTrip) {
  for (const std::string& n : terrain_family_names()) EXPECT_EQ(to_string(terrain_family_from_string(n)), n);
  EXPECT_EQ(terrain_family_names().size(), static_cast<std::size_t>(kNumTerrainFamilies));
  EXPECT_NE(error_of([] { terrain_family_from_string("moon"); }).find("allowed: flat, slope"),
            std::string::npos);
}

TEST(TerrainFamilies, TheSameSeedGivesTheSameTerrainAndAnotherSeedAnother) {
  for (const std::string& n : terrain_family_names()) {
    FamilySpec s;
    s.seed = 7;
    const Terrain a = make_terrain(n, s), b = make_terrain(n, s);
    EXPECT_TRUE(same_terrain(a, b)) << n;
    s.seed = 8;
    if (n != "flat" && n != "slope") EXPECT_FALSE(same_terrain(a, make_terrain(n, s))) << n;
  }
}

TEST(TerrainFamilies, ScaleMultipliesTheFeaturesOfOneLayout) {
  for (const std::string& n : terrain_family_names()) {
    FamilySpec s;
    s.seed = 4;
    const TerrainStats one = terrain_stats(make_terrain(n, s));
    s.scale = 1.7;
    const Terrain t2 = make_terrain(n, s);
    const TerrainStats two = terrain_stats(t2);
    EXPECT_NEAR(two.detrended.sd, 1.7 * one.detrended.sd, 1e-12) << n;
    EXPECT_NEAR(two.detrended.max_to_min, 1.7 * one.detrended.max_to_min, 1e-12) << n;
    EXPECT_NEAR(two.gap_mean, 1.7 * one.gap_mean, 1e-12) << n;
    EXPECT_EQ(two.gap_count, one.gap_count) << n;
    s.scale = 0.0;
    const TerrainStats zero = terrain_stats(make_terrain(n, s));
    EXPECT_EQ(zero.detrended.max_to_min, 0.0) << n;
    EXPECT_EQ(zero.gap_count, 0u) << n;
  }
  FamilySpec s;
  s.grade_deg = -3.0;
  s.scale = 2.0;
  EXPECT_NEAR(make_terrain(TerrainFamily::kSlope, s).grade(), 2.0 * std::tan(-3.0 * kDeg), 1e-15);
}

TEST(TerrainFamilies, EachFamilyHasTheFeaturesItPromises) {
  FamilySpec s;
  s.seed = 5;
  s.height_sd = 0.02;
  for (TerrainFamily f : {TerrainFamily::kPiecewiseSlopes, TerrainFamily::kBumpyGrade,
                          TerrainFamily::kRollingBumps, TerrainFamily::kRough}) {
    const Terrain t = make_terrain(f, s);
    EXPECT_NEAR(terrain_stats(t).detrended.sd, 0.02, 1e-12) << to_string(f);
    EXPECT_TRUE(t.steps().empty() && t.gaps().empty()) << to_string(f);
  }
  EXPECT_NEAR(make_terrain(TerrainFamily::kBumpyGrade, s).grade(), std::tan(-4 * kDeg), 1e-15);
  EXPECT_EQ(make_terrain(TerrainFamily::kRough, s).grade(), 0.0);

  // Rolling bumps: a few whole cycles per period, so its Fourier content sits at those cycles.
  s.waves = 3;
  s.min_cycles = 2;
  s.max_cycles = 6;
  const Terrain r = make_terrain(TerrainFamily::kRollingBumps, s);
  int strong = 0;
  for (int k = 1; k <= 12; ++k) {
    double c = 0, d = 0;
    for (int i = 0; i < 7000; ++i) {
      const double x = 7.0 * (i + 0.5) / 7000;
      c += r.height(x) * std::cos(2 * M_PI * k * x / 7.0) / 3500;
      d += r.height(x) * std::sin(2 * M_PI * k * x / 7.0) / 3500;
    }
    const double amp = std::hypot(c, d);
    if (amp > 0.005) {
      ++strong;
      EXPECT_GE(k, 2);
      EXPECT_LE(k, 6);
    }
  }
  EXPECT_EQ(strong, 3);

  // Steps: flat treads between risers whose jumps sum to zero and have SD step_height.
  s.step_height = 0.04;
  const Terrain st = make_terrain(TerrainFamily::kSteps, s);
  ASSERT_GE(st.steps().size(), 5u);
  double sum = 0, sum2 = 0;
  for (const Step& x : st.steps()) {
    sum += x.jump;
    sum2 += x.jump * x.jump;
  }
  EXPECT_NEAR(sum, 0.0, 1e-12);
  EXPECT_NEAR(std::sqrt(sum2 / st.steps().size()), 0.04, 1e-12);
  EXPECT_NEAR(st.slope(1.234), 0.0, 1e-12);

  // Stairs: risers of exactly +-rise, as many up as down, at most `flight` in a row.
  s.flight = 3;
  const Terrain sr = make_terrain(TerrainFamily::kStairs, s);
  int level = 0, top = 0;
  for (const Step& x : sr.steps()) {
    EXPECT_NEAR(std::abs(x.jump), 0.04, 1e-15);
    level += x.jump > 0 ? 1 : -1;
    top = std::max(top, level);
    EXPECT_GE(level, 0);
  }
  EXPECT_EQ(level, 0);
  EXPECT_LE(top, 3);
  EXPECT_GE(top, 1);
}

TEST(TerrainFamilies, GapsHaveExactlyTheRequestedMeanAndMaximum) {
  for (std::uint64_t seed : {1u, 2u, 3u, 99u}) {
    FamilySpec s;
    s.seed = seed;
    s.gap_mean = 0.09;
    s.gap_max = 0.15;
    s.gap_begin = 0.5;
    s.gap_end = 6.8;
    const Terrain t = make_terrain(TerrainFamily::kGaps, s);
    const TerrainStats st = terrain_stats(t);
    EXPECT_NEAR(st.gap_mean, 0.09, 1e-12) << seed;
    EXPECT_NEAR(st.gap_max, 0.15, 1e-12) << seed;
    EXPECT_GT(st.gap_min, 0.0);
    EXPECT_GE(t.gaps().front().start, 0.5);
    EXPECT_LE(t.gaps().back().end, 6.8);
    for (std::size_t i = 0; i + 1 < t.gaps().size(); ++i) EXPECT_GT(t.gaps()[i + 1].start, t.gaps()[i].end);
  }
  // Added to another terrain, gaps keep its profile.
  FamilySpec s;
  s.height_sd = 0.02;
  const Terrain base = make_terrain(TerrainFamily::kRough, s);
  const Terrain g = add_random_gaps(base, s);
  EXPECT_EQ(g.knot_h(), base.knot_h());
  EXPECT_FALSE(g.gaps().empty());
}

TEST(TerrainFamilies, BadSpecsAreRefusedNamingTheField) {
  auto refused = [](TerrainFamily f, const std::function<void(FamilySpec&)>& change,
                    const std::string& text) {
    FamilySpec s;
    change(s);
    const std::string e = error_of([&] { make_terrain(f, s); });
    EXPECT_NE(e.find(text), std::string::npos) << to_string(f) << ": '" << e << "'";
  };
  refused(
      TerrainFamily::kRough, [](FamilySpec& s) { s.scale = -1; }, "terrain.scale: value -1 out of range");
  refused(
      TerrainFamily::kFlat, [](FamilySpec& s) { s.period = 0; }, "terrain.period: value 0 out of range");
  refused(
      TerrainFamily::kGaps, [](FamilySpec& s) { s.gap_max = 0.05; }, "gap_max = 0.05");
  refused(
      TerrainFamily::kGaps, [](FamilySpec& s) { s.gap_end = 9.0; }, "gap_end = 9");
  refused(
      TerrainFamily::kGaps, [](FamilySpec& s) { s.gap_end = 1.3; }, "holds 0 gap(s)");
  refused(
      TerrainFamily::kGaps, [](FamilySpec& s) { s.scale = 6.0; }, "do not fit");
  refused(
      TerrainFamily::kRollingBumps, [](FamilySpec& s) { s.waves = 20; }, "waves = 20");
  refused(
      TerrainFamily::kRough, [](FamilySpec& s) { s.correlation_length = 0; },
      "terrain.correlation_length: value 0 out of range");
  refused(
      TerrainFamily::kPiecewiseSlopes, [](FamilySpec& s) { s.segment_length = 5; }, "segment_length = 5");
  refused(
      TerrainFamily::kSlope, [](FamilySpec& s) { s.grade_deg = 85; },
      "terrain.grade_deg: value 85 out of range");
  refused(
      TerrainFamily::kStairs, [](FamilySpec& s) { s.tread = 2; }, "tread = 2");
  refused(
      TerrainFamily::kRough, [](FamilySpec& s) { s.height_sd = -0.01; },
      "terrain.height_sd: value -0.01 out of range");
}

// ------------------------------------------------------------------------------------------------
// Presets: statistics computed from the terrains against the numbers printed in the paper
// (Byl & Tedrake 2008, Section III).

TEST(TerrainPresets, StatisticsMatchThePaper) {
  // Flat with gaps: "gap width was about 11 cm on average, up to a maximum of 18 cm".
  {
    const TerrainPreset p = terrain_preset("flat_gaps");
    const TerrainStats st = terrain_stats(p.terrain, p.stats);
    EXPECT_NEAR(st.gap_mean, 11 * kCm, 0.01 * 11 * kCm);
    EXPECT_NEAR(st.gap_max, 18 * kCm, 0.01 * 18 * kCm);
    EXPECT_EQ(st.height.max_to_min, 0.0);
    EXPECT_GE(st.gap_count, 5u);
  }
  // Piecewise slopes: "excluding the part of the terrain with intermittent gaps, ... SD of
  // 1.07 cm, and a max-to-min height difference of 5.15 cm"; gaps "8 cm on average up to a
  // maximum of about 10 cm".
  {
    const TerrainPreset p = terrain_preset("piecewise_gaps");
    const TerrainStats st = terrain_stats(p.terrain, p.stats);
    EXPECT_NEAR(st.height.sd, 1.07 * kCm, 0.01 * 1.07 * kCm);
    EXPECT_NEAR(st.height.max_to_min, 5.15 * kCm, 0.02 * 5.15 * kCm);
    EXPECT_NEAR(st.gap_mean, 8 * kCm, 0.01 * 8 * kCm);
    EXPECT_NEAR(st.gap_max, 10 * kCm, 0.01 * 10 * kCm);
    EXPECT_EQ(st.net_slope, 0.0);
    // The gaps lie in the excluded stretch only.
    ASSERT_EQ(p.stats.exclude.size(), 1u);
    for (const Gap& g : p.terrain.gaps()) {
      EXPECT_GE(g.start, p.stats.exclude[0].start);
      EXPECT_LE(g.end, p.stats.exclude[0].end);
    }
  }
  // Downhill: "an average grade of 4 deg"; "subtracting out the net slope of 4 deg, the
  // 'downhill' terrain height has a standard deviation of 1.26 cm and max-to-min height
  // difference of 6.15 cm".
  {
    const TerrainPreset p = terrain_preset("downhill");
    const TerrainStats st = terrain_stats(p.terrain, p.stats);
    EXPECT_NEAR(st.net_slope_deg, -4.0, 1e-9);
    EXPECT_NEAR(st.detrended.sd, 1.26 * kCm, 0.01 * 1.26 * kCm);
    EXPECT_NEAR(st.detrended.max_to_min, 6.15 * kCm, 0.02 * 6.15 * kCm);
    // The average slope over a period is the grade: h(x + P) - h(x) = P tan(-4 deg).
    EXPECT_NEAR(p.terrain.height(8.0) - p.terrain.height(1.0), 7.0 * std::tan(-4 * kDeg), 1e-12);
  }
  // PD plus impulse (Fig. 8): "a standard deviation of 4.7 cm and a max-to-min difference in
  // height of 19.1 cm".
  {
    const TerrainPreset p = terrain_preset("rough");
    const TerrainStats st = terrain_stats(p.terrain, p.stats);
    EXPECT_NEAR(st.height.sd, 4.7 * kCm, 0.01 * 4.7 * kCm);
    EXPECT_NEAR(st.height.max_to_min, 19.1 * kCm, 0.02 * 19.1 * kCm);
  }
  // Impulse only: "slight, rolling bumps ... of about 1/12 the magnitude of those seen on the
  // terrain in Figure 8".
  {
    const TerrainPreset p = terrain_preset("mild_bumps");
    const TerrainStats st = terrain_stats(p.terrain, p.stats);
    EXPECT_NEAR(12 * st.height.sd, 4.7 * kCm, 0.01 * 4.7 * kCm);
    EXPECT_NEAR(12 * st.height.max_to_min, 19.1 * kCm, 0.02 * 19.1 * kCm);
    const Terrain rough = terrain_preset("rough").terrain;
    for (double x = 0.0; x < 7.0; x += 0.37) EXPECT_NEAR(12 * p.terrain.height(x), rough.height(x), 1e-12);
  }
}

TEST(TerrainPresets, RecordedPaperFiguresAreThePapers) {
  EXPECT_NEAR(terrain_preset("flat_gaps").paper.gap_mean, 0.11, 1e-15);
  EXPECT_NEAR(terrain_preset("flat_gaps").paper.gap_max, 0.18, 1e-15);
  EXPECT_NEAR(terrain_preset("piecewise_gaps").paper.sd, 0.0107, 1e-15);
  EXPECT_NEAR(terrain_preset("piecewise_gaps").paper.max_to_min, 0.0515, 1e-15);
  EXPECT_NEAR(terrain_preset("downhill").paper.detrended_sd, 0.0126, 1e-15);
  EXPECT_NEAR(terrain_preset("downhill").paper.detrended_max_to_min, 0.0615, 1e-15);
  EXPECT_NEAR(terrain_preset("rough").paper.sd, 0.047, 1e-15);
  EXPECT_NEAR(terrain_preset("rough").paper.max_to_min, 0.191, 1e-15);
  EXPECT_TRUE(std::isnan(terrain_preset("rough").paper.gap_mean));
}

TEST(TerrainPresets, AreReproducibleAndScaleTheirFeatures) {
  for (const std::string& n : terrain_preset_names()) {
    const TerrainPreset a = terrain_preset(n), b = terrain_preset(n);
    EXPECT_TRUE(same_terrain(a.terrain, b.terrain)) << n;
    const TerrainPreset c = terrain_preset(n, 1.5);
    const TerrainStats s1 = terrain_stats(a.terrain, a.stats), s2 = terrain_stats(c.terrain, c.stats);
    EXPECT_NEAR(s2.detrended.sd, 1.5 * s1.detrended.sd, 1e-12) << n;
    EXPECT_NEAR(s2.gap_mean, 1.5 * s1.gap_mean, 1e-12) << n;
    EXPECT_EQ(s2.net_slope, s1.net_slope) << n;
    EXPECT_EQ(c.scale, 1.5);
  }
  EXPECT_NE(error_of([] { terrain_preset("everest"); }).find("allowed: flat_gaps"), std::string::npos);
  EXPECT_NE(error_of([] { terrain_preset("rough", -1.0); }).find("scale"), std::string::npos);
}

TEST(TerrainPresets, RoughTerrainFootholdsVaryLikeThePapers) {
  // Not a paper number to match (the footholds depend on the policy), but a sanity check of the
  // correlation length: footholds every ~0.45 m see step-to-step heights with an SD between the
  // optimal policy's 3.3 cm and twice it.
  const Terrain t = terrain_preset("rough").terrain;
  std::vector<double> f;
  for (double x = 0.0; x < 70.0; x += 0.45) f.push_back(x);
  const double sd = foothold_stats(t, f).step_height_sd;
  EXPECT_GT(sd, 3.3 * kCm);
  EXPECT_LT(sd, 6.6 * kCm);
}
