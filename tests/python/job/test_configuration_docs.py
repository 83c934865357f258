"""docs/configuration.md lists every key as the parameter descriptions define them."""

import re
from pathlib import Path

import cgopt

DOC = Path(__file__).resolve().parents[3] / "docs" / "configuration.md"


def test_the_configuration_reference_is_current():
    text = DOC.read_text()
    block = re.search(r"## Every key with its default\n\n```ini\n(.*?)```", text, re.S)
    assert block, "docs/configuration.md lost its ```ini block of every key"
    expected = cgopt.Config.parse("", "<defaults>").to_ini(every_key=True)  # as cg_solve --defaults
    assert block.group(1) == expected, (
        "docs/configuration.md is stale: replace its ```ini block with the output of `cg_solve --defaults`"
    )
