#include "cgopt/parallel/petsc_export.hpp"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "cgopt/core/run_files.hpp"

namespace cgopt {
namespace {
constexpr std::int32_t kMatFileClassId = 1211216;  // PETSc's MAT_FILE_CLASSID

/// Bytes in PETSc's binary layout (big-endian).
class BigEndianBuffer {
 public:
  void int32(std::int64_t v) {
    if (v < 0 || v > std::numeric_limits<std::int32_t>::max())
      throw std::invalid_argument("export_petsc_mdp: " + std::to_string(v) +
                                  " does not fit PETSc's 32-bit indices");
    put(static_cast<std::uint32_t>(v));
  }
  void float64(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    put(u);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  template <class U>
  void put(U u) {
    for (int shift = 8 * (static_cast<int>(sizeof(U)) - 1); shift >= 0; shift -= 8)
      bytes_.push_back(static_cast<char>((u >> shift) & 0xff));
  }
  std::string bytes_;
};

/// A CSR matrix as a PETSc Mat file.
std::string petsc_mat(std::int64_t rows, std::int64_t cols, const std::vector<std::int64_t>& row_start,
                      const std::vector<std::int64_t>& col, const std::vector<double>& value) {
  BigEndianBuffer b;
  b.int32(kMatFileClassId);
  b.int32(rows);
  b.int32(cols);
  b.int32(static_cast<std::int64_t>(value.size()));
  for (std::int64_t r = 0; r < rows; ++r) b.int32(row_start[r + 1] - row_start[r]);
  for (std::int64_t c : col) b.int32(c);
  for (double v : value) b.float64(v);
  return b.bytes();
}
}  // namespace

void export_petsc_mdp(const StochasticMdp& mdp, const std::string& folder, double gamma,
                      const std::string& identity) {
  const std::int64_t N = mdp.num_nodes, S = N + 1;
  const int A = mdp.num_actions;
  // Transitions: the merged rows with the fall probability in column N, then the fall state.
  std::vector<std::int64_t> row_start{0}, col;
  std::vector<double> value;
  for (std::int64_t r = 0; r < N * A; ++r) {
    for (SparseChain::InnerIterator it(mdp.P, r); it; ++it) {
      col.push_back(it.col());
      value.push_back(it.value());
    }
    if (mdp.fall[r] > 0.0) {
      col.push_back(N);
      value.push_back(mdp.fall[r]);
    }
    row_start.push_back(static_cast<std::int64_t>(col.size()));
  }
  for (int a = 0; a < A; ++a) {
    col.push_back(N);
    value.push_back(1.0);
    row_start.push_back(static_cast<std::int64_t>(col.size()));
  }
  const std::string transitions = petsc_mat(S * A, S, row_start, col, value);
  // Rewards: dense S x A (the fall state's row empty, i.e. 0).
  std::vector<std::int64_t> reward_start{0}, reward_col;
  std::vector<double> reward;
  for (std::int64_t s = 0; s < N; ++s) {
    for (int a = 0; a < A; ++a) {
      reward_col.push_back(a);
      reward.push_back(mdp.distance[s * A + a]);
    }
    reward_start.push_back(static_cast<std::int64_t>(reward.size()));
  }
  reward_start.push_back(static_cast<std::int64_t>(reward.size()));
  const std::string rewards = petsc_mat(S, A, reward_start, reward_col, reward);

  const std::filesystem::path dir(folder);
  std::filesystem::create_directories(dir);
  nlohmann::json info = {
      {"format", "PETSc binary: big-endian, 32-bit indices, float64 (docs/petsc_export.md)"},
      {"states", S},
      {"mesh_nodes", N},
      {"fall_state", N},
      {"actions", A},
      {"transitions",
       {{"file", "transitions.petsc"},
        {"rows", S * A},
        {"columns", S},
        {"row", "state * actions + action"},
        {"nonzeros", value.size()}}},
      {"reward",
       {{"file", "reward.petsc"},
        {"rows", S},
        {"columns", A},
        {"meaning", "expected distance of the step [m], to be maximised"}}},
      {"gamma", gamma},
      {"identity", identity}};
  write_file_atomically((dir / "transitions.petsc").string(), transitions);
  write_file_atomically((dir / "reward.petsc").string(), rewards);
  write_file_atomically((dir / "mdp.json").string(), info.dump(2) + "\n");
}

void export_petsc_mdp(const Transitions& transitions, const std::string& folder, double gamma) {
  StochasticTransitions one;  // a deterministic row is a single terrain sample of weight 1
  one.samples = transitions;
  one.terrain = {{0.0, 1.0}};
  one.num_actions = transitions.num_actions;
  export_petsc_mdp(merge_terrain_samples(one), folder, gamma, transitions.identity);
}

}  // namespace cgopt
