import math

import pytest

import cgopt


def pytest_collection_modifyitems(config, items):
    """The files with a test marked ``slow`` (several seconds) run first, each file's tests kept
    together and in order. pytest-xdist's worksteal scheduler hands each worker a contiguous block
    of the collected tests and lets an idle worker take the unstarted end of another's block; a long
    test collected late would run alone at the end while the other core idles (longest-first
    scheduling). Whole files move, not single tests, so that a file's module-scoped fixtures are
    not built a second time when the run comes back to it."""
    slow_files = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow_files)  # a stable sort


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


def held_build_env(ready, hold, rank=None):
    """The environment for a cg_solve whose transition build stops at a known point and waits for a
    signal (cg_solve's test hold, docs/cg_solve.md): hold is "nodes:N" or "records:N"; the rank that
    holds writes "<nodes built> <checkpoint records>" to "<ready>.<rank>" first. rank: only that
    rank of an mpirun job holds (None: every rank)."""
    import os

    env = dict(os.environ, CGOPT_TEST_HOLD_BUILD=hold, CGOPT_TEST_HOLD_READY=str(ready))
    if rank is not None:
        env["CGOPT_TEST_HOLD_RANK"] = str(rank)
    return env


def wait_until_held(proc, ready_files, timeout=120.0):
    """Waits until every ready file exists (the build is held there) and returns their
    (nodes built, checkpoint records); fails if the process ends or the time runs out first."""
    import time

    deadline = time.time() + timeout
    while not all(f.exists() for f in ready_files):
        if proc.poll() is not None:
            pytest.fail(f"cg_solve ended (status {proc.returncode}) before its build was held")
        if time.time() > deadline:
            proc.kill()
            pytest.fail(f"the build was not held within {timeout} s")
        time.sleep(0.01)
    return [tuple(int(v) for v in f.read_text().split()) for f in ready_files]


def start_refinement(cmd):
    """Starts `cmd`, a cg_solve on a refined mesh (or mpirun of one), and reads its stderr until it
    reports its first round ("refine: N nodes, ..."): (the process, the lines read). The caller
    interrupts it, then reads the rest with communicate()."""
    import subprocess

    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = []
    for line in p.stderr:
        seen.append(line)
        if line.startswith("refine: ") and " nodes, " in line:
            break
    return p, seen


def interrupt_refinement(cfg):
    """cg_solve `cfg` (a refined mesh; 2 threads, no periodic save) sent SIGINT once it reports its
    first round: it ends with status 130 saying that its refinement is saved. Returns its stderr
    and the number of finished rounds it says are saved."""
    import signal

    p, seen = start_refinement([cg_solve_path(), str(cfg), "--threads", "2", "--checkpoint-interval", "1000"])
    p.send_signal(signal.SIGINT)
    err = "".join(seen) + p.communicate(timeout=300)[1]
    assert p.returncode == 130, err
    assert "stepped rows are saved in" in err and "running again resumes there" in err
    return err, int(err.split("interrupted during the refinement: its ")[1].split()[0])
