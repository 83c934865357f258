#include "cgopt/mdp/transition_builder.hpp"

#include <cmath>
#include <memory>
#include <sstream>

#include <omp.h>

#include "cgopt/core/version.hpp"

#include "chunked_build.hpp"
#include "transition_rows.hpp"

namespace cgopt {

namespace {
std::string identity_text(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                          const SimulatorParams& sim, const std::string& mesh, const ActionSet& actions) {
  std::ostringstream s;
  s.precision(17);
  s << "cgopt-transitions format=1 cgopt=" << kVersion << "\n";
  s << "model " << fields_text(model) << "\n";
  s << "control " << fields_text(control) << "\n";
  s << "terrain " << terrain.describe() << "\n";
  s << "simulator " << fields_text(sim.integrator) << " " << fields_text(sim) << "\n";
  s << "mesh " << mesh << "\n";
  s << "actions " << actions.describe() << "\n";
  return s.str();
}

/// Validates the inputs of a build on `spec` (std::invalid_argument naming what is wrong).
void check_build_inputs(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                        const SimulatorParams& simulator, const MeshSpec& mesh_spec,
                        const ActionSet& actions) {
  model.validate();
  control.validate();
  simulator.validate();
  actions.validate();
  mesh_spec.validate();
  if (std::abs(mesh_spec.period() - terrain.period()) > 1e-12 * terrain.period()) {
    std::ostringstream s;
    s << "mesh x1 range [0, " << mesh_spec.period() << ") must equal the terrain period " << terrain.period();
    throw std::invalid_argument(s.str());
  }
}
}  // namespace

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim, const MeshSpec& mesh,
                                 const ActionSet& actions) {
  return identity_text(model, control, terrain, sim, mesh.describe(), actions);
}

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim, const VariableMesh& mesh,
                                 const ActionSet& actions) {
  return identity_text(model, control, terrain, sim, mesh.describe(), actions);
}

Transitions build_transitions(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                              const SimulatorParams& simulator, const MeshSpec& mesh_spec,
                              const ActionSet& actions, const BuildOptions& options) {
  check_build_inputs(model, control, terrain, simulator, mesh_spec, actions);
  const Mesh mesh(mesh_spec);
  Transitions T;
  detail::size_for_build(T, mesh.num_nodes(), actions.size(), options);
  T.identity = transitions_identity(model, control, terrain, simulator, mesh_spec, actions);

  BuildReport local_report;
  BuildReport& report = options.report ? *options.report : local_report;
  report = BuildReport{};
  detail::ChunkedBuild chunks(T, options, report);

  // One simulator (one integrator) per thread, made here so a setup error throws outside OpenMP.
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  std::vector<std::unique_ptr<StepSimulator>> pool;
  for (int t = 0; t < threads; ++t)
    pool.push_back(std::make_unique<StepSimulator>(model, control, terrain, simulator));
  const detail::NodeRows rows(model, mesh, actions, T);
  detail::build_node_rows(
      chunks, report, threads,
      [&](int thread, std::int64_t k, detail::RowFaults& faults) { rows.build(*pool[thread], k, faults); });
  return T;
}

std::int64_t build_landings(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                            const SimulatorParams& simulator, const VariableMesh& mesh,
                            const ActionSet& actions, Landings& landings, int threads, BuildReport* report) {
  check_build_inputs(model, control, terrain, simulator, mesh.spec(), actions);
  if (landings.num_nodes == 0) landings.num_columns = actions.size();
  if (landings.num_columns != actions.size())
    throw std::invalid_argument("build_landings: the landings have " + std::to_string(landings.num_columns) +
                                " columns, the actions " + std::to_string(actions.size()));
  const std::int64_t first = landings.num_nodes, end = mesh.num_nodes();
  landings.grow(end);
  const int t = threads > 0 ? threads : omp_get_max_threads();
  std::vector<std::unique_ptr<StepSimulator>> pool;
  for (int i = 0; i < t; ++i)
    pool.push_back(std::make_unique<StepSimulator>(model, control, terrain, simulator));
  const detail::NodeRows rows(model, mesh, actions, landings);
  std::vector<detail::RowFaults> faults(static_cast<std::size_t>(t));
#pragma omp parallel for schedule(dynamic, 16) num_threads(t)
  for (std::int64_t k = first; k < end; ++k) {
    const int thread = omp_get_thread_num();
    rows.build(*pool[static_cast<std::size_t>(thread)], k, faults[static_cast<std::size_t>(thread)]);
  }
  if (report) {
    detail::RowFaults all;
    for (const detail::RowFaults& f : faults) all.merge(f);
    *report = BuildReport{};
    report->built_nodes = end - first;
    report->exceptions = all.exceptions;
    report->first_failure_row = all.first_row;
    report->first_failure_message = all.first_message;
  }
  return (end - first) * actions.size();
}

Transitions landing_transitions(const ModelParams& model, const ControlParams& control,
                                const Terrain& terrain, const SimulatorParams& simulator,
                                const VariableMesh& mesh, const ActionSet& actions, const Landings& landings,
                                int threads) {
  Transitions T = interpolate_landings(landings, mesh, threads);
  T.identity = transitions_identity(model, control, terrain, simulator, mesh, actions);
  return T;
}

std::vector<std::int64_t> outcome_counts(const Transitions& t) {
  std::vector<std::int64_t> counts(256, 0);
  for (std::uint8_t o : t.outcome) ++counts[o];
  return counts;
}

}  // namespace cgopt
