#include "cgopt/simulation/energy_ledger.hpp"

#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/toe_off.hpp"

namespace cgopt {

StepEnergy step_energy(const ModelParams& model, const Terrain& terrain, const StepOutcome& o,
                       double impulse) {
  StepEnergy e;
  const WalkerState& s = o.start;
  const double toe_y = terrain.height(s.x);
  auto energy = [&model](const WalkerState& w, double y) {
    return kinetic_energy(model, w) + potential_energy(model, w, y);
  };
  if (model.toe_off_timing == ToeOffTiming::kBeforeNextStrike) {
    // The step opens at s itself (a real post-collision state: no opening strike in this step's
    // account) and closes with the push and the strike at its end.
    e.pre_strike = energy(s, toe_y);
    e.launch_kinetic = kinetic_energy(model, o.launch);
    e.launch_potential = potential_energy(model, o.launch, toe_y);
    e.hip_work = o.hip_work;
    e.hip_positive_work = o.hip_positive_work;
    e.toe_off_work = e.collision_loss = 0.0;
    e.end = energy(o.end, toe_y);
    if (o.ok) {
      const double next_toe_y = walker_points(model, o.end, toe_y).swing_toe.y();
      const Eigen::Vector2d lead_normal(-terrain.slope(o.next.x), 1.0),
          trail_normal(-terrain.slope(s.x), 1.0);
      const ToeOffStrike strike = toe_off_strike(model, o.end, impulse, lead_normal, trail_normal);
      e.toe_off_work = strike.toe_off_work;
      e.collision_loss = strike.collision_loss;
      e.end = energy(o.next, next_toe_y);
      e.rise = next_toe_y - toe_y;
    }
    return e;
  }
  // s- stands on s's swing toe: its height from the geometry (not the terrain, which a mesh state
  // touches only to kGroundTolerance), so that both sides of the strike use one set of heights.
  const double pre_toe_y = walker_points(model, s, toe_y).swing_toe.y();
  const WalkerState pre = rewind(model, s);
  e.pre_strike = energy(pre, pre_toe_y);
  if (o.failure == StepFailure::kAirborne) {
    e.toe_off_work = e.collision_loss = e.hip_work = e.hip_positive_work = 0.0;
    e.launch_kinetic = kinetic_energy(model, pre);
    e.launch_potential = potential_energy(model, pre, pre_toe_y);
    e.end = e.pre_strike;
    return e;
  }
  const Eigen::Vector2d lead_normal(-terrain.slope(s.x), 1.0), trail_normal(-terrain.slope(pre.x), 1.0);
  if (model.toe_off_timing == ToeOffTiming::kAfterStrike) {  // the plain strike, then the push
    e.collision_loss = toe_off_strike(model, pre, 0.0, lead_normal, trail_normal).collision_loss;
    const bool pushed =
        impulse > 0.0 && o.failure != StepFailure::kTrailingToeStays;  // failed before the push
    e.toe_off_work =
        pushed ? toe_off_after_strike(model, s, impulse, lead_normal, trail_normal).toe_off_work : 0.0;
  } else {
    const ToeOffStrike strike = toe_off_strike(model, pre, impulse, lead_normal, trail_normal);
    e.toe_off_work = strike.toe_off_work;
    e.collision_loss = strike.collision_loss;
  }
  e.launch_kinetic = kinetic_energy(model, o.launch);
  e.launch_potential = potential_energy(model, o.launch, toe_y);
  e.hip_work = o.hip_work;
  e.hip_positive_work = o.hip_positive_work;
  e.end = energy(o.end, toe_y);
  if (o.ok) e.rise = walker_points(model, o.end, toe_y).swing_toe.y() - toe_y;
  return e;
}

}  // namespace cgopt
