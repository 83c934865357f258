#pragma once
/// @file
/// The step-to-step MDP on the mesh as a sparse matrix: one row per (node, action), holding the
/// reward (the stance toe's advance, m) and up to five (node, weight) successors from barycentric
/// interpolation of the next post-collision state, or the absorbing fall state.
///
/// A Transitions holds the rows of the nodes [first_node, end_node) of an MDP of num_nodes nodes:
/// all of them (whole(), what the solvers and the analyses take), or one rank's block of a
/// distributed run (process_group.hpp). Row index = (node - first_node) * num_actions + action;
/// successors are always the MDP's node indices. A fall row has successor[0] = kFall and reward
/// 0; `outcome` says why: a StepFailure code (0 = the step succeeded), kLeftMesh (the step
/// succeeded but left the mesh), or kInvalidNode (no post-collision state has those mesh
/// coordinates).
///
/// Files (docs/transitions.md): save() writes one binary file, through a temporary name and a
/// rename, with a header naming everything the transitions were built from (`identity`), the
/// node range it holds and an FNV-1a checksum. A distributed build writes one such file per rank
/// (a shard) and a manifest listing them (save_shard_manifest). load() reads either kind, all of
/// it or any node range, and refuses a file whose identity differs from the expected one, or that
/// is truncated or corrupted, or whose rows fail validate(), with TransitionsFileError.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/mdp/mesh.hpp"

namespace cgopt {

inline constexpr std::int32_t kFall = -1;
inline constexpr std::uint8_t kLeftMesh = 250;
inline constexpr std::uint8_t kInvalidNode = kInvalidState;  // walker.hpp: a node no step starts from
inline constexpr std::int64_t kMaxNodes = (std::int64_t{1} << 31) - 1;  ///< MeshSpec's limit
inline constexpr int kMaxActions = 65535;                               ///< ActionSet's limit

class TransitionsFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Transitions {
  std::int64_t num_nodes = 0;  ///< of the whole MDP (successors index its nodes)
  int num_actions = 0;
  std::int64_t first_node = 0, end_node = 0;  ///< the nodes whose rows are held
  std::vector<std::int32_t> successor;        ///< rows * 5 node indices (kFall in slot 0 for a fall row)
  std::vector<float> weight;                  ///< rows * 5 barycentric weights
  std::vector<double> reward;                 ///< rows: distance [m], 0 for fall rows
  std::vector<std::uint8_t> outcome;          ///< rows: StepFailure code, kLeftMesh or kInvalidNode
  std::string identity;                       ///< what they were built from (canonical text)

  /// Rows held (all the MDP's when whole()).
  std::int64_t num_rows() const { return (end_node - first_node) * num_actions; }
  bool whole() const { return first_node == 0 && end_node == num_nodes; }
  std::int64_t row(std::int64_t node, int action) const { return (node - first_node) * num_actions + action; }
  bool falls(std::int64_t row) const { return successor[kSimplexVertices * row] == kFall; }
  /// Allocates every row of num_nodes x num_actions, all falls.
  void resize(std::int64_t nodes, int actions) { resize(nodes, actions, 0, nodes); }
  /// Allocates the rows of the nodes [first, end) only, all falls. Throws std::invalid_argument
  /// unless 0 <= first <= end <= nodes and actions > 0, and OutOfMemory (memory_budget.hpp: a
  /// std::bad_alloc naming the bytes needed and the limit) before allocating rows that cannot fit.
  void resize(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end);
  /// Bytes the rows of `nodes` nodes x `actions` actions take in memory (49 per row; as in a file).
  static double bytes_for(std::int64_t nodes, int actions);
  /// Throws OutOfMemory ("the transitions of N nodes x A actions (49 bytes per row) needs ...")
  /// unless those rows fit in this process's memory (memory_budget.hpp).
  static void require_memory_for(std::int64_t nodes, int actions);
  /// The length of the file save() writes [bytes].
  std::uint64_t file_bytes() const;
  /// Bytes held by the arrays.
  std::size_t memory_bytes() const;

  /// Throws std::invalid_argument unless the arrays have num_rows() rows and every row is a fall
  /// or has successors in [0, num_nodes), weights in [0, 1] and a finite reward.
  void validate() const;
  /// Throws std::invalid_argument naming `who` unless whole().
  void require_whole(const char* who) const;

  /// Writes the file (docs/transitions.md) through a temporary file and a rename; first checks that
  /// the file system has file_bytes() free. Throws TransitionsFileError naming the system's reason
  /// (the temporary file is removed).
  void save(const std::string& path) const;
  /// Loads and verifies a transitions file or a shard manifest. If expected_identity is non-empty,
  /// it must match exactly. Reads the rows of the nodes [first, end) only (-1: from the first /
  /// to the last node the file holds; a manifest holds every node); the files holding them are
  /// read whole all the same, to verify their checksums. A range the file does not hold is refused.
  static Transitions load(const std::string& path, const std::string& expected_identity = "",
                          std::int64_t first = -1, std::int64_t end = -1);
};

/// The name of rank r's shard of a distributed build's transitions whose manifest is `path`.
std::string shard_path(const std::string& path, int rank, int ranks);
/// Writes the manifest of the shards `shards` (files saved by Transitions::save, each holding the
/// nodes [ranges[r], ranges[r + 1]) of the MDP of `identity`) at `path`, through a temporary name
/// and a rename, so that it appears only once the shards are in place. Shards are named relative
/// to the manifest's folder. Throws TransitionsFileError.
void save_shard_manifest(const std::string& path, const std::string& identity, std::int64_t num_nodes,
                         int num_actions, const std::vector<std::int64_t>& ranges,
                         const std::vector<std::string>& shards);

/// The rows of T's nodes under `policy` (one action per node of T's block): a one-action
/// Transitions of the same block, the Markov chain the policy walks on.
Transitions policy_rows(const Transitions& T, const std::vector<std::int32_t>& policy);

/// Whether one row is well formed: a finite reward, and either a fall (successor[0] == kFall) or
/// successors in [0, num_nodes) with weights in [0, 1]. `successor` and `weight` point at the
/// row's kSimplexVertices entries. (Transitions::validate and the build checkpoint's reader.)
bool row_is_valid(const std::int32_t* successor, const float* weight, double reward, std::int64_t num_nodes);

/// The rows of the nodes [first_node, end_node) of an MDP, every action, in Transitions' layout
/// with the successors still global node indices, viewed (not owned): one rank's share of a
/// distributed solve (petsc_solver.hpp). Fall rows have successor[0] == kFall and reward 0.
struct RowSpan {
  std::int64_t num_nodes = 0;  ///< of the whole MDP
  int num_actions = 0;
  std::int64_t first_node = 0, end_node = 0;
  const std::int32_t* successor = nullptr;  ///< num_rows() * 5
  const float* weight = nullptr;            ///< num_rows() * 5
  const double* reward = nullptr;           ///< num_rows()

  std::int64_t block_nodes() const { return end_node - first_node; }
  std::int64_t num_rows() const { return block_nodes() * num_actions; }
};

/// A view of T's rows of the nodes [first_node, end_node) (valid while T lives). Throws
/// std::invalid_argument unless T.first_node <= first_node <= end_node <= T.end_node.
RowSpan row_span(const Transitions& T, std::int64_t first_node, std::int64_t end_node);

}  // namespace cgopt
