"""Benchmark of cg_solve's distributed build (docs/mpi.md): one configuration run by
cg_solve alone and under `mpirun -n R`, for each R the build's rows/s, each rank's build time and
largest resident set, writing the cache (one file, or a shard per rank), the gather, and the
solve (on rank 0: the in-process solver). The cores are
shared out: R ranks of (cores / R) OpenMP threads each.

    .venv/bin/python bench/bench_mpi.py [--ranks 1 2] [--mesh 140x15x14x14] [--preset rough] [--out DIR]

Default: the paper's mesh on the rough preset with the default job's 21 actions. Every run's
transitions (its file, or its shards) must hold rows bit-identical to the one-process run's
(checked; a mismatch is an error).
Prints a table and writes bench/results/bench_mpi.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import cgopt

# The paper's 21 set points (toe-off fixed at 2 kg m/s) on an N1xN2xN3xN4 mesh: the job of both
# MPI benchmarks (bench_solve.py adds its solver and cache).
ACTIONS_AND_MESH = """
[actions]
alpha_min_deg = 15
alpha_max_deg = 45
alpha_count = 21
impulse_min = 2
impulse_max = 2
impulse_count = 1
[mesh]
x1_count = {x1}
x2_count = {x2}
dtheta1_count = {x3}
dtheta2_count = {x4}
"""
CONFIG = (
    """
[terrain]
type = preset
preset = {preset}"""
    + ACTIONS_AND_MESH
    + """[trial]
duration = 60
start = best_node
[output]
dir = {dir}
"""
)


def parse_mesh(text, prog):
    """(N1, N2, N3, N4) of "N1xN2xN3xN4"; exits naming the option otherwise."""
    try:
        x1, x2, x3, x4 = (int(v) for v in text.lower().split("x"))
    except ValueError:
        sys.exit(f"{prog}: --mesh must be N1xN2xN3xN4, got {text!r}")
    return x1, x2, x3, x4


def transition_rows(path):
    """The identity and arrays of a transitions cache (one file or a shard manifest)."""
    t = cgopt.Transitions.load(str(path))
    return [np.frombuffer(t.identity.encode(), np.uint8), t.successor, t.weight, t.reward, t.outcome]


def cg_solve_path():
    for c in (
        os.environ.get("CGOPT_CG_SOLVE"),
        str(Path(sys.executable).parent / "cg_solve"),
        shutil.which("cg_solve"),
    ):
        if c and Path(c).exists():
            return c
    sys.exit("bench_mpi: cg_solve not found (set CGOPT_CG_SOLVE)")


def mpirun_command(ranks):
    exe = shutil.which("mpirun")
    if exe is None:
        sys.exit("bench_mpi: mpirun not found (Debian: openmpi-bin)")
    # No binding: mpirun's default for 2 ranks or fewer binds each rank to one core, which would
    # put a rank's OpenMP threads on that one core.
    cmd = [exe, "-n", str(ranks), "--oversubscribe", "--bind-to", "none"]
    if os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    return cmd


def run(launcher, cfg, threads, *args, prog="bench_mpi"):
    """One cg_solve run (quiet); returns its wall time. Exits with cg_solve's errors if it fails."""
    cmd = [*launcher, cg_solve_path(), str(cfg), "-j", str(threads), "-q", *args]
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        sys.exit(f"{prog}: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    return wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2], help="R values under mpirun")
    ap.add_argument("--cores", type=int, default=os.cpu_count(), help="cores shared out over the ranks")
    ap.add_argument("--mesh", default="140x15x14x14", help="N1xN2xN3xN4")
    ap.add_argument("--preset", default="rough")
    ap.add_argument("--out", type=Path, default=None, help="run folders (default: a temporary folder)")
    ap.add_argument("--keep", action="store_true", help="keep the run folders")
    ap.add_argument("--json", type=Path, default=Path(__file__).parent / "results" / "bench_mpi.json")
    args = ap.parse_args(argv)
    x1, x2, x3, x4 = parse_mesh(args.mesh, "bench_mpi")
    out = args.out or Path(tempfile.mkdtemp(prefix="bench_mpi_"))
    out.mkdir(parents=True, exist_ok=True)
    load_start = os.getloadavg()[0]
    runs, reference = [], None
    plans = [("one process", 0)] + [(f"mpirun -n {r}", r) for r in args.ranks]
    for label, ranks in plans:
        name = "one" if ranks == 0 else f"r{ranks}"
        cfg = out / f"{name}.ini"
        cfg.write_text(CONFIG.format(preset=args.preset, x1=x1, x2=x2, x3=x3, x4=x4, dir=out / name))
        threads = max(1, args.cores // max(1, ranks))
        launcher = [] if ranks == 0 else mpirun_command(ranks)
        wall = run(launcher, cfg, threads)
        summary = json.loads((out / name / "summary.json").read_text())
        rows = transition_rows(out / name / "transitions.trn")
        if reference is None:
            reference = rows
        elif not all(np.array_equal(a, b) for a, b in zip(rows, reference)):
            sys.exit(f"bench_mpi: {label}'s transitions differ from the one-process build")
        del rows
        info = summary["transitions"]
        ranks_info = info.get("ranks", [])
        entry = {
            "label": label,
            "ranks": max(1, ranks),
            "threads_per_rank": threads,
            "rows": info["rows"],
            "build_seconds": info["build_seconds"],
            "rows_per_second": info["steps_per_second"],
            "save_seconds": info.get("save_seconds", 0.0),
            "gather_seconds": info.get("gather_seconds", 0.0),
            "rank_build_seconds": [k["build_seconds"] for k in ranks_info],
            "rank_max_rss_bytes": [k["max_rss_bytes"] for k in ranks_info],
            "solve_seconds": summary["solve"]["seconds"],
            "trial": {k: summary["trial"].get(k) for k in ("time", "steps", "distance", "failure")},
            "wall_seconds": wall,
        }
        runs.append(entry)
        ranks_text = ", ".join(f"{s:.1f} s" for s in entry["rank_build_seconds"]) or "-"
        rss = ", ".join(f"{b / 2**30:.2f}" for b in entry["rank_max_rss_bytes"]) or "-"
        print(
            f"{label:>13}: {threads} threads/rank, build {entry['build_seconds']:.1f} s "
            f"({entry['rows_per_second']:.0f} rows/s; ranks {ranks_text}; save {entry['save_seconds']:.2f} s; "
            f"gather {entry['gather_seconds']:.2f} s; "
            f"RSS/rank {rss} GiB), solve {entry['solve_seconds']:.2f} s, wall {wall:.1f} s",
            flush=True,
        )
    result = {
        "mesh": args.mesh,
        "preset": args.preset,
        "cores": args.cores,
        "load_average_start": load_start,
        "load_average_end": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "bit_identical": True,
        "runs": runs,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(f"bench_mpi: {args.json}")
    if not args.keep and args.out is None:
        shutil.rmtree(out)


if __name__ == "__main__":
    main()
