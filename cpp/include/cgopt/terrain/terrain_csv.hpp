#pragma once
/// @file
/// A terrain from user data: one CSV file of knots, gaps, steps and an optional grade.
///
///   # comments start with '#'; blank lines are skipped; fields are separated by commas
///   x,h                  optional header
///   0.00,0.000           a knot: ground height h [m] at x [m]; x from 0, strictly increasing
///   0.35,0.012
///   ...
///   7.00,0.000           optional closing knot at x = period: must meet h(0) (see below)
///   gap,1.20,1.32        a bottomless no-go interval [start, end) [m], inside [0, period]
///   step,2.50,0.03       a discontinuity: h jumps by +0.03 m at x = 2.50 (right-continuous)
///   grade,-0.0699        optional net slope dh/dx (or grade_deg,-4 in degrees; not both)
///
/// Knot heights are the real ground heights, grade included: the periodic profile is
/// h - grade * x. The file describes one period [0, period]; the period itself comes from the
/// caller (the configuration's [terrain] period, default 7 m). A closing knot at x = period must
/// equal h(0) - (jump of a step at x = 0) + grade * period, else the file is refused: the profile
/// "does not close". Records may come in any order, but knots must be sorted.
/// Errors (std::invalid_argument) name the file and line: "terrain.csv:12: ...".

#include <string>

#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// Parse CSV text; `source` names it in messages.
Terrain terrain_from_csv(const std::string& text, double period = kPaperPeriod,
                         const std::string& source = "<string>");
/// Read a CSV file.
Terrain load_terrain_csv(const std::string& path, double period = kPaperPeriod);
/// The CSV text of a terrain (knots with the grade added and a closing knot, steps, gaps, grade);
/// terrain_from_csv(terrain_to_csv(t), t.period()) gives t back to rounding.
std::string terrain_to_csv(const Terrain& terrain);
/// Writes terrain_to_csv(terrain) to `path` atomically; throws FileWriteError (file_writes.hpp).
void save_terrain_csv(const Terrain& terrain, const std::string& path);

}  // namespace cgopt
