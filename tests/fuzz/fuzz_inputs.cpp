// libFuzzer target for the text and array inputs: the configuration parser, the terrain CSV
// reader and terrain knots (docs/robustness.md; built by scripts/fuzz.sh with -DCGOPT_FUZZ=ON).
//
// The first input byte picks the target, the rest is its input. A finding is a crash, a sanitizer
// report, an exception other than the documented one, or one of the checks below failing:
//   config: a text that parses writes a resolved text that parses to the same resolved text;
//   terrain: an accepted terrain has finite heights and slopes over one period.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/job/config.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_csv.hpp"

namespace {

void check_terrain(const cgopt::Terrain& t) {
  for (int i = 0; i <= 64; ++i) {
    const double x = t.period() * i / 64.0;
    if (!std::isfinite(t.height(x)) || !std::isfinite(t.slope(x))) __builtin_trap();
  }
}

void fuzz_config(const std::string& text) {
  try {
    const cgopt::Config c = cgopt::Config::parse(text, "fuzz.ini");
    const std::string resolved = c.to_ini();
    if (cgopt::Config::parse(resolved, "resolved.ini").to_ini() != resolved) __builtin_trap();
  } catch (const cgopt::ConfigError&) {
  }
}

void fuzz_csv(const std::string& text) {
  try {
    check_terrain(cgopt::terrain_from_csv(text, 7.0, "fuzz.csv"));
  } catch (const std::invalid_argument&) {
  }
}

/// Raw doubles: period, grade, then (x, h) knot pairs; a few of them reused as gaps and steps.
void fuzz_knots(const std::uint8_t* data, std::size_t size) {
  std::vector<double> v(size / sizeof(double));
  if (v.size() < 2) return;
  std::memcpy(v.data(), data, v.size() * sizeof(double));
  std::vector<double> xs, hs;
  std::vector<cgopt::Gap> gaps;
  std::vector<cgopt::Step> steps;
  for (std::size_t i = 2; i + 1 < v.size(); i += 2) {
    xs.push_back(v[i]);
    hs.push_back(v[i + 1]);
    if (i % 6 == 4) gaps.push_back({v[i], v[i + 1]});
    if (i % 10 == 8) steps.push_back({v[i], v[i + 1]});
  }
  try {
    check_terrain(cgopt::Terrain::from_knots(xs, hs, v[0], v[1], gaps, steps));
  } catch (const std::invalid_argument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 3) {
    case 0:
      fuzz_config(text);
      break;
    case 1:
      fuzz_csv(text);
      break;
    default:
      fuzz_knots(data + 1, size - 1);
      break;
  }
  return 0;
}
