"""Result tables and figures of the studies: results.csv, results.md, PNGs, and the generated tables
embedded between marker comments in a hand-written Markdown page (docs/results.md).

Every value is written from the rows the studies return; nothing here computes a result. The text
of a table depends only on the rows (no dates, timings or paths), so a rerun that computes the same
numbers writes the same bytes.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path


def cell(v) -> str:
    """A value as a Markdown table cell: floats to 3 significant digits (whole numbers from 1000 on)."""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def columns_of(rows: list[dict]) -> list[str]:
    """Every key of the rows, in order of first appearance."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    return keys


def markdown_table(header: list[str], body: list[list]) -> str:
    """A Markdown table (cells already text, or formatted with :func:`cell`)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c if isinstance(c, str) else cell(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


def write_table(
    folder: Path, rows: list[dict], title: str, notes: str = "", conventions: dict | None = None
) -> None:
    """<folder>/results.csv (every key of the rows, in order of first appearance) and results.md
    (a title, the model's contact conventions if given, the notes and the table)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if not rows:
        return
    keys = columns_of(rows)
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    lines = [f"# {title}", ""]
    if conventions:
        lines += ["Model: " + ", ".join(f"{k} = {v}" for k, v in conventions.items()) + ".", ""]
    if notes:
        lines += [notes, ""]
    lines.append(markdown_table(keys, [[r.get(k, "") for k in keys] for r in rows]))
    (folder / "results.md").write_text("\n".join(lines) + "\n")


def read_table(folder: Path) -> list[dict]:
    """The rows of <folder>/results.csv as dicts of strings."""
    with open(Path(folder) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def csv_number(v) -> float:
    """A results.csv cell (text, or a number already) as a float; an empty cell is NaN."""
    return float(v) if v not in ("", None) else float("nan")


def savefig(fig, path: Path, dpi: int = 80) -> None:
    """Write a matplotlib Figure (PNG metadata without the software version, so reruns match)."""
    fig.savefig(path, dpi=dpi, metadata={"Software": None})


def save_front(fig, ax, title: str, path: Path) -> None:
    """A cost-of-transport front's last touches (x from 0, grid, legend, small title), saved."""
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    savefig(fig, path)


# ---------------------------------------------------------------------------------------------
# Generated tables inside hand-written Markdown


MARKER = "cgopt-experiments"


def markers(name: str) -> tuple[str, str]:
    """The comments that open and close the generated table `name`."""
    return f"<!-- {MARKER}:{name}:begin -->", f"<!-- {MARKER}:{name}:end -->"


def marked_names(text: str) -> list[str]:
    """The names of the generated tables a page has markers for, in order."""
    return re.findall(rf"<!-- {MARKER}:([A-Za-z0-9_]+):begin -->", text)


def replace_marked(text: str, name: str, content: str) -> str:
    """`text` with what lies between the markers of `name` replaced by `content` (the markers stay).
    Raises ValueError if the page has not exactly one pair of them."""
    begin, end = markers(name)
    pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.S)
    found = pattern.findall(text)
    if len(found) != 1:
        raise ValueError(f"expected one '{begin}' ... '{end}' pair, found {len(found)}")
    return pattern.sub(lambda _: f"{begin}\n{content.rstrip()}\n{end}", text)
