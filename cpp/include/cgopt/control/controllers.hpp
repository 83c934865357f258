#pragma once
/// @file
/// High-level controllers: at each post-collision state choose the action for the coming step.
///
///  - policy_controller(kPolicyBarycentric): the paper's policy execution, alpha_des (and impulse)
///    interpolated with the barycentric weights of the state's simplex from the nodes' actions,
///    leaving out vertices whose value is 0 (every action falls there, so their "action" is only
///    the tie-break; the remaining weights are renormalised). kPolicyBarycentricRaw keeps them, which on
///    flat ground already drags alpha_des toward the lowest action and trips the walker.
///  - policy_controller(kPolicyNearest): the action of the nearest node.
///  - value_lookahead_controller: simulate every candidate action from the actual state and take the
///    one with the best reward + gamma * interpolated value of where it lands (a fall scores 0; the
///    reward is the step's distance, less what the simulator's control charges for its positive work
///    under objective = cost_of_transport): the remedy for the interpolation failure of the paper's
///    Section IV (medium steps into gaps).
///  - one_step_planner: the paper's Section II-E: try the nominal alpha_des first, then a prescribed
///    sequence of alternatives, and take the first that completes the step.
///  - n_step_planner: exhaustive search over action sequences of n steps (n = 1..3) maximising
///    the distance walked without falling; the first action of the best sequence is taken.
/// A state outside the mesh has no policy: the policy controllers then use `fallback`. A table on a
/// refined mesh (PolicyTable::refined) is looked up on its leaves, as the uniform table on its cells.

#include <memory>
#include <vector>

#include "cgopt/control/controller_kind.hpp"
#include "cgopt/control/trial.hpp"
#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/variable_mesh.hpp"
#include "cgopt/model/action_set.hpp"
#include "cgopt/simulation/step_simulator.hpp"

namespace cgopt {

/// A solved policy on a mesh, with the data the controllers need.
struct PolicyTable {
  MeshSpec mesh;
  ActionSet actions;
  std::vector<std::int32_t> policy;  ///< action index per node
  std::vector<double> value;         ///< J per node [m]
  double gamma = 0.99;
  /// The refined mesh (variable_mesh.hpp) `policy` and `value` are of, whose spec is `mesh`; null:
  /// the uniform Mesh(mesh).
  std::shared_ptr<const VariableMesh> refined;
  std::int64_t num_nodes() const { return refined ? refined->num_nodes() : mesh.num_nodes(); }
  void validate() const;
};

/// `kind` is one of the policy_* kinds (is_policy_interpolation); any other is refused.
Controller policy_controller(const ModelParams& model, const Terrain& terrain,
                             std::shared_ptr<const PolicyTable> table, ControllerKind kind,
                             const Action& fallback);

/// The action policy_controller's controller takes at a state whose mesh coordinates
/// (WalkerState::to_mesh) are x: the same numbers, so an agent that observes only the mesh
/// coordinates acts as the controller does. `mesh` must be Mesh(table.mesh).
/// `kind` must be a policy interpolation (require_policy_interpolation checks it once).
Action policy_action(const Mesh& mesh, const PolicyTable& table, ControllerKind kind, const Action& fallback,
                     const std::array<double, kMeshDims>& x);
/// The same on the table's refined mesh (`mesh` must be *table.refined).
Action policy_action(const VariableMesh& mesh, const PolicyTable& table, ControllerKind kind,
                     const Action& fallback, const std::array<double, kMeshDims>& x);
/// Throws std::invalid_argument unless `kind` is one of the policy_* kinds.
void require_policy_interpolation(ControllerKind kind);

/// Uses its own StepSimulator (built from `simulator`'s parameters) to try the candidates.
Controller value_lookahead_controller(const StepSimulator& simulator,
                                      std::shared_ptr<const PolicyTable> table);

/// Candidate alpha_des values, tried in order; the impulse is fixed. If none completes the step,
/// the first (nominal) one is returned.
Controller one_step_planner(const StepSimulator& simulator, std::vector<double> alpha_sequence,
                            double impulse);
/// The paper's sequence: 28 deg, then 28 -+ 1, -+ 2, ... deg up to `spread` degrees away.
std::vector<double> paper_one_step_sequence(double nominal_deg = 28.0, double spread_deg = 15.0,
                                            double step_deg = 1.0);

Controller n_step_planner(const StepSimulator& simulator, const ActionSet& actions, int horizon);

}  // namespace cgopt
