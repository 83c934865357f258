#pragma once
// What several C++ test files need: an exception's message, a scratch folder, integrator settings,
// random mesh states over the paper's ranges, the swing toe's position, exact state comparison and
// exact transitions comparison.

#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt::test_support {

/// The what() of the std::invalid_argument that f throws ("" if it throws none).
template <class F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// A fresh, empty folder "cgopt_<suite>_<name>_<pid>" under the temporary directory.
/// A small 4-D mesh the mesh tests share: 7 x 5 x 4 x 6 nodes over the paper's ranges (X1m one
/// terrain period of 7 m).
/// Two refinements' rounds (MdpRefineRound or ChainRefineRound) count the same in every round:
/// nodes, rows simulated and re-weighted, splits and centre steps.
template <class Round>
void expect_same_round_counts(const std::vector<Round>& a, const std::vector<Round>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(a[i].nodes, b[i].nodes) << "round " << i;
    EXPECT_EQ(a[i].rows_simulated, b[i].rows_simulated) << "round " << i;
    EXPECT_EQ(a[i].rows_reweighted, b[i].rows_reweighted) << "round " << i;
    EXPECT_EQ(a[i].splits, b[i].splits) << "round " << i;
    EXPECT_EQ(a[i].centre_steps, b[i].centre_steps) << "round " << i;
  }
}

inline MeshSpec small_4d_mesh_spec() {
  MeshSpec s;
  s.count = {7, 5, 4, 6};
  s.min = {0.0, -0.85, -3.0, -0.1};
  s.max = {7.0, -0.15, -0.4, 5.1};
  return s;
}

inline std::filesystem::path scratch_dir(const std::string& suite, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("cgopt_" + suite + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Simulator settings with the given integrator at its default tolerances.
inline SimulatorParams with_integrator(IntegratorKind kind) {
  SimulatorParams sp;
  sp.integrator.kind = kind;
  return sp;
}

/// Simulator settings with the given integrator at rtol (atol = rtol / 10).
inline SimulatorParams with_integrator(IntegratorKind kind, double rtol) {
  SimulatorParams sp = with_integrator(kind);
  sp.integrator.rtol = rtol;
  sp.integrator.atol = rtol / 10;
  return sp;
}

/// Seeded random post-collision mesh coordinates, X2m..X4m uniform over the paper's mesh ranges
/// (MeshSpec::paper()).
class RandomMeshCoords {
 public:
  explicit RandomMeshCoords(unsigned seed) : rng_(seed) {}
  /// At a given X1m.
  MeshCoords at(double x1) {
    const MeshSpec paper = MeshSpec::paper();
    auto uniform = [&](int d) {
      return std::uniform_real_distribution<double>(paper.min[d], paper.max[d])(rng_);
    };
    MeshCoords m{x1, 0.0, 0.0, 0.0};
    m.x2 = uniform(1);
    m.dtheta1 = uniform(2);
    m.dtheta2 = uniform(3);
    return m;
  }
  /// With X1m uniform over [0, period) too (drawn first).
  MeshCoords over(double period) { return at(std::uniform_real_distribution<double>(0.0, period)(rng_)); }

 private:
  std::mt19937_64 rng_;
};

/// n seeded random post-collision states over the paper's mesh ranges on terrain t (coordinates
/// whose toes cannot both touch t are drawn again).
inline std::vector<WalkerState> random_mesh_states(const ModelParams& p, const Terrain& t, int n,
                                                   unsigned seed) {
  RandomMeshCoords random(seed);
  std::vector<WalkerState> out;
  while (static_cast<int>(out.size()) < n) {
    try {
      out.push_back(WalkerState::from_mesh(p, t, random.over(t.period())));
    } catch (const std::invalid_argument&) {  // toes too far apart on this terrain
    }
  }
  return out;
}

/// The swing toe relative to the stance toe (dx) and above the terrain (clearance) at state s.
struct SwingToe {
  double dx, clearance;
};
inline SwingToe swing_toe(const ModelParams& p, const Terrain& t, const WalkerState& s) {
  const WalkerPoints w = walker_points(p, s, t.height(s.x));
  return {w.swing_toe.x() - s.x, w.swing_toe.y() - t.height(w.swing_toe.x())};
}

inline bool bit_identical(const WalkerState& a, const WalkerState& b) {
  return a.x == b.x && a.theta1 == b.theta1 && a.theta2 == b.theta2 && a.dtheta1 == b.dtheta1 &&
         a.dtheta2 == b.dtheta2;
}

/// Expects a and b to be the same transitions: identity, shape and every row, bit for bit.
inline void expect_identical_transitions(const Transitions& a, const Transitions& b) {
  EXPECT_EQ(a.identity, b.identity);
  EXPECT_EQ(a.num_nodes, b.num_nodes);
  EXPECT_EQ(a.num_actions, b.num_actions);
  EXPECT_EQ(a.successor, b.successor);
  EXPECT_EQ(a.weight, b.weight);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.outcome, b.outcome);
}

}  // namespace cgopt::test_support
