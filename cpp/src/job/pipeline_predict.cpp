// The pipeline's predict stage: what the solved policy's chain says a trial will measure.
#include <ostream>

#include "cgopt/mdp/policy_ledger.hpp"
#include "cgopt/simulation/compass_gait_walker.hpp"

#include "pipeline_stages.hpp"
#include "stopwatch.hpp"

namespace cgopt::detail {

void predict_stage(const Config& c, const Terrain& terrain, const Transitions& T, const Solution& sol,
                   const RunOptions& opt, std::ostream& log, nlohmann::json& summary,
                   const VariableMesh* tree) {
  const auto t0 = std::chrono::steady_clock::now();
  const CompassGaitOnTerrain walker(c.model, control_measuring_work(c.control), terrain, c.simulator,
                                    c.actions);
  const Mesh mesh(c.mesh);
  const MeshCoords start = trial_start(c, sol.value, tree);
  Barycentric b;
  if (!(tree ? tree->interpolate(start, b) : mesh.interpolate(start, b)))
    return;  // a start off the mesh: nothing to say
  // Only what the chain reaches from the start's vertices matters to the prediction there.
  const std::vector<std::int64_t> from(b.node.begin(), b.node.end());
  const double gamma = c.solver.gamma;
  const PolicyLedger ledger =
      tree ? policy_ledger(walker, *tree, T, sol.policy, gamma, 1e-9, opt.threads, from)
           : policy_ledger(walker, mesh, T, sol.policy, gamma, 1e-9, opt.threads, from);
  const LedgerPrediction p = predict_at(ledger, b, c.model);
  summary["prediction"] = {{"discounted_distance", p.distance},
                           {"discounted_positive_work", p.work},
                           {"cost_of_transport", p.cost_of_transport},
                           {"stepped_nodes", ledger.stepped_nodes},
                           {"seconds", seconds_since(t0)}};
  if (opt.verbosity > 0)
    log << "predict: from the trial's start the chain expects " << p.distance << " m (discounted) for "
        << p.work << " J of positive work: cost of transport " << p.cost_of_transport << "\n";
}

}  // namespace cgopt::detail
