#include "cgopt/job/controller_factory.hpp"

#include <stdexcept>

namespace cgopt {

Controller make_controller(const Config& c, const StepSimulator& sim, const Terrain& terrain,
                           std::shared_ptr<const PolicyTable> table) {
  switch (c.controller) {
    case ControllerKind::kPolicyBarycentric:
    case ControllerKind::kPolicyBarycentricRaw:
    case ControllerKind::kPolicyNearest:
      return policy_controller(c.model, terrain, table, c.controller, c.action);
    case ControllerKind::kValueLookahead:
      return value_lookahead_controller(sim, table);
    case ControllerKind::kOneStep:
      return one_step_planner(sim, paper_one_step_sequence(c.one_step_nominal_deg, c.one_step_spread_deg),
                              c.action.impulse);
    case ControllerKind::kNStep:
      return n_step_planner(sim, c.actions, c.planner_horizon);
    case ControllerKind::kFixed:
      return fixed_action(c.action);
  }
  throw std::logic_error("unknown controller");
}

}  // namespace cgopt
