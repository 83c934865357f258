#include "cgopt/terrain/terrain_presets.hpp"

#include <cmath>
#include <stdexcept>

#include "cgopt/core/message.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/terrain/terrain_families.hpp"

namespace cgopt {

using detail::cat;

// Seeds were chosen once so that the max-to-min difference of each calibrated profile
// lands near the paper's (its SD and gap widths are met exactly by construction).

namespace {

constexpr double kCm = 0.01;

TerrainPreset flat_gaps_preset(double scale) {
  TerrainPreset p;
  p.name = "flat_gaps";
  p.description =
      "Flat ground with bottomless gaps, the top terrain of Fig. 4 (PD control only): gap width "
      "about 11 cm on average, up to 18 cm (Section III-A).";
  FamilySpec s;
  s.seed = 11;
  s.scale = scale;
  s.gap_mean = 11 * kCm;
  s.gap_max = 18 * kCm;
  s.gap_spacing = 0.45;
  s.gap_begin = 1.0;
  s.gap_end = 6.5;
  p.terrain = add_random_gaps(Terrain::flat(s.period), s);
  p.paper.sd = 0.0;
  p.paper.max_to_min = 0.0;
  p.paper.gap_mean = 11 * kCm;
  p.paper.gap_max = 18 * kCm;
  return p;
}

TerrainPreset piecewise_gaps_preset(double scale) {
  TerrainPreset p;
  p.name = "piecewise_gaps";
  p.description =
      "Piecewise slopes with a stretch of gaps, the bottom terrain of Figs. 4 and 5 (PD control "
      "only): excluding the part with gaps, height SD 1.07 cm and max-to-min 5.15 cm; gaps 8 cm "
      "on average, up to about 10 cm (Section III-A).";
  FamilySpec s;
  s.seed = 176;
  s.height_sd = 1.07 * kCm;
  s.gap_mean = 8 * kCm;
  s.gap_max = 10 * kCm;
  s.gap_spacing = 0.45;
  s.gap_begin = 4.5;
  s.gap_end = 7.0;
  p.stats.exclude = {{s.gap_begin, s.gap_end}};
  const Terrain profile =
      with_detrended_sd(make_terrain(TerrainFamily::kPiecewiseSlopes, s), s.height_sd, p.stats);
  s.scale = scale;
  p.terrain = add_random_gaps(profile.scaled_profile(scale), s);
  p.paper.sd = 1.07 * kCm;
  p.paper.max_to_min = 5.15 * kCm;
  p.paper.detrended_sd = 1.07 * kCm;
  p.paper.detrended_max_to_min = 5.15 * kCm;
  p.paper.grade_deg = 0.0;
  p.paper.gap_mean = 8 * kCm;
  p.paper.gap_max = 10 * kCm;
  return p;
}

TerrainPreset downhill_preset(double scale) {
  TerrainPreset p;
  p.name = "downhill";
  p.description =
      "Piecewise slopes on a 4 deg downhill grade, the middle terrain of Fig. 4 (PD control only): "
      "after subtracting the net slope, height SD 1.26 cm and max-to-min 6.15 cm (Section III-A).";
  FamilySpec s;
  s.seed = 168;
  s.height_sd = 1.26 * kCm;
  const Terrain profile = make_terrain(TerrainFamily::kPiecewiseSlopes, s);
  p.terrain = profile.scaled_profile(scale).with_grade(std::tan(-4.0 * kDeg));
  p.paper.detrended_sd = 1.26 * kCm;
  p.paper.detrended_max_to_min = 6.15 * kCm;
  p.paper.grade_deg = -4.0;
  return p;
}

Terrain rough_profile(double scale) {
  FamilySpec s;
  s.seed = 127;
  s.height_sd = 4.7 * kCm;
  s.correlation_length = 0.4;
  s.scale = scale;
  return make_terrain(TerrainFamily::kRough, s);
}

TerrainPreset rough_preset(double scale) {
  TerrainPreset p;
  p.name = "rough";
  p.description =
      "Rough terrain of the PD-plus-impulse result, Fig. 8: height SD 4.7 cm, max-to-min 19.1 cm "
      "(Section III-C).";
  p.terrain = rough_profile(scale);
  p.paper.sd = 4.7 * kCm;
  p.paper.max_to_min = 19.1 * kCm;
  p.paper.detrended_sd = 4.7 * kCm;
  p.paper.detrended_max_to_min = 19.1 * kCm;
  p.paper.grade_deg = 0.0;
  return p;
}

TerrainPreset mild_bumps_preset(double scale) {
  TerrainPreset p;
  p.name = "mild_bumps";
  p.description =
      "Slight rolling bumps for the impulse-only trial, 1/12 the magnitude of the Fig. 8 terrain "
      "(Section III-B): the rough preset's profile divided by 12.";
  p.terrain = rough_profile(scale / 12.0);
  p.paper.sd = 4.7 / 12.0 * kCm;
  p.paper.max_to_min = 19.1 / 12.0 * kCm;
  p.paper.detrended_sd = p.paper.sd;
  p.paper.detrended_max_to_min = p.paper.max_to_min;
  p.paper.grade_deg = 0.0;
  return p;
}

/// The presets, in the order terrain_preset_names() lists them.
struct PresetBuilder {
  const char* name;
  TerrainPreset (*build)(double scale);
};
constexpr PresetBuilder kPresets[] = {
    {"flat_gaps", flat_gaps_preset}, {"piecewise_gaps", piecewise_gaps_preset}, {"downhill", downhill_preset},
    {"rough", rough_preset},         {"mild_bumps", mild_bumps_preset},
};

}  // namespace

std::vector<std::string> terrain_preset_names() {
  std::vector<std::string> names;
  for (const PresetBuilder& p : kPresets) names.emplace_back(p.name);
  return names;
}

TerrainPreset terrain_preset(const std::string& name, double scale) {
  if (!std::isfinite(scale) || scale < 0.0)
    throw std::invalid_argument(cat("terrain preset: scale must be finite and >= 0, got ", scale));
  std::string allowed;
  for (const PresetBuilder& b : kPresets) {
    if (name == b.name) {
      TerrainPreset p = b.build(scale);
      p.scale = scale;
      return p;
    }
    allowed += (allowed.empty() ? "" : ", ") + std::string(b.name);
  }
  throw std::invalid_argument("unknown terrain preset '" + name + "' (allowed: " + allowed + ")");
}

}  // namespace cgopt
