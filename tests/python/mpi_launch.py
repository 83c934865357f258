"""Running cg_solve alone and under mpirun, for the MPI and PETSc tests (skipped where cg_solve
was built without MPI or mpirun is absent)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path


def cg_solve_version():
    return subprocess.run([cg_solve_path(), "--version"], capture_output=True, text=True).stdout


def need_petsc():
    """Skips the test where cg_solve was built without PETSc."""
    if "PETSc: yes" not in cg_solve_version():
        pytest.skip("cg_solve was built without PETSc")


def mpirun_prefix():
    exe = shutil.which("mpirun")
    if exe is None:
        pytest.skip("mpirun not found")
    if "MPI: yes" not in cg_solve_version():
        pytest.skip("cg_solve was built without MPI")
    # Two cores here and R up to 3: --oversubscribe; CI runs as root. A rank waiting for another
    # yields its core (Open MPI does so by itself only when oversubscribed, not for R = 2).
    flags = ["--oversubscribe", "--bind-to", "none", "--mca", "mpi_yield_when_idle", "1"]
    if os.geteuid() == 0:
        flags.append("--allow-run-as-root")
    return [exe, *flags]


def mpirun(ranks, *args, **kwargs):
    cmd = [*mpirun_prefix(), "-n", str(ranks), cg_solve_path(), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kwargs)


def cg_solve(*args):
    return subprocess.run([cg_solve_path(), *map(str, args)], capture_output=True, text=True, timeout=300)


#: cg_solve alone (PETSc's own one-process MPI: -j2) and over 2 and 3 ranks (-j1), by name: how the
#: PETSc tests launch a configuration.
LAUNCHES = {
    "alone": lambda cfg: cg_solve(cfg, "-j2", "-q"),
    "two_ranks": lambda cfg: mpirun(2, cfg, "-j1", "-q"),
    "three_ranks": lambda cfg: mpirun(3, cfg, "-j1", "-q"),
}


def rank_pids(cfg):
    """{rank: pid} of the cg_solve processes running `cfg` (from /proc: their MPI environment)."""
    pids = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
            environ = (proc / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if not cmdline or not cmdline[0].endswith(b"cg_solve") or str(cfg).encode() not in cmdline:
            continue
        for e in environ:
            if e.startswith(b"OMPI_COMM_WORLD_RANK="):
                pids[int(e.split(b"=")[1])] = int(proc.name)
    return pids


def assert_same_transitions(a, b):
    """The transitions caches at paths a and b (one file or a shard manifest) hold the same rows."""
    ta, tb = cgopt.Transitions.load(str(a)), cgopt.Transitions.load(str(b))
    assert (ta.num_nodes, ta.num_actions, ta.identity) == (tb.num_nodes, tb.num_actions, tb.identity)
    assert (ta.first_node, ta.end_node) == (tb.first_node, tb.end_node) == (0, ta.num_nodes)
    for name in ("successor", "weight", "reward", "outcome"):
        assert np.array_equal(getattr(ta, name), getattr(tb, name)), name


#: summary.json and mfpt.json keys that measure the run, not its result.
TIMING_KEYS = {"seconds", "build_seconds", "solve_seconds", "steps_per_second", "threads", "rss"}


def without_timings(value):
    """A JSON value with the TIMING_KEYS dropped at every level."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def assert_same_run_folder(a: Path, b: Path):
    """Run folders `a` and `b` hold the same files, byte for byte, except config.resolved.ini (its
    own folder), run.lock and the JSON files' timings."""
    names = sorted(p.name for p in a.iterdir() if p.name not in ("run.lock", "config.resolved.ini"))
    assert names == sorted(p.name for p in b.iterdir() if p.name not in ("run.lock", "config.resolved.ini"))
    for name in names:
        if name.endswith(".json"):
            ja, jb = (without_timings(json.loads((d / name).read_text())) for d in (a, b))
            assert ja == jb, name
        else:
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
