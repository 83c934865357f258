#include <cmath>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/model/action.hpp"
#include "cgopt/model/compass_gait.hpp"
#include "cgopt/model/impact.hpp"
#include "cgopt/model/model_params.hpp"
#include "cgopt/model/toe_off.hpp"
#include "cgopt/model/walker_state.hpp"
#include "cgopt/terrain/terrain.hpp"

#include "described_class.hpp"
#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {
// The Python functions of the model's kernels check their input here: the C++ kernels sit in the
// step's path and take NaN to NaN (walker_state.hpp); these refuse it, naming the argument.
const WalkerState& finite(const WalkerState& s, const char* name) {
  s.require_finite(name);
  return s;
}
double finite(double v, const char* name) {
  if (!std::isfinite(v))
    throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(v));
  return v;
}
const Eigen::Vector2d& finite(const Eigen::Vector2d& v, const char* name) {
  if (!v.allFinite())
    throw py::value_error(std::string(name) + " must be finite, got (" + std::to_string(v[0]) + ", " +
                          std::to_string(v[1]) + ")");
  return v;
}
}  // namespace

void expose_model(py::module_& m) {
  py::class_<ModelParams> model(
      m, "ModelParams",
      described_doc<ModelParams>("Masses, lengths and gravity, and the model's two contact conventions "
                                 "(docs/model.md); defaults are the paper's.")
          .c_str());
  def_described(model)
      .def_property_readonly("leg_length", &ModelParams::leg_length)
      .def_property_readonly("total_mass", &ModelParams::total_mass)
      .def_property_readonly("leg_inertia", &ModelParams::leg_inertia,
                             "Each leg's moment of inertia about its mass centre [kg m^2] (0: point masses).")
      .def_static("goswami", &ModelParams::goswami, "The classical passive walker (m = 5, mh = 10).")
      .def_static("uniform_rods", &ModelParams::uniform_rods,
                  "The paper's masses with uniform-rod legs (legs = uniform_rod, a = b = 0.5 m).")
      .def_static("with_mass_distribution", &ModelParams::with_mass_distribution, py::arg("ratio"),
                  py::arg("a_over_l"),
                  "The paper's total mass (6 kg) and leg length (1 m) with mh / m = ratio and the leg mass "
                  "at a = a_over_l * l from the toe.")
      .def("validate", &ModelParams::validate);

  py::class_<ControlParams> control(
      m, "ControlParams", described_doc<ControlParams>("PD hip-torque gains of the paper's Eq. 2.").c_str());
  def_described(control)
      .def_static("passive", &ControlParams::passive, "No hip torque (toe-off only).")
      .def_property_readonly("hip_torque_enabled", &ControlParams::hip_torque_enabled)
      .def_property_readonly("torque_on_theta1", &ControlParams::torque_on_theta1,
                             "The stance angle [rad] below which the torque acts (inf: from the strike).")
      .def("pd_torque", &ControlParams::pd_torque, py::arg("alpha_des"), py::arg("alpha"), py::arg("dalpha"),
           "The PD law of Eq. 2 [N m], saturated at torque_limit (> 0).");

  py::class_<Action> action(m, "Action", described_doc<Action>("The high-level action of one step.").c_str());
  def_described(action);

  py::class_<MeshCoords>(m, "MeshCoords", "The paper's meshing variables X1m..X4m.")
      .def(py::init<double, double, double, double>(), py::arg("x1"), py::arg("x2"), py::arg("dtheta1"),
           py::arg("dtheta2"))
      .def_readwrite("x1", &MeshCoords::x1)
      .def_readwrite("x2", &MeshCoords::x2)
      .def_readwrite("dtheta1", &MeshCoords::dtheta1)
      .def_readwrite("dtheta2", &MeshCoords::dtheta2)
      .def("as_array", [](const MeshCoords& c) { return Eigen::Vector4d(c.x1, c.x2, c.dtheta1, c.dtheta2); })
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
      .def_static(
          "from_mesh",
          [](const ModelParams& model, const Terrain& terrain, double x1, double x2, double dtheta1,
             double dtheta2) {
            return WalkerState::from_mesh(model, terrain, {x1, x2, dtheta1, dtheta2});
          },
          py::arg("model"), py::arg("terrain"), py::arg("x1"), py::arg("x2"), py::arg("dtheta1"),
          py::arg("dtheta2"), "Post-collision state with both toes on the terrain from mesh coordinates.")
      .def("to_mesh", &WalkerState::to_mesh, py::arg("model"), py::arg("terrain"))
      .def(
          "swing_toe_dx",
          [](const WalkerState& s, const ModelParams& p) { return finite(s, "state").swing_toe_dx(p); },
          py::arg("model"))
      .def(
          "as_array",
          [](const WalkerState& s) {
            return Eigen::Matrix<double, 5, 1>(s.x, s.theta1, s.theta2, s.dtheta1, s.dtheta2);
          },
          "(x, theta1, theta2, dtheta1, dtheta2)")
      .def("__repr__", [](const WalkerState& s) {
        return "WalkerState(x=" + std::to_string(s.x) + ", theta1=" + std::to_string(s.theta1) +
               ", theta2=" + std::to_string(s.theta2) + ", dtheta1=" + std::to_string(s.dtheta1) +
               ", dtheta2=" + std::to_string(s.dtheta2) + ")";
      });

  m.def(
      "mass_matrix",
      [](const ModelParams& p, double theta2) { return mass_matrix(p, finite(theta2, "theta2")); },
      py::arg("model"), py::arg("theta2"));
  m.def(
      "dynamics_bias",
      [](const ModelParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& dq) {
        return dynamics_bias(p, finite(q, "q"), finite(dq, "dq"));
      },
      py::arg("model"), py::arg("q"), py::arg("dq"));
  m.def(
      "kinetic_energy",
      [](const ModelParams& p, const WalkerState& s) { return kinetic_energy(p, finite(s, "state")); },
      py::arg("model"), py::arg("state"));
  m.def(
      "potential_energy",
      [](const ModelParams& p, const WalkerState& s, double toe_y) {
        return potential_energy(p, finite(s, "state"), finite(toe_y, "toe_y"));
      },
      py::arg("model"), py::arg("state"), py::arg("toe_y"));
  m.def(
      "walker_points",
      [](const ModelParams& p, const WalkerState& s, double toe_y) {
        const WalkerPoints w = walker_points(p, finite(s, "state"), finite(toe_y, "toe_y"));
        py::dict d;
        d["stance_toe"] = w.stance_toe;
        d["stance_mass"] = w.stance_mass;
        d["hip"] = w.hip;
        d["swing_mass"] = w.swing_mass;
        d["swing_toe"] = w.swing_toe;
        return d;
      },
      py::arg("model"), py::arg("state"), py::arg("toe_y"), "Absolute positions of the walker's points.");
  m.def(
      "pre_strike_momentum_map",
      [](const ModelParams& p, const Eigen::Vector2d& q) {
        return pre_strike_momentum_map(p, finite(q, "q"));
      },
      py::arg("model"), py::arg("q"));
  m.def(
      "post_strike_momentum_map",
      [](const ModelParams& p, const Eigen::Vector2d& q) {
        return post_strike_momentum_map(p, finite(q, "q"));
      },
      py::arg("model"), py::arg("q"));
  m.def(
      "heel_strike",
      [](const ModelParams& p, const WalkerState& pre, double impulse) {
        return heel_strike(p, finite(pre, "pre"), finite(impulse, "impulse"));
      },
      py::arg("model"), py::arg("pre"), py::arg("impulse") = 0.0,
      "Pre-collision state -> post-collision state, with an optional toe-off impulse first.");
  m.def(
      "rewind", [](const ModelParams& p, const WalkerState& post) { return rewind(p, finite(post, "post")); },
      py::arg("model"), py::arg("post"),
      "The pre-collision state whose heel strike without toe-off gives `post`.");
  m.def(
      "leading_toe_velocity_after_toe_off",
      [](const ModelParams& p, const WalkerState& pre, double impulse) {
        return leading_toe_velocity_after_toe_off(p, finite(pre, "pre"), finite(impulse, "impulse"));
      },
      py::arg("model"), py::arg("pre"), py::arg("impulse"));

  py::class_<ToeOffStrike>(m, "ToeOffStrike",
                           "The toe-off and heel strike as one impulsive event (toe_off.hpp).")
      .def_readonly("post", &ToeOffStrike::post)
      .def_property_readonly(
          "airborne", [](const ToeOffStrike& k) { return to_string(k.airborne); },
          "'none' or why the model's test fails")
      .def_readonly("lead_velocity_after_push", &ToeOffStrike::lead_velocity_after_push)
      .def_readonly("ground_impulse", &ToeOffStrike::ground_impulse)
      .def_readonly("trail_velocity_after", &ToeOffStrike::trail_velocity_after)
      .def_readonly("velocity_after", &ToeOffStrike::velocity_after)
      .def_readonly("toe_off_work", &ToeOffStrike::toe_off_work)
      .def_readonly("collision_loss", &ToeOffStrike::collision_loss);
  m.def(
      "toe_off_strike",
      [](const ModelParams& p, const WalkerState& pre, double impulse, const Eigen::Vector2d& lead_normal,
         const Eigen::Vector2d& trail_normal) {
        return toe_off_strike(p, finite(pre, "pre"), finite(impulse, "impulse"),
                              finite(lead_normal, "lead_normal"), finite(trail_normal, "trail_normal"));
      },
      py::arg("model"), py::arg("pre"), py::arg("impulse"), py::arg("lead_normal"), py::arg("trail_normal"),
      "Toe-off P [kg m/s] and heel strike from a pre-collision state under model.toe_off; the "
      "normals are the terrain's upward normals at the leading and trailing toe.");
  m.def(
      "toe_off_after_strike",
      [](const ModelParams& p, const WalkerState& post, double impulse, const Eigen::Vector2d& stance_normal,
         const Eigen::Vector2d& trail_normal) {
        return toe_off_after_strike(p, finite(post, "post"), finite(impulse, "impulse"),
                                    finite(stance_normal, "stance_normal"),
                                    finite(trail_normal, "trail_normal"));
      },
      py::arg("model"), py::arg("post"), py::arg("impulse"), py::arg("stance_normal"),
      py::arg("trail_normal"),
      "toe_off_timing = after_strike: the push P [kg m/s] along the trailing leg just after the strike "
      "that gave the post-collision state `post`, the stance toe pinned (result.post: after the push).");
}

}  // namespace cgopt::python
