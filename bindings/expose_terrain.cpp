// Terrain, its families and presets, CSV files and statistics (terrain*.hpp). Arrays in and out
// are numpy float64; point queries are vectorized (py::vectorize) over any array shape.
#include <sstream>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/terrain/terrain.hpp"
#include "cgopt/terrain/terrain_csv.hpp"
#include "cgopt/terrain/terrain_families.hpp"
#include "cgopt/terrain/terrain_presets.hpp"
#include "cgopt/terrain/terrain_stats.hpp"

#include "described_class.hpp"
#include "expose.hpp"
#include "numpy_arrays.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {

py::tuple to_numpy(const Polyline& p) { return py::make_tuple(python::to_numpy(p.x), python::to_numpy(p.h)); }

/// (n, 2) array of interval pairs.
template <class T, class First, class Second>
py::array_t<double> pairs_to_numpy(const std::vector<T>& v, First first, Second second) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t{2}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i) {
    w(static_cast<py::ssize_t>(i), 0) = v[i].*first;
    w(static_cast<py::ssize_t>(i), 1) = v[i].*second;
  }
  return a;
}

/// Pairs from None, a sequence of T or of 2-sequences, or an (n, 2) array; anything else raises
/// TypeError naming the argument `what` and its pairs `pair` ("(start, end)").
template <class T>
std::vector<T> pairs_from(const py::object& obj, const char* what, const char* pair) {
  std::vector<T> out;
  if (obj.is_none()) return out;
  const auto refused = [&] {
    std::string got = py::repr(obj);
    if (got.size() > 80) got = got.substr(0, 77) + "...";
    return py::type_error(std::string(what) + " must be a sequence of " + pair +
                          " pairs of numbers (or an (n, 2) array, or None), got " + got);
  };
  if (py::isinstance<py::str>(obj) || !py::isinstance<py::iterable>(obj)) throw refused();
  for (const py::handle item : obj) {
    if (py::isinstance<T>(item)) {
      out.push_back(item.cast<T>());
      continue;
    }
    if (py::isinstance<py::str>(item)) throw refused();
    std::vector<double> values;
    try {
      values = py::cast<std::vector<double>>(item);
    } catch (const py::cast_error&) {
      throw refused();
    }
    if (values.size() != 2)
      throw py::value_error(std::string(what) + " must be pairs of two numbers " + pair + ", got one of " +
                            std::to_string(values.size()));
    out.push_back(T{values[0], values[1]});
  }
  return out;
}

/// A FamilySpec from an optional base spec and keyword overrides (unknown names are refused).
FamilySpec spec_from(const py::object& base, const py::kwargs& kw) {
  FamilySpec spec = base.is_none() ? FamilySpec{} : base.cast<FamilySpec>();
  set_fields(spec, py::args(), kw, "FamilySpec", "terrain family parameter");
  return spec;
}

StatsOptions stats_options(double begin, std::optional<double> end, const py::object& exclude,
                           bool exclude_gaps) {
  StatsOptions o;
  o.begin = begin;
  o.end = end;
  o.exclude = pairs_from<Gap>(exclude, "exclude", "(start, end)");
  o.exclude_gaps = exclude_gaps;
  return o;
}

std::string terrain_repr(const Terrain& t) {
  std::ostringstream s;
  s << "Terrain(period=" << t.period() << ", grade=" << t.grade() << ", knots=" << t.knot_x().size()
    << ", steps=" << t.steps().size() << ", gaps=" << t.gaps().size() << ")";
  return s.str();
}

}  // namespace

void expose_terrain(py::module_& m) {
  py::class_<Gap>(m, "Gap", "A no-go interval [start, end) within one period [m].")
      .def(py::init<double, double>(), py::arg("start"), py::arg("end"))
      .def_readonly("start", &Gap::start)
      .def_readonly("end", &Gap::end)
      .def_property_readonly("width", &Gap::width)
      .def("__repr__", [](const Gap& g) {
        return "Gap(" + std::to_string(g.start) + ", " + std::to_string(g.end) + ")";
      });

  py::class_<Step>(m, "Step",
                   "A discontinuity at x (one period's coordinates): the height jumps by `jump` [m] "
                   "and is right-continuous.")
      .def(py::init<double, double>(), py::arg("x"), py::arg("jump"))
      .def_readonly("x", &Step::x)
      .def_readonly("jump", &Step::jump)
      .def("__repr__", [](const Step& s) {
        return "Step(x=" + std::to_string(s.x) + ", jump=" + std::to_string(s.jump) + ")";
      });

  py::class_<Riser>(m, "Riser", "A step's vertical face at absolute x, from h(x^-) = left to h(x) = right.")
      .def_readonly("x", &Riser::x)
      .def_readonly("jump", &Riser::jump)
      .def_readonly("left", &Riser::left)
      .def_readonly("right", &Riser::right)
      .def_property_readonly("lower", &Riser::lower)
      .def_property_readonly("upper", &Riser::upper);

  py::class_<HeightStats> height(m, "HeightStats", "Exact statistics of a piecewise-linear height [m].");
  def_described_result(height);

  py::class_<TerrainStats> stats(m, "TerrainStats",
                                 "Terrain statistics as the paper reports them (terrain_stats.hpp).");
  def_described_result(stats);

  py::class_<FootholdStats> footholds(m, "FootholdStats",
                                      "Step-to-step statistics of a list of footholds [m].");
  def_described_result(footholds);

  py::class_<StatsOptions>(m, "StatsOptions", "The part of a terrain that statistics cover.")
      .def(py::init(&stats_options), py::arg("begin") = 0.0, py::arg("end") = py::none(),
           py::arg("exclude") = py::none(), py::arg("exclude_gaps") = true)
      .def_readonly("begin", &StatsOptions::begin)
      .def_readonly("end", &StatsOptions::end)
      .def_readonly("exclude", &StatsOptions::exclude)
      .def_readonly("exclude_gaps", &StatsOptions::exclude_gaps);

  py::class_<Terrain>(m, "Terrain",
                      "Periodic terrain: h(x) = profile(x mod period) + grade x, with gaps and steps "
                      "(terrain.hpp). Point queries take floats or numpy arrays.")
      .def_static("flat", &Terrain::flat, py::arg("period") = kPaperPeriod)
      .def_static("slope", &Terrain::constant_slope, py::arg("angle"), py::arg("period") = kPaperPeriod,
                  "Constant slope h = x tan(angle); angle [rad] < 0 is downhill.")
      .def_static(
          "from_knots",
          [](std::vector<double> xs, std::vector<double> hs, double period, double grade,
             const py::object& gaps, const py::object& steps) {
            return Terrain::from_knots(std::move(xs), std::move(hs), period, grade,
                                       pairs_from<Gap>(gaps, "gaps", "(start, end)"),
                                       pairs_from<Step>(steps, "steps", "(x, jump)"));
          },
          py::arg("xs"), py::arg("hs"), py::arg("period") = kPaperPeriod, py::arg("grade") = 0.0,
          py::arg("gaps") = py::none(), py::arg("steps") = py::none(),
          "Piecewise-linear periodic profile through knots (xs from 0, increasing, < period; a "
          "last "
          "knot at x = period must close the profile), plus grade dh/dx, gaps [(start, end), ...] "
          "and "
          "steps [(x, jump), ...]. Raises ValueError saying what is wrong.")
      .def_static(
          "family",
          [](const std::string& name, const py::kwargs& kw) {
            return make_terrain(name, spec_from(py::none(), kw));
          },
          py::arg("name"), "A seeded terrain of a family (TERRAIN_FAMILIES); keywords set FamilySpec fields.")
      .def_static(
          "preset", [](const std::string& name, double scale) { return terrain_preset(name, scale).terrain; },
          py::arg("name"), py::arg("scale") = 1.0, "One of the paper's terrains (TERRAIN_PRESETS).")
      .def_static("from_csv", &load_terrain_csv, py::arg("path"), py::arg("period") = kPaperPeriod,
                  "Read a CSV terrain file (docs/terrain.md).")
      .def_static("from_csv_text", &terrain_from_csv, py::arg("text"), py::arg("period") = kPaperPeriod,
                  py::arg("source") = "<string>")
      .def("to_csv", &terrain_to_csv, "The terrain as CSV text.")
      .def(
          "save_csv", [](const Terrain& t, const std::string& path) { save_terrain_csv(t, path); },
          py::arg("path"))
      .def_property_readonly("period", &Terrain::period)
      .def_property_readonly("grade", &Terrain::grade)
      .def_property_readonly("knot_x", [](const Terrain& t) { return to_numpy(t.knot_x()); })
      .def_property_readonly("knot_h", [](const Terrain& t) { return to_numpy(t.knot_h()); })
      .def_property_readonly("gaps", &Terrain::gaps, "list of Gap, sorted, one period's coordinates")
      .def_property_readonly("steps", &Terrain::steps, "list of Step, sorted, one period's coordinates")
      .def_property_readonly(
          "gap_array", [](const Terrain& t) { return pairs_to_numpy(t.gaps(), &Gap::start, &Gap::end); },
          "(n, 2) array of gap [start, end)")
      .def_property_readonly(
          "step_array", [](const Terrain& t) { return pairs_to_numpy(t.steps(), &Step::x, &Step::jump); },
          "(n, 2) array of step (x, jump)")
      .def("wrap", py::vectorize(&Terrain::wrap), py::arg("x"), "x reduced to [0, period).")
      .def("height", py::vectorize(&Terrain::height), py::arg("x"), "Ground height [m] at x [m].")
      .def("height_left", py::vectorize(&Terrain::height_left), py::arg("x"), "Left limit h(x^-) [m].")
      .def("slope_at", py::vectorize(&Terrain::slope), py::arg("x"), "dh/dx at x (right derivative).")
      .def("in_gap", py::vectorize(&Terrain::in_gap), py::arg("x"))
      .def("riser_near", &Terrain::riser_near, py::arg("x"), py::arg("tol"),
           "The step riser within tol of x, or None.")
      .def("riser_between", &Terrain::riser_between, py::arg("x_a"), py::arg("x_b"),
           "The first step riser at x_a < s <= x_b, or None.")
      .def(
          "gaps_between",
          [](const Terrain& t, double a, double b) {
            return pairs_to_numpy(t.gaps_between(a, b), &Gap::start, &Gap::end);
          },
          py::arg("x_begin"), py::arg("x_end"),
          "(n, 2) array of the gaps meeting [x_begin, x_end], absolute x.")
      .def(
          "outline", [](const Terrain& t, double a, double b) { return to_numpy(t.outline(a, b)); },
          py::arg("x_begin"), py::arg("x_end"),
          "(x, h) arrays of the exact vertices over [x_begin, x_end]; a step gives two vertices at "
          "one x.")
      .def(
          "one_period", [](const Terrain& t) { return to_numpy(t.one_period()); },
          "(x, h) arrays of the exact vertices over [0, period].")
      .def(
          "sample",
          [](const Terrain& t, double a, double b, std::size_t n) { return to_numpy(t.sample(a, b, n)); },
          py::arg("x_begin"), py::arg("x_end"), py::arg("n"), "(x, h) at n evenly spaced x.")
      .def("scaled_profile", &Terrain::scaled_profile, py::arg("factor"),
           "A copy with profile heights and step jumps times factor (grade and gaps kept).")
      .def(
          "with_gaps",
          [](const Terrain& t, const py::object& gaps) {
            return t.with_gaps(pairs_from<Gap>(gaps, "gaps", "(start, end)"));
          },
          py::arg("gaps"))
      .def("with_grade", &Terrain::with_grade, py::arg("grade"))
      .def(
          "stats",
          [](const Terrain& t, double begin, std::optional<double> end, const py::object& exclude,
             bool exclude_gaps) {
            return terrain_stats(t, stats_options(begin, end, exclude, exclude_gaps));
          },
          py::arg("begin") = 0.0, py::arg("end") = py::none(), py::arg("exclude") = py::none(),
          py::arg("exclude_gaps") = true, "terrain_stats over [begin, end) (default one period).")
      .def("foothold_stats", &foothold_stats, py::arg("footholds"),
           "Step-to-step statistics of successive stance-toe x (absolute).")
      .def("__repr__", &terrain_repr);

  py::class_<FamilySpec> family(
      m, "FamilySpec",
      described_doc<FamilySpec>("Parameters of the terrain families (terrain_families.hpp).").c_str());
  def_described(family).def("validate", &FamilySpec::validate);

  py::class_<PaperFigures> paper(m, "PaperFigures",
                                 "The paper's numbers for a terrain (NaN: not reported) [m, deg].");
  def_described_result(paper);

  py::class_<TerrainPreset>(m, "TerrainPreset", "A terrain of the paper with the numbers it reports.")
      .def_readonly("name", &TerrainPreset::name)
      .def_readonly("description", &TerrainPreset::description)
      .def_readonly("terrain", &TerrainPreset::terrain)
      .def_readonly("stats_options", &TerrainPreset::stats)
      .def_readonly("paper", &TerrainPreset::paper)
      .def_readonly("scale", &TerrainPreset::scale)
      .def(
          "measured", [](const TerrainPreset& p) { return terrain_stats(p.terrain, p.stats); },
          "terrain_stats over the part the paper's numbers describe.");

  m.attr("TERRAIN_FAMILIES") = terrain_family_names();
  m.attr("TERRAIN_PRESETS") = terrain_preset_names();
  m.def(
      "make_terrain",
      [](const std::string& family, const py::object& spec, const py::kwargs& kw) {
        return make_terrain(family, spec_from(spec, kw));
      },
      py::arg("family"), py::arg("spec") = py::none(),
      "A seeded terrain of `family`; keywords override fields of `spec` (a FamilySpec).");
  m.def(
      "add_random_gaps",
      [](const Terrain& base, const py::object& spec, const py::kwargs& kw) {
        return add_random_gaps(base, spec_from(spec, kw));
      },
      py::arg("terrain"), py::arg("spec") = py::none(),
      "The terrain with the gaps family's random gaps added (gap_* fields, seed, scale).");
  m.def("terrain_preset", &terrain_preset, py::arg("name"), py::arg("scale") = 1.0);
  m.def(
      "terrain_stats",
      [](const Terrain& t, double begin, std::optional<double> end, const py::object& exclude,
         bool exclude_gaps) { return terrain_stats(t, stats_options(begin, end, exclude, exclude_gaps)); },
      py::arg("terrain"), py::arg("begin") = 0.0, py::arg("end") = py::none(),
      py::arg("exclude") = py::none(), py::arg("exclude_gaps") = true);
  m.def("foothold_stats", &foothold_stats, py::arg("terrain"), py::arg("footholds"));
  m.def("load_terrain_csv", &load_terrain_csv, py::arg("path"), py::arg("period") = kPaperPeriod);
  m.def("save_terrain_csv", &save_terrain_csv, py::arg("terrain"), py::arg("path"));
}

}  // namespace cgopt::python
