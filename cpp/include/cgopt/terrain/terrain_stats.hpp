#pragma once
/// @file
/// Terrain statistics as the paper reports them (Byl & Tedrake 2008, Section III): the standard
/// deviation and max-to-min difference of the height, the same after removing the net slope, the
/// widths of the gaps, and the standard deviation of step-to-step heights between footholds.
///
/// The height statistics are exact for the piecewise-linear profile (integrals of h and h^2 over
/// each linear piece, not samples): the mean is (1/L) int h dx and the SD is the population SD
/// sqrt((1/L) int (h - mean)^2 dx) over the measured set of length L. max_to_min is the largest
/// minus the smallest height reached (both sides of a step count). "Detrended" removes the net
/// slope: for a periodic terrain that is the grade (the mean of dh/dx over a period), so the
/// detrended height is h(x) - grade * x, the periodic profile.
/// Cost: O((pieces + gaps) * periods covered) per call; not meant for inner loops.

#include <cstddef>
#include <optional>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// Which part of the terrain the height statistics cover.
struct StatsOptions {
  double begin = 0.0;         ///< absolute x where the measured interval starts [m]
  std::optional<double> end;  ///< where it ends [m]; default begin + one period
  std::vector<Gap> exclude;   ///< intervals left out, one period's coordinates, repeating
  bool exclude_gaps = true;   ///< leave out the gaps themselves (their floor is undefined)
};

struct HeightStats {
  double mean = 0.0;
  double sd = 0.0;
  double min = 0.0;
  double max = 0.0;
  double max_to_min = 0.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = HeightStats;
    visit(&S::mean, Field{"mean", "mean height", "m"});
    visit(&S::sd, Field{"sd", "population standard deviation", "m"});
    visit(&S::min, Field{"min", "lowest height", "m"});
    visit(&S::max, Field{"max", "highest height", "m"});
    visit(&S::max_to_min, Field{"max_to_min", "max - min", "m"});
  }
};

struct TerrainStats {
  double length = 0.0;
  double net_slope = 0.0;
  double net_slope_deg = 0.0;
  HeightStats height;
  HeightStats detrended;
  std::size_t gap_count = 0;
  double gap_mean = 0.0;
  double gap_min = 0.0;
  double gap_max = 0.0;
  double gap_fraction = 0.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = TerrainStats;
    visit(&S::length, Field{"length", "length of the measured set", "m"});
    visit(&S::net_slope, Field{"net_slope", "the grade, dh/dx"});
    visit(&S::net_slope_deg, Field{"net_slope_deg", "atan(grade)", "deg"});
    visit(&S::height, Field{"height", "of h(x)"});
    visit(&S::detrended, Field{"detrended", "of h(x) - grade x"});
    visit(&S::gap_count, Field{"gap_count", "gaps in one period (all of them, regardless of the options)"});
    visit(&S::gap_mean, Field{"gap_mean", "mean gap width (0 without gaps)", "m"});
    visit(&S::gap_min, Field{"gap_min", "narrowest gap", "m"});
    visit(&S::gap_max, Field{"gap_max", "widest gap", "m"});
    visit(&S::gap_fraction, Field{"gap_fraction", "total gap width / period"});
  }
};

/// Statistics of one terrain over the interval of `options`. Throws std::invalid_argument if the
/// interval is empty or reversed, or if the exclusions leave nothing to measure.
TerrainStats terrain_stats(const Terrain& terrain, const StatsOptions& options = {});

/// Step-to-step statistics along a walk: footholds are the absolute x of successive stance toes
/// (at least two); step i goes from footholds[i] to footholds[i + 1].
struct FootholdStats {
  std::size_t steps = 0;
  double step_height_mean = 0.0;
  double step_height_sd = 0.0;
  double step_length_mean = 0.0;
  double step_length_sd = 0.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = FootholdStats;
    visit(&S::steps, Field{"steps", "steps between the footholds"});
    visit(&S::step_height_mean, Field{"step_height_mean", "mean of h(x_{i+1}) - h(x_i)", "m"});
    visit(&S::step_height_sd,
          Field{"step_height_sd", "population SD of h(x_{i+1}) - h(x_i) (paper: 3.3 cm)", "m"});
    visit(&S::step_length_mean, Field{"step_length_mean", "mean of x_{i+1} - x_i", "m"});
    visit(&S::step_length_sd, Field{"step_length_sd", "population SD of x_{i+1} - x_i", "m"});
  }
};
FootholdStats foothold_stats(const Terrain& terrain, const std::vector<double>& footholds);

}  // namespace cgopt
