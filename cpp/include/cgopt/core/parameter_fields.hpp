#pragma once
/// @file
/// One description per parameter struct. A struct `P` lists its fields once, in a static member
/// template beside its members:
///
///   template <class Visit> static void describe_fields(Visit&& visit) {
///     visit(&P::m, Field{"m", "leg mass, a point at distance a from the toe", "kg"}.positive());
///   }
///
/// (a member pointer, or any callable `P& -> T&` for a field inside an array). Every surface that
/// names a field is derived from that list: validate_fields() and so P::validate(), the INI keys
/// of config.cpp with their ranges and units, `cg_solve --defaults` and docs/configuration.md,
/// the transitions identity, the Python attributes and keyword arguments (bindings/
/// described_class.hpp), and summary.json. Defaults are the members' initializers. A new field is
/// written once, in describe_fields(), plus its use.
///
/// Field types: double, int, long, std::uint64_t, bool, std::string, and enumerations with an
/// EnumNames table (enum_names.hpp).
///
/// A field marked omitted_at_default() (a model or control variant added after the identity format
/// was fixed) is left out of fields_text(), fields_json() and a resolved INI file while it holds
/// its default, so that with every such option at its default the transitions identity, the
/// caches and every output are those of the model without the option; `cg_solve --defaults` and
/// the Python classes list it always.

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "cgopt/core/enum_names.hpp"

namespace cgopt {

/// The allowed values of a number, in the field's stored unit. Numbers must also be finite.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool contains(double v) const;
  /// "> 0", "[0, 1)", "any"; integers: "2 to 100000", ">= 0".
  std::string describe(bool integer = false, double display_scale = 1.0) const;
};

/// How one field is named, explained and bounded.
struct Field {
  const char* name = "";  ///< the INI key, the Python attribute and the identity's name
  const char* help = "";  ///< one line: what the field means
  const char* unit = "";  ///< SI unit of the stored value ("" for dimensionless, names and counts)
  Range range;
  bool degrees = false;    ///< an angle stored in rad and written in degrees as the INI key <name>_deg
  bool config_key = true;  ///< false: an execution setting, not read from an INI file
  std::vector<std::string> (*choices)() = nullptr;  ///< strings: the allowed values
  bool non_empty = false;                           ///< strings: must not be empty
  const char* false_word = "false";                 ///< bools: the words for the two values
  const char* true_word = "true";
  bool omit_at_default = false;  ///< left out of identity, summary.json and resolved INI at its default

  Field(const char* n, const char* h, const char* u = "") : name(n), help(h), unit(u) {}
  Field& positive() { return range_of(0.0, kInf, true, false); }
  Field& non_negative() { return range_of(0.0, kInf, false, false); }
  Field& at_most(double hi) {
    range.hi = hi;
    return *this;
  }
  Field& at_least(double lo) { return range_of(lo, kInf, false, false); }
  Field& between(double lo, double hi) { return range_of(lo, hi, false, false); }
  /// (lo, hi]
  Field& above(double lo, double hi) { return range_of(lo, hi, true, false); }
  /// (lo, hi)
  Field& strictly_between(double lo, double hi) { return range_of(lo, hi, true, true); }
  Field& in_degrees() {
    degrees = true;
    return *this;
  }
  Field& not_in_config() {
    config_key = false;
    return *this;
  }
  Field& one_of(std::vector<std::string> (*allowed)()) {
    choices = allowed;
    return *this;
  }
  Field& required() {
    non_empty = true;
    return *this;
  }
  Field& words(const char* when_false, const char* when_true) {
    false_word = when_false;
    true_word = when_true;
    return *this;
  }
  /// An option added after the identity format was fixed (see the file's comment).
  Field& omitted_at_default() {
    omit_at_default = true;
    return *this;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  Field& range_of(double lo, double hi, bool lo_open, bool hi_open) {
    range = Range{lo, hi, lo_open, hi_open};
    return *this;
  }
};

namespace detail {
template <class T>
constexpr bool is_integer_field = std::is_integral_v<T> && !std::is_same_v<T, bool>;

/// The shortest text that reads back as exactly v.
std::string format_number(double v);
/// An angle in degrees: the shortest text d with d * kDeg == radians.
std::string format_degrees(double radians);
/// A finite number written exactly as the whole text (a subnormal such as 1e-320 included: the
/// range then decides); throws std::invalid_argument, also for a number too small to be a double.
double parse_number(const std::string& text);
/// An integer within +-2^53; throws std::invalid_argument.
long parse_integer(const std::string& text);
/// Throws std::invalid_argument("value V out of range; allowed: R") unless f.range holds v; the
/// message shows v and the range times display_scale (1/kDeg: an angle as the INI file writes it).
void check_number(double v, const Field& f, bool integer, double display_scale = 1.0);
/// Throws std::invalid_argument unless the string is allowed by f.
void check_string(const std::string& v, const Field& f);
}  // namespace detail

/// Throws std::invalid_argument naming what is allowed when `value` is not allowed by `f`.
template <class T>
void check_field(const T& value, const Field& f) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
    detail::check_number(static_cast<double>(value), f, detail::is_integer_field<T>);
  else if constexpr (std::is_same_v<T, std::string>)
    detail::check_string(value, f);
}

/// The value as text, in its stored unit (numbers read back exactly; enumerations by name).
template <class T>
std::string field_text(const T& value, const Field& f) {
  if constexpr (std::is_same_v<T, bool>)
    return value ? f.true_word : f.false_word;
  else if constexpr (std::is_enum_v<T>)
    return enum_name(value);
  else if constexpr (std::is_same_v<T, std::string>)
    return value;
  else if constexpr (detail::is_integer_field<T>)
    return std::to_string(value);
  else
    return detail::format_number(value);
}

/// Reads a value of f's type from text in its stored unit and checks it against f; throws
/// std::invalid_argument naming what is allowed.
template <class T>
T parse_field(const std::string& text, const Field& f) {
  T value{};
  if constexpr (std::is_same_v<T, bool>) {
    if (text == f.true_word)
      value = true;
    else if (text == f.false_word)
      value = false;
    else
      throw std::invalid_argument(std::string("allowed: ") + f.false_word + ", " + f.true_word + "; got '" +
                                  text + "'");
  } else if constexpr (std::is_enum_v<T>) {
    value = enum_from_name<T>(text);
  } else if constexpr (std::is_same_v<T, std::string>) {
    value = text;
  } else if constexpr (detail::is_integer_field<T>) {
    const long n = detail::parse_integer(text);
    detail::check_number(static_cast<double>(n), f, true);
    value = static_cast<T>(n);
  } else {
    value = detail::parse_number(text);
  }
  check_field(value, f);
  return value;
}

namespace detail {
std::string summary(const Field& f, bool integer, bool ini_units, const std::string& names);
}  // namespace detail

/// "what it means [unit] (allowed)": the one-line description used by --defaults and the docs.
/// `ini_units`: angles in degrees, as the INI file writes them.
template <class T>
std::string field_summary(const Field& f, bool ini_units) {
  std::string names;
  if constexpr (std::is_enum_v<T>) {
    names = enum_names_joined<T>(" | ");
  } else if constexpr (std::is_same_v<T, bool>) {
    names = std::string(f.false_word) + " | " + f.true_word;
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (f.choices)
      for (const std::string& c : f.choices()) names += (names.empty() ? "" : " | ") + c;
  }
  return detail::summary(f, detail::is_integer_field<T>, ini_units, names);
}

/// The value type of a field reached through `get` from a P.
template <class P, class Get>
using field_type_t = std::remove_reference_t<std::invoke_result_t<Get, P&>>;

/// Calls fn(field reference, Field) for every field of p, const or not.
template <class P, class Fn>
void for_each_field(P& p, Fn&& fn) {
  using Plain = std::remove_const_t<P>;
  Plain::describe_fields([&](auto get, const Field& f) { fn(std::invoke(get, const_cast<Plain&>(p)), f); });
}

/// Throws std::invalid_argument("<prefix>.<field>: value V out of range; allowed: R") for the first
/// field outside its description. Structs call it from validate() before their cross-field checks.
template <class P>
void validate_fields(const P& p, const std::string& prefix) {
  for_each_field(p, [&](const auto& value, const Field& f) {
    try {
      check_field(value, f);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(prefix + "." + f.name + ": " + e.what());
    }
  });
}

/// Calls fn(field reference, Field) for every field of p that a record lists: all but those
/// omitted_at_default() that hold their default (the value of a default-constructed P).
template <class P, class Fn>
void for_each_listed_field(const P& p, Fn&& fn) {
  static const P defaults{};
  P::describe_fields([&](auto get, const Field& f) {
    const auto& value = std::invoke(get, const_cast<P&>(p));
    if (f.omit_at_default &&
        field_text(value, f) == field_text(std::invoke(get, const_cast<P&>(defaults)), f))
      return;
    fn(value, f);
  });
}

/// "name=value name=value ...", every listed field in description order (the transitions identity).
template <class P>
std::string fields_text(const P& p) {
  std::string s;
  for_each_listed_field(p, [&](const auto& value, const Field& f) {
    s += (s.empty() ? "" : " ") + std::string(f.name) + "=" + field_text(value, f);
  });
  return s;
}

}  // namespace cgopt
