#include "transition_rows.hpp"

#include <exception>
#include <new>
#include <stdexcept>

#include "cgopt/simulation/action_steps.hpp"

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

void NodeRows::fail(std::int64_t r, std::uint8_t outcome) const {
  if (L_) {
    L_->set(r, false, outcome, WalkerPoint{}, 0.0);
    return;
  }
  for (int v = 0; v < kSimplexVertices; ++v) {
    T_->successor[kSimplexVertices * r + v] = v == 0 ? kFall : 0;
    T_->weight[kSimplexVertices * r + v] = 0.0f;
  }
  T_->reward[r] = 0.0;
  T_->outcome[r] = outcome;
}

void NodeRows::store(std::int64_t r, const StepOutcome& o, const Terrain& terrain, const RowLayout& layout,
                     RowFaults& faults) const {
  if (!o.ok) {
    if (L_)
      L_->set(r, false, static_cast<std::uint8_t>(o.failure), WalkerPoint{}, 0.0);
    else
      T_->outcome[r] = static_cast<std::uint8_t>(o.failure);
    if (o.failure == StepFailure::kIntegratorFailure) faults.note(r, o.message);
    return;
  }
  MeshCoords next = o.next.to_mesh(model_, terrain);
  if (layout.relative) next.x1 = layout.next_x1;
  if (L_) {
    L_->set(r, true, 0, WalkerPoint{next.x1, next.x2, next.dtheta1, next.dtheta2}, o.distance);
    return;
  }
  Barycentric b;
  if (!mesh_->interpolate(next, b)) {
    T_->outcome[r] = kLeftMesh;
    return;
  }
  for (int v = 0; v < kSimplexVertices; ++v) {
    T_->successor[kSimplexVertices * r + v] = b.node[v];
    T_->weight[kSimplexVertices * r + v] = static_cast<float>(b.weight[v]);
  }
  T_->reward[r] = o.distance;
  T_->outcome[r] = static_cast<std::uint8_t>(StepFailure::kNone);
}

void NodeRows::build(StepSimulator& sim, std::int64_t k, RowFaults& faults, RowLayout layout) const {
  const int n_alpha = actions_.num_alpha();
  MeshCoords mc = tree_ ? tree_->node_coords(k) : mesh_->node_coords(k);
  if (layout.relative) mc.x1 = 0.0;
  WalkerState s;
  bool valid = true;
  try {
    s = WalkerState::from_mesh(model_, sim.terrain(), mc);
  } catch (const std::invalid_argument&) {
    valid = false;
  }
  for (int j = 0; j < actions_.num_impulse(); ++j) {
    // The row of impulse j and alpha_des i.
    auto row = [&](int i) { return this->row(k, (n_alpha * j + i) * layout.stride + layout.offset); };
    if (!valid) {
      for (int i = 0; i < n_alpha; ++i) {
        if (L_)
          fail(row(i), kInvalidNode);
        else
          T_->outcome[row(i)] = kInvalidNode;
      }
      continue;
    }
    try {
      for_each_alpha_step(sim, s, actions_.impulse[j], actions_.alpha_des, [&](int i, const StepOutcome& o) {
        store(row(i), o, sim.terrain(), layout, faults);
      });
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      // The step could not be simulated: every row of this (node, impulse) is a failure.
      ++faults.exceptions;
      for (int i = 0; i < n_alpha; ++i) {
        const std::int64_t r = row(i);
        fail(r, static_cast<std::uint8_t>(StepFailure::kIntegratorFailure));
        faults.note(r, std::string("exception: ") + e.what());
      }
    }
  }
}

void build_node_rows(ChunkedBuild& chunks, BuildReport& report, int threads,
                     const std::function<void(int, std::int64_t, RowFaults&)>& build_node) {
  std::vector<RowFaults> faults(threads);
  chunks.run(threads, [&](int thread, std::int64_t k) { build_node(thread, k, faults[thread]); });
  RowFaults all;
  for (const RowFaults& f : faults) all.merge(f);
  report.exceptions = all.exceptions;
  // A block's rows are numbered from its first node: the report names the MDP's row.
  report.first_failure_row = all.first_row < 0 ? -1 : chunks.first_row() + all.first_row;
  report.first_failure_message = all.first_message;
  chunks.finish();
}

}  // namespace cgopt::detail
