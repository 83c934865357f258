#!/usr/bin/env python3
"""What a user and a contributor wait for, measured on this machine (issue 27's three targets).

Sections (all by default; pick with --sections):
  build   the default job's transition build (configs/default.ini, `cg_solve --stage build`) under
          each toe convention ([model] toe_extension = when_clear, the default, and at_vertical):
          rows, seconds, rows/s; target <= 25 s (>= 350k rows/s) under when_clear on 2 cores
  job     the default job end to end (`cg_solve configs/default.ini`: build, solve, 60 s trial):
          wall seconds and the trial's verdict (walked seconds, steps, distance)
  tests   the README's test command (`./scripts/test.sh`, on the tree's existing build): wall
          seconds; target <= 90 s

Every run writes into a fresh temporary folder, so no transitions cache is reused. Results: a
table on stdout and JSON (default bench/results/bench_speed.json) with the machine (CPU, cores,
load average at the start and the end: the machine may be shared, and a loaded machine's times
are upper bounds) and the tree (commit, and whether it has local changes).

  .venv/bin/python bench/bench_speed.py                      # all three, about 4 min unloaded
  .venv/bin/python bench/bench_speed.py --sections build,job --threads 2
  .venv/bin/python bench/bench_speed.py --quick              # the build and job on a 35 x 15 x 14 x 14 mesh, no tests

See docs/benchmarks.md ("Speed of the default job and of the tests").
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

from run_benchmarks import cpu_model, load_average  # noqa: E402

SECTIONS = ("build", "job", "tests")


def cg_solve_path() -> str:
    exe = Path(sys.executable).parent / "cg_solve"
    if not exe.exists():
        sys.exit(f"bench_speed: no cg_solve beside {sys.executable} (run ./scripts/setup.sh)")
    return str(exe)


def default_config(toe_extension: str, quick: bool) -> str:
    """configs/default.ini with the toe convention set (and, for --quick, 35 nodes along X1m)."""
    text = (REPO / "configs" / "default.ini").read_text()
    key = "toe_extension = when_clear"
    if key not in text:
        sys.exit(f"bench_speed: configs/default.ini no longer has '{key}'; update this benchmark")
    text = text.replace(key, f"toe_extension = {toe_extension}")
    if quick:
        text += "\n[mesh]\nx1_count = 35\n"
    return text


def run_cg_solve(config_text: str, stage: str, threads: int) -> tuple[float, dict]:
    """Runs cg_solve on the configuration in a fresh folder; (wall seconds, summary.json)."""
    with tempfile.TemporaryDirectory(prefix="cgopt_bench_speed_") as tmp:
        cfg = Path(tmp) / "config.ini"
        cfg.write_text(config_text)
        out = Path(tmp) / "run"
        cmd = [cg_solve_path(), str(cfg), "--stage", stage, "-o", str(out), "-q", "-j", str(threads)]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            sys.exit(f"bench_speed: {' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
        return wall, json.loads((out / "summary.json").read_text())


def section_build(args) -> dict:
    res = {}
    for toe in ("when_clear", "at_vertical"):
        wall, summary = run_cg_solve(default_config(toe, args.quick), "build", args.threads)
        t = summary["transitions"]
        res[toe] = {
            "rows": t["rows"],
            "build_seconds": t["build_seconds"],
            "rows_per_second": t["rows"] / t["build_seconds"],
            "wall_seconds": wall,
            "outcomes": t["outcomes"],
        }
        print(f"  build, {toe}: {t['rows']} rows in {t['build_seconds']:.1f} s", flush=True)
    return res


def section_job(args) -> dict:
    wall, summary = run_cg_solve(default_config("when_clear", args.quick), "all", args.threads)
    trial = summary.get("trial", {})
    res = {
        "wall_seconds": wall,
        "build_seconds": summary["transitions"]["build_seconds"],
        "walked_seconds": trial.get("time"),
        "steps": trial.get("steps"),
        "distance": trial.get("distance"),
        "fell": trial.get("fell"),
    }
    print(f"  job: {wall:.1f} s", flush=True)
    return res


def section_tests(args) -> dict:
    t0 = time.perf_counter()
    proc = subprocess.run([str(REPO / "scripts" / "test.sh")], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    tail = proc.stdout.strip().splitlines()[-1:] or [""]
    print(f"  tests: {wall:.1f} s ({tail[0]})", flush=True)
    if proc.returncode != 0:
        sys.exit(f"bench_speed: ./scripts/test.sh failed ({proc.returncode}):\n{proc.stdout[-3000:]}")
    return {"wall_seconds": wall, "pytest_summary": tail[0]}


def tree() -> dict:
    def git(*a):
        return subprocess.run(["git", *a], cwd=REPO, capture_output=True, text=True).stdout.strip()

    return {"commit": git("rev-parse", "HEAD"), "local_changes": bool(git("status", "--porcelain"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sections", default=",".join(SECTIONS), help="comma-separated: " + ", ".join(SECTIONS))
    ap.add_argument("--threads", type=int, default=0, help="cg_solve -j (0: every core)")
    ap.add_argument("--quick", action="store_true", help="a 35-node X1m mesh for build and job; no tests")
    ap.add_argument("--out", default=None, help="JSON path (default bench/results/bench_speed[_quick].json)")
    args = ap.parse_args(argv)
    sections = [s for s in args.sections.split(",") if s]
    unknown = sorted(set(sections) - set(SECTIONS))
    if unknown:
        ap.error(f"unknown sections {unknown}; choose from {', '.join(SECTIONS)}")
    if args.quick:
        sections = [s for s in sections if s != "tests"]

    res = {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {
            "cpu": cpu_model(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
            "load_average_start": load_average(),
        },
        "tree": tree(),
        "threads": args.threads,
        "quick": args.quick,
    }
    runners = {"build": section_build, "job": section_job, "tests": section_tests}
    for s in sections:
        res[s] = runners[s](args)
    res["machine"]["load_average_end"] = load_average()

    print(
        f"\nmachine: {res['machine']['cpu']}, {res['machine']['cores']} cores, load "
        f"{res['machine']['load_average_start']} -> {res['machine']['load_average_end']}; "
        f"tree {res['tree']['commit'][:10]}{' (local changes)' if res['tree']['local_changes'] else ''}"
    )
    if "build" in res:
        for toe, b in res["build"].items():
            print(
                f"build {toe:12s} {b['rows']:>10d} rows  {b['build_seconds']:7.1f} s  "
                f"{b['rows_per_second'] / 1e3:7.1f}k rows/s"
            )
    if "job" in res:
        j = res["job"]
        print(
            f"default job  {j['wall_seconds']:7.1f} s end to end (build {j['build_seconds']:.1f} s); "
            f"walked {j['walked_seconds']} s, {j['steps']} steps, {j['distance']} m"
        )
    if "tests" in res:
        print(f"test command {res['tests']['wall_seconds']:7.1f} s  ({res['tests']['pytest_summary']})")
    out = (
        Path(args.out)
        if args.out
        else HERE / "results" / ("bench_speed_quick.json" if args.quick else "bench_speed.json")
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2) + "\n")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
