#include "walker_rows.hpp"

#include <omp.h>

namespace cgopt::detail {

void RowFaults::note(std::int64_t row, const std::string& message) {
  if (first_row < 0 || row < first_row) {
    first_row = row;
    first_message = message;
  }
}

void RowFaults::merge(const RowFaults& other) {
  exceptions += other.exceptions;
  if (other.first_row >= 0) note(other.first_row, other.first_message);
}

void WalkerRows::store(std::int64_t r, const WalkerStep& step) const {
  if (L_) {
    L_->set(r, step.ok, step.failure, step.next, step.reward());
    return;
  }
  Barycentric b;
  const bool landed = step.ok && mesh_->interpolate(step.next, b);
  std::int32_t* succ = &T_->successor[kSimplexVertices * r];
  float* w = &T_->weight[kSimplexVertices * r];
  for (int v = 0; v < kSimplexVertices; ++v) {
    succ[v] = landed ? b.node[v] : (v == 0 ? kFall : 0);
    w[v] = landed ? static_cast<float>(b.weight[v]) : 0.0f;
  }
  T_->reward[r] = landed ? step.reward() : 0.0;
  T_->outcome[r] = landed ? 0 : (step.ok ? kLeftMesh : step.failure);
}

void WalkerRows::build(WalkerWorkspace* workspace, std::int64_t k, RowFaults& faults) const {
  const int K = static_cast<int>(samples_.size());
  const int actions = walker_.num_actions();
  const WalkerPoint x = tree_ ? tree_->node_point(k) : mesh_->node_point(k);
  auto row = [&](int a, int s) { return T_ ? T_->row(k, a * K + s) : L_->row(k, a * K + s); };
  std::vector<WalkerStep> steps(static_cast<std::size_t>(actions));
  for (int s = 0; s < K; ++s) {
    NodeStepFaults node_faults;
    walker_.step_all(x, samples_[s].value, workspace, steps.data(), node_faults);
    for (int a = 0; a < actions; ++a) store(row(a, s), steps[static_cast<std::size_t>(a)]);
    faults.exceptions += node_faults.exceptions;
    if (node_faults.first_action >= 0)
      faults.note(row(node_faults.first_action, s), node_faults.first_message);
  }
}

std::vector<std::unique_ptr<WalkerWorkspace>> make_workspaces(const Walker& walker, int threads) {
  std::vector<std::unique_ptr<WalkerWorkspace>> pool;
  for (int t = 0; t < threads; ++t) pool.push_back(walker.make_workspace());
  return pool;
}

void build_walker_rows(const Walker& walker, const std::vector<TerrainSample>& samples, const Mesh& mesh,
                       const BuildOptions& options, Transitions& T) {
  BuildReport local_report;
  BuildReport& report = options.report ? *options.report : local_report;
  report = BuildReport{};
  ChunkedBuild chunks(T, options, report);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const auto pool = make_workspaces(walker, threads);
  const WalkerRows rows(walker, samples, mesh, T);
  std::vector<RowFaults> faults(static_cast<std::size_t>(threads));
  chunks.run(threads, [&](int thread, std::int64_t k) {
    const auto t = static_cast<std::size_t>(thread);
    rows.build(pool[t].get(), k, faults[t]);
  });
  RowFaults all;
  for (const RowFaults& f : faults) all.merge(f);
  report.exceptions = all.exceptions;
  // A block's rows are numbered from its first node: the report names the MDP's row.
  report.first_failure_row = all.first_row < 0 ? -1 : chunks.first_row() + all.first_row;
  report.first_failure_message = all.first_message;
  chunks.finish();
}

std::int64_t simulate_walker_rows(const Walker& walker, const std::vector<TerrainSample>& samples,
                                  const VariableMesh& mesh, Landings& landings, int threads,
                                  BuildReport* report, const RowSharing* sharing) {
  const int columns = walker.num_actions() * static_cast<int>(samples.size());
  if (landings.num_nodes == 0) landings.num_columns = columns;
  const std::int64_t first = landings.num_nodes, end = mesh.num_nodes();
  landings.grow(end);
  const auto [mine, mine_end] = my_rows(sharing, first, end);
  const int t = threads > 0 ? threads : omp_get_max_threads();
  const auto pool = make_workspaces(walker, t);
  const WalkerRows rows(walker, samples, mesh, landings);
  std::vector<RowFaults> faults(static_cast<std::size_t>(t));
#pragma omp parallel for schedule(dynamic, 16) num_threads(t)
  for (std::int64_t k = mine; k < mine_end; ++k) {
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    rows.build(pool[thread].get(), k, faults[thread]);
  }
  if (sharing) sharing->share(landings, first, end - first);
  if (report) {
    RowFaults all;
    for (const RowFaults& f : faults) all.merge(f);
    *report = BuildReport{};
    report->built_nodes = mine_end - mine;
    report->exceptions = all.exceptions;
    report->first_failure_row = all.first_row;
    report->first_failure_message = all.first_message;
  }
  return (end - first) * columns;
}

}  // namespace cgopt::detail
