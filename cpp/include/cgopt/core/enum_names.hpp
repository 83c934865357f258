#pragma once
/// @file
/// One table of names per enumeration, and the conversions every surface uses (INI keys, Python
/// attributes, run files, messages). An enumeration `E` gets names by specialising EnumNames next to
/// its declaration:
///
///   template <> struct EnumNames<ToeOffModel> {
///     static constexpr std::pair<ToeOffModel, const char*> kNames[] = {
///         {ToeOffModel::kSequential, "sequential"}, ...};
///   };
///
/// Names are stable: files and scripts store them. A renamed value keeps its old name as a
/// deprecated alias, accepted on input and never written, by specialising EnumAliases:
///
///   template <> struct EnumAliases<SolverMethod> {
///     static constexpr std::pair<const char*, SolverMethod> kAliases[] = {{"mpi", ...}};
///   };

#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace cgopt {

template <class E>
struct EnumNames;  // specialised per enumeration

/// Deprecated names of E's values (none unless specialised).
template <class E>
struct EnumAliases {
  static constexpr std::pair<const char*, E> kAliases[1] = {{nullptr, E{}}};
};

/// Whether E has a table of names.
template <class E, class = void>
struct has_enum_names : std::false_type {};
template <class E>
struct has_enum_names<E, std::void_t<decltype(EnumNames<E>::kNames)>> : std::true_type {};

/// The names of E's values, in the table's order.
template <class E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& entry : EnumNames<E>::kNames) names.emplace_back(entry.second);
  return names;
}

/// "a, b, c": the allowed names, for messages.
template <class E>
std::string enum_names_joined(const char* separator = ", ") {
  std::string joined;
  for (const auto& entry : EnumNames<E>::kNames)
    joined += (joined.empty() ? "" : separator) + std::string(entry.second);
  return joined;
}

/// True if `name` is the name of one of E's values (aliases not counted).
template <class E>
bool is_enum_name(const std::string& name) {
  for (const auto& entry : EnumNames<E>::kNames)
    if (name == entry.second) return true;
  return false;
}

template <class E>
std::string enum_name(E value) {
  for (const auto& [v, name] : EnumNames<E>::kNames)
    if (v == value) return name;
  return "unknown";
}

/// "'old' is deprecated: use 'new'" if `name` is a deprecated alias of E, else "".
template <class E>
std::string enum_deprecation(const std::string& name) {
  for (const auto& [alias, v] : EnumAliases<E>::kAliases)
    if (alias != nullptr && name == alias) return "'" + name + "' is deprecated: use '" + enum_name(v) + "'";
  return "";
}

/// The value of a name or of a deprecated alias (enum_deprecation says which). Throws
/// std::invalid_argument("allowed: a, b, c; got 'x'").
template <class E>
E enum_from_name(const std::string& name) {
  for (const auto& [v, n] : EnumNames<E>::kNames)
    if (name == n) return v;
  for (const auto& [alias, v] : EnumAliases<E>::kAliases)
    if (alias != nullptr && name == alias) return v;
  throw std::invalid_argument("allowed: " + enum_names_joined<E>() + "; got '" + name + "'");
}

}  // namespace cgopt
