"""The actuation frontier study (cgopt_experiments/actuation.py): its cells, its resumable probe
log, the bisection wiring and the table it writes, with the probes replaced by a known frontier."""

import csv
import json
import math

import numpy as np
import pytest

import cgopt
import cgopt_experiments as ex
from cgopt_experiments import actuation


def test_a_cell_is_the_paper_walker_with_its_actuation_options():
    a = actuation.cell_actions(6.0)
    assert a.size == 21 * actuation.IMPULSE_VALUES == 105
    np.testing.assert_allclose(a.impulse, [0.0, 1.5, 3.0, 4.5, 6.0])
    np.testing.assert_allclose(a.alpha_des, ex.paper_alphas())
    c = actuation.cell_control("from_strike", 10.5)
    assert (c.torque_window, c.torque_limit, c.kp, c.kd) == ("from_strike", 10.5, 100.0, 10.0)
    # The torque limit's reference: the paper's flat gait peaks at about 21 N m (measured 21.12).
    assert 15.0 < actuation.peak_flat_torque(cgopt.ModelParams()) < 30.0
    # Scale 0 is flat ground on 4 X1m nodes; other scales the rough preset on the given mesh.
    flat, counts = actuation.probe_terrain(0.0, (70, 15, 14, 14))
    assert counts == (4, 15, 14, 14) and float(flat.height(1.3)) == 0.0
    rough, counts = actuation.probe_terrain(0.5, (70, 15, 14, 14))
    assert counts == (70, 15, 14, 14) and rough.period == pytest.approx(flat.period)
    starts = actuation.cycle_starts(cgopt.ModelParams(), rough, 14)
    assert len(starts) == 14 and starts[1].x == pytest.approx(rough.period / 14)


def test_known_probes_are_read_back_not_run_again(tmp_path):
    log = actuation.ProbeLog(tmp_path / "probes.jsonl")
    log.add({"cell": "c", "controller": "optimal", "scale": 0.5, "walked": 9})
    again = actuation.ProbeLog(tmp_path / "probes.jsonl")
    assert again.get("c", "optimal", 0.5)["walked"] == 9
    assert again.get("c", "optimal", 0.25) is None and again.get("c", "one_step", 0.5) is None


def test_the_frontier_is_the_bisection_of_each_cells_verdicts(tmp_path, monkeypatch):
    # A known frontier: the optimal policy walks up to scale P_max / 8, the planners to half of it.
    # Walking means at least half the starts (7 of 14): 7 walk at the frontier, 6 beyond it.
    calls = []

    def record(walked, scale):
        return {
            "walked": walked,
            "time_s": 60.0,
            "failure": "none",
            "peak_torque_Nm": 20.0 + scale,
            "cost_of_transport": 0.1 + scale,
            "max_impulse": 2.0,
            "mean_impulse": 1.0,
            "fell_failure": "fell_backward",
            "fell_time_s": 12.0,
            "fell_last_kinetic_after_strike_J": 2.5,
            "fell_last_vault_energy_J": 8.0,
        }

    def optimal(ctx, control, actions, scale, counts, n_places, duration):
        calls.append(("optimal", max(actions.impulse), scale))
        return record(7 if scale <= max(actions.impulse) / 8 else 6, scale)

    def one_step(model, control, actions, search, scale, n_places, duration):
        calls.append(("search" if search else "paper", max(actions.impulse), scale))
        return record(14 if scale <= max(actions.impulse) / 16 else 0, scale)

    monkeypatch.setattr(actuation, "optimal_probe", optimal)
    monkeypatch.setattr(actuation, "one_step_probe", one_step)
    ctx = ex.Context(log=lambda msg: None)
    rows = actuation.run(
        ctx, tmp_path, p_max=(2.0, 4.0), windows=("after_vertical",), limits=("none",), iterations=3
    )
    by = {(r["P_max"], r["controller"]): r for r in rows}
    assert set(by) == {
        (2.0, "optimal"),
        (2.0, "one_step_search"),
        (2.0, "one_step"),
        (4.0, "optimal"),
        (4.0, "one_step_search"),
    }  # the paper's planner has one impulse: P_max = 2 only
    # 0 walks, 1 falls, then halvings 0.5, 0.25, 0.125 (P 2: frontier 0.25 -> 0.25 found; P 4: 0.5)
    assert by[(2.0, "optimal")]["largest_walking_scale"] == 0.25
    assert by[(2.0, "optimal")]["first_failing_scale"] == 0.375
    assert by[(4.0, "optimal")]["largest_walking_scale"] == 0.5
    assert by[(4.0, "one_step_search")]["largest_walking_scale"] == 0.25
    assert by[(2.0, "optimal")]["trace"] == "0:W; 1:F; 0.5:F; 0.25:W; 0.375:F"
    r = by[(2.0, "optimal")]
    assert r["peak_torque_Nm_at_largest"] == 20.25 and r["limiting_failure"] == "fell_backward"
    assert r["last_vault_energy_J"] == 8.0 and r["limiting_fall_after_s"] == 12.0
    # The table on disk is the rows; the figure is drawn.
    with open(tmp_path / "actuation" / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert [float(t["largest_walking_scale"]) for t in table] == [r["largest_walking_scale"] for r in rows]
    assert (tmp_path / "actuation" / "frontier.png").stat().st_size > 1000
    # A rerun reads every verdict back from probes.jsonl: nothing is probed again.
    n = len(calls)
    again = actuation.run(
        ctx, tmp_path, p_max=(2.0, 4.0), windows=("after_vertical",), limits=("none",), iterations=3
    )
    assert len(calls) == n and [r["largest_walking_scale"] for r in again] == [
        r["largest_walking_scale"] for r in rows
    ]
    assert not math.isnan(by[(2.0, "one_step")]["first_failing_scale"])
    assert by[(2.0, "optimal")]["cost_of_transport_at_largest"] == 0.35
    # A probe logged before walks recorded their cost of transport: a one-step one is walked again
    # (it is cheap), an optimal one keeps its record and its cost is NaN.
    path = tmp_path / "actuation" / "probes.jsonl"
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    path.write_text(
        "".join(json.dumps({k: v for k, v in r.items() if k != "cost_of_transport"}) + "\n" for r in lines)
    )
    calls.clear()
    old = actuation.run(
        ctx, tmp_path, p_max=(2.0,), windows=("after_vertical",), limits=("none",), iterations=3
    )
    assert calls and all(kind != "optimal" for kind, *_ in calls)
    by_old = {r["controller"]: r for r in old}
    assert math.isnan(by_old["optimal"]["cost_of_transport_at_largest"])
    assert (
        by_old["one_step"]["cost_of_transport_at_largest"]
        == 0.1 + by_old["one_step"]["largest_walking_scale"]
    )


def test_the_docs_page_tabulates_the_runs_results():
    from pathlib import Path

    root = Path(__file__).parents[3]
    with open(root / "docs" / "data" / "actuation" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    page = (root / "docs" / "actuation.md").read_text()
    table = page.split("<!-- actuation:frontier -->\n")[1].split("\n<!-- /actuation:frontier -->")[0]
    assert table == actuation.docs_table(rows)

    # The page's headlines are the run's: the full terrain walked with P_max = 4 and 6 after
    # vertical, and from P_max = 3 with the torque on from the strike, without a limit.
    def full(window):
        return {
            float(r["P_max"])
            for r in rows
            if r["controller"] == "optimal"
            and r["torque_window"] == window
            and float(r["torque_limit_Nm"]) == 0.0
            and float(r["largest_walking_scale"]) >= 1
        }

    assert full("after_vertical") == {4.0, 6.0}
    assert full("from_strike") == {3.0, 4.0, 6.0}
