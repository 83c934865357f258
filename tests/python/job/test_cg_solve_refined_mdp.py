"""cg_solve on a refined mesh for a deterministic terrain ([mesh] refine = policy | fall |
policy_and_fall, docs/variable_mesh.md): without rounds it is the uniform run, file for file; refined,
its tree reloads from the run folder, every row is simulated once, its value and policy are
refine_mdp's on the same configuration and its trial is the refined policy table's; what it cannot
run is refused by name before anything is written, Ctrl-C saves the refinement (and nothing else)
for the next run to resume, and a run folder reused by another kind of run keeps none of its files."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path, interrupt_refinement
from small_job import SMALL_REFINED_MDP

BASE = SMALL_REFINED_MDP
UNIFORM_NODES = 12 * 6 * 5 * 5
ACTIONS = 3


def write_config(tmp_path, name, refine="", controller="policy_barycentric", start=""):
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(BASE.format(refine=refine, controller=controller, start=start, dir=tmp_path / name))
    return cfg


def solve(tmp_path, name, refine="", controller="policy_barycentric", start=""):
    cfg = write_config(tmp_path, name, refine, controller, start)
    r = subprocess.run([cg_solve_path(), str(cfg), "--threads", "2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return cfg, tmp_path / name


def refine_mdp_of(c, **refinement):
    """cgopt.refine_mdp of the configuration `c`'s problem (on 2 threads) with these parameters."""
    return cgopt.refine_mdp(
        c.model,
        c.control,
        c.terrain(),
        c.mesh,
        c.actions,
        simulator=c.simulator,
        solver=c.solver,
        threads=2,
        **refinement,
    )


def test_without_rounds_the_refined_run_is_the_uniform_run(tmp_path):
    _, uniform = solve(tmp_path, "uniform")
    _, refined = solve(tmp_path, "refined", "refine = policy_and_fall\nrefine_rounds = 0")
    for name in ("value.npy", "policy.npy", "walking.npy", "residuals.npy"):
        np.testing.assert_array_equal(np.load(refined / name), np.load(uniform / name), err_msg=name)
    assert (refined / "steps.csv").read_text() == (uniform / "steps.csv").read_text()
    assert np.load(refined / "mesh_splits.npy").shape == (0, 2)
    summary = json.loads((refined / "summary.json").read_text())
    assert summary["refine"]["nodes"] == UNIFORM_NODES and summary["refine"]["stopped"] == "rounds"
    assert summary["refine"]["rows_simulated"] == UNIFORM_NODES * ACTIONS
    assert "transitions" not in summary and not (refined / "transitions.trn").exists()


@pytest.fixture(scope="module")
def refined_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("refined_mdp")
    keys = f"refine = policy_and_fall\nrefine_budget_nodes = {3 * UNIFORM_NODES}\nrefine_rounds = 6\nrefine_growth = 0.3"
    return solve(tmp, "run", keys)


def test_the_refined_run_is_refine_mdp_and_walks_its_tree(refined_run):
    cfg, run_dir = refined_run
    c = cgopt.Config.load(str(cfg))
    tree = cgopt.VariableMesh.from_splits(c.mesh, np.load(run_dir / "mesh_splits.npy"))
    summary = json.loads((run_dir / "summary.json").read_text())
    ref = summary["refine"]
    assert UNIFORM_NODES < tree.num_nodes == ref["nodes"] <= ref["budget_nodes"] == 3 * UNIFORM_NODES
    assert ref["stopped"] == "budget" and tree.num_leaves == ref["leaves"]
    np.testing.assert_array_equal(tree.node_points(), np.load(run_dir / "mesh_nodes.npy"))
    # Each round steps only the rows of the nodes it added; the rest are re-weighted.
    rounds = ref["rounds"]
    assert rounds[0]["rows_simulated"] == UNIFORM_NODES * ACTIONS and rounds[0]["rows_reweighted"] == 0
    for a, b in zip(rounds, rounds[1:]):
        assert b["rows_simulated"] == (b["nodes"] - a["nodes"]) * ACTIONS
        assert b["rows_reweighted"] == a["nodes"] * ACTIONS
    assert ref["rows_simulated"] == ref["rows"] == tree.num_nodes * ACTIONS
    assert all(x["centre_steps"] == 0 for x in rounds)  # policy_and_fall steps no centres
    # The same refinement from Python: the same value and policy, node for node.
    r = refine_mdp_of(c, criterion="policy_and_fall", budget_nodes=3 * UNIFORM_NODES, rounds=6, growth=0.3)
    np.testing.assert_array_equal(np.load(run_dir / "value.npy"), r.solution.value)
    np.testing.assert_array_equal(np.load(run_dir / "policy.npy"), r.solution.policy)
    assert np.load(run_dir / "walking.npy").shape == (tree.num_nodes,)
    # The trial is the refined table's barycentric controller from [initial].
    terrain = c.terrain()
    table = cgopt.PolicyTable(
        c.mesh, c.actions, r.solution.policy, r.solution.value, c.solver.gamma, refined=tree
    )
    sim = cgopt.StepSimulator(c.model, c.control, terrain, c.simulator)
    trial = cgopt.run_trial(
        sim,
        cgopt.WalkerState.from_mesh(c.model, terrain, *c.initial.as_array()),
        cgopt.policy_controller(c.model, terrain, table, "policy_barycentric"),
        c.trial,
    )
    assert summary["trial"]["steps"] == trial.successful_steps > 0
    assert summary["trial"]["time"] == pytest.approx(trial.time, abs=1e-9)
    # The ledger's prediction from [initial], on the tree: for the distance-optimal policy its
    # discounted distance is the value interpolated there.
    nodes, w = tree.interpolate(c.initial.as_array())
    prediction = summary["prediction"]
    assert prediction["discounted_distance"] == pytest.approx(np.dot(w, r.solution.value[nodes]), rel=1e-5)
    assert prediction["discounted_positive_work"] > 0 and prediction["stepped_nodes"] > 0


def test_a_refined_run_starts_from_its_trees_best_node_and_replays(tmp_path):
    _, run_dir = solve(
        tmp_path,
        "best",
        f"refine = policy\nrefine_budget_nodes = {2 * UNIFORM_NODES}",
        start="start = best_node",
    )
    summary = json.loads((run_dir / "summary.json").read_text())
    node = summary["trial"]["start_node"]
    assert node == int(np.argmax(np.load(run_dir / "value.npy")))
    run = cgopt.load_run(run_dir)
    trial = cgopt.run_folder.replay_trial(run)  # from mesh_nodes.npy's node
    assert trial.successful_steps == summary["trial"]["steps"]
    written = cgopt.plot_run(run)
    assert run_dir / "mesh_leaves.png" in written and not (run_dir / "value_slice.png").exists()


def test_the_value_criterion_weighs_the_occupation_from_refine_starts_places_along_x1(tmp_path):
    # refine_starts = 3: [initial] put down at X1m = 0, P/3 and 2P/3; the refinement is refine_mdp's
    # from those three starts, bit for bit, and not the one from [initial] alone.
    keys = (
        f"refine = value\nrefine_budget_nodes = {2 * UNIFORM_NODES}\nrefine_rounds = 10\nrefine_growth = 0.25"
    )
    cfg, run_dir = solve(tmp_path, "three", keys + "\nrefine_starts = 3")
    c = cgopt.Config.load(str(cfg))
    period = c.mesh.max[0] - c.mesh.min[0]
    starts = [
        [c.initial.x1 + k * period / 3, c.initial.x2, c.initial.dtheta1, c.initial.dtheta2] for k in range(3)
    ]
    refined = {
        n: refine_mdp_of(
            c, criterion="value", budget_nodes=2 * UNIFORM_NODES, rounds=10, growth=0.25, starts=starts[:n]
        )
        for n in (1, 3)
    }
    splits = np.load(run_dir / "mesh_splits.npy")
    np.testing.assert_array_equal(np.load(run_dir / "value.npy"), refined[3].solution.value)
    np.testing.assert_array_equal(splits, refined[3].mesh.splits())
    assert refined[1].mesh.splits().tolist() != splits.tolist()
    assert "refine_starts = 3" in (run_dir / "config.resolved.ini").read_text()


@pytest.mark.parametrize(
    "refine, controller, match",
    [
        ("refine = mfpt", "policy_barycentric", "policy, fall, policy_and_fall or value"),
        ("refine = policy", "fixed", "serves a policy"),
        ("refine = policy\nrefine_starts = 3", "policy_barycentric", "only refine = value weighs"),
        ("refine = fall\nrefine_tolerance = 0.01", "policy_barycentric", "stochastic chain's"),
        ("refine = fall\nrefine_budget_nodes = 100", "policy_barycentric", "below the 1800 nodes"),
    ],
)
def test_what_a_refined_mdp_cannot_run_is_refused_before_anything_is_written(
    tmp_path, refine, controller, match
):
    cfg = write_config(tmp_path, "bad", refine, controller)
    r = subprocess.run([cg_solve_path(), str(cfg)], capture_output=True, text=True)
    assert r.returncode != 0 and match in r.stderr, r.stderr
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_ctrl_c_saves_the_refinement_and_the_next_run_resumes_it_bit_for_bit(tmp_path):
    # Rounds enough for most of a second of refinement after the first (17 rounds to the budget):
    # Ctrl-C, sent once the first round is reported, stops it at the end of the round in progress,
    # which is saved with every stepped row.
    rounds = 60
    keys = f"refine = value\nrefine_budget_nodes = {4 * UNIFORM_NODES}\nrefine_rounds = {rounds}"
    cfg = write_config(tmp_path, "sigint", keys + "\nrefine_growth = 0.1")
    run_dir = tmp_path / "sigint"
    err, finished = interrupt_refinement(cfg)
    done = [x for x in err.splitlines() if x.startswith("refine: ") and " nodes, " in x]
    assert 1 <= len(done) < rounds, err
    outputs = ("value.npy", "policy.npy", "walking.npy", "mesh_splits.npy", "steps.csv", "summary.json")
    assert not [n for n in outputs if (run_dir / n).exists()] and (run_dir / "refine.partial").exists()
    # Under another configuration (another growth) the checkpoint is not used.
    other = write_config(tmp_path, "other", keys + "\nrefine_growth = 0.2")
    (tmp_path / "other").mkdir()
    shutil.copy(run_dir / "refine.partial", tmp_path / "other" / "refine.partial")
    r = subprocess.run([cg_solve_path(), str(other), "--threads", "2"], capture_output=True, text=True)
    assert r.returncode == 0 and "refine.partial is of another configuration: not used" in r.stderr, r.stderr
    # The next run resumes in the round it stopped in, steps nothing again, and ends where an
    # uninterrupted refinement does.
    r = subprocess.run([cg_solve_path(), str(cfg), "--threads", "2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert finished == len(done) - 1  # the round it stopped in is reported, and saved in progress
    assert f"resuming from {run_dir / 'refine.partial'}: {finished} rounds done" in r.stderr
    assert not (run_dir / "refine.partial").exists()
    cfg_whole = write_config(tmp_path, "whole", keys + "\nrefine_growth = 0.1")
    r = subprocess.run([cg_solve_path(), str(cfg_whole), "--threads", "2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for name in ("mesh_splits.npy", "value.npy", "policy.npy", "walking.npy"):
        np.testing.assert_array_equal(
            np.load(run_dir / name), np.load(tmp_path / "whole" / name), err_msg=name
        )
    assert (run_dir / "steps.csv").read_text() == (tmp_path / "whole" / "steps.csv").read_text()
    resumed, whole = (
        json.loads((d / "summary.json").read_text())["refine"] for d in (run_dir, tmp_path / "whole")
    )
    assert resumed["rows_simulated"] == whole["rows_simulated"] == whole["rows"]
    assert finished < len(whole["rounds"]) - 1  # it stopped with rounds left to step, not in the last
    for a, b in zip(resumed["rounds"], whole["rounds"], strict=True):
        assert {k: v for k, v in a.items() if k != "seconds"} == {
            k: v for k, v in b.items() if k != "seconds"
        }


def test_a_refinement_checkpoint_of_another_configuration_is_not_used(tmp_path):
    keys = f"refine = policy\nrefine_budget_nodes = {2 * UNIFORM_NODES}"
    cfg = write_config(tmp_path, "run", keys)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "refine.partial").write_bytes(b"CGOPTRFN" + bytes(64))
    r = subprocess.run([cg_solve_path(), str(cfg)], capture_output=True, text=True)
    assert r.returncode == 0 and "refine.partial is damaged" in r.stderr and "starting afresh" in r.stderr
    assert not (run_dir / "refine.partial").exists()


@pytest.mark.slow
def test_a_reused_run_folder_keeps_no_other_kinds_files(tmp_path):
    chain = {"mfpt.npy", "qsd.npy", "fall.npy", "mfpt.json", "walks.csv"}
    mdp = {"value.npy", "policy.npy", "walking.npy", "residuals.npy", "steps.csv"}
    tree = {"mesh_splits.npy", "mesh_nodes.npy"}
    run_dir = tmp_path / "run"
    # The stochastic chain on the same (3-D) mesh: slopes, a few walks.
    stochastic = (
        BASE.format(refine="", controller="policy_nearest", start="", dir=run_dir)
        .replace(
            "preset = rough\nscale = 0.25", "type = stochastic\n[stochastic]\nslope_sd_deg = 1\nsamples = 3"
        )
        .replace("x1_count = 12\n", "")
        .replace("[trial]", "[walks]\nwalks = 10\nmax_steps = 50\n[trial]")
    )
    # The refined kinds refine for one round: a tree, with its files.
    kinds = {
        "chain": (stochastic, chain | {"policy.npy", "value.npy"}),
        "refined_chain": (
            stochastic.replace("[actions]", "refine = mfpt\nrefine_rounds = 1\n[actions]").replace(
                "[stochastic]", "[stochastic]\nobjective = steps"
            ),
            chain | tree | {"policy.npy"},
        ),
        "refined_mdp": (
            BASE.format(
                refine="refine = policy\nrefine_rounds = 1",
                controller="policy_barycentric",
                start="",
                dir=run_dir,
            ),
            mdp | tree,
        ),
        "mdp": (BASE.format(refine="", controller="policy_barycentric", start="", dir=run_dir), mdp),
    }
    # Each kind after each other kind.
    order = ("chain", "refined_mdp", "chain", "mdp", "refined_mdp", "mdp", "refined_chain", "refined_mdp")
    previous = None
    for kind in order + ("refined_chain", "chain", "refined_chain", "mdp", "chain"):
        text, files = kinds[kind]
        cfg = tmp_path / f"{kind}.ini"
        cfg.write_text(text)
        r = subprocess.run([cg_solve_path(), str(cfg), "--threads", "2"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        outputs = {f.name for f in run_dir.iterdir()} & (chain | mdp | tree)
        assert outputs == files, kind
        if {kind, previous} == {"chain", "refined_chain"}:  # its figures are of its own mesh
            assert cgopt.run_folder.main([str(run_dir)]) == 0
        previous = kind
    # A trial alone (a fixed controller's --stage simulate: no solve) keeps nothing but its own.
    fixed = (
        BASE.format(refine="", controller="fixed", start="", dir=run_dir) + "[action]\nalpha_des_deg = 30\n"
    )
    (tmp_path / "fixed.ini").write_text(fixed)
    r = subprocess.run(
        [cg_solve_path(), str(tmp_path / "fixed.ini"), "--stage", "simulate"], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert {f.name for f in run_dir.iterdir()} & (chain | mdp | tree) == {"steps.csv"}
