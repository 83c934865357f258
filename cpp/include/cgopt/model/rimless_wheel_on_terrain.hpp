#pragma once
/// @file
/// The rimless wheel (rimless_wheel.hpp) on a deterministic terrain (terrain.hpp): every step is the
/// wheel's closed-form step on the terrain's local slope at the step's foothold, the stance spoke's
/// contact point (docs/rimless_wheel.md, "Deterministic terrains"). This is the tangent-plane
/// reading of the random-slope model, with the slope read off the terrain instead of drawn: the step
/// from contact x rolls on the plane through the contact of slope gamma(x) = -atan(h'(x)) (> 0
/// downhill; h' the terrain's right derivative, grade included), so the next contact lies
/// 2 l sin(alpha) along that plane, at x + 2 l sin(alpha) cos(gamma(x)); the height the terrain has
/// there is not looked at (the next step starts on its own plane, as on random slopes).
///
/// State (a 2-D mesh): x[0] = the contact point's x [m] (the mesh's periodic X1m over one terrain
/// period: next states are not wrapped, the mesh wraps them), x[1] = omega [rad/s] just after the
/// collision. The step's terrain sample is not used: the chain of this deterministic walker has one
/// sample of weight 1.
///
/// Failures: the wheel's (1, fell_backward), and 2 (foothold_in_gap): the contact, or the next one,
/// lies in one of the terrain's gaps (bottomless: the spoke finds no ground). Terrains with steps
/// are refused: a riser between two contacts is a jump of the ground that the tangent plane at the
/// foothold does not see, so the wheel would roll through it as if it were not there.

#include <cstdint>
#include <string>
#include <vector>

#include "cgopt/model/rimless_wheel.hpp"
#include "cgopt/model/walker.hpp"
#include "cgopt/terrain/terrain.hpp"

namespace cgopt {

/// RimlessWheelOnTerrain's failure code: the contact or the next contact lies in a gap.
inline constexpr std::uint8_t kFootholdInGap = 2;

class RimlessWheelOnTerrain final : public Walker {
 public:
  /// Validates `params`; throws std::invalid_argument for a terrain with steps (see the file comment).
  RimlessWheelOnTerrain(const RimlessWheelParams& params, const Terrain& terrain);

  const RimlessWheel& wheel() const { return wheel_; }
  const Terrain& terrain() const { return terrain_; }
  /// The slope gamma the step from contact x rolls on [rad], > 0 downhill.
  double slope_at(double x) const;

  std::string name() const override { return "rimless_wheel"; }
  int state_dims() const override { return 2; }
  std::vector<std::string> state_names() const override { return {"x", "omega"}; }
  int num_actions() const override { return wheel_.num_actions(); }
  /// x = (contact x [m], omega [rad/s]); terrain_value is not used.
  WalkerStep step(const WalkerPoint& x, int action, double terrain_value) const override;
  std::string failure_name(std::uint8_t code) const override;
  std::string identity() const override;

 private:
  RimlessWheel wheel_;
  Terrain terrain_;
};

}  // namespace cgopt
