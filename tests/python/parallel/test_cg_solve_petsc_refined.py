"""A refined MDP solved on PETSc ([mesh] refine with [solver] method = petsc, docs/variable_mesh.md):
each round's solve runs over every rank, alone and over 2 and 3 ranks, and the refinement then
splits the boxes an in-process solve has it split, with its policy and its values to the solvers'
tolerance; an interruption inside a round's PETSc solve stops every rank alike with the
refinement saved, which the next run of as many ranks takes up and a run of another number does
not (a PETSc refinement stopped between rounds and resumed to its end: test_cg_solve_mpi_refined.py). Skipped where cg_solve was built without PETSc."""

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path
from mpi_launch import LAUNCHES, cg_solve, mpirun, mpirun_prefix, need_petsc, rank_pids
from small_job import SMALL_REFINED_MDP

# The refined-MDP job of tests/python/small_job.py, every marked box split in each of two rounds
# (growth 20, a budget never reached): the tree then depends on which boxes are marked, not on
# the order of their scores, which a solve to a tolerance can swap where two are within it.
REFINE = "refine = policy_and_fall\nrefine_budget_nodes = 50000\nrefine_rounds = {rounds}\nrefine_growth = 20"
GAMMA = 0.99  # the default


def _write(tmp, name, method, flat=False, rounds=2):
    cfg = tmp / f"{name}.ini"
    text = SMALL_REFINED_MDP.format(
        refine=REFINE.format(rounds=rounds), controller="policy_barycentric", start="", dir=tmp / name
    )
    if flat:
        assert "preset = rough\nscale = 0.25" in text
        text = text.replace("preset = rough\nscale = 0.25", "type = flat")
    cfg.write_text(text + f"[solver]\nmethod = {method}\n")
    return cfg


def _load(run, spec):
    """The run's summary and its nodes' points, values and policy, the nodes sorted by their point
    (the order of the splits, and so the nodes' numbers, follow the scores); `spec` is its mesh."""
    summary = json.loads((run / "summary.json").read_text())
    tree = cgopt.VariableMesh.from_splits(spec, np.load(run / "mesh_splits.npy"))
    points = np.asarray(tree.node_points())
    order = np.lexsort(points.T[::-1])
    return summary, points[order], np.load(run / "value.npy")[order], np.load(run / "policy.npy")[order]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The refinement with the in-process solver (modified_pi, one process)."""
    need_petsc()
    tmp = tmp_path_factory.mktemp("petsc_refined")
    r = cg_solve(_write(tmp, "in_process", "modified_pi"), "-j2", "-q")
    assert r.returncode == 0, r.stderr
    return tmp


@pytest.mark.parametrize("launch", LAUNCHES)
def test_a_petsc_refinement_splits_the_in_process_boxes_with_its_policy_and_values(reference, launch):
    spec = cgopt.load_config(reference / "in_process.ini").mesh  # every run's
    ref_summary, ref_points, ref_value, ref_policy = _load(reference / "in_process", spec)
    r = LAUNCHES[launch](_write(reference, launch, "petsc"))
    assert r.returncode == 0, r.stderr
    summary, points, value, policy = _load(reference / launch, spec)
    solve = summary["solve"]
    assert solve["method"] == "petsc" and solve["converged"] and solve["evaluation_steps"] > 0
    assert solve["processes"] == {"alone": 1, "two_ranks": 2, "three_ranks": 3}[launch]
    rounds = [(x["nodes"], x["marked"], x["splits"]) for x in summary["refine"]["rounds"]]
    assert rounds == [(x["nodes"], x["marked"], x["splits"]) for x in ref_summary["refine"]["rounds"]]
    assert len(rounds) == 3 and rounds[-1][0] > 3 * rounds[0][0]  # two rounds of splits
    assert all(marked == splits for _, marked, splits in rounds)  # each of every marked box
    np.testing.assert_array_equal(points, ref_points)  # the same tree
    # Each solve is within gamma / (1 - gamma) * residual of the fixed point.
    bound = GAMMA / (1 - GAMMA) * (solve["residual"] + ref_summary["solve"]["residual"])
    assert np.abs(value - ref_value).max() <= bound and ref_value.max() > 1.0
    np.testing.assert_array_equal(policy, ref_policy)  # measured: no near-tie here
    trial, ref_trial = (
        {k: v for k, v in s["trial"].items() if k != "seconds"} for s in (summary, ref_summary)
    )
    assert trial == ref_trial  # the same walk


def test_a_petsc_refinement_over_two_ranks_is_reproducible(tmp_path):
    # The same ranks give the same bits: the partition, and so the preconditioner, is the same.
    need_petsc()
    for name in ("first", "again"):
        assert mpirun(2, _write(tmp_path, name, "petsc"), "-j1", "-q").returncode == 0
    for name in ("mesh_splits.npy", "value.npy", "policy.npy", "steps.csv"):
        assert (tmp_path / "again" / name).read_bytes() == (tmp_path / "first" / name).read_bytes()


def _start(cfg, ranks):
    """cg_solve -v over `ranks` ranks with a PETSc solve that runs until it is stopped: one
    unpreconditioned GMRES iteration per evaluation (PETSC_OPTIONS), an unreachable tol."""
    env = dict(os.environ, PETSC_OPTIONS="-pc_type none -ksp_max_it 1")
    return subprocess.Popen(
        [*mpirun_prefix(), "-n", str(ranks), cg_solve_path(), str(cfg), "-j1", "-v"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _read_until(p, marker, timeout=120):
    """p's stderr up to the first line holding `marker` (or its end)."""
    lines = []
    deadline = time.time() + timeout
    while time.time() < deadline:
        line = p.stderr.readline()
        lines.append(line)
        if not line or marker in line:
            break
    return "".join(lines)


def _stop(p, cfg, rank, seen):
    """SIGTERM to `rank` alone of the running `p`; its whole stderr."""
    pids = rank_pids(cfg)
    assert p.poll() is None and rank in pids, seen
    os.kill(pids[rank], signal.SIGTERM)
    return seen + p.communicate(timeout=120)[1]


@pytest.mark.slow
def test_a_rank_interrupted_in_a_rounds_petsc_solve_stops_every_rank_and_as_many_ranks_resume(tmp_path):
    need_petsc()
    run = tmp_path / "stop"
    # Flat ground (a long horizon) and gamma 0.9999: the first round's solve converges, the
    # second's (3384 nodes) runs until it is stopped.
    method = "petsc\ngamma = 0.9999\ntol = 1e-14\nmax_iterations = 1000000"
    cfg = _write(tmp_path, "stop", method, flat=True, rounds=1)
    p = _start(cfg, 2)
    err = _stop(p, cfg, 1, _read_until(p, "refine: 1800 nodes") + _read_until(p, "solve: sweep 20 "))
    assert p.returncode == 130, err
    assert "refine: 1800 nodes" in err  # the first round is over: the stop came in the second's solve
    assert "(rank 0): interrupted during the refinement" in err and "MPI_ABORT" not in err
    assert sorted(x.name for x in run.iterdir()) == ["config.resolved.ini", "refine.partial", "run.lock"]
    saved = (run / "refine.partial").read_bytes()
    # As many ranks resume it; three ranks would partition the solve otherwise: not used.
    for ranks, said in ((3, "is of another configuration: not used"), (2, "resuming from")):
        p = _start(cfg, ranks)
        err = _stop(p, cfg, 0, _read_until(p, "refine: "))
        assert said in err and p.returncode == 130, err
        (run / "refine.partial").write_bytes(saved)
