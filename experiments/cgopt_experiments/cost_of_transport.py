"""Study: cost-of-transport policies and their Pareto front (issue 28, "cost of transport as an
objective"; docs/actuation.md).

For each terrain (flat ground, the rough preset at 0.25 and 0.5) and each work weight lambda, the
optimal policy of the objective distance - lambda W+ / (M g) per step ([control] objective =
cost_of_transport; lambda = 0 is the distance objective with the work measured), with the toe-off
impulse chosen per step from 0 .. 2 kg m/s (5 values, the paper's largest push) and the paper's 21
alpha_des. Per policy:

- the chain's prediction (cgopt.policy_ledger): the discounted distance D and positive work W from
  the trial's start (the node of largest value, as cg_solve's start = best_node), and their cost
  of transport W / (M g D);
- the trial: 60 s with the barycentric policy from there, its measured cost of transport (toe-off
  work plus the hip's positive work over weight and distance), speed, step length, set points and
  pushes, and the split of the work between toe-off and hip; and the cost of transport of 60 s
  with the policy at the nearest node (the actions the ledger steps) from the same start;
- how many of 14 starts walk the whole trial (the paper's flat gait put down along the terrain).

The reference point is the passive walker's downhill gait (4 deg, metastability.py's): gravity pays
M g tan(4 deg) per metre walked, so its cost of transport in the same units is tan(4 deg); its speed
is its gait's.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import cgopt

from .actuation import cell_actions
from .one_step import cycle_starts
from .solving import Context, controller, solve
from .tables import csv_number, save_front, write_table
from .vocabulary import QUICK_MESH, counts_for, mesh_name, terrain_of

#: Work weights lambda [m per unit of cost of transport], 0 first.
WORK_WEIGHTS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
TERRAINS = (("flat", 0.0), ("rough", 0.25), ("rough", 0.5))
MESH = (35, 15, 14, 14)
P_MAX = 2.0
DURATION = 60.0
N_PLACES = 14
PASSIVE_SLOPE_DEG = -4.0


def charging(lam: float):
    """The paper's PD control with objective cost_of_transport at work weight lam."""
    c = cgopt.ControlParams()
    c.objective = "cost_of_transport"
    c.work_weight = lam
    return c


def passive_reference(model) -> dict:
    """The passive walker's gait 4 deg downhill: speed and its gravity cost of transport."""
    from .metastability import WALKERS

    w = WALKERS["passive"]
    assert w["mean_deg"] == PASSIVE_SLOPE_DEG
    sim = cgopt.StepSimulator(model, w["control"], cgopt.Terrain.slope(math.radians(PASSIVE_SLOPE_DEG)))
    fp = cgopt.find_fixed_point(sim, w["guess"], alpha_des=w["action"].alpha_des, impulse=w["action"].impulse)
    if fp is None or not fp.stable:
        raise RuntimeError("no stable passive gait 4 deg downhill")
    return {
        "speed_m_s": fp.step_length / fp.period,
        "step_length_cm": 100 * fp.step_length,
        "cost_of_transport": math.tan(math.radians(-PASSIVE_SLOPE_DEG)),
    }


def policy_row(ctx: Context, terrain_name: str, scale: float, lam: float, counts, duration, n_places) -> dict:
    terrain = terrain_of(terrain_name, scale) if terrain_name != "flat" else terrain_of("flat")
    c = counts_for(terrain_name, counts)
    actions = cell_actions(P_MAX)
    s = solve(ctx, terrain, charging(lam), actions, c, label=f"cot {terrain_name} x{scale:g} lambda {lam:g}")
    walker = cgopt.CompassGaitOnTerrain(s.model, cgopt.control_measuring_work(s.control), terrain, actions)
    ledger = cgopt.policy_ledger(walker, s.spec, s.T, list(s.sol.policy), s.gamma, threads=ctx.store.threads)
    best = int(np.argmax(s.sol.value))
    x0 = cgopt.Mesh(s.spec).node_coords(np.array([best], dtype=np.int64))[0]
    predicted = cgopt.predict_cost_of_transport(ledger, s.spec, [float(v) for v in x0], s.model)
    s0 = cgopt.WalkerState.from_mesh(s.model, terrain, *[float(v) for v in x0])
    ctl = controller(s, "barycentric")
    trial = cgopt.run_trial(s.sim, s0, ctl, cgopt.TrialParams(duration=duration))
    m = cgopt.trial_metrics(trial, terrain)
    cot = cgopt.cost_of_transport(m, s.model)
    # The chain's own policy: each node's action at the nearest node, as the ledger steps it.
    nearest = cgopt.run_trial(s.sim, s0, controller(s, "nearest"), cgopt.TrialParams(duration=duration))
    nearest_cot = cgopt.cost_of_transport(cgopt.trial_metrics(nearest, terrain), s.model)
    starts = cycle_starts(s.model, terrain, n_places)
    walked = sum(
        not cgopt.run_trial(s.sim, x, ctl, cgopt.TrialParams(duration=duration)).fell for x in starts
    )
    impulses = [st.action.impulse for st in trial.steps]
    return {
        "terrain": terrain_name,
        "scale": scale,
        "work_weight": lam,
        "value_at_start_m": float(s.sol.value[best]),
        "predicted_distance_m": predicted["distance"],
        "predicted_work_J": predicted["work"],
        "predicted_cot": predicted["cost_of_transport"],
        "trial_time_s": trial.time,
        "trial_fell": trial.fell,
        "trial_steps": m.steps,
        "speed_m_s": m.speed,
        "step_length_cm": 100 * m.step_length_mean,
        "alpha_des_mean_deg": math.degrees(m.alpha_des_mean),
        "impulse_mean": float(np.mean(impulses)) if impulses else float("nan"),
        "toe_off_work_share": m.toe_off_work / m.positive_work if m.positive_work > 0 else float("nan"),
        "trial_cot": cot,
        "cot_error_pct": 100 * (cot - predicted["cost_of_transport"]) / predicted["cost_of_transport"],
        "starts_walked": walked,
        "nearest_time_s": nearest.time,
        "nearest_fell": nearest.fell,
        "nearest_cot": nearest_cot,
        "nearest_error_pct": 100
        * (nearest_cot - predicted["cost_of_transport"])
        / predicted["cost_of_transport"],
    }


def parse_terrain(text: str) -> tuple[str, float]:
    """'flat' or 'rough:<scale>' -> (name, scale)."""
    if text == "flat":
        return ("flat", 0.0)
    name, _, scale = text.partition(":")
    if name != "rough" or not scale:
        raise ValueError(f"a terrain is 'flat' or 'rough:<scale>', got {text!r}")
    return ("rough", float(scale))


def run(
    ctx: Context, out: Path, quick: bool = False, mesh=None, work_weights=None, terrains=None
) -> list[dict]:
    """The front: one row per (terrain, work weight). Defaults: TERRAINS and WORK_WEIGHTS on MESH,
    60 s, 14 starts (quick: flat and rough 0.25, lambda 0, 1, 4, QUICK_MESH, 20 s, 4 starts).
    terrains: 'flat' or 'rough:<scale>' strings."""
    out = Path(out) / "cost_of_transport"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else MESH)
    duration = 20.0 if quick else DURATION
    n_places = 4 if quick else N_PLACES
    lams = work_weights or ((0.0, 1.0, 4.0) if quick else WORK_WEIGHTS)
    if terrains:
        terrains = [parse_terrain(t) for t in terrains]
    else:
        terrains = TERRAINS[:2] if quick else TERRAINS
    reference = passive_reference(ctx.model)
    rows = []
    for name, scale in terrains:
        for lam in lams:
            rows.append(policy_row(ctx, name, scale, lam, counts, duration, n_places))
            r = rows[-1]
            ctx.log(
                f"cost_of_transport {name} x{scale:g} lambda {lam:g}: CoT {r['trial_cot']:.4f} measured, "
                f"{r['predicted_cot']:.4f} predicted, {r['speed_m_s']:.3f} m/s, {r['starts_walked']}/{n_places} starts"
            )
            write_table(
                out,
                rows,
                "Cost-of-transport policies: the Pareto front of speed against cost of transport",
                f"Mesh {mesh_name(counts)} (flat ground: 4 X1m nodes), gamma 0.99; objective distance - "
                f"work_weight x W+/(M g) per step; P chosen per step from 5 values 0..{P_MAX:g} kg m/s with the "
                f"paper's 21 alpha_des. predicted_*: the policy ledger from the best node (discounted); "
                f"trial_*: {duration:g} s with the barycentric policy from there; starts_walked: of {n_places} "
                f"places of the paper's flat gait. Reference: the passive gait {-PASSIVE_SLOPE_DEG:g} deg "
                f"downhill, speed {reference['speed_m_s']:.3f} m/s, cost of transport tan(4 deg) = "
                f"{reference['cost_of_transport']:.4f}.",
                ctx.conventions,
            )
    plot_front(rows, reference, out / "front.png")
    return rows


def plot_front(rows: list[dict], reference: dict, path: Path) -> None:
    """Speed against measured cost of transport, a line per terrain, labelled by work weight."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.6, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    for key in dict.fromkeys((r["terrain"], r["scale"]) for r in rows):
        mine = [r for r in rows if (r["terrain"], r["scale"]) == key and not r["trial_fell"]]
        if not mine:
            continue
        label = "flat" if key[0] == "flat" else f"rough x{key[1]:g}"
        ax.plot([r["trial_cot"] for r in mine], [r["speed_m_s"] for r in mine], "-o", label=label)
        for r in mine:
            ax.annotate(
                f"{r['work_weight']:g}",
                (r["trial_cot"], r["speed_m_s"]),
                fontsize=7,
                textcoords="offset points",
                xytext=(3, 3),
            )
    ax.plot(
        [reference["cost_of_transport"]],
        [reference["speed_m_s"]],
        "k*",
        ms=10,
        label=f"passive gait, {-PASSIVE_SLOPE_DEG:g} deg downhill",
    )
    ax.set_xlabel("cost of transport (trial, positive work / (M g d))")
    ax.set_ylabel("speed [m/s]")
    save_front(fig, ax, "work weight at each point", path)


def docs_table(rows: list[dict]) -> str:
    """docs/actuation.md's table of the front (from results.csv: values as text or numbers)."""
    num = csv_number

    lines = [
        "| terrain | work weight | predicted CoT | trial CoT | error | speed [m/s] | step [cm] | mean α_des [°] "
        "| mean push [kg m/s] | toe-off share of the work | trial | starts walking 60 s | nearest-node trial CoT (error) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        terrain = "flat" if r["terrain"] == "flat" else f"rough × {num(r['scale']):g}"
        fell = str(r["trial_fell"]) in ("True", "true", "1")
        trial = f"fell at {num(r['trial_time_s']):.1f} s" if fell else f"{num(r['trial_time_s']):.0f} s"
        lines.append(
            f"| {terrain} | {num(r['work_weight']):g} | {num(r['predicted_cot']):.4f} | {num(r['trial_cot']):.4f} "
            f"| {num(r['cot_error_pct']):+.1f} % | {num(r['speed_m_s']):.3f} | {num(r['step_length_cm']):.1f} "
            f"| {num(r['alpha_des_mean_deg']):.1f} | {num(r['impulse_mean']):.2f} | {num(r['toe_off_work_share']):.2f} "
            f"| {trial} | {int(num(r['starts_walked']))} of {N_PLACES} "
            f"| {num(r['nearest_cot']):.4f} ({num(r['nearest_error_pct']):+.1f} %"
            f"{', fell' if str(r['nearest_fell']) in ('True', 'true', '1') else ''}) |"
        )
    return "\n".join(lines)
