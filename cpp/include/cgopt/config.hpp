#pragma once
/// @file
/// The INI configuration shared by cg_solve and Python: every section and key, parsed strictly.
/// An unknown section or key, a malformed value, or one out of range raises ConfigError naming
/// the file, line, key and what is allowed. docs/configuration.md lists every key.

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/model_params.hpp"
#include "cgopt/step_simulator.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/trial.hpp"
#include "cgopt/walker_state.hpp"

namespace cgopt {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Terrain as configured ([terrain] section).
struct TerrainConfig {
  std::string type = "flat";  ///< flat | slope
  double period = 7.0;        ///< [m]
  double slope_deg = 0.0;     ///< for type = slope; negative is downhill [deg]
  Terrain build() const;
};

struct Config {
  ModelParams model;
  ControlParams control;
  TerrainConfig terrain;
  SimulatorParams simulator;
  Action action;             ///< the fixed action of the walk job ([action])
  MeshCoords initial{0.0, -0.4916, -1.0293, 0.6516};  ///< initial post-collision state ([initial])
  TrialParams trial;
  std::string output_dir = "runs/default";

  /// Parse INI text; `source` names the file in messages.
  static Config parse(const std::string& text, const std::string& source = "<string>");
  static Config load(const std::string& path);
  /// Every key with its resolved value, as INI text (parse(to_ini()) reproduces this Config).
  std::string to_ini() const;
};

}  // namespace cgopt
