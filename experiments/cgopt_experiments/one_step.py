"""Study: the one-step planner (paper, Section II-E) beside the optimal policy on the rough preset.

Two kinds of start: (a) the mesh node of largest value (the optimal policy's best start), and
(b) "cycle" starts: the flat-ground gait's post-collision state (:func:`flat_cycle_coords`) put down
at 14 places along the terrain (every 0.5 m), like the paper's walker that first reached a limit
cycle; every controller walks from each, and the table gives the median and the best trial.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import cgopt

from .solving import Context, controller, solve, start_state, top_nodes, trial_summary
from .tables import savefig, write_table
from .vocabulary import DEFAULT_MESH, QUICK_MESH, mesh_name, strategy, terrain_of, terrain_statistics

#: The rough preset's scales of a single-study run.
DEFAULT_SCALES = (1.0, 0.25, 0.1)


def flat_cycle_coords(model, nominal_deg: float = 30.0, steps: int = 30, control=None):
    """(X2m, X3m, X4m) of the flat-ground PD + toe-off gait the one-step planner settles into
    (30 deg: this model's gait, docs/model.md), after `steps` steps from the default start.
    control: the PD law (default cgopt.ControlParams()). Raises RuntimeError if the planner falls."""
    control = control if control is not None else cgopt.ControlParams()
    flat = cgopt.Terrain.flat(7.0)
    sim = cgopt.StepSimulator(model, control, flat)
    s0 = cgopt.WalkerState.from_mesh(model, flat, 0.0, -0.4916, -1.0293, 0.6516)
    planner = cgopt.one_step_planner(sim, cgopt.paper_one_step_sequence(nominal_deg, 15, 1), 2.0)
    tr = cgopt.run_trial(sim, s0, planner, cgopt.TrialParams(duration=1e9, max_steps=steps))
    if tr.fell:
        raise RuntimeError(
            f"the one-step planner from {nominal_deg:g} deg fell on flat ground after {len(tr.steps)} steps"
        )
    c = tr.steps[-1].outcome.next.to_mesh(model, flat)
    return c.x2, c.dtheta1, c.dtheta2


def cycle_starts(model, terrain, n: int):
    """The flat-ground gait (:func:`flat_cycle_coords`) put down at n places along the terrain,
    every period / n: the studies' "cycle" starts."""
    x2, d1, d2 = flat_cycle_coords(model)
    return [
        cgopt.WalkerState.from_mesh(model, terrain, float(x1), x2, d1, d2)
        for x1 in np.arange(n) * terrain.period / n
    ]


def run(ctx: Context, out: Path, quick: bool = False, mesh=None, scales=DEFAULT_SCALES) -> list[dict]:
    """Per scale of the rough preset: the optimal policy (barycentric, lookahead, lookahead with
    gamma 0.999), the one-step planners from 28 and 30 deg and the 2-step planner, 60 s trials
    (quick: scale 1, 20 s, 4 cycle starts, no 2-step planner, QUICK_MESH)."""
    out = Path(out) / "one_step"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    duration = 20.0 if quick else 60.0
    scales = [1.0] if quick else list(scales)
    n_places = 4 if quick else 14
    control, actions = strategy("pd_toe")
    rows = []
    for scale in scales:
        terrain = terrain_of("rough", scale)
        s = solve(ctx, terrain, control, actions, counts, label=f"one_step rough x{scale:g}")
        s999 = solve(ctx, terrain, control, actions, counts, gamma=0.999, T=s.T)
        st = terrain_statistics("rough", scale)
        planners = {
            "optimal_barycentric": controller(s, "barycentric"),
            "optimal_lookahead": controller(s, "lookahead"),
            "optimal_lookahead_gamma0.999": controller(s999, "lookahead"),
            "one_step_28": cgopt.one_step_planner(s.sim, cgopt.paper_one_step_sequence(28, 15, 1), 2.0),
            "one_step_30": cgopt.one_step_planner(s.sim, cgopt.paper_one_step_sequence(30, 15, 1), 2.0),
        }
        if not quick:
            planners["n_step_2"] = cgopt.n_step_planner(s.sim, actions, 2)
        argmax_start = start_state(s, int(top_nodes(s.sol, 1)[0]))
        starts_on_cycle = cycle_starts(s.model, terrain, n_places)
        best_trials = {}
        for name, ctl in planners.items():
            for start_kind, starts in (("argmax", [argmax_start]), ("cycle", starts_on_cycle)):
                trials = [
                    cgopt.run_trial(s.sim, s0, ctl, cgopt.TrialParams(duration=duration)) for s0 in starts
                ]
                k = int(np.argmax([t.time + 1e-6 * t.distance for t in trials]))
                best = cgopt.run_trial(
                    s.sim, starts[k], ctl, cgopt.TrialParams(duration=duration, record_trajectory=True)
                )
                r = {
                    "terrain": "rough",
                    "scale": scale,
                    "terrain_sd_cm": st["sd_cm"],
                    "terrain_max_to_min_cm": st["max_to_min_cm"],
                    "controller": name,
                    "start": start_kind,
                    "starts": len(starts),
                    "walked_full": sum(not t.fell for t in trials),
                    "median_time_s": float(np.median([t.time for t in trials])),
                }
                r.update(
                    {
                        ("best_" + k2 if k2 in ("time_s", "steps", "failure") else k2): v
                        for k2, v in trial_summary(best, terrain).items()
                    }
                )
                rows.append(r)
                ctx.log(
                    f"one_step rough x{scale}: {name} [{start_kind}] best {r['best_time_s']:.1f} s, "
                    f"median {r['median_time_s']:.1f} s, full {r['walked_full']}/{len(starts)}"
                )
                if start_kind == "cycle" or name.startswith("optimal"):
                    prev = best_trials.get(name)
                    if prev is None or best.time > prev.time:
                        best_trials[name] = best
        for name, tr in best_trials.items():
            m = trial_summary(tr, terrain)
            savefig(
                cgopt.plot_footholds(
                    terrain, tr, title=f"rough x{scale:g}, {name}: {m['steps']} steps, {m['time_s']:.1f} s"
                ),
                out / f"footholds_rough{scale:g}_{name}.png",
            )
            if name in ("optimal_lookahead", "one_step_30", "one_step_28"):
                savefig(
                    cgopt.plot_dynamic_states(tr, t_range=(0.0, min(tr.time, 10.0))),
                    out / f"states_rough{scale:g}_{name}.png",
                )
        write_table(
            out,
            rows,
            "One-step planner vs the optimal policy on the rough terrain",
            f"PD + toe-off, mesh {mesh_name(counts)}, gamma 0.99 (and 0.999), {duration:g} s. "
            "start argmax: the node of largest value; start cycle: the flat-ground 30 deg gait's "
            f"post-collision state put down at {n_places} places along the terrain (median and best "
            "over them; the best trial's metrics). Paper: optimal SD 3.3 cm / alpha 5.9 deg; "
            "one-step 5.0 cm / 8.8 deg, both > 60 s at SD 4.7 cm.",
            ctx.conventions,
        )
    return rows
