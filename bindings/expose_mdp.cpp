#include <cmath>

#include <Python.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/mdp/mesh.hpp"
#include "cgopt/mdp/policy_ledger.hpp"
#include "cgopt/mdp/transition_builder.hpp"
#include "cgopt/mdp/transitions.hpp"
#include "cgopt/mdp/unreachable_nodes.hpp"
#include "cgopt/mdp/value_iteration.hpp"
#include "cgopt/model/action_set.hpp"

#include "described_class.hpp"
#include "expose.hpp"
#include "numpy_arrays.hpp"
#include "progress_hook.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {
template <class T>
py::array_t<T> view(py::object owner, const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  std::vector<py::ssize_t> strides(shape.size(), sizeof(T));
  for (int i = static_cast<int>(shape.size()) - 2; i >= 0; --i) strides[i] = strides[i + 1] * shape[i + 1];
  py::array_t<T> a(shape, strides, v.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// A point's mesh coordinates must be numbers (a state outside the mesh is fine: the fall state).
void require_finite(const std::array<double, 4>& x) {
  for (double v : x)
    if (!std::isfinite(v)) throw py::value_error("mesh point must be finite, got NaN or infinity");
}

}  // namespace

void expose_mdp(py::module_& m) {
  py::class_<MeshSpec>(m, "MeshSpec",
                       "Mesh over (X1m, X2m, X3m, X4m): node counts and ranges. X1m is periodic over "
                       "[0, max[0]) (the terrain period); the others include both ends.")
      .def(py::init([](std::array<int, 4> count, std::array<double, 4> min, std::array<double, 4> max) {
             MeshSpec s{count, min, max};
             s.validate();
             return s;
           }),
           py::arg("count") = MeshSpec{}.count, py::arg("min") = MeshSpec{}.min,
           py::arg("max") = MeshSpec{}.max)
      .def_static("paper", &MeshSpec::paper, "The paper's table: 140 x 15 x 14 x 14 nodes.")
      .def_static(
          "line", &MeshSpec::line, py::arg("count"), py::arg("lo"), py::arg("hi"),
          "A 1-D mesh of `count` nodes over [lo, hi], not periodic (a walker of one state, the rimless "
          "wheel's omega).")
      .def_static("periodic_and_line", &MeshSpec::periodic_and_line, py::arg("periodic_count"),
                  py::arg("period"), py::arg("count"), py::arg("lo"), py::arg("hi"),
                  "A 2-D mesh: periodic_count nodes over [0, period) along dimension 0 (wraps), then count "
                  "nodes over [lo, hi] (the rimless wheel on a terrain: contact x, omega).")
      .def_readonly("dims", &MeshSpec::dims, "dimensions used (4 for the compass gait)")
      .def_readonly("periodic", &MeshSpec::periodic, "whether dimension 0 wraps")
      .def_readwrite("count", &MeshSpec::count)
      .def_readwrite("min", &MeshSpec::min)
      .def_readwrite("max", &MeshSpec::max)
      .def_property_readonly("num_nodes", &MeshSpec::num_nodes)
      .def_property_readonly("period", &MeshSpec::period)
      .def("describe", &MeshSpec::describe);

  py::class_<Mesh>(m, "Mesh")
      .def(py::init<const MeshSpec&>(), py::arg("spec"))
      .def_property_readonly("spec", &Mesh::spec)
      .def_property_readonly("num_nodes", &Mesh::num_nodes)
      .def("spacing", &Mesh::spacing, py::arg("dim"))
      .def(
          "node_coords",
          [](const Mesh& mesh, py::array_t<std::int64_t> nodes) {
            auto v = nodes.unchecked<1>();
            py::array_t<double> out({v.shape(0), py::ssize_t{4}});
            auto o = out.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < v.shape(0); ++i) {
              if (v(i) < 0 || v(i) >= mesh.num_nodes()) throw py::index_error("node index out of range");
              const MeshCoords c = mesh.node_coords(v(i));
              o(i, 0) = c.x1;
              o(i, 1) = c.x2;
              o(i, 2) = c.dtheta1;
              o(i, 3) = c.dtheta2;
            }
            return out;
          },
          py::arg("nodes"), "Mesh coordinates (n, 4) of node indices (n,).")
      .def(
          "interpolate",
          [](const Mesh& mesh, std::array<double, 4> x) -> py::object {
            require_finite(x);
            Barycentric b;
            if (!mesh.interpolate(x, b)) return py::none();
            return py::make_tuple(py::array_t<std::int32_t>(5, b.node.data()),
                                  py::array_t<double>(5, b.weight.data()));
          },
          py::arg("x"),
          "(nodes, weights) of the simplex holding x, or None outside the mesh (the fall state).")
      .def(
          "nearest_node",
          [](const Mesh& mesh, std::array<double, 4> x) {
            require_finite(x);
            return mesh.nearest_node(x);
          },
          py::arg("x"), "The node nearest to x, or -1 outside the mesh.");

  py::class_<ActionSet>(m, "ActionSet",
                        "alpha_des grid [rad] x impulse set [kg m/s]; index = i_alpha + n_alpha i_impulse.")
      .def(py::init([](std::vector<double> alpha, std::vector<double> impulse) {
             ActionSet a{std::move(alpha), std::move(impulse)};
             a.validate();
             return a;
           }),
           py::arg("alpha_des"), py::arg("impulse"))
      .def_static("paper_default", &ActionSet::paper_default)
      .def_readonly("alpha_des", &ActionSet::alpha_des)
      .def_readonly("impulse", &ActionSet::impulse)
      .def_property_readonly("size", &ActionSet::size)
      .def("action", &ActionSet::action, py::arg("index"))
      .def("__len__", &ActionSet::size);

  py::class_<Transitions>(m, "Transitions",
                          "Sparse MDP rows (node, action): reward [m] and <= 5 (successor, weight), or fall.")
      .def_readonly("num_nodes", &Transitions::num_nodes)
      .def_readonly("num_actions", &Transitions::num_actions)
      .def_readonly("first_node", &Transitions::first_node,
                    "the rows held are the nodes [first_node, end_node)")
      .def_readonly("end_node", &Transitions::end_node)
      .def_property_readonly("num_rows", &Transitions::num_rows)
      .def_readonly("identity", &Transitions::identity)
      .def_property_readonly(
          "successor",
          [](py::object self) {
            const auto& t = self.cast<const Transitions&>();
            return view(self, t.successor, {t.end_node - t.first_node, t.num_actions, kSimplexVertices});
          },
          "(nodes held, actions, 5) successor node indices; -1 in slot 0 marks a fall row (read-only view)")
      .def_property_readonly(
          "weight",
          [](py::object self) {
            const auto& t = self.cast<const Transitions&>();
            return view(self, t.weight, {t.end_node - t.first_node, t.num_actions, kSimplexVertices});
          })
      .def_property_readonly("reward",
                             [](py::object self) {
                               const auto& t = self.cast<const Transitions&>();
                               return view(self, t.reward, {t.end_node - t.first_node, t.num_actions});
                             })
      .def_property_readonly(
          "outcome",
          [](py::object self) {
            const auto& t = self.cast<const Transitions&>();
            return view(self, t.outcome, {t.end_node - t.first_node, t.num_actions});
          },
          "(nodes held, actions) StepFailure code (index into STEP_FAILURES), LEFT_MESH or INVALID_NODE")
      .def_property_readonly("memory_bytes", &Transitions::memory_bytes)
      .def("save", &Transitions::save, py::arg("path"))
      .def_static("load", &Transitions::load, py::arg("path"), py::arg("expected_identity") = "",
                  py::arg("first_node") = -1, py::arg("end_node") = -1,
                  "A transitions file or a distributed build's shard manifest: the rows of the nodes "
                  "[first_node, end_node) (-1: all the file holds).");
  m.attr("LEFT_MESH") = kLeftMesh;
  m.attr("INVALID_NODE") = kInvalidNode;
  py::register_exception<TransitionsFileError>(m, "TransitionsFileError", PyExc_IOError);

  m.def("transitions_identity",
        py::overload_cast<const ModelParams&, const ControlParams&, const Terrain&, const SimulatorParams&,
                          const MeshSpec&, const ActionSet&>(&transitions_identity),
        py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("simulator"), py::arg("mesh"),
        py::arg("actions"));
  py::class_<BuildReport>(m, "BuildReport",
                          "What build_transitions did besides its rows (pass one as report=).")
      .def(py::init<>())
      .def_readonly("resumed_nodes", &BuildReport::resumed_nodes, "nodes taken from the checkpoint")
      .def_readonly("built_nodes", &BuildReport::built_nodes, "nodes simulated by this call")
      .def_readonly("checkpoint_records", &BuildReport::checkpoint_records,
                    "records appended to the checkpoint by this call")
      .def_readonly("checkpoint_nodes", &BuildReport::checkpoint_nodes,
                    "nodes the checkpoint holds when the call returned or stopped")
      .def_readonly("checkpoint", &BuildReport::checkpoint, "what happened to the checkpoint")
      .def_readonly("exceptions", &BuildReport::exceptions,
                    "(node, impulse) pairs whose simulation threw (their rows are integrator failures)")
      .def_readonly(
          "first_failure_row", &BuildReport::first_failure_row,
          "lowest row (node * num_actions + action, the MDP's numbering) built here that failed in the "
          "integrator, -1 if none")
      .def_readonly("first_failure_message", &BuildReport::first_failure_message);

  m.def(
      "build_transitions",
      [](const ModelParams& model, const ControlParams& control, const Terrain& terrain, const MeshSpec& mesh,
         const ActionSet& actions, const SimulatorParams& simulator, int threads, py::object progress,
         py::object checkpoint, double checkpoint_interval, double progress_interval, py::object log,
         py::object report) {
        BuildOptions opts;
        opts.threads = threads;
        opts.progress_interval = progress_interval;
        opts.checkpoint_path = path_or_empty(checkpoint);
        opts.checkpoint_interval = checkpoint_interval;
        if (!log.is_none())
          opts.log = [&log](const std::string& message) {
            py::gil_scoped_acquire gil;
            log(message);
          };
        return run_transition_build(opts, progress, report, [&](const BuildOptions& o) {
          return build_transitions(model, control, terrain, simulator, mesh, actions, o);
        });
      },
      py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("mesh"), py::arg("actions"),
      py::arg("simulator") = SimulatorParams{}, py::arg("threads") = 0, py::arg("progress") = py::none(),
      py::arg("checkpoint") = py::none(), py::arg("checkpoint_interval") = 30.0,
      py::arg("progress_interval") = 0.5, py::arg("log") = py::none(), py::arg("report") = py::none(),
      "Simulate one step from every node under every action (OpenMP; Ctrl-C stops it). "
      "progress(done_rows, total_rows) -> bool|None is called every progress_interval seconds; "
      "returning False stops the build (ValueError). checkpoint: a file path: finished nodes are "
      "appended to it every checkpoint_interval seconds and when the build stops, a later call "
      "with the same inputs resumes from it (bit-identical result), and it is deleted when the "
      "build completes (build_checkpoint.hpp). log(message) receives the checkpoint messages; "
      "report (a BuildReport) is filled in.");

  py::class_<SolverParams> solver(m, "SolverParams",
                                  described_doc<SolverParams>("Value iteration's settings.").c_str());
  def_described(solver);

  py::class_<Solution>(m, "Solution")
      .def_property_readonly(
          "value", [](const Solution& s) { return to_numpy(s.value); }, "J per node [m]")
      .def_property_readonly(
          "policy", [](const Solution& s) { return to_numpy(s.policy); }, "greedy action per node")
      .def_property_readonly("residuals", [](const Solution& s) { return to_numpy(s.residuals); })
      .def_readonly("iterations", &Solution::iterations)
      .def_readonly("evaluation_steps", &Solution::evaluation_steps,
                    "policy-evaluation sweeps (mpi) or Krylov iterations (petsc)")
      .def_readonly("converged", &Solution::converged)
      .def_readonly("seconds", &Solution::seconds);

  m.def(
      "value_iteration",
      [](const Transitions& T, const SolverParams& params) {
        SolverParams p = params;
        ProgressHook hook{py::none()};
        p.progress = [&hook](int it, double) { return hook(it, 0); };
        Solution s;
        {
          py::gil_scoped_release release;
          s = value_iteration(T, p);
        }
        hook.rethrow();
        return s;
      },
      py::arg("transitions"), py::arg("params") = SolverParams{},
      "Solve the MDP (see SolverParams.method); Ctrl-C stops it.");
  m.def(
      "walking_set",
      [](const Transitions& T, std::vector<std::int32_t> policy, const std::string& rule) {
        return to_numpy_bool(walking_set(T, policy, enum_from_name<WalkingRule>(rule)));
      },
      py::arg("transitions"), py::arg("policy"), py::arg("rule") = "most_likely",
      "Nodes from which the policy never reaches the fall state on the discretized dynamics, "
      "following the most likely successor or all successors (see value_iteration.hpp).");
  py::class_<PolicyLedger>(m, "PolicyLedger",
                           "A policy's expected discounted distance [m] and positive work [J] per node.")
      .def_property_readonly("distance", [](const PolicyLedger& l) { return to_numpy(l.distance); })
      .def_property_readonly("work", [](const PolicyLedger& l) { return to_numpy(l.work); })
      .def_readonly("sweeps", &PolicyLedger::sweeps)
      .def_readonly("stepped_nodes", &PolicyLedger::stepped_nodes);
  m.def(
      "policy_ledger",
      [](const Walker& walker, const MeshSpec& spec, const Transitions& T, std::vector<std::int32_t> policy,
         double gamma, double tol, int threads, std::vector<std::int64_t> from) {
        py::gil_scoped_release release;
        return policy_ledger(walker, Mesh(spec), T, policy, gamma, tol, threads, from);
      },
      py::arg("walker"), py::arg("mesh"), py::arg("transitions"), py::arg("policy"), py::arg("gamma"),
      py::arg("tol") = 1e-9, py::arg("threads") = 0, py::arg("from_nodes") = std::vector<std::int64_t>{},
      "The policy's expected discounted distance and positive work from each node, or only at the "
      "nodes its chain reaches from from_nodes (cgopt/mdp/policy_ledger.hpp); the walker must measure "
      "work (control_measuring_work).");
  m.def(
      "policy_ledger",
      [](const Walker& walker, const VariableMesh& mesh, const Transitions& T,
         std::vector<std::int32_t> policy, double gamma, double tol, int threads,
         std::vector<std::int64_t> from) {
        py::gil_scoped_release release;
        return policy_ledger(walker, mesh, T, policy, gamma, tol, threads, from);
      },
      py::arg("walker"), py::arg("mesh"), py::arg("transitions"), py::arg("policy"), py::arg("gamma"),
      py::arg("tol") = 1e-9, py::arg("threads") = 0, py::arg("from_nodes") = std::vector<std::int64_t>{},
      "The same on a refined mesh (a VariableMesh: refine_mdp's mesh and transitions).");
  m.def(
      "unreachable_nodes",
      [](const Walker& walker, const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
         double terrain_value, int threads) {
        if (points.ndim() != 2 || points.shape(1) != walker.state_dims())
          throw py::value_error("unreachable_nodes: points must be (n, " +
                                std::to_string(walker.state_dims()) + ")");
        std::vector<WalkerPoint> p(static_cast<std::size_t>(points.shape(0)), WalkerPoint{});
        const auto v = points.unchecked<2>();
        for (py::ssize_t i = 0; i < points.shape(0); ++i)
          for (py::ssize_t d = 0; d < points.shape(1); ++d) p[static_cast<std::size_t>(i)][d] = v(i, d);
        std::vector<char> out;
        {
          py::gil_scoped_release release;
          out = unreachable_nodes(walker, p, terrain_value, threads);
        }
        return to_numpy_bool(std::vector<bool>(out.begin(), out.end()));
      },
      py::arg("walker"), py::arg("points"), py::arg("terrain_value") = 0.0, py::arg("threads") = 0,
      "Per point (rows of an (n, dims) array): True where no step of the walker ends there "
      "(Walker.strike_produces is false; cgopt/mdp/unreachable_nodes.hpp).");
  m.def(
      "drop_unreachable_successors",
      [](const Transitions& T, const py::array_t<bool, py::array::forcecast>& unreachable) {
        Transitions out = T;
        std::vector<char> flags(static_cast<std::size_t>(unreachable.size()));
        for (py::ssize_t i = 0; i < unreachable.size(); ++i)
          flags[static_cast<std::size_t>(i)] = unreachable.at(i);
        const std::int64_t changed = drop_unreachable_successors(out, flags);
        return py::make_tuple(std::move(out), changed);
      },
      py::arg("transitions"), py::arg("unreachable"),
      "A copy of the transitions with every landed row's weight on unreachable nodes dropped and the "
      "rest renormalised, and the number of rows changed (cgopt/mdp/unreachable_nodes.hpp).");
  m.def("control_measuring_work", &control_measuring_work, py::arg("control"),
        "The same control with each step's positive work measured (rewards unchanged if the objective "
        "was distance).");
  m.def(
      "predict_cost_of_transport",
      [](const PolicyLedger& ledger, const MeshSpec& spec, std::vector<double> x, const ModelParams& model) {
        if (x.size() != 4) throw py::value_error("predict_cost_of_transport: x has 4 mesh coordinates");
        Barycentric b;
        if (!Mesh(spec).interpolate(std::array<double, kMeshDims>{x[0], x[1], x[2], x[3]}, b))
          throw py::value_error("predict_cost_of_transport: x lies outside the mesh");
        const LedgerPrediction p = predict_at(ledger, b, model);
        return py::dict(py::arg("distance") = p.distance, py::arg("work") = p.work,
                        py::arg("cost_of_transport") = p.cost_of_transport);
      },
      py::arg("ledger"), py::arg("mesh"), py::arg("x"), py::arg("model"),
      "The ledger interpolated at mesh point x: discounted distance, work and their cost of transport.");
}

}  // namespace cgopt::python
