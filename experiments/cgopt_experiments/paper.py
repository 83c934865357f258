"""The paper in one command: every study of docs/results.md, as documented there, then its tables
and figures rewritten from the results.

:data:`PLAN` lists the runs (a study under a pair of contact conventions with the options
docs/results.md documents: the paper's 140 x 15 x 14 x 14 mesh for the strategies, one-step,
interpolation and ledger studies; the scan's 35 x 15 x 14 x 14 with 3 halvings; the toe-off
models' 70 x 15 x 14 x 14; the gaits, airborne and rough_limits studies with their own meshes).
:func:`run_plan` runs them into ``<out>/<section>/<variant>/``, all sharing one
:class:`TransitionsStore`, so transitions two studies need are built once; it writes
``<out>/timings.csv`` (seconds per run, and where its transitions came from) and
``<out>/transitions.csv`` (every request). :func:`publish` then writes, from the runs' result
files only:

- ``<docs>/data/<section>/results.csv`` and ``results.md``: the section's rows of every run, with
  the run's conventions as the first columns;
- ``<docs>/figures/``: the figures docs/results.md shows (:data:`FIGURES`);
- ``<docs>/results.md``: each table between ``<!-- cgopt-experiments:<name>:begin -->`` and
  ``<!-- cgopt-experiments:<name>:end -->`` replaced by the table rendered from the rows
  (paper_tables.py); the prose around them is left as it is.

Runs are ordered so that studies sharing transitions follow each other (the store keeps the most
recent ones in memory). Nothing in the tables depends on timing or on the machine, so running the
command twice writes the same tables.
"""

from __future__ import annotations

import concurrent.futures
import csv
import multiprocessing
import os
import shutil
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from cgopt import ToeExtension, ToeOffModel

from . import STUDIES, paper_tables
from .solving import Context, TransitionsStore, log
from .tables import markdown_table, marked_names, markers, read_table, replace_marked, write_table
from .vocabulary import DEFAULT_MESH, PAPER_MESH

CONVENTIONS = (ToeExtension.when_clear, ToeExtension.at_vertical)  # docs/model.md; the default first
TOE_OFF_MODELS = tuple(ToeOffModel)
ROUGH_SCALES = (1.0, 0.5, 0.25, 0.1)
SCAN_TERRAINS = ("flat_gaps", "piecewise_gaps", "downhill", "rough", "mild_bumps")
#: Options a --quick run drops, so that each study runs its smoke version.
FULL_ONLY_OPTIONS = ("mesh", "scales", "iterations")


@dataclass(frozen=True)
class Job:
    """One run of a study: its section of docs/results.md, the study, the contact conventions and
    the study's options (as (name, value) pairs)."""

    section: str
    study: str
    toe_extension: str
    toe_off: str = ToeOffModel.sequential
    options: tuple = ()

    @property
    def variant(self) -> str:
        return f"{self.toe_extension}_{self.toe_off}"

    def folder(self, out: Path) -> Path:
        return Path(out) / self.section / self.variant

    def kwargs(self, quick: bool) -> dict:
        return {k: v for k, v in self.options if not (quick and k in FULL_ONLY_OPTIONS)}


def _plan() -> list[Job]:
    jobs = []
    paper = (("mesh", PAPER_MESH),)
    rough = paper + (("scales", ROUGH_SCALES),)
    for e in CONVENTIONS:
        # One-step and ledger share the rough preset's transitions at every scale; rough_limits
        # the paper mesh at scale 1; interpolation and strategies flat_gaps; strategies the
        # rough preset at scale 1.
        jobs.append(Job("one_step", "one_step", e, options=rough))
        jobs.append(Job("ledger", "ledger", e, options=rough))
        if e == ToeExtension.at_vertical:  # docs/results.md, section 9: run under at_vertical only
            jobs.append(Job("rough_limits", "rough_limits", e))
        jobs.append(Job("interpolation", "interpolation", e, options=paper))
        jobs.append(Job("strategies", "strategies", e, options=paper))
        for p in TOE_OFF_MODELS:
            jobs.append(
                Job(
                    "toe_off_toe_only",
                    "strategies",
                    e,
                    p,
                    paper + (("strategies", ("toe_only",)), ("gif", False)),
                )
            )
        for p in TOE_OFF_MODELS:
            jobs.append(Job("toe_off", "one_step", e, p, (("mesh", DEFAULT_MESH), ("scales", ROUGH_SCALES))))
        jobs.append(Job("gaits", "gaits", e))
        jobs.append(
            Job(
                "scan",
                "scan",
                e,
                options=(
                    ("mesh", (35, 15, 14, 14)),
                    ("iterations", 3),
                    ("strategies", ("pd_toe",)),
                    ("terrains", SCAN_TERRAINS),
                ),
            )
        )
    jobs.append(Job("airborne", "airborne", CONVENTIONS[0]))  # the test acts before the swing
    return jobs


#: Every run of the paper, in the order they run.
PLAN = _plan()

#: The sections (docs/data/<section>/) in the order of docs/results.md, with their titles.
SECTIONS = {
    "gaits": "Period-one gaits on flat ground",
    "strategies": "The three low-level strategies on the paper's terrains",
    "one_step": "The one-step planner against the optimal policy on the rough terrain",
    "interpolation": "Interpolation study on flat_gaps",
    "scan": "Terrain scan: the largest scale with continuous walking",
    "ledger": "Energy ledger of the optimal policy on the rough terrain",
    "airborne": "Mesh states a toe-off sends airborne",
    "toe_off": "The one-step planner and the optimal policy under each toe-off model (70x15x14x14)",
    "toe_off_toe_only": "Toe-off alone under each toe-off model",
    "rough_limits": "What limits PD + toe-off on the rough terrain",
}

#: Figures docs/results.md shows: (section, file the study writes, name in docs/figures without the
#: extension; '{e}' is the toe extension). Only runs under the sequential toe-off are drawn from.
FIGURES = [
    ("strategies", "footholds_pd_toe_rough.png", "footholds_pd_toe_rough_{e}"),
    ("strategies", "footholds_pd_toe_flat_gaps.png", "footholds_pd_toe_flat_gaps_{e}"),
    ("strategies", "footholds_pd_toe_piecewise_gaps.png", "footholds_pd_toe_piecewise_gaps_{e}"),
    ("strategies", "footholds_pd_only_downhill.png", "footholds_pd_only_downhill_{e}"),
    ("strategies", "footholds_toe_only_mild_bumps.png", "footholds_toe_only_mild_bumps_{e}"),
    ("strategies", "states_toe_only_mild_bumps.png", "states_toe_only_mild_bumps_{e}"),
    ("strategies", "value_slice_pd_toe_flat_gaps.png", "value_slice_pd_toe_flat_gaps_{e}"),
    ("strategies", "policy_slice_pd_toe_flat_gaps.png", "policy_slice_pd_toe_flat_gaps_{e}"),
    ("strategies", "walker_pd_toe_*.gif", "walker_pd_toe_{e}"),
    ("one_step", "footholds_rough0.25_optimal_lookahead.png", "footholds_rough0.25_optimal_lookahead_{e}"),
    ("one_step", "footholds_rough0.25_one_step_28.png", "footholds_rough0.25_one_step_28_{e}"),
    ("one_step", "states_rough0.25_optimal_lookahead.png", "states_rough0.25_optimal_lookahead_{e}"),
    ("one_step", "states_rough0.25_one_step_28.png", "states_rough0.25_one_step_28_{e}"),
    ("ledger", "ledger_rough1.png", "ledger_rough1_{e}"),
    ("airborne", "airborne_flat_P2.png", "airborne_flat_P2"),
]


def select(sections=None) -> list[Job]:
    """The runs of PLAN in the given sections (None: all)."""
    unknown = set(sections or ()) - set(SECTIONS)
    if unknown:
        raise ValueError(f"unknown section(s) {sorted(unknown)}; known: {', '.join(SECTIONS)}")
    return [j for j in PLAN if not sections or j.section in sections]


def lanes_of(jobs: list[Job], lanes: int) -> list[list[Job]]:
    """The jobs in at most `lanes` groups that share no transitions, each in plan order (which puts
    the studies that share transitions next to each other): grouped by toe extension (part of every
    transitions identity, so jobs under different extensions never share), the groups dealt
    round-robin to the lanes."""
    groups: dict[str, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.toe_extension, []).append(job)
    out: list[list[Job]] = [[] for _ in range(max(1, min(lanes, len(groups))))]
    for i, group in enumerate(groups.values()):
        out[i % len(out)].extend(group)
    order = {id(job): i for i, job in enumerate(jobs)}
    return [sorted(lane, key=lambda job: order[id(job)]) for lane in out if lane]


def run_plan(ctx: Context, out: Path, jobs: list[Job], quick: bool = False, lanes: int = 1) -> list[dict]:
    """Run the jobs into <out>, each under its conventions; returns (and writes to <out>/timings.csv)
    one timing row per job, in plan order, and writes <out>/transitions.csv (every request).

    lanes = 1: one after the other with ctx's store. lanes > 1: the groups of :func:`lanes_of` run at
    once, each in its own process with a store of ctx.store's settings, so that one lane's
    single-threaded work (trials, figures, the serial parts of value iteration) overlaps the other's
    builds. No result depends on this: each job's files come from its own inputs alone."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    index = {id(job): i for i, job in enumerate(jobs)}
    groups = lanes_of(jobs, lanes)
    if len(groups) == 1:
        timings = _run_jobs(ctx, out, jobs, quick, index, len(jobs), out / "timings.csv")
        requests = ctx.store.requests
    else:
        timings, requests = _run_lanes(ctx, out, groups, quick, index, len(jobs))
    _write_rows(out / "timings.csv", timings)
    _write_rows(
        out / "transitions.csv",
        [
            {
                "label": r.label,
                "identity_sha1": r.identity_sha1,
                "rows": r.rows,
                "source": r.source,
                "seconds": round(r.seconds, 2),
                "cpu_seconds": round(r.cpu_seconds, 2),
            }
            for r in requests
        ],
    )
    elapsed = time.perf_counter() - t_all
    ctx.log(
        f"paper: {len(jobs)} runs in {elapsed:.0f} s ({len(groups)} lane(s)); timings in {out / 'timings.csv'}"
    )
    ctx.log(f"paper: time per study ({elapsed:.0f} s elapsed in all)\n" + time_table(timings))
    return timings


def _run_jobs(
    ctx: Context, out: Path, jobs: list[Job], quick: bool, index: dict, total: int, progress: Path
) -> list[dict]:
    """Run the jobs one after the other with ctx's store: their timing rows, also written to
    `progress` as each job finishes (so that a run stopped half-way says where its time went)."""
    timings = []
    for job in jobs:
        i = index[id(job)]
        jctx = ctx.with_conventions(job.toe_extension, job.toe_off)
        ctx.log(f"paper [{i + 1}/{total}] {job.section} ({job.study}, {job.variant})")
        first_request = len(ctx.store.requests)
        t0, c0 = time.perf_counter(), time.process_time()
        STUDIES[job.study](jctx, job.folder(out), quick=quick, **job.kwargs(quick))
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        req = ctx.store.requests[first_request:]
        built = [r for r in req if r.source in ("built", "resumed")]
        timings.append(
            {
                "job": i + 1,
                "section": job.section,
                "study": job.study,
                "variant": job.variant,
                "seconds": round(seconds, 1),
                "cpu_seconds": round(cpu, 1),
                "transitions_built": len(built),
                "build_seconds": round(sum(r.seconds for r in built), 1),
                "build_cpu_seconds": round(sum(r.cpu_seconds for r in built), 1),
                "from_memory": sum(r.source == "memory" for r in req),
                "from_cache": sum(r.source == "cache" for r in req),
                "other_seconds": round(seconds - sum(r.seconds for r in req), 1),
            }
        )
        ctx.log(
            f"paper {job.section} {job.variant}: {seconds:.0f} s, {len(built)} builds "
            f"({timings[-1]['build_seconds']:.0f} s), {timings[-1]['from_memory']} from memory"
        )
        _write_rows(progress, timings)
    return timings


@dataclass(frozen=True)
class _LaneSettings:
    """What a lane's process needs to make its own context: ctx's store settings and trial starts."""

    folder: Path | None
    memory_bytes: int
    threads: int
    starts_top: int
    name: str

    def context(self) -> Context:
        def lane_log(msg: str) -> None:
            log(f"({self.name}) {msg}")

        store = TransitionsStore(self.folder, self.memory_bytes, self.threads, log_fn=lane_log)
        return Context(store=store, starts_top=self.starts_top, log=lane_log)


def _lane(
    settings: _LaneSettings,
    out: Path,
    jobs: list[Job],
    quick: bool,
    index: list[int],
    total: int,
    progress: Path,
):
    """One lane's jobs in a process of its own: (timing rows, transitions requests)."""
    ctx = settings.context()
    timings = _run_jobs(ctx, out, jobs, quick, {id(j): i for j, i in zip(jobs, index)}, total, progress)
    return timings, ctx.store.requests


def _lane_timings(out: Path, k: int) -> Path:
    """Where lane k writes its timing rows while the run goes on."""
    return out / f"timings.lane{k + 1}.csv"


def _exit_with_parent(parent: int) -> None:
    """In a lane's process: exit when the command that started it is gone (killed, say), instead of
    running its jobs on with nobody to collect them."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _run_lanes(ctx: Context, out: Path, groups: list[list[Job]], quick: bool, index: dict, total: int):
    """The groups at once, one spawned process each (a fork would copy OpenMP's thread pool, which
    does not survive it): the timing rows in plan order and every lane's requests."""
    # The lanes' OpenMP threads outnumber the cores: waiting threads sleep rather than spin, or a
    # spinning thread takes the core a working one needs (a value iteration on a loaded machine ran
    # 7x slower spinning, docs/benchmarks.md). Read once by OpenMP as each lane's process starts.
    policy = os.environ.get("OMP_WAIT_POLICY")
    os.environ["OMP_WAIT_POLICY"] = policy or "PASSIVE"
    store = ctx.store
    try:
        with concurrent.futures.ProcessPoolExecutor(
            max_workers=len(groups),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futures = [
                pool.submit(
                    _lane,
                    _LaneSettings(
                        store.folder, store.memory_bytes, store.threads, ctx.starts_top, f"lane {k + 1}"
                    ),
                    out,
                    group,
                    quick,
                    [index[id(j)] for j in group],
                    total,
                    _lane_timings(out, k),
                )
                for k, group in enumerate(groups)
            ]
            concurrent.futures.wait(futures, return_when=concurrent.futures.FIRST_EXCEPTION)
            failed = [f.exception() for f in futures if f.done() and f.exception() is not None]
            if failed:  # stop the other lane now rather than when it is done
                for p in multiprocessing.active_children():
                    p.terminate()
                raise failed[0]
            results = [f.result() for f in futures]
    finally:
        if policy is None:
            del os.environ["OMP_WAIT_POLICY"]
    for k in range(len(groups)):  # merged into <out>/timings.csv by the caller
        _lane_timings(out, k).unlink(missing_ok=True)
    timings = sorted((t for r in results for t in r[0]), key=lambda t: t["job"])
    return timings, [req for r in results for req in r[1]]


def time_table(timings: list[dict]) -> str:
    """The runs' timing rows summed per study (section), in the order they ran, and their total:
    wall and CPU seconds, transitions built and the seconds their builds took, requests served from
    memory or the cache, and the rest (solving, trials, figures)."""
    keys = ("seconds", "cpu_seconds", "transitions_built", "build_seconds", "from_memory", "from_cache")
    per: dict[str, dict] = {}
    for t in timings:
        row = per.setdefault(t["section"], dict.fromkeys(keys, 0))
        for k in keys:
            row[k] += t[k]
    total = {k: sum(r[k] for r in per.values()) for k in keys}
    body = [[name, *(_time_cell(r[k]) for k in keys)] for name, r in [*per.items(), ("total", total)]]
    header = ["study", "wall s", "CPU s", "builds", "build s", "from memory", "from cache"]
    return markdown_table(header, body)


def _time_cell(v) -> str:
    return f"{v:.1f}" if isinstance(v, float) else str(v)


def _write_rows(path: Path, rows: list[dict]) -> None:
    if not rows:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


# ---------------------------------------------------------------------------------------------
# Publishing: docs/data, docs/figures and the tables of docs/results.md, from the runs' files


def _value(text: str):
    """A results.csv cell back as the value the study wrote (csv writes str(value), which reads back
    exactly for ints, floats and bools)."""
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def section_rows(out: Path, jobs: list[Job]) -> dict[str, list[dict]]:
    """{section: rows of all its runs, each with toe_extension and toe_off first}, read from the
    runs' results.csv files (runs that wrote none are left out)."""
    rows: dict[str, list[dict]] = {}
    for job in jobs:
        f = job.folder(out) / job.study / "results.csv"
        if not f.exists():
            continue
        conv = {"toe_extension": job.toe_extension, "toe_off": job.toe_off}
        rows.setdefault(job.section, []).extend(
            {**conv, **{k: _value(v) for k, v in r.items()}} for r in read_table(f.parent)
        )
    return rows


def publish(out: Path, docs: Path, jobs: list[Job], log=print) -> list[Path]:
    """Write docs/data/<section>/, docs/figures/ and the marked tables of docs/results.md from the
    runs in <out> (see the module's docstring). Returns the files written."""
    out, docs = Path(out), Path(docs)
    rows = section_rows(out, jobs)
    written = []
    for section, srows in rows.items():
        folder = docs / "data" / section
        write_table(
            folder,
            srows,
            SECTIONS[section],
            "Written by `cgopt-experiments paper` (experiments/cgopt_experiments/paper.py); one row per case "
            "of every run, the run's contact conventions first. docs/results.md explains the columns.",
        )
        written += [folder / "results.csv", folder / "results.md"]
    written += _publish_figures(out, docs / "figures", jobs)
    page = docs / "results.md"
    text = page.read_text() if page.exists() else _bare_page()
    for name in marked_names(text):
        render = paper_tables.RENDERERS.get(name)
        if render is None:
            raise ValueError(
                f"{page}: no table is generated for the marker {name!r} "
                f"(known: {', '.join(paper_tables.RENDERERS)})"
            )
        section = paper_tables.SECTION_OF[name]
        if section in rows:
            text = replace_marked(text, name, render(rows[section]))
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
    written.append(page)
    log(f"paper: wrote {len(written)} files under {docs}")
    return written


def _publish_figures(out: Path, dest: Path, jobs: list[Job]) -> list[Path]:
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    for job in jobs:
        if job.toe_off != ToeOffModel.sequential:
            continue
        for section, pattern, name in FIGURES:
            if section != job.section:
                continue
            for src in sorted((job.folder(out) / job.study).glob(pattern)):
                target = dest / (name.format(e=job.toe_extension) + src.suffix)
                shutil.copyfile(src, target)
                written.append(target)
    return written


def _bare_page() -> str:
    """A page with every generated table under its name (for a publish without docs/results.md)."""
    parts = ["# cgopt-experiments paper", ""]
    for name in paper_tables.RENDERERS:
        begin, end = markers(name)
        parts += [f"## {name}", "", begin, end, ""]
    return "\n".join(parts)
