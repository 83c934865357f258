"""Every generated table in docs/ re-renders byte for byte from the data committed beside it.

- docs/results.md's marked tables and docs/data/<section>/results.{csv,md} of the paper's sections:
  run folders are put back together from docs/data/<section>/results.csv (each run's rows are
  those with its conventions), and `cgopt-experiments paper --publish-only` writes the docs again
  from them, into a scratch copy; every file must come out as committed.
- The other folders under docs/data (earlier and finer-mesh runs, written by the studies
  themselves): the table of each results.md must be the Markdown table of its results.csv.
No experiment runs: this reads and renders only (well under a second).
"""

import csv
import json
import shutil
from pathlib import Path

import pytest

from cgopt_experiments import cli, paper
from cgopt_experiments.tables import markdown_table, read_table

DOCS = Path(__file__).resolve().parents[3] / "docs"
CONVENTION_KEYS = ("toe_extension", "toe_off")


def _rebuild_run_folders(out: Path) -> None:
    """<out>/<section>/<variant>/<study>/results.csv for every run of the paper's plan, holding that
    run's rows of docs/data/<section>/results.csv (the conventions columns dropped, as a run
    writes them)."""
    for job in paper.PLAN:
        src = DOCS / "data" / job.section / "results.csv"
        if not src.exists():
            continue
        rows = [
            r
            for r in read_table(src.parent)
            if r["toe_extension"] == job.toe_extension and r["toe_off"] == job.toe_off
        ]
        if not rows:
            continue
        keys = [k for k in rows[0] if k not in CONVENTION_KEYS]
        folder = job.folder(out) / job.study
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / "results.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys, lineterminator="\n", extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)


def test_publish_only_rewrites_results_md_and_the_section_data_as_committed(tmp_path):
    docs = tmp_path / "docs"
    docs.mkdir()
    shutil.copyfile(DOCS / "results.md", docs / "results.md")
    _rebuild_run_folders(tmp_path / "runs")
    assert cli.main(["paper", "--publish-only", "--out", str(tmp_path / "runs"), "--docs", str(docs)]) == 0
    written = sorted(p.relative_to(docs) for p in docs.rglob("*") if p.is_file())
    sections = {s for s in paper.SECTIONS if (DOCS / "data" / s / "results.csv").exists()}
    assert {str(p) for p in written} == {"results.md"} | {
        f"data/{s}/results.{ext}" for s in sections for ext in ("csv", "md")
    }
    for rel in written:
        assert (docs / rel).read_bytes() == (DOCS / rel).read_bytes(), f"docs/{rel} differs from its data"


def _markdown_table_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("|")]


def _is_paper_section(folder: Path) -> bool:
    parts = folder.relative_to(DOCS / "data").parts
    return len(parts) == 1 and parts[0] in paper.SECTIONS


OTHER_TABLES = sorted(
    p.parent for p in (DOCS / "data").rglob("results.csv") if not _is_paper_section(p.parent)
)


@pytest.mark.parametrize("folder", OTHER_TABLES, ids=lambda p: str(p.relative_to(DOCS / "data")))
def test_each_results_md_table_is_its_results_csv(folder):
    # Cells read back as the values the study wrote (as paper.py reads its runs' files).
    rows = [{k: paper._value(v) for k, v in r.items()} for r in read_table(folder)]
    keys = list(rows[0])
    expected = markdown_table(keys, [[r[k] for k in keys] for r in rows]).splitlines()
    assert _markdown_table_lines((folder / "results.md").read_text()) == expected


# ---------------------------------------------------------------------------------------------
# docs/metastability.md's tables are written by hand from docs/data/metastability/results.json:
# every number printed in them must be the file's value, rounded as printed.

METASTABILITY = DOCS / "metastability.md"
SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")
SWEEP_COLUMNS = (
    ["sd"],
    ["mfpt_3d"],
    ["mfpt_3d_fine"],
    ["mfpt_history"],
    ["mc_mean", ("mc_ci95", 0), ("mc_ci95", 1)],
    ["mc_censored"],
    ["reseat_mean"],
    ["mc_speed"],
    ["lambda2_history"],
    ["mixing_history"],
)
POLICY_COLUMNS = (
    [],  # the mesh, as text
    [],  # the objective
    ["build_seconds"],
    ["mfpt_start"],
    ["mfpt_eigen"],
    ["mixing_time"],
    ["mc_mean", ("mc_ci95", 0), ("mc_ci95", 1)],
    ["mc_speed"],
    ["distance_per_step"],
)


def _table_after(text: str, anchor: str) -> list[list[str]]:
    """The cells of the body rows of the first Markdown table after `anchor`."""
    lines = text[text.index(anchor) :].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    body = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        body.append([c.strip() for c in line.strip("|").split("|")])
    return body


def _printed_numbers(cell: str) -> list[tuple[float, float]]:
    """(number, half a unit of its last printed digit) for each number in a cell: '13.4 [12.7, 14.0]',
    '≥ 1985.9 (capped)', '≥ 20 000 (all capped)', '2.5·10¹³'."""
    import re

    text = re.sub(r"(?<=\d) (?=\d{3}\b)", "", cell.translate(SUPERSCRIPT))  # '20 000' -> '20000'
    out = []
    for mantissa, exponent in re.findall(r"(-?\d+(?:\.\d+)?)(?:·10(-?\d+))?", text):
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        scale = 10.0 ** int(exponent) if exponent else 1.0
        out.append((float(mantissa) * scale, 0.5 * 10.0**-decimals * scale))
    return out


def _check_row(cells: list[str], record: dict, columns) -> None:
    for cell, keys in zip(cells, columns, strict=True):
        if not keys:
            continue
        values = [record[k[0]][k[1]] if isinstance(k, tuple) else record[k] for k in keys]
        printed = _printed_numbers(cell)
        if "all capped" in cell:  # every walk reached the cap: the mean alone, no interval
            values = values[:1]
        assert len(printed) == len(values), (cell, keys)
        for (number, half_unit), value in zip(printed, values):
            assert abs(number - value) <= half_unit * (1 + 1e-9), (
                f"{cell!r}: {keys} is {value} in results.json"
            )


@pytest.mark.parametrize(
    "sweep, anchor",
    [
        ("passive", "**passive**, mean slope −4°:"),
        ("pd_toe_off", "**PD + toe-off** (α_des = 30°, P = 2), mean slope 0°:"),
        ("pd_toe_off_steps", "random **foothold heights**"),
    ],
)
def test_metastability_sweep_tables_print_results_json(sweep, anchor):
    data = json.loads((DOCS / "data" / "metastability" / "results.json").read_text())
    rows = data["sweeps"][sweep]["rows"]
    body = _table_after(METASTABILITY.read_text(), anchor)
    assert len(body) == len(rows)
    for cells, record in zip(body, rows):
        _check_row(cells, record, SWEEP_COLUMNS)


def test_metastability_policy_table_prints_results_json():
    data = json.loads((DOCS / "data" / "metastability" / "results.json").read_text())
    body = _table_after(METASTABILITY.read_text(), "### Distance-optimal against MFPT-optimal policies")
    assert len(body) == len(data["policies"])
    for cells, record in zip(body, data["policies"]):
        assert cells[1].lower() == record["objective"]
        _check_row(cells, record, POLICY_COLUMNS)
