#pragma once
/// @file
/// The paper's terrains (presets), built from the seeded families of terrain_families.hpp and
/// calibrated so that their statistics land on the paper's numbers at scale 1.

#include <limits>
#include <string>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_stats.hpp"

namespace cgopt {

/// The numbers the paper gives for a terrain (NaN where it gives none), at scale 1.
struct PaperFigures {
  double sd = std::numeric_limits<double>::quiet_NaN();
  double max_to_min = std::numeric_limits<double>::quiet_NaN();
  double detrended_sd = std::numeric_limits<double>::quiet_NaN();
  double detrended_max_to_min = std::numeric_limits<double>::quiet_NaN();
  double grade_deg = std::numeric_limits<double>::quiet_NaN();
  double gap_mean = std::numeric_limits<double>::quiet_NaN();
  double gap_max = std::numeric_limits<double>::quiet_NaN();

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = PaperFigures;
    visit(&S::sd, Field{"sd", "height SD", "m"});
    visit(&S::max_to_min, Field{"max_to_min", "highest minus lowest height", "m"});
    visit(&S::detrended_sd, Field{"detrended_sd", "after removing the net slope", "m"});
    visit(&S::detrended_max_to_min, Field{"detrended_max_to_min", "after removing the net slope", "m"});
    visit(&S::grade_deg, Field{"grade_deg", "net slope", "deg"});
    visit(&S::gap_mean, Field{"gap_mean", "mean gap width", "m"});
    visit(&S::gap_max, Field{"gap_max", "widest gap", "m"});
  }
};

/// A terrain of the paper, built from a fixed seed and calibrated so that its statistics (over
/// `stats`) land on the paper's numbers at scale 1.
struct TerrainPreset {
  std::string name;
  std::string description;  ///< what the paper says and where
  Terrain terrain = Terrain::flat();
  StatsOptions stats;  ///< the part of the terrain the paper's numbers describe
  PaperFigures paper;
  double scale = 1.0;  ///< features multiplied by this (heights and gap widths)
};

/// "flat_gaps", "piecewise_gaps", "downhill", "rough", "mild_bumps".
std::vector<std::string> terrain_preset_names();
/// Throws std::invalid_argument for an unknown name (listing the allowed ones) or scale < 0.
TerrainPreset terrain_preset(const std::string& name, double scale = 1.0);

}  // namespace cgopt
