"""The rimless wheel on random slopes: an exact check of the metastability machinery
(docs/rimless_wheel.md).

The chain is the project's own: cgopt.build_walker_transitions on a 1-D mesh (cgopt.Mesh, the
Kuhn interpolation in one dimension), merge_terrain_samples, policy_chain and analyse_chain, the
code cg_solve runs for the compass gait. The references are independent of it:
cgopt_experiments.rimless_reference solves the integral equation on a fine grid (NumPy/SciPy), once
with the chain's own K-point slope quadrature (what is left is the mesh's interpolation) and once
with the continuous density (the whole error, quadrature included); the Monte Carlo walks step the
closed-form map itself (C++, cgopt.run_walker_walks).

    python -m cgopt_experiments.rimless_wheel [--quick] [--out runs/rimless_wheel] [--docs DIR]

Writes <out>/results.json and <out>/rimless_wheel_mfpt.png; with --docs also
<docs>/data/rimless_wheel/results.json and <docs>/figures/rimless_wheel_mfpt.png.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np

import cgopt
from cgopt import metastability as ms

from . import rimless_reference as ref

MEAN_DEG = 8.0  # slopes N(8 deg, sd) downhill, as configs/rimless_wheel.ini
OMEGA_MAX = 4.0  # the mesh box [0, 4] rad/s holds every step of the 8-spoke, 1 m wheel (3.875)
SDS = [8.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.75, 1.6]
NODES = [100, 300, 1000, 3000, 10000]
SAMPLES = 32


def terrain(
    mean_deg: float, sd_deg: float, samples: int = SAMPLES, seed: int = 1
) -> cgopt.StochasticTerrainParams:
    """Slopes N(mean, sd) downhill (the terrain value is negative downhill), K Gauss-Hermite samples."""
    return cgopt.StochasticTerrainParams(
        model="slope",
        mean_slope=-math.radians(mean_deg),
        slope_sd=math.radians(sd_deg),
        samples=samples,
        quadrature="gauss_hermite",
        seed=seed,
    )


def reference_samples(t: cgopt.StochasticTerrainParams):
    """The chain's K samples as the reference takes them: (slopes > 0 downhill [rad], weights)."""
    s = cgopt.terrain_samples(t)
    return np.array([-x.value for x in s]), np.array([x.weight for x in s])


def chain_mfpt(
    wheel, t, nodes: int, start: float | None = None, omega_max: float = OMEGA_MAX, solver: str = "iterative"
) -> dict:
    """The chain's MFPT from `start` (default: the fixed point on the mean slope) and from its QSD,
    with the build and analysis times [s] (solver: cgopt.ChainSolver, cg_solve's default for the
    wheel)."""
    start = wheel.fixed_point(-t.mean()) if start is None else start
    spec = cgopt.MeshSpec.line(nodes, 0.0, omega_max)
    t0 = time.perf_counter()
    st = cgopt.build_walker_transitions(wheel, cgopt.terrain_samples(t), spec)
    t1 = time.perf_counter()
    mdp = ms.stochastic_mdp(st)
    a = ms.analyse(ms.policy_chain(mdp, np.zeros(mdp.num_nodes, dtype=np.int32)), solver=solver)
    t2 = time.perf_counter()
    nodes_, weights = cgopt.Mesh(spec).interpolate([start, 0.0, 0.0, 0.0])
    return {
        "nodes": nodes,
        "mfpt_start": float(np.dot(weights, a.m[nodes_])),
        "mfpt_qsd": a.spectrum.mfpt,
        "lambda2": a.spectrum.lambda2,
        "build_seconds": t1 - t0,
        "analysis_seconds": t2 - t1,
    }


def monte_carlo(wheel, t, start: float, walks: int, max_steps: int) -> dict:
    t0 = time.perf_counter()
    w = cgopt.run_walker_walks(
        wheel, t, [start], params=cgopt.StochasticWalkParams(walks=walks, max_steps=max_steps)
    )
    seconds = time.perf_counter() - t0
    s = ms.summarise_walks(w)
    steps = int(np.sum(w["steps_to_fall"]))
    return {
        "walks": s.walks,
        "mean": s.mean,
        "ci95": [s.mean - s.half_width, s.mean + s.half_width],
        "censored": s.censored,
        "steps": steps,
        "seconds": seconds,
        "steps_per_second": steps / seconds if seconds > 0 else float("nan"),
    }


def run_study(quick: bool = False, reference_nodes: int = 2000) -> dict:
    wheel = cgopt.RimlessWheel()
    numpy_wheel = ref.Wheel()
    start = wheel.fixed_point(math.radians(MEAN_DEG))
    sds = [8.0, 4.0, 2.5] if quick else SDS
    nodes_list = [100, 1000] if quick else NODES
    ks = [8, 32] if quick else [16, 32, 64]
    rows = []
    for sd in sds:
        t = terrain(MEAN_DEG, sd)
        row = {"sd_deg": sd, "start_omega": start}
        t0 = time.perf_counter()
        row["ie_fine"] = ref.solve_mfpt(numpy_wheel, MEAN_DEG, sd, nodes=reference_nodes).at(start)
        row["ie_fine_coarse_grid"] = ref.solve_mfpt(numpy_wheel, MEAN_DEG, sd, nodes=reference_nodes // 2).at(
            start
        )
        row["ie_fine_seconds"] = time.perf_counter() - t0
        row["ie_samples"] = {}
        row["ie_samples_half_grid"] = {}
        row["chain_10k_by_k"] = {}
        for k in ks:
            tk = terrain(MEAN_DEG, sd, samples=k)
            for key, n in (("ie_samples", 2 * reference_nodes), ("ie_samples_half_grid", reference_nodes)):
                row[key][str(k)] = ref.solve_mfpt(
                    numpy_wheel, MEAN_DEG, sd, nodes=n, samples=reference_samples(tk)
                ).at(start)
            row["chain_10k_by_k"][str(k)] = chain_mfpt(wheel, tk, nodes_list[-1], start)["mfpt_start"]
        row["chain"] = [chain_mfpt(wheel, t, n, start) for n in nodes_list]
        # Monte Carlo where affordable: about 2e8 steps at most.
        budget = 2e7 if quick else 2e8
        walks = int(min(200000, max(100, budget / max(row["ie_fine"], 1.0))))
        row["monte_carlo"] = monte_carlo(wheel, t, start, walks, max_steps=int(50 * row["ie_fine"]) + 1000)
        rows.append(row)
        print(
            f"sd {sd:5.2f} deg: IE {row['ie_fine']:.6g}, IE K={SAMPLES} {row['ie_samples'][str(SAMPLES)]:.6g}, "
            f"chain {[round(c['mfpt_start'], 4) for c in row['chain']]}, MC {row['monte_carlo']['mean']:.6g} "
            f"+- {0.5 * (row['monte_carlo']['ci95'][1] - row['monte_carlo']['ci95'][0]):.3g}",
            flush=True,
        )
    # Timing of the size: 10^4 nodes x K = 32 samples, build and analysis.
    t = terrain(MEAN_DEG, 3.0, samples=32)
    timing = chain_mfpt(wheel, t, 10000, start)
    return {
        "mean_deg": MEAN_DEG,
        "spokes": wheel.params.spokes,
        "leg_length": wheel.params.leg_length,
        "omega_max": OMEGA_MAX,
        "samples": SAMPLES,
        "quadrature": "gauss_hermite",
        "reference_nodes": reference_nodes,
        "rows": rows,
        "timing_10k_nodes_k32": timing,
    }


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = results["rows"]
    sd = [r["sd_deg"] for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    ax[0].semilogy(sd, [r["ie_fine"] for r in rows], "k-", lw=2, label="integral equation (continuous p)")
    k = str(results["samples"])
    ax[0].semilogy(
        sd, [r["ie_samples"][k] for r in rows], "k--", label=f"integral equation (K = {k} samples)"
    )
    for i, c in enumerate(rows[0]["chain"]):
        ax[0].semilogy(
            sd, [r["chain"][i]["mfpt_start"] for r in rows], "o", ms=4, label=f"chain, {c['nodes']} nodes"
        )
    mc = [(r["sd_deg"], r["monte_carlo"]) for r in rows if r["monte_carlo"]["censored"] == 0]
    ax[0].errorbar(
        [s for s, _ in mc],
        [m["mean"] for _, m in mc],
        yerr=[[m["mean"] - m["ci95"][0] for _, m in mc], [m["ci95"][1] - m["mean"] for _, m in mc]],
        fmt="x",
        color="C3",
        label="Monte Carlo (95 %)",
    )
    ax[0].set_xlabel("slope SD [deg] (mean 8 deg downhill)")
    ax[0].set_ylabel("MFPT from the fixed point [steps]")
    ax[0].legend(fontsize=7)
    for i, c in enumerate(rows[0]["chain"]):
        err = [abs(r["chain"][i]["mfpt_start"] / r["ie_samples"][k] - 1) for r in rows]
        ax[1].loglog([r["ie_fine"] for r in rows], err, "o-", ms=4, label=f"{c['nodes']} nodes")
    ax[1].set_xlabel("MFPT [steps]")
    ax[1].set_ylabel(f"|chain / integral equation (K = {k}) - 1|")
    ax[1].set_title("mesh interpolation error alone")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _pct(a: float, b: float) -> str:
    return f"{100.0 * (a / b - 1.0):+.3f} %"


def markdown(results: dict) -> str:
    """The tables of docs/rimless_wheel.md from results.json."""
    k = str(results["samples"])
    rows = results["rows"]
    nodes = [c["nodes"] for c in rows[0]["chain"]]
    out = [
        f"MFPT from the fixed point on the mean slope (omega0 = {rows[0]['start_omega']:.4f} rad/s), slopes "
        f"N({results['mean_deg']:g} deg, sd) downhill. IE: the integral equation, continuous density "
        f"({results['reference_nodes']} grid nodes; in brackets its change from {results['reference_nodes'] // 2}). "
        f"IE K: the same with the chain's K = {k} Gauss-Hermite slopes ({2 * results['reference_nodes']} nodes). "
        "Chain: cgopt's chain with K = "
        + k
        + " on the 1-D mesh of n nodes. MC: Monte Carlo walks of the map, "
        "mean and 95 % interval.",
        "",
        "| sd [deg] | IE | IE K = "
        + k
        + " | "
        + " | ".join(f"chain n = {n}" for n in nodes)
        + " | MC (walks) |",
        "|---|---|---|" + "---|" * len(nodes) + "---|",
    ]
    for r in rows:
        mc = r["monte_carlo"]
        mc_text = f"{mc['mean']:.5g} [{mc['ci95'][0]:.5g}, {mc['ci95'][1]:.5g}] ({mc['walks']})"
        if mc["censored"]:
            mc_text += f", {mc['censored']} censored"
        out.append(
            f"| {r['sd_deg']:g} | {r['ie_fine']:.6g} ({_pct(r['ie_fine_coarse_grid'], r['ie_fine'])}) | "
            f"{r['ie_samples'][k]:.6g} | "
            + " | ".join(f"{c['mfpt_start']:.6g}" for c in r["chain"])
            + f" | {mc_text} |"
        )
    out += [
        "",
        "Errors of the chain (K = "
        + k
        + "): against the IE with the same K slopes (the mesh's interpolation "
        "alone), and against the IE with the continuous density (mesh and slope quadrature together); the "
        "quadrature's own error, IE K against IE.",
        "",
        "| sd [deg] | MFPT | "
        + " | ".join(f"n = {n} vs IE K" for n in nodes)
        + f" | n = {nodes[-1]} vs IE | IE K vs IE |",
        "|---|---|" + "---|" * len(nodes) + "---|---|",
    ]
    for r in rows:
        ik = r["ie_samples"][k]
        out.append(
            f"| {r['sd_deg']:g} | {r['ie_fine']:.4g} | "
            + " | ".join(_pct(c["mfpt_start"], ik) for c in r["chain"])
            + f" | {_pct(r['chain'][-1]['mfpt_start'], r['ie_fine'])} | {_pct(ik, r['ie_fine'])} |"
        )
    ks = list(rows[0]["ie_samples"])
    out += [
        "",
        f"The slope quadrature alone: the chain at n = {nodes[-1]} and the IE with K Gauss-Hermite slopes, against "
        "the IE with the continuous density (IE K at two grids shows that reference's own grid error).",
        "",
        "| sd [deg] | " + " | ".join(f"K = {q}: chain / IE K / IE K half grid" for q in ks) + " |",
        "|---|" + "---|" * len(ks),
    ]
    for r in rows:
        cells = []
        for q in ks:
            cells.append(
                f"{_pct(r['chain_10k_by_k'][q], r['ie_fine'])} / {_pct(r['ie_samples'][q], r['ie_fine'])} / "
                f"{_pct(r['ie_samples_half_grid'][q], r['ie_fine'])}"
            )
        out.append(f"| {r['sd_deg']:g} | " + " | ".join(cells) + " |")
    t = results["timing_10k_nodes_k32"]
    out += [
        "",
        f"Build and analysis of 10^4 nodes x K = 32 (sd = 3 deg): build {t['build_seconds']:.3f} s, merge and "
        f"first-passage analysis {t['analysis_seconds']:.3f} s. Monte Carlo: "
        + ", ".join(f"{r['monte_carlo']['steps_per_second'] / 1e6:.1f}" for r in rows)
        + " million steps/s (2 threads).",
    ]
    return "\n".join(out) + "\n"


def study(out: Path, quick: bool = False, docs: Path | None = None) -> dict:
    """Run the study into ``out`` (results.json, results.md, rimless_wheel_mfpt.png); with ``docs``,
    also copy them to docs/data/rimless_wheel/ and docs/figures/. Returns the results."""
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(quick)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    plot(results, out / "rimless_wheel_mfpt.png")
    (out / "results.md").write_text(markdown(results))
    if docs is not None:
        (docs / "data" / "rimless_wheel").mkdir(parents=True, exist_ok=True)
        (docs / "figures").mkdir(parents=True, exist_ok=True)
        shutil.copy(out / "results.json", docs / "data" / "rimless_wheel" / "results.json")
        shutil.copy(out / "rimless_wheel_mfpt.png", docs / "figures" / "rimless_wheel_mfpt.png")
        shutil.copy(out / "results.md", docs / "data" / "rimless_wheel" / "results.md")
    return results


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("runs/rimless_wheel"))
    ap.add_argument("--docs", type=Path, default=None)
    args = ap.parse_args(argv)
    study(args.out, args.quick, args.docs)


if __name__ == "__main__":
    main()
