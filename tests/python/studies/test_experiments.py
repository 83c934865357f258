"""Small-mesh versions of the experiments' claims (cgopt_experiments, docs/results.md).

They assert what this model does on cheap meshes, not the paper's numbers where the model differs
(docs/model.md): the full-size runs are the experiments themselves.
"""

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cgopt
import cgopt_experiments as ex

FLAT_MESH = (2, 8, 8, 8)  # X1m is irrelevant on flat ground
GAP_MESH = (35, 8, 8, 8)
SCAN_MESH = (20, 8, 8, 8)
PAPER_SUBSET = ("gaits", "airborne")  # the paper's sections the reproducibility test runs (--quick)


@pytest.fixture(scope="module")
def flat_pd_toe():
    control, actions = ex.strategy("pd_toe")
    return ex.solve(ex.Context(), ex.terrain_of("flat"), control, actions, FLAT_MESH)


@pytest.fixture(scope="module")
def gaps_pd_toe():
    control, actions = ex.strategy("pd_toe")
    return ex.solve(ex.Context(), ex.terrain_of("flat_gaps"), control, actions, GAP_MESH)


def test_strategies_are_the_papers_low_level_controllers():
    c, a = ex.strategy("pd_toe")
    assert (c.kp, c.kd) == (100.0, 10.0) and a.size == 21 and set(a.impulse) == {2.0}
    c, a = ex.strategy("pd_only")
    assert (c.kp, c.kd) == (100.0, 10.0) and list(a.impulse) == [0.0] and len(a.alpha_des) == 21
    c, a = ex.strategy("toe_only")
    assert (c.kp, c.kd) == (0.0, 0.0) and a.size == 1 and list(a.impulse) == [2.0]
    c, a = ex.strategy("toe_only_grid")
    assert a.size == 21 and min(a.impulse) == 0.0 and max(a.impulse) == 2.0


@pytest.mark.parametrize("kind", ["barycentric", "nearest", "lookahead"])
def test_pd_plus_toe_off_optimal_policy_walks_60_s_on_flat_ground(flat_pd_toe, kind):
    first, (_, best) = ex.best_trial(flat_pd_toe, kind, 60.0, 1)
    assert not first.fell and first.time >= 60.0
    assert ex.trial_summary(first, flat_pd_toe.terrain)["step_length_mean_cm"] > 30.0


def test_toe_off_only_trips_on_mild_bumps_within_a_few_steps():
    # Toe-off only has one action: the policy is the constant P = 2; the solve gives the start.
    control, actions = ex.strategy("toe_only")
    flat = ex.solve(ex.Context(), ex.terrain_of("flat"), control, actions, (4, 8, 8, 8))
    bumps = ex.terrain_of("mild_bumps")
    sim = cgopt.StepSimulator(cgopt.ModelParams(), control, bumps)
    node = int(ex.top_nodes(flat.sol, 1)[0])
    coords = cgopt.Mesh(flat.spec).node_coords(np.array([node]))[0]
    s0 = cgopt.WalkerState.from_mesh(
        cgopt.ModelParams(), bumps, *[float(v) for v in coords]
    )  # feet on the bumps
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=60))
    assert trial.fell and trial.successful_steps <= 10
    # ... and already on flat ground in this model (docs/model.md: the passive swing is symmetric).
    _, (_, on_flat) = ex.best_trial(flat, "barycentric", 60.0, 5)
    assert on_flat.fell and on_flat.successful_steps <= 15


@pytest.mark.parametrize("toe_extension, walks_from_28", [("at_vertical", False), ("when_clear", True)])
def test_one_step_planner_from_the_papers_28_deg_walks_flat_ground_only_with_a_telescoping_toe(
    toe_extension, walks_from_28
):
    # docs/results.md: with the toe extended at vertical the flat-ground gait exists for alpha_des
    # 30-34 deg only; from 28 deg the planner's first choice completes a step but leaves a state no
    # candidate can step from. With the telescoping toe the 28 deg gait exists (its legs cross after
    # vertical) and the planner walks from 28 deg as from 30 deg.
    control, _ = ex.strategy("pd_toe")
    terrain = ex.terrain_of("flat")
    model = cgopt.ModelParams(toe_extension=toe_extension)
    sim = cgopt.StepSimulator(model, control, terrain)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.4916, -1.0293, 0.6516)
    p30 = cgopt.one_step_planner(sim, cgopt.paper_one_step_sequence(30, 15, 1), 2.0)
    walked = cgopt.run_trial(sim, s0, p30, cgopt.TrialParams(duration=20))
    assert not walked.fell
    assert {round(math.degrees(st.action.alpha_des)) for st in walked.steps} == {30}
    p28 = cgopt.one_step_planner(sim, cgopt.paper_one_step_sequence(28, 15, 1), 2.0)
    from_28 = cgopt.run_trial(sim, s0, p28, cgopt.TrialParams(duration=20))
    if walks_from_28:
        assert not from_28.fell
        assert {round(math.degrees(st.action.alpha_des)) for st in from_28.steps} == {28}
    else:
        assert from_28.fell and from_28.successful_steps <= 3


@pytest.mark.slow
def test_barycentric_policy_lands_in_gaps_where_value_lookahead_does_not(gaps_pd_toe):
    s = gaps_pd_toe
    ws = np.flatnonzero(np.asarray(cgopt.walking_set(s.T, list(s.sol.policy))))
    assert ws.size > 0
    starts = np.random.default_rng(1).choice(ws, size=20, replace=False)
    bary = ex.gap_study(s, "barycentric", starts, 10.0)
    look = ex.gap_study(s, "lookahead", starts, 10.0)
    for g in (bary, look):  # counted consistently: one count per trial, each toe in a gap
        assert sum(g["failures"].values()) == g["starts"] == 20
        assert g["landed_in_gap"] == len(g["gap_toe_x"])
        assert all(s.terrain.in_gap(x) for x in g["gap_toe_x"])
    assert bary["landed_in_gap"] >= 5
    assert look["landed_in_gap"] < bary["landed_in_gap"]


@pytest.mark.slow
def test_scan_bisection_brackets_the_largest_walking_scale():
    # A case known to walk at scale 0 and fall at 1 on this small mesh (the toe extended at vertical).
    ctx = ex.Context(model=ex.model_params("at_vertical"), starts_top=3)
    lo, hi, evals = ex.bisect_scale(
        lambda sc: ex.walks_at(ctx, "pd_toe", "flat_gaps", sc, SCAN_MESH, 10.0)[0],
        1.0,
        iterations=1,
        grow=True,
    )
    assert hi is not None and 0.0 < lo < hi
    result = dict(evals)
    assert result[lo] and not result[hi]
    assert [sc for sc, _ in evals] == [0.0, 1.0, 0.5]


@pytest.mark.parametrize(
    "verdicts, grow, expected",
    [
        # run_scan (pipeline.cpp): 0, then max_scale, then halvings of [0, max_scale]
        ({0.0: False}, False, (0.0, 0.0, [0.0])),
        ({0.0: True, 2.0: True}, False, (2.0, None, [0.0, 2.0])),
        ({0.0: True, 2.0: False, 1.0: True, 1.5: False}, False, (1.0, 1.5, [0.0, 2.0, 1.0, 1.5])),
        # the scan study's growth: doubling while it walks, then halvings of [last walking, first failing]
        (
            {0.0: True, 1.0: True, 2.0: True, 4.0: False, 3.0: False, 2.5: True},
            True,
            (2.5, 3.0, [0.0, 1.0, 2.0, 4.0, 3.0, 2.5]),
        ),
        (
            {0.0: True, 1.0: True, 2.0: True, 4.0: True, 8.0: True, 16.0: True},
            True,
            (16.0, None, [0.0, 1.0, 2.0, 4.0, 8.0, 16.0]),
        ),
    ],
)
def test_scan_bisection_probes_as_cg_solve_scan(verdicts, grow, expected):
    max_scale = 2.0 if not grow else 1.0
    lo, hi, probes = ex.bisect_scale(lambda sc: verdicts[sc], max_scale, iterations=2, grow=grow)
    assert (lo, hi, [sc for sc, _ in probes]) == expected
    assert all(ok == verdicts[sc] for sc, ok in probes)


def test_tables_are_written(tmp_path):
    rows = [{"a": 1.0, "b": "x"}, {"a": float("nan"), "c": 3}]
    ex.write_table(tmp_path, rows, "t")
    assert (tmp_path / "results.csv").read_text().splitlines()[0] == "a,b,c"
    md = (tmp_path / "results.md").read_text()
    assert "| a | b | c |" in md and "nan" in md


SCAN_INI = """
[terrain]
type = preset
preset = flat_gaps
[mesh]
x1_count = 14
x2_count = 6
dtheta1_count = 6
dtheta2_count = 6
[actions]
alpha_min_deg = 25
alpha_max_deg = 40
alpha_count = 4
[trial]
duration = 10
[scan]
max_scale = 3
iterations = 3
[output]
dir = {dir}
"""


def test_scan_bisection_probes_the_scales_cg_solve_scan_probes(tmp_path):
    # cg_solve --stage scan runs the bisection with its [scan] max_scale and iterations: given its
    # own verdicts, bisect_scale with those settings probes the same scales in the same order and
    # reaches the same bracket.
    from conftest import cg_solve_path

    cfg = tmp_path / "scan.ini"
    cfg.write_text(SCAN_INI.format(dir=tmp_path / "scan"))
    r = subprocess.run([cg_solve_path(), str(cfg), "--stage", "scan", "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    scan = json.loads((tmp_path / "scan" / "scan.json").read_text())
    verdicts = {p["scale"]: p["walks"] for p in scan["probes"]}
    lo, hi, probes = ex.bisect_scale(lambda sc: verdicts[sc], 3.0, iterations=3)
    assert [sc for sc, _ in probes] == [p["scale"] for p in scan["probes"]]
    assert (lo, hi) == (scan["largest_walking_scale"], scan["first_failing_scale"])


def test_transitions_store_uses_a_cache_file_only_when_its_identity_matches(tmp_path):
    control, actions = ex.strategy("pd_toe")
    flat, spec = ex.terrain_of("flat"), ex.mesh_spec((2, 6, 6, 6))
    model = ex.model_params()
    store = ex.TransitionsStore(tmp_path, memory_bytes=0, log_fn=ex.quiet)
    built = store.obtain(model, control, flat, spec, actions)
    files = list(tmp_path.glob("*.trn"))
    assert len(files) == 1 and not list(tmp_path.glob("*.partial"))  # the checkpoint is gone
    again = ex.TransitionsStore(tmp_path, log_fn=ex.quiet).obtain(model, control, flat, spec, actions)
    assert np.array_equal(np.asarray(again.successor), np.asarray(built.successor))
    other = ex.model_params("at_vertical")
    store.obtain(other, control, flat, spec, actions)  # another identity: another file
    assert len(list(tmp_path.glob("*.trn"))) == 2
    files[0].write_bytes(files[0].read_bytes()[:1000])  # a truncated file is rebuilt, never used
    fresh = ex.TransitionsStore(tmp_path, log_fn=ex.quiet)
    rebuilt = fresh.obtain(model, control, flat, spec, actions)
    assert [r.source for r in store.requests] == ["built", "built"]
    assert [r.source for r in fresh.requests] == ["built"]
    assert np.array_equal(np.asarray(rebuilt.weight), np.asarray(built.weight))
    assert cgopt.Transitions.load(str(files[0]), built.identity).num_rows == built.num_rows


def test_transitions_store_keeps_recent_transitions_in_memory():
    control, actions = ex.strategy("toe_only")
    spec, model = ex.mesh_spec((2, 5, 5, 5)), ex.model_params()
    store = ex.TransitionsStore(None, memory_bytes=2**30, log_fn=ex.quiet)
    a = store.obtain(model, control, ex.terrain_of("flat"), spec, actions)
    b = store.obtain(model, control, ex.terrain_of("flat"), spec, actions)
    assert a is b and [r.source for r in store.requests] == ["built", "memory"]
    none_kept = ex.TransitionsStore(None, memory_bytes=0, log_fn=ex.quiet)
    none_kept.obtain(model, control, ex.terrain_of("flat"), spec, actions)
    none_kept.obtain(model, control, ex.terrain_of("flat"), spec, actions)
    assert [r.source for r in none_kept.requests] == ["built", "built"]


def test_marked_tables_are_replaced_and_the_prose_kept():
    begin, end = ex.tables.markers("t")
    page = f"intro\n{begin}\n| old |\n{end}\nprose\n"
    new = ex.replace_marked(page, "t", "| new |\n|---|")
    assert new == f"intro\n{begin}\n| new |\n|---|\n{end}\nprose\n"
    assert ex.replace_marked(new, "t", "| new |\n|---|") == new
    with pytest.raises(ValueError):
        ex.replace_marked("no markers", "t", "x")


def test_every_marked_table_of_results_md_has_a_renderer():
    from cgopt_experiments import paper, paper_tables

    text = (Path(__file__).resolve().parents[3] / "docs" / "results.md").read_text()
    names = ex.tables.marked_names(text)
    assert sorted(names) == sorted(paper_tables.RENDERERS)
    assert {paper_tables.SECTION_OF[n] for n in names} <= set(paper.SECTIONS)


def test_paper_lanes_keep_the_plan_order_and_never_split_a_toe_extension():
    from cgopt_experiments import paper

    lanes = paper.lanes_of(paper.PLAN, 2)
    assert len(lanes) == 2 and sum(map(len, lanes)) == len(paper.PLAN)
    for lane in lanes:  # one extension per lane (jobs that could share transitions stay together)
        assert len({j.toe_extension for j in lane}) == 1
        assert lane == [j for j in paper.PLAN if j in lane]
    assert paper.lanes_of(paper.PLAN, 1) == [paper.PLAN]
    assert paper.lanes_of(paper.PLAN, 5) == lanes  # no more lanes than extensions


def test_paper_time_table_sums_each_study_and_the_whole():
    from cgopt_experiments import paper

    def row(section, seconds, built):
        keys = {"seconds": seconds, "cpu_seconds": 2 * seconds, "build_seconds": 0.5 * seconds}
        return {"section": section, **keys, "transitions_built": built, "from_memory": 1, "from_cache": 0}

    table = paper.time_table([row("a", 1.0, 1), row("b", 4.0, 0), row("a", 2.0, 3)]).splitlines()
    assert table[2:] == [
        "| a | 3.0 | 6.0 | 4 | 1.5 | 2 | 0 |",
        "| b | 4.0 | 8.0 | 0 | 2.0 | 1 | 0 |",
        "| total | 7.0 | 14.0 | 4 | 3.5 | 3 | 0 |",
    ]


def _spawned_children(pid: int) -> list[int]:
    """The multiprocessing workers among a process's children (from /proc)."""
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        kids += [int(k) for k in task.read_text().split()]
    return [k for k in kids if b"spawn_main" in Path(f"/proc/{k}/cmdline").read_bytes()]


def _running(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status  # a zombie has ended


def test_paper_lanes_end_when_the_command_is_killed(tmp_path):
    import signal
    import sys
    import time

    out = tmp_path / "runs"
    cmd = [sys.executable, "-m", "cgopt_experiments.cli", "paper", "--quick", "--only", "gaits", "airborne"]
    proc = subprocess.Popen(
        [*cmd, "--out", str(out), "--docs", str(tmp_path / "docs"), "--lanes", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 60
    while len(lanes := _spawned_children(proc.pid)) < 2 and time.time() < deadline:
        time.sleep(0.05)
    assert len(lanes) == 2, "the two lanes did not start"
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    deadline = time.time() + 20
    while any(map(_running, lanes)) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(map(_running, lanes)), "a lane ran on after the command was killed"
    assert not (out / "timings.csv").exists()  # killed before the end: no timing rows merged


@pytest.mark.slow
def test_paper_quick_subset_writes_the_same_tables_twice(tmp_path):
    # The paper command on a cheap subset, run twice from scratch, its jobs one after the other and
    # in two lanes at once: byte-identical tables and docs/results.md (which keeps its prose: only
    # the marked tables change).
    from cgopt_experiments import cli

    page = (Path(__file__).resolve().parents[3] / "docs" / "results.md").read_text()
    written = {}
    for name, lanes in (("a", "1"), ("b", "2")):
        docs = tmp_path / name / "docs"
        docs.mkdir(parents=True)
        (docs / "results.md").write_text(page)
        assert (
            cli.main(
                [
                    "paper",
                    "--quick",
                    "--only",
                    *PAPER_SUBSET,
                    "--out",
                    str(tmp_path / name / "runs"),
                    "--docs",
                    str(docs),
                    "--lanes",
                    lanes,
                ]
            )
            == 0
        )
        written[name] = {
            p.relative_to(docs): p.read_bytes()
            for p in sorted(docs.rglob("*"))
            if p.suffix in (".csv", ".md")
        }
    assert written["a"] == written["b"]
    assert {str(p) for p in written["a"]} >= {f"data/{s}/results.csv" for s in PAPER_SUBSET}
    new_page = written["a"][Path("results.md")].decode()

    def prose(text):
        return re.sub(
            r"<!-- cgopt-experiments:(\w+):begin -->.*?<!-- cgopt-experiments:\1:end -->",
            "",
            text,
            flags=re.S,
        )

    assert prose(new_page) == prose(page)
    assert new_page != page  # the subset's tables were rewritten


def test_the_rimless_refinement_study_is_a_subcommand_writing_into_its_folder(tmp_path, monkeypatch):
    # `cgopt-experiments rimless_refinement` runs rimless_refinement.study into <out>/rimless_refinement
    # (the study itself: tests/python/studies/test_variable_mesh_docs.py and docs/variable_mesh.md).
    from cgopt_experiments import cli, rimless_refinement

    calls = []
    monkeypatch.setattr(rimless_refinement, "study", lambda out, quick: calls.append((out, quick)) or {})
    assert cli.main(["rimless_refinement", "--quick", "--out", str(tmp_path)]) == 0
    assert calls == [(tmp_path / "rimless_refinement", True)]


def test_the_compass_gait_refinement_study_tabulates_chains_against_its_walks(tmp_path, monkeypatch):
    # On meshes small enough for a test: every chain's error is against the walks' mean, and the
    # docs' table (docs/variable_mesh.md) is the full run's results.json.
    from cgopt_experiments import compass_gait_refinement as cgr

    monkeypatch.setattr(cgr, "BASE", (6, 5, 5))
    monkeypatch.setattr(cgr, "UNIFORM", [(6, 5, 5), (8, 7, 7)])
    res = cgr.study(tmp_path, quick=True, walks=300, log=lambda m: None)
    mc = res["monte_carlo"]
    assert mc["walks"] == 300 and mc["mean"] > 1
    assert [(r["mesh"], r["unreachable"]) for r in res["chains"]] == [
        (m, u) for u in ("fall", "no_information") for m in ("uniform 6x5x5", "uniform 8x7x7")
    ] + [("refined 2x", u) for u in ("fall", "no_information")]
    assert all(r["rows_renormalised"] == 0 for r in res["chains"] if r["unreachable"] == "fall")
    for r in res["chains"]:
        assert r["error_pct"] == pytest.approx(100 * (r["mfpt"] / mc["mean"] - 1))
        assert r["inside_mc_interval"] == (abs(r["mfpt"] - mc["mean"]) <= mc["half_width"])
    assert (tmp_path / "compass_gait_refinement" / "results.md").exists()
    page = (Path(__file__).parents[3] / "docs" / "variable_mesh.md").read_text()
    full = json.loads(
        (Path(__file__).parents[3] / "docs/data/variable_mesh/compass_gait_refinement.json").read_text()
    )
    assert f"**{full['monte_carlo']['mean']:.2f} ± {full['monte_carlo']['half_width']:.2f} steps**" in page
    for r in full["chains"]:
        assert f"{r['mfpt']:.2f}" in page and f"{r['error_pct']:+.1f} %" in page.replace("−", "-")


def test_the_unreachable_study_solves_the_same_rows_both_ways(tmp_path):
    # A small mesh: as built nothing is renormalised and the policy is the reference; as no
    # information some landed rows are, and the table has both rows per scale.
    from cgopt_experiments import unreachable

    ctx = ex.Context(store=ex.TransitionsStore(None, threads=2), log=lambda m: None)
    rows = unreachable.run(ctx, tmp_path, quick=True, mesh=(10, 6, 5, 5))
    assert [r["unreachable"] for r in rows] == ["fall", "no_information"]
    fall, none = rows
    assert fall["rows_renormalised"] == 0 and fall["policy_changed_pct"] == 0.0
    assert 0 < none["rows_renormalised"] < none["landed_rows"]
    assert 5.0 < fall["unreachable_nodes_pct"] == none["unreachable_nodes_pct"] < 50.0
    assert (tmp_path / "unreachable" / "results.csv").exists()
    assert unreachable.docs_table(rows).count("\n") == 3


def test_the_docs_page_tabulates_the_unreachable_runs_results():
    from cgopt_experiments import unreachable

    root = Path(__file__).parents[3]
    rows = ex.read_table(root / "docs" / "data" / "unreachable")
    page = (root / "docs" / "variable_mesh.md").read_text()
    begin, end = "<!-- unreachable:table -->\n", "\n<!-- /unreachable:table -->"
    assert page.split(begin)[1].split(end)[0] == unreachable.docs_table(rows)
    assert {float(r["scale"]) for r in rows} == set(unreachable.SCALES)


def test_the_refinement_study_compares_each_chain_with_the_walks(tmp_path):
    # Quick: one case on small meshes; every comparison column is computed from the row's numbers.
    from cgopt_experiments import refinement

    ctx = ex.Context(store=ex.TransitionsStore(None, threads=2), log=lambda m: None)
    (row,) = refinement.run(ctx, tmp_path, quick=True)
    assert row["uniform_nodes"] == 8 * 7 * 7 * refinement.HISTORY
    assert row["uniform_nodes"] < row["refined_nodes"] <= refinement.QUICK["budget"]
    assert row["refined_rows_simulated"] == row["refined_nodes"] * refinement.SAMPLES  # each row once
    for kind in ("uniform", "refined"):
        assert row[f"{kind}_error_pct"] == pytest.approx(100 * (row[f"{kind}_mfpt"] / row["mc_mean"] - 1))
        assert row[f"{kind}_inside"] == (abs(row[f"{kind}_mfpt"] - row["mc_mean"]) <= row["mc_half_width"])
    assert row["mc_walks"] == refinement.QUICK["walks"] and 10 < row["mc_mean"] < 100
    assert (tmp_path / "refinement" / "results.md").exists()
    assert refinement.docs_table(ex.read_table(tmp_path / "refinement")).count("\n") == 2


def test_the_docs_page_tabulates_the_refinement_studys_results():
    from cgopt_experiments import refinement

    root = Path(__file__).parents[3]
    rows = ex.read_table(root / "docs" / "data" / "refinement")
    page = (root / "docs" / "variable_mesh.md").read_text()
    begin, end = "<!-- refinement:stochastic -->\n", "\n<!-- /refinement:stochastic -->"
    assert page.split(begin)[1].split(end)[0] == refinement.docs_table(rows)
    assert [(r["walker"], float(r["sd"])) for r in rows] == refinement.CASES


def test_the_deterministic_refinement_study_walks_every_mesh_from_the_same_starts(tmp_path):
    # Quick: the rough preset at 0.5 on meshes small enough for a test. The refined mesh steps each of
    # its nodes' rows once, and the value at the starts is the interpolation a uniform Mesh gives.
    from cgopt_experiments import refinement_mdp as rm

    ctx = ex.Context(store=ex.TransitionsStore(None, threads=2), log=lambda m: None)
    rows = rm.run(ctx, tmp_path, quick=True)
    assert [r["mesh"] for r in rows] == [
        "uniform 12x5x5x5",
        "uniform 24x5x5x5",
        "refined (value) to 1 x 24x5x5x5",
        "refined (policy_and_fall) to 1 x 24x5x5x5",
    ]
    base, uniform, *refined = rows
    for r in refined:
        assert base["nodes"] < r["nodes"] <= uniform["nodes"] == 24 * 5 * 5 * 5
        assert r["rows_simulated"] == r["nodes"] * 21 and r["rows_reweighted"] > 0
        assert r["stopped"] == "budget"
    # The value criterion steps the centres of the leaves it scores; the corner criteria step none.
    assert refined[0]["centre_steps"] > 0 and refined[1]["centre_steps"] == 0
    for r in rows:
        assert r["best_walked"] == max(r[f"{k}_walked"] for k in rm.CONTROLLERS) <= rm.QUICK["starts"]
    # The value at the starts on the depth-zero tree is the uniform mesh's barycentric interpolation.
    control, actions = ex.strategy("pd_toe")
    terrain = ex.terrain_of("rough", 0.5)
    s = ex.solve(ctx, terrain, control, actions, (24, 5, 5, 5))
    starts = rm.cycle_starts(ctx.model, terrain, rm.QUICK["starts"])
    mesh = cgopt.Mesh(s.spec)
    expected = []
    for s0 in starts:
        m = s0.to_mesh(ctx.model, terrain)
        nodes, weights = mesh.interpolate([m.x1, m.x2, m.dtheta1, m.dtheta2])
        expected.append(float(np.dot(np.asarray(s.sol.value)[nodes], weights)))
    got = rm.start_values(cgopt.VariableMesh(s.spec), s.sol.value, ctx.model, terrain, starts)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert uniform["value_start_mean"] == pytest.approx(np.mean(expected), rel=1e-12)
    with pytest.raises(ValueError, match="preset"):
        rm.parse_terrain("rough:-1")


def test_the_docs_page_tabulates_the_deterministic_refinement_runs():
    from cgopt_experiments import refinement_mdp as rm

    root = Path(__file__).parents[3]
    rows = ex.read_table(root / "docs" / "data" / "refinement_mdp")
    page = (root / "docs" / "variable_mesh.md").read_text()
    begin, end = "<!-- refinement_mdp:table -->\n", "\n<!-- /refinement_mdp:table -->"
    assert page.split(begin)[1].split(end)[0] == rm.docs_table(rows)
