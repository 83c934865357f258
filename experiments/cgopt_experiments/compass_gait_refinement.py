"""Study: the compass gait's stochastic chain on a refined mesh against uniform meshes, both against
Monte Carlo walks of the same walker map (docs/variable_mesh.md, "Measured: the compass gait's
stochastic chain, refined").

The compass gait is a Walker (CompassGaitOnStochasticTerrain), so refine_walker_chain refines its
chain as it refines the rimless wheel's, and run_walker_walks walks the map its rows step (the state
put back on the ground a node assumes after every step) with the chain's absorbing state
(mesh_exit_is_fall): the walks are exact for the chain's map, and what separates them from the
chain is the mesh's interpolation alone. The case: PD + toe-off (alpha_des 30 deg, P = 2) on slopes
N(0, 3 deg), K = 8, one history node, the box of tests/python/mdp/test_metastability.py, the MFPT
from the flat gait. Every chain twice: with the mesh nodes no strike produces (airborne at any push)
interpolated as falls, as built, and as no information (cgopt/mdp/unreachable_nodes.hpp).

    python -m cgopt_experiments.compass_gait_refinement [--quick] [--out DIR]
    python -m cgopt_experiments.compass_gait_refinement --quadrature [--out DIR]   (the quadrature check)
    cgopt-experiments compass_gait_refinement [--quick]
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import cgopt
from cgopt import metastability as ms

from .tables import write_table

GAIT = [-0.49159122, -1.0292783, 0.65155971]  # the flat-ground gait of 30 deg, P = 2
LO, HI = [0.0, -0.75, -1.7, -0.1], [1.0, -0.25, -0.5, 2.5]
BASE = (20, 18, 18)
UNIFORM = [(20, 18, 18), (39, 35, 35), (58, 52, 52)]
BUDGETS = (2, 4, 8)  # refined meshes: this many times the base mesh's nodes
CRITERIA = ("mfpt_and_fall", "mfpt", "fall")
UNREACHABLE = ("fall", "no_information")


def box(counts) -> cgopt.MeshSpec:
    return cgopt.stochastic_mesh(cgopt.MeshSpec([1, *counts], LO, HI), 1)


def case():
    """(walker, terrain, samples) of the study's case."""
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(3), samples=8, history_nodes=1, seed=1
    )
    acts = cgopt.ActionSet([math.radians(30)], [2.0])
    walker = cgopt.CompassGaitOnStochasticTerrain(cgopt.ModelParams(), cgopt.ControlParams(), terrain, acts)
    return walker, terrain, cgopt.terrain_samples(terrain)


#: The terrain quadratures of the quadrature check: (quadrature, K)
QUADRATURES = [("gauss_hermite", K) for K in (8, 16, 32, 64)] + [("stratified", K) for K in (8, 16, 32, 64)]


def quadrature_check(out: Path, log=print) -> list[dict]:
    """The refined chain (mfpt_and_fall, 4 x the base mesh's nodes) of the study's case on K terrain
    samples of each quadrature: how far the terrain's quadrature alone moves the MFPT, beside the
    mesh's interpolation. <out>/compass_gait_refinement/quadrature.json."""
    out = Path(out) / "compass_gait_refinement"
    out.mkdir(parents=True, exist_ok=True)
    _, terrain0, _ = case()
    rows = []
    for quadrature, K in QUADRATURES:
        terrain = cgopt.StochasticTerrainParams(
            model="slope",
            mean_slope=0.0,
            slope_sd=terrain0.slope_sd,
            samples=K,
            history_nodes=1,
            seed=1,
            quadrature=quadrature,
        )
        walker = cgopt.CompassGaitOnStochasticTerrain(
            cgopt.ModelParams(), cgopt.ControlParams(), terrain, cgopt.ActionSet([math.radians(30)], [2.0])
        )
        t = time.time()
        r = cgopt.refine_walker_chain(
            walker,
            cgopt.terrain_samples(terrain),
            box(BASE),
            [0.0, *GAIT],
            criterion="mfpt_and_fall",
            budget_nodes=4 * box(BASE).num_nodes,
        )
        rows.append(
            {
                "quadrature": quadrature,
                "samples": K,
                "nodes": r.mesh.num_nodes,
                "mfpt": r.mfpt_start,
                "seconds": time.time() - t,
            }
        )
        log(f"compass_gait_refinement: {quadrature} K = {K}: {r.mfpt_start:.3f}")
    (out / "quadrature.json").write_text(json.dumps(rows, indent=1) + "\n")
    return rows


def study(out: Path, quick: bool = False, walks: int | None = None, log=print) -> dict:
    """<out>/compass_gait_refinement/results.json and results.md: the walks' mean, each uniform
    chain and each refined chain (quick: the base and one finer uniform mesh, budgets 2x, 2000 walks)."""
    out = Path(out) / "compass_gait_refinement"
    out.mkdir(parents=True, exist_ok=True)
    walker, terrain, samples = case()
    start = [0.0, *GAIT]
    n_walks = walks or (2000 if quick else 20000)
    t = time.time()
    params = cgopt.StochasticWalkParams(walks=n_walks, max_steps=100000, mesh_exit_is_fall=True, threads=0)
    s = ms.summarise_walks(cgopt.run_walker_walks(walker, terrain, start, mesh=box(BASE), params=params))
    res = {
        "monte_carlo": {
            "mean": s.mean,
            "half_width": s.half_width,
            "walks": s.walks,
            "seconds": time.time() - t,
        }
    }
    log(f"compass_gait_refinement: walks {s.mean:.3f} +- {s.half_width:.3f}")
    rows = []

    def add(kind, criterion, unreachable, chain, seconds):
        mfpt = chain.mfpt_start
        rows.append(
            {
                "mesh": kind,
                "criterion": criterion,
                "unreachable": unreachable,
                "nodes": chain.mesh.num_nodes,
                "mfpt": mfpt,
                "error_pct": 100 * (mfpt / s.mean - 1),
                "inside_mc_interval": abs(mfpt - s.mean) <= s.half_width,
                "rows_renormalised": chain.rounds[-1].rows_renormalised,
                "seconds": seconds,
            }
        )
        log(
            f"compass_gait_refinement: {kind} {criterion} {unreachable} {chain.mesh.num_nodes} nodes: {mfpt:.3f}"
        )

    for unreachable in UNREACHABLE:
        for counts in UNIFORM[:2] if quick else UNIFORM:
            t = time.time()
            u = cgopt.refine_walker_chain(
                walker, samples, box(counts), start, rounds=0, unreachable=unreachable
            )
            add("uniform " + "x".join(map(str, counts)), "", unreachable, u, time.time() - t)
    base_nodes = box(BASE).num_nodes
    for unreachable in UNREACHABLE:
        for criterion in CRITERIA[:1] if quick else CRITERIA:
            for budget in BUDGETS[:1] if quick else BUDGETS:
                t = time.time()
                r = cgopt.refine_walker_chain(
                    walker,
                    samples,
                    box(BASE),
                    start,
                    criterion=criterion,
                    budget_nodes=budget * base_nodes,
                    unreachable=unreachable,
                )
                add(f"refined {budget}x", criterion, unreachable, r, time.time() - t)
    res["chains"] = rows
    (out / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    write_table(
        out,
        rows,
        "The compass gait's stochastic chain: uniform and refined meshes against Monte Carlo",
        f"PD + toe-off (30 deg, P = 2), slopes N(0, 3 deg), K = 8, one history node; MFPT from the flat "
        f"gait; Monte Carlo: {s.walks} walks of the walker's map, {s.mean:.3f} +- {s.half_width:.3f} steps "
        f"(95 %). Refined: from the uniform {'x'.join(map(str, BASE))} mesh up to the budget. unreachable: "
        f"the nodes no strike produces interpolated as falls or as no information.",
    )
    return res


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("runs/experiments"))
    ap.add_argument("--quadrature", action="store_true", help="only the terrain-quadrature check")
    a = ap.parse_args()
    quadrature_check(a.out) if a.quadrature else study(a.out, quick=a.quick)
