// FootstepSession: the walker between footsteps, for environments whose step is one footstep
// (python/cgopt/gym). One call per footstep: the StepSimulator's step, the mesh coordinates of the
// next state and the terrain ahead, written into a new observation array, so that the Python side
// adds only the Gymnasium bookkeeping.

#include <cmath>
#include <stdexcept>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/simulation/energy_ledger.hpp"
#include "cgopt/simulation/step_simulator.hpp"

#include "expose.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {

/// What the observation holds besides the mesh coordinates: terrain heights at `count` points
/// `spacing` apart ahead of the stance toe, relative to its height; a point in a gap reads as
/// `gap_height` (relative as well).
struct TerrainWindow {
  /// The most heights an observation holds: a window this long spans 500 m at the default spacing,
  /// and a larger count is a typo that would allocate the machine's memory (10^9: 24 GB).
  static constexpr int kMaxCount = 10000;
  int count = 0;
  double spacing = 0.05;   ///< [m]
  double gap_height = -1;  ///< [m]
};

/// The window's count from any Python integer (a huge one included), refused unless it lies in
/// [0, kMaxCount]; a float or a bool is refused rather than truncated.
int window_count(const py::object& value) {
  const std::string what = "terrain window: count (the environment's terrain_window)";
  if (py::isinstance<py::bool_>(value) || !PyIndex_Check(value.ptr()))
    throw py::type_error(what + " must be an integer, got " + std::string(py::repr(value)));
  const py::int_ n = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
  if (!n) throw py::error_already_set();
  if (n < py::int_(0) || n > py::int_(TerrainWindow::kMaxCount))
    throw py::value_error(what + " must be from 0 to " + std::to_string(TerrainWindow::kMaxCount) +
                          " heights, got " + std::string(py::str(n)));
  return n.cast<int>();
}

class FootstepSession {
 public:
  FootstepSession(const ModelParams& model, const ControlParams& control, const Terrain& terrain,
                  const SimulatorParams& params, const TerrainWindow& window)
      : sim_(model, control, terrain, params), window_(window) {
    sim_.set_measure_hip_work(true);  // for last_positive_work; no outcome changes (step_simulator.hpp)
    if (window.count < 0 || window.count > TerrainWindow::kMaxCount)
      throw py::value_error("terrain window: count must be from 0 to " +
                            std::to_string(TerrainWindow::kMaxCount) + ", got " +
                            std::to_string(window.count));
    if (!(window.spacing > 0.0) || !std::isfinite(window.spacing))
      throw py::value_error("terrain window: spacing must be positive, got " +
                            std::to_string(window.spacing));
    if (!std::isfinite(window.gap_height)) throw py::value_error("terrain window: gap_height must be finite");
  }

  /// Starts from post-collision state s (checked as StepSimulator::check_start_state does).
  void reset(const WalkerState& s) {
    sim_.check_start_state(s);
    state_ = s;
  }

  /// One footstep under (alpha_des, impulse), as run_trial takes it: the state advances only if
  /// the step ends in a heel strike. Returns (observation, failure index into STEP_FAILURES,
  /// distance [m], duration [s]).
  py::tuple step(double alpha_des, double impulse) {
    const Action a{alpha_des, impulse};
    a.validate();
    const StepOutcome o = sim_.step(state_, a);
    const StepEnergy e = step_energy(sim_.model(), sim_.terrain(), o, impulse);
    last_positive_work_ = o.ok ? e.toe_off_work + e.hip_positive_work : 0.0;
    if (o.ok) state_ = o.next;
    return py::make_tuple(observation(), static_cast<int>(o.failure), o.distance, o.duration);
  }

  /// (X1m wrapped into the period, X2m, X3m, X4m, terrain window...) of the current state.
  py::array_t<double> observation() const {
    py::array_t<double> obs(observation_size());
    double* out = obs.mutable_data();
    const Terrain& terrain = sim_.terrain();
    const MeshCoords m = state_.to_mesh(sim_.model(), terrain);
    out[0] = m.x1;
    out[1] = m.x2;
    out[2] = m.dtheta1;
    out[3] = m.dtheta2;
    const double h0 = terrain.height(state_.x);
    for (int k = 0; k < window_.count; ++k) {
      const double x = state_.x + (k + 1) * window_.spacing;
      out[kMeshDims + k] = terrain.in_gap(x) ? window_.gap_height : terrain.height(x) - h0;
    }
    return obs;
  }

  int observation_size() const { return kMeshDims + window_.count; }
  /// The actuators' positive work in the last step [J]: its toe-off work plus the hip torque's
  /// positive work (energy_ledger.hpp), 0 if it failed (as trial_metrics counts it).
  double last_positive_work() const { return last_positive_work_; }
  const WalkerState& state() const { return state_; }
  const StepSimulator& simulator() const { return sim_; }
  const TerrainWindow& window() const { return window_; }

 private:
  StepSimulator sim_;
  TerrainWindow window_;
  WalkerState state_;
  double last_positive_work_ = 0.0;
};

}  // namespace

void expose_footstep(py::module_& m) {
  py::class_<TerrainWindow>(m, "TerrainWindow",
                            "Terrain heights ahead of the stance toe in an observation: `count` points "
                            "`spacing` [m] apart, relative to the stance toe's height [m]; a point in a "
                            "gap reads as `gap_height`.")
      .def(py::init([](const py::object& count, double spacing, double gap_height) {
             return TerrainWindow{window_count(count), spacing, gap_height};
           }),
           py::arg("count") = 0, py::arg("spacing") = 0.05, py::arg("gap_height") = -1.0)
      .def_readonly_static("MAX_COUNT", &TerrainWindow::kMaxCount)
      .def_readonly("count", &TerrainWindow::count)
      .def_readonly("spacing", &TerrainWindow::spacing)
      .def_readonly("gap_height", &TerrainWindow::gap_height);

  py::class_<FootstepSession>(m, "FootstepSession",
                              "The walker between footsteps (a StepSimulator and the current "
                              "post-collision state) for environments stepping once per footstep.")
      .def(py::init<const ModelParams&, const ControlParams&, const Terrain&, const SimulatorParams&,
                    const TerrainWindow&>(),
           py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("params") = SimulatorParams{},
           py::arg("window") = TerrainWindow{})
      .def("reset", &FootstepSession::reset, py::arg("state"),
           "Start from a post-collision state (both toes on the terrain).")
      .def("step", &FootstepSession::step, py::arg("alpha_des"), py::arg("impulse"),
           "One footstep; returns (observation, failure index into STEP_FAILURES, distance [m], "
           "duration [s]). The state advances only if the step succeeds.")
      .def("observation", &FootstepSession::observation,
           "(X1m wrapped, X2m, X3m, X4m, terrain window...) of the current state, a new array.")
      .def_property_readonly("observation_size", &FootstepSession::observation_size)
      .def_property_readonly("last_positive_work", &FootstepSession::last_positive_work,
                             "the actuators' positive work in the last step [J] (toe-off plus the hip's "
                             "positive work; 0 if it failed)")
      .def_property_readonly(
          "state", [](const FootstepSession& f) { return f.state(); },
          "a copy of the current post-collision state")
      .def_property_readonly("simulator", &FootstepSession::simulator,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("window", [](const FootstepSession& f) { return f.window(); });
}

}  // namespace cgopt::python
