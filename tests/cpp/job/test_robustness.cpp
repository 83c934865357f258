// Bad input, integrator faults, checkpoints and file checks (docs/robustness.md): every public
// entry refuses bad input with a clear exception, integrator trouble becomes a failure reason,
// an interrupted build resumes bit-identically, and corrupted files are detected.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "cgopt/core/units.hpp"
#include "cgopt/job/config.hpp"
#include "cgopt/mdp/build_checkpoint.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/parallel/process_group.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_families.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "test_helpers.hpp"

using namespace cgopt;
namespace fs = std::filesystem;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

using test_support::invalid_argument_message;

MeshSpec tiny_mesh() {
  MeshSpec s;
  s.count = {7, 4, 4, 4};
  s.min = {0.0, -0.85, -3.0, -0.1};
  s.max = {7.0, -0.15, -0.4, 5.1};
  return s;
}

ActionSet two_actions() { return ActionSet{{28 * kDeg, 34 * kDeg}, {2.0}}; }

fs::path scratch(const std::string& name) { return test_support::scratch_dir("robustness", name); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Validation of a step's start state.

TEST(StepInput, NonFiniteStatesAreRefused) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  const WalkerState good = WalkerState::from_mesh(p, t, {0.0, -0.5, -1.2, 0.8});
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 5; ++field) {
      WalkerState s = good;
      double* v[5] = {&s.x, &s.theta1, &s.theta2, &s.dtheta1, &s.dtheta2};
      *v[field] = bad;
      EXPECT_NE(invalid_argument_message([&] { sim.step(s, Action{}); }).find("must be finite"),
                std::string::npos);
      EXPECT_THROW(sim.begin(s, 2.0), std::invalid_argument);
    }
  }
  EXPECT_THROW(sim.step(good, Action{kNaN, 2.0}), std::invalid_argument);
  const PassiveSwing passive = sim.begin(good, 2.0);
  EXPECT_THROW(sim.finish(passive, kInf), std::invalid_argument);
}

TEST(StepInput, AStateWhoseSwingToeIsOffTheGroundIsRefused) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams{}, t);
  WalkerState s = WalkerState::from_mesh(p, t, {0.0, -0.5, -1.2, 0.8});
  EXPECT_NO_THROW(sim.check_start_state(s));
  s.theta2 -= 0.05;  // the swing toe lifts off
  const std::string above = invalid_argument_message([&] { sim.step(s, Action{}); });
  EXPECT_NE(above.find("swing toe"), std::string::npos) << above;
  EXPECT_NE(above.find("above the ground"), std::string::npos) << above;
  s.theta2 += 0.1;  // ... or sinks in
  EXPECT_NE(invalid_argument_message([&] { sim.step(s, Action{}); }).find("below the ground"),
            std::string::npos);
  // A state made for another terrain does not stand on this one.
  const Terrain bump = Terrain::from_knots({0.0, 1.0, 1.5, 2.0}, {0.0, 0.0, 0.1, 0.0}, 7.0);
  const WalkerState on_flat = WalkerState::from_mesh(p, t, {2.0, -0.5, -1.2, 0.8});
  StepSimulator on_bump(p, ControlParams{}, bump);
  EXPECT_THROW(on_bump.step(on_flat, Action{}), std::invalid_argument);
  EXPECT_NO_THROW(on_bump.step(WalkerState::from_mesh(p, bump, {2.0, -0.5, -1.2, 0.8}), Action{}));
}

TEST(StepInput, TheSimulatorsOwnNextStatesAreAccepted) {
  // Trials pass each step's next state back in: it must stand on the ground, on rough, stepped
  // and gapped terrain, with both integrators.
  const ModelParams p;
  std::vector<Terrain> terrains{terrain_preset("rough").terrain, terrain_preset("piecewise_gaps").terrain};
  for (const char* family : {"steps", "stairs", "rolling_bumps"}) {
    FamilySpec spec;
    spec.seed = 3;
    terrains.push_back(make_terrain(family, spec));
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x1(0.0, 7.0), x2(-0.7, -0.3), d1(-2.0, -0.6), d2(0.0, 3.0);
  int accepted = 0;
  for (const Terrain& t : terrains)
    for (IntegratorKind kind : {IntegratorKind::kOdeint, IntegratorKind::kCvode}) {
      SimulatorParams sp;
      sp.integrator.kind = kind;
      StepSimulator sim(p, ControlParams{}, t, sp);
      for (int n = 0; n < 60; ++n) {
        WalkerState s;
        try {
          s = WalkerState::from_mesh(p, t, {x1(rng), x2(rng), d1(rng), d2(rng)});
        } catch (const std::invalid_argument&) {
          continue;
        }
        for (double alpha : {26.0, 32.0, 38.0}) {
          const StepOutcome o = sim.step(s, Action{alpha * kDeg, 2.0});
          if (!o.ok) continue;
          EXPECT_NO_THROW(sim.check_start_state(o.next));
          EXPECT_NO_THROW(sim.step(o.next, Action{alpha * kDeg, 2.0}));
          ++accepted;
        }
      }
    }
  EXPECT_GT(accepted, 50);
}

// ---------------------------------------------------------------------------------------------
// Integrator trouble is a failure reason with a message, never an exception.

namespace {
StepOutcome step_with(IntegratorKind kind, ControlParams control, long max_internal_steps = 100000) {
  const ModelParams p;
  const Terrain t = Terrain::flat();
  SimulatorParams sp;
  sp.integrator.kind = kind;
  sp.integrator.max_internal_steps = max_internal_steps;
  StepSimulator sim(p, control, t, sp);
  return sim.step(WalkerState::from_mesh(p, t, {0.0, -0.49, -1.03, 0.65}), Action{30 * kDeg, 2.0});
}
}  // namespace

TEST(IntegratorFaults, CvodeErrorsBecomeIntegratorFailuresNamingTheFlag) {
  struct Case {
    const char* what;
    ControlParams control;
    long max_internal_steps;
    const char* expect;
  };
  const Case cases[] = {
      {"too much work", ControlParams{}, 3, "max_internal_steps"},
      {"corrector convergence (stiff derivative gain)", ControlParams{0.0, 1e100}, 100000, "CV_CONV_FAILURE"},
      {"right-hand side overflows at the first call", ControlParams{1.7e308, 10.0}, 100000,
       "CV_FIRST_RHSFUNC_ERR"},
  };
  for (const Case& c : cases) {
    const StepOutcome o = step_with(IntegratorKind::kCvode, c.control, c.max_internal_steps);
    EXPECT_EQ(o.failure, StepFailure::kIntegratorFailure) << c.what;
    EXPECT_NE(o.message.find(c.expect), std::string::npos) << c.what << ": " << o.message;
  }
}

TEST(IntegratorFaults, OdeintReportsANonFiniteState) {
  const StepOutcome o = step_with(IntegratorKind::kOdeint, ControlParams{1e20, 10.0});
  EXPECT_EQ(o.failure, StepFailure::kIntegratorFailure);
  EXPECT_NE(o.message.find("non-finite"), std::string::npos) << o.message;
}

TEST(IntegratorFaults, RootFunctionFailureAndIllegalInputAreReported) {
  // Not reachable through StepSimulator (its inputs are validated), so through the integrator.
  const ModelParams p;
  const ControlParams c;
  const Terrain t = Terrain::flat();
  IntegratorParams ip;
  const SwingVector y0{1.9, M_PI - 0.7, -1.2, 0.8};
  for (IntegratorKind kind : {IntegratorKind::kCvode, IntegratorKind::kOdeint}) {
    ip.kind = kind;
    auto integrator = make_integrator(ip);
    SwingSystem sys;
    sys.model = &p;
    sys.control = &c;
    sys.terrain = &t;
    sys.toe_y = kNaN;  // every clearance is NaN: the root function fails
    const PhaseResult r = integrator->integrate(sys, 0.0, y0, 1.0, nullptr);
    EXPECT_EQ(r.end, PhaseResult::End::kIntegratorFailure) << to_string(kind);
    if (kind == IntegratorKind::kCvode)
      EXPECT_NE(r.message.find("CV_RTFUNC_FAIL"), std::string::npos) << r.message;
  }
  ip.kind = IntegratorKind::kCvode;
  auto cvode = make_integrator(ip);
  SwingSystem sys;
  sys.model = &p;
  sys.control = &c;
  sys.terrain = &t;
  const PhaseResult r = cvode->integrate(sys, 1.0, y0, 1.0, nullptr);  // no time to integrate over
  EXPECT_EQ(r.end, PhaseResult::End::kIntegratorFailure);
  EXPECT_NE(r.message.find("CV_ILL_INPUT"), std::string::npos) << r.message;
  // The instance is still usable afterwards.
  EXPECT_NE(cvode->integrate(sys, 0.0, y0, 1.0, nullptr).end, PhaseResult::End::kIntegratorFailure);
}

TEST(IntegratorFaults, ABuildCountsThemAndNamesTheFirst) {
  const ModelParams p;
  const ControlParams stiff{0.0, 1e100};
  const Terrain t = Terrain::flat();
  SimulatorParams sp;
  sp.integrator.kind = IntegratorKind::kCvode;
  BuildReport r1, r2;
  BuildOptions o1, o2;
  o1.threads = 1;
  o1.report = &r1;
  o2.threads = 2;
  o2.report = &r2;
  const Transitions a = build_transitions(p, stiff, t, sp, tiny_mesh(), two_actions(), o1);
  const Transitions b = build_transitions(p, stiff, t, sp, tiny_mesh(), two_actions(), o2);
  test_support::expect_identical_transitions(a, b);
  const auto counts = outcome_counts(a);
  const auto failures = counts[static_cast<int>(StepFailure::kIntegratorFailure)];
  EXPECT_GT(failures, 0);
  std::int64_t first = -1;
  for (std::int64_t r = 0; r < a.num_rows() && first < 0; ++r)
    if (a.outcome[r] == static_cast<std::uint8_t>(StepFailure::kIntegratorFailure)) first = r;
  EXPECT_EQ(r1.first_failure_row, first);
  EXPECT_EQ(r2.first_failure_row, first);
  EXPECT_EQ(r1.first_failure_message, r2.first_failure_message);
  EXPECT_NE(r1.first_failure_message.find("CV_CONV_FAILURE"), std::string::npos) << r1.first_failure_message;
  EXPECT_EQ(r1.exceptions, 0);
}

// ---------------------------------------------------------------------------------------------
// Checkpoints of the transition build.

namespace {
struct CheckpointFixture {
  ModelParams model;
  ControlParams control;
  Terrain terrain = Terrain::flat();
  SimulatorParams sim;
  MeshSpec mesh = tiny_mesh();
  ActionSet actions = two_actions();

  Transitions build(BuildOptions o) const {
    return build_transitions(model, control, terrain, sim, mesh, actions, o);
  }
  /// Starts a build with a checkpoint and stops it once `fraction` of the rows are done (with one
  /// thread the callback runs after every chunk, so the stop is certain however loaded the machine).
  BuildReport interrupted_build(const std::string& path, double fraction, int threads = 1) const {
    BuildReport report;
    BuildOptions o;
    o.report = &report;
    o.threads = threads;
    o.checkpoint_path = path;
    o.checkpoint_interval = 0.0;
    o.progress_interval = 0.0;
    o.progress = [fraction](std::int64_t done, std::int64_t total) { return done < fraction * total; };
    EXPECT_THROW(build(o), BuildCancelled);
    return report;
  }
  Transitions resumed(const std::string& path, BuildReport& report, int threads = 2) const {
    BuildOptions o;
    o.threads = threads;
    o.checkpoint_path = path;
    o.report = &report;
    return build(o);
  }
};
}  // namespace

TEST(BuildCheckpoint, AnInterruptedBuildResumesBitIdentically) {
  const CheckpointFixture f;
  const Transitions reference = f.build({});
  const fs::path dir = scratch("resume");
  const std::string path = (dir / "t.partial").string();
  const BuildReport stopped = f.interrupted_build(path, 0.4);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(stopped.checkpoint_nodes, 0);
  BuildReport report;
  const Transitions T = f.resumed(path, report);
  EXPECT_EQ(report.resumed_nodes, stopped.checkpoint_nodes);
  EXPECT_GT(report.built_nodes, 0);
  EXPECT_EQ(report.resumed_nodes + report.built_nodes, reference.num_nodes);
  EXPECT_NE(report.checkpoint.find("resuming"), std::string::npos) << report.checkpoint;
  test_support::expect_identical_transitions(T, reference);
  EXPECT_FALSE(fs::exists(path));  // removed once complete
  fs::remove_all(dir);
}

TEST(BuildCheckpoint, AfterChunkSeesTheNodesBuiltAndTheRecordsWrittenAndCanStopTheBuild) {
  // One thread, a checkpoint write after every chunk (interval 0): after the k-th chunk of 16
  // nodes the hook sees 16 k nodes built (the last chunk may be short) and k records appended.
  const CheckpointFixture f;
  const std::int64_t nodes = f.mesh.num_nodes();
  const fs::path dir = scratch("after_chunk");
  std::vector<std::pair<std::int64_t, std::int64_t>> seen;
  BuildReport report;
  BuildOptions o;
  o.threads = 1;
  o.report = &report;
  o.checkpoint_path = (dir / "t.partial").string();
  o.checkpoint_interval = 0.0;
  o.after_chunk = [&](std::int64_t built, std::int64_t records) {
    seen.emplace_back(built, records);
    return true;
  };
  f.build(o);
  const std::int64_t chunks = (nodes + kBuildChunkNodes - 1) / kBuildChunkNodes;
  ASSERT_EQ(static_cast<std::int64_t>(seen.size()), chunks);
  for (std::int64_t k = 1; k <= chunks; ++k) {
    EXPECT_EQ(seen[k - 1].first, std::min(nodes, k * kBuildChunkNodes)) << k;
    EXPECT_EQ(seen[k - 1].second, k) << k;
  }
  // Returning false after the second chunk stops the build there: BuildCancelled, with exactly
  // those two chunks built and saved.
  BuildReport stopped;
  o.report = &stopped;
  o.after_chunk = [](std::int64_t built, std::int64_t) { return built < 2 * kBuildChunkNodes; };
  EXPECT_THROW(f.build(o), BuildCancelled);
  EXPECT_EQ(stopped.built_nodes, 2 * kBuildChunkNodes);
  EXPECT_EQ(stopped.checkpoint_nodes, 2 * kBuildChunkNodes);
  fs::remove_all(dir);
}

TEST(BuildCheckpoint, ATruncatedOrCorruptedRecordIsDiscardedAndRebuilt) {
  const CheckpointFixture f;
  const Transitions reference = f.build({});
  const fs::path dir = scratch("corrupt");
  const std::string path = (dir / "t.partial").string();
  f.interrupted_build(path, 0.5);
  const std::uintmax_t size = fs::file_size(path);
  std::string bytes(size, '\0');
  std::ifstream(path, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
  BuildReport whole;
  {
    const std::string copy = (dir / "whole.partial").string();
    fs::copy_file(path, copy);
    f.resumed(copy, whole);
  }
  struct Variant {
    const char* name;
    std::string bytes;
    const char* message;
  };
  std::string flipped = bytes;
  flipped[size - size / 3] ^= 0x20;  // inside some record
  std::string bad_header = bytes;
  bad_header[12] ^= 0x01;  // inside the identity length
  const Variant variants[] = {
      {"truncated", bytes.substr(0, size - 7), "truncated record"},
      {"flipped", flipped, "corrupted record"},
      {"bad_header", bad_header, "not used"},
  };
  for (const Variant& v : variants) {
    const std::string file = (dir / (std::string(v.name) + ".partial")).string();
    std::ofstream(file, std::ios::binary).write(v.bytes.data(), static_cast<std::streamsize>(v.bytes.size()));
    BuildReport report;
    const Transitions T = f.resumed(file, report, 2);
    EXPECT_NE(report.checkpoint.find(v.message), std::string::npos) << v.name << ": " << report.checkpoint;
    EXPECT_LT(report.resumed_nodes, whole.resumed_nodes) << v.name;
    test_support::expect_identical_transitions(T, reference);
  }
  fs::remove_all(dir);
}

TEST(BuildCheckpoint, ACheckpointOfAnotherConfigurationIsNeverUsed) {
  CheckpointFixture f;
  const fs::path dir = scratch("identity");
  const std::string path = (dir / "t.partial").string();
  f.interrupted_build(path, 0.5);
  f.actions = ActionSet{{28 * kDeg, 35 * kDeg}, {2.0}};  // same shape, other identity
  const Transitions reference = f.build({});
  BuildReport report;
  const Transitions T = f.resumed(path, report);
  EXPECT_NE(report.checkpoint.find("different configuration"), std::string::npos) << report.checkpoint;
  EXPECT_EQ(report.resumed_nodes, 0);
  test_support::expect_identical_transitions(T, reference);
  fs::remove_all(dir);
}

TEST(BuildCheckpoint, AnUnwritableCheckpointOnlyDisablesResuming) {
  const CheckpointFixture f;
  BuildOptions o;
  BuildReport report;
  o.checkpoint_path = "/nonexistent-dir/cgopt/t.partial";
  o.report = &report;
  const Transitions T = f.build(o);
  EXPECT_NE(report.checkpoint.find("checkpoint disabled"), std::string::npos) << report.checkpoint;
  test_support::expect_identical_transitions(T, f.build({}));
}

// ---------------------------------------------------------------------------------------------
// Files, tables and the other entry points.

// ---------------------------------------------------------------------------------------------
// Node ranges: one rank's share of a distributed build (process_group.hpp).

TEST(NodeRanges, PartitionIsContiguousWholeChunksAndBalanced) {
  for (std::int64_t nodes : {0, 1, 15, 16, 17, 448, 1000, 16 * 7 + 3})
    for (int ranks : {1, 2, 3, 5, 64}) {
      const std::vector<std::int64_t> b = partition_nodes(nodes, ranks);
      ASSERT_EQ(b.size(), static_cast<std::size_t>(ranks) + 1);
      EXPECT_EQ(b.front(), 0);
      EXPECT_EQ(b.back(), nodes);
      std::int64_t smallest = nodes, largest = 0;
      for (int r = 0; r < ranks; ++r) {
        EXPECT_LE(b[r], b[r + 1]);
        if (b[r] < nodes) EXPECT_EQ(b[r] % kBuildChunkNodes, 0);
        smallest = std::min(smallest, b[r + 1] - b[r]);
        largest = std::max(largest, b[r + 1] - b[r]);
      }
      EXPECT_LE(largest - smallest, kBuildChunkNodes) << nodes << " nodes, " << ranks << " ranks";
    }
  // More ranks than chunks: the first ranks' ranges are empty, and build nothing (no rows).
  const CheckpointFixture f;
  const std::vector<std::int64_t> b = partition_nodes(f.mesh.num_nodes(), 64);
  BuildOptions o;
  BuildReport report;
  o.first_node = b[0];
  o.end_node = b[1];
  o.report = &report;
  const Transitions T = f.build(o);
  EXPECT_EQ(b[0], b[1]);
  EXPECT_EQ(report.built_nodes, 0);
  EXPECT_EQ(T.num_rows(), 0);
  EXPECT_EQ(T.num_nodes, f.mesh.num_nodes());
  EXPECT_THROW(partition_nodes(-1, 2), std::invalid_argument);
  EXPECT_THROW(partition_nodes(10, 0), std::invalid_argument);
}

TEST(NodeRanges, RangesBuiltApartComposeTheWholeBuildBitForBit) {
  // Each range built alone holds its own rows; saved as shards with their manifest (what a
  // 3-rank build writes), they load as the one-process build.
  const CheckpointFixture f;
  const Transitions reference = f.build({});
  const std::vector<std::int64_t> b = partition_nodes(reference.num_nodes, 3);
  const fs::path dir = scratch("ranges");
  const std::string manifest = (dir / "t.trn").string();
  std::vector<std::string> shards;
  for (int r = 0; r < 3; ++r) {
    BuildOptions o;
    BuildReport report;
    o.first_node = b[r];
    o.end_node = b[r + 1];
    o.report = &report;
    const Transitions part = f.build(o);
    EXPECT_EQ(report.built_nodes, b[r + 1] - b[r]);
    EXPECT_EQ(part.first_node, b[r]);
    EXPECT_EQ(part.end_node, b[r + 1]);
    EXPECT_EQ(part.num_rows(), (b[r + 1] - b[r]) * reference.num_actions);
    shards.push_back(shard_path(manifest, r, 3));
    part.save(shards.back());
  }
  save_shard_manifest(manifest, reference.identity, reference.num_nodes, reference.num_actions, b, shards);
  test_support::expect_identical_transitions(Transitions::load(manifest, reference.identity), reference);
  fs::remove_all(dir);
}

TEST(NodeRanges, ARangeResumesFromItsOwnCheckpoint) {
  const CheckpointFixture f;
  const Transitions reference = f.build({});
  const std::vector<std::int64_t> b = partition_nodes(reference.num_nodes, 2);
  const fs::path dir = scratch("range_resume");
  const std::string path = (dir / "t.partial.1of2").string();
  BuildOptions o;
  BuildReport stopped;
  o.first_node = b[1];
  o.report = &stopped;
  o.threads = 1;
  o.checkpoint_path = path;
  o.checkpoint_interval = 0.0;
  o.progress_interval = 0.0;
  o.progress = [](std::int64_t done, std::int64_t total) { return done < total / 2; };
  EXPECT_THROW(f.build(o), BuildCancelled);
  EXPECT_GT(stopped.checkpoint_nodes, 0);
  EXPECT_LT(stopped.checkpoint_nodes, b[2] - b[1]);
  BuildOptions again;
  BuildReport report;
  again.first_node = b[1];
  again.checkpoint_path = path;
  again.report = &report;
  const Transitions T = f.build(again);
  EXPECT_EQ(report.resumed_nodes, stopped.checkpoint_nodes);
  EXPECT_EQ(report.resumed_nodes + report.built_nodes, b[2] - b[1]);
  ASSERT_EQ(T.first_node, b[1]);
  for (std::int64_t k = b[1]; k < b[2]; ++k)
    for (int a = 0; a < T.num_actions; ++a) {
      ASSERT_EQ(T.outcome[T.row(k, a)], reference.outcome[reference.row(k, a)]) << k;
      ASSERT_EQ(T.reward[T.row(k, a)], reference.reward[reference.row(k, a)]) << k;
    }
  fs::remove_all(dir);
}

TEST(NodeRanges, ARangesIntegratorFailureIsReportedAsTheMdpsRow) {
  // Every step fails (3 internal steps are never enough): the first failure of the second range
  // is its first row, numbered in the whole MDP, not in the block.
  CheckpointFixture f;
  f.sim.integrator.kind = IntegratorKind::kCvode;
  f.sim.integrator.max_internal_steps = 3;
  const std::vector<std::int64_t> b = partition_nodes(f.mesh.num_nodes(), 2);
  ASSERT_GT(b[1], 0);
  BuildOptions o;
  BuildReport report;
  o.first_node = b[1];
  o.report = &report;
  o.threads = 1;
  const Transitions T = f.build(o);
  const int A = T.num_actions;
  ASSERT_GE(report.first_failure_row, 0);
  EXPECT_GE(report.first_failure_row, b[1] * A);
  EXPECT_LT(report.first_failure_row, b[2] * A);
  // It names a row that failed in the integrator (nodes with no post-collision state are skipped).
  const std::int64_t k = report.first_failure_row / A;
  const int a = static_cast<int>(report.first_failure_row % A);
  EXPECT_EQ(T.outcome[T.row(k, a)], static_cast<std::uint8_t>(StepFailure::kIntegratorFailure));
  for (std::int64_t r = 0; r < T.row(k, a); ++r)
    EXPECT_NE(T.outcome[r], static_cast<std::uint8_t>(StepFailure::kIntegratorFailure)) << r;
}

TEST(NodeRanges, ARangeThatIsNotWholeChunksIsRefused) {
  const CheckpointFixture f;
  BuildOptions o;
  o.first_node = 3;
  EXPECT_THROW(f.build(o), std::invalid_argument);
  o.first_node = 0;
  o.end_node = kBuildChunkNodes + 1;
  EXPECT_THROW(f.build(o), std::invalid_argument);
  o.end_node = f.mesh.num_nodes() + kBuildChunkNodes;
  EXPECT_THROW(f.build(o), std::invalid_argument);
}

TEST(TransitionsFile, RowsOutOfRangeAreRefusedEvenWithAValidChecksum) {
  Transitions T;
  T.resize(3, 1);
  T.identity = "test";
  T.successor[0] = 7;  // node 7 of 3
  T.weight[0] = 1.0f;
  EXPECT_THROW(T.validate(), std::invalid_argument);
  const fs::path dir = scratch("rows");
  const std::string path = (dir / "t.trn").string();
  T.save(path);
  try {
    Transitions::load(path);
    ADD_FAILURE() << "loaded a file with a successor out of range";
  } catch (const TransitionsFileError& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(OtherEntries, WalkingSetRefusesActionIndicesOutOfRange) {
  Transitions T;
  T.resize(2, 2);
  EXPECT_THROW(walking_set(T, {0, 2}), std::invalid_argument);
  EXPECT_THROW(walking_set(T, {-1, 0}), std::invalid_argument);
  EXPECT_THROW(walking_set(T, {0}), std::invalid_argument);
}

TEST(OtherEntries, BuildRefusesBadOptionsAndDegenerateMeshes) {
  const CheckpointFixture f;
  BuildOptions o;
  o.threads = -1;
  EXPECT_THROW(f.build(o), std::invalid_argument);
  o.threads = 100000;
  EXPECT_THROW(f.build(o), std::invalid_argument);
  MeshSpec empty = tiny_mesh();
  empty.count[2] = 1;
  EXPECT_THROW(build_transitions(f.model, f.control, f.terrain, f.sim, empty, f.actions),
               std::invalid_argument);
  MeshSpec flat_range = tiny_mesh();
  flat_range.max[3] = flat_range.min[3];
  EXPECT_THROW(build_transitions(f.model, f.control, f.terrain, f.sim, flat_range, f.actions),
               std::invalid_argument);
  EXPECT_THROW(build_transitions(f.model, f.control, f.terrain, f.sim, f.mesh, ActionSet{{}, {2.0}}),
               std::invalid_argument);
  ModelParams no_mass = f.model;
  no_mass.m = 0.0;
  EXPECT_THROW(build_transitions(no_mass, f.control, f.terrain, f.sim, f.mesh, f.actions),
               std::invalid_argument);
}

TEST(OtherEntries, TerrainRefusesOverflowAndUnboundedQueries) {
  EXPECT_NE(invalid_argument_message([] {
              Terrain::from_knots({0.0, 1e-300}, {1e308, -1e308}, 7.0);
            }).find("overflows"),
            std::string::npos);
  const Terrain t = terrain_preset("rough").terrain;
  EXPECT_THROW(t.outline(0.0, 1e12), std::invalid_argument);
  EXPECT_THROW(t.sample(0.0, 1.0, std::size_t{1} << 40), std::invalid_argument);
  const Terrain g = Terrain::from_knots({0.0}, {0.0}, 7.0, 0.0, {{1.0, 1.2}});
  EXPECT_THROW(g.gaps_between(0.0, 1e15), std::invalid_argument);
  EXPECT_THROW(g.gaps_between(0.0, kInf), std::invalid_argument);
}

TEST(OtherEntries, TerrainQueriesRefuseNonFiniteCoordinatesInsteadOfReturningNaN) {
  const Terrain flat = Terrain::flat();
  const Terrain t =
      Terrain::from_knots({0.0, 2.0, 4.0}, {0.0, 0.1, -0.05}, 7.0, 0.01, {{1.0, 1.2}}, {{3.0, 0.02}});
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (const Terrain* g : {&flat, &t}) {
    for (double bad : {kNaN, kInf, -kInf}) {
      for (auto query : std::vector<std::function<void()>>{
               [&] { g->height(bad); }, [&] { g->height_left(bad); }, [&] { g->slope(bad); },
               [&] { g->in_gap(bad); }, [&] { g->wrap(bad); }, [&] { g->riser_near(bad, 0.1); },
               [&] { g->riser_between(bad, 1.0); }, [&] { g->riser_between(0.0, bad); },
               [&] { g->gaps_between(bad, 1.0); }, [&] { g->gaps_between(0.0, bad); },
               [&] { g->outline(bad, 1.0); }, [&] { g->sample(0.0, bad, 3); }}) {
        EXPECT_NE(invalid_argument_message(query).find("finite"), std::string::npos) << bad;
      }
    }
  }
  EXPECT_NE(invalid_argument_message([&] { t.height(kNaN); }).find("height needs a finite x [m], got nan"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] { t.riser_near(1.0, kNaN); }).find("tolerance"), std::string::npos);
  // A finite x whose grade term overflows is refused too.
  const Terrain steep = Terrain::constant_slope(1.2);
  EXPECT_NE(invalid_argument_message([&] { steep.height(1.7e308); }).find("overflows"), std::string::npos);
  // The hot loop's unchecked height is the same number at finite x.
  for (double x : {-3.5, 0.0, 1.1, 2.99999, 3.0, 6.5, 123.4})
    EXPECT_EQ(t.height_unchecked(x), t.height(x)) << x;
}

TEST(OtherEntries, ConfigurationIntegersBeyondRangeAreErrorsNotUndefinedBehaviour) {
  for (const char* text : {"[mesh]\nx1_count = 1e300\n", "[terrain]\nseed = -1e300\n",
                           "[solver]\nmax_iterations = 1e19\n", "[trial]\nhorizon = 9.3e18\n"})
    EXPECT_THROW(Config::parse(text), ConfigError) << text;
}
