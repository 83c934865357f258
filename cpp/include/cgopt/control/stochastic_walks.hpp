#pragma once
/// @file
/// Monte Carlo walks on freshly sampled stochastic terrain (stochastic_terrain.hpp), to compare
/// with the mean first-passage time predicted by the chain on the mesh (docs/metastability.md).
///
/// Each walk draws its own terrain, step by step, from a generator seeded by (seed, walk index),
/// so walks are independent, reproducible and identical for any number of threads (OpenMP over
/// walks). The ground behind the stance toe is the ground the walker came from (carried from
/// step to step), unless `reseat` is set: then after every step the state is put back on the
/// ground a mesh node assumes, keeping (X2, X3, X4): the reference ground with one history node
/// (the approximation the 3-D mesh makes, without the mesh's interpolation, so the two modes
/// separate the two sources of error), the previous step's ground (the drawn value clamped to
/// the samples' range) with more.
///
/// A walk ends at the first step that fails (steps_to_fall = successful steps + 1, the quantity
/// the chain's MFPT counts), when the state leaves the mesh box and `mesh_exit_is_fall` is set
/// (the chain's absorbing state), or after max_steps successful steps (censored).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/action.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

namespace cgopt {

inline constexpr std::uint8_t kWalkCensored = 254;  ///< WalkOutcome::end: reached max_steps
inline constexpr std::uint8_t kWalkLeftMesh = 250;  ///< the same code as transitions' kLeftMesh

/// What the walker does at each step: a fixed action, or the action of the nearest node of a
/// policy on the stochastic mesh (or of a corner drawn by its barycentric weight, sample_corners;
/// coordinates clamped into the mesh box; X1m is the history coordinate of the previous step's
/// drawn value).
struct WalkPolicy {
  Action fixed;
  MeshSpec mesh;                     ///< stochastic_mesh(mesh, history_nodes) is applied to it
  ActionSet actions;                 ///< with `policy`
  std::vector<std::int32_t> policy;  ///< empty: always `fixed`
  /// The refined mesh `policy` is of (chain_refinement.hpp), whose spec must be
  /// stochastic_mesh(mesh, history_nodes); null: that uniform mesh.
  std::shared_ptr<const VariableMesh> refined;
  /// Instead of the nearest node's action, the action of a corner of the state's simplex drawn
  /// with probability its barycentric weight (from the walk's generator): how the chain itself
  /// executes the policy (a state interpolated with weights b steps as node j with probability
  /// b_j), so the walks separate the policy's execution from the mesh's interpolation of the state.
  bool sample_corners = false;
};

struct StochasticWalkParams {
  int walks = 1000;
  std::int64_t max_steps = 100000;
  bool reseat = false;
  bool mesh_exit_is_fall = false;
  int threads = 0;  ///< 0: OpenMP's default

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = StochasticWalkParams;
    visit(&P::walks, Field{"walks", "Monte Carlo walks"}.between(1, 100000000));
    visit(&P::max_steps,
          Field{"max_steps", "a walk stops (censored) after this many steps"}.between(1, 1e12));
    visit(&P::reseat, Field{"reseat",
                            "put the state back on the ground a mesh node assumes after each "
                            "step (the mesh's approximation without its interpolation)"});
    visit(&P::mesh_exit_is_fall,
          Field{"mesh_exit_is_fall", "end a walk when its state leaves the mesh box (as the chain does)"});
    visit(&P::threads, Field{"threads", "OpenMP threads (0: all cores)"}.between(0, 1024).not_in_config());
  }
  void validate() const { validate_fields(*this, "walks"); }
};

/// The generator seed of walk `walk` of a run seeded with `seed` (SplitMix64 of both: the walks'
/// generators are decorrelated; run_stochastic_walks and run_walker_walks use it).
std::uint64_t walk_seed(std::uint64_t seed, int walk);

/// One walk's result.
struct WalkOutcome {
  std::int64_t steps_to_fall = 0;  ///< steps attempted: successful steps + 1 unless censored
  double distance = 0.0;           ///< [m] along x
  double time = 0.0;               ///< [s]
  std::uint8_t end = 0;            ///< StepFailure code, kWalkLeftMesh or kWalkCensored
  /// [J] positive actuator work of the successful steps (the toe-off's plus the hip torque's
  /// positive work, energy_ledger.hpp): always measured by run_stochastic_walks; run_walker_walks
  /// sums WalkerStep::work, 0 unless the walker measures it (a compass gait whose control charges
  /// work, control_measuring_work; a walker without actuators)
  double positive_work = 0.0;
};

/// walk(w) for every walk w in [0, walks) on `threads` OpenMP threads (0: OpenMP's default),
/// dynamically scheduled; the first exception a walk throws is rethrown once all have stopped.
std::vector<WalkOutcome> run_walks_in_parallel(int walks, int threads,
                                               const std::function<WalkOutcome(int)>& walk);

/// The walks' steps to fall as a Monte Carlo estimate of the MFPT. With `skip` = k > 0, only the
/// walks still standing after k steps count, and each counts its steps to fall beyond k: once k
/// exceeds a few mixing times this estimates the MFPT from the quasi-stationary distribution,
/// 1 / (1 - lambda_2), as the full mean estimates the MFPT from the start.
struct WalkSummary {
  double mean = 0.0;          ///< mean steps to fall (beyond `skip`)
  double half_width = 0.0;    ///< 95 % confidence half-width (normal approximation, sample SD)
  std::int64_t walks = 0;     ///< walks counted
  std::int64_t censored = 0;  ///< of them, walks that reached max_steps: the mean is then a lower bound
  double speed = 0.0;         ///< total distance / total time of the walks counted [m/s]
  std::int64_t skip = 0;
  double distance = 0.0;       ///< total distance of the walks counted, every step of theirs [m]
  double positive_work = 0.0;  ///< their total positive actuator work [J]
  /// The walks' pooled mechanical cost of transport, positive_work / (weight distance), for a
  /// walker of weight M g [N] (NaN without distance; std::invalid_argument unless weight > 0).
  double cost_of_transport(double weight) const;
};
WalkSummary summarise_walks(const std::vector<WalkOutcome>& walks, std::int64_t skip = 0);
/// A walk's end as text: a StepFailure name, "left_mesh" or "censored".
std::string walk_end_name(std::uint8_t end);

/// Throws std::invalid_argument unless `start`'s (X2, X3, X4) is a post-collision state on the
/// reference ground that a step can begin from (StepSimulator::check_start_state).
void check_walk_start(const ModelParams& model, const ControlParams& control,
                      const StochasticTerrainParams& terrain, const SimulatorParams& simulator,
                      const MeshCoords& start);

/// Runs the walks from `start` (X1m ignored) on the reference ground, each step's positive work
/// measured (the hip work's quadrature reads the dense output: no step changes). Throws std::invalid_argument
/// for bad parameters, a start state off the ground, or a policy not of the mesh's size.
std::vector<WalkOutcome> run_stochastic_walks(const ModelParams& model, const ControlParams& control,
                                              const StochasticTerrainParams& terrain,
                                              const SimulatorParams& simulator, const MeshCoords& start,
                                              const WalkPolicy& policy, const StochasticWalkParams& params);

}  // namespace cgopt
