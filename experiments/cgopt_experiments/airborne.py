"""Study: which mesh states a toe-off sends airborne, under each toe-off model (paper: "a large
enough impulse could theoretically send the entire walker airborne")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import cgopt

from .solving import Context, count_text
from .tables import savefig, write_table
from .vocabulary import mesh_name, mesh_spec, terrain_of

TOE_OFF_MODELS = (cgopt.ToeOffModel.sequential, cgopt.ToeOffModel.simultaneous)
IMPULSES = (1e-9, 1.0, 2.0)  # 1e-9: whether the node could come out of a heel strike at all


def airborne_map(model, terrain, counts, impulse: float) -> dict:
    """Per toe-off model, which valid mesh nodes a push of `impulse` sends airborne (the test does
    not depend on alpha_des or on the toe extension: it acts before the swing). model: the walker
    whose toe extension the models share."""
    mesh = cgopt.Mesh(mesh_spec(counts))
    coords = mesh.node_coords(np.arange(mesh.num_nodes, dtype=np.int64))
    models = {m: cgopt.ModelParams(toe_extension=model.toe_extension, toe_off=m) for m in TOE_OFF_MODELS}
    valid, flags, reasons = [], {m: [] for m in models}, {m: {} for m in models}
    for c in coords:
        try:
            s = cgopt.WalkerState.from_mesh(model, terrain, *map(float, c))
        except ValueError:
            continue
        pre = cgopt.rewind(model, s)
        n_lead = np.array([-float(terrain.slope_at(s.x)), 1.0])
        n_trail = np.array([-float(terrain.slope_at(pre.x)), 1.0])
        valid.append(c)
        for m, mp in models.items():
            k = cgopt.toe_off_strike(mp, pre, impulse, n_lead, n_trail)
            flags[m].append(k.airborne != "none")
            reasons[m][k.airborne] = reasons[m].get(k.airborne, 0) + 1
    return {
        "coords": np.array(valid),
        "flags": {m: np.array(v) for m, v in flags.items()},
        "reasons": reasons,
    }


def run(ctx: Context, out: Path, quick: bool = False) -> list[dict]:
    """Flat ground (4x15x14x14) and the rough preset (140x15x14x14), each push of IMPULSES, each
    model of TOE_OFF_MODELS (quick: 4x6x6x6 and 35x6x6x6)."""
    out = Path(out) / "airborne"
    out.mkdir(parents=True, exist_ok=True)
    counts = (4, 6, 6, 6) if quick else (4, 15, 14, 14)
    rows = []
    for tname in ("flat", "rough"):
        terrain = terrain_of(tname)
        c = counts if tname == "flat" else ((35 if quick else 140),) + counts[1:]
        for impulse in IMPULSES:
            a = airborne_map(ctx.model, terrain, c, impulse)
            coords = a["coords"]
            for m, f in a["flags"].items():
                row = {
                    "terrain": tname,
                    "mesh": mesh_name(c),
                    "impulse": impulse,
                    "toe_off_model": m,
                    "valid_nodes": len(f),
                    "airborne_pct": 100.0 * f.mean(),
                    "reasons": count_text(a["reasons"][m]),
                }
                if f.any():
                    for j, name in ((1, "x2"), (2, "dtheta1"), (3, "dtheta2")):
                        row[f"{name}_range_airborne"] = (
                            f"{coords[f, j].min():.3g} .. {coords[f, j].max():.3g}"
                        )
                    # the share of nodes airborne in each third of the X3m = dtheta1 range
                    d1 = coords[:, 2]
                    edges = np.quantile(d1, [0, 1 / 3, 2 / 3, 1])
                    for lo, hi, lab in zip(edges[:-1], edges[1:], ("fast", "medium", "slow")):
                        sel = (d1 >= lo) & (d1 <= hi)
                        row[f"airborne_pct_{lab}_dtheta1"] = 100.0 * f[sel].mean()
                row["differs_from_sequential_pct"] = (
                    100.0 * (f != a["flags"][cgopt.ToeOffModel.sequential]).mean()
                )
                rows.append(row)
                ctx.log(f"airborne {tname} P={impulse} {m}: {row['airborne_pct']:.1f} % of {len(f)} nodes")
            if tname == "flat" and impulse == 2.0:
                savefig(_figure(coords, a["flags"], impulse), out / "airborne_flat_P2.png")
    write_table(
        out,
        rows,
        "Mesh states a toe-off sends airborne",
        "Every valid mesh node (a post-collision state with both feet on the ground) rewound to its "
        "pre-collision state and pushed with P. sequential: the leading toe's velocity after the push "
        "no longer points into the ground (the paper's test); simultaneous: the ground impulse at the "
        "leading toe would pull, or the trailing toe would not leave the ground. impulse 1e-9: the test "
        "at a vanishing push, i.e. whether the node's own pre-collision state strikes at all (a node "
        "whose rewound leading toe moves up, or whose plain strike leaves the trailing toe on the "
        "ground, is no outcome of a heel strike: with P = 0 no test is made). 'fast/medium/slow "
        "dtheta1': thirds of the X3m range (fast = most negative).",
        {"toe_extension": ctx.model.toe_extension},
    )
    return rows


def _figure(coords, flags, impulse):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    for i, (m, f) in enumerate(flags.items()):
        ax = fig.add_subplot(1, len(flags), i + 1)
        grid = {}
        for c, v in zip(coords, f):
            grid.setdefault((c[2], c[3]), []).append(v)
        keys = sorted(grid)
        ax.scatter(
            [k[0] for k in keys],
            [k[1] for k in keys],
            c=[np.mean(grid[k]) for k in keys],
            cmap="Reds",
            vmin=0,
            vmax=1,
            s=40,
            marker="s",
        )
        ax.set_xlabel(r"$X_{3m} = \dot\theta_1$ [rad/s]")
        ax.set_ylabel(r"$X_{4m} = \dot\theta_2$ [rad/s]")
        ax.set_title(f"{m}: share of X2m nodes airborne (P = {impulse:g})", fontsize=9)
    fig.subplots_adjust(bottom=0.16, wspace=0.3)
    return fig
