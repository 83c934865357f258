// The terrain scan's bisection (scale_bisection.hpp): its probes and bracket, worked by hand from
// its three rules for verdicts given as a table.
#include <map>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/job/scale_bisection.hpp"

namespace cgopt {
namespace {

std::vector<double> scales(const ScaleBracket& b) {
  std::vector<double> s;
  for (const auto& [scale, walks] : b.probes) s.push_back(scale);
  return s;
}

TEST(ScaleBisection, FallingAtZeroAnswersZeroAfterOneProbe) {
  const ScaleBracket b = bisect_scale([](double) { return false; }, 2.0, 4);
  EXPECT_EQ(scales(b), std::vector<double>{0.0});
  EXPECT_EQ(b.largest_walking, 0.0);
  ASSERT_TRUE(b.first_failing);
  EXPECT_EQ(*b.first_failing, 0.0);
}

TEST(ScaleBisection, WalkingAtTheLargestScaleAnswersItWithNoFailingScale) {
  const ScaleBracket b = bisect_scale([](double) { return true; }, 2.0, 4);
  EXPECT_EQ(scales(b), (std::vector<double>{0.0, 2.0}));
  EXPECT_EQ(b.largest_walking, 2.0);
  EXPECT_FALSE(b.first_failing);
}

TEST(ScaleBisection, HalvesTheBracketKeepingTheEndsVerdicts) {
  // Walks below 1.3: [0, 2] -> mid 1 walks -> [1, 2] -> 1.5 falls -> [1, 1.5] -> 1.25 walks.
  const ScaleBracket b = bisect_scale([](double s) { return s < 1.3; }, 2.0, 3);
  EXPECT_EQ(scales(b), (std::vector<double>{0.0, 2.0, 1.0, 1.5, 1.25}));
  EXPECT_EQ(b.largest_walking, 1.25);
  EXPECT_EQ(*b.first_failing, 1.5);
  for (const auto& [scale, walks] : b.probes) EXPECT_EQ(walks, scale < 1.3);
}

TEST(ScaleBisection, GrowDoublesTheUpperEndWhileItWalksThenHalves) {
  // Walks below 2.7, from max_scale 1: 0, 1, 2 walk, 4 falls -> [2, 4] -> 3 falls -> 2.5 walks.
  const ScaleBracket b = bisect_scale([](double s) { return s < 2.7; }, 1.0, 2, /*grow=*/true);
  EXPECT_EQ(scales(b), (std::vector<double>{0.0, 1.0, 2.0, 4.0, 3.0, 2.5}));
  EXPECT_EQ(b.largest_walking, 2.5);
  EXPECT_EQ(*b.first_failing, 3.0);
  // Walking everywhere: doubling stops at the limit, which is the answer.
  const ScaleBracket all = bisect_scale([](double) { return true; }, 1.0, 2, true);
  EXPECT_EQ(scales(all), (std::vector<double>{0.0, 1.0, 2.0, 4.0, 8.0, 16.0}));
  EXPECT_EQ(all.largest_walking, kScanGrowLimit);
  EXPECT_FALSE(all.first_failing);
}

TEST(ScaleBisection, RefusesAnEmptyRangeOrNegativeIterations) {
  const auto walks = [](double) { return true; };
  EXPECT_THROW(bisect_scale(walks, 0.0, 3), std::invalid_argument);
  EXPECT_THROW(bisect_scale(walks, 2.0, -1), std::invalid_argument);
}

}  // namespace
}  // namespace cgopt
