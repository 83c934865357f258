"""cg_solve on stochastic terrain ([terrain] type = stochastic): the run folder's files, the same
policy, MFPT and walks as cgopt.metastability on the same configuration, and errors that name the
problem (docs/metastability.md)."""

import csv
import json
import subprocess

import numpy as np
import pytest

import cgopt
from cgopt import metastability as ms
from conftest import cg_solve_path

STOCHASTIC = """
[terrain]
type = stochastic
[stochastic]
model = step_height
height_sd = 0.01
samples = 6
objective = {objective}
[walks]
walks = 300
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
[actions]
alpha_min_deg = 25
alpha_max_deg = 35
alpha_count = 3
[trial]
controller = policy_nearest
[initial]
x2 = -0.4916
dtheta1 = -1.0293
dtheta2 = 0.6516
[output]
dir = {dir}
"""


def run(args):
    return subprocess.run([cg_solve_path(), *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def steps_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("stochastic")
    cfg = tmp / "stochastic.ini"
    cfg.write_text(STOCHASTIC.format(objective="steps", dir=tmp / "run"))
    r = run([str(cfg)])
    assert r.returncode == 0, r.stderr
    return cfg, tmp / "run", r


def test_the_run_folder_holds_the_policy_its_mfpt_and_the_walks(steps_run):
    cfg, run_dir, r = steps_run
    names = {p.name for p in run_dir.iterdir()}
    assert {
        "transitions.trn",
        "value.npy",
        "policy.npy",
        "mfpt.npy",
        "qsd.npy",
        "fall.npy",
        "mfpt.json",
        "walks.csv",
        "summary.json",
        "config.resolved.ini",
    } <= names
    assert not any(n.endswith((".tmp", ".partial")) for n in names)
    report = json.loads((run_dir / "mfpt.json").read_text())
    assert report["nodes"] == 8 * 7 * 7 and report["actions"] == 3 and report["samples"] == 6
    for name in ("distance", "steps"):
        a = report[name]
        # 1 / (1 - lambda2) and qsd . m are the same number, computed two ways.
        assert a["mfpt_eigen"] == pytest.approx(a["mfpt_qsd_linear"], rel=1e-9)
        assert 0 < a["lambda3"] < a["lambda2"] < 1 and a["spectrum_residual"] < 1e-10
    # The MFPT-optimal policy is at least as good as the distance-optimal one where the walks start.
    assert report["steps"]["mfpt_start"] >= report["distance"]["mfpt_start"] * (1 - 1e-9)
    qsd = np.load(run_dir / "qsd.npy")
    assert qsd.min() >= 0 and qsd.sum() == pytest.approx(1.0)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["mfpt"]["steps"] == report["steps"]
    assert (
        summary["walks"]["walks"] == 300
        and summary["walks"]["mfpt_predicted"] == report["steps"]["mfpt_start"]
    )
    with open(run_dir / "walks.csv") as f:
        rows = list(csv.DictReader(f))
    steps = np.array([int(row["steps_to_fall"]) for row in rows])
    assert len(rows) == 300 and steps.min() >= 1
    assert summary["walks"]["mean_steps_to_fall"] == pytest.approx(steps.mean(), rel=1e-12)
    assert {row["end"] for row in rows} <= set(cgopt.STEP_FAILURES) | {"left_mesh", "censored"}
    late = summary["walks"]["after_mixing"]
    assert late["skip"] >= 1 and late["walks"] == int(np.sum(steps > late["skip"]))
    assert late["mean_further_steps"] == pytest.approx(np.mean(steps[steps > late["skip"]] - late["skip"]))
    assert late["mfpt_eigen_predicted"] == report["steps"]["mfpt_eigen"]
    assert "the chain predicts" in r.stderr


def test_walks_after_mixing_count_their_further_steps():
    walks = {
        "steps_to_fall": [1, 2, 5, 10],
        "distance": [0.4, 0.8, 2.0, 4.0],
        "time": [1, 2, 5, 10],
        "end": [1, 1, 1, cgopt.WALK_CENSORED],
    }
    s = ms.summarise_walks(walks)
    assert (s.mean, s.walks, s.censored, s.speed) == (4.5, 4, 1, pytest.approx(0.4))
    late = ms.summarise_walks(walks, skip=3)
    assert (late.mean, late.walks, late.censored) == (4.5, 2, 1)  # (5 - 3 + 10 - 3) / 2
    assert late.half_width == pytest.approx(1.959963984540054 * np.std([2, 7], ddof=1) / np.sqrt(2))


def test_cg_solve_and_python_agree_on_the_same_configuration(steps_run):
    cfg, run_dir, _ = steps_run
    c = cgopt.Config.load(str(cfg))
    st = cgopt.build_stochastic_transitions(c.model, c.control, c.stochastic, c.mesh, c.actions, c.simulator)
    mdp = ms.stochastic_mdp(st)
    dist = ms.solve_policy(mdp, "distance", gamma=c.solver.gamma)
    best = ms.solve_policy(mdp, "steps", gamma=cgopt._core.STEPS_DISCOUNT, initial=dist.policy)
    policy = np.load(run_dir / "policy.npy")
    np.testing.assert_array_equal(policy, best.policy)
    np.testing.assert_array_equal(np.load(run_dir / "value.npy"), best.value)
    Q = ms.policy_chain(mdp, policy)
    np.testing.assert_array_equal(np.load(run_dir / "mfpt.npy"), ms.mfpt_per_state(Q))
    # And independently of the C++ numerics: numpy's dense solve and eigenvalues of the same chain.
    dense = Q.toarray()
    m = np.linalg.solve(np.eye(len(dense)) - dense, np.ones(len(dense)))
    np.testing.assert_allclose(np.load(run_dir / "mfpt.npy"), m, rtol=1e-9)
    report = json.loads((run_dir / "mfpt.json").read_text())["steps"]
    assert report["lambda2"] == pytest.approx(np.max(np.linalg.eigvals(dense).real), rel=1e-10)
    # The walks: the same seed, policy and start give the same walks.
    w = cgopt.run_stochastic_walks(
        c.model,
        c.control,
        c.stochastic,
        c.initial,
        mesh=c.mesh,
        actions=c.actions,
        policy=policy.tolist(),
        params=c.walks,
        simulator=c.simulator,
    )
    with open(run_dir / "walks.csv") as f:
        steps = [int(row["steps_to_fall"]) for row in csv.DictReader(f)]
    np.testing.assert_array_equal(w["steps_to_fall"], steps)


def test_a_second_run_loads_the_stochastic_transitions_from_the_cache(steps_run):
    cfg, run_dir, _ = steps_run
    r = run([str(cfg), "--stage", "solve"])
    assert r.returncode == 0, r.stderr
    assert json.loads((run_dir / "summary.json").read_text())["transitions"]["source"] == "cache"


def test_a_fixed_action_needs_no_policy(tmp_path):
    cfg = tmp_path / "fixed.ini"
    text = STOCHASTIC.format(objective="distance", dir=tmp_path / "run").replace(
        "controller = policy_nearest", "controller = fixed\n[action]\nalpha_des_deg = 30\nimpulse = 2"
    )
    cfg.write_text(text)
    r = run([str(cfg), "--stage", "simulate"])
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["walks"]["controller"] == "fixed" and "mfpt" not in summary
    assert not (tmp_path / "run" / "transitions.trn").exists()
    # The whole run analyses the fixed action's chain (a one-action MDP) and checks it by the walks.
    r = run([str(cfg)])
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "run" / "mfpt.json").read_text())
    assert report["actions"] == 1 and report["objective"] == "fixed" and "distance" not in report
    assert not (tmp_path / "run" / "policy.npy").exists()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["walks"]["mfpt_predicted"] == report["fixed"]["mfpt_start"]


@pytest.mark.parametrize(
    "change, message",
    [
        (
            ("controller = policy_nearest", "controller = one_step"),
            "controller = one_step: with [terrain] type = stochastic",
        ),
        (("[trial]", "[trial]\nstart = best_node"), "start = best_node"),
        (("height_sd = 0.01", "height_sd = 2"), "height_sd: value 2 out of range"),
        (("objective = steps", "objective = time"), "allowed: distance, steps"),
        (("walks = 300", "walks = 0"), "walks: value 0 out of range"),
        (("samples = 6", "samples = 6\nhistory_nodes = 0"), "history_nodes"),
        (("controller = policy_nearest", "controller = policy_barycentric"), "policy_nearest"),
        (("x2 = -0.4916", "x2 = -5"), "[initial]"),
    ],
)
def test_stochastic_configuration_errors_name_the_problem_and_write_nothing(tmp_path, change, message):
    cfg = tmp_path / "bad.ini"
    cfg.write_text(STOCHASTIC.format(objective="steps", dir=tmp_path / "run").replace(*change))
    r = run([str(cfg)])
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "bad.ini" in r.stderr
    assert not (tmp_path / "run").exists()


def test_the_scan_refuses_stochastic_terrain(tmp_path):
    cfg = tmp_path / "s.ini"
    cfg.write_text(STOCHASTIC.format(objective="steps", dir=tmp_path / "run"))
    r = run([str(cfg), "--stage", "scan"])
    assert r.returncode == 2 and "deterministic terrain" in r.stderr
    assert not (tmp_path / "run").exists()


def test_the_resolved_configuration_reproduces_the_stochastic_run(steps_run, tmp_path):
    cfg, run_dir, _ = steps_run
    resolved = (run_dir / "config.resolved.ini").read_text().replace(str(run_dir), str(tmp_path / "again"))
    assert "[stochastic]" in resolved and "type = stochastic" in resolved
    (tmp_path / "resolved.ini").write_text(resolved)
    r = run([str(tmp_path / "resolved.ini")])
    assert r.returncode == 0, r.stderr
    a, b = (json.loads((d / "mfpt.json").read_text()) for d in (run_dir, tmp_path / "again"))
    a.pop("seconds"), b.pop("seconds")
    assert a == b
    assert (run_dir / "walks.csv").read_text() == (tmp_path / "again" / "walks.csv").read_text()
