"""docs/variable_mesh.md's measured tables re-render from the data committed beside them
(docs/data/variable_mesh/results.json, written by cgopt_experiments.rimless_refinement), and the
page quotes them as rendered. No experiment runs."""

import json
from pathlib import Path

from cgopt_experiments import rimless_refinement

DOCS = Path(__file__).resolve().parents[3] / "docs"


def test_results_md_and_the_page_show_the_committed_results():
    results = json.loads((DOCS / "data" / "variable_mesh" / "results.json").read_text())
    rendered = rimless_refinement.markdown(results)
    assert rendered == (DOCS / "data" / "variable_mesh" / "results.md").read_text()
    page = (DOCS / "variable_mesh.md").read_text()
    tables = [block for block in rendered.split("\n\n") if block.startswith("|")]
    assert len(tables) == 2
    for table in tables:
        assert table.strip() in page
