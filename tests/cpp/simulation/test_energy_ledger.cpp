// The energy ledger of a step (energy_ledger.hpp): it closes to the integrator's tolerance, links
// one step to the next, and its terms have the right signs.
#include <cmath>

#include <gtest/gtest.h>

#include "cgopt/control/trial.hpp"
#include "cgopt/core/units.hpp"
#include "cgopt/simulation/energy_ledger.hpp"
#include "cgopt/terrain/terrain_presets.hpp"

#include "test_helpers.hpp"

using namespace cgopt;

namespace {

SimulatorParams tolerance(double rtol) {
  return test_support::with_integrator(SimulatorParams{}.integrator.kind, rtol);
}

/// The largest |residual| over a 20 s trial of the 28 deg telescoping-toe gait on `terrain`.
double worst_residual(const Terrain& terrain, double rtol, TrialResult* out = nullptr) {
  ModelParams p;
  p.toe_extension = ToeExtension::kWhenClear;
  StepSimulator sim(p, ControlParams{}, terrain, tolerance(rtol));
  const WalkerState s0 = WalkerState::from_mesh(p, terrain, {0.0, -0.465, -1.0659, 0.6028});
  TrialParams tp;
  tp.duration = 20.0;
  const TrialResult r = run_trial(sim, s0, fixed_action({28 * kDeg, 2.0}), tp);
  EXPECT_GT(r.steps.size(), 20u);
  EXPECT_FALSE(sim.measure_hip_work());  // the trial restores the simulator's setting
  double worst = 0.0;
  for (const TrialStep& st : r.steps) worst = std::max(worst, std::abs(st.energy.residual()));
  if (out) *out = r;
  return worst;
}
}  // namespace

TEST(EnergyLedger, ClosesToTheIntegratorsTolerance) {
  for (const Terrain& t : {Terrain::flat(), terrain_preset("mild_bumps").terrain}) {
    const double coarse = worst_residual(t, 5e-8), fine = worst_residual(t, 1e-11);
    EXPECT_LT(coarse, 1e-6);  // of a mechanical energy of about 41 J
    EXPECT_LT(fine, 1e-8);
    EXPECT_LT(fine, 0.1 * coarse);  // the residual is the integrator's error: it shrinks with it
  }
}

TEST(EnergyLedger, EachStepStartsWithTheEnergyThePreviousOneEnded) {
  TrialResult r;
  worst_residual(terrain_preset("mild_bumps").terrain, 5e-8, &r);
  for (std::size_t i = 0; i + 1 < r.steps.size(); ++i)
    EXPECT_NEAR(r.steps[i + 1].energy.pre_strike, r.steps[i].energy.end, 1e-11);
  for (const TrialStep& st : r.steps) {
    const StepEnergy& e = st.energy;
    EXPECT_GT(e.toe_off_work, 0.0);    // a 2 kg m/s push adds energy
    EXPECT_GT(e.collision_loss, 0.0);  // a plastic strike removes it
    EXPECT_NEAR(e.launch_kinetic + e.launch_potential, e.pre_strike + e.toe_off_work - e.collision_loss,
                1e-10);
    if (st.outcome.ok) {
      EXPECT_TRUE(std::isfinite(e.rise));
    } else {
      EXPECT_TRUE(std::isnan(e.rise));
    }
  }
}

TEST(EnergyLedger, PassiveWalkerDownASlopeLosesInTheStrikeWhatGravityGives) {
  // The classical passive walker on its limit cycle: no hip work, no push; over a step the
  // potential energy released equals the collision loss of the next strike, so the energy at the
  // end of each step equals the energy at its start minus the loss.
  const ModelParams p = ModelParams::goswami();
  const Terrain slope = Terrain::constant_slope(-3.0 * kDeg);
  StepSimulator sim(p, ControlParams::passive(), slope, tolerance(1e-10));
  TrialParams tp;
  tp.duration = 30.0;
  // A post-collision state at the period-one gait (cgopt.find_fixed_point; |lambda| = 0.58).
  const WalkerState s0 = WalkerState::from_mesh(p, slope, {0.0, -0.5347, -1.0924, 0.7150});
  const TrialResult r = run_trial(sim, s0, fixed_action({0.0, 0.0}), tp);
  ASSERT_GT(r.steps.size(), 20u) << to_string(r.failure);
  for (const TrialStep& st : r.steps) {
    EXPECT_EQ(st.energy.hip_work, 0.0);
    EXPECT_EQ(st.energy.toe_off_work, 0.0);
    EXPECT_NEAR(st.energy.residual(), 0.0, 1e-8);
  }
  // On the cycle: the energy lost per step equals m_total g x step length x sin(3 deg).
  const StepEnergy& last = r.steps[r.steps.size() - 2].energy;
  const StepOutcome& o = r.steps[r.steps.size() - 2].outcome;
  EXPECT_NEAR(last.rise, -o.distance * std::tan(3.0 * kDeg), 1e-9);
  const StepEnergy& next = r.steps[r.steps.size() - 1].energy;
  EXPECT_NEAR(next.collision_loss, -p.total_mass() * p.g * last.rise, 1e-4);
}

TEST(EnergyLedger, PositiveHipWorkIsTheIntegralOfThePowersPositivePart) {
  // One step of the 28 deg gait, its hip power sampled finely along the recorded trajectory: the
  // positive work (Gauss on max(power, 0)) against a trapezoid of that sampling, and its bounds.
  ModelParams p;
  StepSimulator sim(p, ControlParams{}, Terrain::flat());
  sim.set_measure_hip_work(true);
  const WalkerState s0 = WalkerState::from_mesh(p, Terrain::flat(), {0.0, -0.465, -1.0659, 0.6028});
  Trajectory tr;
  tr.dt = 1e-5;
  const StepOutcome o = sim.step(s0, {28 * kDeg, 2.0}, &tr);
  ASSERT_TRUE(o.ok);
  double positive = 0.0, total = 0.0, absolute = 0.0;
  for (std::size_t i = 0; i + 1 < tr.t.size(); ++i) {
    const double h = tr.t[i + 1] - tr.t[i];
    const double pa = tr.torque[i] * tr.y[i][3], pb = tr.torque[i + 1] * tr.y[i + 1][3];
    positive += 0.5 * h * (std::max(pa, 0.0) + std::max(pb, 0.0));
    total += 0.5 * h * (pa + pb);
    absolute += 0.5 * h * (std::abs(pa) + std::abs(pb));
  }
  EXPECT_NEAR(o.hip_work, total, 1e-4 * absolute);
  EXPECT_NEAR(o.hip_positive_work, positive, 1e-3 * absolute);
  // The power changes sign in the step: positive work lies strictly between the net and |work|.
  EXPECT_GT(o.hip_positive_work, std::max(o.hip_work, 0.0) + 0.01 * absolute);
  EXPECT_LT(o.hip_positive_work, absolute);
  // A trial's ledger carries it, and a passive walker does none.
  ControlParams passive = ControlParams::passive();
  StepSimulator psim(p, passive, Terrain::flat());
  psim.set_measure_hip_work(true);
  const StepOutcome po = psim.step(s0, {28 * kDeg, 2.0});
  EXPECT_EQ(po.hip_positive_work, 0.0);
  EXPECT_EQ(step_energy(p, Terrain::flat(), o, 2.0).hip_positive_work, o.hip_positive_work);
}
