#pragma once
/// @file
/// The walker interface of the step-to-step machinery: what a walker must supply for the mesh, the
/// chain of a stochastic terrain (walker_chain.hpp), its first-passage analysis and the Monte
/// Carlo walks (walker_walks.hpp) to be built on it. One virtual call per *step*: a walker that
/// integrates a swing keeps its integration loop monomorphic inside step().
///
/// A walker's post-collision state is given by its mesh coordinates, a point of state_dims()
/// numbers (at most kMaxWalkerDims, the mesh's dimensions; the unused entries are ignored). Its
/// actions are numbered 0 .. num_actions() - 1. One step takes the post-collision state, an action
/// and the terrain sample of that step (the drawn value of StochasticTerrainParams: a slope angle
/// [rad], negative downhill, or a height [m]) and returns the next post-collision state, the
/// step's reward (distance along +x [m]) or why it failed.
///
/// Value iteration (value_iteration.hpp) solves a walker's transitions as it solves the compass
/// gait's, and run_walker_trial (walker_trial.hpp) walks its map step after step.
///
/// Implementations: RimlessWheel (rimless_wheel.hpp: on a slope, the sample) and
/// RimlessWheelOnTerrain (rimless_wheel_on_terrain.hpp: on a deterministic terrain, the sample
/// unused). The compass gait keeps its own path (StepSimulator, transition_builder.hpp,
/// stochastic_transitions.hpp, stochastic_walks.hpp, trial.hpp): its build shares the swing
/// before the PD gate across the actions of a node, which a step per action cannot, and its step
/// needs an integrator with state per thread, which a const step() cannot hold
/// (docs/rimless_wheel.md, "Not yet generic").

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/core/enum_names.hpp"

namespace cgopt {

/// The walkers cg_solve knows ([model] walker).
enum class WalkerKind { kCompassGait, kRimlessWheel };
template <>
struct EnumNames<WalkerKind> {
  static constexpr std::pair<WalkerKind, const char*> kNames[] = {
      {WalkerKind::kCompassGait, "compass_gait"}, {WalkerKind::kRimlessWheel, "rimless_wheel"}};
};
inline std::string to_string(WalkerKind kind) { return enum_name(kind); }

/// The largest state dimension of a walker (the mesh's kMeshDims).
inline constexpr int kMaxWalkerDims = 4;
/// A post-collision state in mesh coordinates; a walker uses the first state_dims() entries.
using WalkerPoint = std::array<double, kMaxWalkerDims>;

/// One step's result.
struct WalkerStep {
  bool ok = false;
  std::uint8_t failure = 0;  ///< the walker's failure code (0 when ok; 1..249, failure_name names it)
  WalkerPoint next{};        ///< the next post-collision state (when ok)
  double distance = 0.0;     ///< reward: the advance of the contact point along +x [m] (0 on failure)
  double duration = 0.0;     ///< the step's time [s] (0 on failure, or where the walker has none)
};

class Walker {
 public:
  virtual ~Walker() = default;
  /// The walker's name as [model] walker writes it.
  virtual std::string name() const = 0;
  /// Number of post-collision mesh coordinates (1 .. kMaxWalkerDims).
  virtual int state_dims() const = 0;
  /// The coordinates' names, state_dims() of them (trial tables' columns); x0, x1, ... unless named.
  virtual std::vector<std::string> state_names() const {
    std::vector<std::string> names;
    for (int d = 0; d < state_dims(); ++d) names.push_back("x" + std::to_string(d));
    return names;
  }
  virtual int num_actions() const = 0;
  /// One step from post-collision state x with action `action` on a step whose terrain sample is
  /// `terrain_value`. Must not throw for any finite or non-finite x (a state it cannot step from
  /// is a failure).
  virtual WalkerStep step(const WalkerPoint& x, int action, double terrain_value) const = 0;
  /// The name of a failure code step() returns.
  virtual std::string failure_name(std::uint8_t code) const = 0;
  /// Canonical text of everything step() depends on (parameters, actions): the transitions'
  /// identity.
  virtual std::string identity() const = 0;
};

}  // namespace cgopt
