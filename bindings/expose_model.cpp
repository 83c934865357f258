#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/compass_gait.hpp"
#include "cgopt/impact.hpp"
#include "cgopt/model_params.hpp"
#include "cgopt/terrain.hpp"
#include "cgopt/toe_off.hpp"
#include "cgopt/walker_state.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {

void expose_model(py::module_& m) {
  py::class_<ModelParams>(m, "ModelParams",
                          "Masses [kg], lengths [m] and gravity [m/s^2]; paper defaults "
                          "(m = 2, mh = 2, a = b = 0.5, g = 9.81). toe_extension: when the swing "
                          "toe extends ('at_vertical' or 'when_clear'); toe_off: the toe-off's "
                          "impulse model ('sequential', 'simultaneous' or 'unchecked'); "
                          "docs/model.md.")
      .def(py::init([](double mass, double mh, double a, double b, double g,
                       const std::string& toe_extension, const std::string& toe_off) {
             ModelParams p{mass, mh, a, b, g, toe_extension_from_string(toe_extension),
                           toe_off_model_from_string(toe_off)};
             p.validate();
             return p;
           }),
           py::arg("m") = 2.0, py::arg("mh") = 2.0, py::arg("a") = 0.5, py::arg("b") = 0.5,
           py::arg("g") = 9.81, py::arg("toe_extension") = to_string(ModelParams{}.toe_extension),
           py::arg("toe_off") = to_string(ModelParams{}.toe_off))
      .def_property(
          "toe_extension", [](const ModelParams& p) { return to_string(p.toe_extension); },
          [](ModelParams& p, const std::string& v) { p.toe_extension = toe_extension_from_string(v); })
      .def_property(
          "toe_off", [](const ModelParams& p) { return to_string(p.toe_off); },
          [](ModelParams& p, const std::string& v) { p.toe_off = toe_off_model_from_string(v); })
      .def_readwrite("m", &ModelParams::m)
      .def_readwrite("mh", &ModelParams::mh)
      .def_readwrite("a", &ModelParams::a)
      .def_readwrite("b", &ModelParams::b)
      .def_readwrite("g", &ModelParams::g)
      .def_property_readonly("leg_length", &ModelParams::leg_length)
      .def_property_readonly("total_mass", &ModelParams::total_mass)
      .def_static("goswami", &ModelParams::goswami, "The classical passive walker (m = 5, mh = 10).")
      .def("validate", &ModelParams::validate)
      .def("__repr__", [](const ModelParams& p) {
        return "ModelParams(m=" + std::to_string(p.m) + ", mh=" + std::to_string(p.mh) +
               ", a=" + std::to_string(p.a) + ", b=" + std::to_string(p.b) +
               ", g=" + std::to_string(p.g) + ", toe_extension='" + to_string(p.toe_extension) +
               "', toe_off='" + to_string(p.toe_off) + "')";
      });

  py::class_<ControlParams>(m, "ControlParams",
                            "PD hip-torque gains of the paper's Eq. 2 (kp [N m/rad], kd [N m s/rad]).")
      .def(py::init([](double kp, double kd) {
             ControlParams c{kp, kd};
             c.validate();
             return c;
           }),
           py::arg("kp") = 100.0, py::arg("kd") = 10.0)
      .def_readwrite("kp", &ControlParams::kp)
      .def_readwrite("kd", &ControlParams::kd)
      .def_static("passive", &ControlParams::passive, "No hip torque (toe-off only).")
      .def_property_readonly("hip_torque_enabled", &ControlParams::hip_torque_enabled);

  py::class_<Action>(m, "Action", "High-level action: alpha_des [rad] and toe-off impulse [kg m/s].")
      .def(py::init([](double alpha_des, double impulse) {
             Action a{alpha_des, impulse};
             a.validate();
             return a;
           }),
           py::arg("alpha_des") = Action{}.alpha_des, py::arg("impulse") = Action{}.impulse)
      .def_readwrite("alpha_des", &Action::alpha_des)
      .def_readwrite("impulse", &Action::impulse);

  py::class_<MeshCoords>(m, "MeshCoords", "The paper's meshing variables X1m..X4m.")
      .def(py::init<double, double, double, double>(), py::arg("x1"), py::arg("x2"),
           py::arg("dtheta1"), py::arg("dtheta2"))
      .def_readwrite("x1", &MeshCoords::x1)
      .def_readwrite("x2", &MeshCoords::x2)
      .def_readwrite("dtheta1", &MeshCoords::dtheta1)
      .def_readwrite("dtheta2", &MeshCoords::dtheta2)
      .def("as_array", [](const MeshCoords& c) {
        return Eigen::Vector4d(c.x1, c.x2, c.dtheta1, c.dtheta2);
      })
      .def("__repr__", [](const MeshCoords& c) {
        return "MeshCoords(x1=" + std::to_string(c.x1) + ", x2=" + std::to_string(c.x2) +
               ", dtheta1=" + std::to_string(c.dtheta1) + ", dtheta2=" + std::to_string(c.dtheta2) + ")";
      });

  py::class_<WalkerState>(m, "WalkerState",
                          "Walker state in the paper's coordinates: stance-toe x [m], theta1, theta2 "
                          "[rad], dtheta1, dtheta2 [rad/s].")
      .def(py::init<double, double, double, double, double>(), py::arg("x"), py::arg("theta1"),
           py::arg("theta2"), py::arg("dtheta1"), py::arg("dtheta2"))
      .def_readwrite("x", &WalkerState::x)
      .def_readwrite("theta1", &WalkerState::theta1)
      .def_readwrite("theta2", &WalkerState::theta2)
      .def_readwrite("dtheta1", &WalkerState::dtheta1)
      .def_readwrite("dtheta2", &WalkerState::dtheta2)
      .def_property_readonly("alpha", &WalkerState::alpha)
      .def_static("from_mesh",
                  [](const ModelParams& model, const Terrain& terrain, double x1, double x2,
                     double dtheta1, double dtheta2) {
                    return WalkerState::from_mesh(model, terrain, {x1, x2, dtheta1, dtheta2});
                  },
                  py::arg("model"), py::arg("terrain"), py::arg("x1"), py::arg("x2"),
                  py::arg("dtheta1"), py::arg("dtheta2"),
                  "Post-collision state with both toes on the terrain from mesh coordinates.")
      .def("to_mesh", &WalkerState::to_mesh, py::arg("model"), py::arg("terrain"))
      .def("swing_toe_dx", &WalkerState::swing_toe_dx, py::arg("model"))
      .def("as_array", [](const WalkerState& s) {
        return Eigen::Matrix<double, 5, 1>(s.x, s.theta1, s.theta2, s.dtheta1, s.dtheta2);
      }, "(x, theta1, theta2, dtheta1, dtheta2)")
      .def("__repr__", [](const WalkerState& s) {
        return "WalkerState(x=" + std::to_string(s.x) + ", theta1=" + std::to_string(s.theta1) +
               ", theta2=" + std::to_string(s.theta2) + ", dtheta1=" + std::to_string(s.dtheta1) +
               ", dtheta2=" + std::to_string(s.dtheta2) + ")";
      });

  m.def("mass_matrix", &mass_matrix, py::arg("model"), py::arg("theta2"));
  m.def("dynamics_bias", &dynamics_bias, py::arg("model"), py::arg("q"), py::arg("dq"));
  m.def("kinetic_energy", &kinetic_energy, py::arg("model"), py::arg("state"));
  m.def("potential_energy", &potential_energy, py::arg("model"), py::arg("state"), py::arg("toe_y"));
  m.def("walker_points", [](const ModelParams& p, const WalkerState& s, double toe_y) {
    const WalkerPoints w = walker_points(p, s, toe_y);
    py::dict d;
    d["stance_toe"] = w.stance_toe;
    d["stance_mass"] = w.stance_mass;
    d["hip"] = w.hip;
    d["swing_mass"] = w.swing_mass;
    d["swing_toe"] = w.swing_toe;
    return d;
  }, py::arg("model"), py::arg("state"), py::arg("toe_y"), "Absolute positions of the walker's points.");
  m.def("pre_strike_momentum_map", &pre_strike_momentum_map, py::arg("model"), py::arg("q"));
  m.def("post_strike_momentum_map", &post_strike_momentum_map, py::arg("model"), py::arg("q"));
  m.def("heel_strike", py::overload_cast<const ModelParams&, const WalkerState&, double>(&heel_strike),
        py::arg("model"), py::arg("pre"), py::arg("impulse") = 0.0,
        "Pre-collision state -> post-collision state, with an optional toe-off impulse first.");
  m.def("rewind", &rewind, py::arg("model"), py::arg("post"),
        "The pre-collision state whose heel strike without toe-off gives `post`.");
  m.def("leading_toe_velocity_after_toe_off", &leading_toe_velocity_after_toe_off,
        py::arg("model"), py::arg("pre"), py::arg("impulse"));

  py::class_<ToeOffStrike>(m, "ToeOffStrike",
                           "The toe-off and heel strike as one impulsive event (toe_off.hpp).")
      .def_readonly("post", &ToeOffStrike::post)
      .def_property_readonly("airborne", [](const ToeOffStrike& k) { return to_string(k.airborne); },
                             "'none' or why the model's test fails")
      .def_readonly("lead_velocity_after_push", &ToeOffStrike::lead_velocity_after_push)
      .def_readonly("ground_impulse", &ToeOffStrike::ground_impulse)
      .def_readonly("trail_velocity_after", &ToeOffStrike::trail_velocity_after)
      .def_readonly("velocity_after", &ToeOffStrike::velocity_after)
      .def_readonly("toe_off_work", &ToeOffStrike::toe_off_work)
      .def_readonly("collision_loss", &ToeOffStrike::collision_loss);
  m.def("toe_off_strike", &toe_off_strike, py::arg("model"), py::arg("pre"), py::arg("impulse"),
        py::arg("lead_normal"), py::arg("trail_normal"),
        "Toe-off P [kg m/s] and heel strike from a pre-collision state under model.toe_off; the "
        "normals are the terrain's upward normals at the leading and trailing toe.");
}

}  // namespace cgopt::python
