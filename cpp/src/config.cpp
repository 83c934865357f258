#include "cgopt/config.hpp"

#include <ini.h>

#include <algorithm>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>

#include "cgopt/terrain_csv.hpp"
#include "utf8.hpp"

namespace cgopt {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// One configuration key: how to read it from text, how to write it back, and its range.
struct Key {
  std::string section, name, help;
  std::function<void(Config&, const std::string&)> set;  // throws std::invalid_argument
  std::function<std::string(const Config&)> get;
};

/// The shortest text that reads back as exactly v.
std::string format(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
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
  // Beyond 2^53 doubles skip integers, and beyond long's range the cast is undefined behaviour.
  if (std::abs(v) > 9007199254740992.0)
    throw std::invalid_argument("integer out of range (|n| <= 2^53), got '" + text + "'");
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
    // A key naming one value of an enumeration: its from_string throws naming the allowed ones.
    auto named = [&](const char* s, const char* n, const char* h, auto field, auto from_string) {
      Key k{s, n, h, nullptr, nullptr};
      k.set = [field, from_string](Config& c, const std::string& v) { field(c) = from_string(v); };
      k.get = [field](const Config& c) { return to_string(field(const_cast<Config&>(c))); };
      t.push_back(k);
    };
    named("model", "toe_extension",
          "when the swing toe extends: at_vertical (as the stance leg passes vertical) | "
          "when_clear (after vertical, once ahead of the stance toe and above the terrain)",
          [](Config& c) -> ToeExtension& { return c.model.toe_extension; }, toe_extension_from_string);
    named("model", "toe_off",
          "the toe-off's impulse model: sequential (push, then strike) | simultaneous (one "
          "impulsive event) | unchecked (no airborne test; diagnostic)",
          [](Config& c) -> ToeOffModel& { return c.model.toe_off; }, toe_off_model_from_string);
    num("control", "kp", "PD proportional gain [N m/rad]", [](Config& c) -> double& { return c.control.kp; }, 0, inf);
    num("control", "kd", "PD derivative gain [N m s/rad]", [](Config& c) -> double& { return c.control.kd; }, 0, inf);
    {
      // Terrain types: flat, slope, preset, csv and the other families (terrain_families.hpp).
      std::vector<std::string> types{"preset", "csv"};
      for (const std::string& f : terrain_family_names()) types.push_back(f);
      std::string allowed;
      for (const std::string& v : types) allowed += (allowed.empty() ? "" : ", ") + v;
      Key k{"terrain", "type", "terrain type: " + allowed, nullptr, nullptr};
      k.set = [types, allowed](Config& c, const std::string& v) {
        if (std::find(types.begin(), types.end(), v) == types.end())
          throw std::invalid_argument("allowed: " + allowed + "; got '" + v + "'");
        c.terrain.type = v;
      };
      k.get = [](const Config& c) { return c.terrain.type; };
      t.push_back(k);
    }
    num("terrain", "period", "terrain period [m]", [](Config& c) -> double& { return c.terrain.period; }, 0, inf, true);
    num("terrain", "slope_deg", "type = slope: the slope; bumpy_grade: the grade; negative downhill [deg]",
        [](Config& c) -> double& { return c.terrain.slope_deg; }, -45, 45);
    {
      std::string allowed;
      for (const std::string& v : terrain_preset_names()) allowed += (allowed.empty() ? "" : ", ") + v;
      Key k{"terrain", "preset", "for type = preset: " + allowed, nullptr, nullptr};
      k.set = [allowed](Config& c, const std::string& v) {
        const std::vector<std::string> names = terrain_preset_names();
        if (std::find(names.begin(), names.end(), v) == names.end())
          throw std::invalid_argument("allowed: " + allowed + "; got '" + v + "'");
        c.terrain.preset = v;
      };
      k.get = [](const Config& c) { return c.terrain.preset; };
      t.push_back(k);
    }
    {
      Key k{"terrain", "csv", "for type = csv: knots x,h plus gap/step/grade lines (docs/terrain.md)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) { c.terrain.csv = v; };
      k.get = [](const Config& c) { return c.terrain.csv; };
      t.push_back(k);
    }
    auto terrain_int = [&](const char* name, const char* help, int FamilySpec::*field, long lo, long hi) {
      Key k{"terrain", name, help, nullptr, nullptr};
      k.set = [field, lo, hi](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < lo || n > hi)
          throw std::invalid_argument("allowed: " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " + v);
        c.terrain.family.*field = static_cast<int>(n);
      };
      k.get = [field](const Config& c) { return std::to_string(c.terrain.family.*field); };
      t.push_back(k);
    };
    {
      Key k{"terrain", "seed", "seed of the generated terrain (families; integer >= 0)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 0 || n > (1L << 53)) throw std::invalid_argument("allowed: 0 to 2^53, got " + v);
        c.terrain.family.seed = static_cast<std::uint64_t>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.terrain.family.seed); };
      t.push_back(k);
    }
    auto fam = [&](const char* n, const char* h, double FamilySpec::*field, double lo, double hi, bool lo_open) {
      num("terrain", n, h, [field](Config& c) -> double& { return c.terrain.family.*field; }, lo, hi, lo_open);
    };
    fam("scale", "feature size multiplier (families, presets, csv profile)", &FamilySpec::scale, 0, inf, false);
    fam("height_sd", "target SD of the detrended profile [m]", &FamilySpec::height_sd, 0, inf, false);
    fam("segment_length", "piecewise_slopes: mean piece length [m]", &FamilySpec::segment_length, 0, inf, true);
    fam("correlation_length", "bumpy_grade, rough: correlation length [m]", &FamilySpec::correlation_length, 0, inf, true);
    terrain_int("waves", "rolling_bumps: number of sinusoids", &FamilySpec::waves, 1, 1000);
    terrain_int("min_cycles", "rolling_bumps: fewest cycles per period", &FamilySpec::min_cycles, 1, 100000);
    terrain_int("max_cycles", "rolling_bumps: most cycles per period", &FamilySpec::max_cycles, 1, 100000);
    fam("gap_mean", "gaps: mean width [m]", &FamilySpec::gap_mean, 0, inf, true);
    fam("gap_max", "gaps: largest width [m]", &FamilySpec::gap_max, 0, inf, true);
    fam("gap_spacing", "gaps: mean solid ground between gaps [m]", &FamilySpec::gap_spacing, 0, inf, true);
    fam("gap_begin", "gaps: start of the region with gaps [m]", &FamilySpec::gap_begin, 0, inf, false);
    fam("gap_end", "gaps: end of the region with gaps (<= period) [m]", &FamilySpec::gap_end, 0, inf, true);
    fam("step_height", "steps: SD of the jumps; stairs: the rise [m]", &FamilySpec::step_height, 0, inf, false);
    fam("tread", "steps: mean riser spacing; stairs: mean tread [m]", &FamilySpec::tread, 0, inf, true);
    terrain_int("flight", "stairs: most steps in a flight", &FamilySpec::flight, 1, 1000);
    fam("sample_spacing", "bumpy_grade, rolling_bumps, rough: knot spacing [m]", &FamilySpec::sample_spacing, 0, inf, true);
    named("integrator", "kind", "odeint | cvode",
          [](Config& c) -> IntegratorKind& { return c.simulator.integrator.kind; },
          integrator_kind_from_string);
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
    // [mesh]: counts and ranges of X2m..X4m; X1m's range is the terrain period.
    auto count_key = [&](const char* name, const char* help, int d, int least) {
      Key k{"mesh", name, std::string("nodes along ") + help, nullptr, nullptr};
      k.set = [d, least](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < least || n > 100000) throw std::invalid_argument("allowed: " + std::to_string(least) + " to 100000");
        c.mesh.count[d] = static_cast<int>(n);
      };
      k.get = [d](const Config& c) { return std::to_string(c.mesh.count[d]); };
      t.push_back(k);
    };
    count_key("x1_count", "X1m, the stance-toe x over one terrain period (wraps)", 0, 1);
    count_key("x2_count", "X2m, swing-toe x relative to the stance toe", 1, 2);
    num("mesh", "x2_min", "X2m lower end [m]", [](Config& c) -> double& { return c.mesh.min[1]; }, -inf, 0);
    num("mesh", "x2_max", "X2m upper end [m]", [](Config& c) -> double& { return c.mesh.max[1]; }, -inf, 0);
    count_key("dtheta1_count", "X3m, the stance-leg angular velocity", 2, 2);
    num("mesh", "dtheta1_min", "X3m lower end [rad/s]", [](Config& c) -> double& { return c.mesh.min[2]; }, -inf, inf);
    num("mesh", "dtheta1_max", "X3m upper end [rad/s]", [](Config& c) -> double& { return c.mesh.max[2]; }, -inf, inf);
    count_key("dtheta2_count", "X4m, the swing-leg relative angular velocity", 3, 2);
    num("mesh", "dtheta2_min", "X4m lower end [rad/s]", [](Config& c) -> double& { return c.mesh.min[3]; }, -inf, inf);
    num("mesh", "dtheta2_max", "X4m upper end [rad/s]", [](Config& c) -> double& { return c.mesh.max[3]; }, -inf, inf);
    // [actions]: evenly spaced grids, rebuilt from these keys in Config::parse.
    num("actions", "alpha_min_deg", "smallest alpha_des [deg]", [](Config& c) -> double& { return c.action_grid.alpha_min_deg; }, -179, 179);
    num("actions", "alpha_max_deg", "largest alpha_des [deg]", [](Config& c) -> double& { return c.action_grid.alpha_max_deg; }, -179, 179);
    num("actions", "alpha_count", "number of alpha_des values", [](Config& c) -> double& { return c.action_grid.alpha_count; }, 1, 10000);
    num("actions", "impulse_min", "smallest impulse [kg m/s]", [](Config& c) -> double& { return c.action_grid.impulse_min; }, 0, inf);
    num("actions", "impulse_max", "largest impulse [kg m/s]", [](Config& c) -> double& { return c.action_grid.impulse_max; }, 0, inf);
    num("actions", "impulse_count", "number of impulse values", [](Config& c) -> double& { return c.action_grid.impulse_count; }, 1, 10000);
    // [solver]
    num("solver", "gamma", "discount per step", [](Config& c) -> double& { return c.solver.gamma; }, 0, 1, true);
    num("solver", "tol", "Bellman residual to stop at [m]", [](Config& c) -> double& { return c.solver.tol; }, 0, inf, true);
    {
      Key k{"solver", "method", "jacobi | gauss_seidel | mpi", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) { c.solver.method = solver_method_from_string(v); };
      k.get = [](const Config& c) { return to_string(c.solver.method); };
      t.push_back(k);
    }
    {
      Key k{"solver", "max_iterations", "greedy sweeps at most", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 1 || n > 10000000) throw std::invalid_argument("allowed: 1 to 10000000");
        c.solver.max_iterations = static_cast<int>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.solver.max_iterations); };
      t.push_back(k);
    }
    {
      Key k{"solver", "evaluation_sweeps", "policy-evaluation sweeps per greedy sweep (mpi)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 0 || n > 100000) throw std::invalid_argument("allowed: 0 to 100000");
        c.solver.evaluation_sweeps = static_cast<int>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.solver.evaluation_sweeps); };
      t.push_back(k);
    }
    {
      Key k{"trial", "controller",
            "policy_barycentric | policy_barycentric_raw | policy_nearest | value_lookahead | one_step | n_step | fixed",
            nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) { c.controller = controller_kind_from_string(v); };
      k.get = [](const Config& c) { return to_string(c.controller); };
      t.push_back(k);
    }
    num("scan", "max_scale", "the largest terrain scale the scan probes", [](Config& c) -> double& { return c.scan_max_scale; },
        0, 1000, true);
    {
      Key k{"scan", "iterations", "bisection halvings after the end points (0 to 30)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 0 || n > 30) throw std::invalid_argument("allowed: 0 to 30");
        c.scan_iterations = static_cast<int>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.scan_iterations); };
      t.push_back(k);
    }
    {
      Key k{"trial", "start", "given ([initial]) | best_node (the mesh node of largest value)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        if (v != "given" && v != "best_node") throw std::invalid_argument("allowed: given, best_node; got '" + v + "'");
        c.start_from_best_node = v == "best_node";
      };
      k.get = [](const Config& c) { return std::string(c.start_from_best_node ? "best_node" : "given"); };
      t.push_back(k);
    }
    {
      Key k{"trial", "horizon", "steps of lookahead for controller = n_step (1 to 3)", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        const long n = parse_long(v);
        if (n < 1 || n > 3) throw std::invalid_argument("allowed: 1, 2 or 3");
        c.planner_horizon = static_cast<int>(n);
      };
      k.get = [](const Config& c) { return std::to_string(c.planner_horizon); };
      t.push_back(k);
    }
    num("trial", "one_step_nominal_deg", "first alpha_des of the one-step planner [deg]",
        [](Config& c) -> double& { return c.one_step_nominal_deg; }, -179, 179);
    num("trial", "one_step_spread_deg", "the one-step planner tries nominal -+ 1, 2, ... up to this [deg]",
        [](Config& c) -> double& { return c.one_step_spread_deg; }, 0, 179);
    {
      Key k{"output", "dir", "run folder", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        if (v.empty()) throw std::invalid_argument("must not be empty");
        c.output_dir = v;
      };
      k.get = [](const Config& c) { return c.output_dir; };
      t.push_back(k);
    }
    {
      Key k{"output", "transitions_cache", "auto (<dir>/transitions.trn) | none | a file path", nullptr, nullptr};
      k.set = [](Config& c, const std::string& v) {
        if (v.empty()) throw std::invalid_argument("must not be empty (use none to disable)");
        c.transitions_cache = v;
      };
      k.get = [](const Config& c) { return c.transitions_cache; };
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
  try {
    if (type == "preset") return terrain_preset(preset, family.scale).terrain;
    if (type == "csv") {
      if (csv.empty()) throw std::invalid_argument("the csv key must name a file");
      const Terrain t = load_terrain_csv(csv, period);
      return family.scale == 1.0 ? t : t.scaled_profile(family.scale);
    }
    FamilySpec spec = family;
    spec.period = period;
    spec.grade_deg = slope_deg;
    return make_terrain(type, spec);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("[terrain] type = " + type + ": " + e.what());
  }
}

Config Config::parse(const std::string& text, const std::string& source) {
  if (const std::size_t bad = detail::first_bad_utf8(text); bad != std::string::npos)
    throw ConfigError(source + ": line " + detail::line_and_column(text, bad) +
                      ": not UTF-8 text (a NUL byte or an invalid UTF-8 sequence)");
  Config c;
  ParseState st{&c, source, &text, 0, 0, {}};
  const int rc = ini_parse_stream(read_line, &st, on_entry, &st);
  if (!st.error.empty()) throw ConfigError(st.error);
  if (rc > 0) throw ConfigError(source + ":" + std::to_string(rc) + ": malformed line (expected [section] or key = value)");
  if (rc < 0) throw ConfigError(source + ": could not be read");
  // A relative terrain CSV path is relative to the configuration file's folder.
  if (!c.terrain.csv.empty() && std::filesystem::path(c.terrain.csv).is_relative() &&
      std::filesystem::is_regular_file(source))
    c.terrain.csv = std::filesystem::absolute(std::filesystem::path(source).parent_path() / c.terrain.csv).string();
  try {
    c.actions = c.action_grid.build();
    c.mesh.max[0] = c.terrain.period;  // X1m spans one terrain period
    c.mesh.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": " + e.what());
  }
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
  std::vector<std::string> sections;  // in order of first appearance
  for (const Key& k : keys())
    if (std::find(sections.begin(), sections.end(), k.section) == sections.end()) sections.push_back(k.section);
  std::ostringstream out;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    out << (i ? "\n" : "") << "[" << sections[i] << "]\n";
    for (const Key& k : keys())
      if (k.section == sections[i]) out << k.name << " = " << k.get(*this) << "    ; " << k.help << "\n";
  }
  return out.str();
}

}  // namespace cgopt

namespace cgopt {

ActionSet ActionGrid::build() const {
  constexpr double kDegree = M_PI / 180.0;
  const int na = static_cast<int>(alpha_count), ni = static_cast<int>(impulse_count);
  if (na != alpha_count || ni != impulse_count) throw std::invalid_argument("actions: counts must be integers");
  if (na > 1 && !(alpha_max_deg > alpha_min_deg)) throw std::invalid_argument("actions: alpha_max_deg must exceed alpha_min_deg");
  if (ni > 1 && !(impulse_max > impulse_min)) throw std::invalid_argument("actions: impulse_max must exceed impulse_min");
  ActionSet a{ActionSet::linspace(alpha_min_deg * kDegree, alpha_max_deg * kDegree, na),
              ActionSet::linspace(impulse_min, impulse_max, ni)};
  a.validate();
  return a;
}

namespace {
const std::pair<ControllerKind, const char*> kControllerNames[] = {
    {ControllerKind::kPolicyBarycentric, "policy_barycentric"},
    {ControllerKind::kPolicyBarycentricRaw, "policy_barycentric_raw"},
    {ControllerKind::kPolicyNearest, "policy_nearest"},
    {ControllerKind::kValueLookahead, "value_lookahead"},
    {ControllerKind::kOneStep, "one_step"},
    {ControllerKind::kNStep, "n_step"},
    {ControllerKind::kFixed, "fixed"},
};
}  // namespace

ControllerKind controller_kind_from_string(const std::string& name) {
  std::string allowed;
  for (const auto& [kind, n] : kControllerNames) {
    if (name == n) return kind;
    allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  }
  throw std::invalid_argument("allowed: " + allowed + "; got '" + name + "'");
}

std::string to_string(ControllerKind kind) {
  for (const auto& [k, n] : kControllerNames)
    if (k == kind) return n;
  return "unknown";
}

bool needs_policy(ControllerKind kind) {
  return kind == ControllerKind::kPolicyBarycentric || kind == ControllerKind::kPolicyBarycentricRaw ||
         kind == ControllerKind::kPolicyNearest || kind == ControllerKind::kValueLookahead;
}

}  // namespace cgopt
