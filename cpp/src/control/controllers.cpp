#include "cgopt/control/controllers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cgopt/core/units.hpp"
#include "cgopt/simulation/action_steps.hpp"
#include "cgopt/simulation/energy_ledger.hpp"

namespace cgopt {

void PolicyTable::validate() const {
  mesh.validate();
  actions.validate();
  require_node_entries("policy table", mesh, refined.get(), policy.size(), "policy");
  if (!value.empty()) require_node_entries("policy table", mesh, refined.get(), value.size(), "value");
  for (std::int32_t a : policy)
    if (a < 0 || a >= actions.size()) throw std::invalid_argument("policy table: action index out of range");
  for (double v : value)
    if (!std::isfinite(v)) throw std::invalid_argument("policy table: value must be finite");
  if (!(gamma > 0.0 && gamma < 1.0)) throw std::invalid_argument("policy table: gamma must be in (0, 1)");
}

namespace {
/// The planners' own simulator: the parameters of `like`, its own integrator (hip-work
/// measurement off), so that planning does not disturb the trial's simulator.
std::shared_ptr<StepSimulator> own_simulator(const StepSimulator& like) {
  return std::make_shared<StepSimulator>(like.model(), like.control(), like.terrain(), like.params());
}

std::array<double, kMeshDims> mesh_point(const ModelParams& model, const Terrain& terrain,
                                         const WalkerState& s) {
  const MeshCoords m = s.to_mesh(model, terrain);
  return {m.x1, m.x2, m.dtheta1, m.dtheta2};
}

/// Interpolated value of a post-collision state (0 outside the mesh: the fall state).
template <class AnyMesh>
double interpolated_value(const AnyMesh& mesh, const PolicyTable& table, const ModelParams& model,
                          const Terrain& terrain, const WalkerState& s) {
  Barycentric b;
  if (!mesh.interpolate(mesh_point(model, terrain, s), b)) return 0.0;
  double v = 0.0;
  for (int k = 0; k < kSimplexVertices; ++k) v += b.weight[k] * table.value[b.node[k]];
  return v;
}

template <class AnyMesh>
Action policy_action_on(const AnyMesh& mesh, const PolicyTable& table, ControllerKind kind,
                        const Action& fallback, const std::array<double, kMeshDims>& x) {
  if (kind == ControllerKind::kPolicyNearest) {
    const std::int64_t k = mesh.nearest_node(x);
    return k < 0 ? fallback : table.actions.action(table.policy[k]);
  }
  Barycentric b;
  if (!mesh.interpolate(x, b)) return fallback;
  const bool skip_failing = kind == ControllerKind::kPolicyBarycentric && !table.value.empty();
  Action a{0.0, 0.0};
  double total = 0.0;
  for (int v = 0; v < kSimplexVertices; ++v) {
    if (skip_failing && table.value[b.node[v]] <= 0.0) continue;
    const Action av = table.actions.action(table.policy[b.node[v]]);
    a.alpha_des += b.weight[v] * av.alpha_des;
    a.impulse += b.weight[v] * av.impulse;
    total += b.weight[v];
  }
  if (total <= 0.0) return fallback;
  a.alpha_des /= total;
  a.impulse /= total;
  return a;
}

/// A copy of the table's lookup mesh: the refined one, else Mesh(table.mesh), for a controller to keep.
template <class Make>
auto with_lookup_mesh(const std::shared_ptr<const PolicyTable>& table, Make&& make) {
  if (table->refined) return make(table->refined);
  return make(std::make_shared<const Mesh>(table->mesh));
}
}  // namespace

void require_policy_interpolation(ControllerKind kind) {
  if (!is_policy_interpolation(kind))
    throw std::invalid_argument("'" + to_string(kind) +
                                "' is not a policy interpolation; allowed: policy_barycentric, "
                                "policy_barycentric_raw, policy_nearest");
}

Action policy_action(const Mesh& mesh, const PolicyTable& table, ControllerKind kind, const Action& fallback,
                     const std::array<double, kMeshDims>& x) {
  return policy_action_on(mesh, table, kind, fallback, x);
}

Action policy_action(const VariableMesh& mesh, const PolicyTable& table, ControllerKind kind,
                     const Action& fallback, const std::array<double, kMeshDims>& x) {
  return policy_action_on(mesh, table, kind, fallback, x);
}

Controller policy_controller(const ModelParams& model, const Terrain& terrain,
                             std::shared_ptr<const PolicyTable> table, ControllerKind kind,
                             const Action& fallback) {
  require_policy_interpolation(kind);
  table->validate();
  return with_lookup_mesh(table, [&](auto mesh) -> Controller {
    return [model, terrain, table, mesh, kind, fallback](const WalkerState& s) {
      return policy_action_on(*mesh, *table, kind, fallback, mesh_point(model, terrain, s));
    };
  });
}

Controller value_lookahead_controller(const StepSimulator& simulator,
                                      std::shared_ptr<const PolicyTable> table) {
  table->validate();
  if (table->value.empty()) throw std::invalid_argument("value lookahead needs the value function");
  auto sim = own_simulator(simulator);
  // A step is scored by the reward the value was solved for: its distance, less what the
  // objective charges for its positive work (measured from the dense output: no step changes).
  const bool charged = sim->control().charges_work();
  sim->set_measure_hip_work(charged);
  const auto reward = [sim, charged](const StepOutcome& o, double impulse) {
    if (!charged) return o.distance;
    const StepEnergy e = step_energy(sim->model(), sim->terrain(), o, impulse);
    return o.distance - sim->control().work_cost(e.toe_off_work + e.hip_positive_work,
                                                 sim->model().total_mass() * sim->model().g);
  };
  return with_lookup_mesh(table, [&](auto mesh) -> Controller {
    return [sim, mesh, table, reward](const WalkerState& s) {
      double best = -std::numeric_limits<double>::infinity();
      Action best_action = table->actions.action(0);
      for_each_action_step(*sim, s, table->actions, [&](int i, int j, const StepOutcome& o) {
        const double q =
            o.ok ? reward(o, table->actions.impulse[j]) +
                       table->gamma * interpolated_value(*mesh, *table, sim->model(), sim->terrain(), o.next)
                 : 0.0;
        if (q > best) {
          best = q;
          best_action = Action{table->actions.alpha_des[i], table->actions.impulse[j]};
        }
      });
      return best_action;
    };
  });
}

std::vector<double> paper_one_step_sequence(double nominal_deg, double spread_deg, double step_deg) {
  if (!(step_deg > 0.0) || !(spread_deg >= 0.0))
    throw std::invalid_argument("one-step sequence: need step > 0, spread >= 0");
  if (!std::isfinite(nominal_deg) || !(spread_deg / step_deg <= 10000.0))
    throw std::invalid_argument("one-step sequence: need a finite nominal and at most 10000 steps each way");
  std::vector<double> seq{nominal_deg * kDeg};
  for (double d = step_deg; d <= spread_deg + 1e-9; d += step_deg) {
    seq.push_back((nominal_deg - d) * kDeg);
    seq.push_back((nominal_deg + d) * kDeg);
  }
  return seq;
}

Controller one_step_planner(const StepSimulator& simulator, std::vector<double> alpha_sequence,
                            double impulse) {
  if (alpha_sequence.empty()) throw std::invalid_argument("one-step planner: empty alpha sequence");
  for (double a : alpha_sequence) Action{a, impulse}.validate();
  auto sim = own_simulator(simulator);
  return [sim, alpha_sequence, impulse](const WalkerState& s) {
    Action chosen{alpha_sequence.front(), impulse};
    for_each_alpha_step(*sim, s, impulse, alpha_sequence, [&](int i, const StepOutcome& o) {
      if (o.ok) chosen.alpha_des = alpha_sequence[i];
      return !o.ok;  // the first that completes the step
    });
    return chosen;
  };
}

namespace {
/// Best distance over `depth` more steps from s (a failed step ends the sequence).
double best_distance(StepSimulator& sim, const ActionSet& actions, const WalkerState& s, int depth) {
  if (depth == 0) return 0.0;
  double best = 0.0;
  for_each_action_step(sim, s, actions, [&](int, int, const StepOutcome& o) {
    if (o.ok) best = std::max(best, o.distance + best_distance(sim, actions, o.next, depth - 1));
  });
  return best;
}
}  // namespace

Controller n_step_planner(const StepSimulator& simulator, const ActionSet& actions, int horizon) {
  actions.validate();
  if (horizon < 1 || horizon > 3) throw std::invalid_argument("n-step planner: horizon must be 1, 2 or 3");
  auto sim = own_simulator(simulator);
  return [sim, actions, horizon](const WalkerState& s) {
    double best = -1.0;
    Action best_action = actions.action(0);
    for_each_action_step(*sim, s, actions, [&](int i, int j, const StepOutcome& o) {
      if (!o.ok) return;
      // Prefer sequences that survive all n steps, then longer distance.
      const double d = o.distance + best_distance(*sim, actions, o.next, horizon - 1);
      if (d > best) {
        best = d;
        best_action = Action{actions.alpha_des[i], actions.impulse[j]};
      }
    });
    return best_action;
  };
}

}  // namespace cgopt
