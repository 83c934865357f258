#pragma once
/// @file
/// What `[terrain] type` names (docs/terrain.md): a preset of the paper, a CSV profile, one of the
/// seeded families of terrain_families.hpp, or stochastic terrain drawn afresh at every step
/// (docs/metastability.md). One enumeration with one name table, which every surface uses (INI,
/// summary.json, Python's cgopt.TerrainType).

#include <array>

#include "cgopt/core/enum_names.hpp"
#include "cgopt/terrain/terrain_families.hpp"

namespace cgopt {

/// A family's value is its TerrainFamily's (family_of converts), so the families are named once.
enum class TerrainType : int { kPreset = 100, kCsv, kStochastic };

/// The family a terrain type names; only for is_family(type).
constexpr bool is_family(TerrainType type) {
  return static_cast<int>(type) >= 0 && static_cast<int>(type) < kNumTerrainFamilies;
}
constexpr TerrainFamily family_of(TerrainType type) { return static_cast<TerrainFamily>(type); }
constexpr TerrainType terrain_type_of(TerrainFamily family) { return static_cast<TerrainType>(family); }

namespace detail {
struct TerrainTypeName {
  TerrainType first;
  const char* second;
};
/// preset, csv, the families in their table's order, stochastic.
constexpr std::array<TerrainTypeName, kNumTerrainFamilies + 3> terrain_type_names() {
  std::array<TerrainTypeName, kNumTerrainFamilies + 3> names{};
  names[0] = {TerrainType::kPreset, "preset"};
  names[1] = {TerrainType::kCsv, "csv"};
  for (int i = 0; i < kNumTerrainFamilies; ++i)
    names[2 + i] = {terrain_type_of(EnumNames<TerrainFamily>::kNames[i].first),
                    EnumNames<TerrainFamily>::kNames[i].second};
  names[kNumTerrainFamilies + 2] = {TerrainType::kStochastic, "stochastic"};
  return names;
}
}  // namespace detail

template <>
struct EnumNames<TerrainType> {
  static constexpr auto kNames = detail::terrain_type_names();
};

}  // namespace cgopt
