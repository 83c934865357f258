#include "cgopt/simulation/compass_gait_walker.hpp"

#include <cmath>
#include <exception>
#include <new>
#include <sstream>
#include <stdexcept>

#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/simulation/action_steps.hpp"
#include "cgopt/simulation/energy_ledger.hpp"

namespace cgopt {

namespace {
/// The deterministic walker's workspace: its thread's simulator.
struct SimulatorWorkspace final : WalkerWorkspace {
  explicit SimulatorWorkspace(const CompassGaitOnTerrain& w) : sim(w.simulator_on(w.terrain())) {}
  StepSimulator sim;
};

MeshCoords coords_of(const WalkerPoint& x) { return {x[0], x[1], x[2], x[3]}; }

bool finite(const MeshCoords& m) {
  return std::isfinite(m.x1) && std::isfinite(m.x2) && std::isfinite(m.dtheta1) && std::isfinite(m.dtheta2);
}

WalkerStep failed(std::uint8_t code) {
  WalkerStep s;
  s.failure = code;
  return s;
}

constexpr auto kIntegratorFailureCode = static_cast<std::uint8_t>(StepFailure::kIntegratorFailure);
}  // namespace

CompassGaitWalker::CompassGaitWalker(const ModelParams& model, const ControlParams& control,
                                     const SimulatorParams& simulator, const ActionSet& actions)
    : model_(model), control_(control), simulator_(simulator), actions_(actions) {
  model_.validate();
  control_.validate();
  simulator_.validate();
  actions_.validate();
}

std::vector<std::string> CompassGaitWalker::state_names() const { return {"x1", "x2", "dtheta1", "dtheta2"}; }

bool CompassGaitWalker::struck_on(const Terrain& ground, const MeshCoords& node) const {
  if (!finite(node)) return false;
  WalkerState s;
  try {
    s = WalkerState::from_mesh(model_, ground, node);
  } catch (const std::invalid_argument&) {
    return false;
  }
  // A push before the next strike makes the node a pushed strike's outcome, whose preimage depends
  // on the push: no test without it.
  if (model_.toe_off_timing == ToeOffTiming::kBeforeNextStrike) return true;
  // The plain strike's preimage; the question is physical, so the sequential test whatever the
  // model's toe-off test: did the leading toe move into the ground?
  ModelParams sequential = model_;
  sequential.toe_off = ToeOffModel::kSequential;
  const WalkerState pre = rewind(model_, s);
  const Eigen::Vector2d lead_normal(-ground.slope(s.x), 1.0), trail_normal(-ground.slope(pre.x), 1.0);
  return toe_off_strike(sequential, pre, 1e-9, lead_normal, trail_normal).airborne == AirborneReason::kNone;
}

std::string CompassGaitWalker::failure_name(std::uint8_t code) const {
  if (code == kInvalidState) return "invalid_node";
  if (code < kNumStepFailures) return to_string(static_cast<StepFailure>(code));
  return "failure_" + std::to_string(code);
}

std::string CompassGaitWalker::parameters_text() const {
  std::ostringstream s;
  s.precision(17);
  s << "model " << fields_text(model_) << "\n";
  s << "control " << fields_text(control_) << "\n";
  s << "simulator " << fields_text(simulator_.integrator) << " " << fields_text(simulator_) << "\n";
  s << "actions " << actions_.describe() << "\n";
  return s.str();
}

StepSimulator CompassGaitWalker::simulator_on(const Terrain& ground) const {
  StepSimulator sim(model_, control_, ground, simulator_);
  // The hip work's quadrature reads the integrator's dense output after each step: it leaves the
  // swing bit for bit as it was.
  sim.set_measure_hip_work(control_.charges_work());
  return sim;
}

WalkerStep CompassGaitWalker::walker_step(const StepOutcome& o, const Terrain& ground, bool relative,
                                          double next_x1, double impulse) const {
  if (!o.ok) return failed(static_cast<std::uint8_t>(o.failure));
  MeshCoords next = o.next.to_mesh(model_, ground);
  if (relative) next.x1 = next_x1;
  WalkerStep s;
  s.ok = true;
  s.next = WalkerPoint{next.x1, next.x2, next.dtheta1, next.dtheta2};
  s.distance = o.distance;
  s.duration = o.duration;
  if (control_.charges_work()) {
    const StepEnergy e = step_energy(model_, ground, o, impulse);
    s.work = e.toe_off_work + e.hip_positive_work;
    s.work_cost = control_.work_cost(s.work, model_.total_mass() * model_.g);
  }
  return s;
}

void CompassGaitWalker::step_node(StepSimulator& sim, const MeshCoords& node, bool relative, double next_x1,
                                  WalkerStep* out, NodeStepFaults& faults) const {
  const int n_alpha = actions_.num_alpha();
  WalkerState s;
  try {
    s = WalkerState::from_mesh(model_, sim.terrain(), node);
  } catch (const std::invalid_argument&) {
    for (int a = 0; a < actions_.size(); ++a) out[a] = failed(kInvalidState);
    return;
  }
  for (int j = 0; j < actions_.num_impulse(); ++j) {
    try {
      for_each_alpha_step(sim, s, actions_.impulse[j], actions_.alpha_des, [&](int i, const StepOutcome& o) {
        const int a = n_alpha * j + i;
        out[a] = walker_step(o, sim.terrain(), relative, next_x1, actions_.impulse[j]);
        if (o.failure == StepFailure::kIntegratorFailure) faults.note(a, o.message);
      });
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      // The step could not be simulated: every action of this impulse is a failure.
      ++faults.exceptions;
      for (int i = 0; i < n_alpha; ++i) {
        out[n_alpha * j + i] = failed(kIntegratorFailureCode);
        faults.note(n_alpha * j + i, std::string("exception: ") + e.what());
      }
    }
  }
}

WalkerStep CompassGaitWalker::step_one(StepSimulator& sim, const MeshCoords& node, int action, bool relative,
                                       double next_x1) const {
  if (action < 0 || action >= actions_.size())  // a caller's error, not the walker's failure
    throw std::invalid_argument("compass gait: action " + std::to_string(action) + " is not in [0, " +
                                std::to_string(actions_.size()) + ")");
  WalkerState s;
  try {
    s = WalkerState::from_mesh(model_, sim.terrain(), node);
  } catch (const std::invalid_argument&) {
    return failed(kInvalidState);
  }
  try {
    const Action act = actions_.action(action);
    return walker_step(sim.step(s, act), sim.terrain(), relative, next_x1, act.impulse);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception&) {
    return failed(kIntegratorFailureCode);
  }
}

CompassGaitOnTerrain::CompassGaitOnTerrain(const ModelParams& model, const ControlParams& control,
                                           const Terrain& terrain, const SimulatorParams& simulator,
                                           const ActionSet& actions)
    : CompassGaitWalker(model, control, simulator, actions), terrain_(terrain) {}

std::unique_ptr<WalkerWorkspace> CompassGaitOnTerrain::make_workspace() const {
  return std::make_unique<SimulatorWorkspace>(*this);
}

void CompassGaitOnTerrain::step_all(const WalkerPoint& x, double, WalkerWorkspace* workspace, WalkerStep* out,
                                    NodeStepFaults& faults) const {
  if (auto* w = dynamic_cast<SimulatorWorkspace*>(workspace)) {
    step_node(w->sim, coords_of(x), false, 0.0, out, faults);
    return;
  }
  SimulatorWorkspace own(*this);
  step_node(own.sim, coords_of(x), false, 0.0, out, faults);
}

WalkerStep CompassGaitOnTerrain::step(const WalkerPoint& x, int action, double) const {
  StepSimulator sim = simulator_on(terrain_);
  return step_one(sim, coords_of(x), action, false, 0.0);
}

bool CompassGaitOnTerrain::strike_produces(const WalkerPoint& x, double) const {
  return struck_on(terrain_, coords_of(x));
}

WalkerStep CompassGaitOnTerrain::step_in(WalkerWorkspace* workspace, const WalkerPoint& x, int action,
                                         double terrain_value) const {
  if (auto* w = dynamic_cast<SimulatorWorkspace*>(workspace))
    return step_one(w->sim, coords_of(x), action, false, 0.0);
  return step(x, action, terrain_value);
}

std::string CompassGaitOnTerrain::identity() const {
  return parameters_text() + "terrain " + terrain_.describe() + "\n";
}

CompassGaitOnStochasticTerrain::CompassGaitOnStochasticTerrain(const ModelParams& model,
                                                               const ControlParams& control,
                                                               const StochasticTerrainParams& terrain,
                                                               const SimulatorParams& simulator,
                                                               const ActionSet& actions)
    : CompassGaitWalker(model, control, simulator, actions), terrain_(terrain) {
  terrain_.validate();
  if (2.0 * model.leg_length() >= kStepGroundReach) {
    std::ostringstream s;
    s << "stochastic terrain: legs of " << model.leg_length() << " m reach beyond the step ground's "
      << kStepGroundReach << " m";
    throw std::invalid_argument(s.str());
  }
}

Terrain CompassGaitOnStochasticTerrain::ground(const MeshCoords& node, double terrain_value) const {
  const GroundProfile behind = node_ground_behind(terrain_, history_value(terrain_, node.x1), node.x2);
  return step_terrain(behind, ground_ahead(terrain_, terrain_value));
}

void CompassGaitOnStochasticTerrain::step_all(const WalkerPoint& x, double terrain_value, WalkerWorkspace*,
                                              WalkerStep* out, NodeStepFaults& faults) const {
  MeshCoords node = coords_of(x);
  if (!finite(node) || !std::isfinite(terrain_value)) {  // no ground to stand on
    for (int a = 0; a < num_actions(); ++a) out[a] = failed(kInvalidState);
    return;
  }
  StepSimulator sim = simulator_on(ground(node, terrain_value));
  node.x1 = 0.0;  // the stance toe stands at x = 0 of its step's ground
  step_node(sim, node, true, history_coordinate(terrain_, terrain_value), out, faults);
}

WalkerStep CompassGaitOnStochasticTerrain::step(const WalkerPoint& x, int action,
                                                double terrain_value) const {
  MeshCoords node = coords_of(x);
  if (!finite(node) || !std::isfinite(terrain_value)) return failed(kInvalidState);
  StepSimulator sim = simulator_on(ground(node, terrain_value));
  node.x1 = 0.0;
  return step_one(sim, node, action, true, history_coordinate(terrain_, terrain_value));
}

bool CompassGaitOnStochasticTerrain::strike_produces(const WalkerPoint& x, double) const {
  MeshCoords node = coords_of(x);
  if (!finite(node)) return false;
  // The strike that left the node happened on the ground behind it: that ground, continued ahead.
  const Terrain g = ground(node, history_value(terrain_, node.x1));
  node.x1 = 0.0;
  return struck_on(g, node);
}

std::string CompassGaitOnStochasticTerrain::identity() const {
  StochasticTerrainParams described = terrain_;
  described.seed = 0;  // the walks' seed does not change a step
  std::ostringstream s;
  s.precision(17);
  s << parameters_text() << "stochastic " << fields_text(described) << "\n";
  return s.str();
}

}  // namespace cgopt
