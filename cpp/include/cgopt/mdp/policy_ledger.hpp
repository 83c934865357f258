#pragma once
/// @file
/// What a solved policy's chain predicts of its walks besides its value: the expected discounted
/// distance and positive actuator work from every node, and so the cost of transport a trial of
/// the policy should measure (docs/actuation.md, "Cost of transport").
///
/// Each node's policy row keeps its successors and weights from the transitions; its distance and
/// work come from the walker's own step under the policy's action (the walker measures the work:
/// a CompassGaitWalker whose control charges work, control_measuring_work). A row that falls, or
/// left the mesh, earns nothing, as in value iteration. Both sums are evaluations of the same
/// linear chain, so for objective = cost_of_transport the value is distance - work_weight * work /
/// (M g) exactly, to the evaluation's tolerance.

#include <cstdint>
#include <vector>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/walker.hpp"

namespace cgopt {

struct PolicyLedger {
  std::vector<double> distance;  ///< per node: expected discounted distance [m]
  std::vector<double> work;      ///< per node: expected discounted positive actuator work [J]
  int sweeps = 0;                ///< evaluation sweeps until the residual fell below tol
};

/// The discounted values v = r + gamma P v of per-node rewards r on a policy's chain (the
/// one-action rows of policy_rows; a fall row earns its reward and stops). Jacobi sweeps until
/// max |v_new - v| <= tol. Throws std::invalid_argument for a block that is not whole, rows that
/// are not one action per node, a reward per node of the wrong size, gamma outside (0, 1) or
/// tol <= 0, and std::runtime_error after max_sweeps.
std::vector<double> evaluate_chain(const Transitions& chain, const std::vector<double>& reward, double gamma,
                                   double tol, int* sweeps = nullptr, int max_sweeps = 1000000);

/// The ledger of `policy` (an action per node of the whole transitions T, built on `mesh` for
/// `walker`): its distance and work per node, evaluated at discount gamma to tol.
PolicyLedger policy_ledger(const Walker& walker, const Mesh& mesh, const Transitions& T,
                           const std::vector<std::int32_t>& policy, double gamma, double tol = 1e-9,
                           int threads = 0);

/// The same control with each step's positive work measured: objective = cost_of_transport at its
/// work_weight, or at 0 (rewards unchanged) if it was distance.
ControlParams control_measuring_work(ControlParams control);

/// What the ledger predicts at a state interpolated with weights `b`: W / (M g D), the discounted
/// work per weight and distance (NaN where D <= 0).
struct LedgerPrediction {
  double distance = 0.0;           ///< [m]
  double work = 0.0;               ///< [J]
  double cost_of_transport = 0.0;  ///< work / (M g distance)
};
LedgerPrediction predict_at(const PolicyLedger& ledger, const Barycentric& b, const ModelParams& model);

}  // namespace cgopt
