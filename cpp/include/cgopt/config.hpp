#pragma once
/// @file
/// The INI configuration shared by cg_solve and Python: every section and key, parsed strictly.
/// An unknown section or key, a malformed value, or one out of range raises ConfigError naming
/// the file, line, key and what is allowed. docs/configuration.md lists every key.

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/action_set.hpp"
#include "cgopt/mesh.hpp"
#include "cgopt/model_params.hpp"
#include "cgopt/step_simulator.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/terrain_families.hpp"
#include "cgopt/trial.hpp"
#include "cgopt/value_iteration.hpp"
#include "cgopt/walker_state.hpp"

namespace cgopt {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Terrain as configured ([terrain] section; docs/terrain.md lists its keys).
struct TerrainConfig {
  /// flat | slope | preset | csv | a family of terrain_families.hpp (piecewise_slopes, gaps,
  /// bumpy_grade, rolling_bumps, steps, stairs, rough)
  std::string type = "flat";
  double period = 7.0;        ///< [m]
  double slope_deg = 0.0;     ///< type = slope: the slope; bumpy_grade: the grade; < 0 downhill [deg]
  std::string preset = "rough";  ///< type = preset: one of terrain_preset_names()
  std::string csv;            ///< type = csv: the file (a relative path is resolved against the
                              ///< configuration file's folder when loaded from a file)
  FamilySpec family;          ///< seed, scale and family parameters (period and grade_deg are
                              ///< taken from `period` and `slope_deg`); scale also applies to
                              ///< presets and to a CSV profile
  Terrain build() const;
};

/// The [actions] section: evenly spaced alpha_des and impulse grids (defaults: the paper default
/// of ActionSet::paper_default(), 15 to 45 deg in 21 values, impulse 2 kg m/s).
struct ActionGrid {
  double alpha_min_deg = 15.0, alpha_max_deg = 45.0, alpha_count = 21;
  double impulse_min = 2.0, impulse_max = 2.0, impulse_count = 1;
  ActionSet build() const;
};

/// How trials choose actions ([trial] controller).
enum class ControllerKind { kPolicyBarycentric, kPolicyBarycentricRaw, kPolicyNearest, kValueLookahead, kOneStep, kNStep, kFixed };
ControllerKind controller_kind_from_string(const std::string& name);
std::string to_string(ControllerKind kind);
/// Whether a controller needs the solved policy.
bool needs_policy(ControllerKind kind);

struct Config {
  ModelParams model;
  ControlParams control;
  TerrainConfig terrain;
  SimulatorParams simulator;
  MeshSpec mesh;                                  ///< [mesh]; x1 spans the terrain period
  ActionGrid action_grid;                         ///< [actions] as written
  ActionSet actions = ActionSet::paper_default();  ///< [actions] as built from action_grid
  SolverParams solver;                            ///< [solver]
  Action action;             ///< the fixed action of controller = fixed ([action])
  MeshCoords initial{0.0, -0.4916, -1.0293, 0.6516};  ///< initial post-collision state ([initial])
  TrialParams trial;
  ControllerKind controller = ControllerKind::kPolicyBarycentric;  ///< [trial] controller
  bool start_from_best_node = false;   ///< [trial] start = best_node: the trial starts from the
                                       ///< mesh node of largest value instead of [initial]
  int planner_horizon = 2;             ///< [trial] horizon of controller = n_step
  double one_step_nominal_deg = 28.0;  ///< [trial] first alpha_des the one-step planner tries
  double one_step_spread_deg = 15.0;   ///< [trial] how far its sequence goes from the nominal
  double scan_max_scale = 2.0;  ///< [scan] the largest terrain scale probed
  int scan_iterations = 4;      ///< [scan] halvings of the bracket after the end points
  std::string output_dir = "runs/default";
  std::string transitions_cache = "auto";  ///< [output] auto: <dir>/transitions.trn; none: no cache

  /// Parse INI text; `source` names the file in messages.
  static Config parse(const std::string& text, const std::string& source = "<string>");
  static Config load(const std::string& path);
  /// Every key with its resolved value, as INI text (parse(to_ini()) reproduces this Config).
  std::string to_ini() const;
};

}  // namespace cgopt
