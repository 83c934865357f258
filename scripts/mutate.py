#!/usr/bin/env python3
"""Mutation testing of the C++ core: does CTest notice a deliberate one-line bug?

Each entry of MUTATIONS below is one mutant: a file, a piece of its text (which must occur exactly
once), the text that replaces it, and what the change breaks. The script copies the working tree
(tracked and untracked files, as `git ls-files` lists them: uncommitted edits included) to a scratch
folder, configures its own build there (Release, no LTO, no Python module, no benchmarks, no
MPI/PETSc: only the core and tests/cpp), builds it and runs CTest once unmutated (every test must
pass), then for each mutant: applies it, rebuilds (incremental: the one source and the test
executable), runs CTest and puts the file back. A mutant is *killed* when a test fails, *survived*
when every test passes, *stillborn* when it does not compile (the list is wrong then). The real tree
is never touched.

  .venv/bin/python scripts/mutate.py                 # every mutant; a Markdown table on stdout
  .venv/bin/python scripts/mutate.py --only mesh-nearest-floor bary-skip-strict
  .venv/bin/python scripts/mutate.py --list          # the list, without building
  options: --scratch DIR (default /tmp/cgopt-mutate), --jobs N (default 2), --report FILE (the
  table written to FILE too), --keep (leave the scratch folder; a rerun then starts incremental),
  --tree DIR (mutate a copy of another checkout, e.g. `git archive <commit> | tar -x -C DIR`, to
  compare test suites; default: this working tree)

Time on the project's 2-core machine: the first build of the scratch copy takes minutes (longer
when the cores are shared), then about a minute per mutant (recompiling one source, relinking the
tests, the CTest run); docs/robustness.md records a whole pass. Exit status: 0 if every mutant was
killed, 1 if one survived or was stillborn, 2 if the unmutated tree failed its tests.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# (name, file, original text, mutated text, what it breaks). Keep each original unique in its file.
MUTATIONS = [
    # --- mesh.cpp: nearest node and the Kuhn interpolation (policy execution, every transition row)
    (
        "mesh-nearest-floor",
        "cpp/src/mesh.cpp",
        "i[d] = cell + (frac >= 0.5 ? 1 : 0);",
        "i[d] = cell;",
        "nearest node by flooring instead of rounding (issue 32's mutation a)",
    ),
    (
        "mesh-nearest-half-down",
        "cpp/src/mesh.cpp",
        "i[d] = cell + (frac >= 0.5 ? 1 : 0);",
        "i[d] = cell + (frac > 0.5 ? 1 : 0);",
        "a coordinate exactly half-way goes to the lower node (mesh.hpp: the upper)",
    ),
    (
        "mesh-nearest-no-wrap",
        "cpp/src/mesh.cpp",
        "if (d == 0 && i[d] == spec_.count[0]) i[d] = 0;",
        "if (d == 0 && i[d] > spec_.count[0]) i[d] = 0;",
        "the nearest node past the last X1m node is not wrapped to node 0",
    ),
    (
        "interp-no-wrap",
        "cpp/src/mesh.cpp",
        "if (d == 0 && v[d] == spec_.count[0]) v[d] = 0;  // wrap X1m",
        "// X1m not wrapped",
        "a simplex across the X1m period edge points past the last node",
    ),
    (
        "interp-ascending-order",
        "cpp/src/mesh.cpp",
        "return f[a] > f[b] || (f[a] == f[b] && a < b);",
        "return f[a] < f[b] || (f[a] == f[b] && a < b);",
        "the Kuhn simplex walked in increasing fraction order: wrong simplex, negative weights",
    ),
    (
        "interp-first-weight",
        "cpp/src/mesh.cpp",
        "out.weight[0] = 1.0 - f[order[0]];",
        "out.weight[0] = 1.0 - f[order[1]];",
        "the first vertex's weight from the second-largest fraction",
    ),
    (
        "locate-no-top-clamp",
        "cpp/src/mesh.cpp",
        "cell = std::min(static_cast<int>(std::floor(s)), n - 2);",
        "cell = static_cast<int>(std::floor(s));",
        "a point on a non-periodic upper end gets a cell past the last node",
    ),
    (
        "locate-open-above",
        "cpp/src/mesh.cpp",
        "if (s < 0.0 || s > n - 1) return false;",
        "if (s < 0.0) return false;",
        "a point above a non-periodic range is not the fall state",
    ),
    # --- controllers.cpp: the policy controllers and the value lookahead
    (
        "bary-skip-strict",
        "cpp/src/controllers.cpp",
        "table.value[b.node[v]] <= 0.0) continue;",
        "table.value[b.node[v]] < 0.0) continue;",
        "the barycentric controller keeps vertices where every action falls (issue 32's mutation b)",
    ),
    (
        "bary-no-renormalise",
        "cpp/src/controllers.cpp",
        "a.alpha_des /= total;",
        "a.alpha_des /= 1.0;",
        "alpha_des not renormalised after leaving vertices out",
    ),
    (
        "bary-no-fallback",
        "cpp/src/controllers.cpp",
        "if (total <= 0.0) return fallback;",
        "if (total < 0.0) return fallback;",
        "when every vertex falls, 0/0 instead of the fallback action",
    ),
    (
        "nearest-outside-node0",
        "cpp/src/controllers.cpp",
        "return k < 0 ? fallback : table.actions.action(table.policy[k]);",
        "return table.actions.action(table.policy[k < 0 ? 0 : k]);",
        "outside the mesh the nearest-node controller takes node 0's action, not the fallback",
    ),
    (
        "lookahead-no-gamma",
        "cpp/src/controllers.cpp",
        "o.distance + table->gamma * interpolated_value(",
        "o.distance + interpolated_value(",
        "the value lookahead does not discount the landing's value",
    ),
    (
        "lookahead-tie-last",
        "cpp/src/controllers.cpp",
        "      if (q > best) {\n        best = q;\n        best_action = Action{table->actions",
        "      if (q >= best) {\n        best = q;\n        best_action = Action{table->actions",
        "the value lookahead's ties go to the last action, not the first",
    ),
    # --- value_iteration.cpp
    (
        "vi-no-gamma",
        "cpp/src/value_iteration.cpp",
        "return L.reward[i] + gamma * acc;",
        "return L.reward[i] + acc;",
        "the Bellman backup drops the discount",
    ),
    (
        "vi-evaluation-no-gamma",
        "cpp/src/value_iteration.cpp",
        "out[P.node[i]] = P.reward[i] + gamma * acc;",
        "out[P.node[i]] = P.reward[i] + acc;",
        "modified policy iteration's evaluation sweeps drop the discount",
    ),
    (
        "vi-tie-highest",
        "cpp/src/value_iteration.cpp",
        "    const double q = live_value(L, i, J, gamma);\n    if (q > best) {",
        "    const double q = live_value(L, i, J, gamma);\n    if (q >= best) {",
        "the greedy step's ties go to the highest action index, not the lowest",
    ),
    # --- impact.cpp: heel strike and rewind
    (
        "impact-impulse-sign",
        "cpp/src/impact.cpp",
        "momenta[0] += cross(-lead, impulse * e1);",
        "momenta[0] -= cross(-lead, impulse * e1);",
        "the toe-off impulse's moment about the leading toe with the wrong sign",
    ),
    (
        "rewind-x",
        "cpp/src/impact.cpp",
        "pre.x = post.x - pre.swing_toe_dx(p);",
        "pre.x = post.x + pre.swing_toe_dx(p);",
        "the rewound pre-collision state's stance toe on the wrong side",
    ),
    # --- toe_off.cpp and the step simulator's toe-off
    (
        "toeoff-work-double",
        "cpp/src/toe_off.cpp",
        "out.toe_off_work = 0.5 * impulse * e1.dot(f.J_trail * v_push);",
        "out.toe_off_work = impulse * e1.dot(f.J_trail * v_push);",
        "the push's work without the mean of the velocities before and after",
    ),
    (
        "toeoff-airborne-threshold",
        "cpp/src/toe_off.cpp",
        "if (out.lead_velocity_after_push.dot(lead_normal) >= 0.0)",
        "if (out.lead_velocity_after_push.dot(lead_normal) >= 1e-3)",
        "the sequential airborne test lets a leading toe that leaves the ground slowly (< 1 mm/s) strike",
    ),
    (
        "stepsim-toeoff-from-post",
        "cpp/src/step_simulator.cpp",
        "toe_off_strike(model_, pre, impulse, lead_normal, trail_normal);",
        "toe_off_strike(model_, s, impulse, lead_normal, trail_normal);",
        "the toe-off pushes from the post-collision state instead of the rewound one",
    ),
    # --- terrain.cpp
    (
        "terrain-wrap-negative",
        "cpp/src/terrain.cpp",
        "if (u < 0.0) u += period_;",
        "if (u < 0.0) u = -u;",
        "terrain heights left of x = 0 mirrored instead of periodic",
    ),
    (
        "terrain-grade-per-period",
        "cpp/src/terrain.cpp",
        "const std::size_t k = piece(u);\n  return bv_[k] + bs_[k] * (u - bx_[k]) + grade_ * x;",
        "const std::size_t k = piece(u);\n  return bv_[k] + bs_[k] * (u - bx_[k]) + grade_ * u;",
        "a profile's grade restarts every period (a sawtooth) instead of accumulating",
    ),
    (
        "gap-end-inclusive",
        "cpp/src/terrain.cpp",
        "return u < it->end;",
        "return u <= it->end;",
        "a foothold exactly at a gap's end counts as in the gap (gaps are [start, end))",
    ),
    # --- first_passage.cpp: MFPT and the chain's spectrum
    (
        "mfpt-no-gamma",
        "cpp/src/first_passage.cpp",
        "const ColMajor M = gamma * ColMajor(Q);",
        "const ColMajor M = ColMajor(Q);",
        "mfpt_per_state ignores its discount",
    ),
    (
        "qsd-right-eigenvector",
        "cpp/src/first_passage.cpp",
        "const ColMajor Qt(Q.transpose());",
        "const ColMajor Qt(Q);",
        "the quasi-stationary distribution from Q instead of its transpose",
    ),
    (
        "mfpt-eigen-off-by-one",
        "cpp/src/first_passage.cpp",
        ": 1.0 / (1.0 - lambda2);",
        ": lambda2 / (1.0 - lambda2);",
        "1/(1 - lambda2) without the falling step",
    ),
    (
        "fall-probability",
        "cpp/src/first_passage.cpp",
        "a.fall[r] = std::clamp(1.0 - sum, 0.0, 1.0);",
        "a.fall[r] = std::clamp(sum, 0.0, 1.0);",
        "the one-step fall probability as the probability of not falling",
    ),
    # --- transition_rows.cpp
    (
        "row-reward-half",
        "cpp/src/transition_rows.cpp",
        "T_.reward[r] = o.distance;\n  T_.outcome[r] = static_cast<std::uint8_t>(StepFailure::kNone);",
        "T_.reward[r] = 0.5 * o.distance;\n  T_.outcome[r] = static_cast<std::uint8_t>(StepFailure::kNone);",
        "a transition's reward half the distance its step walked",
    ),
]


def run(cmd, cwd=None, quiet=True, timeout=None):
    return subprocess.run(cmd, cwd=cwd, capture_output=quiet, text=True, timeout=timeout, check=False)


def copy_tree(tree: Path, dest: Path) -> None:
    """The tree's files into dest/src (of a git work tree: tracked and untracked, not ignored;
    otherwise every file), updating only files whose content changed (so that a kept scratch build
    stays incremental)."""
    if (tree / ".git").exists():
        listed = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=tree, capture_output=True, check=True,
        ).stdout.decode().split("\0")  # fmt: skip
    else:
        listed = [str(p.relative_to(tree)) for p in tree.rglob("*") if p.is_file()]
    src = dest / "src"
    for rel in filter(None, listed):
        a, b = tree / rel, src / rel
        if not a.is_file():
            continue  # deleted but not yet staged
        if b.exists() and b.read_bytes() == a.read_bytes():
            continue
        b.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(a, b)


def tool(name: str) -> str:
    """cmake / ctest / ninja from the virtual environment, else from PATH."""
    venv = ROOT / ".venv" / "bin" / name
    return str(venv) if venv.exists() else (shutil.which(name) or name)


def configure_and_build(dest: Path, jobs: int) -> None:
    build = dest / "build"
    if not (build / "CMakeCache.txt").exists():
        args = [
            tool("cmake"), "-S", str(dest / "src"), "-B", str(build), "-G", "Ninja",
            f"-DCMAKE_MAKE_PROGRAM={tool('ninja')}", "-DCMAKE_BUILD_TYPE=Release",
            "-DCGOPT_BUILD_TESTS=ON", "-DCGOPT_BUILD_PYTHON=OFF", "-DCGOPT_BUILD_BENCH=OFF",
            "-DCGOPT_LTO=OFF", "-DCGOPT_MPI=OFF", "-DCGOPT_PETSC=OFF",
        ]  # fmt: skip
        r = run(args)
        if r.returncode != 0:
            sys.exit(f"mutate: cmake failed:\n{r.stdout}\n{r.stderr}")
    r = run([tool("cmake"), "--build", str(build), "-j", str(jobs), "--target", "cgopt_tests"])
    if r.returncode != 0:
        sys.exit(f"mutate: the unmutated tree does not build:\n{r.stdout[-4000:]}")


def build_tests(dest: Path, jobs: int) -> bool:
    r = run([tool("cmake"), "--build", str(dest / "build"), "-j", str(jobs), "--target", "cgopt_tests"])
    return r.returncode == 0


def ctest(dest: Path, jobs: int) -> list[str]:
    """The names of the failing tests (empty: all passed)."""
    r = run([tool("ctest"), "--test-dir", str(dest / "build"), "-j", str(jobs), "--timeout", "300"])
    failed = []
    for line in r.stdout.splitlines():
        line = line.strip()
        if " - " in line and line.endswith(("(Failed)", "(Timeout)", "(SEGFAULT)", "(Subprocess aborted)",
                                             "(Child aborted)", "(Exception)", "(Not Run)")):  # fmt: skip
            failed.append(line.split(" - ", 1)[1].rsplit(" (", 1)[0])
    if r.returncode != 0 and not failed:
        failed.append("(ctest failed: " + (r.stdout.strip().splitlines() or ["no output"])[-1] + ")")
    return failed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scratch", type=Path, default=Path("/tmp/cgopt-mutate"))
    ap.add_argument("--tree", type=Path, default=ROOT, help="the tree to copy (default: this one)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="+", metavar="NAME")
    ap.add_argument("--report", type=Path)
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args(argv)
    mutants = [m for m in MUTATIONS if not args.only or m[0] in args.only]
    unknown = set(args.only or ()) - {m[0] for m in MUTATIONS}
    if unknown:
        sys.exit(f"mutate: unknown mutant(s) {sorted(unknown)}; --list shows them")
    if len({m[0] for m in MUTATIONS}) != len(MUTATIONS):
        sys.exit("mutate: two mutants share a name")
    tree = args.tree.resolve()
    for name, rel, original, _, _ in mutants:  # check the list against the tree before building
        if not (tree / rel).is_file():
            sys.exit(f"mutate: {name}: {rel} does not exist (moved? update MUTATIONS)")
        n = (tree / rel).read_text().count(original)
        if n != 1:
            sys.exit(f"mutate: {name}: its original text occurs {n} times in {rel}, not once")
    if args.list:
        for name, rel, _, _, what in mutants:
            print(f"{name:28s} {rel:32s} {what}")
        return 0

    t_all = time.perf_counter()
    args.scratch.mkdir(parents=True, exist_ok=True)
    copy_tree(tree, args.scratch)
    print(f"mutate: building {args.scratch}/build (first time: minutes)", file=sys.stderr, flush=True)
    configure_and_build(args.scratch, args.jobs)
    baseline = ctest(args.scratch, args.jobs)
    if baseline:
        print(f"mutate: the unmutated tree fails {baseline}", file=sys.stderr)
        return 2
    setup_seconds = time.perf_counter() - t_all

    rows = []
    for i, (name, rel, original, mutated, what) in enumerate(mutants, 1):
        path = args.scratch / "src" / rel
        text = path.read_text()
        t0 = time.perf_counter()
        path.write_text(text.replace(original, mutated))
        try:
            if not build_tests(args.scratch, args.jobs):
                status, failed = "stillborn", []
            else:
                failed = ctest(args.scratch, args.jobs)
                status = "killed" if failed else "survived"
        finally:
            path.write_text(text)
        seconds = time.perf_counter() - t0
        rows.append((name, rel, what, status, failed, seconds))
        print(
            f"mutate [{i}/{len(mutants)}] {name}: {status}"
            + (f" by {len(failed)} test(s), e.g. {failed[0]}" if failed else "")
            + f" ({seconds:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    build_tests(args.scratch, args.jobs)  # leave the scratch build unmutated

    lines = [
        "| mutant | file | what it breaks | result | tests that failed |",
        "|---|---|---|---|---|",
    ]
    for name, rel, what, status, failed, _ in rows:
        shown = ", ".join(f"`{t}`" for t in failed[:3]) + (
            f" (+{len(failed) - 3})" if len(failed) > 3 else ""
        )
        lines.append(f"| `{name}` | `{rel}` | {what} | **{status}** | {shown or '–'} |")
    killed = sum(r[3] == "killed" for r in rows)
    total = time.perf_counter() - t_all
    lines += [
        "",
        f"{killed} of {len(rows)} killed; build and unmutated CTest {setup_seconds:.0f} s, "
        f"mutants {total - setup_seconds:.0f} s, in all {total:.0f} s (-j {args.jobs}).",
    ]
    table = "\n".join(lines)
    print(table)
    if args.report:
        args.report.write_text(table + "\n")
    if not args.keep:
        shutil.rmtree(args.scratch, ignore_errors=True)
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    os.environ.setdefault("GTEST_COLOR", "no")
    sys.exit(main())
