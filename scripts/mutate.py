#!/usr/bin/env python3
"""Mutation testing of the C++ core: does CTest notice a deliberate one-line bug?

Each line of scripts/mutations.tsv is one mutant: a name, a file, a piece of its text (which must
occur exactly once), the text that replaces it, and what the change breaks. The script copies the working tree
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

Time on the project's 2-core machine (2026-12-24, shared with other builds): the first build of
the scratch copy 7-15 minutes, then about 14 s per mutant (recompiling one source, relinking the
tests, the CTest run): 14-22 minutes for the 30; docs/robustness.md records the pass. Exit status: 0 if every mutant was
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

LIST = Path(__file__).resolve().with_name("mutations.tsv")


def load_mutations(path: Path = LIST) -> list[tuple[str, str, str, str, str]]:
    """(name, file, original text, mutated text, what it breaks) from the tab-separated list, one
    mutant per line ('#' lines are comments; \\n in a text is a line break, \\\\ a backslash)."""

    def unescape(t: str) -> str:
        return t.replace("\\\\", "\0").replace("\\n", "\n").replace("\0", "\\")

    out = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        fields = line.split("\t")
        if len(fields) != 5:
            sys.exit(f"mutate: {path.name}:{number}: expected 5 tab-separated fields, got {len(fields)}")
        name, rel, original, mutated, what = fields
        out.append((name, rel, unescape(original), unescape(mutated), what))
    return out


MUTATIONS = load_mutations()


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
            name = line.split(" - ", 1)[1].rsplit(" (", 1)[0]
            failed.append(name.split("  # GetParam()")[0].strip())  # a parameterised test's name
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
