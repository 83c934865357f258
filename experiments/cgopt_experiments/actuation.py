"""Study: how much actuation the rough terrain takes (issue 28, "an actuation frontier").

For each cell of a grid of actuation options, the largest scale of the rough preset at which a
controller walks the whole trial (60 s) from at least half of the cycle starts, found by the terrain
scan's bisection (:func:`cgopt_experiments.scan.bisect_scale`: scale 0, then 1, then halvings; no
growth past the paper's terrain, so "1" reads "the full terrain is walked"):

- the options: the largest toe-off impulse P_max, with P chosen per step from IMPULSE_VALUES values
  0 .. P_max (evenly spaced; with the paper's 21 alpha_des, 105 actions); the hip torque's window
  (after_vertical: the paper; from_strike; from_stance_angle, on below 100 deg); and a torque limit
  (none, or half the peak |tau| of the paper's PD gait on flat ground, measured by the study, not
  chosen);
- the controllers: the optimal policy of value iteration (gamma 0.99; a start counts if the
  barycentric policy or the value lookahead walks from it); the paper's one-step planner (alpha_des
  tried from a nominal 28 deg outward, at its one impulse P = 2, so run in the P_max = 2 cells only);
  and a one-step search over the cell's actions (n_step_planner with horizon 1: the longest step
  that does not fall), a planner that can use the impulse chosen per step, not the paper's;
- the starts: the paper's flat-ground gait (PD + toe-off, 30 deg, P = 2) put down at N_PLACES
  places along the terrain, the same for every cell, as in the one-step study.

Every probe's verdict, its longest walk's numbers (time, failure, peak |tau|, impulses used) and
those of its longest walk that fell (with the energy ledger of the step it fell in) are appended to <out>/actuation/probes.jsonl as soon as
they are known, and read back on a rerun, so a long run that is stopped resumes where it was.
Scale 0 is flat ground, built on counts_for("flat", ...) (X1m does not matter there).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

import cgopt

from .ledger import vault_energy
from .one_step import cycle_starts, flat_cycle_coords
from .scan import bisect_scale
from .solving import Context, controller, solve
from .tables import csv_number, savefig, write_table
from .vocabulary import DEFAULT_MESH, QUICK_MESH, counts_for, mesh_name, paper_alphas, terrain_of

P_MAX = (2.0, 3.0, 4.0, 6.0)
WINDOWS = ("after_vertical", "from_strike", "from_stance_angle")
LIMITS = ("none", "half_peak")
IMPULSE_VALUES = 5
N_PLACES = 14
ITERATIONS = 3
DURATION = 60.0


def peak_flat_torque(model) -> float:
    """The peak |tau| [N m] of the paper's PD + toe-off gait (30 deg, P = 2) over 10 s on flat ground."""
    flat = cgopt.Terrain.flat(7.0)
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), flat)
    x2, d1, d2 = flat_cycle_coords(model)
    s0 = cgopt.WalkerState.from_mesh(model, flat, 0.0, x2, d1, d2)
    tr = cgopt.run_trial(
        sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=10.0, record_trajectory=True)
    )
    if tr.fell:
        raise RuntimeError("the paper's gait fell on flat ground")
    return float(np.max(np.abs(tr.trajectory["torque"])))


def cell_control(window: str, torque_limit: float):
    """The cell's ControlParams: the paper's PD gains, this window and limit (0: none)."""
    c = cgopt.ControlParams()
    c.torque_window = window
    c.torque_limit = torque_limit
    return c


def cell_actions(p_max: float, count: int = IMPULSE_VALUES):
    """The paper's 21 alpha_des x `count` impulses 0 .. p_max."""
    return cgopt.ActionSet(paper_alphas(), list(np.linspace(0.0, p_max, count)))


def walk_record(trial, model, terrain, with_ledger: bool = True) -> dict:
    """A walk's numbers: time, steps, failure, peak |tau|, the largest and mean impulse used, its
    mechanical cost of transport (positive work per weight and distance, from every step's ledger),
    and (with_ledger) the energy ledger of its last step, the failed one if it fell [J]."""
    r = {
        "time_s": trial.time,
        "cost_of_transport": cgopt.cost_of_transport(cgopt.trial_metrics(trial, terrain), model)
        if trial.steps
        else float("nan"),
        "steps": trial.successful_steps,
        "failure": trial.failure if trial.fell else "none",
        "peak_torque_Nm": float(np.max(np.abs(trial.trajectory["torque"])))
        if trial.trajectory
        else float("nan"),
        "max_impulse": max((st.action.impulse for st in trial.steps), default=float("nan")),
        "mean_impulse": float(np.mean([st.action.impulse for st in trial.steps]))
        if trial.steps
        else float("nan"),
    }
    if with_ledger and trial.steps:
        last = trial.steps[-1]
        e = last.energy
        r.update(
            {
                "last_kinetic_after_strike_J": e.launch_kinetic,
                "last_vault_energy_J": vault_energy(model, terrain, last),
                "last_toe_off_work_J": e.toe_off_work,
                "last_hip_work_J": e.hip_work,
                "last_rise_cm": 100 * e.rise,
            }
        )
    return r


class ProbeLog:
    """Verdicts already known, one JSON line each, keyed by (cell, controller, scale)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.known = {}
        if self.path.exists():
            for line in self.path.read_text().splitlines():
                if line.strip():
                    rec = json.loads(line)
                    self.known[(rec["cell"], rec["controller"], rec["scale"])] = rec

    def get(self, cell: str, ctl: str, scale: float):
        return self.known.get((cell, ctl, float(scale)))

    def add(self, rec: dict) -> None:
        self.known[(rec["cell"], rec["controller"], rec["scale"])] = rec
        with open(self.path, "a") as f:
            f.write(json.dumps(rec) + "\n")


def probe_terrain(scale: float, counts):
    """The rough preset at `scale` and its mesh counts (scale 0: flat ground, 4 X1m nodes)."""
    if scale == 0.0:
        return terrain_of("flat"), counts_for("flat", counts)
    return terrain_of("rough", scale), tuple(counts)


def optimal_probe(
    ctx: Context, control, actions, scale: float, counts, n_places: int, duration: float
) -> dict:
    """The optimal policy at one scale: a start walks if the barycentric policy or the value
    lookahead walks from it; the walks' records are the better controller's (more starts walked,
    then the longer longest walk)."""
    terrain, c = probe_terrain(scale, counts)
    s = solve(ctx, terrain, control, actions, c, label=f"actuation x{scale:g}")
    starts = cycle_starts(s.model, terrain, n_places)
    per_start, by_kind = [False] * len(starts), {}
    for kind in ("barycentric", "lookahead"):
        ctl = controller(s, kind)
        trials = [cgopt.run_trial(s.sim, s0, ctl, cgopt.TrialParams(duration=duration)) for s0 in starts]
        per_start = [walked or not t.fell for walked, t in zip(per_start, trials)]
        by_kind[kind] = trials
    kind = max(by_kind, key=lambda k: (sum(not t.fell for t in by_kind[k]), max(t.time for t in by_kind[k])))
    rec = probe_record(by_kind[kind], starts, lambda: controller(s, kind), s.sim, s.model, terrain, duration)
    return {**rec, "walked": int(sum(per_start)), "records_by": kind}


def one_step_probe(
    model, control, actions, search: bool, scale: float, n_places: int, duration: float
) -> dict:
    """At one scale: the one-step search over the cell's actions (n_step_planner, horizon 1), or
    (search False) the paper's one-step planner (alpha_des from 28 deg, P = 2)."""
    terrain, _ = probe_terrain(scale, (4, 2, 2, 2))
    sim = cgopt.StepSimulator(model, control, terrain)
    if search:
        planner = cgopt.n_step_planner(sim, actions, 1)
    else:
        planner = cgopt.one_step_planner(sim, cgopt.paper_one_step_sequence(28, 15, 1), 2.0)
    starts = cycle_starts(model, terrain, n_places)
    trials = [cgopt.run_trial(sim, s0, planner, cgopt.TrialParams(duration=duration)) for s0 in starts]
    return probe_record(trials, starts, lambda: planner, sim, model, terrain, duration)


def probe_record(trials, starts, make_controller, sim, model, terrain, duration) -> dict:
    """Starts walked; the longest walk (what walking cost: peak torque, impulses) and the longest
    walk that fell (last_*: the ledger of the step it fell in), each run again with its trajectory."""
    rec = {"walked": sum(not t.fell for t in trials)}

    def rerun(k):
        return cgopt.run_trial(
            sim, starts[k], make_controller(), cgopt.TrialParams(duration=duration, record_trajectory=True)
        )

    k = int(np.argmax([t.time + 1e-6 * t.distance for t in trials]))
    rec.update(walk_record(rerun(k), model, terrain, with_ledger=False))
    fell = [i for i, t in enumerate(trials) if t.fell]
    if fell:
        k = max(fell, key=lambda i: (trials[i].time, trials[i].distance))
        rec.update({"fell_" + key: v for key, v in walk_record(rerun(k), model, terrain).items()})
    return rec


def run(
    ctx: Context,
    out: Path,
    quick: bool = False,
    mesh=None,
    p_max=None,
    windows=None,
    limits=None,
    iterations: int | None = None,
) -> list[dict]:
    """The frontier: one row per (cell, controller). Defaults: the module's grid on 70x15x14x14,
    60 s, 14 starts, 3 halvings (quick: P_max 2 and 4, the paper's window, no limit, QUICK_MESH,
    20 s, 4 starts, 1 halving)."""
    out = Path(out) / "actuation"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    duration = 20.0 if quick else DURATION
    n_places = 4 if quick else N_PLACES
    iters = iterations if iterations is not None else (1 if quick else ITERATIONS)
    p_grid = p_max or ((2.0, 4.0) if quick else P_MAX)
    window_grid = windows or (("after_vertical",) if quick else WINDOWS)
    limit_grid = limits or (("none",) if quick else LIMITS)
    peak = peak_flat_torque(ctx.model)
    log = ProbeLog(out / "probes.jsonl")
    need = (n_places + 1) // 2
    rows = []
    for window in window_grid:
        for limit in limit_grid:
            torque_limit = 0.0 if limit == "none" else 0.5 * peak
            control = cell_control(window, torque_limit)
            for pm in p_grid:
                actions = cell_actions(pm)
                cell = f"P<={pm:g} {window} limit={torque_limit:.4g} mesh={mesh_name(counts)} {duration:g}s {n_places}"
                # The paper's planner has one impulse (2): it is run in the P_max = 2 cells only.
                for ctl_name in ("optimal", "one_step_search") + (("one_step",) if pm == 2.0 else ()):

                    def probe(scale, ctl_name=ctl_name, control=control, actions=actions, cell=cell):
                        rec = log.get(cell, ctl_name, scale)
                        # A one-step probe logged before walks recorded their cost of transport
                        # is walked again (seconds, the same verdict); an optimal one keeps its
                        # record (its cost of transport is NaN in the table).
                        if rec is None or (ctl_name != "optimal" and "cost_of_transport" not in rec):
                            if ctl_name == "optimal":
                                r = optimal_probe(ctx, control, actions, scale, counts, n_places, duration)
                            else:
                                search = ctl_name == "one_step_search"
                                r = one_step_probe(
                                    ctx.model, control, actions, search, scale, n_places, duration
                                )
                            rec = {"cell": cell, "controller": ctl_name, "scale": float(scale), **r}
                            log.add(rec)
                        ctx.log(
                            f"actuation {cell} {ctl_name} x{scale:g}: {rec['walked']}/{n_places} starts walk "
                            f"(longest {rec['time_s']:.1f} s, {rec['failure']})"
                        )
                        return rec["walked"] >= need

                    lo, hi, probes = bisect_scale(probe, 1.0, iters)
                    walking = log.get(cell, ctl_name, lo)
                    failing = log.get(cell, ctl_name, hi) if hi is not None else None
                    row = {
                        "P_max": pm,
                        "impulses": IMPULSE_VALUES,
                        "torque_window": window,
                        "torque_limit_Nm": torque_limit,
                        "controller": ctl_name,
                        "largest_walking_scale": lo,
                        "first_failing_scale": hi if hi is not None else float("nan"),
                        "starts_walked_at_largest": walking["walked"] if walking else 0,
                        "peak_torque_Nm_at_largest": walking["peak_torque_Nm"] if walking else float("nan"),
                        "max_impulse_at_largest": walking["max_impulse"] if walking else float("nan"),
                        # Probes logged before the cost of transport was recorded have none.
                        "cost_of_transport_at_largest": walking.get("cost_of_transport", float("nan"))
                        if walking
                        else float("nan"),
                        "trace": "; ".join(f"{sc:.3g}:{'W' if ok else 'F'}" for sc, ok in probes),
                    }
                    if failing and "fell_failure" in failing:
                        row.update(
                            {
                                "limiting_failure": failing["fell_failure"],
                                "limiting_fall_after_s": failing["fell_time_s"],
                                **{k[5:]: v for k, v in failing.items() if k.startswith("fell_last_")},
                            }
                        )
                    rows.append(row)
                    write_table(
                        out,
                        rows,
                        "Actuation frontier: the largest scale of the rough preset walked",
                        f"Mesh {mesh_name(counts)} (scale 0: flat ground), gamma 0.99; walking = {duration:g} s "
                        f"from at least {need} of {n_places} starts (the paper's flat gait put down along the "
                        f"terrain); scale 0, then 1, then {iters} halvings. P chosen per step from "
                        f"{IMPULSE_VALUES} values 0..P_max with the paper's 21 alpha_des; one_step: the paper's "
                        f"planner (28 deg, P = 2); one_step_search: the longest step that does not fall, over "
                        f"the cell's actions. Torque limit: none, or half the paper's flat-gait peak |tau| "
                        f"({peak:.2f} N m). *_at_largest: the longest walk at the largest walking scale; "
                        "limiting_* and last_*: the longest walk that fell at the first failing scale, and "
                        "the energy ledger of the step it fell in.",
                        ctx.conventions,
                    )
    plot_frontier(rows, out / "frontier.png")
    return rows


def plot_frontier(rows: list[dict], path: Path) -> None:
    """Largest walking scale against P_max, one panel per torque window, a line per limit and
    controller (the paper's one-step planner: a point at P_max = 2)."""
    from matplotlib.figure import Figure

    windows = list(dict.fromkeys(r["torque_window"] for r in rows))
    fig = Figure(figsize=(4.2 * len(windows), 3.4))
    axes = [fig.add_subplot(1, len(windows), i + 1) for i in range(len(windows))]
    for ax, window in zip(axes, windows):
        mine = [r for r in rows if r["torque_window"] == window]
        for limit in dict.fromkeys(r["torque_limit_Nm"] for r in mine):
            for ctl, style in (("optimal", "-o"), ("one_step_search", ":^"), ("one_step", "--s")):
                pts = sorted(
                    (r["P_max"], r["largest_walking_scale"])
                    for r in mine
                    if r["torque_limit_Nm"] == limit and r["controller"] == ctl
                )
                if pts:
                    lab = f"{ctl}, {'no limit' if limit == 0 else f'|tau| <= {limit:.3g} N m'}"
                    ax.plot(*zip(*pts), style, label=lab)
        ax.set_title(window)
        ax.set_xlabel("P_max [kg m/s]")
        ax.set_ylim(-0.05, 1.08)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("largest rough-preset scale walked")
    axes[-1].legend(fontsize=7)
    fig.tight_layout()
    savefig(fig, path)


def docs_table(rows: list[dict]) -> str:
    """docs/actuation.md's table of the frontier rows (from results.csv: values as text or numbers)."""
    num = csv_number

    lines = [
        "| P_max [kg m/s] | window | torque limit [N m] | controller | largest scale walked | starts walking there "
        "| peak torque there [N m] | largest push there [kg m/s] | cost of transport there | first failing scale "
        "| fall there: kinetic after strike / vault energy [J] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        limit = num(r["torque_limit_Nm"])
        failing = num(r["first_failing_scale"])
        # The cost of a walk that walked: none where no scale was walked from enough starts.
        walked = num(r["starts_walked_at_largest"]) >= (N_PLACES + 1) // 2
        cot = num(r.get("cost_of_transport_at_largest", "nan")) if walked else float("nan")
        fall = (
            f"{r['limiting_failure']}: {num(r['last_kinetic_after_strike_J']):.2f} / {num(r['last_vault_energy_J']):.2f}"
            if r.get("limiting_failure")
            else "—"
        )
        lines.append(
            f"| {num(r['P_max']):g} | {r['torque_window']} | {'none' if limit == 0 else f'{limit:.2f}'} "
            f"| {r['controller']} | {num(r['largest_walking_scale']):g} | {int(num(r['starts_walked_at_largest']))} of "
            f"{N_PLACES} | {num(r['peak_torque_Nm_at_largest']):.0f} | {num(r['max_impulse_at_largest']):g} "
            f"| {'—' if math.isnan(cot) else f'{cot:.3f}'} "
            f"| {'none (walks at 1)' if math.isnan(failing) else f'{failing:g}'} | {fall} |"
        )
    return "\n".join(lines)
