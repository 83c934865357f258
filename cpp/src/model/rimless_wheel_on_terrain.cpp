#include "cgopt/model/rimless_wheel_on_terrain.hpp"

#include <cmath>
#include <stdexcept>

namespace cgopt {

RimlessWheelOnTerrain::RimlessWheelOnTerrain(const RimlessWheelParams& params, const Terrain& terrain)
    : wheel_(params), terrain_(terrain) {
  if (!terrain.steps().empty())
    throw std::invalid_argument(
        "rimless wheel: the terrain has " + std::to_string(terrain.steps().size()) +
        " steps; the wheel steps on the local slope at its foothold, which does not see a riser between "
        "two contacts (use a terrain without steps)");
}

double RimlessWheelOnTerrain::slope_at(double x) const { return -std::atan(terrain_.slope(x)); }

WalkerStep RimlessWheelOnTerrain::step(const WalkerPoint& x, int action, double) const {
  WalkerStep s;
  if (!std::isfinite(x[0])) return wheel_.step(WalkerPoint{x[0]}, action, 0.0);  // not a state: fails
  if (terrain_.in_gap(x[0])) {                                                   // no ground to stand on
    s.failure = kFootholdInGap;
    return s;
  }
  const double gamma = slope_at(x[0]);
  s = wheel_.step(WalkerPoint{x[1]}, action, -gamma);
  if (!s.ok) return s;
  const double next_x = x[0] + s.distance;
  if (terrain_.in_gap(next_x)) return WalkerStep{false, kFootholdInGap, {}, 0.0, 0.0};
  s.next = WalkerPoint{next_x, s.next[0]};
  return s;
}

std::string RimlessWheelOnTerrain::failure_name(std::uint8_t code) const {
  return code == kFootholdInGap ? "foothold_in_gap" : wheel_.failure_name(code);
}

std::string RimlessWheelOnTerrain::identity() const {
  return wheel_.identity() + "terrain " + terrain_.describe() + "\n";
}

}  // namespace cgopt
