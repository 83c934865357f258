#include "cgopt/job/config.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>

#include <ini.h>

#include "cgopt/core/units.hpp"
#include "cgopt/core/utf8.hpp"
#include "cgopt/mdp/stochastic/stochastic_transitions.hpp"
#include "cgopt/terrain/terrain_csv.hpp"

namespace cgopt {
namespace {

/// One configuration key: how to read it from text and write it back, and its one-line help.
struct Key {
  std::string section, name, help;
  std::function<void(Config&, const std::string&)> set;  // throws std::invalid_argument
  std::function<std::string(const Config&)> get;
  /// What is deprecated about a value read ("" if nothing): a renamed enumeration value.
  std::function<std::string(const std::string&)> deprecation;
  bool omit_at_default = false;  ///< Field::omit_at_default: a resolved file leaves it out at its default
};

/// The INI key of one described field of the struct that `sub` reaches from a Config.
template <class P, class Sub, class Get>
Key key_of(const std::string& section, Sub sub, Get get, const Field& f) {
  using T = field_type_t<P, Get>;
  const auto ref = [sub, get](Config& c) -> T& { return std::invoke(get, sub(c)); };
  Key k;
  k.section = section;
  k.name = std::string(f.name) + (f.degrees ? "_deg" : "");
  k.help = field_summary<T>(f, /*ini_units=*/true);
  k.omit_at_default = f.omit_at_default;
  k.set = [ref, f](Config& c, const std::string& text) {
    if constexpr (std::is_floating_point_v<T>) {
      if (f.degrees) {  // written in degrees, stored in radians
        const double v = detail::parse_number(text) * kDeg;
        detail::check_number(v, f, false, 1.0 / kDeg);
        ref(c) = v;
        return;
      }
    }
    ref(c) = parse_field<T>(text, f);
  };
  k.deprecation = [](const std::string& text) -> std::string {
    if constexpr (std::is_enum_v<T>)
      return enum_deprecation<T>(text);
    else
      return "";
  };
  k.get = [ref, f](const Config& c) -> std::string {
    const T& v = ref(const_cast<Config&>(c));
    if constexpr (std::is_floating_point_v<T>)
      if (f.degrees) return detail::format_degrees(v);
    return field_text(v, f);
  };
  return k;
}

/// Appends the keys of the fields `describe` lists (those read from INI files, not in `skip`).
template <class P, class Sub, class Describe>
void add_section(std::vector<Key>& table, const std::string& section, Sub sub, Describe describe,
                 const std::vector<std::string>& skip = {}) {
  describe([&](auto get, const Field& f) {
    if (!f.config_key || std::find(skip.begin(), skip.end(), f.name) != skip.end()) return;
    table.push_back(key_of<P>(section, sub, get, f));
  });
}

/// A section holding every described field of the struct P that `sub` reaches.
template <class P, class Sub>
void add_struct(std::vector<Key>& table, const std::string& section, Sub sub,
                const std::vector<std::string>& skip = {}) {
  add_section<P>(
      table, section, sub, [](auto&& visit) { P::describe_fields(visit); }, skip);
}

/// Every key, section by section. Each struct's description (parameter_fields.hpp) is the one
/// place its keys, ranges and units are written.
const std::vector<Key>& keys() {
  static const std::vector<Key> table = [] {
    std::vector<Key> t;
    const auto whole = [](Config& c) -> Config& { return c; };
    add_section<Config>(t, "model", whole, [](auto&& visit) { Config::describe_walker(visit); });
    add_struct<ModelParams>(t, "model", [](Config& c) -> ModelParams& { return c.model; });
    add_struct<ControlParams>(t, "control", [](Config& c) -> ControlParams& { return c.control; });
    add_struct<TerrainConfig>(t, "terrain", [](Config& c) -> TerrainConfig& { return c.terrain; });
    // The family's period and grade are the section's period and slope_deg.
    add_struct<FamilySpec>(t, "terrain", [](Config& c) -> FamilySpec& { return c.terrain.family; },
                           {"period", "grade_deg"});
    add_struct<StochasticTerrainParams>(t, "stochastic",
                                        [](Config& c) -> StochasticTerrainParams& { return c.stochastic; });
    add_section<Config>(t, "stochastic", whole, [](auto&& visit) { Config::describe_stochastic(visit); });
    add_struct<StochasticWalkParams>(t, "walks", [](Config& c) -> StochasticWalkParams& { return c.walks; });
    add_struct<IntegratorParams>(t, "integrator",
                                 [](Config& c) -> IntegratorParams& { return c.simulator.integrator; });
    add_struct<SimulatorParams>(t, "simulator", [](Config& c) -> SimulatorParams& { return c.simulator; });
    add_struct<Action>(t, "action", [](Config& c) -> Action& { return c.action; });
    add_struct<MeshCoords>(t, "initial", [](Config& c) -> MeshCoords& { return c.initial; });
    add_section<Config>(t, "initial", whole, [](auto&& visit) { Config::describe_initial(visit); });
    add_struct<TrialParams>(t, "trial", [](Config& c) -> TrialParams& { return c.trial; });
    add_section<Config>(t, "trial", whole, [](auto&& visit) { Config::describe_trial(visit); });
    add_struct<MeshSpec>(t, "mesh", [](Config& c) -> MeshSpec& { return c.mesh; });
    add_section<Config>(t, "mesh", whole, [](auto&& visit) { Config::describe_mesh(visit); });
    add_struct<ChainRefineParams>(t, "mesh", [](Config& c) -> ChainRefineParams& { return c.refine; });
    add_struct<ActionGrid>(t, "actions", [](Config& c) -> ActionGrid& { return c.action_grid; });
    add_struct<SolverParams>(t, "solver", [](Config& c) -> SolverParams& { return c.solver; });
    add_struct<RimlessWheelParams>(t, "rimless_wheel",
                                   [](Config& c) -> RimlessWheelParams& { return c.rimless; });
    add_section<Config>(t, "rimless_wheel", whole,
                        [](auto&& visit) { Config::describe_rimless_mesh(visit); });
    add_section<Config>(t, "scan", whole, [](auto&& visit) { Config::describe_scan(visit); });
    add_section<Config>(t, "output", whole, [](auto&& visit) { Config::describe_output(visit); });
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
  std::string error{};                         // first error, with file and line
  bool indented = false;                       // the current line starts with a space or tab
  std::map<std::string, int> section_lines{};  // section -> line of its header
  std::map<std::string, int> key_lines{};      // "section]key" -> line that set it
  int keys_set = 0;

  std::string where() const { return at(line) + ": "; }
  std::string at(int l) const { return source + ":" + std::to_string(l); }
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
  // inih reads a line in pieces of num - 1 bytes: a longer line would be read as two.
  if (st->pos < end && st->error.empty())
    st->error = st->where() + "line longer than " + std::to_string(num - 2) + " characters";
  std::string trimmed(str);
  st->indented = !trimmed.empty() && (trimmed[0] == ' ' || trimmed[0] == '\t');
  trimmed.erase(0, trimmed.find_first_not_of(" \t\r\n"));
  if (!trimmed.empty() && trimmed[0] == '[' && st->error.empty()) {
    const std::size_t close = trimmed.find(']');
    const std::string name = trimmed.substr(1, close == std::string::npos ? std::string::npos : close - 1);
    if (!known_section(name)) {
      st->error = st->where() + "unknown section [" + name + "]";
    } else if (const auto first = st->section_lines.find(name); first != st->section_lines.end()) {
      st->error = st->where() + "section [" + name + "] appears twice (first at " + st->at(first->second) +
                  "): write each section once";
    } else {
      st->section_lines[name] = st->line;
    }
  }
  return str;
}

int on_entry(void* user, const char* section, const char* name, const char* value) {
  auto* st = static_cast<ParseState*>(user);
  if (!st->error.empty()) return 1;
  for (const Key& k : keys()) {
    if (k.section != section || k.name != name) continue;
    const std::string id = k.section + "]" + k.name;
    if (const auto first = st->key_lines.find(id); first != st->key_lines.end()) {
      st->error = st->indented ? st->where() + "an indented line continues the value of [" + section + "] " +
                                     name + " (set at " + st->at(first->second) +
                                     "): a value takes one line; remove the indent or the line"
                               : st->where() + "[" + section + "] " + name + " is set twice (first at " +
                                     st->at(first->second) + "): keep one";
      return 1;
    }
    st->key_lines[id] = st->line;
    ++st->keys_set;
    try {
      k.set(*st->config, value);
      if (const std::string note = k.deprecation(value); !note.empty())
        st->config->warnings.push_back(st->where() + "[" + section + "] " + name + ": " + note);
    } catch (const std::invalid_argument& e) {
      st->error = st->where() + "[" + section + "] " + name + ": " + e.what();
    }
    return 1;
  }
  std::string allowed, belongs;
  for (const Key& k : keys()) {
    if (k.section == section) allowed += (allowed.empty() ? "" : ", ") + k.name;
    if (k.name == name && belongs.find("[" + k.section + "]") == std::string::npos)
      belongs += (belongs.empty() ? "" : " or ") + ("[" + k.section + "]");
  }
  st->error = st->where() + "unknown key '" + name + "' in [" + section + "]" +
              (belongs.empty() ? "" : ": it belongs in " + belongs) +
              (allowed.empty() ? " (keys must follow a [section] header)" : " (allowed: " + allowed + ")");
  return 1;
}

/// Runs `check` (a validation after parsing) and rethrows its std::invalid_argument with where
/// the keys of `sections` that its message names were set: "(alpha_min_deg = 40 at f.ini:2,
/// alpha_max_deg = 45 (default))". A message that names no key set in the file is left alone.
template <class Check>
void with_key_lines(const ParseState& st, std::initializer_list<const char*> sections, Check&& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    std::vector<std::string> words;  // the identifiers of the message
    std::string word;
    for (char ch : message + " ") {
      if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') {
        word += ch;
      } else if (!word.empty()) {
        words.push_back(word);
        word.clear();
      }
    }
    std::string where;
    bool any_set = false;
    for (const char* section : sections)
      for (const Key& k : keys()) {
        if (k.section != section || std::find(words.begin(), words.end(), k.name) == words.end()) continue;
        const auto line = st.key_lines.find(k.section + "]" + k.name);
        any_set = any_set || line != st.key_lines.end();
        where += (where.empty() ? "" : ", ") + std::string("[") + section + "] " + k.name + " = " +
                 k.get(*st.config) +
                 (line != st.key_lines.end() ? " at " + st.at(line->second) : " (default)");
      }
    if (!any_set) throw;
    throw std::invalid_argument(message + " (" + where + ")");
  }
}

/// The refinement's budget against the uniform mesh it starts from.
void check_refine_budget(const Config& c, std::int64_t uniform) {
  if (c.refine.budget_nodes > 0 && c.refine.budget_nodes < uniform)
    throw std::invalid_argument("refine_budget_nodes = " + std::to_string(c.refine.budget_nodes) +
                                " is below the " + std::to_string(uniform) + " nodes of the uniform mesh");
}

/// [mesh] refine on a deterministic terrain: the compass gait's MDP (refine_mdp), whose criteria
/// are ChainRefineCriterion's only where they share a name (fall), for a policy controller; the
/// chain's own keys (tolerance, unreachable, chain solver) do not apply and are refused if set.
void check_mdp_refinement(const Config& c) {
  const std::string refine = "refine = " + c.mesh_refine;
  if (!is_enum_name<MdpRefineCriterion>(c.mesh_refine))
    throw std::invalid_argument(
        refine +
        ": a deterministic terrain's MDP is refined by policy, fall, policy_and_fall or value "
        "(mfpt and mfpt_and_fall refine a stochastic chain)");
  if (!needs_policy(c.controller))
    throw std::invalid_argument(refine + ": the refined MDP serves a policy; [trial] controller = " +
                                to_string(c.controller) + " uses none");
  const ChainRefineParams chain;
  if (c.refine.tolerance != chain.tolerance ||
      c.refine.unreachable_as_no_information != chain.unreachable_as_no_information ||
      c.refine.solver != chain.solver)
    throw std::invalid_argument(refine +
                                ": refine_tolerance, refine_unreachable and refine_chain_solver are a "
                                "stochastic chain's; a deterministic MDP's refinement has no use for them");
  if (c.mesh_refine == enum_name(MdpRefineCriterion::kValue)) {
    Barycentric b;
    if (!Mesh(c.mesh).interpolate(c.initial, b))
      throw std::invalid_argument(refine +
                                  ": [initial] lies outside the mesh, and the value criterion weighs the "
                                  "leaves by the policy's occupation from there");
  } else if (c.refine_starts != 1) {
    throw std::invalid_argument("refine_starts = " + std::to_string(c.refine_starts) +
                                ": only refine = value " +
                                "weighs the leaves by the occupation from starts (" + refine + " does not)");
  }
  check_refine_budget(c, c.mesh.num_nodes());
}

/// [mesh] refine: a deterministic terrain's MDP (check_mdp_refinement), or a stochastic job's chain
/// (the compass gait's on [terrain] type = stochastic, the rimless wheel's on random or constant
/// slopes), of its fixed action or its MFPT-optimal policy (the one refine_walker_chain refines),
/// with a budget of at least the uniform mesh's nodes.
void check_refinement(const Config& c) {
  const std::string refine = "refine = " + c.mesh_refine;
  const bool wheel = c.walker == WalkerKind::kRimlessWheel;
  if (wheel && c.walker_on_terrain())
    throw std::invalid_argument(refine +
                                ": cg_solve refines the rimless wheel's chain on [terrain] type = "
                                "stochastic or slope (on this terrain it is an MDP with trials)");
  if (!wheel && !c.terrain.stochastic()) return check_mdp_refinement(c);
  if (c.refine_starts != 1)
    throw std::invalid_argument("refine_starts = " + std::to_string(c.refine_starts) +
                                ": a deterministic MDP's (refine = value); a chain's objective is the MFPT "
                                "from [initial]");
  if (!is_enum_name<ChainRefineCriterion>(c.mesh_refine))
    throw std::invalid_argument(refine +
                                ": a stochastic chain is refined by mfpt, fall or mfpt_and_fall "
                                "(policy, policy_and_fall and value refine a deterministic terrain's MDP)");
  if (c.controller != ControllerKind::kFixed && c.stochastic_objective != StochasticObjective::kSteps)
    throw std::invalid_argument(refine +
                                ": the refined chain's policy maximises the steps before the fall: set "
                                "[stochastic] objective = steps, or controller = fixed");
  const MeshSpec spec = wheel ? c.walker_mesh() : stochastic_mesh(c.mesh, c.stochastic.history_nodes);
  const WalkerPoint start = wheel ? WalkerPoint{c.initial_omega}
                                  : WalkerPoint{history_coordinate(c.stochastic, c.stochastic.mean()),
                                                c.initial.x2, c.initial.dtheta1, c.initial.dtheta2};
  Barycentric b;
  if (!Mesh(spec).interpolate(start, b))
    throw std::invalid_argument(
        refine + ": [initial] lies outside the mesh, and the refinement's objective is the MFPT there");
  check_refine_budget(c, spec.num_nodes());
}

/// walker = rimless_wheel: its parameters, mesh, terrain (type = stochastic with model = slope and
/// one history node, type = slope, or a deterministic terrain without steps whose period is
/// [terrain] period), controller and start; the compass gait's sections are not checked (they are
/// not used).
void check_rimless_wheel(Config& c, const ParseState& st) {
  if (c.control.charges_work())
    throw std::invalid_argument(
        "[control] objective = cost_of_transport: the rimless wheel does no actuator work to charge "
        "(objective = distance)");
  with_key_lines(st, {"rimless_wheel"}, [&] { c.rimless.validate(); });
  with_key_lines(st, {"rimless_wheel"}, [&] {
    if (!(c.rimless_omega_max > c.rimless_omega_min))
      throw std::invalid_argument("rimless_wheel: omega_max must exceed omega_min");
    c.walker_mesh().validate();
  });
  if (c.terrain.stochastic()) {
    with_key_lines(st, {"stochastic"}, [&] {
      c.stochastic.validate();
      if (c.stochastic.model != StochasticModel::kSlope)
        throw std::invalid_argument("stochastic.model = " + to_string(c.stochastic.model) +
                                    ": the rimless wheel walks on random slopes (model = slope)");
      if (c.stochastic.history_nodes != 1)
        throw std::invalid_argument(
            "stochastic.history_nodes = " + std::to_string(c.stochastic.history_nodes) +
            ": the rimless wheel's state (omega) does not depend on the ground "
            "behind it (history_nodes = 1)");
    });
  } else if (c.walker_on_terrain()) {
    with_key_lines(st, {"terrain"}, [&] {
      const Terrain t = c.terrain.build();
      if (!t.steps().empty())
        throw std::invalid_argument(
            "[terrain] type = " + enum_name(c.terrain.type) +
            ": this terrain has steps, and the rimless wheel steps on the local slope at its foothold, "
            "which does not see a riser between two contacts (use a terrain without steps)");
      if (std::abs(t.period() - c.terrain.period) > 1e-12 * t.period())
        throw std::invalid_argument("[terrain] period = " + std::to_string(c.terrain.period) +
                                    " differs from the terrain's own period " + std::to_string(t.period()));
    });
  }
  with_key_lines(st, {"walks"}, [&] {
    c.walks.validate();
    if (c.walks.reseat)
      throw std::invalid_argument(
          "walks.reseat: the rimless wheel's state carries no ground (reseat = false)");
  });
  if (c.controller != ControllerKind::kFixed && c.controller != ControllerKind::kPolicyNearest)
    throw std::invalid_argument("[trial] controller = " + to_string(c.controller) +
                                ": the rimless wheel's walks and trials use fixed (its one push) or "
                                "policy_nearest");
  if (c.walker_on_terrain()) with_key_lines(st, {"trial"}, [&] { c.trial.validate(); });
  if (c.controller == ControllerKind::kFixed && c.rimless.push_count != 1)
    throw std::invalid_argument(
        "[trial] controller = fixed analyses one action: set [rimless_wheel] push_count = 1 "
        "(the push push_min), or controller = policy_nearest");
  if (c.start_from_best_node)
    throw std::invalid_argument(
        "[trial] start = best_node: the rimless wheel starts from [initial] omega (and x1 on a terrain)");
  if (c.refined()) with_key_lines(st, {"mesh", "stochastic", "trial"}, [&] { check_refinement(c); });
}

}  // namespace

std::vector<std::string> Config::mesh_refine_names() {
  std::vector<std::string> names{"none"};
  for (const auto& [value, name] : EnumNames<ChainRefineCriterion>::kNames) names.emplace_back(name);
  for (const auto& [value, name] : EnumNames<MdpRefineCriterion>::kNames)
    if (!is_enum_name<ChainRefineCriterion>(name)) names.emplace_back(name);
  return names;
}

std::vector<MeshCoords> Config::value_refinement_starts() const {
  const double period = mesh.max[0] - mesh.min[0];
  std::vector<MeshCoords> starts;
  for (int k = 0; k < refine_starts; ++k) {
    MeshCoords x = initial;
    if (k > 0) {  // X1m wraps: the others into [min, max); the first is [initial] as given
      x.x1 = std::fmod(initial.x1 + period * k / refine_starts - mesh.min[0], period);
      x.x1 += x.x1 < 0 ? period + mesh.min[0] : mesh.min[0];
    }
    starts.push_back(x);
  }
  return starts;
}

MeshSpec Config::walker_mesh() const {
  return MeshSpec::line(rimless_omega_count, rimless_omega_min, rimless_omega_max);
}

bool Config::walker_on_terrain() const {
  return walker == WalkerKind::kRimlessWheel && !terrain.stochastic() &&
         terrain.type != terrain_type_of(TerrainFamily::kSlope);
}

MeshSpec Config::walker_terrain_mesh() const {
  return MeshSpec::periodic_and_line(rimless_x_count, terrain.period, rimless_omega_count, rimless_omega_min,
                                     rimless_omega_max);
}

StochasticTerrainParams Config::walker_terrain() const {
  if (terrain.stochastic()) return stochastic;
  StochasticTerrainParams t = stochastic;
  t.model = StochasticModel::kSlope;
  t.mean_slope = terrain.slope_deg * kDeg;
  t.slope_sd = 0.0;
  t.samples = 1;
  t.history_nodes = 1;
  return t;
}

Terrain TerrainConfig::build() const {
  if (stochastic())
    throw std::invalid_argument(
        "[terrain] type = stochastic has no fixed terrain (the ground is drawn at every step, [stochastic])");
  try {
    switch (type) {
      case TerrainType::kPreset:
        return terrain_preset(preset, family.scale).terrain;
      case TerrainType::kCsv: {
        if (csv.empty()) throw std::invalid_argument("the csv key must name a file");
        const Terrain t = load_terrain_csv(csv, period);
        return family.scale == 1.0 ? t : t.scaled_profile(family.scale);
      }
      case TerrainType::kStochastic:
        break;    // refused above
      default: {  // a family
        FamilySpec spec = family;
        spec.period = period;
        spec.grade_deg = slope_deg;
        return make_terrain(family_of(type), spec);
      }
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("[terrain] type = " + enum_name(type) + ": " + e.what());
  }
  throw std::logic_error("TerrainConfig::build: unreachable");
}

Config Config::parse(const std::string& text, const std::string& source) {
  if (const std::size_t bad = detail::first_bad_utf8(text); bad != std::string::npos)
    throw ConfigError(source + ": line " + detail::line_and_column(text, bad) +
                      ": not UTF-8 text (a NUL byte or an invalid UTF-8 sequence)");
  Config c;
  ParseState st{&c, source, &text};
  const int rc = ini_parse_stream(read_line, &st, on_entry, &st);
  if (!st.error.empty()) throw ConfigError(st.error);
  if (rc > 0)
    throw ConfigError(source + ":" + std::to_string(rc) +
                      ": malformed line (expected [section] or key = value)");
  if (rc < 0) throw ConfigError(source + ": could not be read");
  // A relative terrain CSV path is relative to the configuration file's folder.
  if (!c.terrain.csv.empty() && std::filesystem::path(c.terrain.csv).is_relative() &&
      std::filesystem::is_regular_file(source))
    c.terrain.csv =
        std::filesystem::absolute(std::filesystem::path(source).parent_path() / c.terrain.csv).string();
  c.keys_set = st.keys_set;
  try {
    with_key_lines(st, {"actions"}, [&] { c.actions = c.action_grid.build(); });
    c.mesh.max[0] = c.terrain.period;  // X1m spans one terrain period
    with_key_lines(st, {"mesh"}, [&] { c.mesh.validate(); });
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": " + e.what());
  }
  if (c.walker == WalkerKind::kRimlessWheel) {
    try {
      check_rimless_wheel(c, st);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(source + ": " + e.what());
    }
    return c;
  }
  // The wheel's keys mean nothing to the compass gait: one set to anything but its default is refused
  // (to_ini writes them all, so a resolved configuration, holding the defaults, reads back).
  const Config defaults;
  for (const Key& k : keys()) {
    if (k.section != "rimless_wheel" && !(k.section == "initial" && k.name == "omega")) continue;
    const auto line = st.key_lines.find(k.section + "]" + k.name);
    if (line != st.key_lines.end() && k.get(c) != k.get(defaults))
      throw ConfigError(st.at(line->second) + ": [" + k.section + "] " + k.name +
                        ": only with [model] walker = rimless_wheel (the walker is compass_gait)");
  }
  try {
    with_key_lines(st, {"model"}, [&] { c.model.validate(); });
    with_key_lines(st, {"control"}, [&] { c.control.validate(); });
    with_key_lines(st, {"simulator", "integrator"}, [&] { c.simulator.validate(); });
    with_key_lines(st, {"action"}, [&] { c.action.validate(); });
    with_key_lines(st, {"trial"}, [&] { c.trial.validate(); });
    if (c.terrain.stochastic()) {
      with_key_lines(st, {"stochastic"}, [&] { c.stochastic.validate(); });
      with_key_lines(st, {"walks"}, [&] { c.walks.validate(); });
      if (c.controller != ControllerKind::kFixed && c.controller != ControllerKind::kPolicyNearest)
        throw std::invalid_argument(
            "[trial] controller = " + to_string(c.controller) +
            ": with [terrain] type = stochastic the walks use fixed (the [action]) or "
            "policy_nearest (the policy at the nearest node)");
      if (c.start_from_best_node)
        throw std::invalid_argument(
            "[trial] start = best_node: with [terrain] type = stochastic the walks start from [initial]");
      try {
        check_walk_start(c.model, c.control, c.stochastic, c.simulator, c.initial);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("[initial]: ") + e.what());
      }
    } else {
      with_key_lines(st, {"terrain"}, [&] { c.terrain.build(); });
    }
    if (c.refined()) with_key_lines(st, {"mesh", "stochastic", "trial"}, [&] { check_refinement(c); });
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return c;
}

Config Config::load(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a configuration file");
  errno = 0;
  std::ifstream in(path);
  if (!in)
    throw ConfigError(path + ": cannot open the configuration file" +
                      (errno != 0 ? std::string(" (") + std::strerror(errno) + ")" : std::string()));
  std::stringstream buf;
  buf << in.rdbuf();
  return parse(buf.str(), path);
}

/// The longest line the reader accepts (inih's line buffer, less the newline and the NUL).
constexpr std::size_t kLongestLine = INI_MAX_LINE - 2;

std::string Config::to_ini(bool every_key) const {
  std::vector<std::string> sections;  // in order of first appearance
  for (const Key& k : keys())
    if (std::find(sections.begin(), sections.end(), k.section) == sections.end())
      sections.push_back(k.section);
  static const Config defaults;
  std::ostringstream out;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    out << (i ? "\n" : "") << "[" << sections[i] << "]\n";
    for (const Key& k : keys()) {
      if (k.section != sections[i]) continue;
      const std::string value = k.get(*this);
      if (!every_key && k.omit_at_default && value == k.get(defaults)) continue;
      const std::string line = k.name + " = " + value + "    ; " + k.help;
      if (k.name.size() + 3 + value.size() > kLongestLine)
        throw std::invalid_argument("[" + k.section + "] " + k.name +
                                    ": the value is too long for a configuration line (" +
                                    std::to_string(value.size()) + " characters; the reader takes " +
                                    std::to_string(kLongestLine) + " per line)");
      if (line.size() <= kLongestLine) {
        out << line << "\n";
        continue;
      }
      // Too long for the reader: the help goes on comment lines of its own, above the key.
      std::istringstream words(k.help);
      std::string word, comment = ";";
      while (words >> word) {
        if (comment.size() + 1 + word.size() > 100) {
          out << comment << "\n";
          comment = ";";
        }
        comment += " " + word;
      }
      out << comment << "\n" << k.name << " = " << value << "\n";
    }
  }
  return out.str();
}

}  // namespace cgopt

namespace cgopt {

ActionSet ActionGrid::build() const {
  const int na = alpha_count, ni = impulse_count;
  if (na > 1 && !(alpha_max_deg > alpha_min_deg))
    throw std::invalid_argument("actions: alpha_max_deg must exceed alpha_min_deg");
  if (ni > 1 && !(impulse_max > impulse_min))
    throw std::invalid_argument("actions: impulse_max must exceed impulse_min");
  ActionSet a{ActionSet::linspace(alpha_min_deg * kDeg, alpha_max_deg * kDeg, na),
              ActionSet::linspace(impulse_min, impulse_max, ni)};
  a.validate();
  return a;
}

}  // namespace cgopt
