#pragma once
/// @file Umbrella header.
#include "cgopt/compass_gait.hpp"
#include "cgopt/impact.hpp"
#include "cgopt/model_params.hpp"
#include "cgopt/step_simulator.hpp"
#include "cgopt/swing_integrator.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/version.hpp"
#include "cgopt/walker_state.hpp"
#include "cgopt/trial.hpp"
