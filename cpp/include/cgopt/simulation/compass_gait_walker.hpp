#pragma once
/// @file
/// The compass gait as a Walker (walker.hpp), so the transition builders, deterministic and
/// stochastic, step it as they step the rimless wheel. The state is the paper's post-collision
/// mesh coordinates (X1m, X2m, X3m, X4m) = (x1, x2, dtheta1, dtheta2) (walker_state.hpp), the
/// actions an ActionSet's (index i_alpha + num_alpha * i_impulse), a step StepSimulator's
/// (step_simulator.hpp), its failure codes StepFailure's, and a mesh node that is no
/// post-collision state (toes farther apart than two legs) is kInvalidState for every action.
///
/// step_all steps a node's actions as the paper's build always has: per impulse, the toe-off and
/// the swing up to the PD gate once (StepSimulator::begin), then each alpha_des from there
/// (for_each_alpha_step), bit for bit the outcomes of one step() per action. A step the integrator
/// cannot finish is a kIntegratorFailure with its message noted; a simulation that throws makes
/// every action of its impulse a kIntegratorFailure (NodeStepFaults::exceptions counts it).
///
/// The reward of a step is its distance, less what the control's objective charges for its work
/// (ControlParams::objective): under cost_of_transport the walker measures each step's positive
/// actuator work, the toe-off's work plus the hip torque's positive work (energy_ledger.hpp).
///
/// Two grounds:
/// - CompassGaitOnTerrain: one deterministic terrain; X1m is the stance toe's x on it, the next
///   state's read on the same terrain; the terrain sample is unused. Its workspace is one
///   StepSimulator (an integrator) per thread.
/// - CompassGaitOnStochasticTerrain: the ground drawn afresh at every step
///   (stochastic_terrain.hpp); the node stands with its stance toe at x = 0 on the ground behind it
///   (node_ground_behind of its X1m history coordinate and X2m), the sample's ground ahead, and the
///   next state's X1m is the history coordinate of the sample (stochastic_transitions.hpp). Each
///   (node, sample) is its own ground, so its own StepSimulator: no workspace.

#include <memory>
#include <string>
#include <vector>

#include "cgopt/model/action_set.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/stochastic_terrain.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// What the compass gait's two grounds share: the model, its control, the simulator's settings,
/// the actions, and the stepping of a node's actions from a simulator on the step's ground.
class CompassGaitWalker : public Walker {
 public:
  /// Validates every input (std::invalid_argument naming the bad value).
  CompassGaitWalker(const ModelParams& model, const ControlParams& control, const SimulatorParams& simulator,
                    const ActionSet& actions);

  std::string name() const override { return "compass_gait"; }
  int state_dims() const override { return 4; }
  std::vector<std::string> state_names() const override;
  int num_actions() const override { return actions_.size(); }
  /// A StepFailure's name, or "invalid_node" for kInvalidState.
  std::string failure_name(std::uint8_t code) const override;

  const ModelParams& model() const { return model_; }
  const ControlParams& control() const { return control_; }
  const SimulatorParams& simulator() const { return simulator_; }
  const ActionSet& actions() const { return actions_; }
  /// A simulator on `ground` for this walker's steps (measuring the hip work where the objective
  /// charges it).
  StepSimulator simulator_on(const Terrain& ground) const;

 protected:
  /// Every action's step from the node at mesh coordinates `node` on `sim`'s ground (see the file
  /// comment); a successful step's next X1m is `next_x1` if `relative`, else read on the ground.
  void step_node(StepSimulator& sim, const MeshCoords& node, bool relative, double next_x1, WalkerStep* out,
                 NodeStepFaults& faults) const;
  /// One action's step on `sim`'s ground (as step_node, one action); std::invalid_argument for an
  /// action out of range, as RimlessWheel::step.
  WalkerStep step_one(StepSimulator& sim, const MeshCoords& node, int action, bool relative,
                      double next_x1) const;
  /// The lines of the identity the grounds share: model, control, simulator, actions.
  std::string parameters_text() const;
  /// Whether a heel strike on `ground` can leave the walker at mesh coordinates `node`: the node is
  /// a valid state and, rewound to before a plain strike, its leading toe moves into the ground
  /// (the sequential toe-off test at a vanishing push, 1e-9 kg m/s, whatever the model's toe-off
  /// test). The mesh nodes that fail it, 15 % of the paper's mesh, are airborne at any push
  /// (docs/results.md, section 7). With toe_off_timing = before_next_strike a node is a pushed
  /// strike's outcome, whose preimage depends on the push: every valid node passes.
  bool struck_on(const Terrain& ground, const MeshCoords& node) const;

 private:
  /// The step's WalkerStep; its work (toe-off plus positive hip work, from the ledger) and the
  /// objective's charge for it where the objective charges work.
  WalkerStep walker_step(const StepOutcome& o, const Terrain& ground, bool relative, double next_x1,
                         double impulse) const;

  ModelParams model_;
  ControlParams control_;
  SimulatorParams simulator_;
  ActionSet actions_;
};

/// The compass gait on one deterministic terrain (the terrain sample unused).
class CompassGaitOnTerrain final : public CompassGaitWalker {
 public:
  CompassGaitOnTerrain(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                       const SimulatorParams& simulator, const ActionSet& actions);

  /// One StepSimulator on the terrain.
  std::unique_ptr<WalkerWorkspace> make_workspace() const override;
  void step_all(const WalkerPoint& x, double terrain_value, WalkerWorkspace* workspace, WalkerStep* out,
                NodeStepFaults& faults) const override;
  WalkerStep step(const WalkerPoint& x, int action, double terrain_value) const override;
  /// step() on the workspace's simulator.
  WalkerStep step_in(WalkerWorkspace* workspace, const WalkerPoint& x, int action,
                     double terrain_value) const override;
  std::string identity() const override;
  bool strike_produces(const WalkerPoint& x, double terrain_value) const override;

  const Terrain& terrain() const { return terrain_; }

 private:
  Terrain terrain_;
};

/// The compass gait on ground drawn afresh at every step (the terrain sample: the drawn value).
class CompassGaitOnStochasticTerrain final : public CompassGaitWalker {
 public:
  /// Also refuses legs that reach beyond the step ground (kStepGroundReach).
  CompassGaitOnStochasticTerrain(const ModelParams& model, const ControlParams& control,
                                 const StochasticTerrainParams& terrain, const SimulatorParams& simulator,
                                 const ActionSet& actions);

  void step_all(const WalkerPoint& x, double terrain_value, WalkerWorkspace* workspace, WalkerStep* out,
                NodeStepFaults& faults) const override;
  WalkerStep step(const WalkerPoint& x, int action, double terrain_value) const override;
  std::string identity() const override;
  /// On the ground of the strike that left the node: the ground behind it (its X1m history value),
  /// continued ahead; the terrain sample is unused (a step's own toe-off test, which reads the
  /// slope ahead of the stance toe, can differ per sample).
  bool strike_produces(const WalkerPoint& x, double terrain_value) const override;

  const StochasticTerrainParams& terrain() const { return terrain_; }

 private:
  /// The step's ground: behind the node (its X1m history coordinate and X2m), the sample's ahead.
  Terrain ground(const MeshCoords& node, double terrain_value) const;

  StochasticTerrainParams terrain_;
};

}  // namespace cgopt
