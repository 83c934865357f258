// The rimless wheel on a deterministic terrain: each step the wheel's on the terrain's slope at the
// foothold, the contact carried along x, a gap under a contact a fall, a terrain with steps refused.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/model/rimless_wheel_on_terrain.hpp"

#include "../test_helpers.hpp"

using namespace cgopt;
using cgopt::test_support::invalid_argument_message;

TEST(RimlessWheelOnTerrain, OnAConstantSlopeItStepsAsTheWheelOnThatSlope) {
  RimlessWheelParams p;
  p.push_max = 1.0;
  p.push_count = 3;
  const RimlessWheel wheel(p);
  for (double slope_deg : {-8.0, 0.0, 3.0}) {
    const RimlessWheelOnTerrain w(p, Terrain::constant_slope(slope_deg * kDeg));
    for (int a = 0; a < 3; ++a)
      for (double x : {0.0, 1.3, 6.9, 12.0}) {
        const WalkerStep on = w.step(WalkerPoint{x, 1.7}, a, 123.0);  // the sample is not read
        const WalkerStep ref = wheel.step(WalkerPoint{1.7}, a, slope_deg * kDeg);
        ASSERT_EQ(on.ok, ref.ok);
        EXPECT_NEAR(on.next[1], ref.next[0], 1e-14);
        EXPECT_NEAR(on.distance, ref.distance, 1e-14);
        EXPECT_NEAR(on.duration, ref.duration, 1e-13);
        EXPECT_DOUBLE_EQ(on.next[0], x + on.distance);  // not wrapped: the mesh wraps
      }
  }
}

TEST(RimlessWheelOnTerrain, EachStepTakesTheSlopeOfThePieceUnderItsFoothold) {
  // Down 10 % over [0, 3), up 5 % over [3, 6): period 6.
  const Terrain t = Terrain::from_knots({0.0, 3.0}, {0.0, -0.3}, 6.0);
  const RimlessWheelParams p;
  const RimlessWheelOnTerrain w(p, t);
  const RimlessWheel wheel(p);
  for (double x : {0.5, 2.9, 3.0, 5.5, 8.0}) {  // 8.0: the first piece again, one period on
    const double slope = t.slope(x);
    EXPECT_DOUBLE_EQ(w.slope_at(x), -std::atan(slope));
    const WalkerStep on = w.step(WalkerPoint{x, 2.0}, 0, 0.0);
    const WalkerStep ref = wheel.step(WalkerPoint{2.0}, 0, std::atan(slope));
    ASSERT_TRUE(on.ok && ref.ok) << x;
    EXPECT_EQ(on.next[1], ref.next[0]);
    EXPECT_EQ(on.distance, ref.distance);
    EXPECT_NEAR(on.distance, 2.0 * p.leg_length * std::sin(p.half_angle()) / std::sqrt(1.0 + slope * slope),
                1e-14);
  }
}

TEST(RimlessWheelOnTerrain, AContactInAGapIsAFall) {
  const RimlessWheelParams p;
  const double reach = 2.0 * p.leg_length * std::sin(p.half_angle());  // on flat ground
  const Terrain t =
      Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {Gap{1.0 + reach - 0.01, 1.0 + reach + 0.01}});
  const RimlessWheelOnTerrain w(p, t);
  const WalkerStep into = w.step(WalkerPoint{1.0, 3.0}, 0, 0.0);
  EXPECT_FALSE(into.ok);
  EXPECT_EQ(into.failure, kFootholdInGap);
  EXPECT_EQ(w.failure_name(into.failure), "foothold_in_gap");
  const WalkerStep from = w.step(WalkerPoint{1.0 + reach, 3.0}, 0, 0.0);
  EXPECT_FALSE(from.ok);
  EXPECT_EQ(from.failure, kFootholdInGap);
  EXPECT_TRUE(w.step(WalkerPoint{0.5, 3.0}, 0, 0.0).ok);
}

TEST(RimlessWheelOnTerrain, ATerrainWithStepsIsRefusedAndNonFiniteStatesFail) {
  const Terrain stepped = Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {}, {Step{2.0, 0.05}});
  EXPECT_NE(invalid_argument_message([&] {
              RimlessWheelOnTerrain(RimlessWheelParams{}, stepped);
            }).find("does not see a riser"),
            std::string::npos);
  const RimlessWheelOnTerrain w(RimlessWheelParams{}, Terrain::flat());
  EXPECT_FALSE(w.step(WalkerPoint{std::nan(""), 1.0}, 0, 0.0).ok);
  EXPECT_FALSE(w.step(WalkerPoint{1.0, std::nan("")}, 0, 0.0).ok);
  EXPECT_FALSE(w.step(WalkerPoint{INFINITY, 1.0}, 0, 0.0).ok);
  EXPECT_EQ(w.state_dims(), 2);
  EXPECT_EQ(w.state_names(), (std::vector<std::string>{"x", "omega"}));
}
