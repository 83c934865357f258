#pragma once
/// @file
/// The paper's terrains (presets), built from the seeded families of terrain_families.hpp and
/// calibrated so that their statistics land on the paper's numbers at scale 1.

#include <limits>
#include <string>
#include <vector>

#include "cgopt/terrain.hpp"
#include "cgopt/terrain_stats.hpp"

namespace cgopt {

/// The numbers the paper gives for a terrain (NaN where it gives none), at scale 1.
struct PaperFigures {
  double sd = std::numeric_limits<double>::quiet_NaN();            ///< height SD [m]
  double max_to_min = std::numeric_limits<double>::quiet_NaN();    ///< [m]
  double detrended_sd = std::numeric_limits<double>::quiet_NaN();  ///< after removing the net slope [m]
  double detrended_max_to_min = std::numeric_limits<double>::quiet_NaN();  ///< [m]
  double grade_deg = std::numeric_limits<double>::quiet_NaN();             ///< net slope [deg]
  double gap_mean = std::numeric_limits<double>::quiet_NaN();              ///< [m]
  double gap_max = std::numeric_limits<double>::quiet_NaN();               ///< [m]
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
