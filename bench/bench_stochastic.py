"""Benchmark of the stochastic-terrain pipeline: the transition build at the paper's
X2-X4 resolution (15 x 14 x 14 nodes) with K = 16 terrain samples and 21 actions, and the MFPT
solve of a policy's chain (the C++ first_passage.hpp: sparse LU for the per-state MFPT, inverse
iteration for lambda_2 and the quasi-stationary distribution, deflated power iteration for |lambda_3|). Target: each under 60 s on 2 cores.

    .venv/bin/python bench/bench_stochastic.py [--threads 2] [--reps 3] [--history-nodes 1]

Prints one line per measurement and a JSON summary (docs/metastability.md quotes it).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

import cgopt
from cgopt import metastability as ms


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--history-nodes", type=int, default=1)
    ap.add_argument("--quadrature", default="gauss_hermite")
    args = ap.parse_args(argv)
    spec = cgopt.MeshSpec.paper()  # X1m is replaced by the history dimension
    actions = cgopt.ActionSet.paper_default()  # 21 set points, toe-off 2 kg m/s
    terrain = cgopt.StochasticTerrainParams(
        model="slope",
        mean_slope=0.0,
        slope_sd=math.radians(2.0),
        samples=args.samples,
        quadrature=args.quadrature,
        history_nodes=args.history_nodes,
    )
    builds, solves, policies = [], [], []
    for rep in range(args.reps):
        t = time.perf_counter()
        st = cgopt.build_stochastic_transitions(
            cgopt.ModelParams(), cgopt.ControlParams(), terrain, spec, actions, threads=args.threads
        )
        builds.append(time.perf_counter() - t)
        steps = st.samples.num_rows
        print(
            f"build {rep}: {builds[-1]:.2f} s, {st.samples.num_nodes} nodes x {actions.size} actions x "
            f"{args.samples} samples = {steps} steps ({steps / builds[-1]:.0f} steps/s)",
            flush=True,
        )
        t = time.perf_counter()
        mdp = ms.stochastic_mdp(st)
        merge = time.perf_counter() - t
        t = time.perf_counter()
        solution = ms.solve_policy(mdp, "distance", gamma=0.99)
        policies.append(time.perf_counter() - t)
        policy = solution.policy
        t = time.perf_counter()
        analysis = ms.analyse(ms.policy_chain(mdp, policy), gamma=1 - 1e-12)
        solves.append(time.perf_counter() - t)
        print(
            f"merge {merge:.2f} s ({mdp.P.nnz} nonzeros); distance-optimal policy {policies[-1]:.2f} s "
            f"({solution.iterations} policy iterations); MFPT solve {solves[-1]:.3f} s: "
            f"lambda2 {analysis.spectrum.lambda2:.6f}, MFPT {analysis.spectrum.mfpt:.1f}",
            flush=True,
        )
    summary = {
        "nodes": st.samples.num_nodes,
        "actions": actions.size,
        "samples": args.samples,
        "threads": args.threads,
        "build_seconds_best": min(builds),
        "build_seconds_median": float(np.median(builds)),
        "mfpt_solve_seconds_best": min(solves),
        "mfpt_solve_seconds_median": float(np.median(solves)),
        "policy_solve_seconds_best": min(policies),
        "target_seconds": 60,
        "meets_target": max(builds) < 60 and max(solves) < 60,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
