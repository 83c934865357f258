#pragma once
/// @file
/// Mesh nodes no step can end in, and interpolation that takes them as no information (issue 25).
///
/// A mesh box spans states no heel strike produces: for the compass gait, 15 % of the paper's mesh
/// nodes, rewound to before the strike, have a leading toe moving away from the ground, so they are
/// "airborne at any push" (docs/results.md, section 7; Walker::strike_produces). Their rows are
/// falls, and a landing interpolated partly on them reads "falls" with their weight, where the truth
/// is "no such state". As no information instead, a landed row's weights on unreachable successors
/// are dropped and the others renormalised to sum to 1 (a row with no reachable successor of
/// positive weight stays as it was: it lands where nothing is known but falls).

#include <cstdint>
#include <vector>

#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

/// Per point: 1 where walker.strike_produces(point, terrain_value) is false. OpenMP (threads 0:
/// OpenMP's default).
std::vector<char> unreachable_nodes(const Walker& walker, const std::vector<WalkerPoint>& points,
                                    double terrain_value = 0.0, int threads = 0);

/// Re-weights, in place, every landed row of T with weight on a successor marked in `unreachable`
/// (one flag per node of T) over its other successors. Returns the rows changed. Throws
/// std::invalid_argument unless T is whole and `unreachable` has a flag per node.
std::int64_t drop_unreachable_successors(Transitions& T, const std::vector<char>& unreachable);

}  // namespace cgopt
