#pragma once
/// @file
/// Builds the MDP's transitions: for every mesh node and action, one simulated step.
///
/// OpenMP over nodes (dynamic schedule), one StepSimulator (so one integrator) per thread. Every
/// row depends only on its node and action, so the result is identical for any number of threads.
/// The swing up to the PD gate does not depend on alpha_des: it is integrated once per node and
/// impulse (StepSimulator::begin) and continued for each alpha_des (StepSimulator::finish).
///
/// How nodes that no heel strike can produce are treated: a node is a post-collision state with
/// both toes on the ground; with impulse P = 0 its step is simulated from it as it is. With P > 0
/// the toe-off is applied to the rewound pre-collision state, and a node whose leading toe then
/// moves away from the ground is a fall (airborne) for that impulse. Nodes whose toes cannot both
/// touch the ground (farther apart than two legs) are falls for every action (kInvalidNode).

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "cgopt/action_set.hpp"
#include "cgopt/mesh.hpp"
#include "cgopt/model_params.hpp"
#include "cgopt/step_simulator.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/transitions.hpp"

namespace cgopt {

/// Thrown when the progress callback asks to stop.
class BuildCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BuildOptions {
  int threads = 0;  ///< 0: OpenMP's default
  /// Called from one thread about every `progress_interval` seconds with (rows done, rows total);
  /// return false to stop the build (BuildCancelled is thrown).
  std::function<bool(std::int64_t, std::int64_t)> progress;
  double progress_interval = 0.5;  ///< [s]
};

/// Canonical text naming everything a set of transitions depends on (stored in their files).
std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& simulator,
                                 const MeshSpec& mesh, const ActionSet& actions);

Transitions build_transitions(const ModelParams& model, const ControlParams& control,
                              const Terrain& terrain, const SimulatorParams& simulator,
                              const MeshSpec& mesh, const ActionSet& actions,
                              const BuildOptions& options = {});

/// Number of rows per outcome code (index: StepFailure code, kLeftMesh, kInvalidNode; size 256).
std::vector<std::int64_t> outcome_counts(const Transitions& transitions);

}  // namespace cgopt
