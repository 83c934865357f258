import math

import pytest

import cgopt


@pytest.fixture
def paper_model():
    return cgopt.ModelParams()


@pytest.fixture
def tight():
    """Simulator parameters tight enough for Newton on the step-to-step map."""
    return cgopt.SimulatorParams(cgopt.IntegratorParams(rtol=1e-11, atol=1e-12))


def deg(x):
    return math.radians(x)


def cg_solve_path():
    """The cg_solve executable: $CGOPT_CG_SOLVE, beside this Python (the venv), or on PATH."""
    import os
    import shutil
    import sys
    from pathlib import Path

    for c in (
        os.environ.get("CGOPT_CG_SOLVE"),
        str(Path(sys.executable).parent / "cg_solve"),
        shutil.which("cg_solve"),
    ):
        if c and Path(c).exists():
            return c
    pytest.skip("cg_solve not found (set CGOPT_CG_SOLVE)")


def run_with_address_space_cap(code, cap_bytes=1 << 30):
    """Runs the Python `code` in a subprocess whose address space is capped (RLIMIT_AS, `ulimit -v`;
    default 1 GB), so that a test of a huge allocation can never take the machine; returns the
    CompletedProcess (text output)."""
    import subprocess
    import sys

    prologue = f"import resource\nresource.setrlimit(resource.RLIMIT_AS, ({cap_bytes}, {cap_bytes}))\n"
    return subprocess.run(
        [sys.executable, "-c", prologue + code], capture_output=True, text=True, timeout=120
    )
