"""cg_solve's refined meshes under mpirun (docs/mpi.md, docs/variable_mesh.md): the ranks share each
round's steps and go on alike, so a refined MDP over R ranks and a refined stochastic chain over two
give the one-process run folder, file for file; a rank interrupted alone stops every rank at the
same point, rank 0 saves the refinement, and the ranks resume it to the uninterrupted result, with
each round solved in process or on PETSc.
Skipped where cg_solve was built without MPI or mpirun is absent."""

import json
import os
import signal

import numpy as np
import pytest

from conftest import cg_solve_path, start_refinement
from mpi_launch import assert_same_run_folder, cg_solve, mpirun, mpirun_prefix, need_petsc, rank_pids
from small_job import small_job_template

#: The refined MDP of tests/python/job/test_cg_solve_refined_mdp.py: 1800 uniform nodes, 3 set points.
MESH = {
    "x1_count": 12,
    "x2_count": 6,
    "x2_min": -0.75,
    "x2_max": -0.2,
    "dtheta1_count": 5,
    "dtheta1_min": -2.4,
    "dtheta1_max": -0.6,
    "dtheta2_count": 5,
    "dtheta2_min": 0,
    "dtheta2_max": 2.8,
}
INITIAL = {"x2": -0.4916, "dtheta1": -1.0293, "dtheta2": 0.6516}
ACTIONS = {"alpha_min_deg": 25, "alpha_max_deg": 35, "alpha_count": 3}
REFINED_MDP = small_job_template(
    {
        "terrain": {"preset": "rough", "scale": 0.25},
        "mesh": {**MESH, "refine": "value", "refine_budget_nodes": "{budget}", "refine_rounds": "{rounds}"},
        "actions": ACTIONS,
        "trial": {"duration": 8},
        "initial": INITIAL,
    }
)
REFINED_CHAIN = small_job_template(
    {
        "terrain": {"type": "stochastic"},
        "stochastic": {
            "model": "slope",
            "mean_slope_deg": 0,
            "slope_sd_deg": 1.5,
            "samples": 4,
            "history_nodes": 2,
            "objective": "steps",
        },
        "walks": {"walks": 50, "max_steps": 2000},
        "mesh": {
            **{k: v for k, v in MESH.items() if not k.startswith("x1")},
            "x2_count": 8,
            "dtheta1_count": 7,
            "dtheta2_count": 7,
            "refine": "mfpt_and_fall",
            "refine_rounds": 3,
        },
        "actions": ACTIONS,
        "trial": {"controller": "policy_nearest"},
        "initial": INITIAL,
    }
)


def write(tmp_path, name, template, **fields):
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(template.format(dir=tmp_path / name, **fields))
    return cfg, tmp_path / name


@pytest.fixture(scope="module")
def one_process_refined_mdp(tmp_path_factory):
    """The one-process run folder (no mpirun) of the refined MDP with a budget of 6000 nodes and 4
    rounds, which the runs over R ranks must give."""
    one_cfg, one = write(tmp_path_factory.mktemp("refined_mdp"), "one", REFINED_MDP, budget=6000, rounds=4)
    r = cg_solve(one_cfg, "-j2", "-q")
    assert r.returncode == 0, r.stderr
    return one


@pytest.mark.parametrize("ranks", [2, 3])
def test_a_refined_mdp_over_r_ranks_gives_the_one_process_run_file_for_file(
    one_process_refined_mdp, tmp_path, ranks
):
    one = one_process_refined_mdp
    cfg, run = write(tmp_path, "ranks", REFINED_MDP, budget=6000, rounds=4)
    r = mpirun(ranks, cfg, "-j1")
    assert r.returncode == 0, r.stderr
    assert_same_run_folder(one, run)
    refine = json.loads((run / "summary.json").read_text())["refine"]
    assert refine["nodes"] > 1800 and len(refine["rounds"]) == 5  # refined, in every round
    assert refine["rows_simulated"] == refine["rows"]  # every row stepped once, by one rank or another
    assert r.stderr.count("refine: stopped") == 1  # rank 0 alone reports


def test_a_threaded_gauss_seidel_refinement_over_two_ranks_keeps_the_ranks_in_step(tmp_path):
    # With threads and 4096 nodes or more a Gauss-Seidel sweep's bits depend on the threads'
    # timing, so ranks solving alike could disagree; rank 0 solves and shares its solution.
    template = REFINED_MDP.replace("x1_count = 12\n", "x1_count = 24\n") + "[solver]\nmethod = gauss_seidel\n"
    cfg, run = write(tmp_path, "gs", template, budget=12000, rounds=4)
    r = mpirun(2, cfg, "-j2")
    assert r.returncode == 0, r.stderr
    refine = json.loads((run / "summary.json").read_text())["refine"]
    assert len(refine["rounds"]) == 5 and refine["rounds"][-1]["nodes"] > 4096, refine


def test_a_refined_chain_over_two_ranks_gives_the_one_process_run_file_for_file(tmp_path):
    one_cfg, one = write(tmp_path, "one", REFINED_CHAIN)
    r = cg_solve(one_cfg, "-j2", "-q")
    assert r.returncode == 0, r.stderr
    cfg, run = write(tmp_path, "two", REFINED_CHAIN)
    r = mpirun(2, cfg, "-j1", "-q")
    assert r.returncode == 0, r.stderr
    assert_same_run_folder(one, run)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["refine"]["nodes"] > 2 * 8 * 7 * 7 and np.load(run / "mfpt.npy").size > 0


@pytest.mark.slow
@pytest.mark.parametrize("solve", ["in_process", "petsc"])
def test_a_rank_interrupted_alone_stops_every_refining_rank_alike_and_the_run_resumes(tmp_path, solve):
    # Rounds enough that the refinement goes on well after its first round (the budget stops it
    # after 18 rounds, measured 1.6 s after the first over two ranks); rank 1 alone gets SIGTERM
    # once rank 0 has reported the first round. Each round solved by rank 0 in process, or on
    # PETSc over both ranks (whose values, and so the refinement, depend on the ranks: its
    # uninterrupted run is one over two ranks too).
    if solve == "petsc":
        need_petsc()
    template = REFINED_MDP + ("[solver]\nmethod = petsc\n" if solve == "petsc" else "")
    fields = {"budget": 8 * 1800, "rounds": 60}
    cfg, run = write(tmp_path, "sigterm", template, **fields)
    p, seen = start_refinement(
        [*mpirun_prefix(), "-n", "2", cg_solve_path(), str(cfg), "-j1", "--checkpoint-interval", "1000"]
    )
    pids = rank_pids(cfg)
    assert 1 in pids, pids
    os.kill(pids[1], signal.SIGTERM)  # as Ctrl-C, but to rank 1 only
    err = "".join(seen) + p.communicate(timeout=300)[1]
    # Both stopped alike at the same round (no MPI_Abort), rank 0 having saved the refinement.
    assert p.returncode == 130, err
    assert "(rank 0): interrupted during the refinement" in err and "(rank 1): interrupted" in err, err
    assert "MPI_ABORT" not in err
    assert (run / "refine.partial").exists() and not (run / "value.npy").exists()
    finished = int(err.split("interrupted during the refinement: its ")[1].split()[0])
    r = mpirun(2, cfg, "-j1")
    assert r.returncode == 0, r.stderr
    assert f"resuming from {run / 'refine.partial'}: {finished} rounds done" in r.stderr
    assert not (run / "refine.partial").exists()
    whole_cfg, whole = write(tmp_path, "whole", template, **fields)
    r = cg_solve(whole_cfg, "-j2", "-q") if solve == "in_process" else mpirun(2, whole_cfg, "-j1", "-q")
    assert r.returncode == 0, r.stderr
    assert_same_run_folder(whole, run)
    # It stopped with rounds left to step, not in the last one.
    assert finished < len(json.loads((whole / "summary.json").read_text())["refine"]["rounds"]) - 1
