"""The cost-of-transport study (cgopt_experiments/cost_of_transport.py): its objective, its
reference point, and the docs page's table, which is the run's results.csv."""

import csv
import math
from pathlib import Path

import pytest

import cgopt
from cgopt_experiments import cost_of_transport as cot

ROOT = Path(__file__).parents[3]


def test_the_study_charges_work_with_the_papers_control_and_push():
    c = cot.charging(2.0)
    assert c.objective == "cost_of_transport" and c.work_weight == 2.0
    assert (c.kp, c.kd) == (cgopt.ControlParams().kp, cgopt.ControlParams().kd)
    assert cot.WORK_WEIGHTS[0] == 0.0 and list(cot.WORK_WEIGHTS) == sorted(cot.WORK_WEIGHTS)


def test_the_reference_is_the_passive_gait_whose_work_gravity_pays():
    ref = cot.passive_reference(cgopt.ModelParams())
    assert ref["cost_of_transport"] == pytest.approx(math.tan(math.radians(4.0)))
    assert 0.2 < ref["speed_m_s"] < 1.0 and 20 < ref["step_length_cm"] < 80


@pytest.mark.parametrize(
    "folder, marker, count",
    [("cost_of_transport", "front", 18), ("cost_of_transport_paper_mesh", "paper_mesh", 6)],
)
def test_the_docs_page_tabulates_the_runs_results(folder, marker, count):
    with open(ROOT / "docs" / "data" / folder / "results.csv") as f:
        rows = list(csv.DictReader(f))
    page = (ROOT / "docs" / "actuation.md").read_text()
    begin, end = f"<!-- cost_of_transport:{marker} -->\n", f"\n<!-- /cost_of_transport:{marker} -->"
    assert page.split(begin)[1].split(end)[0] == cot.docs_table(rows)
    assert len(rows) == count and {float(r["work_weight"]) for r in rows} == set(cot.WORK_WEIGHTS)


def test_terrains_are_named_flat_or_rough_at_a_scale():
    assert cot.parse_terrain("flat") == ("flat", 0.0)
    assert cot.parse_terrain("rough:0.5") == ("rough", 0.5)
    for bad in ("rough", "bumpy:1", "rough:"):
        with pytest.raises(ValueError, match="flat' or 'rough:<scale>'"):
            cot.parse_terrain(bad)


def test_the_slope_front_runs_and_its_numbers_hang_together(tmp_path):
    # The quick slope study (a 7 x 6 x 6 chain, 200 walks a policy): the command writes its table,
    # each prediction is the ledger's work per weight and distance, and the walks' cost of
    # transport is their pooled work over their distance.
    from cgopt_experiments.cli import main

    assert main(["cost_of_transport_slopes", "--quick", "--out", str(tmp_path), "--threads", "2"]) == 0
    folder = tmp_path / "cost_of_transport_slopes"
    with open(folder / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["work_weight"]) for r in rows] == [0.0, 4.0]
    assert (folder / "front.png").stat().st_size > 0 and (folder / "results.md").exists()
    weight = cgopt.ModelParams().total_mass * cgopt.ModelParams().g
    for r in rows:
        d, w = float(r["predicted_distance_m"]), float(r["predicted_work_J"])
        assert float(r["predicted_cot"]) == pytest.approx(w / (weight * d), rel=1e-12)
        assert 1.0 < float(r["mfpt_start"]) and float(r["mc_ci_low"]) < float(r["mc_mean"]) < float(
            r["mc_ci_high"]
        )
        assert 0.0 < float(r["mc_cot"]) < 1.0 and int(r["mc_censored"]) == 0
        assert 0.0 <= float(r["qsd_impulse"]) <= cot.P_MAX


def test_the_docs_page_tabulates_the_slope_runs_results():
    from cgopt_experiments import cost_of_transport_slopes as slopes

    with open(ROOT / "docs" / "data" / "cost_of_transport_slopes" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    page = (ROOT / "docs" / "actuation.md").read_text()
    begin, end = "<!-- cost_of_transport:slopes -->\n", "\n<!-- /cost_of_transport:slopes -->"
    assert page.split(begin)[1].split(end)[0] == slopes.docs_table(rows)
    assert {(float(r["slope_sd_deg"]), float(r["work_weight"])) for r in rows} == {
        (sd, lam) for sd in slopes.SLOPE_SDS_DEG for lam in cot.WORK_WEIGHTS
    }
