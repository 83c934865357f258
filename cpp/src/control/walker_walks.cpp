#include "cgopt/control/walker_walks.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace cgopt {

namespace {

WalkOutcome walk(const Walker& walker, const StochasticTerrainParams& terrain, const WalkerPoint& start,
                 const WalkerPolicyLookup& lookup, const StochasticWalkParams& params, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  WalkerPoint x = start;
  WalkOutcome out;
  while (true) {
    if (out.steps_to_fall >= params.max_steps) {
      out.end = kWalkCensored;
      return out;
    }
    const WalkerStep s = walker.step(x, lookup.action(x), draw_terrain_value(terrain, rng));
    ++out.steps_to_fall;
    if (!s.ok) {
      out.end = s.failure;
      return out;
    }
    out.distance += s.distance;
    out.time += s.duration;
    out.positive_work += s.work;
    if (params.mesh_exit_is_fall && !lookup.inside(s.next)) {
      out.end = kWalkLeftMesh;
      return out;
    }
    x = s.next;
  }
}

}  // namespace

std::vector<WalkOutcome> run_walker_walks(const Walker& walker, const StochasticTerrainParams& terrain,
                                          const WalkerPoint& start, const WalkerWalkPolicy& policy,
                                          const StochasticWalkParams& params) {
  terrain.validate();
  params.validate();
  if (params.reseat)
    throw std::invalid_argument("walks.reseat: the " + walker.name() +
                                "'s state carries no ground to reseat it on (set reseat = false)");
  for (int d = 0; d < walker.state_dims(); ++d)
    if (!std::isfinite(start[d])) throw std::invalid_argument("walks: the start state is not finite");
  const WalkerPolicyLookup lookup(walker, policy, params.mesh_exit_is_fall);
  return run_walks_in_parallel(params.walks, params.threads, [&](int w) {
    return walk(walker, terrain, start, lookup, params, walk_seed(terrain.seed, w));
  });
}

}  // namespace cgopt
