#pragma once
/// @file
/// Monte Carlo walks of any Walker (walker.hpp) on a stochastic terrain: each step's sample drawn
/// afresh (draw_terrain_value), the walk's generator seeded by (seed, walk index) as
/// run_stochastic_walks seeds the compass gait's (walk_seed), so walks are independent,
/// reproducible and identical for any number of threads. The walker's own map is stepped, not the
/// mesh: the walks are the chain's reference (docs/rimless_wheel.md).
///
/// A walk ends at the first failed step (steps_to_fall = successful steps + 1, as the chain's MFPT
/// counts), when its state leaves the mesh box with `mesh_exit_is_fall`, or censored after
/// max_steps steps. `reseat` has no meaning for a walker whose state carries no ground (refused).

#include <cstdint>
#include <vector>

#include "cgopt/control/stochastic_walks.hpp"
#include "cgopt/control/walker_policy.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

namespace cgopt {

/// Throws std::invalid_argument for bad parameters (reseat set, a policy not of the mesh's size or
/// with actions out of range, a mesh of another dimension, a non-finite start).
std::vector<WalkOutcome> run_walker_walks(const Walker& walker, const StochasticTerrainParams& terrain,
                                          const WalkerPoint& start, const WalkerWalkPolicy& policy,
                                          const StochasticWalkParams& params);

}  // namespace cgopt
