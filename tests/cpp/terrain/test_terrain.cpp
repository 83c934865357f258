// The terrain: queries (periodicity, continuity except at steps, gaps, risers), validation of every
// bad input, CSV files, the [terrain] configuration, and heel strikes on steps and narrow bumps.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_csv.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Knots, two steps (one on a knot, one between knots), a grade and two gaps.
Terrain stepped_terrain() {
  return Terrain::from_knots({0.0, 1.0, 2.5, 4.0, 5.5}, {0.0, 0.05, -0.02, 0.03, 0.01}, 7.0, -0.05,
                             {{3.0, 3.2}, {6.0, 6.5}}, {{2.5, 0.04}, {4.7, -0.06}});
}

std::string error_of(const std::function<void()>& f) { return test_support::invalid_argument_message(f); }

#define EXPECT_REFUSED(expr, text)                                                  \
  do {                                                                              \
    const std::string what_ = error_of([&] { (void)(expr); });                      \
    EXPECT_NE(what_.find(text), std::string::npos) << "message: '" << what_ << "'"; \
  } while (0)

std::vector<double> random_x(int n, double lo, double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> xs;
  for (int i = 0; i < n; ++i) xs.push_back(u(rng));
  return xs;
}
}  // namespace

// ------------------------------------------------------------------------------------------------
// Queries

TEST(TerrainQueries, HeightRepeatsEveryPeriodUpToTheGrade) {
  const Terrain t = stepped_terrain();
  for (double x : random_x(500, -20.0, 20.0, 1))
    for (int k : {-3, -1, 1, 2, 5}) {
      EXPECT_NEAR(t.height(x + k * t.period()) - t.height(x), t.grade() * k * t.period(), 1e-12);
      EXPECT_EQ(t.in_gap(x + k * t.period()), t.in_gap(x));
      EXPECT_NEAR(t.slope(x + k * t.period()), t.slope(x), 1e-9);
    }
}

TEST(TerrainQueries, KnotHeightsAreGroundHeightsAndTheProfileCloses) {
  const Terrain t = stepped_terrain();
  for (std::size_t i = 0; i < t.knot_x().size(); ++i)
    EXPECT_NEAR(t.height(t.knot_x()[i]), t.knot_h()[i] + t.grade() * t.knot_x()[i], 1e-15);
  // h(P^-) = h(0^-) = h(0) (no step at 0): the profile meets itself.
  const double P = t.period();
  EXPECT_NEAR(t.height(P - 1e-12) - t.grade() * (P - 1e-12), t.knot_h()[0], 1e-12);
  EXPECT_NEAR(t.height_left(P) - t.grade() * P, t.knot_h()[0], 1e-12);
}

TEST(TerrainQueries, ContinuousExceptAtStepsWhereItJumps) {
  const Terrain t = stepped_terrain();
  const double eps = 1e-9;
  for (double x : random_x(2000, 0.0, 14.0, 2)) {
    const bool near_step = t.riser_near(x, 1e-6).has_value();
    if (!near_step) EXPECT_NEAR(t.height(x + eps), t.height(x - eps), 1e-7) << x;
  }
  for (const Step& s : t.steps()) {
    // Exactly at the step (in the first period, where s.x is represented exactly).
    EXPECT_NEAR(t.height(s.x) - t.height_left(s.x), s.jump, 1e-12);
    EXPECT_NEAR(t.height(s.x), t.height(s.x + eps), 1e-7);  // right-continuous
    for (int k : {0, 1, -1}) {
      const double x = s.x + k * t.period();
      EXPECT_NEAR(t.height(x + eps) - t.height(x - eps), s.jump, 1e-7);
    }
  }
  for (double x : random_x(200, 0.0, 7.0, 3)) EXPECT_EQ(t.height_left(x), t.height(x));
}

TEST(TerrainQueries, SlopeIsTheDerivativeOfHeight) {
  const Terrain t = stepped_terrain();
  const double d = 1e-7;
  for (double x : random_x(500, 0.0, 7.0, 4)) {
    if (t.riser_near(x, 1e-5) || t.riser_near(x + d, 1e-5)) continue;
    bool knot = false;
    for (double k : t.knot_x()) knot = knot || std::abs(x - k) < 1e-5;
    if (knot) continue;
    EXPECT_NEAR(t.slope(x), (t.height(x + d) - t.height(x)) / d, 1e-6) << x;
  }
}

TEST(TerrainQueries, StaircaseFromStepsAndAGrade) {
  // Stairs up: risers of 0.05 m every 0.35 m (20 per period, one at x = 0) over a grade of
  // rise / tread, so that the profile between risers falls back: h = 0.05 (floor(x / 0.35) + 1).
  const double rise = 0.05, tread = 0.35;
  std::vector<Step> steps;
  for (int i = 0; i < 20; ++i) steps.push_back({i * tread, rise});
  const Terrain t = Terrain::from_knots({0.0}, {rise}, 7.0, rise / tread, {}, steps);
  for (double x : random_x(300, 0.0, 21.0, 5)) {
    if (t.riser_near(x, 1e-9)) continue;
    EXPECT_NEAR(t.height(x), rise * (std::floor(x / tread) + 1.0), 1e-12) << x;
    EXPECT_NEAR(t.slope(x), 0.0, 1e-12);
  }
}

TEST(TerrainQueries, GapsAreHalfOpenAndRepeat) {
  const Terrain t = stepped_terrain();
  // Half-open, exactly, where the edges are represented exactly (the first period) ...
  EXPECT_TRUE(t.in_gap(3.0));
  EXPECT_FALSE(t.in_gap(3.2));
  EXPECT_FALSE(t.in_gap(6.5));
  EXPECT_FALSE(t.in_gap(std::nextafter(3.0, 0.0)));
  EXPECT_TRUE(t.in_gap(std::nextafter(3.2, 0.0)));
  // ... and in every period, to rounding of x mod P.
  for (int k : {-2, 0, 1, 3}) {
    const double o = k * t.period();
    EXPECT_TRUE(t.in_gap(o + 3.0 + 1e-9));
    EXPECT_TRUE(t.in_gap(o + 3.1));
    EXPECT_FALSE(t.in_gap(o + 3.2 + 1e-9));
    EXPECT_FALSE(t.in_gap(o + 2.999));
    EXPECT_TRUE(t.in_gap(o + 6.499));
    EXPECT_FALSE(t.in_gap(o + 6.5 + 1e-9));
    EXPECT_FALSE(t.in_gap(o + 0.5));
  }
  // [3.1, 3.2), [6, 6.5), [10, 10.2), [13, 13.1)
  const std::vector<Gap> g = t.gaps_between(3.1, 13.1);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_DOUBLE_EQ(g[0].start, 3.1);
  EXPECT_DOUBLE_EQ(g[1].start, 6.0);
  EXPECT_DOUBLE_EQ(g[2].start, 10.0);
  EXPECT_DOUBLE_EQ(g[3].end, 13.1);
  for (double x : random_x(500, -7.0, 14.0, 6)) {
    bool inside = false;
    for (const Gap& gp : t.gaps_between(-7.0, 14.0)) inside = inside || (x >= gp.start && x < gp.end);
    EXPECT_EQ(inside, t.in_gap(x)) << x;
  }
}

TEST(TerrainQueries, RisersAreFoundNearAndBetween) {
  const Terrain t = stepped_terrain();
  const auto r = t.riser_near(2.5 + 7.0 + 1e-8, 1e-6);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->x, 9.5, 1e-12);
  EXPECT_NEAR(r->jump, 0.04, 1e-15);
  EXPECT_NEAR(r->right, t.height(9.5), 1e-12);
  EXPECT_NEAR(r->left, t.height_left(9.5), 1e-12);
  EXPECT_NEAR(r->upper() - r->lower(), 0.04, 1e-12);
  EXPECT_FALSE(t.riser_near(2.5 + 1e-5, 1e-6));
  // Across the period boundary: the riser at 4.7 seen from x = -2.3 (= 4.7 - 7).
  const auto w = t.riser_near(-2.3 - 1e-9, 1e-6);
  ASSERT_TRUE(w);
  EXPECT_NEAR(w->x, -2.3, 1e-12);
  EXPECT_NEAR(w->jump, -0.06, 1e-15);
  const auto b = t.riser_between(4.7, 12.0);  // excludes 4.7 itself: next is 2.5 + 7
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->x, 9.5, 1e-12);
  EXPECT_FALSE(t.riser_between(0.0, 2.4));
  EXPECT_NEAR(t.riser_between(0.0, 2.5)->x, 2.5, 1e-15);
}

TEST(TerrainQueries, OutlineHasEveryVertexAndBothSidesOfSteps) {
  const Terrain t = stepped_terrain();
  const Polyline p = t.outline(-1.0, 13.0);
  for (std::size_t i = 0; i + 1 < p.x.size(); ++i) {
    ASSERT_LE(p.x[i], p.x[i + 1]);
    if (p.x[i] == p.x[i + 1]) {  // a riser: left limit then right value
      EXPECT_NEAR(p.h[i], t.height(p.x[i] - 1e-9), 1e-7);
      EXPECT_NEAR(p.h[i + 1], t.height(p.x[i] + 1e-9), 1e-7);
      EXPECT_GT(std::abs(p.h[i + 1] - p.h[i]), 0.03);
    } else {  // linear between vertices
      const double mid = 0.5 * (p.x[i] + p.x[i + 1]);
      EXPECT_NEAR(t.height(mid), 0.5 * (p.h[i] + p.h[i + 1]), 1e-12) << mid;
    }
  }
  // Two periods' worth of steps (2 per period) between -1 and 13.
  int risers = 0;
  for (std::size_t i = 0; i + 1 < p.x.size(); ++i) risers += p.x[i] == p.x[i + 1];
  EXPECT_EQ(risers, 4);
  const Polyline s = t.sample(0.0, 7.0, 71);
  ASSERT_EQ(s.x.size(), 71u);
  EXPECT_DOUBLE_EQ(s.x.back(), 7.0);
  for (std::size_t i = 0; i < s.x.size(); ++i) EXPECT_EQ(s.h[i], t.height(s.x[i]));
}

TEST(TerrainQueries, ScaledProfileKeepsGradeAndGaps) {
  const Terrain t = stepped_terrain();
  const Terrain u = t.scaled_profile(2.5);
  for (double x : random_x(200, 0.0, 14.0, 7)) {
    EXPECT_NEAR(u.height(x) - u.grade() * x, 2.5 * (t.height(x) - t.grade() * x), 1e-12);
    EXPECT_EQ(u.in_gap(x), t.in_gap(x));
  }
  EXPECT_EQ(u.grade(), t.grade());
  const Terrain flat = t.scaled_profile(0.0);
  EXPECT_TRUE(flat.steps().empty());
  EXPECT_NEAR(flat.height(3.3), t.grade() * 3.3, 1e-15);
  EXPECT_EQ(t.with_grade(0.1).grade(), 0.1);
  EXPECT_EQ(t.with_gaps({{1.0, 1.1}}).gaps().size(), 3u);
}

TEST(TerrainQueries, UniformGroundKeepsItsClosedForm) {
  const Terrain s = Terrain::constant_slope(-4 * kDeg);
  for (double x : random_x(100, -30.0, 30.0, 8)) {
    EXPECT_DOUBLE_EQ(s.height(x), std::tan(-4 * kDeg) * x);
    EXPECT_DOUBLE_EQ(s.slope(x), std::tan(-4 * kDeg));
  }
  EXPECT_EQ(Terrain::flat().height(123.4), 0.0);
}

// ------------------------------------------------------------------------------------------------
// Validation: each bad input is refused with a message that says what is wrong.

TEST(TerrainValidation, EachBadInputIsRefusedWithItsReason) {
  const double P = 7.0;
  EXPECT_REFUSED(Terrain::from_knots({0.0, 2.0, 1.0}, {0, 0, 0}, P), "not sorted");
  EXPECT_REFUSED(Terrain::from_knots({0.0, 1.0, 1.0}, {0, 0, 0}, P), "duplicate knot");
  EXPECT_REFUSED(Terrain::from_knots({0.0, 3.0, 7.0}, {0.0, 0.1, 0.2}, P), "does not close");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {{1.0, 2.0}, {1.5, 2.5}}), "overlap");
  EXPECT_REFUSED(Terrain::from_knots({0.0, kNaN}, {0, 0}, P), "not finite");
  EXPECT_REFUSED(Terrain::from_knots({0.0, 1.0}, {0, kNaN}, P), "not finite");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, kNaN), "grade must be finite");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {{kNaN, 1.0}}), "not finite");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {}, {{1.0, kNaN}}), "not finite");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, 0.0), "period must be finite and > 0");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, -7.0), "period must be finite and > 0");
  EXPECT_REFUSED(Terrain::flat(kNaN), "period must be finite and > 0");
  EXPECT_REFUSED(Terrain::from_knots({0.5, 1.0}, {0, 0}, P), "first knot must be at x = 0");
  EXPECT_REFUSED(Terrain::from_knots({0.0, 8.0}, {0, 0}, P), "not inside [0, period");
  EXPECT_REFUSED(Terrain::from_knots({0.0, 1.0}, {0.0}, P), "differ in length");
  EXPECT_REFUSED(Terrain::from_knots({}, {}, P), "at least one knot");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {{6.0, 7.5}}), "start < end <= period");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {{2.0, 2.0}}), "start < end <= period");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {}, {{7.0, 0.1}}), "not inside [0, period");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {}, {{1.0, 0.1}, {1.0, -0.1}}), "two steps");
  EXPECT_REFUSED(Terrain::from_knots({0.0}, {0.0}, P, 0.0, {}, {{1.0, 0.0}}), "zero jump");
  EXPECT_REFUSED(Terrain::constant_slope(M_PI / 2), "slope angle");
}

TEST(TerrainValidation, AClosingKnotThatMeetsTheStartIsAccepted) {
  const Terrain t = Terrain::from_knots({0.0, 3.0, 7.0}, {0.1, 0.2, 0.1}, 7.0);
  EXPECT_EQ(t.knot_x().size(), 2u);  // the closing knot is not stored
  // With a step at x = 0 the profile arrives at h(0) - jump.
  const Terrain s = Terrain::from_knots({0.0, 3.0, 7.0}, {0.1, 0.2, 0.06}, 7.0, 0.0, {}, {{0.0, 0.04}});
  EXPECT_NEAR(s.height_left(7.0), 0.06, 1e-12);
  EXPECT_NEAR(s.height(7.0), 0.1, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// CSV

TEST(TerrainCsv, ReadsKnotsGapsStepsAndGrade) {
  std::ostringstream closing;  // h(7) = h(0) + 7 grade closes the profile
  closing.precision(17);
  closing << 7.0 * std::tan(-2 * kDeg);
  const std::string text =
      "# a test terrain\n"
      "x,h\n"
      "0, 0.0\n"
      "2.0, 0.1   # a knot with a comment\n"
      "\n"
      "step, 3.0, 0.05\n"
      "gap, 4.0, 4.2\n"
      "4.5, -0.3\n"
      "grade_deg, -2\n"
      "7.0, " +
      closing.str() + "\n";
  const Terrain t = terrain_from_csv(text, 7.0, "t.csv");
  EXPECT_NEAR(t.grade(), std::tan(-2 * kDeg), 1e-15);
  EXPECT_NEAR(t.height(2.0), 0.1, 1e-12);
  EXPECT_NEAR(t.height(4.5), -0.3, 1e-12);
  EXPECT_NEAR(t.height(3.0) - t.height_left(3.0), 0.05, 1e-12);
  EXPECT_TRUE(t.in_gap(4.1));
  EXPECT_EQ(t.knot_x().size(), 3u);
}

TEST(TerrainCsv, RoundTripsThroughText) {
  const Terrain t = stepped_terrain();
  const Terrain u = terrain_from_csv(terrain_to_csv(t), t.period());
  for (double x : random_x(300, -7.0, 14.0, 9)) {
    EXPECT_NEAR(u.height(x), t.height(x), 1e-12) << x;
    EXPECT_EQ(u.in_gap(x), t.in_gap(x));
  }
  EXPECT_EQ(u.steps().size(), t.steps().size());
  const std::string path = (std::filesystem::temp_directory_path() / "cgopt_terrain_roundtrip.csv").string();
  save_terrain_csv(t, path);
  EXPECT_NEAR(load_terrain_csv(path).height(5.0), t.height(5.0), 1e-12);
  std::remove(path.c_str());
}

TEST(TerrainCsv, ErrorsNameTheFileAndLine) {
  EXPECT_REFUSED(terrain_from_csv("0,0\n2,0\n1,0\n", 7.0, "f.csv"), "f.csv:3: knots are not sorted");
  EXPECT_REFUSED(terrain_from_csv("0,0\n2,0\n2,0.1\n", 7.0, "f.csv"), "f.csv:3: duplicate knot");
  EXPECT_REFUSED(terrain_from_csv("0,0\nnan,0\n", 7.0, "f.csv"), "f.csv:2:");
  EXPECT_REFUSED(terrain_from_csv("0,0\n1,inf\n", 7.0, "f.csv"), "f.csv:2: knot h must be finite");
  EXPECT_REFUSED(terrain_from_csv("0,0\n1,abc\n", 7.0, "f.csv"), "f.csv:2: expected a number for knot h");
  EXPECT_REFUSED(terrain_from_csv("0,0\nhill,1,2\n", 7.0, "f.csv"), "f.csv:2: unknown record 'hill'");
  EXPECT_REFUSED(terrain_from_csv("0,0\ngap,1\n", 7.0, "f.csv"), "f.csv:2: 'gap' takes 2 value(s)");
  EXPECT_REFUSED(terrain_from_csv("0,0\n3,0.1\n7,0.3\n", 7.0, "f.csv"),
                 "f.csv:3: terrain: the profile does not close");
  EXPECT_REFUSED(terrain_from_csv("0,0\ngap,1,2\ngap,1.5,3\n", 7.0, "f.csv"), "f.csv: terrain: gaps");
  EXPECT_REFUSED(terrain_from_csv("0,0\ngrade,0.1\ngrade,0.2\n", 7.0, "f.csv"), "f.csv:3: a second grade");
  EXPECT_REFUSED(terrain_from_csv("# nothing\n", 7.0, "f.csv"), "f.csv: no knots");
  EXPECT_REFUSED(terrain_from_csv("0,0\n", 0.0, "f.csv"), "period must be finite and > 0");
  EXPECT_REFUSED(load_terrain_csv("/nonexistent/terrain.csv"), "/nonexistent/terrain.csv: cannot open");
}

// ------------------------------------------------------------------------------------------------
// Configuration

TEST(TerrainConfig, EveryTypeBuildsFromItsKeys) {
  Config c = Config::parse("[terrain]\ntype = preset\npreset = downhill\nscale = 2\n");
  EXPECT_NEAR(c.terrain.build().grade(), std::tan(-4 * kDeg), 1e-15);
  c = Config::parse("[terrain]\ntype = rough\nseed = 5\nheight_sd = 0.02\ncorrelation_length = 0.3\n");
  EXPECT_EQ(c.terrain.family.seed, 5u);
  EXPECT_GT(c.terrain.build().knot_x().size(), 100u);
  c = Config::parse("[terrain]\ntype = bumpy_grade\nslope_deg = -3\n");
  EXPECT_NEAR(c.terrain.build().grade(), std::tan(-3 * kDeg), 1e-15);
  c = Config::parse("[terrain]\ntype = gaps\ngap_mean = 0.1\ngap_max = 0.15\nperiod = 6\ngap_end = 5.5\n");
  EXPECT_EQ(c.terrain.build().period(), 6.0);
  EXPECT_FALSE(c.terrain.build().gaps().empty());
  c = Config::parse("[terrain]\ntype = slope\nslope_deg = 3\n");
  EXPECT_NEAR(c.terrain.build().grade(), std::tan(3 * kDeg), 1e-15);
  EXPECT_EQ(Config::parse("").terrain.build().height(2.0), 0.0);
  // parse(to_ini()) reproduces the configuration.
  const Config r =
      Config::parse(Config::parse("[terrain]\ntype = stairs\nflight = 3\ntread = 0.3\n").to_ini());
  EXPECT_EQ(enum_name(r.terrain.type), "stairs");
  EXPECT_EQ(r.terrain.family.flight, 3);
  EXPECT_EQ(r.terrain.family.tread, 0.3);
}

TEST(TerrainConfig, CsvPathIsRelativeToTheConfigurationFile) {
  const auto dir = std::filesystem::temp_directory_path() / "cgopt_terrain_config";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ground.csv") << "0,0\n3,0.05\n7,0\ngap,5,5.2\n";
  std::ofstream(dir / "walk.ini") << "[terrain]\ntype = csv\ncsv = ground.csv\n";
  const Config c = Config::load((dir / "walk.ini").string());
  const Terrain t = c.terrain.build();
  EXPECT_NEAR(t.height(3.0), 0.05, 1e-15);
  EXPECT_TRUE(t.in_gap(5.1));
  std::filesystem::remove_all(dir);
}

TEST(TerrainConfig, BadValuesNameTheKeyAndWhatIsAllowed) {
  auto config_error = [](const std::string& text) {
    try {
      Config::parse(text, "c.ini");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = config_error("[terrain]\ntype = moon\n");
  EXPECT_NE(e.find("c.ini:2: [terrain] type: allowed: preset, csv, flat, slope"), std::string::npos) << e;
  e = config_error("[terrain]\npreset = everest\n");
  EXPECT_NE(e.find("c.ini:2: [terrain] preset: allowed: flat_gaps"), std::string::npos) << e;
  e = config_error("[terrain]\n\nscale = -1\n");
  EXPECT_NE(e.find("c.ini:3: [terrain] scale: value -1 out of range"), std::string::npos) << e;
  e = config_error("[terrain]\nwaves = 0\n");
  EXPECT_NE(e.find("c.ini:2: [terrain] waves: value 0 out of range; allowed: 1 to"), std::string::npos) << e;
  e = config_error("[terrain]\ntype = csv\n");
  EXPECT_NE(e.find("[terrain] type = csv: the csv key must name a file"), std::string::npos) << e;
  e = config_error("[terrain]\ntype = csv\ncsv = /nonexistent.csv\n");
  EXPECT_NE(e.find("/nonexistent.csv: cannot open"), std::string::npos) << e;
  e = config_error("[terrain]\ntype = gaps\ngap_max = 0.05\n");
  EXPECT_NE(e.find("gap_max = 0.05 is not allowed: >= gap_mean"), std::string::npos) << e;
  e = config_error("[terrain]\nhill = 3\n");
  EXPECT_NE(e.find("unknown key 'hill' in [terrain]"), std::string::npos) << e;
}

// ------------------------------------------------------------------------------------------------
// Heel strikes on discontinuities and narrow bumps. The walker: paper defaults, the nominal
// flat-ground step of the 30-degree gait (alpha_des = 30 deg, impulse 2), which lands at
// dx = 0.492 m with the toe coming down almost vertically.

namespace {
const MeshCoords kStart{0.0, -0.49, -1.03, 0.65};
const Action kAction{30 * kDeg, 2.0};

StepOutcome step_on(const Terrain& t, const IntegratorParams& ip = {}) {
  const ModelParams p;
  SimulatorParams sp;
  sp.integrator = ip;
  StepSimulator sim(p, ControlParams{}, t, sp);
  return sim.step(WalkerState::from_mesh(p, t, kStart), kAction);
}

IntegratorParams integrator(IntegratorKind kind) {
  IntegratorParams ip;
  ip.kind = kind;
  return ip;
}

/// A step up of `rise` at x (and back down at 3 m, so the profile closes).
Terrain step_up_at(double x, double rise) {
  return Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {}, {{x, rise}, {3.0, -rise}});
}
}  // namespace

TEST(TerrainStrike, ToeSwingingIntoARiserTrips) {
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    // The toe passes x = 0.47 about 6.5 cm up: a 10 cm riser there stops it below its top edge.
    const StepOutcome o = step_on(step_up_at(0.47, 0.10), integrator(kind));
    EXPECT_FALSE(o.ok) << to_string(kind);
    EXPECT_EQ(o.failure, StepFailure::kTrip) << to_string(kind);
    EXPECT_NEAR(o.end.x + o.end.swing_toe_dx(ModelParams{}), 0.47, 1e-9);
    // A riser right in front of the stance toe trips too.
    EXPECT_EQ(step_on(step_up_at(0.2, 0.10), integrator(kind)).failure, StepFailure::kTrip);
  }
  EXPECT_EQ(to_string(StepFailure::kTrip), "trip");
}

TEST(TerrainStrike, ToeLandingOnTopJustPastTheEdgeSucceeds) {
  const ModelParams p;
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    const Terrain t = step_up_at(0.488, 0.01);  // the toe clears 1 cm at the edge and lands 4 mm on
    const StepOutcome o = step_on(t, integrator(kind));
    ASSERT_TRUE(o.ok) << to_string(o.failure);
    EXPECT_GT(o.next.x, 0.488);
    EXPECT_LT(o.next.x, 0.488 + 0.01);
    EXPECT_NEAR(t.height(o.next.x), 0.01, 1e-15);  // on the upper tread
    EXPECT_NEAR(o.end.x + o.end.swing_toe_dx(p), o.next.x, 1e-12);
  }
}

namespace {
/// A triangular bump 2 cm wide and 10 cm tall centred at c: taller than the toe ever swings, so
/// the toe enters its rising face and would leave through the falling face within ~7 ms.
Terrain narrow_bump(double c) {
  return Terrain::from_knots({0.0, c - 0.01, c, c + 0.01}, {0.0, 0.0, 0.10, 0.0}, 7.0);
}
/// Whether the step ended with the swing toe on the bump (the graze caught) for each centre.
int bumps_caught(const IntegratorParams& ip) {
  const ModelParams p;
  int caught = 0;
  for (int i = 0; i <= 30; ++i) {
    const double c = 0.10 + 0.01 * i;  // ahead of the toe's position when it extends
    const StepOutcome o = step_on(narrow_bump(c), ip);
    const double toe = o.end.x + o.end.swing_toe_dx(p);
    if (std::abs(toe - c) <= 0.01 && o.ok) ++caught;
  }
  return caught;
}
}  // namespace

TEST(TerrainStrike, GrazeOfANarrowBumpIsCaughtByBothIntegrators) {
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    const IntegratorParams ip = integrator(kind);  // defaults: graze_samples = 4, max_step = 0.05
    ASSERT_GT(ip.graze_samples, 0);
    EXPECT_EQ(bumps_caught(ip), 31) << to_string(kind);
  }
}

TEST(TerrainStrike, GrazeCanBeMissedWithoutInteriorChecksAndLongSteps) {
  for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
    IntegratorParams ip = integrator(kind);
    ip.graze_samples = 0;
    ip.max_step = 1.0;
    ip.rtol = 1e-6;
    ip.atol = 1e-6;
    const int missed = 31 - bumps_caught(ip);
    EXPECT_GT(missed, 0) << to_string(kind) << ": every bump was caught without interior checks";
    // The same long steps with interior checks catch every bump.
    ip.graze_samples = 16;
    EXPECT_EQ(bumps_caught(ip), 31) << to_string(kind);
  }
}

TEST(TerrainQueries, BucketedPieceLookupMatchesTheKnotsExactly) {
  // 700 uneven knots (as the rough preset), and knots clustered far closer than the buckets: every
  // query lands on the piece a binary search finds, so heights are the knot interpolation bit for
  // bit, at and next to every knot too.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> gap(0.001, 0.019), height(-0.1, 0.1);
  std::vector<double> uneven{0.0};
  while (uneven.back() + 0.02 < 7.0) uneven.push_back(uneven.back() + gap(rng));
  std::vector<double> clustered{0.0, 0.5};
  for (int i = 1; i <= 300; ++i) clustered.push_back(1.0 + 1e-5 * i);
  clustered.push_back(6.0);
  for (const std::vector<double>& xs : {uneven, clustered}) {
    std::vector<double> hs;
    for (std::size_t i = 0; i < xs.size(); ++i) hs.push_back(height(rng));
    const Terrain t = Terrain::from_knots(xs, hs, 7.0);
    auto reference = [&](double u) {
      const std::size_t i = std::upper_bound(xs.begin(), xs.end(), u) - xs.begin() - 1;
      const double x1 = i + 1 < xs.size() ? xs[i + 1] : 7.0, h1 = i + 1 < xs.size() ? hs[i + 1] : hs[0];
      return hs[i] + (h1 - hs[i]) / (x1 - xs[i]) * (u - xs[i]);
    };
    std::vector<double> queries;
    std::uniform_real_distribution<double> anywhere(0.0, 7.0), cluster(0.999, 1.004);
    for (int i = 0; i < 20000; ++i) queries.push_back(i % 2 ? anywhere(rng) : cluster(rng));
    for (double x : xs) {
      queries.push_back(x);
      if (x > 0.0) queries.push_back(std::nextafter(x, 0.0));
      queries.push_back(std::nextafter(x, 7.0));
    }
    queries.push_back(std::nextafter(7.0, 0.0));
    for (double u : queries) ASSERT_EQ(t.height(u), reference(u)) << u << " (" << xs.size() << " knots)";
    // The unchecked lookup of the integrators' event functions: NaN in, NaN out, no crash.
    EXPECT_TRUE(std::isnan(t.height_unchecked(kNaN)));
  }
}
