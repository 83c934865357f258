#include "cgopt/transition_builder.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <new>
#include <sstream>

#include "cgopt/build_checkpoint.hpp"
#include "cgopt/version.hpp"

namespace cgopt {

std::string transitions_identity(const ModelParams& model, const ControlParams& control,
                                 const Terrain& terrain, const SimulatorParams& sim,
                                 const MeshSpec& mesh, const ActionSet& actions) {
  std::ostringstream s;
  s.precision(17);
  s << "cgopt-transitions format=1 cgopt=" << kVersion << "\n";
  s << "model " << fields_text(model) << "\n";
  s << "control " << fields_text(control) << "\n";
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
  s << "simulator " << fields_text(sim.integrator) << " " << fields_text(sim) << "\n";
  s << "mesh " << mesh.describe() << "\n";
  s << "actions " << actions.describe() << "\n";
  return s.str();
}

namespace {
/// The lowest row one thread saw fail in the integrator, and why.
struct FirstFailure {
  std::int64_t row = -1;
  std::string message;
  void note(std::int64_t r, const std::string& m) {
    if (row < 0 || r < row) {
      row = r;
      message = m;
    }
  }
};
}  // namespace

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
  if (options.threads < 0 || options.threads > 1024)
    throw std::invalid_argument("build: threads must be in [0, 1024] (0: all cores), got " +
                                std::to_string(options.threads));
  if (!(options.progress_interval >= 0.0) || !(options.checkpoint_interval >= 0.0))
    throw std::invalid_argument("build: progress_interval and checkpoint_interval must be >= 0 s");
  Transitions T;
  T.resize(mesh.num_nodes(), actions.size());
  T.identity = transitions_identity(model, control, terrain, simulator, mesh_spec, actions);

  BuildReport local_report;
  BuildReport& report = options.report ? *options.report : local_report;
  report = BuildReport{};
  auto say = [&](const std::string& m) {
    if (options.log && !m.empty()) options.log(m);
  };

  const std::int64_t nodes = mesh.num_nodes();
  const int n_alpha = actions.num_alpha();
  const int A = T.num_actions;
  const std::int64_t total = T.num_rows();

  // The checkpoint: rows it holds are taken as they are; a checkpoint that cannot be written
  // only costs the ability to resume.
  std::vector<std::uint8_t> done(static_cast<std::size_t>(nodes), 0);
  std::unique_ptr<BuildCheckpoint> checkpoint;
  if (!options.checkpoint_path.empty()) {
    try {
      checkpoint = std::make_unique<BuildCheckpoint>(options.checkpoint_path, T, done, report.checkpoint);
    } catch (const std::exception& e) {
      checkpoint.reset();
      T.resize(nodes, A);
      done.assign(static_cast<std::size_t>(nodes), 0);
      report.checkpoint = std::string("checkpoint disabled: ") + e.what();
    }
    say(report.checkpoint);
  }
  // Chunks with a node still to build (a partly done chunk is built again: same rows).
  std::vector<std::int64_t> todo;
  for (std::int64_t k0 = 0; k0 < nodes; k0 += kBuildChunkNodes) {
    const std::int64_t k1 = std::min(nodes, k0 + kBuildChunkNodes);
    bool complete = true;
    for (std::int64_t k = k0; k < k1; ++k) complete = complete && done[k];
    if (complete) {
      report.resumed_nodes += k1 - k0;
    } else {
      todo.push_back(k0 / kBuildChunkNodes);
    }
  }
  const auto n_todo = static_cast<std::int64_t>(todo.size());

  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  std::atomic<std::int64_t> rows_done{report.resumed_nodes * A};
  std::atomic<bool> stop{false};
  std::atomic<bool> checkpointing{checkpoint != nullptr};
  bool cancelled = false;          // set by thread 0 only
  std::exception_ptr error;        // the first exception that escaped a chunk
  std::vector<std::int64_t> finished;  // chunks done since the last checkpoint write
  std::string checkpoint_error;
  std::int64_t records = 0, nodes_written = 0;
  std::vector<FirstFailure> first(threads);
  std::vector<std::int64_t> exceptions(threads, 0);
  auto last_report = std::chrono::steady_clock::now();
  auto last_checkpoint = last_report;

  // Appends the finished chunks; called by thread 0 inside the loop and after it.
  auto write_finished = [&] {
    if (!checkpointing.load()) return;
    std::vector<std::int64_t> batch;
#pragma omp critical(cgopt_build_finished)
    batch.swap(finished);
    try {
      for (std::int64_t c : batch) {
        const std::int64_t k0 = c * kBuildChunkNodes;
        const std::int64_t count = std::min(kBuildChunkNodes, nodes - k0);
        checkpoint->append(T, k0, count);
        ++records;
        nodes_written += count;
      }
    } catch (const std::exception& e) {
      checkpoint_error = e.what();
      checkpointing = false;
    }
  };

  // One simulator (one integrator) per thread, made here so a setup error throws outside OpenMP.
  std::vector<std::unique_ptr<StepSimulator>> pool;
  for (int t = 0; t < threads; ++t) pool.push_back(std::make_unique<StepSimulator>(model, control, terrain, simulator));

#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    StepSimulator& sim = *pool[tid];
    auto build_node = [&](std::int64_t k) {
      const MeshCoords mc = mesh.node_coords(k);
      WalkerState s;
      bool valid = true;
      try {
        s = WalkerState::from_mesh(model, terrain, mc);
      } catch (const std::invalid_argument&) {
        valid = false;
      }
      for (int j = 0; j < actions.num_impulse(); ++j) {
        if (!valid) {
          for (int i = 0; i < n_alpha; ++i) T.outcome[T.row(k, i + n_alpha * j)] = kInvalidNode;
          continue;
        }
        try {
          const PassiveSwing passive = sim.begin(s, actions.impulse[j]);
          for (int i = 0; i < n_alpha; ++i) {
            const std::int64_t r = T.row(k, i + n_alpha * j);
            const StepOutcome o = sim.finish(passive, actions.alpha_des[i]);
            if (!o.ok) {
              T.outcome[r] = static_cast<std::uint8_t>(o.failure);
              if (o.failure == StepFailure::kIntegratorFailure) first[tid].note(r, o.message);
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
        } catch (const std::bad_alloc&) {
          throw;
        } catch (const std::exception& e) {
          // The step could not be simulated: every row of this (node, impulse) is a failure.
          ++exceptions[tid];
          for (int i = 0; i < n_alpha; ++i) {
            const std::int64_t r = T.row(k, i + n_alpha * j);
            for (int v = 0; v < kSimplexVertices; ++v) {
              T.successor[kSimplexVertices * r + v] = v == 0 ? kFall : 0;
              T.weight[kSimplexVertices * r + v] = 0.0f;
            }
            T.reward[r] = 0.0;
            T.outcome[r] = static_cast<std::uint8_t>(StepFailure::kIntegratorFailure);
            first[tid].note(r, std::string("exception: ") + e.what());
          }
        }
      }
    };
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t ci = 0; ci < n_todo; ++ci) {
      if (stop.load(std::memory_order_relaxed)) continue;
      try {
        const std::int64_t k0 = todo[ci] * kBuildChunkNodes;
        const std::int64_t k1 = std::min(nodes, k0 + kBuildChunkNodes);
        for (std::int64_t k = k0; k < k1; ++k) build_node(k);
        const std::int64_t now_done = rows_done.fetch_add((k1 - k0) * A) + (k1 - k0) * A;
        if (checkpointing.load(std::memory_order_relaxed)) {
#pragma omp critical(cgopt_build_finished)
          finished.push_back(todo[ci]);
        }
        if (tid == 0) {
          const auto now = std::chrono::steady_clock::now();
          if (options.progress &&
              std::chrono::duration<double>(now - last_report).count() >= options.progress_interval) {
            last_report = now;
            if (!options.progress(now_done, total)) {
              cancelled = true;
              stop = true;
            }
          }
          if (std::chrono::duration<double>(now - last_checkpoint).count() >= options.checkpoint_interval) {
            last_checkpoint = now;
            write_finished();
          }
        }
      } catch (...) {
#pragma omp critical(cgopt_build_error)
        if (!error) error = std::current_exception();
        stop = true;
      }
    }
  }
  write_finished();  // the rest, also after a cancel or an error
  report.checkpoint_records = records;
  if (checkpoint) report.checkpoint_nodes = report.resumed_nodes + nodes_written;
  report.built_nodes = rows_done.load() / A - report.resumed_nodes;
  for (int t = 0; t < threads; ++t) {
    report.exceptions += exceptions[t];
    if (first[t].row >= 0 && (report.first_failure_row < 0 || first[t].row < report.first_failure_row)) {
      report.first_failure_row = first[t].row;
      report.first_failure_message = first[t].message;
    }
  }
  if (!checkpoint_error.empty()) {
    report.checkpoint += "; checkpoint writes stopped: " + checkpoint_error;
    say("checkpoint writes stopped: " + checkpoint_error);
  }
  if (error) std::rethrow_exception(error);
  if (cancelled) {
    std::string what = "transition build stopped by request";
    if (report.checkpoint_nodes > 0)
      what += "; " + std::to_string(report.checkpoint_nodes) + " of " + std::to_string(nodes) +
              " nodes are saved in the checkpoint " + checkpoint->path();
    throw BuildCancelled(what);
  }
  if (options.progress) options.progress(total, total);
  if (checkpoint && options.remove_checkpoint) checkpoint->remove();
  return T;
}

std::vector<std::int64_t> outcome_counts(const Transitions& t) {
  std::vector<std::int64_t> counts(256, 0);
  for (std::uint8_t o : t.outcome) ++counts[o];
  return counts;
}

}  // namespace cgopt
