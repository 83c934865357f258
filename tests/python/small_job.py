"""The small cg_solve job the tests share (tests/data/small_job.ini): one file, so that the tests of
cg_solve, its MPI and PETSc runs, robustness and scripts/sanitize.sh all run the same job, each
changing only what it tests."""

from __future__ import annotations

import configparser
from pathlib import Path

SMALL_JOB_INI = Path(__file__).resolve().parents[1] / "data" / "small_job.ini"


def small_job_template(overrides: dict[str, dict[str, object]] | None = None) -> str:
    """The small job as INI text for ``str.format``: every key of tests/data/small_job.ini with
    ``overrides`` ({section: {key: value}}; a value may itself be a ``{field}``) applied, new
    sections and keys appended, and ``[output] dir = {dir}``."""
    ini = configparser.ConfigParser(interpolation=None)
    ini.optionxform = str  # keys as written
    ini.read(SMALL_JOB_INI)
    sections = {s: dict(ini[s]) for s in ini.sections()}
    for section, keys in (overrides or {}).items():
        sections.setdefault(section, {}).update({k: str(v) for k, v in keys.items()})
    sections["output"]["dir"] = "{dir}"
    return "".join(
        f"[{s}]\n" + "".join(f"{k} = {v}\n" for k, v in keys.items()) for s, keys in sections.items()
    )


#: A small refined-MDP job (1800 uniform nodes: 12 x 6 x 5 x 5 on narrowed X2m, X3m, X4m ranges;
#: 3 set points; the rough preset at 0.25; an 8 s trial from the flat gait), as INI text for
#: ``str.format`` with ``refine`` (its [mesh] refine lines), ``controller``, ``start`` (more
#: [trial] lines) and ``dir``: the refined MDP's cg_solve tests and their PETSc ones run it.
SMALL_REFINED_MDP = """
[terrain]
preset = rough
scale = 0.25
[mesh]
x1_count = 12
x2_count = 6
x2_min = -0.75
x2_max = -0.2
dtheta1_count = 5
dtheta1_min = -2.4
dtheta1_max = -0.6
dtheta2_count = 5
dtheta2_min = 0
dtheta2_max = 2.8
{refine}
[actions]
alpha_min_deg = 25
alpha_max_deg = 35
alpha_count = 3
[trial]
controller = {controller}
duration = 8
{start}
[initial]
x2 = -0.4916
dtheta1 = -1.0293
dtheta2 = 0.6516
[output]
dir = {dir}
"""
