#pragma once
/// @file
/// Seeded terrain generators (families); the paper's terrains built from them are in
/// terrain_presets.hpp.
///
/// Every family draws from std::mt19937_64 seeded with FamilySpec::seed and turns its 64-bit
/// outputs into uniform and normal numbers with this file's own transforms (53-bit uniforms,
/// Box-Muller), not std::uniform_real_distribution / std::normal_distribution, whose algorithms
/// the standard leaves to the library: the same seed gives the same terrain with any compiler.
/// Every family has a `scale` >= 0 that makes its features more dramatic (the paper scales each
/// terrain until no walking policy exists): heights, jumps and gap widths grow linearly with it,
/// and scale = 0 leaves flat ground (with the family's grade). The seed fixes the layout, so
/// terrains of one seed and different scales have the same shape.
///
/// Families (FamilySpec fields each one reads; all read period, seed, scale):
///   flat              h = 0.
///   slope             constant slope atan(scale tan(grade_deg)).
///   piecewise_slopes  linear pieces of random length in [0.5, 1.5] segment_length between knots of
///                     independent normal heights (so random slopes), no net slope, detrended
///                     SD = scale height_sd.
///   gaps              flat ground with random gaps in [gap_begin, gap_end): their widths have
///                     sample mean exactly scale gap_mean and maximum exactly scale gap_max, and
///                     the solid ground between them averages gap_spacing at scale 1.
///   bumpy_grade       a constant grade_deg plus smooth random bumps (a periodic Gaussian random
///                     field of correlation length correlation_length) with detrended SD
///                     scale height_sd.
///   rolling_bumps     a sum of `waves` sinusoids with whole numbers of cycles per period
///   (distinct,
///                     in [min_cycles, max_cycles]), random phases and amplitudes, SD scale
///                     height_sd.
///   steps             flat treads between risers spaced [0.5, 1.5] tread apart with normally
///                     distributed jumps of SD scale step_height (summing to zero over a period).
///   stairs            flights of 1..flight steps up, a landing, as many down, a landing, ...; rise
///                     scale step_height, treads in [0.8, 1.2] tread, landings in [1.5, 3] tread.
///   rough             a periodic Gaussian random field (Gaussian covariance, correlation length
///                     correlation_length), SD scale height_sd: random rough ground.
/// Sampled families (bumpy_grade, rolling_bumps, rough) are piecewise linear through knots every
/// sample_spacing. Their SD targets are met exactly (the exact SD of the piecewise-linear profile).

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_stats.hpp"

namespace cgopt {

enum class TerrainFamily {
  kFlat = 0,
  kSlope,
  kPiecewiseSlopes,
  kGaps,
  kBumpyGrade,
  kRollingBumps,
  kSteps,
  kStairs,
  kRough,
};
inline constexpr int kNumTerrainFamilies = 9;
template <>
struct EnumNames<TerrainFamily> {  // in the enumeration's order (TerrainType builds on it)
  static constexpr std::pair<TerrainFamily, const char*> kNames[kNumTerrainFamilies] = {
      {TerrainFamily::kFlat, "flat"},
      {TerrainFamily::kSlope, "slope"},
      {TerrainFamily::kPiecewiseSlopes, "piecewise_slopes"},
      {TerrainFamily::kGaps, "gaps"},
      {TerrainFamily::kBumpyGrade, "bumpy_grade"},
      {TerrainFamily::kRollingBumps, "rolling_bumps"},
      {TerrainFamily::kSteps, "steps"},
      {TerrainFamily::kStairs, "stairs"},
      {TerrainFamily::kRough, "rough"}};
};
/// The family's name (EnumNames<TerrainFamily>).
std::string to_string(TerrainFamily family);
/// Throws std::invalid_argument listing the allowed names.
TerrainFamily terrain_family_from_string(const std::string& name);
std::vector<std::string> terrain_family_names();

/// Parameters of every family; each family reads the fields listed in the file comment.
struct FamilySpec {
  double period = kPaperPeriod;
  std::uint64_t seed = 1;
  double scale = 1.0;
  double grade_deg = -4.0;
  double height_sd = 0.01;
  double segment_length = 0.25;
  double correlation_length = 0.4;
  int waves = 4;
  int min_cycles = 2;
  int max_cycles = 14;
  double gap_mean = 0.11;
  double gap_max = 0.18;
  double gap_spacing = 0.45;
  double gap_begin = 1.0;
  double gap_end = 6.5;
  double step_height = 0.03;
  double tread = 0.4;
  int flight = 4;
  double sample_spacing = 0.01;

  /// Each field's own range; make_terrain() checks what a family reads against the others (e.g.
  /// gap_max >= gap_mean, tread <= period / 4).
  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using F = FamilySpec;
    visit(&F::period, Field{"period", "terrain period", "m"}.positive());
    visit(&F::seed,
          Field{"seed", "seed of the generated terrain (std::mt19937_64)"}.between(0, 9007199254740992.0));
    visit(&F::scale,
          Field{"scale", "feature size multiplier (families, presets, csv profile)"}.non_negative());
    visit(&F::grade_deg,
          Field{"grade_deg", "slope, bumpy_grade: the grade; negative downhill", "deg"}.strictly_between(-80,
                                                                                                         80));
    visit(&F::height_sd, Field{"height_sd", "target SD of the detrended profile", "m"}.non_negative());
    visit(&F::segment_length, Field{"segment_length", "piecewise_slopes: mean piece length", "m"}.positive());
    visit(&F::correlation_length,
          Field{"correlation_length", "bumpy_grade, rough: correlation length", "m"}.positive());
    visit(&F::waves, Field{"waves", "rolling_bumps: number of sinusoids"}.between(1, 1000));
    visit(&F::min_cycles,
          Field{"min_cycles", "rolling_bumps: fewest cycles per period of one sinusoid"}.between(1, 100000));
    visit(&F::max_cycles, Field{"max_cycles", "rolling_bumps: most cycles per period"}.between(1, 100000));
    visit(&F::gap_mean, Field{"gap_mean", "gaps: mean width at scale 1", "m"}.positive());
    visit(&F::gap_max, Field{"gap_max", "gaps: largest width at scale 1", "m"}.positive());
    visit(&F::gap_spacing,
          Field{"gap_spacing", "gaps: mean solid ground between gaps at scale 1", "m"}.positive());
    visit(&F::gap_begin, Field{"gap_begin", "gaps: start of the region with gaps", "m"}.non_negative());
    visit(&F::gap_end, Field{"gap_end", "gaps: end of the region with gaps (<= period)", "m"}.positive());
    visit(&F::step_height,
          Field{"step_height", "steps: SD of the jumps; stairs: the rise", "m"}.non_negative());
    visit(&F::tread, Field{"tread", "steps: mean riser spacing; stairs: mean tread", "m"}.positive());
    visit(&F::flight, Field{"flight", "stairs: most steps in one flight"}.between(1, 1000));
    visit(&F::sample_spacing,
          Field{"sample_spacing", "bumpy_grade, rolling_bumps, rough: knot spacing", "m"}.positive());
  }
  /// Throws std::invalid_argument naming the field and its allowed range.
  void validate() const { validate_fields(*this, "terrain"); }
};

/// One terrain of `family`; throws std::invalid_argument for a bad spec or a layout that does not
/// fit (e.g. gaps wider than their region).
Terrain make_terrain(TerrainFamily family, const FamilySpec& spec);
Terrain make_terrain(const std::string& family, const FamilySpec& spec);

/// The terrain with its detrended profile rescaled to SD `target` over `options` (throws
/// std::invalid_argument for a flat profile).
Terrain with_detrended_sd(const Terrain& terrain, double target, const StatsOptions& options = {});

/// `base` with the random gaps of the `gaps` family (spec's gap fields, seed and scale) added.
Terrain add_random_gaps(const Terrain& base, const FamilySpec& spec);

}  // namespace cgopt
