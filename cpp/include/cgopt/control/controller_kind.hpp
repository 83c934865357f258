#pragma once
/// @file
/// The controllers a trial can walk with, by name: one vocabulary for the INI key
/// `[trial] controller`, cg_solve's summary and Python (docs/controllers.md).

#include "cgopt/core/enum_names.hpp"

namespace cgopt {

enum class ControllerKind {
  kPolicyBarycentric,     ///< the solved policy, barycentric interpolation over the simplex
  kPolicyBarycentricRaw,  ///< the same without snapping actions to the action set
  kPolicyNearest,         ///< the solved policy at the nearest node
  kValueLookahead,        ///< one simulated step per action, scored by reward + gamma J(next)
  kOneStep,               ///< the paper's one-step planner (no value function)
  kNStep,                 ///< exhaustive search over a few steps (no value function)
  kFixed,                 ///< one action every step ([action])
};
template <>
struct EnumNames<ControllerKind> {
  static constexpr std::pair<ControllerKind, const char*> kNames[] = {
      {ControllerKind::kPolicyBarycentric, "policy_barycentric"},
      {ControllerKind::kPolicyBarycentricRaw, "policy_barycentric_raw"},
      {ControllerKind::kPolicyNearest, "policy_nearest"},
      {ControllerKind::kValueLookahead, "value_lookahead"},
      {ControllerKind::kOneStep, "one_step"},
      {ControllerKind::kNStep, "n_step"},
      {ControllerKind::kFixed, "fixed"},
  };
};
inline ControllerKind controller_kind_from_string(const std::string& name) {
  return enum_from_name<ControllerKind>(name);
}
inline std::string to_string(ControllerKind kind) { return enum_name(kind); }

/// Whether a controller executes the solved policy by interpolating it (policy_controller).
inline bool is_policy_interpolation(ControllerKind kind) {
  return kind == ControllerKind::kPolicyBarycentric || kind == ControllerKind::kPolicyBarycentricRaw ||
         kind == ControllerKind::kPolicyNearest;
}

/// Whether a controller needs the solved policy (or value).
inline bool needs_policy(ControllerKind kind) {
  return is_policy_interpolation(kind) || kind == ControllerKind::kValueLookahead;
}

}  // namespace cgopt
