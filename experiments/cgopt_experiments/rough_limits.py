"""Study: what limits PD + toe-off on the rough terrain, with the model unchanged: finer meshes,
gamma 0.999, the impulse chosen per step, stronger impulses; where the walks fall, and how much of
the viable nodes' interpolation weight leads to nodes from which no step succeeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .solving import (
    Context,
    best_trial,
    fmt_breakdown,
    outcome_breakdown,
    solve,
    valid_node_count,
    viable_nodes,
    walking_node_count,
)
from .tables import write_table
from .vocabulary import DEFAULT_MESH, PAPER_MESH, mesh_name, strategy, terrain_of

#: (label, mesh counts, gamma[, strategy]) of the full study.
VARIANTS = [
    ("default", DEFAULT_MESH, 0.99),
    ("default", DEFAULT_MESH, 0.999),
    ("finer velocities", (70, 15, 21, 21), 0.99),
    ("finer velocities", (70, 15, 21, 21), 0.999),
    ("finer X2m", (70, 22, 14, 14), 0.99),
    ("paper", PAPER_MESH, 0.99),
    ("paper", PAPER_MESH, 0.999),
    ("P chosen in 0..2", DEFAULT_MESH, 0.99, "pd_toe_p_grid"),
    ("P in 2, 3, 4", DEFAULT_MESH, 0.99, "pd_toe_strong"),
]
QUICK_VARIANTS = [("coarse", (20, 8, 8, 8), 0.99), ("coarse", (20, 8, 8, 8), 0.999)]


def last_step_context(trial, terrain) -> dict:
    """Where the trial fell: the failed step's start foothold and the height change of its last
    completed step (+ uphill)."""
    if not trial.fell or not trial.steps:
        return {}
    x = [st.outcome.start.x for st in trial.steps]
    r = {"fall_x_mod_period": float(terrain.wrap(x[-1]))}
    if len(x) >= 2:
        r["last_step_rise_cm"] = 100 * float(terrain.height(x[-1]) - terrain.height(x[-2]))
    return r


def dead_end_mass(T, viable) -> float:
    """Over the successful rows of viable nodes: the mean interpolation weight on successor nodes
    from which no action completes a step [%]. High = steps succeed but lead nowhere."""
    succ = np.asarray(T.successor)[viable]
    w = np.asarray(T.weight)[viable]
    ok = np.asarray(T.outcome)[viable] == 0
    s, w = succ[ok], w[ok]
    valid = s >= 0
    dead = np.zeros_like(w)
    dead[valid] = (~np.asarray(viable)[s[valid]]).astype(float)
    return float(100.0 * (w * dead).sum(axis=1).mean()) if len(w) else float("nan")


def run(ctx: Context, out: Path, quick: bool = False, mesh=None, scales=(1.0,)) -> list[dict]:
    """Every VARIANT (or, with `mesh`, that mesh at gamma 0.99 and 0.999) at each scale of the rough
    preset, 60 s trials (quick: QUICK_VARIANTS, scale 1, 20 s)."""
    out = Path(out) / "rough_limits"
    out.mkdir(parents=True, exist_ok=True)
    duration = 20.0 if quick else 60.0
    variants = QUICK_VARIANTS if quick else VARIANTS
    if mesh and not quick:
        variants = [("given", tuple(mesh), 0.99), ("given", tuple(mesh), 0.999)]
    rows = []
    for scale in [1.0] if quick else scales:
        terrain = terrain_of("rough", scale)
        for label, counts, gamma, *strat in variants:
            control, actions = strategy(strat[0] if strat else "pd_toe")
            s = solve(
                ctx,
                terrain,
                control,
                actions,
                counts,
                gamma=gamma,
                label=f"rough_limits x{scale:g} {label} {mesh_name(counts)}",
            )
            viable = viable_nodes(s.T)
            r = {
                "scale": scale,
                "variant": label,
                "mesh": mesh_name(counts),
                "gamma": gamma,
                "actions": actions.size,
                "J_max_m": float(np.max(s.sol.value)),
                "walking_nodes": walking_node_count(s),
                "viable_nodes": int(viable.sum()),
                "valid_nodes": valid_node_count(s.T),
            }
            for kind in ("barycentric", "lookahead"):
                _, (_, tr) = best_trial(s, kind, duration, ctx.starts_top)
                r[f"{kind}_time_s"] = tr.time
                r[f"{kind}_steps"] = tr.successful_steps
                r[f"{kind}_failure"] = tr.failure
                if kind == "lookahead":
                    r.update(last_step_context(tr, terrain))
            r["outcomes_all_rows"] = fmt_breakdown(outcome_breakdown(s.T), 5)
            r["outcomes_viable_rows"] = fmt_breakdown(outcome_breakdown(s.T, viable), 5)
            r["viable_steps_into_dead_nodes_pct"] = dead_end_mass(s.T, viable)
            rows.append(r)
            ctx.log(
                f"rough_limits x{scale} {label} {r['mesh']} gamma {gamma}: J_max {r['J_max_m']:.2f}, "
                f"bary {r['barycentric_time_s']:.1f} s ({r['barycentric_failure']}), lookahead "
                f"{r['lookahead_time_s']:.1f} s ({r['lookahead_failure']})"
            )
            write_table(
                out,
                rows,
                "What limits PD + toe-off on the rough terrain",
                f"Trials of {duration:g} s from the best of the {ctx.starts_top} highest-value nodes. "
                "Outcome fractions over valid nodes' rows and over viable nodes' rows.",
                ctx.conventions,
            )
    return rows
