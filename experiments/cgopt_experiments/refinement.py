"""Study: issue 25's stochastic cases, each chain on a refined mesh and on a uniform mesh of about
the same size, against Monte Carlo walks of the walker on fresh terrain (docs/variable_mesh.md,
"Measured: refined chains against the walker").

The cases are docs/metastability.md's walkers with the fixed action of each:
- PD + toe-off (alpha_des 30 deg, P = 2) on slopes N(0, SD) with SD 1, 1.5 and 2 deg;
- the same walker on foothold heights with SD 0.5 and 1 cm;
- the passive walker on slopes N(-4 deg, SD) with SD 0.1, 0.2, 0.3 and 0.5 deg.

Every chain has 5 history nodes and K = 8 samples over the paper's ranges (the history chain of
docs/metastability.md); its MFPT is read at the fixed point, on the mean ground.
- **Uniform:** 29 x 27 x 27 (105 705 nodes).
- **Refined:** `mfpt_and_fall` from the uniform 15 x 14 x 14 (14 700 nodes) up to the budget. Its
  rounds give the MFPT as the node count grows, so one refinement per case also gives the
  convergence.
- **Monte Carlo:** 2000 walks from the fixed point (at most 20 000 steps each).

    cgopt-experiments refinement [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import cgopt

from . import metastability as meta
from .tables import csv_number, write_table

#: name, walker of metastability.WALKERS, SD (deg or cm)
CASES = [
    ("pd_toe_off", 1.0),
    ("pd_toe_off", 1.5),
    ("pd_toe_off", 2.0),
    ("pd_toe_off_steps", 0.5),
    ("pd_toe_off_steps", 1.0),
    ("passive", 0.1),
    ("passive", 0.2),
    ("passive", 0.3),
    ("passive", 0.5),
]
LABELS = {
    "pd_toe_off": "PD + toe-off, slopes",
    "pd_toe_off_steps": "PD + toe-off, footholds",
    "passive": "passive, slopes",
}
HISTORY, SAMPLES = 5, 8
UNIFORM, BASE, BUDGET = (29, 27, 27), (15, 14, 14), 240_000
#: node counts at which the refinement's rounds are reported (the round with the most nodes not above)
MILESTONES = (30_000, 60_000, 120_000)
QUICK = dict(cases=CASES[:1], uniform=(8, 7, 7), base=(8, 7, 7), budget=2 * 8 * 7 * 7 * HISTORY, walks=200)


def chain_walker(walker, terrain, model):
    a = walker["action"]
    return cgopt.CompassGaitOnStochasticTerrain(
        model, walker["control"], terrain, cgopt.ActionSet([a.alpha_des], [a.impulse])
    )


def run_case(name, sd, model, uniform, base, budget, walks, log) -> dict:
    walker = meta.WALKERS[name]
    z0 = meta.fixed_point(walker, model)
    terrain = meta.terrain_params(walker, sd, SAMPLES, HISTORY)
    samples = cgopt.terrain_samples(terrain)
    start = [cgopt.history_coordinate(terrain, terrain.mean()), *z0]
    chain = chain_walker(walker, terrain, model)
    spec = lambda counts: cgopt.stochastic_mesh(meta.mesh_spec(counts), HISTORY)  # noqa: E731
    row = {"walker": name, "terrain": walker["terrain"], "sd": sd}
    t = time.time()
    mc = meta.monte_carlo(walker, meta.terrain_params(walker, sd, SAMPLES), z0, walks, 20000, model)
    row.update(
        mc_mean=mc.mean,
        mc_half_width=mc.half_width,
        mc_walks=mc.walks,
        mc_censored=mc.censored,
        mc_seconds=time.time() - t,
    )
    t = time.time()
    u = cgopt.refine_walker_chain(chain, samples, spec(uniform), start, rounds=0, threads=2)
    row.update(uniform_nodes=u.mesh.num_nodes, uniform_mfpt=u.mfpt_start, uniform_seconds=time.time() - t)
    t = time.time()
    r = cgopt.refine_walker_chain(
        chain, samples, spec(base), start, criterion="mfpt_and_fall", budget_nodes=budget, threads=2
    )
    row.update(
        refined_nodes=r.mesh.num_nodes,
        refined_mfpt=r.mfpt_start,
        refined_mfpt_qsd=r.analysis.spectrum.mfpt,
        refined_stopped=r.stopped,
        refined_rows_simulated=sum(x.rows_simulated for x in r.rounds),
        refined_seconds=time.time() - t,
    )
    for m in MILESTONES:
        below = [x for x in r.rounds if x.nodes <= m]
        row[f"rounds_{m}_nodes"] = below[-1].nodes if below else None
        row[f"rounds_{m}_mfpt"] = below[-1].mfpt_start if below else None
    for kind in ("uniform", "refined"):
        row[f"{kind}_error_pct"] = 100 * (row[f"{kind}_mfpt"] / mc.mean - 1)
        row[f"{kind}_inside"] = abs(row[f"{kind}_mfpt"] - mc.mean) <= mc.half_width
    log(
        f"refinement {name} sd {sd}: walks {mc.mean:.2f} +- {mc.half_width:.2f}; uniform {u.mfpt_start:.2f} "
        f"({u.mesh.num_nodes} nodes); refined {r.mfpt_start:.2f} ({r.mesh.num_nodes} nodes, "
        f"{row['refined_seconds']:.0f} s)"
    )
    return row


def run(ctx, out: Path, quick: bool = False) -> list[dict]:
    """<out>/refinement/results.csv, results.md and results.json (the same rows: each case with its
    refinement's MFPT at the MILESTONES node counts)."""
    out = Path(out) / "refinement"
    q = QUICK if quick else dict(cases=CASES, uniform=UNIFORM, base=BASE, budget=BUDGET, walks=2000)
    rows = [
        run_case(name, sd, ctx.model, q["uniform"], q["base"], q["budget"], q["walks"], ctx.log)
        for name, sd in q["cases"]
    ]
    write_table(
        out,
        rows,
        "Refined chains against the walker: issue 25's stochastic cases",
        f"Fixed actions (PD + toe-off: 30 deg, P = 2; passive: none), {HISTORY} history nodes, K = {SAMPLES}, "
        f"the paper's ranges; MFPT at the fixed point. Uniform {'x'.join(map(str, q['uniform']))}; refined "
        f"mfpt_and_fall from {'x'.join(map(str, q['base']))} up to {q['budget']} nodes; Monte Carlo "
        f"{q['walks']} walks on fresh terrain (95 %).",
        ctx.conventions,
    )
    (out / "results.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def docs_table(rows: list[dict]) -> str:
    """docs/variable_mesh.md's table (from results.csv)."""
    num = csv_number
    lines = [
        "| walker | terrain SD | Monte Carlo (95 %) | uniform 29×27×27×5: MFPT | error | refined: nodes | MFPT "
        "| error | inside the interval | refined at ≤ 30k / 60k / 120k nodes | time: uniform / refined |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        unit = "°" if r["terrain"] == "slope" else " cm"
        mean, hw = num(r["mc_mean"]), num(r["mc_half_width"])
        steps = " / ".join(f"{num(r[f'rounds_{m}_mfpt']):.1f}" for m in MILESTONES)
        lines.append(
            f"| {LABELS[r['walker']]} | {num(r['sd']):g}{unit} | {mean:.1f} [{mean - hw:.1f}, {mean + hw:.1f}] "
            f"| {num(r['uniform_mfpt']):.1f} | {num(r['uniform_error_pct']):+.0f} % | {int(num(r['refined_nodes']))} "
            f"| {num(r['refined_mfpt']):.1f} | {num(r['refined_error_pct']):+.1f} % "
            f"| {'yes' if r['refined_inside'] in (True, 'True') else 'no'} | {steps} "
            f"| {num(r['uniform_seconds']):.0f} s / {num(r['refined_seconds']):.0f} s |"
        )
    return "\n".join(lines)
