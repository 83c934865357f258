#include "cgopt/control/stochastic_walks.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <random>
#include <stdexcept>

#include <omp.h>

#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/simulation/energy_ledger.hpp"

namespace cgopt {

namespace {

/// SplitMix64: decorrelates the walks' generator seeds (seed, walk index).
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

std::uint64_t walk_seed(std::uint64_t seed, int walk) {
  return mix(seed ^ mix(static_cast<std::uint64_t>(walk)));
}

namespace {

/// The action for state s (stance toe at x = 0 of its ground), on the policy's uniform mesh or
/// its refined one (the same nodes and weights at depth 0, but Mesh's lookup is the cheaper).
class PolicyLookup {
 public:
  PolicyLookup(const WalkPolicy& p, int history_nodes)
      : p_(p), mesh_(stochastic_mesh(p.mesh, history_nodes)), refined_(p.refined.get()) {
    if (p.policy.empty()) return;
    p.actions.validate();
    require_node_entries("walks", mesh_.spec(), refined_, p.policy.size(), "the policy");
    for (std::int32_t a : p.policy)
      if (a < 0 || a >= p.actions.size())
        throw std::invalid_argument("walks: policy action " + std::to_string(a) + " is not in [0, " +
                                    std::to_string(p.actions.size()) + ")");
  }
  bool inside(const std::array<double, kMeshDims>& x) const {
    for (int d = 1; d < kMeshDims; ++d)
      if (!(x[d] >= mesh_.spec().min[d] && x[d] <= mesh_.spec().max[d])) return false;
    return true;
  }
  Action action(const std::array<double, kMeshDims>& x, std::mt19937_64& rng) const {
    if (p_.policy.empty()) return p_.fixed;
    std::array<double, kMeshDims> c = x;
    for (int d = 1; d < kMeshDims; ++d) c[d] = std::clamp(c[d], mesh_.spec().min[d], mesh_.spec().max[d]);
    return refined_ ? action_on(*refined_, c, rng) : action_on(mesh_, c, rng);
  }

 private:
  template <class AnyMesh>
  Action action_on(const AnyMesh& mesh, const std::array<double, kMeshDims>& c, std::mt19937_64& rng) const {
    if (!p_.sample_corners) return p_.actions.action(p_.policy[mesh.nearest_node(c)]);
    Barycentric b;
    if (!mesh.interpolate(c, b)) return p_.actions.action(p_.policy[mesh.nearest_node(c)]);
    double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    int last = 0;  // the last corner of positive weight takes what rounding leaves
    for (int v = 0; v < kSimplexVertices; ++v)
      if (b.weight[v] > 0.0) last = v;
    int j = 0;
    while (j < last && (u -= b.weight[j]) >= 0.0) ++j;
    return p_.actions.action(p_.policy[b.node[j]]);
  }

  const WalkPolicy& p_;
  Mesh mesh_;
  const VariableMesh* refined_;
};

WalkOutcome walk(const ModelParams& model, const ControlParams& control,
                 const StochasticTerrainParams& terrain, const SimulatorParams& simulator,
                 const WalkerState& start, const PolicyLookup& lookup, const StochasticWalkParams& params,
                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  GroundProfile behind = reference_ground_behind(terrain);
  WalkerState s = start;
  double previous = terrain.mean();  // the drawn value of the step that led to s
  WalkOutcome out;
  while (true) {
    if (out.steps_to_fall >= params.max_steps) {
      out.end = kWalkCensored;
      return out;
    }
    const double value = draw_terrain_value(terrain, rng);
    const GroundProfile ahead = ground_ahead(terrain, value);
    StepSimulator sim(model, control, step_terrain(behind, ahead), simulator);
    sim.set_measure_hip_work(true);
    const std::array<double, kMeshDims> x{history_coordinate(terrain, previous), s.swing_toe_dx(model),
                                          s.dtheta1, s.dtheta2};
    const Action action = lookup.action(x, rng);
    const StepOutcome o = sim.step(s, action);
    ++out.steps_to_fall;
    if (!o.ok) {
      out.end = static_cast<std::uint8_t>(o.failure);
      return out;
    }
    out.distance += o.distance;
    out.time += o.duration;
    const StepEnergy e = step_energy(model, sim.terrain(), o, action.impulse);
    out.positive_work += e.toe_off_work + e.hip_positive_work;
    WalkerState next = o.next;
    next.x = 0.0;  // the next step's ground has its stance toe at the origin
    const std::array<double, kMeshDims> y{0.0, next.swing_toe_dx(model), next.dtheta1, next.dtheta2};
    if (params.mesh_exit_is_fall && !lookup.inside(y)) {
      out.end = kWalkLeftMesh;
      return out;
    }
    if (params.reseat) {
      // The ground a mesh node assumes: the previous value as the mesh resolves it.
      const double assumed = history_value(terrain, history_coordinate(terrain, value));
      behind = node_ground_behind(terrain, assumed, y[1]);
      next = WalkerState::from_mesh(model, step_terrain(behind, ahead), {0.0, y[1], y[2], y[3]});
    } else {
      behind = ground_behind_after(behind, ahead, o.next.x - s.x);
    }
    s = next;
    previous = value;
  }
}

}  // namespace

void check_walk_start(const ModelParams& model, const ControlParams& control,
                      const StochasticTerrainParams& terrain, const SimulatorParams& simulator,
                      const MeshCoords& start) {
  const Terrain first = reference_step_terrain(terrain);
  const WalkerState s0 = WalkerState::from_mesh(model, first, {0.0, start.x2, start.dtheta1, start.dtheta2});
  StepSimulator(model, control, first, simulator).check_start_state(s0);
}

std::vector<WalkOutcome> run_stochastic_walks(const ModelParams& model, const ControlParams& control,
                                              const StochasticTerrainParams& terrain,
                                              const SimulatorParams& simulator, const MeshCoords& start,
                                              const WalkPolicy& policy, const StochasticWalkParams& params) {
  model.validate();
  control.validate();
  terrain.validate();
  simulator.validate();
  params.validate();
  policy.fixed.validate();
  const PolicyLookup lookup(policy, terrain.history_nodes);
  check_walk_start(model, control, terrain, simulator, start);
  const WalkerState s0 = WalkerState::from_mesh(model, reference_step_terrain(terrain),
                                                {0.0, start.x2, start.dtheta1, start.dtheta2});
  return run_walks_in_parallel(params.walks, params.threads, [&](int w) {
    return walk(model, control, terrain, simulator, s0, lookup, params, walk_seed(terrain.seed, w));
  });
}

std::vector<WalkOutcome> run_walks_in_parallel(int walks, int threads,
                                               const std::function<WalkOutcome(int)>& walk) {
  std::vector<WalkOutcome> out(walks);
  const int n = threads > 0 ? threads : omp_get_max_threads();
  std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 1) num_threads(n)
  for (int w = 0; w < walks; ++w) {
    try {
      out[w] = walk(w);
    } catch (...) {
#pragma omp critical
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  return out;
}

WalkSummary summarise_walks(const std::vector<WalkOutcome>& walks, std::int64_t skip) {
  WalkSummary out;
  out.skip = skip;
  double sum = 0.0, squares = 0.0, distance = 0.0, time = 0.0;
  for (const WalkOutcome& w : walks) {
    if (w.steps_to_fall <= skip) continue;
    const auto excess = static_cast<double>(w.steps_to_fall - skip);
    ++out.walks;
    sum += excess;
    squares += excess * excess;
    distance += w.distance;
    time += w.time;
    out.positive_work += w.positive_work;
    out.censored += w.end == kWalkCensored;
  }
  if (out.walks == 0) return out;
  const auto n = static_cast<double>(out.walks);
  out.mean = sum / n;
  const double variance =
      out.walks > 1 ? std::max(0.0, (squares - n * out.mean * out.mean) / (n - 1.0)) : 0.0;
  out.half_width = 1.959963984540054 * std::sqrt(variance / n);
  out.speed = time > 0.0 ? distance / time : 0.0;
  out.distance = distance;
  return out;
}

double WalkSummary::cost_of_transport(double weight) const {
  if (!(weight > 0.0) || !std::isfinite(weight))
    throw std::invalid_argument("cost_of_transport: the weight must be finite and > 0 N, got " +
                                std::to_string(weight));
  return distance > 0.0 ? positive_work / (weight * distance) : std::numeric_limits<double>::quiet_NaN();
}

std::string walk_end_name(std::uint8_t end) {
  if (end == kWalkCensored) return "censored";
  if (end == kWalkLeftMesh) return "left_mesh";
  if (end < kNumStepFailures) return to_string(static_cast<StepFailure>(end));
  return "code_" + std::to_string(end);
}

}  // namespace cgopt
