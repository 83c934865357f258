#pragma once
/// @file
/// The step-to-step MDP on stochastic terrain (stochastic_terrain.hpp): the state is the
/// post-collision (X2, X3, X4) on the ground behind the node (the reference ground, or with
/// history_nodes > 1 the previous step's ground, its drawn value in the X1m slot), and each
/// (node, action) has K terrain samples, each a simulated step on its own ground with barycentric
/// successors (whose X1m is the history coordinate of the sample's value).
///
/// Storage: the K sample rows of action a are columns a K + s of an ordinary Transitions (so its
/// file format, checkpoints, validation and the OpenMP chunked build are the deterministic ones);
/// the row of (node, a) is the probability mix sum_s w_s (sample row s). Merging the mix into one
/// sparse row with duplicate successors summed is stochastic_mdp.hpp's (Python:
/// cgopt.metastability).
///
/// The mesh: MeshSpec's X1m dimension holds history_nodes nodes at coordinates 0, 1, ... (its
/// "period" history_nodes is never wrapped across: coordinates are clamped to the end nodes);
/// X2m..X4m are the caller's. With sd = 0 every sample row is the deterministic build's row on
/// the reference ground (the slope plane, or level ground).

#include <vector>

#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

namespace cgopt {

struct StochasticTransitions {
  Transitions samples;                 ///< num_actions = actions * K; column a * K + s
  std::vector<TerrainSample> terrain;  ///< the K samples (value, probability)
  int num_actions = 0;                 ///< actions of the MDP (samples.num_actions / K)
  int num_samples() const { return static_cast<int>(terrain.size()); }
};

/// The stochastic mesh: `spec`'s X2m..X4m with history_nodes X1m nodes over [0, history_nodes).
MeshSpec stochastic_mesh(const MeshSpec& spec, int history_nodes = 1);

/// The reference ground of the mesh nodes as a Terrain: reference_ground_behind, and ahead the
/// mean sample's ground (the deterministic limit sd -> 0).
Terrain reference_step_terrain(const StochasticTerrainParams& params);

/// transitions_identity on the reference terrain, plus the stochastic model and its samples.
std::string stochastic_transitions_identity(const ModelParams& model, const ControlParams& control,
                                            const StochasticTerrainParams& terrain,
                                            const SimulatorParams& simulator, const MeshSpec& mesh,
                                            const ActionSet& actions);

/// One simulated step per (node, action, terrain sample); OpenMP, checkpoints, progress and
/// faults as build_transitions (transition_builder.hpp). `mesh` is passed through
/// stochastic_mesh(). Throws std::invalid_argument naming a bad input (legs too long for the
/// step ground's reach, more than kMaxActions sample columns).
StochasticTransitions build_stochastic_transitions(const ModelParams& model, const ControlParams& control,
                                                   const StochasticTerrainParams& terrain,
                                                   const SimulatorParams& simulator, const MeshSpec& mesh,
                                                   const ActionSet& actions,
                                                   const BuildOptions& options = {});

}  // namespace cgopt
