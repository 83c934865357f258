#include "cgopt/config.hpp"

#include <ini.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>

namespace cgopt {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// One configuration key: how to read it from text, how to write it back, and its range.
struct Key {
  std::string section, name, help;
  std::function<void(Config&, const std::string&)> set;  // throws std::invalid_argument
  std::function<std::string(const Config&)> get;
};

std::string format(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

double parse_double(const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    throw std::invalid_argument("expected a number, got '" + text + "'");
  }
  if (used != text.size()) throw std::invalid_argument("expected a number, got '" + text + "'");
  if (!std::isfinite(v)) throw std::invalid_argument("expected a finite number, got '" + text + "'");
  return v;
}

long parse_long(const std::string& text) {
  const double v = parse_double(text);
  if (v != std::floor(v)) throw std::invalid_argument("expected an integer, got '" + text + "'");
  return static_cast<long>(v);
}

/// A double key with an allowed interval [lo, hi] (inclusive unless open).
Key number(std::string section, std::string name, std::string help,
           std::function<double&(Config&)> ref, double lo, double hi, bool lo_open = false) {
  Key k;
  k.section = std::move(section);
  k.name = std::move(name);
  k.help = std::move(help);
  k.set = [ref, lo, hi, lo_open](Config& c, const std::string& text) {
    const double v = parse_double(text);
    if ((lo_open ? v <= lo : v < lo) || v > hi) {
      std::ostringstream s;
      s << "value " << v << " out of range: allowed ";
      if (std::isinf(hi)) s << (lo_open ? "> " : ">= ") << lo;
      else if (std::isinf(lo)) s << "<= " << hi;
      else s << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      throw std::invalid_argument(s.str());
    }
    ref(c) = v;
  };
  k.get = [ref](const Config& c) { return format(ref(const_cast<Config&>(c))); };
  return k;
}

const std::vector<Key>& keys() {
  static const std::vector<Key> table = [] {
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<Key> t;
    auto num = [&](const char* s, const char* n, const char* h, std::function<double&(Config&)> r,
                   double lo, double hi, bool lo_open = false) {
      t.push_back(number(s, n, h, std::move(r), lo, hi, lo_open));
    };
    num("model", "m", "leg mass [kg]", [](Config& c) -> double& { return c.model.m; }, 0, inf, true);
    num("model", "mh", "hip mass [kg]", [](Config& c) -> double& { return c.model.mh; }, 0, inf, true);
    num("model", "a", "toe to leg mass [m]", [](Config& c) -> double& { return c.model.a; }, 0, inf, true);
    num("model", "b", "leg mass to hip [m]", [](Config& c) -> double& { return c.model.b; }, 0, inf, true);
    num("model", "g", "gravity [m/s^2]", [](Config& c) -> double& { return c.model.g; }, 0, inf, true);
    num("control", "kp", "PD proportional gain [N m/rad]", [](Config& c) -> double& { return c.control.kp; }, 0, inf);
    num("control", "kd", "PD derivative gain [N m s/rad]", [](Config& c) -> double& { return c.control.kd; }, 0, inf);
    {
      Key k{"terrain", "type", "flat | slope", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        if (v != "flat" && v != "slope") throw std::invalid_argument("allowed: flat, slope; got '" + v + "'");
        c.terrain.type = v;
      };
      k.get = [](const Config& c) { return c.terrain.type; };
      t.push_back(k);
    }
    num("terrain", "period", "terrain period [m]", [](Config& c) -> double& { return c.terrain.period; }, 0, inf, true);
    num("terrain", "slope_deg", "constant slope for type = slope, negative downhill [deg]",
        [](Config& c) -> double& { return c.terrain.slope_deg; }, -45, 45);
    {
      Key k{"integrator", "kind", "odeint | cvode", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) { c.simulator.integrator.kind = integrator_kind_from_string(v); };
      k.get = [](const Config& c) { return to_string(c.simulator.integrator.kind); };
      t.push_back(k);
    }
    num("integrator", "rtol", "relative tolerance", [](Config& c) -> double& { return c.simulator.integrator.rtol; }, 0, 1, true);
    num("integrator", "atol", "absolute tolerance", [](Config& c) -> double& { return c.simulator.integrator.atol; }, 0, 1, true);
    num("integrator", "max_step", "largest internal step [s]", [](Config& c) -> double& { return c.simulator.integrator.max_step; }, 0, inf, true);
    {
      Key k{"integrator", "graze_samples", "interior clearance checks per step (>= 0)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 0 || n > 1000) throw std::invalid_argument("allowed: 0 to 1000");
        c.simulator.integrator.graze_samples = static_cast<int>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.simulator.integrator.graze_samples); };
      t.push_back(k);
    }
    num("simulator", "max_step_time", "a step longer than this fails [s]", [](Config& c) -> double& { return c.simulator.max_step_time; }, 0, inf, true);
    {
      Key k{"action", "alpha_des_deg", "PD set point of the inter-leg angle [deg]", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const double d = parse_double(v);
        if (std::abs(d) >= 180) throw std::invalid_argument("allowed: (-180, 180) deg");
        c.action.alpha_des = d * kDeg;
      };
      k.get = [](const Config& c) { return format(c.action.alpha_des / kDeg); };
      t.push_back(k);
    }
    num("action", "impulse", "toe-off impulse [kg m/s]", [](Config& c) -> double& { return c.action.impulse; }, 0, inf);
    num("initial", "x1", "stance-toe x [m]", [](Config& c) -> double& { return c.initial.x1; }, -inf, inf);
    num("initial", "x2", "swing-toe x relative to the stance toe [m] (< 0)", [](Config& c) -> double& { return c.initial.x2; }, -inf, 0, false);
    num("initial", "dtheta1", "stance-leg angular velocity [rad/s]", [](Config& c) -> double& { return c.initial.dtheta1; }, -inf, inf);
    num("initial", "dtheta2", "swing-leg relative angular velocity [rad/s]", [](Config& c) -> double& { return c.initial.dtheta2; }, -inf, inf);
    num("trial", "duration", "time to walk [s]", [](Config& c) -> double& { return c.trial.duration; }, 0, inf, true);
    {
      Key k{"output", "dir", "run folder", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        if (v.empty()) throw std::invalid_argument("must not be empty");
        c.output_dir = v;
      };
      k.get = [](const Config& c) { return c.output_dir; };
      t.push_back(k);
    }
    return t;
  }();
  return table;
}

/// inih reads through this: it counts lines (the handler has no line number in Debian's build)
/// and checks section headers as they pass (Debian's build does not report empty sections).
struct ParseState {
  Config* config;
  std::string source;
  const std::string* text;
  std::size_t pos = 0;
  int line = 0;
  std::string error;  // first error, with file and line

  std::string where() const { return source + ":" + std::to_string(line) + ": "; }
};

bool known_section(const std::string& section) {
  for (const Key& k : keys())
    if (k.section == section) return true;
  return false;
}

char* read_line(char* str, int num, void* stream) {
  auto* st = static_cast<ParseState*>(stream);
  const std::string& text = *st->text;
  if (st->pos >= text.size()) return nullptr;
  std::size_t end = text.find('\n', st->pos);
  end = end == std::string::npos ? text.size() : end + 1;
  const std::size_t n = std::min<std::size_t>(end - st->pos, static_cast<std::size_t>(num - 1));
  text.copy(str, n, st->pos);
  str[n] = '\0';
  st->pos += n;
  ++st->line;
  std::string trimmed(str);
  trimmed.erase(0, trimmed.find_first_not_of(" \t\r\n"));
  if (!trimmed.empty() && trimmed[0] == '[' && st->error.empty()) {
    const std::size_t close = trimmed.find(']');
    const std::string name = trimmed.substr(1, close == std::string::npos ? std::string::npos : close - 1);
    if (!known_section(name)) st->error = st->where() + "unknown section [" + name + "]";
  }
  return str;
}

int on_entry(void* user, const char* section, const char* name, const char* value) {
  auto* st = static_cast<ParseState*>(user);
  if (!st->error.empty()) return 1;
  for (const Key& k : keys()) {
    if (k.section != section || k.name != name) continue;
    try {
      k.set(*st->config, value);
    } catch (const std::invalid_argument& e) {
      st->error = st->where() + "[" + section + "] " + name + ": " + e.what();
    }
    return 1;
  }
  std::string allowed;
  for (const Key& k : keys())
    if (k.section == section) allowed += (allowed.empty() ? "" : ", ") + k.name;
  st->error = st->where() + "unknown key '" + name + "' in [" + section + "]" +
              (allowed.empty() ? " (keys must follow a [section] header)" : " (allowed: " + allowed + ")");
  return 1;
}

}  // namespace

Terrain TerrainConfig::build() const {
  if (type == "flat") return Terrain::flat(period);
  return Terrain::constant_slope(slope_deg * kDeg, period);
}

Config Config::parse(const std::string& text, const std::string& source) {
  Config c;
  ParseState st{&c, source, &text, 0, 0, {}};
  const int rc = ini_parse_stream(read_line, &st, on_entry, &st);
  if (!st.error.empty()) throw ConfigError(st.error);
  if (rc > 0) throw ConfigError(source + ":" + std::to_string(rc) + ": malformed line (expected [section] or key = value)");
  if (rc < 0) throw ConfigError(source + ": could not be read");
  try {
    c.model.validate();
    c.control.validate();
    c.simulator.validate();
    c.action.validate();
    c.trial.validate();
    c.terrain.build();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return c;
}

Config Config::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the configuration file");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse(buf.str(), path);
}

std::string Config::to_ini() const {
  std::ostringstream out;
  std::string section;
  for (const Key& k : keys()) {
    if (k.section != section) {
      out << (section.empty() ? "" : "\n") << "[" << k.section << "]\n";
      section = k.section;
    }
    out << k.name << " = " << k.get(*this) << "    ; " << k.help << "\n";
  }
  return out.str();
}

}  // namespace cgopt
