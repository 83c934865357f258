#pragma once
/// @file
/// The step-to-step MDP on the mesh as a sparse matrix: one row per (node, action), holding the
/// reward (the stance toe's advance, m) and up to five (node, weight) successors from barycentric
/// interpolation of the next post-collision state, or the absorbing fall state.
///
/// Row index = node * num_actions + action. A fall row has successor[0] = kFall and reward 0;
/// `outcome` says why: a StepFailure code (0 = the step succeeded), kLeftMesh (the step succeeded
/// but left the mesh), or kInvalidNode (no post-collision state has those mesh coordinates).
///
/// Files: save() writes a binary file (see docs/transitions.md) through a temporary name and a
/// rename, with a header naming everything the transitions were built from (`identity`) and an
/// FNV-1a checksum; load() refuses a file whose identity differs from the expected one, or that is
/// truncated or corrupted, or whose rows fail validate(), with TransitionsFileError.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cgopt/mesh.hpp"

namespace cgopt {

inline constexpr std::int32_t kFall = -1;
inline constexpr std::uint8_t kLeftMesh = 250;
inline constexpr std::uint8_t kInvalidNode = 251;
inline constexpr std::int64_t kMaxNodes = (std::int64_t{1} << 31) - 1;  ///< MeshSpec's limit
inline constexpr int kMaxActions = 65535;                               ///< ActionSet's limit

class TransitionsFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Transitions {
  std::int64_t num_nodes = 0;
  int num_actions = 0;
  std::vector<std::int32_t> successor;  ///< rows * 5 node indices (kFall in slot 0 for a fall row)
  std::vector<float> weight;            ///< rows * 5 barycentric weights
  std::vector<double> reward;           ///< rows: distance [m], 0 for fall rows
  std::vector<std::uint8_t> outcome;    ///< rows: StepFailure code, kLeftMesh or kInvalidNode
  std::string identity;                 ///< what they were built from (canonical text)

  std::int64_t num_rows() const { return num_nodes * num_actions; }
  std::int64_t row(std::int64_t node, int action) const { return node * num_actions + action; }
  bool falls(std::int64_t row) const { return successor[kSimplexVertices * row] == kFall; }
  /// Allocates rows for num_nodes x num_actions, all falls.
  void resize(std::int64_t nodes, int actions);
  /// Bytes held by the arrays.
  std::size_t memory_bytes() const;

  /// Throws std::invalid_argument unless the arrays have num_rows() rows and every row is a fall
  /// or has successors in [0, num_nodes), weights in [0, 1] and a finite reward.
  void validate() const;

  void save(const std::string& path) const;
  /// Loads and verifies a file. If expected_identity is non-empty, it must match exactly.
  static Transitions load(const std::string& path, const std::string& expected_identity = "");
};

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
/// std::invalid_argument unless 0 <= first_node <= end_node <= T.num_nodes.
RowSpan row_span(const Transitions& T, std::int64_t first_node, std::int64_t end_node);

/// Rows of a node range held by their own arrays: a share received from another rank.
struct RowBlock {
  std::int64_t num_nodes = 0, first_node = 0, end_node = 0;
  int num_actions = 0;
  std::vector<std::int32_t> successor;
  std::vector<float> weight;
  std::vector<double> reward;

  /// Allocates the rows of [first, end) of an MDP of `nodes` x `actions`, all falls.
  void resize(std::int64_t nodes, int actions, std::int64_t first, std::int64_t end);
  RowSpan span() const {
    return {num_nodes, num_actions, first_node, end_node, successor.data(), weight.data(), reward.data()};
  }
};

}  // namespace cgopt
