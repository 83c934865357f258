#!/usr/bin/env python3
"""cgopt's benchmarks side by side with scipy, in one run on this machine.

Sections (all by default; pick with --sections):
  step      one step of the walker: the C++ simulator (Boost.Odeint, the default, and CVODE) against
            a plain Python implementation of the same model with scipy's solve_ivp and events
            (bench/scipy_reference.py) at matched accuracy; and the physics cross-check between them
  build     transition-build throughput on 1 and 2 threads (the scaling ratio)
  pipeline  the paper-scale pipeline in a subprocess of its own (so that its peak memory is its own):
            the paper's mesh (140 x 15 x 14 x 14 nodes) x the default 21 actions, built on 2 threads,
            then solved by each method (jacobi, gauss_seidel, mpi): times, iterations, peak memory
  sweep     one value-iteration sweep: C++ (bench_sweep) against a scipy.sparse implementation of the
            same Bellman update on the same matrix, and against the memory-bandwidth bound
            (uses the pipeline's transitions, or builds a smaller set when the pipeline is not run)

Results: a table on stdout and JSON (default bench/results/benchmarks.json, --quick:
bench/results/benchmarks_quick.json). Ratios are the headline, absolute times the detail. The
machine is shared and timings are noisy: every time is the best of several repetitions, and the
load average is recorded at the start and the end.

The C++ sweep timing and the copy bandwidth come from the bench_sweep program (bench/bench_sweep.cpp,
built with the project when CGOPT_BUILD_BENCH is ON). It is looked up in --bench-dir, then
$CGOPT_BENCH_DIR, then the build folder of the cgopt._core in use, then build/py (where
scripts/setup.sh builds), then the most recently built build/*/. Without it the sweep is timed
through cgopt.value_iteration and the bandwidth with a numpy copy (both noted in the JSON).

  .venv/bin/python bench/run_benchmarks.py              # full run, 1.5-3 min on 2 cores
  .venv/bin/python bench/run_benchmarks.py --quick      # smoke run, < 1 min
  .venv/bin/python bench/run_benchmarks.py --sections step,sweep --bench-dir build/release

See docs/benchmarks.md for what each number means.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# numpy's OpenBLAS worker threads spin between calls and take a core from the single-threaded timed
# loops (measured: 17 instead of 12 us per C++ step while another process used the second core);
# nothing here uses a multithreaded BLAS. Set before numpy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

import scipy  # noqa: E402
import scipy.sparse as sp  # noqa: E402

import cgopt  # noqa: E402
import equal_error  # noqa: E402
import scipy_reference as ref  # noqa: E402

SECTIONS = ("step", "build", "pipeline", "sweep")

# Targets (docs/benchmarks.md states each one).
TARGETS = {
    "step_ratio_min": 200.0,  # C++ step (default integrator) vs scipy at equal error
    "build_scaling_min": 1.8,  # 2 threads vs 1
    "sweep_ratio_min": 10.0,  # one sweep vs scipy.sparse
    "sweep_bound_factor_max": 2.0,  # one sweep vs bytes / copy bandwidth
    "pipeline_seconds_max": 120.0,  # paper-scale build + solve
    "build_rows_per_s_min": 100000.0,
    "value_iteration_seconds_max": 10.0,
    "transitions_bytes_max": 2e9,
}

MESH_RANGES = ([0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])  # the paper's (max[0] = period)


def log(msg: str = "") -> None:
    print(msg, flush=True)


def best_time(fn, reps: int) -> tuple[float, float, object]:
    """(best, median, last result) of `reps` timed calls of fn()."""
    times, out = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def make_terrain(name: str):
    return cgopt.Terrain.flat() if name == "flat" else cgopt.terrain_preset(name).terrain


def mesh_spec(counts, terrain) -> cgopt.MeshSpec:
    lo, hi = MESH_RANGES
    return cgopt.MeshSpec(list(counts), lo, [terrain.period] + hi[1:])


def find_bench_dir(arg: str | None) -> Path | None:
    """The folder holding bench_sweep: --bench-dir, $CGOPT_BENCH_DIR, the build folder of the loaded
    cgopt._core, build/py (the editable install's, scripts/setup.sh), else the newest build/*/."""
    for cand in (arg, os.environ.get("CGOPT_BENCH_DIR")):
        if cand:
            p = Path(cand)
            if (p / "bench_sweep").is_file():
                return p
            raise SystemExit(f"run_benchmarks: no bench_sweep in {p} (build it: ninja -C {p} bench_sweep)")
    core = Path(os.path.realpath(cgopt._core.__file__)).parent
    for p in (core, REPO / "build" / "py"):
        if (p / "bench_sweep").is_file():
            return p
    found = sorted((REPO / "build").glob("*/bench_sweep"), key=lambda p: p.stat().st_mtime)
    return found[-1].parent if found else None


# ------------------------------------------------------------------------------------------------
# 1. One step: C++ against scipy


def draw_mesh_states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = MESH_RANGES
    return np.column_stack([rng.uniform(lo[d], hi[d], n) for d in range(4)])


def cpp_states(model, terrain, mesh_coords: np.ndarray) -> np.ndarray:
    out = []
    for x1, x2, d1, d2 in mesh_coords:
        s = cgopt.WalkerState.from_mesh(model, terrain, x1=x1, x2=x2, dtheta1=d1, dtheta2=d2)
        out.append((s.x, s.theta1, s.theta2, s.dtheta1, s.dtheta2))
    return np.array(out)


def compare_outcomes(names_a, next_a, names_b, next_b):
    """(mismatching state indices, max next-state difference over the states both complete)."""
    mism = [i for i, (a, b) in enumerate(zip(names_a, names_b)) if a != b]
    both = [i for i, (a, b) in enumerate(zip(names_a, names_b)) if a == b == "none"]
    err = float(np.max(np.abs(next_a[both] - next_b[both]))) if both else float("nan")
    return mism, err, len(both)


def scipy_outcomes(walker, states, alpha, impulse, integ):
    res = ref.step_many(walker, states, alpha, impulse, integ)
    names = [r.failure for r in res]
    nxt = np.array([r.next if r.ok else (np.nan,) * 5 for r in res])
    return names, nxt


def section_step(args) -> dict:
    model = cgopt.ModelParams(toe_extension=args.toe_extension)
    control, terrain = cgopt.ControlParams(), cgopt.Terrain.flat()
    walker = ref.Walker(
        m=model.m,
        mh=model.mh,
        a=model.a,
        b=model.b,
        g=model.g,
        kp=control.kp,
        kd=control.kd,
        toe_extension=model.toe_extension,
    )
    alpha, impulse = math.radians(args.alpha_deg), args.impulse
    mc = draw_mesh_states(args.states, args.seed)
    S = cpp_states(model, terrain, mc)
    n = len(S)
    A, P = np.full(n, alpha), np.full(n, impulse)
    names = cgopt.STEP_FAILURES

    def cpp_sim(kind, rtol=None, atol=None):
        ip = cgopt.IntegratorParams()
        ip.kind = kind
        if rtol is not None:
            ip.rtol, ip.atol = rtol, atol
        return cgopt.StepSimulator(model, control, terrain, cgopt.SimulatorParams(ip))

    def cpp_run(sim):
        r = sim.step_batch(S, A, P)
        return [names[f] for f in r["failure"]], np.where(r["ok"][:, None], r["next"], np.nan)

    # The reference: CVODE at 1e-12, checked against Boost.Odeint at 1e-12.
    ref_names, ref_next = cpp_run(cpp_sim("cvode", 1e-12, 1e-12))
    chk_names, chk_next = cpp_run(cpp_sim("odeint", 1e-12, 1e-12))
    ref_mism, ref_err, _ = compare_outcomes(ref_names, ref_next, chk_names, chk_next)
    ok_idx = np.array([i for i, f in enumerate(ref_names) if f == "none"])
    if len(ok_idx) == 0:
        raise SystemExit("run_benchmarks: no benchmark state completes its step; nothing to time")
    log(
        f"  {n} states, {len(ok_idx)} whose reference step completes; reference CVODE 1e-12 vs "
        f"odeint 1e-12: {ref_err:.1e} max difference, {len(ref_mism)} outcome mismatches"
    )

    # The physics cross-check: the independent scipy model at a tight tolerance.
    tight = ref.Integrator("DOP853", 1e-13, 1e-13, 0.05)
    t0 = time.perf_counter()
    tight_names, tight_next = scipy_outcomes(walker, S, alpha, impulse, tight)
    tight_s = time.perf_counter() - t0
    phys_mism, phys_err, phys_n = compare_outcomes(ref_names, ref_next, tight_names, tight_next)
    log(
        f"  physics cross-check, scipy DOP853 1e-13 vs C++ CVODE 1e-12: {len(phys_mism)} outcome "
        f"mismatches of {n}, max next-state difference {phys_err:.1e} over {phys_n} steps"
    )

    # C++ configurations: both integrators at the default tolerances.
    defaults = cgopt.IntegratorParams()
    cpp = []
    for kind in ("odeint", "cvode"):
        sim = cpp_sim(kind)
        nm, nx = cpp_run(sim)
        mism, err, _ = compare_outcomes(ref_names, ref_next, nm, nx)
        X, Aok, Pok = S[ok_idx], A[ok_idx], P[ok_idx]
        sim.step_batch(X, Aok, Pok)  # warm up
        best, med, _ = best_time(lambda: sim.step_batch(X, Aok, Pok), args.cpp_reps)
        best_all, _, _ = best_time(lambda: sim.step_batch(S, A, P), max(3, args.cpp_reps // 3))
        cpp.append(
            {
                "integrator": kind,
                "rtol": defaults.rtol,
                "atol": defaults.atol,
                "max_step": defaults.max_step,
                "graze_samples": defaults.graze_samples,
                "default": kind == defaults.kind,
                "us_per_step_best": best / len(ok_idx) * 1e6,
                "us_per_step_median": med / len(ok_idx) * 1e6,
                "all_states_us_per_step_best": best_all / n * 1e6,
                "max_error": err,
                "mismatches": len(mism),
                "mismatch_states": mism,
                "names": nm,
                "next": nx,
            }
        )
        log(
            f"  C++ {kind:6s} rtol {defaults.rtol:.0e}: {cpp[-1]['us_per_step_best']:8.1f} us/step, "
            f"error {err:.1e}, {len(mism)} mismatches"
        )

    # scipy configurations: error and time of each; the cheapest one at each C++ accuracy.
    if args.quick:
        grid = [("DOP853", r, 0.05) for r in (1e-7, 1e-8, 1e-9)]
    else:
        # DOP853 is scipy's fastest here at these accuracies; RK45 is shown for reference
        grid = [
            ("DOP853", r, ms) for r in (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 1e-9, 1e-10) for ms in (0.05, math.inf)
        ]
        grid += [("RK45", r, 0.05) for r in (1e-6, 1e-7, 1e-8, 1e-9)]
    scan = []
    for method, rtol, max_step in grid:
        integ = ref.Integrator(method, rtol, rtol * 0.1, max_step)
        nm, nx = scipy_outcomes(walker, S, alpha, impulse, integ)
        mism, err, _ = compare_outcomes(ref_names, ref_next, nm, nx)
        ok_states = S[ok_idx]
        t_ok, _, _ = best_time(
            lambda: ref.step_many(walker, ok_states, alpha, impulse, integ), args.scan_reps
        )
        scan.append(
            {
                "method": method,
                "rtol": rtol,
                "atol": rtol * 0.1,
                "max_step": None if math.isinf(max_step) else max_step,
                "us_per_step_best": t_ok / len(ok_idx) * 1e6,
                "max_error": err,
                "mismatches": len(mism),
                "mismatch_states": mism,
                "names": nm,
                "next": nx,
                "integ": integ,
            }
        )
        log(
            f"  scipy {method:6s} rtol {rtol:.0e} max_step {max_step:5}: "
            f"{scan[-1]['us_per_step_best']:8.1f} us/step, error {err:.1e}, {len(mism)} mismatches"
        )

    comparisons = []
    for c in cpp:
        # The headline: scipy's cost at the C++ setting's error, read off each scipy method's
        # work-precision front (bench/equal_error.py; bench/work_precision.py draws the diagram).
        at_equal = {}
        for method, max_step in sorted({(s["method"], s["max_step"]) for s in scan}, key=str):
            pts = [
                (s["max_error"], s["us_per_step_best"], s["mismatches"])
                for s in scan
                if (s["method"], s["max_step"]) == (method, max_step)
            ]
            us, interpolated = equal_error.cost_at(pts, c["max_error"])
            if us is not None:
                bound = "unbounded" if max_step is None else f"max_step {max_step}"
                at_equal[f"{method} {bound}"] = {"us": us, "interpolated": interpolated}
        best_name = min(at_equal, key=lambda k: at_equal[k]["us"]) if at_equal else None
        # The nearest single setting, for the agreement check below.
        fits = [s for s in scan if s["max_error"] <= c["max_error"] and s["mismatches"] <= c["mismatches"]]
        matched = (
            min(fits, key=lambda s: s["us_per_step_best"])
            if fits
            else min(scan, key=lambda s: s["max_error"])
        )
        agree_mism, agree_err, agree_n = compare_outcomes(
            c["names"], c["next"], matched["names"], matched["next"]
        )
        scipy_us = at_equal[best_name]["us"] if best_name else None
        comparisons.append(
            {
                "cpp_integrator": c["integrator"],
                "cpp_us_per_step": c["us_per_step_best"],
                "cpp_max_error": c["max_error"],
                "scipy_at_equal_error": at_equal,
                "scipy_cheapest_at_equal_error": best_name,
                "scipy_us_per_step": scipy_us,
                "ratio": scipy_us / c["us_per_step_best"] if scipy_us else None,
                "scipy": {
                    k: matched[k] for k in ("method", "rtol", "atol", "max_step", "max_error", "mismatches")
                },
                "agreement": {
                    "outcome_mismatches": len(agree_mism),
                    "mismatch_states": agree_mism,
                    "max_next_state_difference": agree_err,
                    "compared": agree_n,
                    "within_accuracy": bool(agree_err <= c["max_error"] + matched["max_error"] + 1e-12),
                },
            }
        )
    strip = ("names", "next", "integ", "timed")
    return {
        "setup": {
            "terrain": "flat",
            "states": n,
            "seed": args.seed,
            "alpha_des_deg": args.alpha_deg,
            "impulse": impulse,
            "completing_states": int(len(ok_idx)),
            "timed": "the states whose reference step completes",
            "cpp_reps": args.cpp_reps,
            "scipy_reps": args.scipy_reps,
        },
        "reference": {
            "integrator": "cvode",
            "tol": 1e-12,
            "outcomes": {f: ref_names.count(f) for f in sorted(set(ref_names))},
            "odeint_1e-12_max_difference": ref_err,
            "odeint_1e-12_mismatches": len(ref_mism),
        },
        "physics_cross_check": {
            "scipy": "DOP853 1e-13",
            "cpp": "cvode 1e-12",
            "states": n,
            "outcome_mismatches": len(phys_mism),
            "mismatch_states": phys_mism,
            "max_next_state_difference": phys_err,
            "compared": phys_n,
            "scipy_seconds": tight_s,
        },
        "cpp": [{k: v for k, v in c.items() if k not in strip} for c in cpp],
        "scipy_scan": [{k: v for k, v in s.items() if k not in strip} for s in scan],
        "comparisons": comparisons,
    }


# ------------------------------------------------------------------------------------------------
# 2. Transition build on 1 and 2 threads


def section_build(args) -> dict:
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    terrain = make_terrain(args.terrain)
    actions = cgopt.ActionSet.paper_default()
    counts = [4, 8, 8, 8] if args.quick else [14, 15, 14, 14]
    spec = mesh_spec(counts, terrain)
    times, cpu = {1: [], 2: []}, {1: [], 2: []}
    results = {}
    for _ in range(args.build_reps):
        for th in (1, 2):  # alternate, so that load from other processes hits both alike
            r0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
            T = cgopt.build_transitions(model, control, terrain, spec, actions, threads=th)
            t1, r1 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
            times[th].append(t1 - t0)
            cpu[th].append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
            results.setdefault(th, T)
    same = all(
        np.array_equal(getattr(results[1], a), getattr(results[2], a))
        for a in ("successor", "weight", "reward", "outcome")
    )
    rows = results[1].num_rows
    t1, t2 = min(times[1]), min(times[2])
    out = {
        "terrain": args.terrain,
        "mesh_counts": counts,
        "actions": len(actions),
        "rows": rows,
        "reps": args.build_reps,
        "seconds": {"1": t1, "2": t2},
        "seconds_all": {"1": times[1], "2": times[2]},
        "rows_per_s": {"1": rows / t1, "2": rows / t2},
        "scaling": t1 / t2,
        # CPU seconds of the best run of each: equal per row means the code scales and a
        # wall-time ratio below 2 is the machine's other load, not the build
        "cpu_seconds": {"1": cpu[1][times[1].index(t1)], "2": cpu[2][times[2].index(t2)]},
        "cpu_per_row_ratio_2_vs_1": (cpu[2][times[2].index(t2)] / cpu[1][times[1].index(t1)]),
        "load_average_after": load_average(),
        "identical_for_1_and_2_threads": bool(same),
        "completing_fraction": float(np.mean(results[1].outcome == 0)),
    }
    log(
        f"  {rows} rows: 1 thread {t1:.2f} s ({rows / t1:,.0f} rows/s), 2 threads {t2:.2f} s "
        f"({rows / t2:,.0f} rows/s): scaling {t1 / t2:.2f}; CPU time 2 vs 1 thread "
        f"{out['cpu_per_row_ratio_2_vs_1']:.2f}; identical: {same}"
    )
    return out


# ------------------------------------------------------------------------------------------------
# 4. The paper-scale pipeline, in a subprocess


def peak_rss_bytes() -> int:
    """This process's peak resident set size: VmHWM (ru_maxrss would include the parent's RSS at
    fork time, which Linux carries across execve)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def pipeline_child(cfg: dict) -> dict:
    """Runs in its own process: build, then solve by each method; peak RSS; save the transitions."""
    rss0 = peak_rss_bytes()
    model, control = cgopt.ModelParams(toe_extension=cfg["toe_extension"]), cgopt.ControlParams()
    terrain = make_terrain(cfg["terrain"])
    actions = cgopt.ActionSet.paper_default()
    spec = cgopt.MeshSpec.paper() if cfg["counts"] is None else mesh_spec(cfg["counts"], terrain)
    if cfg["counts"] is None and terrain.period != spec.period:
        raise SystemExit(f"the paper mesh needs a terrain of period {spec.period}, got {terrain.period}")
    t0 = time.perf_counter()
    T = cgopt.build_transitions(model, control, terrain, spec, actions, threads=cfg["threads"])
    build_s = time.perf_counter() - t0
    rss_build = peak_rss_bytes()
    solves = {}
    for method in ("jacobi", "gauss_seidel", "modified_pi"):
        p = cgopt.SolverParams(method=method, threads=cfg["threads"])
        t1 = time.perf_counter()
        s = cgopt.value_iteration(T, p)
        solves[method] = {
            "seconds": time.perf_counter() - t1,
            "solver_seconds": s.seconds,
            "iterations": s.iterations,
            "converged": bool(s.converged),
            "residual": float(s.residuals[-1]),
            "walking_nodes": int(cgopt.walking_set(T, s.policy).sum()),
        }
    peak = peak_rss_bytes()
    default_method = cgopt.SolverParams().method
    outcome = T.outcome.reshape(-1)
    counts = np.bincount(outcome, minlength=256)
    labels = list(cgopt.STEP_FAILURES)
    out = {
        "terrain": cfg["terrain"],
        "mesh": spec.describe(),
        "nodes": spec.num_nodes,
        "actions": len(actions),
        "rows": T.num_rows,
        "threads": cfg["threads"],
        "build_seconds": build_s,
        "build_rows_per_s": T.num_rows / build_s,
        "transitions_bytes": T.memory_bytes,
        "outcomes": {
            (
                labels[i]
                if i < len(labels)
                else (
                    "left_mesh"
                    if i == cgopt.LEFT_MESH
                    else "invalid_node"
                    if i == cgopt.INVALID_NODE
                    else str(i)
                )
            ): int(c)
            for i, c in enumerate(counts)
            if c
        },
        "solves": solves,
        "default_method": default_method,
        "pipeline_seconds": build_s + solves[default_method]["seconds"],
        "rss_at_start_bytes": rss0,
        "peak_rss_after_build_bytes": rss_build,
        "peak_rss_bytes": peak,
    }
    if cfg.get("save"):
        t2 = time.perf_counter()
        T.save(cfg["save"])
        out["save_seconds"] = time.perf_counter() - t2
    return out


def section_pipeline(args, save_path: str | None) -> dict:
    cfg = {
        "terrain": args.terrain,
        "threads": args.threads,
        "toe_extension": args.toe_extension,
        "counts": [10, 8, 8, 8] if args.quick else None,
        "save": save_path,
    }
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--pipeline-child", json.dumps(cfg)],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"run_benchmarks: the pipeline subprocess failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_wall_seconds"] = wall
    out["paper_scale"] = not args.quick
    log(
        f"  {out['nodes']:,} nodes x {out['actions']} actions on {out['terrain']}: build {out['build_seconds']:.1f} s ({out['build_rows_per_s']:,.0f} rows/s), "
        + ", ".join(f"{m} {s['seconds']:.2f} s / {s['iterations']} it" for m, s in out["solves"].items())
        + f"; pipeline {out['pipeline_seconds']:.1f} s; peak RSS {out['peak_rss_bytes'] / 1e6:.0f} MB, "
        f"transitions {out['transitions_bytes'] / 1e6:.0f} MB"
    )
    return out


# ------------------------------------------------------------------------------------------------
# 3. One value-iteration sweep: C++ against scipy.sparse and the bandwidth bound


def scipy_bellman(T, gamma):
    """CSR matrix of the transitions (rows = node * actions + action, 5 nonzeros per non-fall row)
    and the Bellman update J -> max_a (r + gamma P J) over each node's actions."""
    n, A = T.num_nodes, T.num_actions
    succ = T.successor.reshape(-1, 5)
    live = succ[:, 0] >= 0
    indptr = np.zeros(n * A + 1, dtype=np.int64)
    np.cumsum(np.where(live, 5, 0), out=indptr[1:])
    P = sp.csr_matrix(
        (T.weight.reshape(-1, 5)[live].astype(np.float64).ravel(), succ[live].ravel(), indptr),
        shape=(n * A, n),
    )
    r = np.ascontiguousarray(T.reward.reshape(-1))

    def sweep(J):
        Q = r + gamma * (P @ J)
        return Q.reshape(n, A).max(axis=1)

    return P, sweep


def numpy_copy_bandwidth(reps: int) -> float:
    a = np.ones(64_000_000)  # 512 MB
    b = np.empty_like(a)
    best, _, _ = best_time(lambda: np.copyto(b, a), reps + 1)
    return 2.0 * a.nbytes / best


def section_sweep(args, transitions_path: str | None, bench_dir: Path | None) -> dict:
    if transitions_path is None:  # no pipeline: build a set here
        model, control = cgopt.ModelParams(), cgopt.ControlParams()
        terrain = make_terrain(args.terrain)
        spec = mesh_spec([10, 8, 8, 8] if args.quick else [28, 15, 14, 14], terrain)
        T = cgopt.build_transitions(
            model, control, terrain, spec, cgopt.ActionSet.paper_default(), threads=args.threads
        )
        tmp = tempfile.NamedTemporaryFile(suffix=".cgt", delete=False)
        tmp.close()
        T.save(tmp.name)
        transitions_path, source = tmp.name, f"built here: {spec.describe()} on {args.terrain}"
    else:
        T = cgopt.Transitions.load(transitions_path)
        source = f"transitions file {transitions_path}" if args.transitions else "the pipeline's transitions"
    n, A = T.num_nodes, T.num_actions
    gamma = cgopt.SolverParams().gamma
    t0 = time.perf_counter()
    P, sweep = scipy_bellman(T, gamma)
    csr_s = time.perf_counter() - t0
    J = np.zeros(n)
    for _ in range(3):
        J = sweep(J)
    scipy_best, scipy_med, _ = best_time(lambda: sweep(J), args.sweep_reps)
    # Same update, same matrix: after K sweeps from 0 the values agree with C++ Jacobi's.
    K = 5
    Js = np.zeros(n)
    for _ in range(K):
        Js = sweep(Js)
    sol = cgopt.value_iteration(
        T, cgopt.SolverParams(method="jacobi", max_iterations=K, tol=1e-300, threads=args.threads)
    )
    agree = float(np.max(np.abs(Js - sol.value)))
    live = int(P.shape[0] - np.count_nonzero(np.diff(P.indptr) == 0))
    out = {
        "source": source,
        "nodes": n,
        "actions": A,
        "rows": n * A,
        "live_rows": live,
        "nnz": int(P.nnz),
        "gamma": gamma,
        "scipy": {
            "sweep_s_best": scipy_best,
            "sweep_s_median": scipy_med,
            "csr_build_s": csr_s,
            "reps": args.sweep_reps,
            "threads": 1,
        },
        "values_after_5_sweeps_max_difference": agree,
    }
    log(
        f"  {source}: {n} nodes x {A} actions, {live} live rows; C++ and scipy values after {K} sweeps "
        f"differ by {agree:.1e}"
    )

    exe = bench_dir / "bench_sweep" if bench_dir else None
    cpp = {}
    if exe is not None:
        # Rounds of bench_sweep, scipy's sweep timed again between them: the memory bandwidth is
        # shared with everything else on the machine, so each side keeps its best round (and the
        # C++ side the bandwidth measured in that round).
        for rnd in range(args.sweep_rounds):
            with tempfile.NamedTemporaryFile(suffix=".json") as js:
                cmd = [
                    str(exe),
                    "--transitions",
                    transitions_path,
                    "--threads",
                    "1,2",
                    "--reps",
                    str(args.sweep_reps),
                    "--bandwidth-mb",
                    str(128 if args.quick else 512),
                    "--json",
                    js.name,
                ]
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0:
                    raise SystemExit(f"run_benchmarks: {' '.join(cmd)} failed:\n{proc.stderr}")
                bs = json.loads(Path(js.name).read_text())
            for r in bs["results"]:
                c = cpp.setdefault(
                    r["threads"],
                    {"sweep_s_best": math.inf, "copy_bandwidth_Bps": 0.0, "read_bandwidth_Bps": 0.0},
                )
                if r["sweep_s_best"] < c["sweep_s_best"]:
                    c.update(
                        sweep_s_best=r["sweep_s_best"],
                        sweep_s_median=r["sweep_s_median"],
                        one_call_s_best=r["one_call_s_best"],
                        round=rnd,
                    )
                # the machine's bandwidth: the best seen in any round
                c["copy_bandwidth_Bps"] = max(c["copy_bandwidth_Bps"], r["copy_bandwidth_Bps"])
                c["read_bandwidth_Bps"] = max(c["read_bandwidth_Bps"], r["read_bandwidth_Bps"])
            if rnd + 1 < args.sweep_rounds:
                b, _, _ = best_time(lambda: sweep(J), args.sweep_reps)
                scipy_best = min(scipy_best, b)
        out["scipy"]["sweep_s_best"] = scipy_best
        out["rounds"] = args.sweep_rounds
        out["cpp_tool"] = str(exe)
        out["bytes_per_sweep"] = bs["bytes_per_sweep"]
    else:  # through the Python API: marginal time of value_iteration's sweeps, numpy copy bandwidth
        out["cpp_tool"] = "cgopt.value_iteration (bench_sweep not found)"
        row_b, node_b = 48.0, 20.0
        out["bytes_per_sweep"] = {
            "all_rows": row_b * n * A + node_b * n,
            "live_rows": row_b * live + node_b * n,
            "row_bytes": row_b,
            "node_bytes": node_b,
        }
        bw = numpy_copy_bandwidth(args.sweep_reps)
        for th in (1, 2):

            def run(k, th=th):
                return cgopt.value_iteration(
                    T, cgopt.SolverParams(method="jacobi", max_iterations=k, tol=1e-300, threads=th)
                )

            t1, _, _ = best_time(lambda: run(1), args.sweep_reps)
            tk, _, _ = best_time(lambda: run(21), args.sweep_reps)
            cpp[th] = {
                "sweep_s_best": (tk - t1) / 20,
                "sweep_s_median": None,
                "one_call_s_best": t1,
                "copy_bandwidth_Bps": bw,
                "read_bandwidth_Bps": None,
            }
    b_all, b_live = out["bytes_per_sweep"]["all_rows"], out["bytes_per_sweep"]["live_rows"]
    log(f"  scipy.sparse sweep {scipy_best * 1e3:.1f} ms (CSR built in {csr_s:.1f} s)")
    for th, c in cpp.items():
        c["ratio_vs_scipy"] = scipy_best / c["sweep_s_best"]
        c["bound_all_rows_s"] = b_all / c["copy_bandwidth_Bps"]
        c["bound_live_rows_s"] = b_live / c["copy_bandwidth_Bps"]
        c["x_bound_all_rows"] = c["sweep_s_best"] / c["bound_all_rows_s"]
        c["x_bound_live_rows"] = c["sweep_s_best"] / c["bound_live_rows_s"]
        if c.get("read_bandwidth_Bps"):  # a sweep mostly reads: its tightest bound
            c["bound_live_rows_read_s"] = b_live / c["read_bandwidth_Bps"]
            c["x_bound_live_rows_read"] = c["sweep_s_best"] / c["bound_live_rows_read_s"]
        log(
            f"  C++ {th} thread(s): sweep {c['sweep_s_best'] * 1e3:.2f} ms ({c['ratio_vs_scipy']:.1f}x scipy), "
            f"copy {c['copy_bandwidth_Bps'] / 1e9:.1f} GB/s: {c['x_bound_all_rows']:.2f}x the all-rows bound, "
            f"{c['x_bound_live_rows']:.2f}x the live-rows bound"
        )
    out["cpp"] = {str(k): v for k, v in cpp.items()}
    if source.startswith("built here"):
        os.unlink(transitions_path)
    return out


# ------------------------------------------------------------------------------------------------
# Summary


def summarize(res: dict, args) -> tuple[list, dict]:
    """Rows of the headline table and the targets met."""
    rows, met = [], {}
    if "step" in res:
        for c in res["step"]["comparisons"]:
            name = (
                f"step: C++ {c['cpp_integrator']} vs scipy {c['scipy_cheapest_at_equal_error']}, equal error"
            )
            target = (
                TARGETS["step_ratio_min"] if c["cpp_integrator"] == cgopt.IntegratorParams().kind else None
            )
            if c["ratio"] is None:
                rows.append((name, "-", "", f"no scipy setting reaches {c['cpp_max_error']:.1e}"))
                continue
            rows.append(
                (
                    name,
                    f"{c['ratio']:.0f}x",
                    f">= {target:.0f}x" if target else "",
                    f"{c['cpp_us_per_step']:.1f} us vs {c['scipy_us_per_step']:.0f} us at error "
                    f"{c['cpp_max_error']:.1e} (scipy "
                    + (
                        "interpolated along its sweep)"
                        if c["scipy_at_equal_error"][c["scipy_cheapest_at_equal_error"]]["interpolated"]
                        else "at its loosest setting, more accurate: a bound)"
                    ),
                )
            )
            if target:
                met["step_ratio"] = c["ratio"] >= target
        pc = res["step"]["physics_cross_check"]
        rows.append(
            (
                "physics: scipy 1e-13 vs C++ CVODE 1e-12",
                f"{pc['max_next_state_difference']:.1e}",
                "",
                f"{pc['outcome_mismatches']} outcome mismatches of {pc['states']} states",
            )
        )
    if "build" in res:
        b = res["build"]
        rows.append(
            (
                "build: 2 threads vs 1",
                f"{b['scaling']:.2f}x",
                f">= {TARGETS['build_scaling_min']}x",
                f"{b['rows_per_s']['1']:,.0f} vs {b['rows_per_s']['2']:,.0f} rows/s ({b['rows']:,} rows); "
                f"CPU s per row 2 vs 1 thread {b['cpu_per_row_ratio_2_vs_1']:.2f}",
            )
        )
        met["build_scaling"] = b["scaling"] >= TARGETS["build_scaling_min"]
    if "sweep" in res:
        sw = res["sweep"]
        for th, c in sw["cpp"].items():
            rows.append(
                (
                    f"sweep: C++ {th} thr vs scipy.sparse",
                    f"{c['ratio_vs_scipy']:.1f}x",
                    f">= {TARGETS['sweep_ratio_min']:.0f}x" if th == str(args.threads) else "",
                    f"{c['sweep_s_best'] * 1e3:.2f} ms vs {sw['scipy']['sweep_s_best'] * 1e3:.1f} ms",
                )
            )
            rows.append(
                (
                    f"sweep: C++ {th} thr / bandwidth bound",
                    f"{c['x_bound_all_rows']:.2f}x",
                    f"<= {TARGETS['sweep_bound_factor_max']:.0f}x" if th == str(args.threads) else "",
                    f"bound {c['bound_all_rows_s'] * 1e3:.1f} ms (all rows), "
                    f"{c['x_bound_live_rows']:.2f}x of {c['bound_live_rows_s'] * 1e3:.1f} ms (live rows); "
                    f"copy {c['copy_bandwidth_Bps'] / 1e9:.1f} GB/s"
                    + (
                        f"; {c['x_bound_live_rows_read']:.2f}x live rows / read "
                        f"{c['read_bandwidth_Bps'] / 1e9:.1f} GB/s"
                        if c.get("x_bound_live_rows_read")
                        else ""
                    ),
                )
            )
        c = sw["cpp"].get(str(args.threads))
        if c:
            met["sweep_ratio"] = c["ratio_vs_scipy"] >= TARGETS["sweep_ratio_min"]
            met["sweep_bound"] = c["x_bound_all_rows"] <= TARGETS["sweep_bound_factor_max"]
    if "pipeline" in res:
        p = res["pipeline"]
        scale = "paper-scale" if p["paper_scale"] else "quick (small mesh)"
        rows.append(
            (
                f"pipeline ({scale}, {p['terrain']})",
                f"{p['pipeline_seconds']:.1f} s",
                f"<= {TARGETS['pipeline_seconds_max']:.0f} s",
                f"build {p['build_seconds']:.1f} s + {p['default_method']} "
                f"{p['solves'][p['default_method']]['seconds']:.2f} s; peak RSS {p['peak_rss_bytes'] / 1e6:.0f} MB",
            )
        )
        rows.append(
            (
                "pipeline: build throughput",
                f"{p['build_rows_per_s']:,.0f} rows/s",
                f">= {TARGETS['build_rows_per_s_min']:,.0f}",
                f"{p['rows']:,} rows on {p['threads']} threads",
            )
        )
        rows.append(
            (
                "pipeline: transitions memory",
                f"{p['transitions_bytes'] / 1e6:.0f} MB",
                f"<= {TARGETS['transitions_bytes_max'] / 1e9:.0f} GB",
                f"peak RSS after build {p['peak_rss_after_build_bytes'] / 1e6:.0f} MB",
            )
        )
        for m, s in p["solves"].items():
            rows.append(
                (
                    f"pipeline: value iteration {m}",
                    f"{s['seconds']:.2f} s",
                    f"<= {TARGETS['value_iteration_seconds_max']:.0f} s",
                    f"{s['iterations']} greedy sweeps, residual {s['residual']:.1e}",
                )
            )
        if p["paper_scale"]:
            met["pipeline_seconds"] = p["pipeline_seconds"] <= TARGETS["pipeline_seconds_max"]
            met["build_rows_per_s"] = p["build_rows_per_s"] >= TARGETS["build_rows_per_s_min"]
            met["transitions_bytes"] = p["transitions_bytes"] <= TARGETS["transitions_bytes_max"]
            met["value_iteration_seconds"] = all(
                s["seconds"] <= TARGETS["value_iteration_seconds_max"] for s in p["solves"].values()
            )
    return rows, met


def print_table(rows) -> None:
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    log(f"  {'benchmark':<{w[0]}}  {'result':>{w[1]}}  {'target':<{w[2]}}  detail")
    for r in rows:
        log(f"  {r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:<{w[2]}}  {r[3]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__,
    )
    ap.add_argument(
        "--quick", action="store_true", help="small smoke run (< 1 min): small meshes, few states"
    )
    ap.add_argument(
        "--sections", default=",".join(SECTIONS), help="comma list of step, build, pipeline, sweep"
    )
    ap.add_argument(
        "--json",
        help="output JSON (default bench/results/benchmarks.json; --quick: benchmarks_quick.json; a "
        "subset of sections: benchmarks[_quick]_<sections>.json)",
    )
    ap.add_argument(
        "--bench-dir",
        help="build folder holding bench_sweep (default: $CGOPT_BENCH_DIR, the folder of the "
        "cgopt._core in use, build/py, the newest build/*/)",
    )
    ap.add_argument(
        "--terrain",
        default="flat",
        help="flat or a preset (cgopt.TERRAIN_PRESETS) for build, pipeline, sweep",
    )
    ap.add_argument(
        "--threads", type=int, default=2, help="threads of the pipeline and of the headline sweep"
    )
    ap.add_argument("--states", type=int, help="benchmark states of the step section (default 200; quick 40)")
    ap.add_argument("--seed", type=int, default=20080519)
    ap.add_argument("--alpha-deg", type=float, default=30.0)
    ap.add_argument(
        "--toe-extension",
        choices=cgopt.ToeExtension.names(),
        default=cgopt.ModelParams().toe_extension,
        help="the model's toe convention (step and pipeline sections)",
    )
    ap.add_argument("--impulse", type=float, default=2.0)
    ap.add_argument("--keep-transitions", help="keep the pipeline's transitions file at this path")
    ap.add_argument(
        "--transitions",
        help="transitions file for the sweep section (default: the pipeline's, "
        "or a 28 x 15 x 14 x 14 mesh built there when the pipeline is not run)",
    )
    ap.add_argument("--pipeline-child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.pipeline_child:
        print(json.dumps(pipeline_child(json.loads(args.pipeline_child))))
        return 0
    sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    for s in sections:
        if s not in SECTIONS:
            ap.error(f"unknown section {s!r}; choose from {', '.join(SECTIONS)}")
    args.states = args.states or (40 if args.quick else 200)
    args.cpp_reps = 5 if args.quick else 30
    args.scipy_reps = 1 if args.quick else 3
    args.scan_reps = 1 if args.quick else 2
    args.build_reps = 1 if args.quick else 3
    args.sweep_reps = 3 if args.quick else 10
    args.sweep_rounds = 1 if args.quick else 3
    # A run of some sections writes a file of its own: it must not replace the full run's results.
    stem = "benchmarks_quick" if args.quick else "benchmarks"
    if set(sections) != set(SECTIONS):
        stem += "_" + "_".join(s for s in SECTIONS if s in sections)
    json_path = Path(args.json) if args.json else HERE / "results" / f"{stem}.json"
    bench_dir = find_bench_dir(args.bench_dir) if "sweep" in sections else None

    start = time.perf_counter()
    res = {
        "benchmark": "run_benchmarks",
        "quick": args.quick,
        "date_utc": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": {
            "cpu_model": cpu_model(),
            "nproc": os.cpu_count(),
            "load_average_at_start": load_average(),
        },
        "versions": {
            "cgopt": cgopt.__version__,
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
        },
        "cgopt_module": cgopt.__file__,
        "bench_dir": str(bench_dir) if bench_dir else None,
        "targets": TARGETS,
        "note": "times are the best of several repetitions on a shared machine; ratios are the headline",
    }
    log(
        f"run_benchmarks{' --quick' if args.quick else ''}: {res['machine']['cpu_model']}, "
        f"{res['machine']['nproc']} cores, load {res['machine']['load_average_at_start']}; cgopt from {cgopt.__file__}"
    )
    workdir = tempfile.mkdtemp(prefix="cgopt_bench_")
    try:
        transitions_path = args.transitions
        for name in ("step", "build", "pipeline", "sweep"):
            if name not in sections:
                continue
            log(f"\n[{name}]")
            t0 = time.perf_counter()
            if name == "step":
                res["step"] = section_step(args)
            elif name == "build":
                res["build"] = section_build(args)
            elif name == "pipeline":
                want = ("sweep" in sections and not args.transitions) or args.keep_transitions
                save = os.path.join(workdir, "transitions.cgt") if want else None
                res["pipeline"] = section_pipeline(args, save)
                transitions_path = args.transitions or save
            else:
                res["sweep"] = section_sweep(args, transitions_path, bench_dir)
            res.setdefault("section_seconds", {})[name] = time.perf_counter() - t0
        if args.keep_transitions and transitions_path and not args.transitions:
            shutil.move(transitions_path, args.keep_transitions)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    res["machine"]["load_average_at_end"] = load_average()
    res["total_seconds"] = time.perf_counter() - start
    rows, met = summarize(res, args)
    if args.quick:  # small meshes, few states: the targets are for the full run
        met = {}
    res["targets_met"] = met
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(res, indent=1, default=float) + "\n")

    log(
        f"\nSummary (best of repeated runs; load average {res['machine']['load_average_at_start']} at start, "
        f"{res['machine']['load_average_at_end']} at end; {res['total_seconds']:.0f} s in all)"
    )
    print_table(rows)
    if met:
        log("  targets: " + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in met.items()))
    elif args.quick:
        log("  (--quick: small meshes and few states, targets not judged)")
    log(f"  JSON: {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
