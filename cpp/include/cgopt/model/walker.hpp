#pragma once
/// @file
/// The walker interface of the step-to-step machinery: what a walker must supply for the mesh, the
/// chain of a stochastic terrain (walker_chain.hpp), its first-passage analysis and the Monte
/// Carlo walks (walker_walks.hpp) to be built on it. One virtual call per *step* (or per node:
/// step_all), never per integration step: a walker that integrates a swing keeps its integration
/// loop monomorphic inside.
///
/// A walker's post-collision state is given by its mesh coordinates, a point of state_dims()
/// numbers (at most kMaxWalkerDims, the mesh's dimensions; the unused entries are ignored). Its
/// actions are numbered 0 .. num_actions() - 1. One step takes the post-collision state, an action
/// and the terrain sample of that step (the drawn value of StochasticTerrainParams: a slope angle
/// [rad], negative downhill, or a height [m]) and returns the next post-collision state, the
/// step's distance along +x [m] and reward (reward(): the distance, less what the objective charges
/// for the step's work) or why it failed.
///
/// Value iteration (value_iteration.hpp) solves a walker's transitions as it solves the compass
/// gait's, and run_walker_trial (walker_trial.hpp) walks its map step after step.
///
/// The transition builders step a node's actions together (step_all: one virtual call per node and
/// terrain sample), so a walker can share work between them (the compass gait integrates the swing
/// before the PD gate once per impulse for every alpha_des), and each builder thread owns one
/// WalkerWorkspace (make_workspace: the compass gait's integrator), which a const step() cannot hold.
///
/// Implementations: RimlessWheel (rimless_wheel.hpp: on a slope, the sample) and
/// RimlessWheelOnTerrain (rimless_wheel_on_terrain.hpp: on a deterministic terrain, the sample
/// unused) in this layer; the compass gait on a terrain or on stochastic terrain
/// (simulation/compass_gait_walker.hpp), a layer up, since its step is StepSimulator's.

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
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

/// The failure code of every action of a state no step can start from (a mesh node that is no
/// post-collision state; the transitions' kInvalidNode).
inline constexpr std::uint8_t kInvalidState = 251;

/// One step's result.
struct WalkerStep {
  bool ok = false;
  /// the walker's failure code (0 when ok; 1..249, failure_name names it; or kInvalidState)
  std::uint8_t failure = 0;
  WalkerPoint next{};     ///< the next post-collision state (when ok)
  double distance = 0.0;  ///< the advance of the contact point along +x [m] (0 on failure)
  double duration = 0.0;  ///< the step's time [s] (0 on failure, or where the walker has none)
  /// The step's positive actuator work [J], measured only where the objective charges it (else 0).
  double work = 0.0;
  /// What the objective charges for that work, in metres of distance (ControlParams::work_cost).
  double work_cost = 0.0;
  /// The transition row's reward [m]: the distance, less the work's charge.
  double reward() const { return distance - work_cost; }
};

/// What a walker keeps between steps on one thread (an integrator and its buffers): made by
/// Walker::make_workspace, one per builder thread, passed back to step_all.
class WalkerWorkspace {
 public:
  virtual ~WalkerWorkspace() = default;
};

/// What went wrong in one step_all call beyond the steps' failure codes: the steps the walker
/// could not simulate (its integrator failed, or the simulation threw), for the build's report.
struct NodeStepFaults {
  std::int64_t exceptions = 0;  ///< groups of steps whose simulation threw (every step of one a failure)
  int first_action = -1;        ///< the lowest action whose step could not be simulated, -1 if none
  std::string first_message;    ///< its diagnostics
  /// Action `action`'s step could not be simulated, for the reason `message`.
  void note(int action, const std::string& message) {
    if (first_action < 0 || action < first_action) {
      first_action = action;
      first_message = message;
    }
  }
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
  /// A workspace for step_all on one thread; nullptr (the default) for a walker that needs none.
  /// Throws std::invalid_argument if the walker's parameters cannot make one (an integrator setup).
  virtual std::unique_ptr<WalkerWorkspace> make_workspace() const { return nullptr; }
  /// Every action's step from x on a step of terrain sample `terrain_value`: out[a] for a in
  /// [0, num_actions()), each what step(x, a, terrain_value) returns. `workspace` is this walker's
  /// make_workspace() result of the calling thread. Steps it cannot simulate are failures, noted in
  /// `faults`; throws only std::bad_alloc.
  virtual void step_all(const WalkerPoint& x, double terrain_value, WalkerWorkspace* workspace,
                        WalkerStep* out, NodeStepFaults& faults) const {
    (void)workspace;
    (void)faults;
    for (int a = 0; a < num_actions(); ++a) out[a] = step(x, a, terrain_value);
  }
  /// step(x, action, terrain_value) with this thread's make_workspace() result (a walker may reuse
  /// its integrator there; the default ignores it).
  virtual WalkerStep step_in(WalkerWorkspace* workspace, const WalkerPoint& x, int action,
                             double terrain_value) const {
    (void)workspace;
    return step(x, action, terrain_value);
  }
  /// The name of a failure code step() returns.
  virtual std::string failure_name(std::uint8_t code) const = 0;
  /// Whether some step of this walker can end in state x (on a step of terrain sample
  /// `terrain_value`): false for a point of the mesh box that is no post-collision state, which
  /// interpolation may then take as no information (unreachable_nodes.hpp). The default: every
  /// finite state.
  virtual bool strike_produces(const WalkerPoint& x, double terrain_value) const {
    for (int d = 0; d < state_dims(); ++d)
      if (!std::isfinite(x[d])) return false;
    return std::isfinite(terrain_value);
  }
  /// Canonical text of everything step() depends on (parameters, actions): the transitions'
  /// identity.
  virtual std::string identity() const = 0;
};

}  // namespace cgopt
