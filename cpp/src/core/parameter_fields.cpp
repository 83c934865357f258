#include "cgopt/core/parameter_fields.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "cgopt/core/units.hpp"

namespace cgopt {

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open ? v < hi : v <= hi;
  return above_lo && below_hi;
}

std::string Range::describe(bool integer, double display_scale) const {
  const auto text = [&](double v) { return detail::format_number(v * display_scale); };
  const bool no_lo = std::isinf(lo), no_hi = std::isinf(hi);
  if (no_lo && no_hi) return "any";
  if (no_hi) return (lo_open ? "> " : ">= ") + text(lo);
  if (no_lo) return (hi_open ? "< " : "<= ") + text(hi);
  if (integer && !lo_open && !hi_open) return text(lo) + " to " + text(hi);
  return (lo_open ? "(" : "[") + text(lo) + ", " + text(hi) + (hi_open ? ")" : "]");
}

namespace detail {

std::string format_number(double v) {
  // Whole numbers as integers (100000, not the shorter 1e+05): counts and bounds read naturally.
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string format_degrees(double radians) {
  // The shortest degree text whose value times kDeg is exactly `radians` (28 deg, not 28.000000000000004).
  for (int digits = 1; digits <= 17; ++digits) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.*g", digits, radians / kDeg);
    if (std::strtod(buf, nullptr) * kDeg == radians) return format_number(std::strtod(buf, nullptr));
  }
  return format_number(radians / kDeg);
}

double parse_number(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  const bool range_error = errno == ERANGE;
  if (end == begin || static_cast<std::size_t>(end - begin) != text.size())
    throw std::invalid_argument("expected a number, got '" + text + "'");
  if (!std::isfinite(v)) throw std::invalid_argument("expected a finite number, got '" + text + "'");
  // strtod flags a subnormal result (1e-320) as a range error too: it is a number all the same, and
  // the field's range judges it. Only a non-zero number that rounds to 0 cannot be represented.
  if (range_error && v == 0.0)
    throw std::invalid_argument("'" + text + "' is too close to 0 for a double (the smallest is 4.9e-324)");
  return v;
}

long parse_integer(const std::string& text) {
  const double v = parse_number(text);
  if (v != std::floor(v)) throw std::invalid_argument("expected an integer, got '" + text + "'");
  // Beyond 2^53 doubles skip integers, and beyond long's range the cast is undefined behaviour.
  if (std::abs(v) > 9007199254740992.0)
    throw std::invalid_argument("integer out of range (|n| <= 2^53), got '" + text + "'");
  return static_cast<long>(v);
}

void check_number(double v, const Field& f, bool integer, double display_scale) {
  if (f.range.contains(v)) return;
  std::ostringstream s;
  s << "value " << format_number(v * display_scale)
    << " out of range; allowed: " << f.range.describe(integer, display_scale);
  throw std::invalid_argument(s.str());
}

void check_string(const std::string& v, const Field& f) {
  if (f.non_empty && v.empty()) throw std::invalid_argument("must not be empty");
  if (!f.choices) return;
  std::string allowed;
  for (const std::string& c : f.choices()) {
    if (c == v) return;
    allowed += (allowed.empty() ? "" : ", ") + c;
  }
  throw std::invalid_argument("allowed: " + allowed + "; got '" + v + "'");
}

}  // namespace detail

std::string detail::summary(const Field& f, bool integer, bool ini_units, const std::string& names) {
  std::string s = f.help;
  const bool deg = ini_units && f.degrees;
  const std::string unit = deg ? "deg" : f.unit;
  if (!unit.empty()) s += " [" + unit + "]";
  const bool bounded = !std::isinf(f.range.lo) || !std::isinf(f.range.hi);
  if (bounded) s += " (" + f.range.describe(integer, deg ? 1.0 / kDeg : 1.0) + ")";
  if (!names.empty()) s += ": " + names;
  return s;
}

}  // namespace cgopt
