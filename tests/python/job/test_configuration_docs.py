"""docs/configuration.md lists every key as the parameter descriptions define them."""

import re
from pathlib import Path

import pytest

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


def test_a_resolved_configuration_with_every_option_set_reads_back():
    # The reader refuses lines longer than 198 characters; a key whose help would make its line
    # longer (an option written only when set, such as the cost-of-transport objective) has its
    # help on comment lines above it.
    texts = [
        "[control]\nobjective = cost_of_transport\nwork_weight = 2\n[trial]\ncontroller = policy_nearest\n",
        "[terrain]\ntype = stochastic\n[stochastic]\nobjective = steps\n[trial]\ncontroller = policy_nearest\n"
        "[mesh]\nrefine = mfpt_and_fall\nrefine_unreachable = no_information\n",
    ]
    for text in texts:
        for every_key in (False, True):
            resolved = cgopt.Config.parse(text, "set.ini").to_ini(every_key=every_key)
            assert max(len(line) for line in resolved.splitlines()) <= 198
            again = cgopt.Config.parse(resolved, "resolved.ini")
            assert again.to_ini(every_key=every_key) == resolved
    cost = cgopt.Config.parse(texts[0], "set.ini").to_ini()
    assert (
        "\n; what the optimal policy maximises per step" in cost
        and "\nobjective = cost_of_transport\n" in cost
    )


def test_a_value_too_long_for_a_line_is_refused_by_name():
    long_dir = "runs/" + "d" * 200
    cfg = cgopt.Config.parse(f"[output]\ndir = {long_dir[:150]}\n", "ok.ini")
    assert cgopt.Config.parse(cfg.to_ini(), "resolved.ini").output_dir == long_dir[:150]
    cfg.output_dir = long_dir
    with pytest.raises(ValueError, match=r"\[output\] dir: the value is too long for a configuration line"):
        cfg.to_ini()
