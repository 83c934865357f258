// Uniform-rod legs (ModelParams::legs): the mass matrix, the impact maps and the floating-base
// toe-off (rewind o collide = identity: test_impact.cpp), checked against an independent model of each rod as
// two point masses m/2 at l/2 -+ l/(2 sqrt 3) from its toe (the same mass, centre and moment of inertia m
// l^2/12, exactly); and the mass distribution as a design variable.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {
double cross(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

/// The rod walker as point masses: positions relative to the stance toe, velocities, masses, and
/// which body each belongs to (0 stance leg, 1 hip, 2 swing leg).
struct Points {
  std::vector<Eigen::Vector2d> r, v;
  std::vector<double> m;
  std::vector<int> body;
  Eigen::Vector2d hip, swing_toe;
};

Points rod_points(const ModelParams& p, const WalkerState& s) {
  const double l = p.leg_length(), phi = s.theta1 + s.theta2;
  const Eigen::Vector2d e1(std::cos(s.theta1), std::sin(s.theta1)),
      e1p(-std::sin(s.theta1), std::cos(s.theta1));
  const Eigen::Vector2d ef(std::cos(phi), std::sin(phi)), efp(-std::sin(phi), std::cos(phi));
  Points k;
  k.hip = l * e1;
  const Eigen::Vector2d v_hip = l * e1p * s.dtheta1;
  k.swing_toe = k.hip + l * ef;
  auto add = [&k](const Eigen::Vector2d& r, const Eigen::Vector2d& v, double m, int body) {
    k.r.push_back(r);
    k.v.push_back(v);
    k.m.push_back(m);
    k.body.push_back(body);
  };
  add(k.hip, v_hip, p.mh, 1);
  for (double sign : {-1.0, 1.0}) {
    const double d = l / 2 + sign * l / (2 * std::sqrt(3.0));  // from the toe
    add(d * e1, d * e1p * s.dtheta1, p.m / 2, 0);
    add(k.hip + (l - d) * ef, v_hip + (l - d) * efp * (s.dtheta1 + s.dtheta2), p.m / 2, 2);
  }
  return k;
}

double kinetic(const Points& k) {
  double t = 0.0;
  for (std::size_t i = 0; i < k.r.size(); ++i) t += 0.5 * k.m[i] * k.v[i].squaredNorm();
  return t;
}

/// Angular momentum about c of the bodies in `bodies` (all: -1).
double momentum(const Points& k, const Eigen::Vector2d& c, int only_body = -1) {
  double h = 0.0;
  for (std::size_t i = 0; i < k.r.size(); ++i)
    if (only_body < 0 || k.body[i] == only_body) h += k.m[i] * cross(k.r[i] - c, k.v[i]);
  return h;
}

/// Seeded post-collision states on flat ground over the paper's mesh ranges.
std::vector<WalkerState> post_states(const ModelParams& p, int n) {
  test_support::RandomMeshCoords random(11);
  std::vector<WalkerState> out;
  for (int i = 0; i < n; ++i) out.push_back(WalkerState::from_mesh(p, Terrain::flat(), random.at(0.0)));
  return out;
}
}  // namespace

TEST(UniformRodLegs, MassMatrixIsTheRodsKineticEnergy) {
  const ModelParams p = ModelParams::uniform_rods();
  EXPECT_DOUBLE_EQ(p.leg_inertia(), 2.0 / 12.0);
  EXPECT_EQ(ModelParams{}.leg_inertia(), 0.0);
  for (const WalkerState& s : post_states(p, 50)) {
    const Points k = rod_points(p, s);
    EXPECT_NEAR(kinetic_energy(p, s), kinetic(k), 1e-12 * (1.0 + kinetic(k)));
    double v = 0.0;
    for (std::size_t i = 0; i < k.r.size(); ++i) v += k.m[i] * p.g * k.r[i].y();
    EXPECT_NEAR(potential_energy(p, s, 0.0), v, 1e-12);
  }
  // The rods' inertia changes the mass matrix, not the point-mass part.
  const Eigen::Matrix2d d = mass_matrix(p, 3.5) - mass_matrix(ModelParams{}, 3.5);
  const double I = p.leg_inertia();
  EXPECT_NEAR(d(0, 0), 2 * I, 1e-15);
  EXPECT_NEAR(d(0, 1), I, 1e-15);
  EXPECT_NEAR(d(1, 1), I, 1e-15);
}

TEST(UniformRodLegs, PassiveSwingConservesEnergy) {
  const ModelParams p = ModelParams::uniform_rods();
  const Terrain t = Terrain::flat();
  StepSimulator sim(p, ControlParams::passive(), t,
                    test_support::with_integrator(IntegratorKind::kOdeint, 1e-11));
  StepSimulator point_sim(ModelParams{}, ControlParams::passive(), t);
  int swings = 0;
  for (const WalkerState& s : post_states(p, 40)) {
    const StepOutcome o = sim.step(s, {0.0, 0.0});
    if (o.duration < 0.2) continue;  // swings of some length, ending in a strike or a fall
    ++swings;
    const double e0 = kinetic_energy(p, o.launch) + potential_energy(p, o.launch, 0.0);
    const double e1 = kinetic_energy(p, o.end) + potential_energy(p, o.end, 0.0);
    EXPECT_NEAR(e1, e0, 1e-8) << "duration " << o.duration;
    if (o.ok) {  // the rods walk differently from point masses
      const StepOutcome q = point_sim.step(s, {0.0, 0.0});
      EXPECT_NE(q.duration, o.duration);
    }
  }
  EXPECT_GT(swings, 10);
}

TEST(UniformRodLegs, HeelStrikeConservesBothAngularMomenta) {
  const ModelParams p = ModelParams::uniform_rods();
  for (const WalkerState& post_mesh : post_states(p, 50)) {
    const WalkerState pre = rewind(p, post_mesh);
    const WalkerState post = heel_strike(p, pre);
    const Points a = rod_points(p, pre), b = rod_points(p, post);
    // The whole walker about the striking toe: pre's swing toe, post's stance toe (the origin).
    EXPECT_NEAR(momentum(b, Eigen::Vector2d::Zero()), momentum(a, a.swing_toe), 1e-10);
    // The trailing leg about the hip: pre's stance leg, post's swing leg.
    EXPECT_NEAR(momentum(b, b.hip, 2), momentum(a, a.hip, 0), 1e-10);
    // Positions continuous: the hip is the same point.
    EXPECT_NEAR((b.hip + Eigen::Vector2d(post.x, 0)).x(), (a.hip + Eigen::Vector2d(pre.x, 0)).x(), 1e-12);
  }
}

TEST(UniformRodLegs, StrikeDiffersFromThePointMasses) {
  // (rewind o collide = identity for rods: test_impact.cpp.) The rods' inertia changes the strike.
  const ModelParams p = ModelParams::uniform_rods();
  for (const WalkerState& s : post_states(p, 20))
    EXPECT_GT(std::abs(rewind(p, s).dtheta2 - rewind(ModelParams{}, s).dtheta2), 1e-6);
}

TEST(UniformRodLegs, FloatingBaseToeOffAgreesWithTheMomentumMaps) {
  // toe_off.cpp solves the push and strike on the free walker with its own 4x4 mass matrix;
  // impact.cpp from the two conserved momenta: both must carry the rods' inertia alike.
  const ModelParams p = ModelParams::uniform_rods();
  const Eigen::Vector2d up(0.0, 1.0);
  for (const WalkerState& s : post_states(p, 30)) {
    const WalkerState pre = rewind(p, s);
    for (double impulse : {0.0, 2.0, 6.0}) {
      const ToeOffStrike f = toe_off_strike(p, pre, impulse, up, up);
      const WalkerState m = heel_strike(p, pre, impulse);
      EXPECT_NEAR(f.post.dtheta1, m.dtheta1, 1e-11);
      EXPECT_NEAR(f.post.dtheta2, m.dtheta2, 1e-11);
      EXPECT_NEAR(kinetic_energy(p, pre) + f.toe_off_work - f.collision_loss, kinetic_energy(p, m), 1e-10);
    }
  }
}

TEST(UniformRodLegs, NeedEqualHalvesOfTheLeg) {
  ModelParams p = ModelParams::uniform_rods();
  EXPECT_NO_THROW(p.validate());
  p.a = 0.3;
  EXPECT_NE(test_support::invalid_argument_message([&] { p.validate(); }).find("a = b"), std::string::npos);
}

TEST(MassDistribution, KeepsTheTotalMassAndLegLength) {
  for (double ratio : {0.25, 1.0, 4.0, 10.0})
    for (double a_over_l : {0.2, 0.5, 0.8}) {
      const ModelParams p = ModelParams::with_mass_distribution(ratio, a_over_l);
      EXPECT_NO_THROW(p.validate());
      EXPECT_NEAR(p.total_mass(), ModelParams{}.total_mass(), 1e-12);
      EXPECT_NEAR(p.leg_length(), ModelParams{}.leg_length(), 1e-12);
      EXPECT_NEAR(p.mh / p.m, ratio, 1e-12);
      EXPECT_NEAR(p.a / p.leg_length(), a_over_l, 1e-12);
    }
  const ModelParams paper = ModelParams::with_mass_distribution(1.0, 0.5);
  EXPECT_EQ(paper.m, ModelParams{}.m);
  EXPECT_EQ(paper.a, ModelParams{}.a);
  EXPECT_THROW(ModelParams::with_mass_distribution(0.0, 0.5), std::invalid_argument);
  EXPECT_THROW(ModelParams::with_mass_distribution(1.0, 1.0), std::invalid_argument);
}
