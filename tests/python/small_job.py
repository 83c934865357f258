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
