"""Study: the paper's three low-level strategies (PD only, toe-off only, PD + toe-off; Section III)
on its terrains. Per case: the optimal policy's value and walking set, the barycentric policy's and
the value lookahead's trials from the best of the highest-value nodes, and how the transitions'
rows end; footholds, dynamic-state, value and policy figures and a GIF of the best PD + toe-off walk.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import cgopt

from .solving import (
    Context,
    best_trial,
    fmt_breakdown,
    outcome_breakdown,
    solve,
    top_nodes,
    trial_summary,
    valid_node_count,
    viable_nodes,
    walking_node_count,
)
from .tables import savefig, write_table
from .vocabulary import (
    DEFAULT_MESH,
    PAPER_CLAIM,
    QUICK_MESH,
    STRATEGY_CASES,
    STRATEGY_LABEL,
    counts_for,
    mesh_name,
    strategy,
    terrain_of,
    terrain_statistics,
)

QUICK_CASES = [
    ("pd_toe", ["flat", "rough"]),
    ("toe_only", ["flat", "mild_bumps"]),
    ("pd_only", ["flat_gaps"]),
]


def run(
    ctx: Context, out: Path, quick: bool = False, mesh=None, strategies=None, gif: bool = True
) -> list[dict]:
    """The strategies study (STRATEGY_CASES, or only the named strategies' cases); 60 s trials on
    DEFAULT_MESH unless `mesh` (quick: QUICK_CASES, 20 s, QUICK_MESH)."""
    out = Path(out) / "strategies"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    duration = 20.0 if quick else 60.0
    cases = [c for c in (QUICK_CASES if quick else STRATEGY_CASES) if not strategies or c[0] in strategies]
    rows, best_overall = [], None
    for strat, terrains in cases:
        control, actions = strategy(strat)
        for tname in terrains:
            terrain = terrain_of(tname)
            case_counts = counts_for(tname, counts)
            s = solve(ctx, terrain, control, actions, case_counts, label=f"strategies {strat} {tname}")
            st = terrain_statistics(tname)
            row = {
                "strategy": strat,
                "terrain": tname,
                "mesh": mesh_name(case_counts),
                "terrain_sd_cm": st["sd_cm"],
                "terrain_max_to_min_cm": st["max_to_min_cm"],
                "J_max_m": float(np.max(s.sol.value)),
                "walking_nodes": walking_node_count(s),
            }
            for kind in ("barycentric", "lookahead"):
                first, (_, best) = best_trial(s, kind, duration, ctx.starts_top, record=(kind == "lookahead"))
                row[f"{kind}_argmax_time_s"] = first.time
                b = trial_summary(best, terrain)
                row[f"{kind}_best_time_s"] = b["time_s"]
                row[f"{kind}_best_steps"] = b["steps"]
                row[f"{kind}_failure"] = b["failure"]
                if kind == "lookahead":
                    row["step_height_sd_cm"] = b["step_height_sd_cm"]
                    row["alpha_sd_deg"] = b["alpha_sd_deg"]
                    _trial_figures(out, strat, tname, terrain, best, b)
                    score = (b["time_s"] >= duration - 1e-9, tname != "flat", b["distance_m"])
                    if strat == "pd_toe" and (best_overall is None or score > best_overall[0]):
                        best_overall = (score, terrain, best, f"{strat}_{tname}")
            row["outcomes_all_rows"] = fmt_breakdown(outcome_breakdown(s.T))
            viable = viable_nodes(s.T)
            row["valid_nodes"] = valid_node_count(s.T)
            row["viable_nodes"] = int(viable.sum())
            row["outcomes_viable_rows"] = fmt_breakdown(outcome_breakdown(s.T, viable))
            row["paper"] = PAPER_CLAIM.get((strat, tname), "")
            rows.append(row)
            ctx.log(
                f"strategies {strat} {tname}: J_max {row['J_max_m']:.2f} m, bary "
                f"{row['barycentric_best_time_s']:.1f} s ({row['barycentric_failure']}), lookahead "
                f"{row['lookahead_best_time_s']:.1f} s ({row['lookahead_failure']})"
            )
            if strat == "pd_toe" and tname in ("rough", "flat_gaps"):
                _slice_figures(out, s, strat, tname)
            write_table(
                out,
                rows,
                "Low-level strategies on the paper's terrains",
                _notes(counts, duration, ctx.starts_top),
                ctx.conventions,
            )
    if best_overall is not None and gif:
        _, terrain, tr, label = best_overall
        cgopt.animate_walker(
            ctx.model,
            terrain,
            tr,
            str(out / f"walker_{label}.gif"),
            fps=10,
            max_frames=30 if quick else 80,
            dpi=50,
            size=(4.5, 2.8),
        )
    return rows


def _trial_figures(out: Path, strat: str, tname: str, terrain, trial, b: dict) -> None:
    fig = cgopt.plot_footholds(
        terrain,
        trial,
        title=f"{STRATEGY_LABEL[strat]} on {tname}: {b['steps']} steps, {b['time_s']:.1f} s, {b['failure']}",
    )
    savefig(fig, out / f"footholds_{strat}_{tname}.png")
    if strat == "toe_only" or (strat == "pd_toe" and tname in ("flat", "rough")):
        fig = cgopt.plot_dynamic_states(
            trial, t_range=(0.0, min(trial.time, 10.0)), show_set_point=strat.startswith("pd")
        )
        savefig(fig, out / f"states_{strat}_{tname}.png")


def _slice_figures(out: Path, s, strat: str, tname: str) -> None:
    """Value and policy over (X1m, X2m) at the best node's velocities."""
    c = cgopt.Mesh(s.spec).node_coords(np.array([int(top_nodes(s.sol, 1)[0])], dtype=np.int64))[0]
    fixed = {2: float(c[2]), 3: float(c[3])}
    savefig(
        cgopt.plot_value_slice(s.spec, s.sol.value, dims=(0, 1), fixed=fixed, terrain=s.terrain),
        out / f"value_slice_{strat}_{tname}.png",
    )
    savefig(
        cgopt.plot_policy_slice(
            s.spec, s.sol.policy, s.actions, dims=(0, 1), fixed=fixed, values=s.sol.value, terrain=s.terrain
        ),
        out / f"policy_slice_{strat}_{tname}.png",
    )


def _notes(counts, duration: float, k: int) -> str:
    return (
        f"Mesh {mesh_name(counts)}, gamma 0.99, trials of {duration:g} s. "
        f"`*_argmax_time_s`: from the node of largest value; `*_best_*`: the best of the {k} "
        "highest-value nodes. lookahead = value_lookahead_controller. Outcomes: fractions of "
        "(node, action) rows over valid nodes (a node is invalid when no heel strike can produce it), "
        "and over viable nodes (some action completes a step)."
    )
