// The variable-resolution mesh and the refinement of a walker's chain (variable_mesh.hpp,
// chain_refinement.hpp).
#include <memory>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "cgopt/core/file_lock.hpp"
#include "cgopt/mdp/mdp_refinement.hpp"
#include "cgopt/mdp/refinement_checkpoint.hpp"
#include "cgopt/mdp/stochastic/chain_refinement.hpp"
#include "cgopt/mdp/variable_mesh.hpp"

#include "expose.hpp"
#include "numpy_arrays.hpp"
#include "progress_hook.hpp"

namespace py = pybind11;

namespace cgopt::python {
namespace {
std::array<double, 4> point_of(const std::vector<double>& x, int dims, const char* who) {
  if (x.empty() || x.size() > 4 || static_cast<int>(x.size()) < dims)
    throw py::value_error(std::string(who) + ": a point needs " + std::to_string(dims) +
                          " to 4 coordinates, got " + std::to_string(x.size()));
  std::array<double, 4> p{};
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) throw py::value_error(std::string(who) + ": coordinates must be finite");
    p[i] = x[i];
  }
  return p;
}

/// Runs refine(params), a refinement, with the GIL released and Ctrl-C polled after each round.
/// With a `checkpoint` path (not None) the refinement resumes from that file if it is this
/// refinement's (another one's is named in a warning, and replaced only if this one saves), saves
/// it every `interval` seconds and when Ctrl-C stops it (then KeyboardInterrupt is raised), and
/// removes it once the result is returned if it resumed from it or saved it. The file is locked
/// ('<path>.lock') meanwhile, as cg_solve locks its run folder; log(message), if not None, is told
/// when it resumes. Without a checkpoint, Ctrl-C raises KeyboardInterrupt and nothing is kept.
template <class Checkpoint, class Params, class Refine>
decltype(Checkpoint::state) run_refinement(const py::object& checkpoint, double interval,
                                           const py::object& log, const std::string& identity,
                                           const MeshSpec& spec, int columns, Params& params,
                                           Refine&& refine) {
  params.interrupted = [] {
    py::gil_scoped_acquire gil;
    return PyErr_CheckSignals() != 0;
  };
  const std::string path = path_or_empty(checkpoint);
  std::unique_ptr<FileLock> lock;
  std::unique_ptr<RefinementCheckpointFile<Checkpoint>> file;
  if (!path.empty()) {
    lock = std::make_unique<FileLock>(path + ".lock", "the refinement checkpoint " + path);
    // A failed save is said (it runs with the GIL released) and the refinement goes on.
    const auto failed = [](const std::string& why) {
      py::gil_scoped_acquire gil;
      const std::string warning =
          "the refinement checkpoint was not saved (" + why + "); going on without it";
      if (PyErr_WarnEx(PyExc_RuntimeWarning, warning.c_str(), 1) != 0)
        PyErr_Clear();  // a warning, not an error
    };
    file = std::make_unique<RefinementCheckpointFile<Checkpoint>>(path, identity, spec, columns, interval,
                                                                  true, nullptr, failed);
    if (!file->why_not_resumed().empty()) {
      const std::string warning =
          "refinement checkpoint " + file->found() + " (replaced if this refinement saves)";
      if (PyErr_WarnEx(PyExc_UserWarning, warning.c_str(), 1) != 0) throw py::error_already_set();
    } else if (file->resume() && !log.is_none()) {
      log("refine: " + file->found());
    }
    params.resume = file->resume();
    params.stepped = file->stepped_hook();
  }
  decltype(Checkpoint::state) out = [&] {
    py::gil_scoped_release release;
    return refine(params);
  }();
  if (out.stopped == "interrupted") {
    // The poll left KeyboardInterrupt set: fetched before the save runs, raised after it.
    py::error_already_set interrupt;
    if (file) {
      const std::string said = file->save_interrupted(out);
      if (!log.is_none()) log("refine: " + said);
    }
    throw interrupt;
  }
  if (file) file->remove();  // if this call resumed from it or saved it
  return out;
}
}  // namespace

void expose_refinement(py::module_& m) {
  py::class_<VariableMesh>(
      m, "VariableMesh",
      "A kd-trie of boxes over a MeshSpec's dimensions (Munos & Moore): the uniform mesh "
      "at depth 0, leaves halved by split(), Kuhn interpolation on each leaf's corners.")
      .def(py::init<const MeshSpec&>(), py::arg("spec"))
      .def_property_readonly("spec", &VariableMesh::spec)
      .def_property_readonly("dims", &VariableMesh::dims)
      .def_property_readonly("num_nodes", &VariableMesh::num_nodes)
      .def_property_readonly("num_uniform_nodes", &VariableMesh::num_uniform_nodes)
      .def_property_readonly("num_boxes", &VariableMesh::num_boxes)
      .def_property_readonly("num_leaves", &VariableMesh::num_leaves)
      .def(
          "leaves", [](const VariableMesh& mesh) { return to_numpy(mesh.leaves()); }, "The leaf boxes' ids.")
      .def(
          "node_points",
          [](const VariableMesh& mesh) {
            py::array_t<double> out({static_cast<py::ssize_t>(mesh.num_nodes()), py::ssize_t{4}});
            auto o = out.mutable_unchecked<2>();
            for (std::int64_t k = 0; k < mesh.num_nodes(); ++k) {
              const WalkerPoint x = mesh.node_point(k);
              for (int d = 0; d < 4; ++d) o(k, d) = x[d];
            }
            return out;
          },
          "Mesh coordinates (num_nodes, 4) of every node (entries beyond dims are 0).")
      .def(
          "interpolate",
          [](const VariableMesh& mesh, const std::vector<double>& x) -> py::object {
            Barycentric b;
            if (!mesh.interpolate(point_of(x, mesh.dims(), "interpolate"), b)) return py::none();
            return py::make_tuple(py::array_t<std::int32_t>(5, b.node.data()),
                                  py::array_t<double>(5, b.weight.data()));
          },
          py::arg("x"), "(nodes, weights) of x's simplex in its leaf, or None outside the mesh.")
      .def(
          "locate",
          [](const VariableMesh& mesh, const std::vector<double>& x) {
            return mesh.locate(point_of(x, mesh.dims(), "locate"));
          },
          py::arg("x"), "The leaf box holding x, or -1 outside the mesh.")
      .def(
          "nearest_node",
          [](const VariableMesh& mesh, const std::vector<double>& x) {
            return mesh.nearest_node(point_of(x, mesh.dims(), "nearest_node"));
          },
          py::arg("x"), "The corner of x's leaf nearest to x, or -1 outside the mesh.")
      .def(
          "split",
          [](VariableMesh& mesh, std::int32_t box, int dim) {
            return mesh.split(box, dim < 0 ? mesh.coarsest_dim(box) : dim);
          },
          py::arg("box"), py::arg("dim") = -1,
          "Halves leaf `box` along `dim` (-1: its coarsest dimension); returns the ids of the nodes it "
          "added.")
      .def(
          "splits",
          [](const VariableMesh& mesh) {
            const std::vector<VariableMesh::Split> history = mesh.splits();
            py::array_t<std::int32_t> out({static_cast<py::ssize_t>(history.size()), py::ssize_t{2}});
            auto o = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < history.size(); ++i) {
              o(i, 0) = history[i].box;
              o(i, 1) = history[i].dim;
            }
            return out;
          },
          "Every split made, in order, as rows (box, dim): from_splits(spec, splits()) rebuilds the tree.")
      .def_static(
          "from_splits",
          [](const MeshSpec& spec,
             const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& a) {
            if (a.ndim() != 2 || a.shape(1) != 2)
              throw py::value_error("VariableMesh.from_splits: splits must be an (n, 2) array of (box, dim)");
            std::vector<VariableMesh::Split> history(static_cast<std::size_t>(a.shape(0)));
            auto r = a.unchecked<2>();
            for (std::size_t i = 0; i < history.size(); ++i) history[i] = {r(i, 0), r(i, 1)};
            return VariableMesh::from_splits(spec, history);
          },
          py::arg("spec"), py::arg("splits"),
          "The tree of `spec` after `splits` ((n, 2) rows of box, dim, in order: VariableMesh.splits).")
      .def("box_lower", &VariableMesh::box_lower, py::arg("box"))
      .def("box_upper", &VariableMesh::box_upper, py::arg("box"))
      .def("box_centre", &VariableMesh::box_centre, py::arg("box"))
      .def(
          "box_depth", [](const VariableMesh& mesh, std::int32_t b) { return mesh.box(b).depth(); },
          py::arg("box"), "Halvings from the root box.")
      .def(
          "box_corners",
          [](const VariableMesh& mesh, std::int32_t b) {
            std::array<std::int32_t, kMaxBoxCorners> c{};
            const int n = mesh.box_corners(b, c);
            return std::vector<std::int32_t>(c.begin(), c.begin() + n);
          },
          py::arg("box"), "The box's 2^dims corner nodes (bit d of the position: upper end along d).");

  py::class_<ChainRefineRound>(m, "ChainRefineRound", "One round of refine_walker_chain.")
      .def_readonly("nodes", &ChainRefineRound::nodes)
      .def_readonly("leaves", &ChainRefineRound::leaves)
      .def_readonly("mfpt_start", &ChainRefineRound::mfpt_start)
      .def_readonly("mfpt_qsd", &ChainRefineRound::mfpt_qsd)
      .def_readonly("estimated_error", &ChainRefineRound::estimated_error)
      .def_readonly("rows_simulated", &ChainRefineRound::rows_simulated)
      .def_readonly("rows_reweighted", &ChainRefineRound::rows_reweighted)
      .def_readonly("rows_renormalised", &ChainRefineRound::rows_renormalised)
      .def_readonly("centre_steps", &ChainRefineRound::centre_steps)
      .def_readonly("splits", &ChainRefineRound::splits)
      .def_readonly("seconds", &ChainRefineRound::seconds);
  py::class_<RefinedChain>(m, "RefinedChain", "A walker's chain on a refined mesh (refine_walker_chain).")
      .def_readonly("mesh", &RefinedChain::mesh)
      .def_readonly("transitions", &RefinedChain::transitions)
      .def_property_readonly("policy", [](const RefinedChain& r) { return to_numpy(r.policy); })
      .def_readonly("analysis", &RefinedChain::analysis)
      .def_readonly("mfpt_start", &RefinedChain::mfpt_start)
      .def_readonly("rounds", &RefinedChain::rounds)
      .def_readonly("stopped", &RefinedChain::stopped);
  m.def(
      "refine_walker_chain",
      [](const Walker& walker, const std::vector<TerrainSample>& samples, const MeshSpec& spec,
         const std::vector<double>& start, const std::string& criterion, std::int64_t budget_nodes,
         int rounds, double growth, double tolerance, const std::string& solver, int threads,
         const std::string& unreachable, const py::object& checkpoint, double checkpoint_interval,
         const py::object& log) {
        if (unreachable != "fall" && unreachable != "no_information")
          throw py::value_error("refine_walker_chain: unreachable is 'fall' or 'no_information', not '" +
                                unreachable + "'");
        ChainRefineParams p;
        p.unreachable_as_no_information = unreachable == "no_information";
        p.start = point_of(start, spec.dims, "refine_walker_chain");
        p.criterion = enum_from_name<ChainRefineCriterion>(criterion);
        p.budget_nodes = budget_nodes;
        p.rounds = rounds;
        p.growth = growth;
        p.tolerance = tolerance;
        p.solver = enum_from_name<ChainSolver>(solver);
        p.threads = threads;
        const int columns = walker.num_actions() * static_cast<int>(samples.size());
        return run_refinement<ChainRefineCheckpoint>(
            checkpoint, checkpoint_interval, log, chain_refinement_identity(walker, samples, spec, p), spec,
            columns, p, [&](ChainRefineParams& q) { return refine_walker_chain(walker, samples, spec, q); });
      },
      py::arg("walker"), py::arg("samples"), py::arg("spec"), py::arg("start"),
      py::arg("criterion") = "mfpt_and_fall", py::arg("budget_nodes") = 0, py::arg("rounds") = 50,
      py::arg("growth") = 0.25, py::arg("tolerance") = 0.0, py::arg("solver") = "iterative",
      py::arg("threads") = 0, py::arg("unreachable") = "fall", py::arg("checkpoint") = py::none(),
      py::arg("checkpoint_interval") = 30.0, py::arg("log") = py::none(),
      "The walker's chain on the uniform mesh `spec`, refined where the MFPT from `start` is least well "
      "represented (criterion mfpt, fall or mfpt_and_fall; chain_refinement.hpp) up to budget_nodes nodes "
      "(0: 4x the uniform mesh's), re-simulating only new nodes' rows. unreachable = no_information: "
      "nodes no step ends in are dropped from every row's interpolation (unreachable_nodes.hpp). "
      "checkpoint: a file path (None: none): a refinement interrupted (Ctrl-C, after a round: "
      "KeyboardInterrupt) or killed resumes from it in a later call with the same inputs, to the same "
      "result; saved every checkpoint_interval seconds, deleted once the result is returned "
      "(refinement_checkpoint.hpp); log(message) is told when it resumes.");
  py::class_<MdpRefineRound>(m, "MdpRefineRound", "One round of refine_mdp.")
      .def_readonly("nodes", &MdpRefineRound::nodes)
      .def_readonly("leaves", &MdpRefineRound::leaves)
      .def_readonly("rows_simulated", &MdpRefineRound::rows_simulated)
      .def_readonly("rows_reweighted", &MdpRefineRound::rows_reweighted)
      .def_readonly("marked", &MdpRefineRound::marked)
      .def_readonly("splits", &MdpRefineRound::splits)
      .def_readonly("centre_steps", &MdpRefineRound::centre_steps)
      .def_readonly("solver_iterations", &MdpRefineRound::solver_iterations)
      .def_readonly("seconds", &MdpRefineRound::seconds);
  py::class_<RefinedMdp>(m, "RefinedMdp", "The compass gait's MDP on a refined mesh (refine_mdp).")
      .def_readonly("mesh", &RefinedMdp::mesh)
      .def_readonly("transitions", &RefinedMdp::transitions)
      .def_readonly("solution", &RefinedMdp::solution)
      .def_readonly("rounds", &RefinedMdp::rounds)
      .def_readonly("stopped", &RefinedMdp::stopped);
  m.def(
      "refine_mdp",
      [](const ModelParams& model, const ControlParams& control, const Terrain& terrain, const MeshSpec& spec,
         const ActionSet& actions, const SimulatorParams& simulator, const SolverParams& solver,
         const std::string& criterion, std::int64_t budget_nodes, int rounds, double growth, int threads,
         const std::vector<std::vector<double>>& starts, const py::object& checkpoint,
         double checkpoint_interval, const py::object& log) {
        MdpRefineParams p;
        p.criterion = enum_from_name<MdpRefineCriterion>(criterion);
        for (const std::vector<double>& x : starts) p.starts.push_back(point_of(x, spec.dims, "refine_mdp"));
        p.budget_nodes = budget_nodes;
        p.rounds = rounds;
        p.growth = growth;
        p.threads = threads;
        return run_refinement<MdpRefineCheckpoint>(
            checkpoint, checkpoint_interval, log,
            mdp_refinement_identity(model, control, terrain, simulator, spec, actions, solver, p), spec,
            actions.size(), p, [&](MdpRefineParams& q) {
              return refine_mdp(model, control, terrain, simulator, spec, actions, solver, q);
            });
      },
      py::arg("model"), py::arg("control"), py::arg("terrain"), py::arg("mesh"), py::arg("actions"),
      py::arg("simulator") = SimulatorParams{}, py::arg("solver") = SolverParams{},
      py::arg("criterion") = "policy_and_fall", py::arg("budget_nodes") = 0, py::arg("rounds") = 10,
      py::arg("growth") = 0.25, py::arg("threads") = 0,
      py::arg("starts") = std::vector<std::vector<double>>{}, py::arg("checkpoint") = py::none(),
      py::arg("checkpoint_interval") = 30.0, py::arg("log") = py::none(),
      "The MDP on the uniform mesh, solved, then refined where the corners of a box disagree on the greedy "
      "action or on falling (criterion policy, fall or policy_and_fall), or where the value's interpolation "
      "error weighted by the greedy policy's occupation from `starts` (mesh coordinates) is largest "
      "(criterion value; mdp_refinement.hpp), up to budget_nodes nodes (0: twice the uniform mesh's), "
      "re-simulating only the new nodes' rows. checkpoint: a file path (None: none): a refinement "
      "interrupted (Ctrl-C, after a round's solve: KeyboardInterrupt) or killed resumes from it in a "
      "later call with the same inputs, to the same result; saved every checkpoint_interval seconds, "
      "deleted once the result is returned (refinement_checkpoint.hpp); log(message) is told when it "
      "resumes.");
  m.def(
      "policy_occupation",
      [](const VariableMesh& mesh, const Transitions& T, const std::vector<std::int32_t>& policy,
         double gamma, const std::vector<std::vector<double>>& starts) {
        std::vector<WalkerPoint> points;
        for (const std::vector<double>& x : starts)
          points.push_back(point_of(x, mesh.dims(), "policy_occupation"));
        return to_numpy(policy_occupation(mesh, T, policy, gamma, points));
      },
      py::arg("mesh"), py::arg("transitions"), py::arg("policy"), py::arg("gamma"), py::arg("starts"),
      "The greedy policy's discounted occupation of each node from the starts (mdp_refinement.hpp).");
}

}  // namespace cgopt::python
