#pragma once
/// @file
/// What a trial achieved, as the paper reports it (Byl & Tedrake 2008, Section III and Figs 6-9):
/// time walked, steps, distance, whether and why the walker fell, the footholds and their pattern
/// on the periodic terrain, the SD of step-to-step foothold heights and the SD of the inter-leg
/// angle; and the trial as a per-step table for analysis and plots.
///
/// Definitions (n = number of successful steps, i = 0 .. n-1; SDs are population SDs, dividing by
/// the number of values, as in terrain_stats.hpp):
///  - footholds x_0 .. x_n: absolute x of every stance toe, x_0 the initial one, x_{i+1} the stance
///    toe after successful step i (= steps[i].outcome.next.x); heights h_k = terrain.height(x_k).
///  - step-to-step foothold height of step i: dh_i = h_{i+1} - h_i [m]; step length dx_i = x_{i+1} - x_i.
///    step_height_sd = SD of (dh_0 .. dh_{n-1}) (the paper's "step-to-step heights between footholds",
///    3.3 cm for the optimal policy, 5.0 cm for the one-step planner), computed by foothold_stats().
///  - alpha at strike of step i: the inter-leg angle of the pre-collision state of its heel strike,
///    alpha_i = theta2 - pi of steps[i].outcome.end (> 0: the leading leg ahead). alpha_sd = SD of
///    (alpha_0 .. alpha_{n-1}) (the paper's "SD in alpha", 5.9 deg and 8.8 deg).
///  - commanded alpha_des_i = steps[i].action.alpha_des of the same successful steps; alpha_des_sd
///    its SD (the set point, which Fig. 9 shows varying little under the one-step planner).
///  - foothold pattern: phase_k = x_k mod period in [0, period) (Figs 6 and 8).
///  - actuator work of the successful steps (their energy ledgers, energy_ledger.hpp): toe_off_work
///    = sum of the pushes' work, hip_positive_work = sum of the hip torque's positive work (negative
///    work is not recovered), positive_work their sum; the mechanical cost of transport
///    (cost_of_transport) is positive_work / (m_total g distance).
/// A statistic of an empty set is NaN (no successful step: every SD and mean is NaN).

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/control/trial.hpp"
#include "cgopt/core/parameter_fields.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/simulation/step_simulator.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

struct TrialMetrics {
  double time = 0.0;
  long steps = 0;
  double distance = 0.0;
  double speed = 0.0;
  bool fell = false;
  StepFailure failure = StepFailure::kNone;

  std::vector<double> foothold_x;
  std::vector<double> foothold_h;
  std::vector<double> foothold_phase;

  double step_height_mean = 0.0;
  double step_height_sd = 0.0;
  double step_length_mean = 0.0;
  double step_length_sd = 0.0;

  std::vector<double> alpha_at_strike;
  double alpha_mean = 0.0;
  double alpha_sd = 0.0;
  std::vector<double> alpha_des;
  double alpha_des_mean = 0.0;
  double alpha_des_sd = 0.0;
  double toe_off_work = 0.0;
  double hip_positive_work = 0.0;
  double positive_work = 0.0;

  template <class Visit>
  static void describe_fields(Visit&& visit) {
    using S = TrialMetrics;
    visit(&S::time, Field{"time", "time walked (the failed last step's duration included)", "s"});
    visit(&S::steps, Field{"steps", "successful steps n"});
    visit(&S::distance, Field{"distance", "x_n - x_0", "m"});
    visit(&S::speed, Field{"speed", "distance / time (0 if time is 0)", "m/s"});
    visit(&S::fell, Field{"fell", "the trial ended in a failed step"});
    visit(&S::failure, Field{"failure", "why the last step failed ('none' if it did not)"});
    visit(&S::foothold_x,
          Field{"foothold_x", "absolute x of every stance toe, the initial one first (n + 1)", "m"});
    visit(&S::foothold_h, Field{"foothold_h", "terrain height at each foothold", "m"});
    visit(&S::foothold_phase,
          Field{"foothold_phase", "foothold x mod the terrain period, in [0, period) (Figs 6 and 8)", "m"});
    visit(&S::step_height_mean, Field{"step_height_mean", "mean of h_{i+1} - h_i", "m"});
    visit(&S::step_height_sd,
          Field{"step_height_sd", "SD of step-to-step foothold heights h_{i+1} - h_i (paper: 3.3 / 5.0 cm)",
                "m"});
    visit(&S::step_length_mean, Field{"step_length_mean", "mean of x_{i+1} - x_i", "m"});
    visit(&S::step_length_sd, Field{"step_length_sd", "SD of x_{i+1} - x_i", "m"});
    visit(&S::alpha_at_strike,
          Field{"alpha_at_strike", "inter-leg angle theta2 - pi before each heel strike (n)", "rad"});
    visit(&S::alpha_mean, Field{"alpha_mean", "mean alpha at strike", "rad"});
    visit(&S::alpha_sd, Field{"alpha_sd", "SD of alpha at strike (paper: 5.9 / 8.8 deg)", "rad"});
    visit(&S::alpha_des, Field{"alpha_des", "commanded alpha_des of each successful step (n)", "rad"});
    visit(&S::alpha_des_mean, Field{"alpha_des_mean", "mean commanded alpha_des", "rad"});
    visit(&S::alpha_des_sd, Field{"alpha_des_sd", "SD of the commanded alpha_des", "rad"});
    visit(&S::toe_off_work, Field{"toe_off_work", "work of the toe-off pushes of the successful steps", "J"});
    visit(&S::hip_positive_work,
          Field{"hip_positive_work", "positive work of the hip torque over the successful steps", "J"});
    visit(&S::positive_work, Field{"positive_work", "toe_off_work + hip_positive_work", "J"});
  }
};

/// Metrics of `trial` walked on `terrain` (the terrain its simulator used). A trial without any
/// step (none recorded) has no initial foothold: its foothold arrays are empty.
TrialMetrics trial_metrics(const TrialResult& trial, const Terrain& terrain);

/// The mechanical cost of transport of a trial walked by `model`: positive_work / (m_total g
/// distance) (dimensionless; NaN if the trial advanced no distance).
double cost_of_transport(const TrialMetrics& metrics, const ModelParams& model);

/// The trial step by step: row j is steps[j], the failed last step included. Columns that need a
/// heel strike (step_length, alpha_at_strike) are NaN in a failed row.
struct TrialTable {
  std::vector<double> t_start;          ///< trial time at the start of the step [s]
  std::vector<double> duration;         ///< [s]
  std::vector<double> x;                ///< stance-toe x at the start (the foothold stepped from) [m]
  std::vector<double> foothold_h;       ///< terrain height at x [m]
  std::vector<double> step_length;      ///< outcome.distance = x of the next stance toe - x [m]
  std::vector<double> alpha_des;        ///< commanded set point [rad]
  std::vector<double> impulse;          ///< commanded toe-off impulse [kg m/s]
  std::vector<double> alpha_at_strike;  ///< theta2 - pi of the pre-collision state [rad]
  /// Mesh coordinates of the post-collision state the step started from (where the controller
  /// chose the action): X1m = x mod period is `x1`, X2m the swing toe relative to the stance toe.
  std::vector<double> x1, x2, dtheta1, dtheta2;  ///< [m], [m], [rad/s], [rad/s]
  /// The step's energy ledger (energy_ledger.hpp) [J]; rise [m] is NaN in a failed row.
  std::vector<double> energy_pre_strike, toe_off_work, collision_loss, launch_kinetic, launch_potential,
      hip_work, hip_positive_work, energy_end, rise, ledger_residual;
  std::vector<std::uint8_t> ok;  ///< 1 if the step ended in a heel strike
  std::vector<int> failure;      ///< static_cast<int>(StepFailure), 0 = kNone
  std::size_t size() const { return t_start.size(); }
};

TrialTable trial_table(const TrialResult& trial, const ModelParams& model, const Terrain& terrain);

/// The table as CSV text, a run folder's steps.csv: a header line, then one line per row, numbers
/// with 12 significant digits. Columns: step (the row index), t_start, duration, x, foothold_h,
/// step_length (0, not NaN, in a failed row), alpha_des, impulse, ok (1 or 0), failure (the
/// StepFailure's name), x2, dtheta1, dtheta2, then the ledger: energy_pre_strike, toe_off_work,
/// collision_loss, launch_kinetic, launch_potential, hip_work, hip_positive_work, energy_end, rise,
/// ledger_residual.
std::string steps_csv(const TrialTable& table);

}  // namespace cgopt
