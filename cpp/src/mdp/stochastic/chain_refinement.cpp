#include "cgopt/mdp/stochastic/chain_refinement.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include <omp.h>

#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/mdp/stochastic/stochastic_mdp.hpp"
#include "cgopt/mdp/stochastic/walker_chain.hpp"
#include "cgopt/mdp/unreachable_nodes.hpp"

#include "refinement_resume.hpp"

namespace cgopt {
namespace {

/// Whether row r of the landings falls (a failed step, or a landing outside the mesh).
bool row_falls(const VariableMesh& mesh, const Landings& L, std::int64_t r) {
  const auto i = static_cast<std::size_t>(r);
  return L.outcome[i] != 0 || mesh.locate(L.point[i]) < 0;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

LeafScores score_leaves(const Walker& walker, const std::vector<TerrainSample>& samples,
                        const VariableMesh& mesh, const Landings& landings,
                        const std::vector<std::int32_t>& policy, const std::vector<double>& m,
                        const std::vector<double>& nu, const WalkerPoint& start, CentreSteps& stepped_centres,
                        std::int64_t& centre_steps, int threads, const RowSharing* sharing) {
  Landings& centres = stepped_centres.steps;
  std::vector<std::int64_t>& centre_row = stepped_centres.centre_of;
  const int K = static_cast<int>(samples.size());
  const int A = walker.num_actions();
  const auto N = static_cast<std::size_t>(mesh.num_nodes());
  if (landings.num_nodes != mesh.num_nodes() || landings.num_columns != A * K || policy.size() != N ||
      m.size() != N || nu.size() != N)
    throw std::invalid_argument("score_leaves: landings, policy, m and nu must hold the mesh's " +
                                std::to_string(N) + " nodes (columns actions x samples)");
  const int t = threads > 0 ? threads : omp_get_max_threads();
  LeafScores out;
  out.leaf = mesh.leaves();
  const std::size_t L = out.leaf.size();
  std::vector<std::int32_t> position(static_cast<std::size_t>(mesh.num_boxes()), -1);
  for (std::size_t i = 0; i < L; ++i)
    position[static_cast<std::size_t>(out.leaf[i])] = static_cast<std::int32_t>(i);

  // Influence: the expected landings in each leaf from the start, before the fall.
  out.influence.assign(L, 0.0);
  for (std::size_t n = 0; n < N; ++n) {
    if (!(nu[n] > 0.0)) continue;
    for (int s = 0; s < K; ++s) {
      const auto r = static_cast<std::size_t>(landings.row(static_cast<std::int64_t>(n), policy[n] * K + s));
      if (landings.outcome[r] != 0) continue;
      const std::int32_t b = mesh.locate(landings.point[r]);
      if (b >= 0)
        out.influence[static_cast<std::size_t>(position[static_cast<std::size_t>(b)])] +=
            nu[n] * samples[s].weight;
    }
  }
  const std::int32_t b0 = mesh.locate(start);
  if (b0 >= 0) out.influence[static_cast<std::size_t>(position[static_cast<std::size_t>(b0)])] += 1.0;

  // The centres' steps: once per box, kept across rounds.
  centre_row.resize(static_cast<std::size_t>(mesh.num_boxes()), -1);
  std::vector<std::int32_t> todo;
  for (std::int32_t b : out.leaf)
    if (centre_row[static_cast<std::size_t>(b)] < 0) {
      centre_row[static_cast<std::size_t>(b)] = centres.num_nodes + static_cast<std::int64_t>(todo.size());
      todo.push_back(b);
    }
  if (!todo.empty()) {
    const std::int64_t first = centres.num_nodes;
    const auto count = static_cast<std::int64_t>(todo.size());
    centres.num_columns = A * K;
    centres.grow(first + count);
    const auto [mine, mine_end] = my_rows(sharing, 0, count);  // this process's centres
#pragma omp parallel for schedule(dynamic, 16) num_threads(t)
    for (std::int64_t i = mine; i < mine_end; ++i) {
      const WalkerPoint c = mesh.box_centre(todo[static_cast<std::size_t>(i)]);
      for (int a = 0; a < A; ++a)
        for (int s = 0; s < K; ++s) {
          const WalkerStep step = walker.step(c, a, samples[s].value);
          centres.set(centres.row(first + i, a * K + s), step.ok, step.failure, step.next, step.reward());
        }
    }
    if (sharing) sharing->share(centres, first, count);
    centre_steps += count * A * K;
  }

  out.mfpt.assign(L, 0.0);
  out.fall.assign(L, 0.0);
#pragma omp parallel for schedule(static) num_threads(t)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(L); ++i) {
    const auto li = static_cast<std::size_t>(i);
    if (!(out.influence[li] > 0.0)) continue;
    const std::int32_t b = out.leaf[li];
    double m_int = 0.0;
    interpolate_value(mesh, m, mesh.box_centre(b), m_int);
    // One simulated step from the centre: the best action for the steps objective.
    const std::int64_t c = centre_row[static_cast<std::size_t>(b)];
    double m_sim = 0.0;
    for (int a = 0; a < A; ++a) {
      double v = 1.0;
      for (int s = 0; s < K; ++s) {
        const auto r = static_cast<std::size_t>(centres.row(c, a * K + s));
        double next = 0.0;
        if (centres.outcome[r] == 0 && interpolate_value(mesh, m, centres.point[r], next))
          v += samples[s].weight * next;
      }
      m_sim = std::max(m_sim, v);
    }
    out.mfpt[li] = out.influence[li] * std::abs(m_sim - m_int);
    // Corners disagreeing on the fall, sample by sample.
    std::array<std::int32_t, kMaxBoxCorners> corner{};
    const int n = mesh.box_corners(b, corner);
    double disagree = 0.0;
    for (int s = 0; s < K; ++s) {
      int falls = 0;
      for (int j = 0; j < n; ++j) {
        const std::int32_t k = corner[static_cast<std::size_t>(j)];
        falls += row_falls(mesh, landings, landings.row(k, policy[static_cast<std::size_t>(k)] * K + s));
      }
      if (falls > 0 && falls < n) disagree += samples[s].weight;
    }
    out.fall[li] = out.influence[li] * disagree * m_int;
  }
  return out;
}

std::string chain_refinement_identity(const Walker& walker, const std::vector<TerrainSample>& samples,
                                      const MeshSpec& spec, const ChainRefineParams& p) {
  std::string id = walker_transitions_identity(walker, samples, spec) +
                   "\nrefine chain criterion=" + enum_name(p.criterion) + " " + fields_text(p) + " start=";
  for (double v : p.start) id += detail::format_number(v) + ",";
  return id;
}

RefinedChain refine_walker_chain(const Walker& walker, const std::vector<TerrainSample>& samples,
                                 const MeshSpec& spec, const ChainRefineParams& params) {
  if (!(params.growth > 0.0) || !std::isfinite(params.growth))
    throw std::invalid_argument("refine: growth must be > 0, got " + std::to_string(params.growth));
  if (params.rounds < 0) throw std::invalid_argument("refine: rounds must be >= 0");
  if (!(params.tolerance >= 0.0)) throw std::invalid_argument("refine: tolerance must be >= 0");
  ChainRefineCheckpoint* resume = params.resume;
  const detail::Resumption<ChainRefineCheckpoint> resumption(resume, spec);
  RefinedChain out =
      resume ? std::move(resume->state) : RefinedChain{VariableMesh(spec), {}, {}, {}, {}, 0.0, {}, "", {}};
  VariableMesh& mesh = out.mesh;
  const std::int64_t budget = params.budget_nodes > 0 ? params.budget_nodes : 4 * mesh.num_uniform_nodes();
  if (budget < mesh.num_uniform_nodes())
    throw std::invalid_argument("refine: budget_nodes " + std::to_string(budget) + " is below the " +
                                std::to_string(mesh.num_uniform_nodes()) + " nodes of the uniform mesh");
  Barycentric start;
  if (!mesh.interpolate(params.start, start))
    throw std::invalid_argument("refine: the start state lies outside the mesh");
  const int K = static_cast<int>(samples.size());
  const int A = walker.num_actions();
  if (!resume) {
    out.landings.num_columns = A * K;
    out.centres.steps.num_columns = A * K;
  }
  const int max_new = 1 << (mesh.dims() - 1);  // nodes one split adds at most
  for (int round = static_cast<int>(out.rounds.size());; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    ChainRefineRound r;
    const bool resumed = resumption.start(r, round, out.landings.num_rows());
    r.rows_simulated +=
        simulate_walker_landings(walker, samples, mesh, out.landings, params.threads, params.sharing);
    if (params.stepped && !resumed) params.stepped(out, r);  // a resumed round is saved already
    out.transitions = walker_transitions(walker, samples, mesh, out.landings, params.threads);
    if (params.unreachable_as_no_information) {
      std::vector<WalkerPoint> points(static_cast<std::size_t>(mesh.num_nodes()));
      for (std::int64_t k = 0; k < mesh.num_nodes(); ++k)
        points[static_cast<std::size_t>(k)] = mesh.node_point(k);
      r.rows_renormalised = drop_unreachable_successors(
          out.transitions.samples, unreachable_nodes(walker, points, samples.front().value, params.threads));
    }
    const StochasticMdp mdp = merge_terrain_samples(out.transitions);
    out.policy = A == 1 ? std::vector<std::int32_t>(static_cast<std::size_t>(mdp.num_nodes), 0)
                        : solve_stochastic_policy(mdp, StochasticObjective::kSteps, kStepsDiscount).policy;
    const SparseChain Q = policy_chain(mdp, out.policy);
    ChainSolver solver = params.solver;  // the sparse LU where the iterative solver fails
    out.analysis = analyse_chain_or_fall_back(Q, solver, kStepsDiscount);
    // Every process decides what follows from the same tree and MFPT (checked, not assumed).
    if (params.sharing)
      params.sharing->agree(refinement_fingerprint(mesh, out.analysis.mfpt), "the refined chain");
    mesh.interpolate(params.start, start);
    out.mfpt_start = 0.0;
    for (int k = 0; k < kSimplexVertices; ++k)
      out.mfpt_start += start.weight[k] * out.analysis.mfpt[static_cast<std::size_t>(start.node[k])];
    r.nodes = mesh.num_nodes();
    r.leaves = mesh.num_leaves();
    r.mfpt_start = out.mfpt_start;
    r.mfpt_qsd = out.analysis.spectrum.mfpt();
    // The round's record, reported; `why` (if any) ends the refinement.
    const auto finish = [&](const char* why) {
      r.seconds = seconds_since(t0);
      out.rounds.push_back(r);
      if (params.after_round) params.after_round(r);
      if (why) out.stopped = why;
    };
    const bool last_round = round >= params.rounds;
    const bool full = mesh.num_nodes() + max_new > budget;
    if (last_round || full) {
      finish(full ? "budget" : "rounds");
      break;
    }
    if (params.interrupted && params.interrupted()) {
      finish("interrupted");
      break;
    }
    std::vector<double> pi0(static_cast<std::size_t>(mesh.num_nodes()), 0.0);
    for (int k = 0; k < kSimplexVertices; ++k)
      pi0[static_cast<std::size_t>(start.node[k])] += start.weight[k];
    const std::vector<double> nu = expected_visits(Q, pi0, out.analysis.gamma, solver);
    const LeafScores sc =
        score_leaves(walker, samples, mesh, out.landings, out.policy, out.analysis.mfpt, nu, params.start,
                     out.centres, r.centre_steps, params.threads, params.sharing);
    r.estimated_error = std::accumulate(sc.mfpt.begin(), sc.mfpt.end(), 0.0) / out.mfpt_start;
    if (params.tolerance > 0.0 && r.estimated_error <= params.tolerance) {
      finish("tolerance");
      break;
    }
    std::vector<double> score(sc.leaf.size());
    for (std::size_t i = 0; i < score.size(); ++i) {
      switch (params.criterion) {
        case ChainRefineCriterion::kMfpt:
          score[i] = sc.mfpt[i];
          break;
        case ChainRefineCriterion::kFall:
          score[i] = sc.fall[i];
          break;
        case ChainRefineCriterion::kMfptAndFall:
          score[i] = std::max(sc.mfpt[i], sc.fall[i]);
          break;
      }
    }
    std::vector<std::size_t> order(score.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
    const std::int64_t begin_nodes = mesh.num_nodes();
    const std::int64_t round_limit = std::min(
        budget,
        begin_nodes + std::max<std::int64_t>(1, static_cast<std::int64_t>(params.growth * begin_nodes)));
    for (std::size_t i : order) {
      if (!(score[i] > 0.0) || mesh.num_nodes() + max_new > round_limit) break;
      const std::int32_t b = sc.leaf[i];
      const int dim = mesh.coarsest_dim(b);
      if (mesh.box(b).level[dim] >= VariableMesh::kMaxLevel) continue;  // as fine as the lattice allows
      mesh.split(b, dim);
      ++r.splits;
    }
    finish(r.splits == 0 ? "no score" : nullptr);
    if (r.splits == 0) break;
  }
  return out;
}

}  // namespace cgopt
