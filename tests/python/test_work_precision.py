"""bench/work_precision.py and bench/tolerance_mdp.py in their quick forms: the diagram's points are
what they claim (the independent scipy model and cgopt agree at tight tolerances; errors fall with
the tolerance), and the MDP comparison finds no change at the reference's own tolerance."""

import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"


@pytest.fixture(scope="module")
def bench_modules():
    sys.path.insert(0, str(BENCH))
    try:
        import tolerance_mdp
        import work_precision

        yield work_precision, tolerance_mdp
    finally:
        sys.path.remove(str(BENCH))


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


def test_quick_tolerance_mdp_matches_itself_at_the_reference_tolerance(bench_modules, tmp_path):
    _, tolerance_mdp = bench_modules
    prob = tolerance_mdp.problem("flat", quick=True)
    T, sol, _ = tolerance_mdp.build(prob, 1e-9, 1)
    c = tolerance_mdp.compare(T, sol, T, sol)
    assert c["outcome_differs"] == 0 and c["J_max_abs_diff_relative"] == 0.0
    assert c["policy_differs_where_ref_walks"] == 0 and c["walking_nodes"] > 0
