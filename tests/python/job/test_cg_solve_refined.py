"""cg_solve on a refined mesh ([mesh] refine, docs/variable_mesh.md): without rounds it is the
uniform run; refined, its tree reloads from the run folder, every row is simulated once, its numbers
are refine_walker_chain's on the same configuration and its policy is walked on the refined mesh;
configurations it cannot run are refused by name before anything is written; Ctrl-C saves the
refinement for the next run to resume, to the uninterrupted run's files."""

import csv
import json
import subprocess

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path, interrupt_refinement

BASE = """
[terrain]
type = stochastic
[stochastic]
model = slope
mean_slope_deg = 0
slope_sd_deg = 1.5
samples = 4
history_nodes = 2
objective = steps
[walks]
walks = 200
max_steps = 20000
[mesh]
x2_count = 8
x2_min = -0.75
x2_max = -0.2
dtheta1_count = 7
dtheta1_min = -2.4
dtheta1_max = -0.6
dtheta2_count = 7
dtheta2_min = 0
dtheta2_max = 2.8
{refine}
[action]
alpha_des_deg = 30
impulse = 2
[actions]
alpha_min_deg = 25
alpha_max_deg = 35
alpha_count = 3
[trial]
controller = {controller}
[initial]
x2 = -0.4916
dtheta1 = -1.0293
dtheta2 = 0.6516
[output]
dir = {dir}
"""
UNIFORM_NODES = 2 * 8 * 7 * 7


def run(args):
    return subprocess.run([cg_solve_path(), *args], capture_output=True, text=True)


def solve(tmp_path, name, refine="", controller="fixed"):
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(BASE.format(refine=refine, controller=controller, dir=tmp_path / name))
    r = run([str(cfg), "--threads", "2"])
    assert r.returncode == 0, r.stderr
    return cfg, tmp_path / name


def walks_steps(run_dir):
    with open(run_dir / "walks.csv") as f:
        return [int(row["steps_to_fall"]) for row in csv.DictReader(f)]


def test_without_rounds_the_refined_run_is_the_uniform_run(tmp_path):
    _, uniform = solve(tmp_path, "uniform")
    _, refined = solve(
        tmp_path, "refined", "refine = mfpt\nrefine_rounds = 0\nrefine_chain_solver = sparse_lu"
    )
    for name in ("mfpt.npy", "qsd.npy", "fall.npy"):
        np.testing.assert_array_equal(np.load(refined / name), np.load(uniform / name), err_msg=name)
    a, b = (json.loads((d / "mfpt.json").read_text()) for d in (uniform, refined))
    for report in (a, b):
        report.pop("seconds")
        report["fixed"].pop("policy_iterations", None)
    assert a == b
    assert walks_steps(refined) == walks_steps(uniform)
    assert np.load(refined / "mesh_splits.npy").shape == (0, 2)
    summary = json.loads((refined / "summary.json").read_text())
    assert summary["refine"]["nodes"] == UNIFORM_NODES and summary["refine"]["stopped"] == "rounds"
    assert "transitions" not in summary and not (refined / "transitions.trn").exists()


@pytest.fixture(scope="module")
def refined_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("refined")
    return solve(tmp, "run", f"refine = mfpt_and_fall\nrefine_budget_nodes = {3 * UNIFORM_NODES}")


def reload_tree(cfg, run_dir):
    c = cgopt.Config.load(str(cfg))
    spec = cgopt.stochastic_mesh(c.mesh, c.stochastic.history_nodes)
    return c, cgopt.VariableMesh.from_splits(spec, np.load(run_dir / "mesh_splits.npy"))


def test_the_tree_reloads_from_the_run_folder_and_every_row_is_simulated_once(refined_run):
    cfg, run_dir = refined_run
    c, tree = reload_tree(cfg, run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    ref = summary["refine"]
    assert UNIFORM_NODES < tree.num_nodes == ref["nodes"] <= 3 * UNIFORM_NODES
    assert ref["stopped"] == "budget" and tree.num_leaves == ref["leaves"]
    np.testing.assert_array_equal(tree.node_points(), np.load(run_dir / "mesh_nodes.npy"))
    mfpt = np.load(run_dir / "mfpt.npy")
    assert mfpt.shape == (tree.num_nodes,) and np.load(run_dir / "qsd.npy").shape == mfpt.shape
    # Each round steps only the rows of the nodes it added; the rest are re-weighted.
    K = c.stochastic.samples
    rounds = ref["rounds"]
    assert rounds[0]["rows_simulated"] == UNIFORM_NODES * K and rounds[0]["rows_reweighted"] == 0
    for before, now in zip(rounds, rounds[1:]):
        assert now["rows_simulated"] == (now["nodes"] - before["nodes"]) * K
        assert now["rows_reweighted"] == before["nodes"] * K
    assert ref["rows_simulated"] == ref["rows"] == tree.num_nodes * K
    # The MFPT at [initial] is mfpt.npy interpolated on the reloaded tree.
    nodes, weights = tree.interpolate([cgopt.history_coordinate(c.stochastic, 0.0), -0.4916, -1.0293, 0.6516])
    report = json.loads((run_dir / "mfpt.json").read_text())
    assert report["fixed"]["mfpt_start"] == pytest.approx(float(np.dot(weights, mfpt[nodes])), rel=1e-12)
    assert summary["walks"]["mfpt_predicted"] == report["fixed"]["mfpt_start"] == rounds[-1]["mfpt_start"]


def test_the_refined_run_is_refine_walker_chain_on_its_configuration(refined_run):
    cfg, run_dir = refined_run
    c, tree = reload_tree(cfg, run_dir)
    walker = cgopt.CompassGaitOnStochasticTerrain(
        c.model,
        c.control,
        c.stochastic,
        cgopt.ActionSet([c.action.alpha_des], [c.action.impulse]),
        c.simulator,
    )
    start = [cgopt.history_coordinate(c.stochastic, 0.0), c.initial.x2, c.initial.dtheta1, c.initial.dtheta2]
    chain = cgopt.refine_walker_chain(
        walker,
        cgopt.terrain_samples(c.stochastic),
        cgopt.stochastic_mesh(c.mesh, c.stochastic.history_nodes),
        start,
        criterion="mfpt_and_fall",
        budget_nodes=3 * UNIFORM_NODES,
        threads=2,
    )
    np.testing.assert_array_equal(chain.mesh.splits(), tree.splits())
    np.testing.assert_array_equal(chain.analysis.m, np.load(run_dir / "mfpt.npy"))
    assert chain.mfpt_start == json.loads((run_dir / "mfpt.json").read_text())["fixed"]["mfpt_start"]


def test_a_refined_policy_is_walked_on_its_refined_mesh(tmp_path):
    cfg, run_dir = solve(
        tmp_path, "policy", f"refine = mfpt\nrefine_budget_nodes = {2 * UNIFORM_NODES}", "policy_nearest"
    )
    c, tree = reload_tree(cfg, run_dir)
    policy = np.load(run_dir / "policy.npy")
    assert policy.shape == (tree.num_nodes,) and set(policy.tolist()) <= {0, 1, 2}
    assert not (run_dir / "value.npy").exists()
    report = json.loads((run_dir / "mfpt.json").read_text())
    assert report["objective"] == "steps" and report["actions"] == 3

    def walks(refined):
        return cgopt.run_stochastic_walks(
            c.model,
            c.control,
            c.stochastic,
            c.initial,
            mesh=c.mesh,
            actions=c.actions,
            policy=policy.tolist(),
            params=c.walks,
            simulator=c.simulator,
            refined=refined,
        )

    np.testing.assert_array_equal(walks(tree)["steps_to_fall"], walks_steps(run_dir))
    # A tree of another mesh (one history node instead of two) is refused by name.
    with pytest.raises(ValueError, match="refined mesh is of"):
        walks(cgopt.VariableMesh(cgopt.stochastic_mesh(c.mesh, 1)))


@pytest.mark.parametrize(
    "refine, controller, message",
    [
        ("refine = finest", "fixed", "allowed: none, mfpt, fall, mfpt_and_fall"),
        ("refine = mfpt\nrefine_budget_nodes = 100", "fixed", "below the 784 nodes"),
        ("refine = mfpt\nrefine_growth = 0", "fixed", "refine_growth"),
        ("refine = fall\nrefine_unreachable = ignore", "fixed", "fall, no_information"),
        ("refine = mfpt\nrefine_starts = 3", "fixed", "a chain's objective is the MFPT from [initial]"),
    ],
)
def test_refined_configuration_errors_name_the_problem_and_write_nothing(
    tmp_path, refine, controller, message
):
    cfg = tmp_path / "bad.ini"
    cfg.write_text(BASE.format(refine=refine, controller=controller, dir=tmp_path / "run"))
    r = run([str(cfg)])
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "bad.ini" in r.stderr
    assert not (tmp_path / "run").exists()


def test_what_cannot_be_refined_is_refused_by_name(tmp_path):
    distance = BASE.format(refine="refine = mfpt", controller="policy_nearest", dir=tmp_path / "run")
    deterministic = distance.replace("type = stochastic", "type = flat").split("[stochastic]")[0] + (
        "[mesh]\nrefine = mfpt\n[output]\ndir = " + str(tmp_path / "run") + "\n"
    )
    wheel = (
        "[model]\nwalker = rimless_wheel\n[terrain]\ntype = preset\npreset = mild_bumps\n[trial]\ncontroller = fixed\n"
        "[mesh]\nrefine = mfpt\n"
    )
    outside = BASE.format(refine="refine = mfpt", controller="fixed", dir=tmp_path / "run")
    cases = [
        (distance.replace("objective = steps", "objective = distance"), "set [stochastic] objective = steps"),
        (outside.replace("dtheta2 = 0.6516", "dtheta2 = 3.5"), "[initial] lies outside the mesh"),
        (deterministic, "a deterministic terrain's MDP is refined by policy, fall, policy_and_fall or value"),
        (
            wheel + f"[output]\ndir = {tmp_path / 'run'}\n",
            "stochastic or slope (on this terrain it is an MDP",
        ),
    ]
    for i, (text, message) in enumerate(cases):
        cfg = tmp_path / f"bad{i}.ini"
        cfg.write_text(text)
        r = run([str(cfg)])
        assert r.returncode == 2 and message in r.stderr, (i, r.stderr)
        assert not (tmp_path / "run").exists()


def test_the_resolved_configuration_reproduces_the_refined_run(refined_run, tmp_path):
    cfg, run_dir = refined_run
    resolved = (run_dir / "config.resolved.ini").read_text()
    assert "refine = mfpt_and_fall" in resolved and f"refine_budget_nodes = {3 * UNIFORM_NODES}" in resolved
    (tmp_path / "resolved.ini").write_text(resolved.replace(str(run_dir), str(tmp_path / "again")))
    r = run([str(tmp_path / "resolved.ini"), "--threads", "2"])
    assert r.returncode == 0, r.stderr
    for name in ("mesh_splits.npy", "mfpt.npy", "qsd.npy"):
        np.testing.assert_array_equal(
            np.load(tmp_path / "again" / name), np.load(run_dir / name), err_msg=name
        )
    assert walks_steps(tmp_path / "again") == walks_steps(run_dir)


def test_the_leaf_figure_tiles_its_slice_and_plot_run_draws_it(refined_run, tmp_path):
    from matplotlib.collections import PatchCollection

    from cgopt import plots, run_folder

    cfg, run_dir = refined_run
    _, tree = reload_tree(cfg, run_dir)
    spec = tree.spec
    # A slice is tiled by the leaves it cuts, each drawn once: off every box face, and on the face
    # between two history cells (where run_folder's slice through [initial] lies for an odd
    # number of history nodes), where a point belongs to the upper box alone.
    for at in ([0.3, -0.47, -1.13, 0.71], [1.0, -0.47, -1.13, 0.71]):
        fig = plots.plot_leaf_boxes(tree, at, qsd=np.load(run_dir / "qsd.npy"))
        (boxes,) = [c for c in fig.axes[0].collections if isinstance(c, PatchCollection)]
        rects = [p.get_extents() for p in boxes.get_paths()]
        area = sum(r.width * r.height for r in rects)
        assert area == pytest.approx((spec.max[1] - spec.min[1]) * (spec.max[2] - spec.min[2]), rel=1e-9), at
        assert max(boxes.get_array()) > 0  # the slice crosses refined boxes
    written = run_folder.main([str(run_dir), "--out", str(tmp_path)])
    assert written == 0 and (tmp_path / "mesh_leaves.png").exists() and (tmp_path / "walks.png").exists()
    assert not (tmp_path / "qsd.png").exists()  # the uniform QSD image needs the uniform mesh


WHEEL = """
[model]
walker = rimless_wheel
[rimless_wheel]
omega_count = {count}
[terrain]
type = stochastic
[stochastic]
model = slope
mean_slope_deg = -8
slope_sd_deg = 3
samples = 32
[walks]
walks = 200
[trial]
controller = fixed
[initial]
omega = 1.4456
[mesh]
{refine}
[output]
dir = {dir}
"""


def test_the_rimless_wheels_refined_chain_reaches_the_fine_uniform_chains_mfpt(tmp_path):
    def wheel(name, count, refine=""):
        cfg = tmp_path / f"{name}.ini"
        cfg.write_text(WHEEL.format(count=count, refine=refine, dir=tmp_path / name))
        r = run([str(cfg), "--threads", "2"])
        assert r.returncode == 0, r.stderr
        return json.loads((tmp_path / name / "mfpt.json").read_text())["fixed"]["mfpt_start"]

    coarse = wheel("coarse", 101)
    assert wheel("rounds0", 101, "refine = mfpt\nrefine_rounds = 0") == pytest.approx(coarse, rel=1e-12)
    for name in ("mfpt.npy", "qsd.npy", "fall.npy"):
        np.testing.assert_array_equal(
            np.load(tmp_path / "rounds0" / name), np.load(tmp_path / "coarse" / name)
        )
    # From 101 nodes to 400 the refined chain meets the uniform chain of 10 001 nodes (0.07 % apart,
    # measured), where the uniform 101 is 1.8 % short.
    fine = wheel("fine", 10001)
    refined = wheel("refined", 101, "refine = mfpt_and_fall\nrefine_budget_nodes = 400")
    assert abs(refined / fine - 1) < 0.005 < abs(coarse / fine - 1)
    assert json.loads((tmp_path / "refined" / "summary.json").read_text())["refine"]["nodes"] == 400
    from cgopt import run_folder

    assert run_folder.main([str(tmp_path / "refined")]) == 0
    assert (tmp_path / "refined" / "mesh_leaves.png").exists()  # the 1-D tree's leaf intervals


def test_a_refined_wheel_on_a_constant_slope_and_with_a_policy_walks_on_its_tree(tmp_path):
    # A constant slope (one sample of SD 0) and a three-push policy: chains whose MFPT needs the
    # job's fallbacks (the sparse LU, nodes that never fall). The walks look the policy up on the tree.
    # Both runs' walks stop at 2000 steps (on the constant slope the wheel never falls: every walk is
    # censored there, at max_steps).
    text = WHEEL.format(
        count=101, refine="refine = mfpt_and_fall\nrefine_budget_nodes = 300", dir=tmp_path / "slope"
    ).replace("walks = 200\n", "walks = 200\nmax_steps = 2000\n")
    slope = text.replace("type = stochastic", "type = slope\nslope_deg = -8").replace(
        "[stochastic]\nmodel = slope\nmean_slope_deg = -8\nslope_sd_deg = 3\nsamples = 32\n", ""
    )
    (tmp_path / "slope.ini").write_text(slope)
    r = run([str(tmp_path / "slope.ini"), "--threads", "2"])
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "slope" / "summary.json").read_text())["refine"]["nodes"] > 101
    pushes = text.replace("omega_count = 101", "omega_count = 101\npush_max = 0.5\npush_count = 3").replace(
        "controller = fixed", "controller = policy_nearest"
    )
    pushes = pushes.replace("samples = 32\n", "samples = 32\nobjective = steps\n")
    pushes = pushes.replace(str(tmp_path / "slope"), str(tmp_path / "pushes"))
    (tmp_path / "pushes.ini").write_text(pushes)
    r = run([str(tmp_path / "pushes.ini"), "--threads", "2"])
    assert r.returncode == 0, r.stderr
    run_dir = tmp_path / "pushes"
    c = cgopt.Config.load(str(tmp_path / "pushes.ini"))
    params = cgopt.RimlessWheelParams()
    params.push_max, params.push_count = 0.5, 3
    wheel = cgopt.RimlessWheel(params)
    tree = cgopt.VariableMesh.from_splits(
        cgopt.MeshSpec.line(101, 0.0, 4.0), np.load(run_dir / "mesh_splits.npy")
    )
    policy = np.load(run_dir / "policy.npy")
    assert policy.shape == (tree.num_nodes,)

    def walks(policy):
        line = cgopt.MeshSpec.line(101, 0.0, 4.0)
        w = cgopt.run_walker_walks(
            wheel, c.stochastic, [1.4456], mesh=line, policy=list(policy), params=c.walks, refined=tree
        )
        return w["steps_to_fall"].tolist()

    assert walks(policy) == walks_steps(run_dir)
    # The tree's own nodes are consulted: no push at the nodes the refinement added changes the walks.
    assert walks([0 if k >= 101 else a for k, a in enumerate(policy)]) != walks(policy)


@pytest.mark.slow
def test_ctrl_c_saves_the_chain_refinement_and_the_next_run_resumes_it_bit_for_bit(tmp_path):
    # Rounds enough for a second of refinement after the first: Ctrl-C, sent once the first round
    # is reported, stops it after the round in progress, which is saved with every stepped row.
    keys = "refine = mfpt_and_fall\nrefine_rounds = 30\nrefine_growth = 0.05\nrefine_budget_nodes = 20000"
    cfg = tmp_path / "sigint.ini"
    cfg.write_text(BASE.format(refine=keys, controller="fixed", dir=tmp_path / "sigint"))
    run_dir = tmp_path / "sigint"
    _, finished = interrupt_refinement(cfg)
    assert sorted(f.name for f in run_dir.iterdir()) == ["config.resolved.ini", "refine.partial", "run.lock"]
    r = run([str(cfg), "--threads", "2"])
    assert r.returncode == 0, r.stderr
    assert f"resuming from {run_dir / 'refine.partial'}: {finished} rounds done" in r.stderr
    assert not (run_dir / "refine.partial").exists()
    # The resumed run's files are the uninterrupted run's (the rounds' seconds aside).
    _, whole = solve(tmp_path, "whole", keys)
    for name in ("mesh_splits.npy", "mesh_nodes.npy", "mfpt.npy", "qsd.npy", "fall.npy", "walks.csv"):
        assert (run_dir / name).read_bytes() == (whole / name).read_bytes(), name
    resumed, uninterrupted = (
        json.loads((d / "summary.json").read_text())["refine"] for d in (run_dir, whole)
    )
    for record in (resumed, uninterrupted):
        del record["seconds"]
        for r in record["rounds"]:
            del r["seconds"]
    assert resumed == uninterrupted and len(resumed["rounds"]) > finished + 1
