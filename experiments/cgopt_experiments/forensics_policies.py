"""Study, the observations that need value iteration: the paper's walks on its terrains
under one model variant (forensics.py runs every variant through them).

Observations (the paper's claims, Section III; the criteria fixed from its text before any run,
nothing tuned toward its numbers). "The optimal policy walks T s" is the strategies study's trial:
the barycentric policy or the value lookahead (either), from one of the 5 highest-value mesh nodes
(ctx.starts_top), walks the whole duration T (60 s; --quick 20 s) without falling.
  (iv)   PD alone (21 alpha_des, P = 0) walks the flat_gaps preset (Fig. 4, top; gaps 11 cm mean,
         18 cm max): the optimal policy walks T s.
  (v)    PD alone walks the piecewise_gaps preset (Fig. 4, bottom; SD 1.07 cm, gaps 8 / 10 cm): the
         optimal policy walks T s.
  (vi)   PD + toe-off (21 alpha_des, P = 2) walks the rough preset (SD 4.7 cm, 19.1 cm max-to-min):
         the optimal policy walks T s.
  (vii)  the one-step planner (the paper's sequence from 28 deg, P = 2) walks the rough preset for
         T s from one of the one-step study's starts: the node of largest value of (vi)'s MDP, and
         the flat-ground gait's post-collision state (one_step.flat_cycle_coords) put down at 14
         places along the terrain (--quick 4). The paper: "over 60 seconds".
  (viii) the statistics of those walks, each from a walk of the full T s (none: fail):
         (a) the optimal policy's walk of (vi) (the value lookahead's if it walked T s, else the
             barycentric policy's; the first such start in value order): the SD of the step-to-step
             foothold heights within 25 % of 3.3 cm and the SD of the inter-leg angle at the strikes
             within 25 % of 5.9 deg;
         (b) the one-step planner's walk of (vii) (the first start, in the order above, that walked
             T s): within 25 % of 5.0 cm and 8.8 deg;
         (c) PD alone on the downhill preset (4 deg, SD 1.26 cm detrended): the optimal policy's
             walk (chosen as in (a)) has its shortest and its longest step within 5 cm of 28 and
             63 cm ("from about 28 cm to 63 cm").
         25 %: the paper's statistics come from one walk on its terrain, of which the rough preset
         is a reconstruction matched on SD and max-to-min only; 5 cm: one X2m spacing of the paper's
         mesh (0.7 m / 14). (viii) passes when (a), (b) and (c) all do.
Every measurement comes from the core (value_iteration, run_trial, trial_metrics, trial_table);
:func:`verdicts` turns a row's measurements into its pass/fail, so a table can be checked against
its rows.
"""

from __future__ import annotations

import math

import numpy as np

import cgopt

from .one_step import flat_cycle_coords
from .solving import Context, best_trial, solve, start_state, top_nodes, trial_summary
from .vocabulary import strategy, terrain_of

#: The paper's walking time [s] (Figs 8 and 9; "over 60 seconds").
PAPER_DURATION = 60.0
#: The one-step planner's first set point [deg] (Section III-C: "a nominal first-tested value (of 28 deg)").
ONE_STEP_NOMINAL_DEG = 28.0
#: (viii): the paper's statistics, (step-height SD [cm], inter-leg angle SD [deg]).
PAPER_OPTIMAL_STATS = (3.3, 5.9)
PAPER_ONE_STEP_STATS = (5.0, 8.8)
#: (viii): the step-width range on the downhill terrain [cm].
PAPER_DOWNHILL_STEPS_CM = (28.0, 63.0)
STATS_RELATIVE_TOLERANCE = 0.25
STEP_TOLERANCE_CM = 5.0
#: The optimal policy's controllers, in the order (viii) picks their walk.
POLICY_KINDS = ("lookahead", "barycentric")
#: The observations of this module, in the table's order.
OBSERVATIONS = ("iv", "v", "vi", "vii", "viii")


def _control(base, fields: dict):
    """A strategy's ControlParams with a variant's control fields set."""
    d = base.to_dict()
    d.update(fields)
    return cgopt.ControlParams(**d)


def _optimal_walks(s, prefix: str, duration: float, k: int) -> tuple[dict, object]:
    """The optimal policy's trials (POLICY_KINDS) from the k best nodes: a row's measurements, and the
    walk (viii) uses (the first kind whose best trial walked the duration; None if none did)."""
    row, chosen = {}, None
    for kind in POLICY_KINDS:
        _, (_, best) = best_trial(s, kind, duration, k)
        row[f"{prefix}_{kind}_time_s"] = best.time
        row[f"{prefix}_{kind}_failure"] = cgopt.trial_metrics(best, s.terrain).failure
        if chosen is None and _walked(best, duration):
            chosen = best
    return row, chosen


def _walked(trial, duration: float) -> bool:
    return (not trial.fell) and trial.time >= duration


def _stats(trial, terrain, prefix: str) -> dict:
    """A walk's step-height SD [cm] and inter-leg angle SD [deg] (NaN without a walk)."""
    if trial is None:
        return {f"{prefix}_height_sd_cm": math.nan, f"{prefix}_alpha_sd_deg": math.nan}
    m = trial_summary(trial, terrain)
    return {f"{prefix}_height_sd_cm": m["step_height_sd_cm"], f"{prefix}_alpha_sd_deg": m["alpha_sd_deg"]}


def observe_gaps(ctx: Context, control_fields: dict, counts, duration: float) -> dict:
    """(iv) and (v): PD alone on flat_gaps and piecewise_gaps."""
    base, actions = strategy("pd_only")
    control = _control(base, control_fields)
    row = {}
    for obs, tname in (("iv", "flat_gaps"), ("v", "piecewise_gaps")):
        s = solve(ctx, terrain_of(tname), control, actions, counts, label=f"forensics pd_only {tname}")
        row.update(_optimal_walks(s, obs, duration, ctx.starts_top)[0])
    return row


def observe_rough(ctx: Context, control_fields: dict, counts, duration: float, n_places: int) -> dict:
    """(vi), (vii) and (viii a, b): PD + toe-off on the rough preset, the optimal policy and the
    one-step planner."""
    base, actions = strategy("pd_toe")
    control = _control(base, control_fields)
    terrain = terrain_of("rough")
    s = solve(ctx, terrain, control, actions, counts, label="forensics pd_toe rough")
    row, optimal_walk = _optimal_walks(s, "vi", duration, ctx.starts_top)
    row.update(_stats(optimal_walk, terrain, "viii_optimal"))
    starts = [start_state(s, int(top_nodes(s.sol, 1)[0]))]
    try:
        cycle = flat_cycle_coords(s.model, control=control)
        starts += [
            cgopt.WalkerState.from_mesh(s.model, terrain, float(x1), *cycle)
            for x1 in np.arange(n_places) * terrain.period / n_places
        ]
    except RuntimeError as e:  # the variant has no flat-ground gait to start from
        ctx.log(f"forensics: no cycle starts ({e})")
    planner = cgopt.one_step_planner(s.sim, cgopt.paper_one_step_sequence(ONE_STEP_NOMINAL_DEG, 15, 1), 2.0)
    trials = [cgopt.run_trial(s.sim, s0, planner, cgopt.TrialParams(duration=duration)) for s0 in starts]
    walks = [t for t in trials if _walked(t, duration)]
    row.update(
        vii_starts=len(trials),
        vii_walked_full=len(walks),
        vii_best_time_s=max(t.time for t in trials),
        vii_median_time_s=float(np.median([t.time for t in trials])),
    )
    row.update(_stats(walks[0] if walks else None, terrain, "viii_one_step"))
    return row


def observe_downhill(ctx: Context, control_fields: dict, counts, duration: float) -> dict:
    """(viii c): PD alone on the downhill preset, the optimal policy's shortest and longest steps."""
    base, actions = strategy("pd_only")
    control = _control(base, control_fields)
    terrain = terrain_of("downhill")
    s = solve(ctx, terrain, control, actions, counts, label="forensics pd_only downhill")
    row, walk = _optimal_walks(s, "viii_downhill", duration, ctx.starts_top)
    steps = np.array([])
    if walk is not None:
        lengths = cgopt.trial_table(walk, s.model, terrain)["step_length"]
        steps = 100.0 * lengths[np.isfinite(lengths)]
    row["viii_downhill_min_step_cm"] = float(steps.min()) if steps.size else math.nan
    row["viii_downhill_max_step_cm"] = float(steps.max()) if steps.size else math.nan
    return row


def observe(ctx: Context, control_fields: dict, counts, duration: float, n_places: int) -> dict:
    """Every measurement of (iv)-(viii) for the context's model with a variant's control fields."""
    row = {"policy_mesh": "x".join(map(str, counts)), "trial_s": duration}
    row.update(observe_gaps(ctx, control_fields, counts, duration))
    row.update(observe_rough(ctx, control_fields, counts, duration, n_places))
    row.update(observe_downhill(ctx, control_fields, counts, duration))
    return row


def _near(value: float, target: float, tolerance: float) -> bool:
    return bool(np.isfinite(value) and abs(value - target) <= tolerance)


def _stats_hold(row: dict, prefix: str, paper: tuple[float, float]) -> bool:
    height, alpha = paper
    return _near(row[f"{prefix}_height_sd_cm"], height, STATS_RELATIVE_TOLERANCE * height) and _near(
        row[f"{prefix}_alpha_sd_deg"], alpha, STATS_RELATIVE_TOLERANCE * alpha
    )


def _policy_walked(row: dict, prefix: str) -> bool:
    """Some optimal-policy controller walked the row's duration (its failure 'none')."""
    return any(
        row[f"{prefix}_{k}_failure"] == "none" and row[f"{prefix}_{k}_time_s"] >= row["trial_s"]
        for k in POLICY_KINDS
    )


def verdicts(row: dict) -> dict:
    """The pass/fail of (iv)-(viii) from a row's measurements (the module's criteria)."""
    lo, hi = PAPER_DOWNHILL_STEPS_CM
    v = {
        "iv_pass": _policy_walked(row, "iv"),
        "v_pass": _policy_walked(row, "v"),
        "vi_pass": _policy_walked(row, "vi"),
        "vii_pass": row["vii_walked_full"] > 0,
        "viii_optimal_pass": _stats_hold(row, "viii_optimal", PAPER_OPTIMAL_STATS),
        "viii_one_step_pass": _stats_hold(row, "viii_one_step", PAPER_ONE_STEP_STATS),
        "viii_downhill_pass": _near(row["viii_downhill_min_step_cm"], lo, STEP_TOLERANCE_CM)
        and _near(row["viii_downhill_max_step_cm"], hi, STEP_TOLERANCE_CM),
    }
    v["viii_pass"] = v["viii_optimal_pass"] and v["viii_one_step_pass"] and v["viii_downhill_pass"]
    return v
