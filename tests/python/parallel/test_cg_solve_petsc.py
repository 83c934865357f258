"""[solver] method = petsc (docs/mpi.md): inexact policy iteration on PETSc gives the in-process
solver's values to the solvers' tolerance and its policy wherever the choice is not a near-tie,
alone (PETSc's own one-process MPI) and over 2 and 3 ranks; refused by name where it cannot run.
Skipped where cg_solve was built without PETSc."""

import json
import os
import shutil
import signal
import subprocess
import time

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path
from mpi_launch import (
    LAUNCHES,
    assert_same_transitions,
    cg_solve,
    mpirun,
    mpirun_prefix,
    need_petsc,
    rank_pids,
)
from small_job import small_job_template

JOB = small_job_template(
    {
        "mesh": {"x1_count": 14},
        "terrain": {"type": "preset", "preset": "{preset}"},
        "solver": {"method": "{method}"},
        "trial": {"start": "best_node"},
    }
)
GAMMA = 0.99  # the default


@pytest.fixture(scope="module", params=["rough", "flat_gaps"])
def reference(request, tmp_path_factory):
    """The in-process solve (method = modified_pi, one process) of a small job on a rough terrain."""
    need_petsc()
    tmp = tmp_path_factory.mktemp(f"petsc_{request.param}")
    cfg = tmp / "mpi.ini"
    cfg.write_text(JOB.format(preset=request.param, method="modified_pi", dir=tmp / "mpi"))
    r = cg_solve(cfg, "-j2", "-q")
    assert r.returncode == 0, r.stderr
    return tmp, request.param


def _run_petsc(reference, name, launch):
    """A PETSc solve of the reference's job on its transitions (copied: no build)."""
    tmp, preset = reference
    run = tmp / name
    run.mkdir()
    shutil.copy(tmp / "mpi" / "transitions.trn", run / "transitions.trn")
    cfg = tmp / f"{name}.ini"
    cfg.write_text(JOB.format(preset=preset, method="petsc", dir=run))
    r = launch(cfg)
    assert r.returncode == 0, r.stderr
    return run


def _load(run):
    summary = json.loads((run / "summary.json").read_text())
    return summary, np.load(run / "value.npy"), np.load(run / "policy.npy")


@pytest.mark.parametrize("launch", LAUNCHES)
def test_the_petsc_solve_gives_the_in_process_values_and_policy(reference, launch):
    tmp, _ = reference
    ref_summary, ref_value, ref_policy = _load(tmp / "mpi")
    summary, value, policy = _load(_run_petsc(reference, launch, LAUNCHES[launch]))
    solve = summary["solve"]
    assert solve["method"] == "petsc" and solve["converged"]
    assert solve["processes"] == {"alone": 1, "two_ranks": 2, "three_ranks": 3}[launch]
    assert solve["evaluation_steps"] > 0  # Krylov iterations
    assert summary["transitions"]["source"] == "cache"
    # Each solve is within gamma / (1 - gamma) * residual of the fixed point.
    bound = GAMMA / (1 - GAMMA) * (solve["residual"] + ref_summary["solve"]["residual"])
    assert np.abs(value - ref_value).max() <= bound
    assert ref_value.max() > 1.0  # a policy that walks, not an all-zero agreement
    # Where the policies differ, the two actions are worth the same to within the bound.
    T = cgopt.Transitions.load(str(tmp / "mpi" / "transitions.trn"))
    succ, w = T.successor, T.weight.astype(float)
    q = T.reward + GAMMA * (w * ref_value[np.maximum(succ, 0)]).sum(axis=2)
    q[succ[:, :, 0] < 0] = 0.0  # falls
    nodes = np.flatnonzero(policy != ref_policy)
    assert len(nodes) <= 0.001 * len(policy)
    rows = np.arange(len(policy))
    gap = q[rows, ref_policy] - q[rows, policy]
    assert np.all(np.abs(gap[nodes]) <= 2 * bound)
    # The walking set, from the policy's rows gathered over the ranks, is that of the whole MDP.
    walking = np.load(tmp / launch / "walking.npy").astype(bool)
    assert np.array_equal(walking, cgopt.walking_set(T, policy))
    assert summary["solve"]["walking_nodes"] == walking.sum()
    # The trial follows the same policy.
    assert summary["trial"]["steps"] == ref_summary["trial"]["steps"]


@pytest.mark.slow
def test_a_petsc_solve_over_two_ranks_after_their_own_build(reference, tmp_path):
    """Build and solve in one mpirun: each rank solves on the rows it built, which never leave it;
    the cache is their shards."""
    tmp, preset = reference
    cfg = tmp_path / "both.ini"
    cfg.write_text(JOB.format(preset=preset, method="petsc", dir=tmp_path / "both"))
    r = mpirun(2, cfg, "-j1", "-q")
    assert r.returncode == 0, r.stderr
    assert_same_transitions(tmp_path / "both" / "transitions.trn", tmp / "mpi" / "transitions.trn")
    ref_summary, ref_value, _ = _load(tmp / "mpi")
    summary, value, _ = _load(tmp_path / "both")
    assert "gather_seconds" not in summary["transitions"]  # no rows went to rank 0
    assert len(summary["transitions"]["shards"]) == 2
    assert summary["transitions"]["outcomes"] == ref_summary["transitions"]["outcomes"]  # summed over ranks
    assert summary["transitions"]["memory_bytes"] == ref_summary["transitions"]["memory_bytes"]
    bound = GAMMA / (1 - GAMMA) * (summary["solve"]["residual"] + ref_summary["solve"]["residual"])
    assert np.abs(value - ref_value).max() <= bound


@pytest.mark.slow
def test_a_sharded_cache_serves_another_number_of_ranks_and_one_process(reference, tmp_path):
    """The shards of a 3-rank build: read by 2 ranks (other node ranges, rows from two shards)
    and by one process (every row), without a rebuild."""
    tmp, preset = reference
    run = tmp_path / "three"
    cfg = tmp_path / "three.ini"
    cfg.write_text(JOB.format(preset=preset, method="petsc", dir=run))
    assert mpirun(3, cfg, "-j1", "-q", "--stage", "build").returncode == 0
    ref_summary, ref_value, _ = _load(tmp / "mpi")
    for launch in (lambda c: mpirun(2, c, "-j1", "-q"), lambda c: cg_solve(c, "-j2", "-q")):
        r = launch(cfg)
        assert r.returncode == 0, r.stderr
        summary, value, _ = _load(run)
        assert summary["transitions"]["source"] == "cache"
        bound = GAMMA / (1 - GAMMA) * (summary["solve"]["residual"] + ref_summary["solve"]["residual"])
        assert np.abs(value - ref_value).max() <= bound
    assert len(list(run.glob("transitions.trn.shard.*"))) == 3  # a cache that was read is kept


def test_the_solve_stage_alone_over_two_ranks_on_a_one_process_cache(reference):
    """--stage solve: each rank reads its own rows from the one-process cache and builds nothing."""
    tmp, _ = reference
    run = _run_petsc(reference, "solve_stage", lambda cfg: mpirun(2, cfg, "-j1", "-q", "--stage", "solve"))
    ref_summary, ref_value, ref_policy = _load(tmp / "mpi")
    summary, value, policy = _load(run)
    assert summary["stages"] == {"build": False, "solve": True, "simulate": False}
    assert summary["solve"]["processes"] == 2 and "trial" not in summary
    bound = GAMMA / (1 - GAMMA) * (summary["solve"]["residual"] + ref_summary["solve"]["residual"])
    assert np.abs(value - ref_value).max() <= bound
    assert not list(run.glob("*.partial*"))  # no rank built


@pytest.mark.slow
def test_a_rank_interrupted_during_the_petsc_solve_stops_every_rank_alike(tmp_path):
    """SIGTERM to rank 1 alone: both ranks stop after the same greedy step, status 130, no policy."""
    need_petsc()
    run = tmp_path / "stop"
    cfg = tmp_path / "stop.ini"
    # Flat ground (a long horizon), one unpreconditioned GMRES iteration per evaluation and an
    # unreachable tol: the solve runs until it is stopped.
    method = "petsc\ngamma = 0.9999\ntol = 1e-14\nmax_iterations = 1000000"
    cfg.write_text(
        JOB.format(preset="flat_gaps", method=method, dir=run).replace("type = preset", "type = flat")
    )
    env = dict(os.environ, PETSC_OPTIONS="-pc_type none -ksp_max_it 1")
    p = subprocess.Popen(
        [*mpirun_prefix(), "-n", "2", cg_solve_path(), str(cfg), "-j1", "-v"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    lines = []
    deadline = time.time() + 120
    while time.time() < deadline:
        line = p.stderr.readline()
        lines.append(line)
        if not line or "solve: sweep 20 " in line:
            break
    pids = rank_pids(cfg)
    assert p.poll() is None and 1 in pids, "".join(lines)
    os.kill(pids[1], signal.SIGTERM)
    err = "".join(lines) + p.communicate(timeout=120)[1]
    assert p.returncode == 130, err
    assert "(rank 1): interrupted during the PETSc solve" in err
    assert "(rank 0): interrupted during the PETSc solve" in err
    assert "MPI_ABORT" not in err
    assert not (run / "policy.npy").exists()
