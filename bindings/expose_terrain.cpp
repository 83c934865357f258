#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/terrain.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {

void expose_terrain(py::module_& m) {
  py::class_<Gap>(m, "Gap", "A no-go interval [start, end) within one period [m].")
      .def(py::init<double, double>(), py::arg("start"), py::arg("end"))
      .def_readonly("start", &Gap::start)
      .def_readonly("end", &Gap::end);

  py::class_<Terrain>(m, "Terrain",
                      "Periodic terrain: h(x) = profile(x mod period) + grade x, plus gaps.")
      .def_static("flat", &Terrain::flat, py::arg("period") = 7.0)
      .def_static("slope", &Terrain::constant_slope, py::arg("angle"), py::arg("period") = 7.0,
                  "Constant slope h = x tan(angle); angle [rad] < 0 is downhill.")
      .def_static("from_knots",
                  [](std::vector<double> xs, std::vector<double> hs, double period, double grade,
                     const std::vector<std::pair<double, double>>& gaps) {
                    std::vector<Gap> g;
                    for (const auto& [a, b] : gaps) g.push_back({a, b});
                    return Terrain::from_knots(std::move(xs), std::move(hs), period, grade, std::move(g));
                  },
                  py::arg("xs"), py::arg("hs"), py::arg("period") = 7.0, py::arg("grade") = 0.0,
                  py::arg("gaps") = std::vector<std::pair<double, double>>{})
      .def_property_readonly("period", &Terrain::period)
      .def_property_readonly("grade", &Terrain::grade)
      .def_property_readonly("knot_x", &Terrain::knot_x)
      .def_property_readonly("knot_h", &Terrain::knot_h)
      .def_property_readonly("gaps", &Terrain::gaps)
      .def("wrap", &Terrain::wrap, py::arg("x"))
      .def("height", py::vectorize(&Terrain::height), py::arg("x"), "Ground height [m] at x [m].")
      .def("slope_at", py::vectorize(&Terrain::slope), py::arg("x"), "dh/dx at x.")
      .def("in_gap", py::vectorize(&Terrain::in_gap), py::arg("x"));
}

}  // namespace cgopt::python
