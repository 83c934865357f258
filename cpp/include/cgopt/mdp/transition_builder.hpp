#pragma once
/// @file
/// Builds the MDP's transitions: for every mesh node and action, one simulated step.
///
/// OpenMP over nodes (dynamic schedule), one StepSimulator (so one integrator) per thread: the
/// walker workspace of CompassGaitOnTerrain (compass_gait_walker.hpp). Every
/// row depends only on its node and action, so the result is identical for any number of threads.
/// The swing up to the PD gate does not depend on alpha_des: it is integrated once per node and
/// impulse (StepSimulator::begin) and continued for each alpha_des (StepSimulator::finish).
///
/// How nodes that no heel strike can produce are treated: a node is a post-collision state with
/// both toes on the ground; with impulse P = 0 its step is simulated from it as it is. With P > 0
/// the toe-off is applied to the rewound pre-collision state, and a node whose leading toe then
/// moves away from the ground is a fall (airborne) for that impulse. Nodes whose toes cannot both
/// touch the ground (farther apart than two legs) are falls for every action (kInvalidNode).
///
/// Faults: a step the integrator cannot finish is a kIntegratorFailure row (never an abort), and
/// so is a step whose simulation throws (counted in BuildReport::exceptions); nothing thrown inside
/// the parallel loop escapes it. The report names the lowest such row and its message.
///
/// Checkpoints (BuildOptions::checkpoint_path, see build_checkpoint.hpp): nodes are built in
/// chunks of kBuildChunkNodes; every checkpoint_interval seconds (the first intervals shorter:
/// first_checkpoint_interval, doubling), when the build is cancelled and when it ends, the chunks
/// finished since the last write are appended to the checkpoint. A build
/// that finds a checkpoint of the same identity builds only the nodes it lacks; rows depend only
/// on their node and action, so a resumed build is bit-identical to an uninterrupted one.
///
/// Options and report: build_options.hpp. Inside (cpp/src/mdp): the steps are the compass gait's as a
/// Walker (simulation/compass_gait_walker.hpp), a node's rows walker_rows.hpp (every walker's), the
/// chunks, threads, checkpoint writes and progress around them chunked_build.hpp.

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// Canonical text naming everything a set of transitions depends on (stored in their files).
std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& simulator,
                                 const MeshSpec& mesh, const ActionSet& actions);
/// The same on a variable mesh (VariableMesh::describe: the spec's text at depth 0, so a depth-0
/// tree has the uniform build's identity).
std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& simulator,
                                 const VariableMesh& mesh, const ActionSet& actions);

Transitions build_transitions(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                              const SimulatorParams& simulator, const MeshSpec& mesh,
                              const ActionSet& actions, const BuildOptions& options = {});

/// On a variable mesh (variable_mesh.hpp): steps the rows of the nodes [landings.num_nodes,
/// mesh.num_nodes()) (every node the first time; after splits only the nodes they added) as
/// build_transitions steps them, and stores their landings (landings.hpp) instead of interpolating.
/// OpenMP over those nodes, one simulator per thread; `report`, if given, receives the faults
/// (exceptions, the lowest failed row) and built_nodes. With `sharing`, this process steps its
/// slice of the new nodes and then holds every process's rows (row_sharing.hpp; `report` is then
/// of its slice). Returns the rows of the new nodes. Throws as build_transitions for bad inputs.
/// No checkpoints (a refinement round's new nodes are few).
std::int64_t build_landings(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                            const SimulatorParams& simulator, const VariableMesh& mesh,
                            const ActionSet& actions, Landings& landings, int threads = 0,
                            BuildReport* report = nullptr, const RowSharing* sharing = nullptr);

/// The transitions of the landings on `mesh` (interpolate_landings: every row re-located and
/// re-weighted) with the variable mesh's identity. On a depth-0 tree they are build_transitions'
/// on mesh.spec(), bit for bit.
Transitions landing_transitions(const ModelParams& model, const ControlParams& control,
                                const Terrain& terrain, const SimulatorParams& simulator,
                                const VariableMesh& mesh, const ActionSet& actions, const Landings& landings,
                                int threads = 0);

/// Number of rows per outcome code (index: StepFailure code, kLeftMesh, kInvalidNode; size 256).
std::vector<std::int64_t> outcome_counts(const Transitions& transitions);

}  // namespace cgopt
