#include "cgopt/transition_builder.hpp"

#include <omp.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <sstream>

#include "cgopt/version.hpp"

namespace cgopt {

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim,
                                 const MeshSpec& mesh, const ActionSet& actions) {
  std::ostringstream s;
  s.precision(17);
  s << "cgopt-transitions format=1 cgopt=" << kVersion << "\n";
  s << "model m=" << model.m << " mh=" << model.mh << " a=" << model.a << " b=" << model.b
    << " g=" << model.g << "\n";
  s << "control kp=" << control.kp << " kd=" << control.kd << "\n";
  s << "terrain period=" << terrain.period() << " grade=" << terrain.grade() << " knots=";
  for (std::size_t i = 0; i < terrain.knot_x().size(); ++i)
    s << (i ? "," : "") << terrain.knot_x()[i] << ":" << terrain.knot_h()[i];
  s << " gaps=";
  for (std::size_t i = 0; i < terrain.gaps().size(); ++i)
    s << (i ? "," : "") << terrain.gaps()[i].start << ":" << terrain.gaps()[i].end;
  s << " steps=";
  for (std::size_t i = 0; i < terrain.steps().size(); ++i)
    s << (i ? "," : "") << terrain.steps()[i].x << ":" << terrain.steps()[i].jump;
  s << "\n";
  const IntegratorParams& ip = sim.integrator;
  s << "simulator integrator=" << to_string(ip.kind) << " rtol=" << ip.rtol << " atol=" << ip.atol
    << " max_step=" << ip.max_step << " graze_samples=" << ip.graze_samples
    << " max_internal_steps=" << ip.max_internal_steps << " max_step_time=" << sim.max_step_time << "\n";
  s << "mesh " << mesh.describe() << "\n";
  s << "actions " << actions.describe() << "\n";
  return s.str();
}

Transitions build_transitions(const ModelParams& model, const ControlParams& control,
                              const Terrain& terrain, const SimulatorParams& simulator,
                              const MeshSpec& mesh_spec, const ActionSet& actions,
                              const BuildOptions& options) {
  model.validate();
  control.validate();
  simulator.validate();
  actions.validate();
  const Mesh mesh(mesh_spec);
  if (std::abs(mesh_spec.period() - terrain.period()) > 1e-12 * terrain.period()) {
    std::ostringstream s;
    s << "mesh x1 range [0, " << mesh_spec.period() << ") must equal the terrain period "
      << terrain.period();
    throw std::invalid_argument(s.str());
  }
  Transitions T;
  T.resize(mesh.num_nodes(), actions.size());
  T.identity = transitions_identity(model, control, terrain, simulator, mesh_spec, actions);

  const std::int64_t nodes = mesh.num_nodes();
  const int n_alpha = actions.num_alpha();
  const std::int64_t total = T.num_rows();
  std::atomic<std::int64_t> done{0};
  std::atomic<bool> cancelled{false};
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  auto last_report = std::chrono::steady_clock::now();

  // One simulator (one integrator) per thread, made here so a setup error throws outside OpenMP.
  std::vector<std::unique_ptr<StepSimulator>> pool;
  for (int t = 0; t < threads; ++t) pool.push_back(std::make_unique<StepSimulator>(model, control, terrain, simulator));

#pragma omp parallel num_threads(threads)
  {
    StepSimulator& sim = *pool[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 16)
    for (std::int64_t k = 0; k < nodes; ++k) {
      if (cancelled.load(std::memory_order_relaxed)) continue;
      const MeshCoords mc = mesh.node_coords(k);
      WalkerState s;
      bool valid = true;
      try {
        s = WalkerState::from_mesh(model, terrain, mc);
      } catch (const std::invalid_argument&) {
        valid = false;
      }
      for (int j = 0; j < actions.num_impulse(); ++j) {
        PassiveSwing passive;
        if (valid) passive = sim.begin(s, actions.impulse[j]);
        for (int i = 0; i < n_alpha; ++i) {
          const std::int64_t r = T.row(k, i + n_alpha * j);
          if (!valid) {
            T.outcome[r] = kInvalidNode;
            continue;
          }
          const StepOutcome o = sim.finish(passive, actions.alpha_des[i]);
          if (!o.ok) {
            T.outcome[r] = static_cast<std::uint8_t>(o.failure);
            continue;
          }
          Barycentric b;
          if (!mesh.interpolate(o.next.to_mesh(model, terrain), b)) {
            T.outcome[r] = kLeftMesh;
            continue;
          }
          for (int v = 0; v < kSimplexVertices; ++v) {
            T.successor[kSimplexVertices * r + v] = b.node[v];
            T.weight[kSimplexVertices * r + v] = static_cast<float>(b.weight[v]);
          }
          T.reward[r] = o.distance;
          T.outcome[r] = static_cast<std::uint8_t>(StepFailure::kNone);
        }
      }
      const std::int64_t now_done = done.fetch_add(T.num_actions, std::memory_order_relaxed) + T.num_actions;
      if (options.progress && omp_get_thread_num() == 0) {
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last_report).count() >= options.progress_interval) {
          last_report = now;
          if (!options.progress(now_done, total)) cancelled = true;
        }
      }
    }
  }
  if (cancelled) throw BuildCancelled("transition build stopped by request");
  if (options.progress) options.progress(total, total);
  return T;
}

std::vector<std::int64_t> outcome_counts(const Transitions& t) {
  std::vector<std::int64_t> counts(256, 0);
  for (std::uint8_t o : t.outcome) ++counts[o];
  return counts;
}

}  // namespace cgopt
