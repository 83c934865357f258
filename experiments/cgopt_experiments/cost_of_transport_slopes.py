"""Study: cost-of-transport policies on random slopes, against their MFPT (issue 28, "the Pareto
front ... against MFPT on stochastic slopes"; docs/actuation.md).

PD + toe-off (the paper's gains) on slopes drawn afresh at every step from N(0 deg, SD), SD in
SLOPE_SDS_DEG,
the chain on the 15 x 14 x 14 mesh of docs/metastability.md with HISTORY_NODES history nodes (the
previous slope kept: the mesh on which that page's chain MFPT agrees with the walks) and K = SAMPLES
Gauss-Hermite samples; the actions of the deterministic front (the paper's 21 alpha_des x 5 pushes
0 .. 2 kg m/s). For each work weight lambda the policy maximising the expected discounted reward
distance - lambda W+ / (M g) per step (gamma 0.99, policy iteration on the merged rows), and:

- the chain: its MFPT from the walks' start (the flat-ground gait of the fixed 30 deg action), its
  quasi-stationary MFPT 1 / (1 - lambda_2), and the stochastic policy ledger's expected distance and
  positive work until the fall from the start (cgopt.stochastic_policy_ledger, gamma = 1), whose
  ratio W / (M g D) is the cost of transport the walks should measure pooled;
- what the policy does where the walker lives: alpha_des and the push averaged over the QSD;
- Monte Carlo: WALKS walks on freshly drawn terrain with the policy at the nearest node, their mean
  steps to fall with its 95 % interval, speed, distance per step and pooled cost of transport; and
  as many with the action of a simplex corner drawn by its barycentric weight (lookup
  sampled_corner: how the chain executes the policy), which separates the policy's execution from
  the mesh's interpolation of the state.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

import cgopt
from cgopt import metastability as ms

from .actuation import cell_actions
from .cost_of_transport import P_MAX, WORK_WEIGHTS, charging, passive_reference
from .metastability import WALKERS, fixed_point, mesh_spec, terrain_params
from .solving import Context
from .tables import csv_number, save_front, write_table

SLOPE_SDS_DEG = (1.0, 2.0)
COUNTS = (15, 14, 14)
HISTORY_NODES = 5
SAMPLES = 8
GAMMA = 0.99
WALKS = 1000
MAX_STEPS = 100000


def policy_row(
    ctx: Context, sd: float, lam: float, counts, history_nodes: int, samples: int, walks: int
) -> dict:
    walker = WALKERS["pd_toe_off"]
    model = ctx.model
    z0 = fixed_point(walker, model)
    terrain = terrain_params(walker, sd, samples, history_nodes)
    spec = mesh_spec(counts)
    actions = cell_actions(P_MAX)
    control = charging(lam)
    t = time.time()
    st = cgopt.build_stochastic_transitions(model, control, terrain, spec, actions, threads=ctx.store.threads)
    build_s = time.time() - t
    mdp = ms.stochastic_mdp(st)
    best = ms.solve_policy(mdp, "distance", gamma=GAMMA)
    Q = ms.policy_chain(mdp, best.policy)
    an = ms.analyse(Q, gamma=1 - 1e-12)
    chain_spec = cgopt.stochastic_mesh(spec, history_nodes)
    mesh = cgopt.Mesh(chain_spec)
    history = cgopt.history_coordinate(terrain, terrain.mean())
    start = [history, *z0]
    ledger = cgopt.stochastic_policy_ledger(
        cgopt.CompassGaitOnStochasticTerrain(model, cgopt.control_measuring_work(control), terrain, actions),
        chain_spec,
        st,
        mdp,
        best.policy,
        gamma=1.0,
        threads=ctx.store.threads,
    )
    predicted = cgopt.predict_cost_of_transport(ledger, chain_spec, start, model)
    qsd = an.spectrum.qsd
    chosen = [actions.action(int(a)) for a in best.policy]

    def walks_with(lookup: str) -> dict:
        """The policy's walks on freshly drawn slopes (seed 7), each step's action by `lookup`."""
        return cgopt.run_stochastic_walks(
            model,
            control,
            terrain_params(walker, sd, samples, history_nodes, seed=7),
            cgopt.MeshCoords(0, *z0),
            mesh=spec,
            actions=actions,
            policy=best.policy.astype(np.int32).tolist(),
            params=cgopt.StochasticWalkParams(walks=walks, max_steps=MAX_STEPS, threads=ctx.store.threads),
            lookup=lookup,
        )

    w = walks_with("nearest")
    mc = ms.summarise_walks(w)
    walked_cot = mc.cost_of_transport(model)
    sampled = ms.summarise_walks(walks_with("sampled_corner"))
    sampled_cot = sampled.cost_of_transport(model)
    return {
        "slope_sd_deg": sd,
        "work_weight": lam,
        "build_s": build_s,
        "mfpt_start": an.at(mesh, *z0, history=history),
        "mfpt_qsd": an.spectrum.mfpt,
        "predicted_distance_m": predicted["distance"],
        "predicted_work_J": predicted["work"],
        "predicted_cot": predicted["cost_of_transport"],
        "qsd_alpha_des_deg": math.degrees(float(np.dot(qsd, [a.alpha_des for a in chosen]))),
        "qsd_impulse": float(np.dot(qsd, [a.impulse for a in chosen])),
        "mc_mean": mc.mean,
        "mc_ci_low": mc.mean - mc.half_width,
        "mc_ci_high": mc.mean + mc.half_width,
        "mc_censored": mc.censored,
        "mc_speed_m_s": mc.speed,
        "mc_distance_per_step_m": float(np.sum(w["distance"]) / np.sum(w["steps_to_fall"])),
        "mc_distance_m": float(np.mean(w["distance"])),
        "mc_cot": walked_cot,
        "cot_error_pct": 100 * (walked_cot - predicted["cost_of_transport"]) / predicted["cost_of_transport"],
        "mfpt_error_pct": 100 * (an.at(mesh, *z0, history=history) - mc.mean) / mc.mean,
        "sampled_mean": sampled.mean,
        "sampled_ci_low": sampled.mean - sampled.half_width,
        "sampled_ci_high": sampled.mean + sampled.half_width,
        "sampled_cot": sampled_cot,
        "sampled_cot_error_pct": 100
        * (sampled_cot - predicted["cost_of_transport"])
        / predicted["cost_of_transport"],
    }


def run(ctx: Context, out: Path, quick: bool = False, work_weights=None, slope_sds=None) -> list[dict]:
    """One row per (slope SD, work weight) (default SLOPE_SDS_DEG x WORK_WEIGHTS; quick: SD 2 deg,
    lambda 0 and 4 on a 7 x 6 x 6 mesh, one history node, K = 4, 200 walks)."""
    out = Path(out) / "cost_of_transport_slopes"
    out.mkdir(parents=True, exist_ok=True)
    counts, history_nodes, samples, walks = (
        ((7, 6, 6), 1, 4, 200) if quick else (COUNTS, HISTORY_NODES, SAMPLES, WALKS)
    )
    lams = work_weights or ((0.0, 4.0) if quick else WORK_WEIGHTS)
    sds = slope_sds or ((2.0,) if quick else SLOPE_SDS_DEG)
    reference = passive_reference(ctx.model)
    rows = []
    for sd, lam in ((sd, lam) for sd in sds for lam in lams):
        rows.append(policy_row(ctx, sd, lam, counts, history_nodes, samples, walks))
        r = rows[-1]
        ctx.log(
            f"cost_of_transport_slopes SD {sd:g} deg lambda {lam:g}: MFPT {r['mfpt_start']:.2f} chain, {r['mc_mean']:.2f} walks; "
            f"CoT {r['predicted_cot']:.4f} predicted, {r['mc_cot']:.4f} walked; {r['mc_speed_m_s']:.3f} m/s"
        )
        write_table(
            out,
            rows,
            "Cost-of-transport policies on random slopes: cost of transport against MFPT",
            f"PD + toe-off on slopes N(0 deg, SD), chain mesh {'x'.join(map(str, counts))} x "
            f"{history_nodes} history nodes, K = {samples}; objective distance - work_weight x W+/(M g) per "
            f"step, gamma {GAMMA:g}, P chosen per step from 5 values 0..{P_MAX:g} kg m/s with the paper's 21 "
            f"alpha_des. mfpt_*: the policy's chain (start: the flat gait; qsd: 1/(1 - lambda_2)); "
            f"predicted_*: the stochastic policy ledger to the fall from the start; qsd_*: the policy's "
            f"alpha_des and push averaged over the QSD; mc_*: {walks} walks with the policy at the nearest "
            f"node (pooled cost of transport); sampled_*: as many walks with a simplex corner's action drawn by its "
            f"barycentric weight (the chain's execution of the policy). Reference: the passive gait {reference['speed_m_s']:.3f} m/s "
            f"at cost of transport {reference['cost_of_transport']:.4f} (4 deg downhill, no noise).",
            ctx.conventions,
        )
    plot_front(rows, reference, out / "front.png")
    return rows


def plot_front(rows: list[dict], reference: dict, path: Path) -> None:
    """Monte Carlo MFPT against the walks' cost of transport, a line per slope SD, labelled by work
    weight; the chain's prediction of both beside it."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.6, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    for sd in dict.fromkeys(r["slope_sd_deg"] for r in rows):
        mine = [r for r in rows if r["slope_sd_deg"] == sd]
        err = [[r["mc_mean"] - r["mc_ci_low"] for r in mine], [r["mc_ci_high"] - r["mc_mean"] for r in mine]]
        line = ax.errorbar(
            [r["mc_cot"] for r in mine],
            [r["mc_mean"] for r in mine],
            yerr=err,
            fmt="-o",
            capsize=3,
            label=f"SD {sd:g} deg: Monte Carlo (95 %)",
        )
        ax.plot(
            [r["predicted_cot"] for r in mine],
            [r["mfpt_start"] for r in mine],
            "s--",
            mfc="none",
            color=line[0].get_color(),
            label=f"SD {sd:g} deg: chain",
        )
        for r in mine:
            ax.annotate(
                f"{r['work_weight']:g}",
                (r["mc_cot"], r["mc_mean"]),
                fontsize=7,
                textcoords="offset points",
                xytext=(4, 3),
            )
    ax.axvline(reference["cost_of_transport"], color="k", ls=":", lw=1, label="passive gait (4 deg downhill)")
    ax.set_xlabel("cost of transport (positive work / (M g d))")
    ax.set_ylabel("mean first-passage time [steps]")
    ax.set_yscale("log")
    save_front(fig, ax, "slopes N(0, SD); work weight at each point", path)


def docs_table(rows: list[dict]) -> str:
    """docs/actuation.md's table of the slope front (from results.csv)."""
    num = csv_number
    lines = [
        "| slope SD [°] | work weight | chain MFPT | walks' MFPT (95 %) | predicted CoT | walks' CoT | error | speed [m/s] "
        "| distance/step [cm] | QSD mean α_des [°] | QSD mean push [kg m/s] "
        "| sampled corners: walks' MFPT (95 %) | their CoT (error) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {num(r['slope_sd_deg']):g} | {num(r['work_weight']):g} | {num(r['mfpt_start']):.1f} | {num(r['mc_mean']):.1f} "
            f"[{num(r['mc_ci_low']):.1f}, {num(r['mc_ci_high']):.1f}] | {num(r['predicted_cot']):.4f} "
            f"| {num(r['mc_cot']):.4f} | {num(r['cot_error_pct']):+.1f} % | {num(r['mc_speed_m_s']):.3f} "
            f"| {100 * num(r['mc_distance_per_step_m']):.1f} | {num(r['qsd_alpha_des_deg']):.1f} "
            f"| {num(r['qsd_impulse']):.2f} | {num(r['sampled_mean']):.1f} [{num(r['sampled_ci_low']):.1f}, "
            f"{num(r['sampled_ci_high']):.1f}] | {num(r['sampled_cot']):.4f} ({num(r['sampled_cot_error_pct']):+.1f} %) |"
        )
    return "\n".join(lines)
