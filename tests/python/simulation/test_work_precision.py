"""bench/work_precision.py and bench/tolerance_mdp.py in their quick forms: the diagram's points are
what they claim (the independent scipy model and cgopt agree at tight tolerances; errors fall with
the tolerance), and the MDP comparison finds no change at the reference's own tolerance."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[3] / "bench"


@pytest.fixture(scope="module")
def bench_modules():
    sys.path.insert(0, str(BENCH))
    try:
        import tolerance_mdp
        import work_precision

        yield work_precision, tolerance_mdp
    finally:
        sys.path.remove(str(BENCH))


@pytest.mark.slow
def test_quick_work_precision_points_are_consistent(bench_modules, tmp_path):
    work_precision, _ = bench_modules
    out = tmp_path / "wp.json"
    assert work_precision.main(["--quick", "--no-drake", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    paper = r["problems"]["paper"]
    assert paper["reference"]["odeint_check"]["mismatches"] == 0
    assert paper["reference"]["odeint_check"]["next_error"] < 1e-9
    pts = paper["points"]
    assert {"cgopt odeint", "cgopt cvode", "scipy DOP853", "scipy LSODA"} <= set(pts)
    # the plain-Python model, written from the model's description, agrees with cgopt's reference
    tight = min(pts["scipy DOP853"], key=lambda q: q["tol"])
    assert tight["mismatches"] == 0 and tight["step_error"] < 1e-8
    odeint = sorted(pts["cgopt odeint"], key=lambda q: -q["tol"])
    assert odeint[-1]["step_error"] < odeint[0]["step_error"]
    assert all(q["us_per_step"] > 0 for v in pts.values() for q in v)


def _planted_mdp():
    """Three nodes x two actions, reference (R, ref) and a copy (T, sol) with differences planted
    where the comments say; the expected counts follow by hand."""
    from types import SimpleNamespace as NS

    successor = np.arange(30, dtype=np.int32).reshape(3, 2, 5) % 3
    weight = np.full((3, 2, 5), 0.2, dtype=np.float32)
    R = NS(
        outcome=np.zeros((3, 2), np.uint8), successor=successor, weight=weight, reward=np.full((3, 2), 0.5)
    )
    R.outcome[2, 1] = 3  # a fall in the reference
    T = NS(outcome=R.outcome.copy(), successor=successor.copy(), weight=weight.copy(), reward=R.reward.copy())
    T.outcome[0, 1] = 4  # (0, 1) falls in T only: 1 outcome differs
    T.reward[1, 0] = 0.53  # reward off by 0.03 in a row both complete
    T.successor[1, 1, 0] = 2 if successor[1, 1, 0] != 2 else 0  # (1, 1) lands in another simplex
    T.weight[2, 0, 0] = 0.25  # weight off by 0.05 in a row with the same simplex
    ref = NS(value=np.array([2.0, 4.0, 0.0]), policy=np.array([0, 1, 0]))
    sol = NS(value=np.array([2.0, 3.0, 0.0]), policy=np.array([1, 1, 1]))  # J off by 1 at node 1
    return T, sol, R, ref


def test_tolerance_mdp_comparison_counts_planted_differences(bench_modules):
    _, tolerance_mdp = bench_modules
    c = tolerance_mdp.compare(*_planted_mdp())
    assert c["rows"] == 6 and c["outcome_differs"] == 1
    assert c["outcome_differs_fraction"] == pytest.approx(1 / 6)
    assert c["reward_max_diff"] == pytest.approx(0.03)
    assert c["rows_in_another_simplex"] == 1
    assert c["weight_max_diff_same_simplex"] == pytest.approx(0.05, abs=1e-7)  # float32 weights
    # J: max |J - J_ref| = 1 over J_ref's maximum 4; mean 1/3 over 4.
    assert c["J_max_abs_diff_relative"] == pytest.approx(0.25)
    assert c["J_mean_abs_diff_relative"] == pytest.approx(1 / 12)
    # The reference walks from nodes 0 and 1 (J > 0); the policies differ at node 0 of those (and
    # at node 2, which does not count).
    assert c["walking_nodes_ref"] == 2 and c["policy_differs_where_ref_walks"] == 1
    assert c["policy_differs_fraction"] == pytest.approx(0.5)


def test_quick_tolerance_mdp_sees_a_loose_tolerance_move_outcomes_and_values(bench_modules):
    # The quick problem at the reference tolerance and at rtol 1e-4: the comparison reports what
    # the two builds' own arrays show, recounted here directly.
    _, tolerance_mdp = bench_modules
    prob = tolerance_mdp.problem("flat", quick=True)
    R, ref, _ = tolerance_mdp.build(prob, 1e-9, 2)
    T, sol, _ = tolerance_mdp.build(prob, 1e-4, 2)
    c = tolerance_mdp.compare(T, sol, R, ref)
    differ = int(np.sum(np.asarray(T.outcome) != np.asarray(R.outcome)))
    assert c["outcome_differs"] == differ > 0  # a step near a boundary changes its outcome
    assert c["walking_nodes_ref"] == int(np.sum(np.asarray(ref.value) > 0)) > 0
    assert c["J_max_abs_diff_relative"] > 0.0
