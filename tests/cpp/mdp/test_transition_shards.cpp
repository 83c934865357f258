// Transitions that hold a block of nodes, and the files of a distributed build: one shard per
// rank and the manifest listing them, read whole or by any node range, and refused when damaged.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "cgopt/mdp/transitions.hpp"

#include "random_mdp.hpp"
#include "test_helpers.hpp"

using namespace cgopt;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) { return test_support::scratch_dir("shards", name); }

/// T's rows of the nodes [first, end) as a block (what a rank of a distributed build holds).
Transitions block_of(const Transitions& T, std::int64_t first, std::int64_t end) {
  Transitions b;
  b.resize(T.num_nodes, T.num_actions, first, end);
  b.identity = T.identity;
  const std::size_t V = kSimplexVertices, r0 = T.row(first, 0), n = b.num_rows();
  std::copy_n(T.successor.begin() + V * r0, V * n, b.successor.begin());
  std::copy_n(T.weight.begin() + V * r0, V * n, b.weight.begin());
  std::copy_n(T.reward.begin() + r0, n, b.reward.begin());
  std::copy_n(T.outcome.begin() + r0, n, b.outcome.begin());
  return b;
}

void expect_rows_equal(const Transitions& got, const Transitions& whole) {
  ASSERT_EQ(got.num_nodes, whole.num_nodes);
  ASSERT_EQ(got.num_actions, whole.num_actions);
  EXPECT_EQ(got.identity, whole.identity);
  const Transitions want = block_of(whole, got.first_node, got.end_node);
  EXPECT_EQ(got.successor, want.successor);
  EXPECT_EQ(got.weight, want.weight);
  EXPECT_EQ(got.reward, want.reward);
  EXPECT_EQ(got.outcome, want.outcome);
}

std::string load_error(const std::string& path, std::int64_t first = -1, std::int64_t end = -1) {
  try {
    Transitions::load(path, "", first, end);
  } catch (const TransitionsFileError& e) {
    return e.what();
  }
  return "";
}

/// A whole MDP written as three shards and their manifest, as a 3-rank build writes it.
struct ShardedMdp {
  Transitions whole = test_support::random_mdp(50, 3, 7);
  std::vector<std::int64_t> ranges = {0, 16, 32, 50};
  fs::path dir;
  std::string manifest;
  std::vector<std::string> shards;
  explicit ShardedMdp(const std::string& name) : dir(scratch(name)), manifest((dir / "t.trn").string()) {
    whole.identity = "test mdp";
    for (int r = 0; r < 3; ++r) {
      shards.push_back(shard_path(manifest, r, 3));
      block_of(whole, ranges[r], ranges[r + 1]).save(shards.back());
    }
    save_shard_manifest(manifest, whole.identity, whole.num_nodes, whole.num_actions, ranges, shards);
  }
  ~ShardedMdp() { fs::remove_all(dir); }
};
}  // namespace

TEST(TransitionBlocks, IndexRowsFromTheirFirstNode) {
  Transitions b;
  b.resize(100, 4, 32, 48);
  EXPECT_FALSE(b.whole());
  EXPECT_EQ(b.num_rows(), 16 * 4);
  EXPECT_EQ(b.row(32, 0), 0);
  EXPECT_EQ(b.row(47, 3), 63);
  EXPECT_EQ(b.memory_bytes(), static_cast<std::size_t>(64 * 49));
  EXPECT_NO_THROW(b.validate());
  EXPECT_NE(test_support::invalid_argument_message([&] { b.require_whole("value_iteration"); })
                .find("value_iteration: needs the rows of every node; these transitions hold the nodes [32, "
                      "48) of 100"),
            std::string::npos);
  EXPECT_THROW(b.resize(100, 4, 48, 32), std::invalid_argument);
  EXPECT_THROW(b.resize(100, 4, 0, 101), std::invalid_argument);
  Transitions empty;  // a rank with no nodes
  empty.resize(100, 4, 64, 64);
  EXPECT_EQ(empty.num_rows(), 0);
  EXPECT_NO_THROW(empty.validate());
}

TEST(TransitionBlocks, PolicyRowsAreTheChosenRowOfEachNode) {
  const Transitions T = test_support::random_mdp(30, 4, 3);
  const Transitions b = block_of(T, 10, 20);
  std::vector<std::int32_t> policy(10);
  for (int i = 0; i < 10; ++i) policy[i] = (i * 7) % 4;
  const Transitions P = policy_rows(b, policy);
  EXPECT_EQ(P.num_actions, 1);
  EXPECT_EQ(P.first_node, 10);
  EXPECT_EQ(P.end_node, 20);
  for (std::int64_t k = 10; k < 20; ++k) {
    const std::int64_t r = T.row(k, policy[k - 10]);
    EXPECT_EQ(P.reward[P.row(k, 0)], T.reward[r]);
    EXPECT_EQ(P.outcome[P.row(k, 0)], T.outcome[r]);
    for (int v = 0; v < kSimplexVertices; ++v) {
      EXPECT_EQ(P.successor[kSimplexVertices * P.row(k, 0) + v], T.successor[kSimplexVertices * r + v]);
      EXPECT_EQ(P.weight[kSimplexVertices * P.row(k, 0) + v], T.weight[kSimplexVertices * r + v]);
    }
  }
  EXPECT_THROW(policy_rows(b, {0, 1}), std::invalid_argument);
  policy[3] = 4;
  EXPECT_THROW(policy_rows(b, policy), std::invalid_argument);
}

TEST(TransitionShards, TheManifestLoadsEveryRowBitForBit) {
  const ShardedMdp m("whole");
  const Transitions got = Transitions::load(m.manifest, "test mdp");
  EXPECT_TRUE(got.whole());
  expect_rows_equal(got, m.whole);
  EXPECT_EQ(got.successor, m.whole.successor);  // and so the arrays of a one-process build
}

TEST(TransitionShards, AnyNodeRangeLoadsFromTheShardsItCrosses) {
  const ShardedMdp m("ranges");
  // Ranges of other partitions (another number of ranks), inside one shard, across two or three,
  // empty, and a shard's own.
  for (auto [a, b] :
       std::vector<std::pair<int, int>>{{0, 50}, {3, 9}, {10, 40}, {16, 32}, {31, 33}, {25, 25}, {49, 50}}) {
    const Transitions got = Transitions::load(m.manifest, "test mdp", a, b);
    EXPECT_EQ(got.first_node, a);
    EXPECT_EQ(got.end_node, b);
    expect_rows_equal(got, m.whole);
  }
  EXPECT_NE(load_error(m.manifest, 10, 51).find("not a range"), std::string::npos)
      << load_error(m.manifest, 10, 51);
}

TEST(TransitionShards, AShardAndASingleFileLoadByRangeToo) {
  const ShardedMdp m("single");
  const Transitions shard = Transitions::load(m.shards[1]);  // what it holds
  EXPECT_EQ(shard.first_node, 16);
  EXPECT_EQ(shard.end_node, 32);
  expect_rows_equal(shard, m.whole);
  expect_rows_equal(Transitions::load(m.shards[1], "", 20, 30), m.whole);
  EXPECT_NE(load_error(m.shards[1], 0, 20).find("holds the nodes [16, 32), not [0, 20)"), std::string::npos);
  const std::string single = (m.dir / "single.trn").string();
  m.whole.save(single);
  expect_rows_equal(Transitions::load(single, "test mdp", 12, 37), m.whole);
  expect_rows_equal(Transitions::load(single), m.whole);
}

TEST(TransitionShards, DamagedOrMismatchedShardsAreRefusedByName) {
  {
    const ShardedMdp m("missing");
    fs::remove(m.shards[2]);
    EXPECT_NE(load_error(m.manifest).find("t.trn.shard.2of3: cannot open"), std::string::npos)
        << load_error(m.manifest);
    // The shards that are there still serve the ranges they hold.
    expect_rows_equal(Transitions::load(m.manifest, "", 0, 32), m.whole);
  }
  {
    const ShardedMdp m("corrupt");
    std::fstream f(m.shards[1], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(m.shards[1]) / 2));
    f.put('\x5a');
    f.close();
    EXPECT_NE(load_error(m.manifest).find("shard.1of3: checksum mismatch"), std::string::npos)
        << load_error(m.manifest);
  }
  {
    const ShardedMdp m("swapped");  // a shard of another run or another partition
    fs::copy_file(m.shards[0], m.shards[1], fs::copy_options::overwrite_existing);
    EXPECT_NE(load_error(m.manifest).find("holds the nodes [0, 16) of 50, its manifest"), std::string::npos)
        << load_error(m.manifest);
  }
  {
    const ShardedMdp m("identity");
    Transitions other = block_of(m.whole, 16, 32);
    other.identity = "another configuration";
    other.save(m.shards[1]);
    EXPECT_NE(load_error(m.manifest).find("identity differs"), std::string::npos) << load_error(m.manifest);
    EXPECT_THROW(Transitions::load(m.manifest, "another configuration"), TransitionsFileError);
  }
  {
    const ShardedMdp m("truncated");
    fs::resize_file(m.manifest, fs::file_size(m.manifest) - 3);
    EXPECT_NE(load_error(m.manifest).find("truncated"), std::string::npos) << load_error(m.manifest);
  }
}

TEST(TransitionShards, AManifestMustListShardsThatTileTheNodes) {
  const fs::path dir = scratch("tile");
  const std::string path = (dir / "t.trn").string();
  EXPECT_THROW(save_shard_manifest(path, "x", 50, 3, {0, 16, 40}, {"a", "b"}), std::invalid_argument);
  EXPECT_THROW(save_shard_manifest(path, "x", 50, 3, {0, 50}, {"a", "b"}), std::invalid_argument);
  EXPECT_THROW(save_shard_manifest(path, "x", 50, 3, {0, 40, 16, 50}, {"a", "b", "c"}),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(path));
  fs::remove_all(dir);
}
