#pragma once
/// @file
/// The INI configuration shared by cg_solve and Python: every section and key, parsed strictly.
/// An unknown section or key, a section or key given twice, a malformed value, or one out of range
/// raises ConfigError naming the file, line (both lines for a repeat; the lines of both keys when
/// two keys disagree, e.g. alpha_min_deg above alpha_max_deg), key and what is allowed.
/// docs/configuration.md lists every key.

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/control/controller_kind.hpp"
#include "cgopt/control/stochastic_walks.hpp"
#include "cgopt/control/trial.hpp"
#include "cgopt/job/terrain_type.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"
#include "cgopt/mdp/stochastic/first_passage.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/rimless_wheel.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_families.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

namespace cgopt {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Terrain as configured ([terrain] section; docs/terrain.md lists its keys).
struct TerrainConfig {
  TerrainType type = terrain_type_of(TerrainFamily::kFlat);
  double period = kPaperPeriod;
  double slope_deg = 0.0;
  std::string preset = "rough";
  /// A relative path is resolved against the configuration file's folder when loaded from a file.
  std::string csv;
  /// Seed, scale and family parameters (its period and grade_deg are taken from `period` and
  /// `slope_deg`); scale also applies to presets and to a CSV profile.
  FamilySpec family;

  /// type = stochastic: the ground is drawn afresh at every step ([stochastic]; docs/metastability.md).
  bool stochastic() const { return type == TerrainType::kStochastic; }
  /// The section's own keys; the family's fields follow them in [terrain].
  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = TerrainConfig;
    visit(&P::type, Field{"type", "terrain type (docs/terrain.md)"});
    visit(&P::period, Field{"period", "terrain period", "m"}.positive());
    visit(&P::slope_deg,
          Field{"slope_deg", "type = slope: the slope; bumpy_grade: the grade; negative downhill", "deg"}
              .between(-45, 45));
    visit(&P::preset, Field{"preset", "for type = preset"}.one_of(&terrain_preset_names));
    visit(&P::csv, Field{"csv", "for type = csv: knots x,h plus gap/step/grade lines (docs/terrain.md)"});
  }
  /// The terrain of a deterministic type; throws std::invalid_argument for type = stochastic.
  Terrain build() const;
};

/// The [actions] section: evenly spaced alpha_des and impulse grids (defaults: the paper default
/// of ActionSet::paper_default(), 15 to 45 deg in 21 values, impulse 2 kg m/s).
struct ActionGrid {
  double alpha_min_deg = 15.0, alpha_max_deg = 45.0;
  int alpha_count = 21;
  double impulse_min = 2.0, impulse_max = 2.0;
  int impulse_count = 1;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using P = ActionGrid;
    visit(&P::alpha_min_deg, Field{"alpha_min_deg", "smallest alpha_des", "deg"}.between(-179, 179));
    visit(&P::alpha_max_deg, Field{"alpha_max_deg", "largest alpha_des", "deg"}.between(-179, 179));
    visit(&P::alpha_count, Field{"alpha_count", "number of alpha_des values"}.between(1, 10000));
    visit(&P::impulse_min, Field{"impulse_min", "smallest impulse", "kg m/s"}.non_negative());
    visit(&P::impulse_max, Field{"impulse_max", "largest impulse", "kg m/s"}.non_negative());
    visit(&P::impulse_count, Field{"impulse_count", "number of impulse values"}.between(1, 10000));
  }
  ActionSet build() const;
};

struct Config {
  WalkerKind walker = WalkerKind::kCompassGait;  ///< [model] walker
  ModelParams model;
  ControlParams control;
  TerrainConfig terrain;
  SimulatorParams simulator;
  MeshSpec mesh;  ///< [mesh]; x1 spans the terrain period
  /// [mesh] refine: "none", or the criterion by which the job refines its mesh: a stochastic
  /// chain's (chain_refinement.hpp) or a deterministic MDP's (mdp_refinement.hpp); [mesh]
  /// refine_* the rest of `refine` (its criterion, start, threads and hooks are set by the job; a
  /// deterministic MDP uses its budget, rounds and growth).
  std::string mesh_refine = "none";
  ChainRefineParams refine;
  /// [mesh] refine_starts: refine = value weighs the leaves by the policy's occupation from this many
  /// starts, [initial] put down every X1m period / N along X1m (1: [initial] alone).
  int refine_starts = 1;
  ActionGrid action_grid;                          ///< [actions] as written
  ActionSet actions = ActionSet::paper_default();  ///< [actions] as built from action_grid
  StochasticTerrainParams stochastic;              ///< [stochastic], with [terrain] type = stochastic
  StochasticObjective stochastic_objective = StochasticObjective::kDistance;  ///< [stochastic] objective
  StochasticWalkParams walks;                         ///< [walks]: the Monte Carlo walks of type = stochastic
  SolverParams solver;                                ///< [solver]
  Action action;                                      ///< the fixed action of controller = fixed ([action])
  MeshCoords initial{0.0, -0.4916, -1.0293, 0.6516};  ///< initial post-collision state ([initial])
  RimlessWheelParams rimless;                         ///< [rimless_wheel]: walker = rimless_wheel
  int rimless_omega_count = 2001;                     ///< [rimless_wheel] the mesh over omega
  int rimless_x_count = 140;  ///< [rimless_wheel] mesh nodes along the contact x (walker_on_terrain)
  double rimless_omega_min = 0.0, rimless_omega_max = 4.0;
  ChainSolver rimless_chain_solver = ChainSolver::kIterative;  ///< [rimless_wheel] chain_solver
  double initial_omega = 1.4456;  ///< [initial] omega: the rimless wheel's start state [rad/s]
  TrialParams trial;
  ControllerKind controller = ControllerKind::kPolicyBarycentric;  ///< [trial] controller
  bool start_from_best_node = false;   ///< [trial] start = best_node: the trial starts from the
                                       ///< mesh node of largest value instead of [initial]
  int planner_horizon = 2;             ///< [trial] horizon of controller = n_step
  double one_step_nominal_deg = 28.0;  ///< [trial] first alpha_des the one-step planner tries
  double one_step_spread_deg = 15.0;   ///< [trial] how far its sequence goes from the nominal
  double scan_max_scale = 2.0;         ///< [scan] the largest terrain scale probed
  int scan_iterations = 4;             ///< [scan] halvings of the bracket after the end points
  std::string output_dir = "runs/default";
  std::string transitions_cache = "auto";  ///< [output] auto: <dir>/transitions.trn; none: no cache
  /// What parsing found deprecated but accepted, each with file:line (cg_solve prints them).
  std::vector<std::string> warnings;
  /// How many keys the parsed text set (0: every value is a default, e.g. an empty file: cg_solve
  /// warns, since that runs every built-in default: flat ground on the paper's mesh).
  int keys_set = 0;

  /// Config's own keys of [trial] (after TrialParams'), [scan] and [output]; config.cpp lists the
  /// sections and the struct each one describes.
  template <class Visit>
  static void describe_trial(Visit&& visit) {
    using C = Config;
    visit(&C::controller, Field{"controller", "how the trial chooses actions (docs/controllers.md)"});
    visit(
        &C::start_from_best_node,
        Field{"start", "where the trial starts (given: [initial]; best_node: the mesh node of largest value)"}
            .words("given", "best_node"));
    visit(&C::planner_horizon, Field{"horizon", "steps of lookahead for controller = n_step"}.between(1, 3));
    visit(&C::one_step_nominal_deg,
          Field{"one_step_nominal_deg", "first alpha_des of the one-step planner", "deg"}.between(-179, 179));
    visit(&C::one_step_spread_deg,
          Field{"one_step_spread_deg", "the one-step planner tries nominal -+ 1, 2, ... up to this", "deg"}
              .between(0, 179));
  }
  template <class Visit>
  static void describe_stochastic(Visit&& visit) {
    visit(&Config::stochastic_objective,
          Field{"objective",
                "type = stochastic: what the policy maximises, distance (expected discounted, [solver] "
                "gamma) or steps (expected steps before the fall, gamma 1 - 1e-9)"});
  }
  template <class Visit>
  static void describe_mesh(Visit&& visit) {
    visit(&Config::mesh_refine,
          Field{"refine",
                "none, or the criterion refining the mesh (mfpt*, fall: a stochastic chain; policy*, fall, "
                "value: a deterministic MDP; docs/variable_mesh.md)"}
              .one_of(&mesh_refine_names)
              .omitted_at_default());
    visit(&Config::refine_starts,
          Field{"refine_starts",
                "refine = value (a deterministic MDP): the policy's occupation weighing the leaves is from "
                "[initial] put down at N (this) places, every period / N along X1m"}
              .between(1, 1000)
              .omitted_at_default());
  }
  /// refine = value's starts (mesh coordinates): [initial] at refine_starts places along X1m, the
  /// first [initial] itself.
  std::vector<MeshCoords> value_refinement_starts() const;
  /// [mesh] refine's values: none, ChainRefineCriterion's names, then MdpRefineCriterion's others.
  static std::vector<std::string> mesh_refine_names();
  bool refined() const { return mesh_refine != "none"; }

  template <class Visit>
  static void describe_walker(Visit&& visit) {
    visit(&Config::walker, Field{"walker", "the walker: compass_gait, or rimless_wheel ([rimless_wheel])"});
  }
  template <class Visit>
  static void describe_rimless_mesh(Visit&& visit) {
    visit(&Config::rimless_omega_count,
          Field{"omega_count", "mesh nodes along omega, the post-collision stance-spoke speed"}.between(
              2, 100000000));
    visit(&Config::rimless_x_count,
          Field{"x_count",
                "on a deterministic terrain other than slope: mesh nodes along the contact point's x over "
                "one terrain period (wraps)"}
              .between(1, 100000));
    visit(&Config::rimless_omega_min, Field{"omega_min", "omega lower end", "rad/s"}.non_negative());
    visit(&Config::rimless_omega_max, Field{"omega_max", "omega upper end", "rad/s"}.positive());
    visit(&Config::rimless_chain_solver,
          Field{"chain_solver", "the MFPT's linear solves: iterative (GMRES) or sparse_lu (fills in: slow)"});
  }
  template <class Visit>
  static void describe_initial(Visit&& visit) {
    visit(
        &Config::initial_omega,
        Field{"omega", "walker = rimless_wheel: post-collision stance-spoke speed", "rad/s"}.non_negative());
  }
  template <class Visit>
  static void describe_scan(Visit&& visit) {
    visit(&Config::scan_max_scale,
          Field{"max_scale", "the largest terrain scale the scan probes"}.above(0, 1000));
    visit(&Config::scan_iterations,
          Field{"iterations", "bisection halvings after the end points"}.between(0, 30));
  }
  template <class Visit>
  static void describe_output(Visit&& visit) {
    visit(&Config::output_dir, Field{"dir", "run folder"}.required());
    visit(&Config::transitions_cache,
          Field{"transitions_cache", "auto (<dir>/transitions.trn), none, or a file path"}.required());
  }

  /// walker = rimless_wheel: its 1-D mesh over omega ([rimless_wheel] omega_*).
  MeshSpec walker_mesh() const;
  /// walker = rimless_wheel on a deterministic terrain other than a constant slope (type is neither
  /// stochastic nor slope): the wheel steps on the terrain's local slope (RimlessWheelOnTerrain),
  /// its policy comes from value iteration and the run is a trial (docs/rimless_wheel.md).
  bool walker_on_terrain() const;
  /// Its 2-D mesh: x_count nodes along the contact x over [0, terrain period) (periodic), then
  /// omega as walker_mesh.
  MeshSpec walker_terrain_mesh() const;
  /// walker = rimless_wheel: the slopes it walks on: [stochastic] for type = stochastic, or the
  /// constant slope of type = slope as one sample of SD 0.
  StochasticTerrainParams walker_terrain() const;

  /// Parse INI text; `source` names the file in messages.
  static Config parse(const std::string& text, const std::string& source = "<string>");
  static Config load(const std::string& path);
  /// Every key with its resolved value, as INI text (parse(to_ini()) reproduces this Config). The
  /// keys of options marked omitted_at_default() (parameter_fields.hpp) are left out while they hold
  /// their default, unless `every_key` (cg_solve --defaults lists them all). A key's help follows its
  /// value on the line, or goes on comment lines above it where the line would be longer than the
  /// reader takes; a value that alone is too long throws std::invalid_argument naming the key.
  std::string to_ini(bool every_key = false) const;
};

}  // namespace cgopt
