"""The terrain scan (paper, Section III: each terrain "scaled up until the value iteration failed to
converge on a stable walking policy"): the largest scale of a terrain at which a strategy walks.

:func:`bisect_scale` is ``cg_solve --stage scan``'s bisection itself (``cgopt.bisect_scale``, C++
``scale_bisection.hpp``, which documents its rules), over a Python predicate. The scan study uses
it with ``grow=True``: while the walker walks at the upper end it is doubled (up to
``cgopt.SCAN_GROW_LIMIT``), so that terrains walkable beyond ``max_scale`` are bracketed
(docs/results.md: "scale 0 first, then 1, doubling while it walks, then 3 halvings").

What "walks" means is the caller's: ``run_scan`` judges one trial of the configured controller from
the node of largest value; the scan study (:func:`walks_at`) judges the barycentric policy and the
value lookahead from the best of the highest-value nodes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

import cgopt

from .solving import Context, best_trial, solve
from .tables import write_table
from .vocabulary import mesh_name, strategy, terrain_of, terrain_statistics


def bisect_scale(walks: Callable[[float], bool], max_scale: float, iterations: int, grow: bool = False):
    """(largest walking scale, first failing scale or None, [(scale, walks), ...] in probe order):
    ``cgopt.bisect_scale``, with the predicate's verdicts taken as bools."""
    return cgopt.bisect_scale(lambda scale: bool(walks(scale)), max_scale, iterations, grow)


def walks_at(
    ctx: Context, strat: str, tname: str, scale: float, counts, duration: float
) -> tuple[bool, dict]:
    """Whether the barycentric policy or the value lookahead of `strat` on terrain `tname` at `scale`
    walks `duration` seconds from one of the ctx.starts_top highest-value nodes, and the trials'
    times and failures."""
    control, actions = strategy(strat)
    s = solve(
        ctx, terrain_of(tname, scale), control, actions, counts, label=f"scan {strat} {tname} x{scale:g}"
    )
    info = {"J_max_m": float(np.max(s.sol.value))}
    ok = False
    for kind in ("barycentric", "lookahead"):
        _, (_, tr) = best_trial(s, kind, duration, ctx.starts_top)
        info[f"{kind}_time_s"] = tr.time
        info[f"{kind}_failure"] = tr.failure
        ok = ok or not tr.fell
    return ok, info


def run(
    ctx: Context,
    out: Path,
    quick: bool = False,
    mesh=None,
    iterations: int | None = None,
    max_scale: float = 1.0,
    strategies=None,
    terrains=None,
) -> list[dict]:
    """For each (strategy, terrain): the largest scale with continuous walking (bisect_scale with
    bracket growth, judged by walks_at). Defaults: PD + toe-off and PD only on the four showcase
    presets, 35x15x14x14, 30 s trials, 4 halvings (quick: one case on 20x8x8x8, 15 s, 2 halvings)."""
    out = Path(out) / "scan"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or ((20, 8, 8, 8) if quick else (35, 15, 14, 14))
    duration = 15.0 if quick else 30.0
    iters = iterations if iterations is not None else (2 if quick else 4)
    cases = [
        (s, t)
        for s in (strategies or ["pd_toe", "pd_only"])
        for t in (terrains or ["flat_gaps", "piecewise_gaps", "downhill", "rough"])
    ]
    if quick:
        cases = [("pd_toe", "rough")]
    rows = []
    for strat, tname in cases:

        def walks(scale, strat=strat, tname=tname):
            ok, info = walks_at(ctx, strat, tname, scale, counts, duration)
            ctx.log(f"scan {strat} {tname} scale {scale:.4g}: {'walks' if ok else 'falls'} {info}")
            return ok

        lo, hi, probes = bisect_scale(walks, max_scale, iters, grow=True)
        st = terrain_statistics(tname, lo)
        rows.append(
            {
                "strategy": strat,
                "terrain": tname,
                "mesh": mesh_name(counts),
                "largest_walking_scale": lo,
                "smallest_failing_scale": hi if hi is not None else float("nan"),
                "sd_cm_at_scale": st["sd_cm"],
                "max_to_min_cm_at_scale": st["max_to_min_cm"],
                "gap_mean_cm_at_scale": st["gap_mean_cm"],
                "gap_max_cm_at_scale": st["gap_max_cm"],
                "evaluations": len(probes),
                "trace": "; ".join(f"{sc:.3g}:{'W' if ok else 'F'}" for sc, ok in probes),
            }
        )
        write_table(
            out,
            rows,
            "Terrain scan: the largest scale with continuous walking",
            f"Mesh {mesh_name(counts)}, gamma 0.99; walking = the barycentric policy or the "
            f"value lookahead walks {duration:g} s from one of the {ctx.starts_top} highest-value "
            f"nodes; scale 0, then {max_scale:g}, doubling while it walks, then {iters} halvings.",
            ctx.conventions,
        )
    return rows
