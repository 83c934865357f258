"""Benchmark of the MDP solvers on one set of transitions (docs/mpi.md): the in-process
modified policy iteration (`[solver] method = modified_pi`), inexact policy iteration on PETSc
(`method = petsc`) alone and under `mpirun -n R`, and a scipy.sparse baseline of the same inexact
policy iteration (greedy step on a CSR matrix, policy evaluation by scipy's GMRES without a
preconditioner, stopped at the same fraction of the Bellman residual).

    .venv/bin/python bench/bench_solve.py [--mesh 140x15x14x14] [--preset rough] [--ranks 2] [--reps 3]

The transitions are built once by cg_solve (kept in --out, reused when they match); every solve
then runs `cg_solve --stage solve` on them and its time is the solver's own (summary.json
solve.seconds: after the transitions are in memory; for petsc after each rank has its rows), the
best of --reps. Every solution is compared with the in-process one: the largest value difference,
against the bound gamma / (1 - gamma) * (residual + reference residual), and the policy mismatches.
Prints a table and writes bench/results/bench_solve_<preset>.json.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bench_mpi import ACTIONS_AND_MESH, mpirun_command, parse_mesh, run

CONFIG = (
    """
[terrain]
{terrain}"""
    + ACTIONS_AND_MESH
    + """[solver]
method = {method}
[output]
dir = {dir}
transitions_cache = {cache}
"""
)


def cg_solve(launcher, cfg, threads, *args):
    return run(launcher, cfg, threads, *args, prog="bench_solve")


class _Counter:
    """GMRES's callback: counts its iterations."""

    def __init__(self):
        self.calls = 0

    def __call__(self, _residual_norm):
        self.calls += 1


def scipy_inexact_policy_iteration(T, gamma, tol, krylov_rtol, max_iterations=5000):
    """The petsc method's algorithm on scipy.sparse, one thread: returns values, policy, stats."""
    n, A = T.num_nodes, T.num_actions
    succ = np.asarray(T.successor).reshape(n * A, 5)
    w = np.asarray(T.weight, dtype=np.float64).reshape(n * A, 5)
    r = np.asarray(T.reward).reshape(n * A)
    live = succ[:, 0] >= 0
    rows = np.repeat(np.arange(n * A), 5)
    keep = np.repeat(live, 5) & (w.reshape(-1) > 0)
    P = sp.csr_matrix((w.reshape(-1)[keep], (rows[keep], succ.reshape(-1)[keep])), shape=(n * A, n))
    t0 = time.perf_counter()
    J = np.zeros(n)
    residuals, krylov = [], 0
    node = np.arange(n)
    identity = sp.identity(n, format="csr")
    for _ in range(max_iterations):
        Q = (r + gamma * (P @ J)).reshape(n, A)  # fall rows: 0 + gamma * 0
        policy = Q.argmax(axis=1)  # ties to the lowest action, as the C++ solvers
        TJ = Q[node, policy]
        residual = float(np.abs(TJ - J).max())
        residuals.append(residual)
        if residual <= tol:
            break
        chosen = node * A + policy
        system = identity - gamma * P[chosen]
        b = r[chosen]
        count = _Counter()
        r0 = float(np.linalg.norm(b - system @ J))
        J, _ = spla.gmres(
            system,
            b,
            x0=J,
            rtol=0.0,
            atol=krylov_rtol * r0,
            restart=30,
            maxiter=100000,
            callback=count,
            callback_type="pr_norm",
        )
        krylov += count.calls
    return (
        TJ,
        policy,
        {
            "seconds": time.perf_counter() - t0,
            "iterations": len(residuals),
            "evaluation_steps": krylov,
            "residual": residuals[-1],
        },
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default="140x15x14x14", help="N1xN2xN3xN4")
    ap.add_argument("--preset", default="rough", help="a terrain preset, or flat")
    ap.add_argument(
        "--ranks", type=int, nargs="+", default=[2], help="R values of the PETSc solve under mpirun"
    )
    ap.add_argument("--cores", type=int, default=os.cpu_count())
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--no-scipy", action="store_true", help="skip the scipy.sparse baseline")
    ap.add_argument("--out", type=Path, default=None, help="run folders and transitions (default: temporary)")
    ap.add_argument(
        "--json", type=Path, default=None, help="default: bench/results/bench_solve_<preset>.json"
    )
    args = ap.parse_args(argv)
    if args.json is None:
        args.json = Path(__file__).parent / "results" / f"bench_solve_{args.preset}.json"
    x1, x2, x3, x4 = parse_mesh(args.mesh, "bench_solve")
    out = args.out or Path(tempfile.mkdtemp(prefix="bench_solve_"))
    out.mkdir(parents=True, exist_ok=True)
    cache = out / f"{args.preset}_{args.mesh}.trn"
    terrain = "type = flat" if args.preset == "flat" else f"type = preset\npreset = {args.preset}"

    def config(name, method):
        cfg = out / f"{name}.ini"
        cfg.write_text(
            CONFIG.format(
                terrain=terrain, x1=x1, x2=x2, x3=x3, x4=x4, method=method, dir=out / name, cache=cache
            )
        )
        return cfg

    build_wall = cg_solve([], config("build", "modified_pi"), args.cores, "--stage", "build")
    print(f"transitions: {cache} ({build_wall:.1f} s to build or check)", flush=True)
    load_start = os.getloadavg()[0]
    plans = [
        ("in-process modified_pi", "modified_pi", [], args.cores),
        ("petsc, one process", "petsc", [], args.cores),
    ]
    plans += [
        (f"petsc, mpirun -n {R}", "petsc", mpirun_command(R), max(1, args.cores // R)) for R in args.ranks
    ]
    runs, reference = [], None
    for label, method, launcher, threads in plans:
        name = label.replace(" ", "_").replace(",", "").replace("-", "")
        cfg = config(name, method)
        best = None
        for _ in range(args.reps):
            wall = cg_solve(launcher, cfg, threads, "--stage", "solve")
            solve = json.loads((out / name / "summary.json").read_text())["solve"]
            if best is None or solve["seconds"] < best["seconds"]:
                best = dict(solve, wall_seconds=wall)
        value, policy = np.load(out / name / "value.npy"), np.load(out / name / "policy.npy")
        if reference is None:
            reference = (value, policy, best["residual"])
        entry = {"label": label, "threads_per_rank": threads, **best}
        runs.append((entry, value, policy))
        print(
            f"{label:>22}: {best['seconds']:.3f} s, {best['iterations']} greedy sweeps, "
            f"{best['evaluation_steps']} evaluation steps, residual {best['residual']:.2e}",
            flush=True,
        )
    if not args.no_scipy:
        import cgopt

        T = cgopt.Transitions.load(str(cache))
        value, policy, stats = scipy_inexact_policy_iteration(T, 0.99, 1e-6, 0.1)
        entry = {"label": "scipy.sparse inexact PI (GMRES)", "threads_per_rank": 1, **stats}
        runs.append((entry, value, policy))
        print(
            f"{entry['label']:>22}: {stats['seconds']:.3f} s, {stats['iterations']} greedy sweeps, "
            f"{stats['evaluation_steps']} GMRES iterations, residual {stats['residual']:.2e}",
            flush=True,
        )
    ref_value, ref_policy, ref_residual = reference
    results = []
    for entry, value, policy in runs:
        entry["max_value_difference"] = float(np.abs(value - ref_value).max())
        entry["value_bound"] = 0.99 / 0.01 * (entry["residual"] + ref_residual)
        entry["policy_mismatches"] = int((policy != ref_policy).sum())
        results.append(entry)
        print(
            f"{entry['label']:>22}: |dJ| {entry['max_value_difference']:.1e} (bound {entry['value_bound']:.1e}), "
            f"{entry['policy_mismatches']} policy mismatches of {len(policy)}"
        )
    result = {
        "mesh": args.mesh,
        "preset": args.preset,
        "cores": args.cores,
        "nodes": int(len(ref_value)),
        "load_average_start": load_start,
        "load_average_end": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "runs": results,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(f"bench_solve: {args.json}")


if __name__ == "__main__":
    main()
