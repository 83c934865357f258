#include "cgopt/control/trial_metrics.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "cgopt/terrain/terrain_stats.hpp"

namespace cgopt {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Mean and population SD of v (NaN for an empty v).
void mean_sd(const std::vector<double>& v, double& mean, double& sd) {
  if (v.empty()) {
    mean = sd = kNaN;
    return;
  }
  const double n = static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += x;
  mean = s / n;
  double s2 = 0.0;
  for (double x : v) s2 += (x - mean) * (x - mean);
  sd = std::sqrt(s2 / n);
}

}  // namespace

TrialMetrics trial_metrics(const TrialResult& trial, const Terrain& terrain) {
  TrialMetrics m;
  m.time = trial.time;
  m.steps = trial.successful_steps();
  m.distance = trial.distance;
  m.speed = trial.time > 0.0 ? trial.distance / trial.time : 0.0;
  m.fell = trial.fell;
  m.failure = trial.failure;

  if (!trial.steps.empty()) m.foothold_x.push_back(trial.steps.front().outcome.start.x);
  for (const TrialStep& step : trial.steps) {
    if (!step.outcome.ok) break;
    m.foothold_x.push_back(step.outcome.next.x);
    m.alpha_at_strike.push_back(step.outcome.end.alpha());
    m.alpha_des.push_back(step.action.alpha_des);
    m.toe_off_work += step.energy.toe_off_work;
    m.hip_positive_work += step.energy.hip_positive_work;
  }
  m.positive_work = m.toe_off_work + m.hip_positive_work;
  m.foothold_h.reserve(m.foothold_x.size());
  m.foothold_phase.reserve(m.foothold_x.size());
  for (double x : m.foothold_x) {
    m.foothold_h.push_back(terrain.height(x));
    m.foothold_phase.push_back(terrain.wrap(x));
  }

  if (m.foothold_x.size() >= 2) {
    const FootholdStats f = foothold_stats(terrain, m.foothold_x);
    m.step_height_mean = f.step_height_mean;
    m.step_height_sd = f.step_height_sd;
    m.step_length_mean = f.step_length_mean;
    m.step_length_sd = f.step_length_sd;
  } else {
    m.step_height_mean = m.step_height_sd = m.step_length_mean = m.step_length_sd = kNaN;
  }
  mean_sd(m.alpha_at_strike, m.alpha_mean, m.alpha_sd);
  mean_sd(m.alpha_des, m.alpha_des_mean, m.alpha_des_sd);
  return m;
}

double cost_of_transport(const TrialMetrics& metrics, const ModelParams& model) {
  if (!(metrics.distance > 0.0)) return kNaN;
  return metrics.positive_work / (model.total_mass() * model.g * metrics.distance);
}

TrialTable trial_table(const TrialResult& trial, const ModelParams& model, const Terrain& terrain) {
  TrialTable t;
  for (const TrialStep& step : trial.steps) {
    const StepOutcome& o = step.outcome;
    const MeshCoords mc = o.start.to_mesh(model, terrain);
    t.t_start.push_back(step.t_start);
    t.duration.push_back(o.duration);
    t.x.push_back(o.start.x);
    t.foothold_h.push_back(terrain.height(o.start.x));
    t.step_length.push_back(o.ok ? o.distance : kNaN);
    t.alpha_des.push_back(step.action.alpha_des);
    t.impulse.push_back(step.action.impulse);
    t.alpha_at_strike.push_back(o.ok ? o.end.alpha() : kNaN);
    t.x1.push_back(mc.x1);
    t.x2.push_back(mc.x2);
    t.dtheta1.push_back(mc.dtheta1);
    t.dtheta2.push_back(mc.dtheta2);
    const StepEnergy& e = step.energy;
    t.energy_pre_strike.push_back(e.pre_strike);
    t.toe_off_work.push_back(e.toe_off_work);
    t.collision_loss.push_back(e.collision_loss);
    t.launch_kinetic.push_back(e.launch_kinetic);
    t.launch_potential.push_back(e.launch_potential);
    t.hip_work.push_back(e.hip_work);
    t.hip_positive_work.push_back(e.hip_positive_work);
    t.energy_end.push_back(e.end);
    t.rise.push_back(e.rise);
    t.ledger_residual.push_back(e.residual());
    t.ok.push_back(o.ok ? 1 : 0);
    t.failure.push_back(static_cast<int>(o.failure));
  }
  return t;
}

std::string steps_csv(const TrialTable& t) {
  std::ostringstream csv;
  csv.precision(12);
  csv << "step,t_start,duration,x,foothold_h,step_length,alpha_des,impulse,ok,failure,x2,dtheta1,"
         "dtheta2,energy_pre_strike,toe_off_work,collision_loss,launch_kinetic,launch_potential,"
         "hip_work,hip_positive_work,energy_end,rise,ledger_residual\n";
  for (std::size_t i = 0; i < t.size(); ++i) {
    // A failed step's length is StepOutcome::distance's 0 in the file (the table holds NaN).
    const double step_length = t.ok[i] ? t.step_length[i] : 0.0;
    csv << i << "," << t.t_start[i] << "," << t.duration[i] << "," << t.x[i] << "," << t.foothold_h[i] << ","
        << step_length << "," << t.alpha_des[i] << "," << t.impulse[i] << "," << (t.ok[i] ? 1 : 0) << ","
        << to_string(static_cast<StepFailure>(t.failure[i])) << "," << t.x2[i] << "," << t.dtheta1[i] << ","
        << t.dtheta2[i] << "," << t.energy_pre_strike[i] << "," << t.toe_off_work[i] << ","
        << t.collision_loss[i] << "," << t.launch_kinetic[i] << "," << t.launch_potential[i] << ","
        << t.hip_work[i] << "," << t.hip_positive_work[i] << "," << t.energy_end[i] << "," << t.rise[i] << ","
        << t.ledger_residual[i] << "\n";
  }
  return csv.str();
}

}  // namespace cgopt
