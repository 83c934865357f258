"""cg_solve under mpirun (docs/mpi.md): the transition build split over R ranks is bit-identical to
the one-process build for R = 1, 2, 3 (each rank writes its shard of the cache); a killed rank's run
resumes from every rank's checkpoint; what cannot be distributed is refused by name. Skipped where cg_solve was built without MPI or
mpirun is absent."""

import json
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path, held_build_env, wait_until_held
from mpi_launch import assert_same_transitions, cg_solve, mpirun, mpirun_prefix, rank_pids
from small_job import small_job_template

JOB = small_job_template({"mesh": {"x1_count": "{x1}"}})


def job(tmp_path, name, x1=14):
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(JOB.format(x1=x1, dir=tmp_path / name))
    return cfg, tmp_path / name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The one-process run (no mpirun) of the job (7168 nodes): its cache file, value and trial."""
    tmp = tmp_path_factory.mktemp("mpi_reference")
    cfg, run = job(tmp, "one_process")
    r = cg_solve(cfg, "-j2", "-q")
    assert r.returncode == 0, r.stderr
    return run


@pytest.fixture(scope="module")
def over_ranks(tmp_path_factory):
    """run(R): the job run under mpirun over R ranks into a folder holding a stale checkpoint and a
    stale shard of other R: (its folder, the CompletedProcess, the stale shard's path). Each R runs
    once for the module: its test checks the run; the second run's test reuses the cache of R = 2."""
    runs = {}

    def run_over(ranks):
        if ranks not in runs:
            cfg, run = job(tmp_path_factory.mktemp(f"over_{ranks}_ranks"), f"r{ranks}")
            run.mkdir()
            stale = run / "transitions.trn.partial.0of5"  # left by an interrupted run with another R
            stale.write_bytes(b"CGOPTCKP")
            stale_shard = run / "transitions.trn.shard.4of5"  # of an earlier build with another R
            stale_shard.write_bytes(b"CGOPTTRN")
            runs[ranks] = run, mpirun(ranks, cfg, "-j1"), stale_shard
        return runs[ranks]

    return run_over


@pytest.mark.slow
@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_a_build_over_r_ranks_is_bit_identical_to_one_process(reference, over_ranks, ranks):
    run, r, stale_shard = over_ranks(ranks)
    assert r.returncode == 0, r.stderr
    if ranks == 1:  # one rank writes one file, as one process does
        assert (run / "transitions.trn").read_bytes() == (reference / "transitions.trn").read_bytes()
    else:  # each rank its shard, rank 0 the manifest: the same rows
        assert (run / "transitions.trn").read_bytes()[:8] == b"CGOPTSHD"
        assert_same_transitions(run / "transitions.trn", reference / "transitions.trn")
    assert not stale_shard.exists()
    # Rank 0 ran the later stages: the same policy and trial as one process.
    for name in ("value.npy", "policy.npy", "steps.csv"):
        assert (run / name).read_bytes() == (reference / name).read_bytes(), name
    info = json.loads((run / "summary.json").read_text())["transitions"]
    nodes = 14 * 8 * 8 * 8
    assert info["processes"] == ranks
    if ranks > 1:
        bounds = [(k["first_node"], k["end_node"]) for k in info["ranks"]]
        assert bounds[0][0] == 0 and bounds[-1][1] == nodes
        assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))
        assert sum(k["built_nodes"] for k in info["ranks"]) == nodes == info["built_nodes"]
        assert all(k["max_rss_bytes"] > 0 and k["build_seconds"] > 0 for k in info["ranks"])
        shards = [run / f"transitions.trn.shard.{r}of{ranks}" for r in range(ranks)]
        assert info["shards"] == [str(f) for f in shards]
        for f, (first, end) in zip(shards, bounds):  # each holds its rank's nodes
            t = cgopt.Transitions.load(str(f))
            assert (t.first_node, t.end_node) == (first, end)
        assert info["gather_seconds"] >= 0  # an in-process solve: the rows went to rank 0
    assert not list(run.glob("*.partial*"))  # every checkpoint is gone once cached, stale ones too
    # Only rank 0 speaks (its progress, then the summary).
    if ranks > 1:
        assert f"build (rank 0 of {ranks})" in r.stderr
        assert "rank 1" not in r.stderr


@pytest.mark.slow
def test_a_second_run_under_mpirun_reuses_the_cache(reference, over_ranks, tmp_path):
    # The cache (the manifest and its shards) that a first run over two ranks built.
    first, first_run, _ = over_ranks(2)
    assert first_run.returncode == 0, first_run.stderr
    cfg, run = job(tmp_path, "again")
    run.mkdir()
    for f in first.glob("transitions.trn*"):
        shutil.copy(f, run / f.name)
    r = mpirun(2, cfg, "-j1")
    assert r.returncode == 0, r.stderr
    assert json.loads((run / "summary.json").read_text())["transitions"]["source"] == "cache"
    assert (run / "steps.csv").read_bytes() == (reference / "steps.csv").read_bytes()


@pytest.mark.slow
def test_a_killed_rank_resumes_with_every_finished_node_of_every_rank(reference, tmp_path):
    cfg, run = job(tmp_path, "killed")  # 3584 nodes (224 chunks) per rank: the holds are mid-build
    partials = [run / f"transitions.trn.partial.{r}of2" for r in range(2)]
    # With a checkpoint interval of 0 each rank appends a record after each of its chunks (one
    # thread); both ranks hold once their checkpoints have 4 records each (cg_solve's test hold);
    # rank 1 is killed there, for certain mid-build with records on both ranks, however fast the
    # machine.
    p = subprocess.Popen(
        [
            *mpirun_prefix(),
            "-n",
            "2",
            cg_solve_path(),
            str(cfg),
            "-j1",
            "-q",
            "--checkpoint-interval",
            "0",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=held_build_env(tmp_path / "ready", "records:4"),
    )
    held = wait_until_held(p, [tmp_path / "ready.0", tmp_path / "ready.1"])
    assert all(records >= 4 for _, records in held)
    pids = rank_pids(cfg)
    assert 1 in pids, pids
    os.kill(pids[1], signal.SIGKILL)
    assert p.wait(timeout=60) != 0  # mpirun ends the job when a rank dies
    assert all(f.exists() for f in partials) and not (run / "transitions.trn").exists()

    r = mpirun(2, cfg, "-j1", "--stage", "build")
    assert r.returncode == 0, r.stderr
    info = json.loads((run / "summary.json").read_text())["transitions"]
    assert info["source"] == "resumed"
    assert all(k["resumed_nodes"] > 0 for k in info["ranks"]), info["ranks"]
    assert not any(f.exists() for f in partials)
    assert_same_transitions(run / "transitions.trn", reference / "transitions.trn")


@pytest.mark.slow
def test_a_rank_interrupted_alone_stops_every_rank_alike_and_the_run_resumes(tmp_path):
    cfg, run = job(tmp_path, "sigterm")  # 3584 nodes (224 chunks) per rank
    # Rank 1 alone holds, once its checkpoint has 2 records (cg_solve's test hold; a checkpoint
    # interval of 0: a record after each chunk), and is sent SIGTERM there; rank 0 builds its whole
    # share meanwhile.
    p = subprocess.Popen(
        [*mpirun_prefix(), "-n", "2", cg_solve_path(), str(cfg), "-j1", "--checkpoint-interval", "0"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=held_build_env(tmp_path / "ready", "records:2", rank=1),
    )
    [(built, _)] = wait_until_held(p, [tmp_path / "ready.1"])
    pids = rank_pids(cfg)
    assert 1 in pids, pids
    os.kill(pids[1], signal.SIGTERM)  # as Ctrl-C, but to rank 1 only
    err = p.communicate(timeout=300)[1]
    # Rank 0 finished its share, then both stopped alike: no MPI_Abort, status 130.
    assert p.returncode == 130, err
    assert "(rank 1): interrupted during the transition build" in err
    assert "(rank 0): stopped: another rank was interrupted or failed" in err
    assert "MPI_ABORT" not in err
    r = mpirun(2, cfg, "-j1", "--stage", "build")
    assert r.returncode == 0, r.stderr
    ranks = json.loads((run / "summary.json").read_text())["transitions"]["ranks"]
    assert ranks[0]["resumed_nodes"] == ranks[0]["end_node"] - ranks[0]["first_node"]  # all of rank 0's
    assert ranks[1]["resumed_nodes"] == built  # one thread: what rank 1 had finished when it stopped
    assert 0 < built < ranks[1]["end_node"] - ranks[1]["first_node"]


STOCHASTIC = """
[terrain]
type = stochastic
[stochastic]
model = slope
mean_slope_deg = 0
slope_sd_deg = 2
samples = 4
[walks]
walks = 50
[mesh]
x2_count = 8
dtheta1_count = 7
dtheta2_count = 7
[actions]
alpha_min_deg = 25
alpha_max_deg = 35
alpha_count = 3
[trial]
controller = policy_nearest
[initial]
x2 = -0.4916
dtheta1 = -1.0293
dtheta2 = 0.6516
[output]
dir = {dir}
"""


def test_a_stochastic_build_over_two_ranks_is_bit_identical(tmp_path):
    runs = {}
    for name, launch in (("one", cg_solve), ("two", lambda *a: mpirun(2, *a))):
        cfg = tmp_path / f"{name}.ini"
        cfg.write_text(STOCHASTIC.format(dir=tmp_path / name))
        r = launch(cfg, "-j1", "-q")
        assert r.returncode == 0, r.stderr
        runs[name] = tmp_path / name
    assert_same_transitions(runs["one"] / "transitions.trn", runs["two"] / "transitions.trn")
    for f in ("mfpt.npy", "policy.npy", "walks.csv"):
        assert (runs["one"] / f).read_bytes() == (runs["two"] / f).read_bytes(), f
    assert np.load(runs["two"] / "mfpt.npy").size > 0
    # A build alone keeps each rank's rows where they were built (no gather), and counts them all.
    cfg = tmp_path / "build.ini"
    cfg.write_text(STOCHASTIC.format(dir=tmp_path / "build"))
    r = mpirun(2, cfg, "-j1", "-q", "--stage", "build")
    assert r.returncode == 0, r.stderr
    assert_same_transitions(runs["one"] / "transitions.trn", tmp_path / "build" / "transitions.trn")
    info = json.loads((tmp_path / "build" / "summary.json").read_text())["transitions"]
    one = json.loads((runs["one"] / "summary.json").read_text())["transitions"]
    assert "gather_seconds" not in info
    assert (info["rows"], info["outcomes"], info["memory_bytes"]) == (
        one["rows"],
        one["outcomes"],
        one["memory_bytes"],
    )


def test_the_scan_under_mpirun_is_refused_by_name(tmp_path):
    cfg, run = job(tmp_path, "scan")
    r = mpirun(2, cfg, "--stage", "scan")
    assert r.returncode != 0
    assert "start it without mpirun" in r.stderr


def test_a_configuration_error_under_mpirun_names_the_key(tmp_path):
    cfg = tmp_path / "bad.ini"
    cfg.write_text("[mesh]\nx2_count = -3\n")
    r = mpirun(2, cfg)
    assert r.returncode == 2, r.stderr
    assert "x2_count" in r.stderr
