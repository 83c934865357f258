"""The forensics study (docs/forensics.md): its observations, criteria and verdicts."""

import csv
from pathlib import Path

import pytest

import cgopt
import cgopt_experiments as ex
from cgopt_experiments import forensics
from cgopt_experiments import forensics_policies as policies


def test_forensics_measures_each_observation_and_tabulates_the_verdicts_from_its_rows():
    # (i) under the paper's reading: the 28 deg PD + 2 kg m/s gait exists and is stable (docs/model.md).
    row = forensics.observe_gait_28(cgopt.ModelParams(), {})
    assert row["i_exists"] and row["i_pass"] and row["i_max_abs_lambda"] < 1.0
    assert 0.3 < row["i_step_m"] < 0.6
    # A variant's model carries its option, the context's contact conventions kept.
    ctx = ex.Context(model=cgopt.ModelParams(toe_extension="at_vertical"))
    m = forensics._model(ctx, {"legs": "uniform_rod"})
    assert (m.legs, m.toe_extension) == ("uniform_rod", "at_vertical")
    assert forensics._control({"torque_window": "from_strike"}, passive=True).hip_torque_enabled is False
    rows = [
        {"variant": "a", "i_pass": True, "ii_pass": False, "iii_pass": True},
        {"variant": "b", "i_pass": False, "ii_pass": False, "iii_pass": False},
    ]
    table = forensics.verdict_table(rows)
    assert "| a | pass | fail | pass |" in table and "| b | fail | fail | fail |" in table


def _walks(prefix: str, bary: float, look: float, duration: float = 60.0) -> dict:
    return {
        f"{prefix}_barycentric_time_s": bary,
        f"{prefix}_barycentric_failure": "none" if bary >= duration else "fell_backward",
        f"{prefix}_lookahead_time_s": look,
        f"{prefix}_lookahead_failure": "none" if look >= duration else "fell_backward",
    }


def _policy_row(**changes) -> dict:
    """A row of (iv)-(viii) measurements that passes every criterion, with some changed."""
    row = {"trial_s": 60.0, **_walks("iv", 60.2, 3.0), **_walks("v", 2.0, 60.1), **_walks("vi", 60.3, 60.1)}
    row.update(vii_walked_full=1, viii_optimal_height_sd_cm=3.3 * 1.24, viii_optimal_alpha_sd_deg=5.9 * 0.76)
    row.update(viii_one_step_height_sd_cm=5.0, viii_one_step_alpha_sd_deg=8.8)
    row.update(viii_downhill_min_step_cm=32.9, viii_downhill_max_step_cm=58.1)
    row.update(changes)
    return row


def test_forensics_policy_verdicts_follow_the_criteria_of_the_docstring():
    assert all(policies.verdicts(_policy_row()).values())
    assert not policies.verdicts(_policy_row(**_walks("iv", 59.9, 12.0)))["iv_pass"]
    assert not policies.verdicts(_policy_row(vii_walked_full=0))["vii_pass"]
    v = policies.verdicts(_policy_row(viii_optimal_height_sd_cm=3.3 * 1.26))
    assert not v["viii_optimal_pass"] and not v["viii_pass"] and v["viii_one_step_pass"]
    assert not policies.verdicts(_policy_row(viii_one_step_alpha_sd_deg=float("nan")))["viii_pass"]
    assert not policies.verdicts(_policy_row(viii_downhill_max_step_cm=57.9))["viii_downhill_pass"]


def test_forensics_quick_study_runs_and_its_verdicts_are_computed_from_its_rows(tmp_path):
    ctx = ex.Context(log=ex.quiet)
    rows = forensics.run(
        ctx, tmp_path, quick=True, variants=["paper (defaults)", "torque from_strike"], check_variants=["all"]
    )
    row, other = rows
    measured = policies.verdicts(row)
    assert {k: row[k] for k in measured} == measured
    assert row["policy_mesh"] == "8x5x5x5" and row["trial_s"] == 20.0 and row["vii_starts"] == 5
    out = tmp_path / "forensics"
    assert (out / "verdicts.md").read_text() == forensics.verdict_table(rows) + "\n"
    assert "| paper (defaults) |" in (out / "verdicts.md").read_text()
    rows_read = ex.read_table(out)  # the docs' tables are drawn from results.csv as from the rows
    numbers = forensics.gait_numbers_table(rows_read) + "\n\n" + forensics.policy_numbers_table(rows_read)
    assert (out / "numbers.md").read_text() == numbers + "\n"
    with open(out / "mesh_check" / "results.csv") as f:
        check = list(csv.DictReader(f))
    # check_variants=["all"]: each variant run, its sweep's mesh and then the finer one.
    assert [(c["variant"], c["mesh"]) for c in check] == [
        (v, m) for v in ("paper (defaults)", "torque from_strike") for m in ("8x5x5x5", "10x5x5x5")
    ]
    assert other["variant"] == "torque from_strike" and check[2]["unchanged"] == "True"
    assert all(check[0][k] == str(row[k]) for k in measured) and check[0]["unchanged"] == "True"
    assert check[1]["unchanged"] == str(all(check[1][k] == check[0][k] for k in measured))
    table = (out / "mesh_check" / "verdicts.md").read_text()
    assert table == forensics.mesh_check_table(check) + "\n" and "| paper (defaults) | 10x5x5x5 |" in table


def test_the_forensics_page_shows_the_tables_of_its_committed_run():
    # docs/forensics.md's tables are the renderings of the run's files in docs/data/forensics/
    # (results.csv of the study, mesh_check/results.csv of the check of every variant).
    docs = Path(__file__).resolve().parents[3] / "docs"
    page = (docs / "forensics.md").read_text()
    rows = ex.read_table(docs / "data" / "forensics")
    assert len(rows) == len(forensics.VARIANTS) + len(forensics.PAIRS)
    assert {r["policy_mesh"] for r in rows} == {"x".join(map(str, forensics.POLICY_MESH))}
    for table in (
        forensics.verdict_table(rows),
        forensics.gait_numbers_table(rows),
        forensics.policy_numbers_table(rows),
        forensics.mesh_check_table(ex.read_table(docs / "data" / "forensics" / "mesh_check")),
    ):
        assert table in page


@pytest.mark.parametrize(
    "kwargs",
    [{"variants": ["paper (defaults)", "no such variant"]}, {"check_variants": ["all", "paper (defaults)"]}],
)
def test_forensics_refuses_unknown_variants_by_name_before_writing_anything(tmp_path, kwargs):
    with pytest.raises(ValueError, match="unknown forensics variant.*'(no such variant|all)'"):
        forensics.run(ex.Context(log=ex.quiet), tmp_path, quick=True, **kwargs)
    assert not any(tmp_path.iterdir())
