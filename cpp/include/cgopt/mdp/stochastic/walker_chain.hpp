#pragma once
/// @file
/// The stochastic-terrain chain of any Walker (walker.hpp) on a mesh of the walker's dimension:
/// for every node, action and terrain sample, one walker step from the node's state on that
/// sample, its next state interpolated barycentrically (Mesh::interpolate, Kuhn triangulation in
/// the mesh's dimensions). Stored as stochastic_transitions.hpp stores the compass gait's: the K
/// sample rows of action a in columns a K + s of an ordinary Transitions, built by the same
/// chunked OpenMP builder, so merge_terrain_samples, policy_chain, solve_stochastic_policy and the
/// first-passage analysis (first_passage.hpp) take it unchanged.
///
/// A failed step is a fall row with the walker's failure code as outcome; a step whose next state
/// lies outside the mesh box is a fall with outcome kLeftMesh (the chain's absorbing state).

#include <string>
#include <vector>

#include "cgopt/mdp/build_options.hpp"
#include "cgopt/mdp/landings.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/row_sharing.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"

namespace cgopt {

/// What the chain is built from, as canonical text (the transitions' identity).
std::string walker_transitions_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                        const MeshSpec& mesh);
/// The same on a variable mesh (VariableMesh::describe: the spec's text at depth 0).
std::string walker_transitions_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                        const VariableMesh& mesh);

/// Throws std::invalid_argument unless mesh.dims == walker.state_dims(), the samples are
/// non-empty with weights >= 0, and actions x samples <= kMaxActions; `options` as
/// build_transitions (threads, progress, checkpoint, node range).
StochasticTransitions build_walker_transitions(const Walker& walker,
                                               const std::vector<TerrainSample>& samples,
                                               const MeshSpec& mesh, const BuildOptions& options = {});

/// The one sample of a deterministic walker (one that reads its own terrain and ignores the sample,
/// as RimlessWheelOnTerrain): value 0, weight 1. Its chain has one column per action: the
/// deterministic MDP that value_iteration (value_iteration.hpp) solves.
const std::vector<TerrainSample>& deterministic_walker_samples();
/// build_walker_transitions(walker, deterministic_walker_samples(), mesh, options).samples.
Transitions build_deterministic_walker_transitions(const Walker& walker, const MeshSpec& mesh,
                                                   const BuildOptions& options = {});

/// On a variable mesh (variable_mesh.hpp, landings.hpp): steps the rows of the nodes
/// [landings.num_nodes, mesh.num_nodes()) (every node the first time; after splits, only the nodes
/// they added) and stores their landings, columns a K + s as above. Returns the rows of the new
/// nodes. Throws as build_walker_transitions for a bad walker, mesh or samples. OpenMP over the
/// nodes; with `sharing`, this process steps its slice of them and then holds every process's
/// rows (row_sharing.hpp).
std::int64_t simulate_walker_landings(const Walker& walker, const std::vector<TerrainSample>& samples,
                                      const VariableMesh& mesh, Landings& landings, int threads = 0,
                                      const RowSharing* sharing = nullptr);

/// The chain of the landings on `mesh` (interpolate_landings: every row re-located and
/// re-weighted), with walker_transitions_identity(walker, samples, mesh). On a depth-0 tree its rows
/// and identity are build_walker_transitions' on mesh.spec(), bit for bit.
StochasticTransitions walker_transitions(const Walker& walker, const std::vector<TerrainSample>& samples,
                                         const VariableMesh& mesh, const Landings& landings, int threads = 0);

}  // namespace cgopt
