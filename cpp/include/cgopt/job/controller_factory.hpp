#pragma once
/// @file
/// The trial's controller as a configuration names it ([trial] controller and the keys that go
/// with it, docs/configuration.md): one of the controllers of controllers.hpp, built from the
/// configuration, the trial's simulator and terrain, and the solved policy when it needs one.

#include <memory>

#include "cgopt/control/controllers.hpp"
#include "cgopt/job/config.hpp"

namespace cgopt {

/// The controller of `config.controller`. `table` (the solved policy) must be given when
/// needs_policy(config.controller); the planners and the value lookahead step with their own
/// copy of `simulator`.
Controller make_controller(const Config& config, const StepSimulator& simulator, const Terrain& terrain,
                           std::shared_ptr<const PolicyTable> table);

}  // namespace cgopt
