"""Metastability on stochastic terrain (docs/metastability.md): MFPT against the slope SD for the
passive walker (mean 4 deg downhill) and for PD + toe-off (mean 0 deg), predicted by the chain on
the mesh (3-D, and with the previous slope kept) and measured by Monte Carlo walks on fresh
terrain, and for PD + toe-off against the foothold-height SD; the quasi-stationary distribution;
the distance-optimal and the MFPT-optimal policies.

    python -m cgopt_experiments.metastability [--quick] [--out runs/metastability] [--docs DIR]

Writes <out>/results.json and <out>/*.png; with --docs, also <docs>/figures/metastability_*.png
and <docs>/data/metastability/results.json.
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
from cgopt import plots

PAPER_RANGES = ([-0.85, -3.0, -0.1], [-0.15, -0.4, 5.1])

# The two walkers of the IJRR 2009 setting on random slopes, and PD + toe-off on random foothold
# heights (mean slope 0), each with the fixed point it starts from. SDs in deg (slopes) or cm.
WALKERS = {
    "passive": dict(
        control=cgopt.ControlParams.passive(),
        action=cgopt.Action(0.0, 0.0),
        terrain="slope",
        mean_deg=-4.0,
        guess=[-0.53, -1.14, 0.96],
        sds=[0.1, 0.15, 0.2, 0.3, 0.5, 1.0],
    ),
    "pd_toe_off": dict(
        control=cgopt.ControlParams(),
        action=cgopt.Action(math.radians(30), 2.0),
        terrain="slope",
        mean_deg=0.0,
        guess=[-0.49, -1.03, 0.65],
        sds=[1.0, 1.5, 2.0, 3.0, 4.0, 6.0],
    ),
    "pd_toe_off_steps": dict(
        control=cgopt.ControlParams(),
        action=cgopt.Action(math.radians(30), 2.0),
        terrain="step_height",
        mean_deg=0.0,
        guess=[-0.49, -1.03, 0.65],
        sds=[0.25, 0.5, 1.0, 2.0],
    ),
}


def sd_label(walker) -> str:
    return "slope SD [deg]" if walker["terrain"] == "slope" else "foothold height SD [cm]"


def mesh_spec(counts):
    lo, hi = PAPER_RANGES
    return cgopt.MeshSpec([1, *counts], [0.0, *lo], [1.0, *hi])


def fixed_point(walker, model):
    sim = cgopt.StepSimulator(model, walker["control"], cgopt.Terrain.slope(math.radians(walker["mean_deg"])))
    a = walker["action"]
    fp = cgopt.find_fixed_point(sim, walker["guess"], alpha_des=a.alpha_des, impulse=a.impulse)
    if fp is None:
        raise RuntimeError(f"no fixed point near {walker['guess']}")
    return [float(v) for v in fp.z]


def terrain_params(walker, sd, samples, history_nodes=1, seed=1):
    """Random slopes (sd in deg) or foothold heights (sd in cm)."""
    slope = walker["terrain"] == "slope"
    return cgopt.StochasticTerrainParams(
        model=walker["terrain"],
        mean_slope=math.radians(walker["mean_deg"]),
        slope_sd=math.radians(sd) if slope else 0.0,
        height_sd=0.0 if slope else sd / 100,
        samples=samples,
        history_nodes=history_nodes,
        seed=seed,
    )


def predict(walker, terrain, spec, z0, model):
    """The chain's MFPT of the fixed action at z0, and the analysis."""
    a = walker["action"]
    acts = cgopt.ActionSet([a.alpha_des], [a.impulse])
    st = cgopt.build_stochastic_transitions(model, walker["control"], terrain, spec, acts, threads=2)
    mdp = ms.stochastic_mdp(st)
    an = ms.analyse(ms.policy_chain(mdp, np.zeros(mdp.num_nodes, dtype=int)))
    mesh = cgopt.Mesh(cgopt.stochastic_mesh(spec, terrain.history_nodes))
    history = cgopt.history_coordinate(terrain, terrain.mean())
    return an.at(mesh, *z0, history=history), an


def monte_carlo(walker, terrain, z0, walks, max_steps, model, **kw):
    params = cgopt.StochasticWalkParams(walks=walks, max_steps=max_steps, threads=2, **kw)
    w = cgopt.run_stochastic_walks(
        model,
        walker["control"],
        terrain,
        cgopt.MeshCoords(0, *z0),
        walker["action"],
        params=params,
    )
    return ms.summarise_walks(w)


def sweep(name, walker, cfg, log):
    model = cfg["model"]
    z0 = fixed_point(walker, model)
    rows = []
    for sd in cfg["sds"](walker):
        row = {"walker": name, "terrain": walker["terrain"], "sd": sd}
        t = time.time()
        for label, counts, K, H in cfg["meshes"]:
            m, an = predict(walker, terrain_params(walker, sd, K, H), mesh_spec(counts), z0, model)
            row[f"mfpt_{label}"] = m
            row[f"lambda2_{label}"] = an.spectrum.lambda2
            row[f"mixing_{label}"] = an.spectrum.mixing_time
        mc = monte_carlo(walker, terrain_params(walker, sd, 16), z0, cfg["walks"], cfg["max_steps"], model)
        row.update(mc.as_dict())
        # The reseated walker lives far longer: capped (a censored mean is a lower bound).
        rs = monte_carlo(
            walker,
            terrain_params(walker, sd, 16),
            z0,
            cfg["walks"],
            cfg["reseat_max_steps"],
            model,
            reseat=True,
        )
        row.update(
            {
                "reseat_mean": rs.mean,
                "reseat_ci95": [rs.mean - rs.half_width, rs.mean + rs.half_width],
                "reseat_censored": rs.censored,
            }
        )
        row["seconds"] = time.time() - t
        log(json.dumps(row))
        rows.append(row)
    return {"fixed_point": z0, "rows": rows}


def policies(cfg, log):
    """Distance-optimal (gamma 0.99) and MFPT-optimal policies of PD + toe-off, 21 set points."""
    walker = WALKERS["pd_toe_off"]
    model = cfg["model"]
    z0 = fixed_point(walker, model)
    acts = cgopt.ActionSet.paper_default()
    out = []
    for label, counts, K, H in cfg["policy_meshes"]:
        terrain = terrain_params(walker, cfg["policy_sd"], K, H)
        spec = mesh_spec(counts)
        t = time.time()
        st = cgopt.build_stochastic_transitions(model, walker["control"], terrain, spec, acts, threads=2)
        build_s = time.time() - t
        mdp = ms.stochastic_mdp(st)
        mesh = cgopt.Mesh(cgopt.stochastic_mesh(spec, H))
        history = cgopt.history_coordinate(terrain, terrain.mean())
        dist = ms.solve_policy(mdp, "distance", gamma=0.99)
        steps = ms.solve_policy(mdp, "steps", gamma=1 - 1e-9, initial=dist.policy)
        for objective, sol in (("distance", dist), ("mfpt", steps)):
            an = ms.analyse(ms.policy_chain(mdp, sol.policy), gamma=1 - 1e-12)
            w = cgopt.run_stochastic_walks(
                model,
                walker["control"],
                terrain_params(walker, cfg["policy_sd"], K, H, seed=7),
                cgopt.MeshCoords(0, *z0),
                mesh=spec,
                actions=acts,
                policy=sol.policy.astype(np.int32).tolist(),
                params=cgopt.StochasticWalkParams(walks=cfg["walks"], max_steps=cfg["max_steps"], threads=2),
            )
            mc = ms.summarise_walks(w)
            row = {
                "mesh": label,
                "objective": objective,
                "sd": cfg["policy_sd"],
                "build_seconds": build_s,
                "mfpt_start": an.at(mesh, *z0, history=history),
                **an.as_dict(),
                **mc.as_dict(),
                "distance_per_step": float(np.sum(w["distance"]) / np.sum(w["steps_to_fall"])),
            }
            log(json.dumps(row))
            out.append(row)
            if objective == "distance" and label == cfg["policy_meshes"][0][0]:
                qsd_figure_data = (an.spectrum.qsd, spec, H)
    return out, qsd_figure_data


def figures(results, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results["sweeps"]), figsize=(5.5 * len(results["sweeps"]), 4.2))
    for ax, (name, data) in zip(axes, results["sweeps"].items()):
        rows = data["rows"]
        sd = [r["sd"] for r in rows]
        mean = np.array([r["mc_mean"] for r in rows])
        lo = mean - np.array([r["mc_ci95"][0] for r in rows])
        ax.errorbar(sd, mean, yerr=lo, fmt="ko", capsize=3, label="Monte Carlo, fresh terrain (95 %)")
        ax.plot(
            sd, [r["reseat_mean"] for r in rows], "k^", mfc="none", label="Monte Carlo, reseated (3-D model)"
        )
        for key, style in (("3d", "C0-"), ("3d_fine", "C0--"), ("history", "C3-")):
            if f"mfpt_{key}" in rows[0]:
                ax.plot(sd, [r[f"mfpt_{key}"] for r in rows], style, label=results["mesh_labels"][key])
        ax.set_yscale("log")
        ax.set_xlabel(sd_label(WALKERS[name]))
        ax.set_ylabel("mean steps to fall")
        ax.set_title(f"{name} ({WALKERS[name]['terrain']}, mean slope {WALKERS[name]['mean_deg']:g} deg)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "metastability_mfpt_sd.png", dpi=120)
    plt.close(fig)

    qsd, spec, H = results["_qsd"]
    fig = plots.plot_qsd(
        cgopt.stochastic_mesh(spec, H),
        qsd,
        title=f"quasi-stationary distribution, PD + toe-off, SD {results['policy_sd']:g} deg",
    )
    fig.savefig(out / "metastability_qsd.png", dpi=120)
    plt.close(fig)


def config(quick: bool) -> dict:
    if quick:
        return dict(
            sds=lambda w: w["sds"][2:4],
            meshes=[("3d", [15, 14, 14], 16, 1), ("history", [15, 14, 14], 8, 5)],
            walks=200,
            max_steps=5000,
            reseat_max_steps=2000,
            policy_meshes=[("3d", [15, 14, 14], 16, 1)],
            policy_sd=2.0,
        )
    return dict(
        sds=lambda w: w["sds"],
        meshes=[
            ("3d", [15, 14, 14], 16, 1),
            ("3d_fine", [29, 27, 27], 16, 1),
            ("history", [29, 27, 27], 8, 5),
        ],
        walks=1000,
        max_steps=20000,
        reseat_max_steps=2000,
        policy_meshes=[("3d", [15, 14, 14], 16, 1), ("history", [15, 14, 14], 8, 5)],
        policy_sd=2.0,
    )


def run(out: Path, quick: bool = False, docs: Path | None = None, model=None) -> dict:
    """The whole study into `out` (and `docs`, if given); `model`: the walker (paper defaults)."""
    out.mkdir(parents=True, exist_ok=True)
    cfg = config(quick)
    cfg["model"] = cgopt.ModelParams() if model is None else model

    def log(msg):
        print(msg, flush=True)

    results = {
        "quick": quick,
        "policy_sd": cfg["policy_sd"],
        "mesh_labels": {
            label: f"chain {'x'.join(map(str, counts))}{'' if H == 1 else f' x {H} history'}, K={K}"
            for label, counts, K, H in cfg["meshes"]
        },
        "sweeps": {},
    }
    for name, walker in WALKERS.items():
        results["sweeps"][name] = sweep(name, walker, cfg, log)
    results["policies"], results["_qsd"] = policies(cfg, log)
    figures(results, out)
    del results["_qsd"]
    (out / "results.json").write_text(json.dumps(results, indent=1))
    if docs is not None:
        (docs / "figures").mkdir(parents=True, exist_ok=True)
        (docs / "data" / "metastability").mkdir(parents=True, exist_ok=True)
        for f in ("metastability_mfpt_sd.png", "metastability_qsd.png"):
            shutil.copy(out / f, docs / "figures" / f)
        shutil.copy(out / "results.json", docs / "data" / "metastability" / "results.json")
    return results


def study(ctx, out: Path, quick: bool = False) -> list[dict]:
    """`cgopt-experiments metastability`: the study into <out>/metastability with the context's model."""
    results = run(out / "metastability", quick, model=ctx.model)
    return [row for sweep_ in results["sweeps"].values() for row in sweep_["rows"]] + results["policies"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("runs/metastability"))
    ap.add_argument("--docs", type=Path, default=None)
    args = ap.parse_args(argv)
    run(args.out, args.quick, args.docs)


if __name__ == "__main__":
    main()
