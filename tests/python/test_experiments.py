"""Small-mesh versions of the experiments' claims (cgopt.experiments, docs/results.md).

They assert what this model does on cheap meshes, not the paper's numbers where the model differs
(docs/model.md): the full-size runs are the experiments themselves.
"""

import math

import numpy as np
import pytest

import cgopt
from cgopt import experiments as ex

FLAT_MESH = (2, 8, 8, 8)  # X1m is irrelevant on flat ground
GAP_MESH = (35, 8, 8, 8)
SCAN_MESH = (20, 8, 8, 8)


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
    s0 = cgopt.WalkerState.from_mesh(cgopt.ModelParams(), bumps, *[float(v) for v in coords])  # feet on the bumps
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=60))
    assert trial.fell and trial.successful_steps <= 10
    # ... and already on flat ground in this model (docs/model.md: the passive swing is symmetric).
    _, (_, on_flat) = ex.best_trial(flat, "barycentric", 60.0, 5)
    assert on_flat.fell and on_flat.successful_steps <= 15


@pytest.mark.parametrize("toe_extension, walks_from_28", [("at_vertical", False), ("when_clear", True)])
def test_one_step_planner_from_the_papers_28_deg_walks_flat_ground_only_with_a_telescoping_toe(
        toe_extension, walks_from_28):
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


def test_scan_bisection_brackets_the_largest_walking_scale():
    # A case known to walk at scale 0 and fall at 1 on this small mesh (the toe extended at vertical).
    ctx = ex.Context(model=ex.model_params("at_vertical"), starts_top=3)
    lo, hi, evals = ex.bisect_scale(lambda sc: ex.walks_at(ctx, "pd_toe", "flat_gaps", sc, SCAN_MESH, 10.0)[0],
                                    1.0, iterations=1, grow=True)
    assert hi is not None and 0.0 < lo < hi
    result = dict(evals)
    assert result[lo] and not result[hi]
    assert [sc for sc, _ in evals] == [0.0, 1.0, 0.5]


@pytest.mark.parametrize("verdicts, grow, expected", [
    # run_scan (pipeline.cpp): 0, then max_scale, then halvings of [0, max_scale]
    ({0.0: False}, False, (0.0, 0.0, [0.0])),
    ({0.0: True, 2.0: True}, False, (2.0, None, [0.0, 2.0])),
    ({0.0: True, 2.0: False, 1.0: True, 1.5: False}, False, (1.0, 1.5, [0.0, 2.0, 1.0, 1.5])),
    # the scan study's growth: doubling while it walks, then halvings of [last walking, first failing]
    ({0.0: True, 1.0: True, 2.0: True, 4.0: False, 3.0: False, 2.5: True}, True,
     (2.5, 3.0, [0.0, 1.0, 2.0, 4.0, 3.0, 2.5])),
    ({0.0: True, 1.0: True, 2.0: True, 4.0: True, 8.0: True, 16.0: True}, True,
     (16.0, None, [0.0, 1.0, 2.0, 4.0, 8.0, 16.0])),
])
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
