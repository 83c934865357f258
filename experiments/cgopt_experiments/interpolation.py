"""Study: how often barycentric interpolation of the policy puts a foot into a gap (paper,
Section IV), against the nearest node's action and the value lookahead, on flat_gaps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import cgopt

from .solving import Context, Solved, controller, count_text, solve, start_state, top_nodes
from .tables import write_table
from .vocabulary import DEFAULT_MESH, QUICK_MESH, mesh_name, strategy, terrain_of

CONTROLLERS = ("barycentric", "barycentric_raw", "nearest", "lookahead")


def gap_study(s: Solved, kind: str, starts, duration: float) -> dict:
    """Trials of one controller from each start node: how many end with a foot in a gap.

    A trial ends at its first fall, so `landed_in_gap` counts trials (= gap landings). For each
    such trial the swing toe's x at the failed strike (from the pre-strike state `outcome.end`)
    is kept in `gap_toe_x`; it lies in a gap.
    """
    ctl = controller(s, kind)
    fails, times, steps, toe_x = {}, [], 0, []
    for n in starts:
        tr = cgopt.run_trial(s.sim, start_state(s, int(n)), ctl, cgopt.TrialParams(duration=duration))
        fails[tr.failure] = fails.get(tr.failure, 0) + 1
        times.append(tr.time)
        steps += tr.successful_steps
        if tr.failure == "landed_in_gap":
            end = tr.steps[-1].outcome.end
            leg = s.model.a + s.model.b
            toe_x.append(end.x + leg * (math.cos(end.theta1) + math.cos(end.theta1 + end.theta2)))
    return {
        "starts": len(starts),
        "failures": fails,
        "landed_in_gap": fails.get("landed_in_gap", 0),
        "walked_full": fails.get("none", 0),
        "median_time_s": float(np.median(times)) if times else float("nan"),
        "steps_total": steps,
        "gap_toe_x": toe_x,
    }


def run(ctx: Context, out: Path, quick: bool = False, mesh=None, starts: int | None = None) -> list[dict]:
    """PD only and PD + toe-off on flat_gaps: `starts` (200) start nodes drawn (seed 1) from the
    policy's walking set (or the 1000 highest-value nodes if it is empty), 30 s trials with each of
    CONTROLLERS (quick: PD + toe-off, 20 starts, 10 s, QUICK_MESH)."""
    out = Path(out) / "interpolation"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    duration = 10.0 if quick else 30.0
    n_starts = starts or (20 if quick else 200)
    rng = np.random.default_rng(1)
    rows = []
    for strat in ["pd_toe"] if quick else ["pd_only", "pd_toe"]:
        control, actions = strategy(strat)
        s = solve(
            ctx, terrain_of("flat_gaps"), control, actions, counts, label=f"interpolation {strat} flat_gaps"
        )
        ws = np.flatnonzero(np.asarray(cgopt.walking_set(s.T, list(s.sol.policy))))
        pool = ws if ws.size else top_nodes(s.sol, 1000)
        chosen = rng.choice(pool, size=min(n_starts, pool.size), replace=False)
        for kind in CONTROLLERS:
            g = gap_study(s, kind, chosen, duration)
            r = {
                "strategy": strat,
                "controller": kind,
                "starts": g["starts"],
                "start_pool": "walking set" if ws.size else "top-value nodes",
                "landed_in_gap": g["landed_in_gap"],
                "landed_in_gap_pct": 100.0 * g["landed_in_gap"] / max(g["starts"], 1),
                "walked_full": g["walked_full"],
                "median_time_s": g["median_time_s"],
                "steps_total": g["steps_total"],
                "gap_landings_per_1000_steps": 1000.0 * g["landed_in_gap"] / max(g["steps_total"], 1),
                "other_failures": count_text(g["failures"], skip=("none", "landed_in_gap")),
            }
            rows.append(r)
            ctx.log(
                f"interpolation {strat} {kind}: gap {r['landed_in_gap']}/{r['starts']}, full {r['walked_full']}"
            )
        write_table(
            out,
            rows,
            "Interpolation study on flat_gaps",
            f"Mesh {mesh_name(counts)}, gamma 0.99; starts drawn (seed 1) from the "
            f"walking set of the policy; trials of {duration:g} s; a trial ends at its first fall.",
            ctx.conventions,
        )
    return rows
