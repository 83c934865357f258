#pragma once
/// @file
/// A described parameter struct (parameter_fields.hpp) as a JSON object, for summary.json.

#include <nlohmann/json.hpp>

#include "cgopt/core/parameter_fields.hpp"

namespace cgopt {

/// {"name": value, ...}: numbers as numbers, enumerations by name, in description order (the
/// listed fields: for_each_listed_field).
template <class P>
nlohmann::json fields_json(const P& p) {
  nlohmann::json j = nlohmann::json::object();
  for_each_listed_field(p, [&](const auto& value, const Field& f) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_enum_v<T>)
      j[f.name] = enum_name(value);
    else
      j[f.name] = value;
  });
  return j;
}

}  // namespace cgopt
