"""Study: what taking the mesh nodes no strike produces as no information does to the deterministic
MDP on the uniform mesh (issue 25, "measure what that alone changes on the uniform mesh";
docs/variable_mesh.md).

About 15 % of the mesh's nodes are airborne at any push (docs/results.md, section 7): states no heel
strike leaves. Their rows are falls of value 0, and every landing interpolated partly on them is
valued as partly a fall. For the paper's PD + toe-off (21 alpha_des, P = 2) on the rough preset at
each scale, on the default 70 x 15 x 14 x 14 mesh, the same transitions solved twice: as built
(unreachable = fall) and with the rows' weight on those nodes dropped and the rest renormalised
(cgopt.drop_unreachable_successors, unreachable = no_information). Per treatment: the rows changed,
the value at the best node and its mean over the mesh, the walking set's share, the policy's
changes, and how many of the 14 cycle starts walk 60 s with the barycentric policy and with the
value lookahead.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import cgopt

from .one_step import cycle_starts
from .solving import Context, controller, solve
from .tables import write_table
from .vocabulary import DEFAULT_MESH, QUICK_MESH, counts_for, mesh_name, strategy, terrain_of

SCALES = (0.25, 0.5, 1.0)
DURATION = 60.0
N_PLACES = 14
CONTROLLERS = ("barycentric", "lookahead")


def rows_for(ctx: Context, scale: float, counts, duration: float, n_places: int) -> list[dict]:
    terrain = terrain_of("rough", scale)
    control, actions = strategy("pd_toe")
    c = counts_for("rough", counts)
    built = solve(ctx, terrain, control, actions, c, label=f"unreachable rough x{scale:g}")
    walker = cgopt.CompassGaitOnTerrain(ctx.model, control, terrain, actions)
    mesh = cgopt.Mesh(built.spec)
    unreachable = cgopt.unreachable_nodes(
        walker, mesh.node_coords(np.arange(mesh.num_nodes, dtype=np.int64)), threads=ctx.store.threads
    )
    dropped, changed = cgopt.drop_unreachable_successors(built.T, unreachable)
    renormalised = solve(ctx, terrain, control, actions, c, T=dropped)
    starts = cycle_starts(ctx.model, terrain, n_places)
    landed = int(np.sum(np.asarray(built.T.outcome) == 0))
    rows = []
    for name, s, rows_changed in (("fall", built, 0), ("no_information", renormalised, changed)):
        v = np.asarray(s.sol.value)
        row = {
            "scale": scale,
            "unreachable": name,
            "unreachable_nodes_pct": 100 * float(unreachable.mean()),
            "rows_renormalised": rows_changed,
            "landed_rows": landed,
            "value_max_m": float(v.max()),
            "value_mean_m": float(v.mean()),
            "walking_pct": 100 * float(np.mean(cgopt.walking_set(s.T, s.sol.policy))),
            "policy_changed_pct": 100
            * float(np.mean(np.asarray(s.sol.policy) != np.asarray(built.sol.policy))),
        }
        for label in CONTROLLERS:
            ctl = controller(s, label)
            row[f"{label}_walked"] = sum(
                not cgopt.run_trial(s.sim, x, ctl, cgopt.TrialParams(duration=duration)).fell for x in starts
            )
        rows.append(row)
        ctx.log(
            f"unreachable rough x{scale:g} {name}: value max {row['value_max_m']:.2f} m, walking "
            f"{row['walking_pct']:.1f} %, starts walked {row['barycentric_walked']} / {row['lookahead_walked']}"
        )
    return rows


def run(ctx: Context, out: Path, quick: bool = False, mesh=None) -> list[dict]:
    """Both treatments at each scale of SCALES (quick: 0.5 on QUICK_MESH, 20 s, 4 starts)."""
    out = Path(out) / "unreachable"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    duration, n_places = (20.0, 4) if quick else (DURATION, N_PLACES)
    rows = []
    for scale in (0.5,) if quick else SCALES:
        rows += rows_for(ctx, scale, counts, duration, n_places)
        write_table(
            out,
            rows,
            "Unreachable mesh nodes as falls or as no information (the deterministic MDP, uniform mesh)",
            f"PD + toe-off (21 alpha_des, P = 2) on the rough preset, mesh {mesh_name(counts)}, gamma 0.99. "
            f"unreachable_nodes_pct: nodes no strike produces (airborne at any push); rows_renormalised: "
            f"landed rows whose weight on them was dropped (of landed_rows); walking_pct: the walking set; "
            f"policy_changed_pct: nodes whose action differs from the as-built solution's; *_walked: of "
            f"{n_places} cycle starts, trials of {duration:g} s that did not fall.",
            ctx.conventions,
        )
    return rows


def docs_table(rows: list[dict]) -> str:
    """docs/variable_mesh.md's table (from results.csv)."""
    from .tables import csv_number as num

    lines = [
        "| scale | unreachable nodes | treated as | rows renormalised | value at the best node [m] | mean value [m] "
        "| walking set | policy changed | starts walking 60 s: barycentric / lookahead |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {num(r['scale']):g} | {num(r['unreachable_nodes_pct']):.1f} % | {r['unreachable'].replace('_', ' ')} "
            f"| {int(num(r['rows_renormalised']))} of {int(num(r['landed_rows']))} | {num(r['value_max_m']):.2f} "
            f"| {num(r['value_mean_m']):.2f} | {num(r['walking_pct']):.1f} % | {num(r['policy_changed_pct']):.1f} % "
            f"| {int(num(r['barycentric_walked']))} / {int(num(r['lookahead_walked']))} of {N_PLACES} |"
        )
    return "\n".join(lines)
