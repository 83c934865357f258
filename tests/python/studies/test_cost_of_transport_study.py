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


def test_the_docs_page_tabulates_the_runs_results():
    with open(ROOT / "docs" / "data" / "cost_of_transport" / "results.csv") as f:
        rows = list(csv.DictReader(f))
    page = (ROOT / "docs" / "actuation.md").read_text()
    table = page.split("<!-- cost_of_transport:front -->\n")[1].split("\n<!-- /cost_of_transport:front -->")[
        0
    ]
    assert table == cot.docs_table(rows)
    assert {r["terrain"] for r in rows} == {"flat", "rough"} and len(rows) == 18


def test_terrains_are_named_flat_or_rough_at_a_scale():
    assert cot.parse_terrain("flat") == ("flat", 0.0)
    assert cot.parse_terrain("rough:0.5") == ("rough", 0.5)
    for bad in ("rough", "bumpy:1", "rough:"):
        with pytest.raises(ValueError, match="flat' or 'rough:<scale>'"):
            cot.parse_terrain(bad)
