"""The rimless wheel's chain on a refined mesh against the uniform mesh at equal node counts
(docs/variable_mesh.md).

For each slope SD and node count n: the uniform chain of n nodes over [0, 4] rad/s, and the chain
refined from a uniform mesh of n / 4 nodes up to n nodes (cgopt.refine_walker_chain: Munos &
Moore's influence x interpolation error at the box centres, and the boxes whose corners disagree
on falling; chain_refinement.hpp). Both are compared with references independent of the mesh code:
the integral equation with the chain's own K Gauss-Hermite slopes (rimless_reference.py, 4000 and
2000 grid nodes: the mesh's interpolation error alone, and that reference's own grid error), and
the uniform chain at 10^5 nodes.

    python -m cgopt_experiments.rimless_refinement [--quick] [--out runs/rimless_refinement] [--docs DIR]

Writes <out>/results.json, <out>/results.md and <out>/variable_mesh_wheel_nodes.png (where the
refined mesh put its nodes); with --docs also <docs>/data/variable_mesh/results.{json,md} and
<docs>/figures/variable_mesh_wheel_nodes.png.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path

import cgopt

from . import rimless_reference as ref
from .rimless_wheel import MEAN_DEG, OMEGA_MAX, SAMPLES, reference_samples, terrain

SDS = [8.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.75, 1.6]
NODES = [100, 200, 400, 1000]
CRITERIA = ["mfpt_and_fall", "mfpt"]
START_FRACTION = 4  # the refined mesh starts from n / 4 uniform nodes
FINE_NODES = 100000


def chain(wheel, samples, nodes: int, start: float, **refine) -> dict:
    """The chain's MFPT from `start`: uniform on `nodes` nodes (no refine keywords), or refined."""
    t0 = time.perf_counter()
    r = cgopt.refine_walker_chain(
        wheel,
        samples,
        cgopt.MeshSpec.line(nodes, 0.0, OMEGA_MAX),
        [start],
        rounds=refine.pop("rounds", 0),
        **refine,
    )
    seconds = time.perf_counter() - t0
    return {
        "nodes": r.mesh.num_nodes,
        "initial_nodes": nodes,
        "mfpt_start": r.mfpt_start,
        "mfpt_qsd": r.rounds[-1].mfpt_qsd,
        "rounds": len(r.rounds),
        "stopped": r.stopped,
        "rows_simulated": sum(x.rows_simulated for x in r.rounds),
        "rows_reweighted": sum(x.rows_reweighted for x in r.rounds),
        "centre_steps": sum(x.centre_steps for x in r.rounds),
        "estimated_error": r.rounds[-2].estimated_error if len(r.rounds) > 1 else None,
        "seconds": seconds,
    }


def run_study(quick: bool = False) -> dict:
    wheel = cgopt.RimlessWheel()
    numpy_wheel = ref.Wheel()
    start = wheel.fixed_point(math.radians(MEAN_DEG))
    sds = [8.0, 3.0, 2.0] if quick else SDS
    nodes_list = [100, 400] if quick else NODES
    rows = []
    for sd in sds:
        t = terrain(MEAN_DEG, sd)
        samples = cgopt.terrain_samples(t)
        ref_samples = reference_samples(t)
        row = {"sd_deg": sd}
        row["ie_k"] = ref.solve_mfpt(numpy_wheel, MEAN_DEG, sd, nodes=4000, samples=ref_samples).at(start)
        row["ie_k_half_grid"] = ref.solve_mfpt(numpy_wheel, MEAN_DEG, sd, nodes=2000, samples=ref_samples).at(
            start
        )
        row["chain_fine"] = chain(wheel, samples, 20000 if quick else FINE_NODES, start)
        row["uniform"] = [chain(wheel, samples, n, start) for n in nodes_list]
        row["refined"] = {
            c: [
                chain(wheel, samples, n // START_FRACTION, start, rounds=100, budget_nodes=n, criterion=c)
                for n in nodes_list
            ]
            for c in CRITERIA
        }
        rows.append(row)
        ik = row["ie_k"]
        print(
            f"sd {sd:5.2f}: IE K {ik:.6g}, fine chain {row['chain_fine']['mfpt_start']:.6g}; "
            + "; ".join(
                f"n={u['nodes']}: uniform {100 * (u['mfpt_start'] / ik - 1):+.2f} %, refined "
                f"{100 * (r['mfpt_start'] / ik - 1):+.2f} %"
                for u, r in zip(row["uniform"], row["refined"][CRITERIA[0]])
            ),
            flush=True,
        )
    return {
        "mean_deg": MEAN_DEG,
        "samples": SAMPLES,
        "omega_max": OMEGA_MAX,
        "start_omega": start,
        "start_fraction": START_FRACTION,
        "criteria": CRITERIA,
        "rows": rows,
    }


def _pct(a: float, b: float) -> str:
    return f"{100.0 * (a / b - 1.0):+.2f} %"


def markdown(results: dict) -> str:
    rows = results["rows"]
    nodes = [u["nodes"] for u in rows[0]["uniform"]]
    crit = results["criteria"]
    out = [
        f"Rimless wheel, slopes N({results['mean_deg']:g} deg, sd), K = {results['samples']} Gauss-Hermite "
        f"slopes, MFPT from omega0 = {results['start_omega']:.4f} rad/s. Error of the chain's MFPT against the "
        "integral equation with the same K slopes (IE K, 4000 grid nodes): uniform mesh of n nodes / refined "
        f"from n/{results['start_fraction']} to n nodes, criterion {crit[0]} / criterion {crit[1]}. Last "
        "columns: the reference's own grid error (IE K at 2000 nodes) and the uniform chain at "
        f"{rows[0]['chain_fine']['nodes']} nodes, both against IE K.",
        "",
        "| sd [deg] | IE K | "
        + " | ".join(f"n = {n}: uniform / {crit[0]} / {crit[1]}" for n in nodes)
        + " | IE K 2000 | chain fine |",
        "|---|---|" + "---|" * len(nodes) + "---|---|",
    ]
    for r in rows:
        ik = r["ie_k"]
        cells = []
        for i in range(len(nodes)):
            cells.append(
                " / ".join(
                    [_pct(r["uniform"][i]["mfpt_start"], ik)]
                    + [_pct(r["refined"][c][i]["mfpt_start"], ik) for c in crit]
                )
            )
        out.append(
            f"| {r['sd_deg']:g} | {ik:.6g} | "
            + " | ".join(cells)
            + f" | {_pct(r['ie_k_half_grid'], ik)} | {_pct(r['chain_fine']['mfpt_start'], ik)} |"
        )
    out += [
        "",
        "Mean |error| over the SDs (against IE K; against the fine chain in brackets):",
        "",
        "| n | uniform | " + " | ".join(f"refined, {c}" for c in crit) + " |",
        "|---|---|" + "---|" * len(crit),
    ]

    def mean_error(runs: list[dict], reference: str) -> float:
        """Mean |run / reference - 1| over the SDs; reference "ie" (IE K) or "fine" (the fine chain)."""
        refs = [r["ie_k"] if reference == "ie" else r["chain_fine"]["mfpt_start"] for r in rows]
        return sum(abs(x["mfpt_start"] / y - 1.0) for x, y in zip(runs, refs)) / len(rows)

    for i, n in enumerate(nodes):
        series = [[r["uniform"][i] for r in rows]] + [[r["refined"][c][i] for r in rows] for c in crit]
        cells = [f"{100 * mean_error(s, 'ie'):.2f} % ({100 * mean_error(s, 'fine'):.2f} %)" for s in series]
        out.append(f"| {n} | " + " | ".join(cells) + " |")
    r = rows[-1]["refined"][crit[0]][-1]
    out += [
        "",
        f"Work of the refined chain at sd = {rows[-1]['sd_deg']:g} deg, n = {r['nodes']}: {r['rounds']} analyses, "
        f"{r['rows_simulated']} rows stepped (the new nodes only), {r['rows_reweighted']} rows re-weighted "
        f"without stepping, {r['centre_steps']} box-centre steps for the scores, {r['seconds']:.2f} s in all.",
    ]
    return "\n".join(out) + "\n"


def plot_nodes(path: Path, sd: float = 2.0, nodes: int = 200) -> None:
    """Where the refined chain of `nodes` nodes (from nodes / 4 uniform ones) puts them at slope SD
    `sd`, against the QSD of the fine uniform chain and the vault thresholds of the K slopes; and
    its per-node MFPT against the fine chain's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    wheel = cgopt.RimlessWheel()
    start = wheel.fixed_point(math.radians(MEAN_DEG))
    samples = cgopt.terrain_samples(terrain(MEAN_DEG, sd))
    refined = cgopt.refine_walker_chain(
        wheel,
        samples,
        cgopt.MeshSpec.line(nodes // START_FRACTION, 0.0, OMEGA_MAX),
        [start],
        rounds=100,
        budget_nodes=nodes,
    )
    fine = cgopt.refine_walker_chain(
        wheel, samples, cgopt.MeshSpec.line(20001, 0.0, OMEGA_MAX), [start], rounds=0
    )
    w_ref = refined.mesh.node_points()[:, 0]
    w_fine = fine.mesh.node_points()[:, 0]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    bins = np.linspace(0.0, OMEGA_MAX, 81)
    ax[0].hist(w_ref, bins=bins, color="C0", alpha=0.7, label=f"refined mesh: nodes per bin ({nodes} nodes)")
    qsd = np.asarray(fine.analysis.spectrum.qsd)
    ax0 = ax[0].twinx()
    ax0.plot(w_fine, qsd / qsd.max(), "k-", lw=1, label="QSD (uniform, 20001 nodes), scaled")
    for k, s in enumerate(samples):
        need = wheel.vault_omega_squared(-s.value)
        if 0.0 < need < OMEGA_MAX**2:
            ax[0].axvline(
                math.sqrt(need), color="C3", lw=0.6, alpha=0.6, label="vault thresholds" if k == 0 else None
            )
    ax[0].set_ylabel("nodes per 0.05 rad/s")
    ax0.set_ylabel("QSD (scaled)")
    ax[0].legend(loc="upper left", fontsize=7)
    ax0.legend(loc="upper right", fontsize=7)
    order = np.argsort(w_ref)
    ax[1].semilogy(w_fine, fine.analysis.m, "k-", lw=1, label="uniform, 20001 nodes")
    ax[1].semilogy(w_ref[order], np.asarray(refined.analysis.m)[order], "C0.-", ms=3, lw=0.6, label="refined")
    ax[1].axvline(start, color="C2", lw=0.8, label="start (fixed point on the mean slope)")
    ax[1].set_xlabel("omega after the collision [rad/s]")
    ax[1].set_ylabel("MFPT [steps]")
    ax[1].legend(fontsize=7)
    ax[0].set_title(f"rimless wheel, slopes N({MEAN_DEG:g} deg, {sd:g} deg), K = {len(samples)}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def study(out: Path, quick: bool = False, docs: Path | None = None) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    results = run_study(quick)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "results.md").write_text(markdown(results))
    plot_nodes(out / "variable_mesh_wheel_nodes.png")
    if docs is not None:
        (docs / "data" / "variable_mesh").mkdir(parents=True, exist_ok=True)
        (docs / "figures").mkdir(parents=True, exist_ok=True)
        for name in ("results.json", "results.md"):
            shutil.copy(out / name, docs / "data" / "variable_mesh" / name)
        shutil.copy(out / "variable_mesh_wheel_nodes.png", docs / "figures" / "variable_mesh_wheel_nodes.png")
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("runs/rimless_refinement"))
    ap.add_argument("--docs", type=Path, default=None)
    args = ap.parse_args(argv)
    results = study(args.out, args.quick, args.docs)
    print(markdown(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
