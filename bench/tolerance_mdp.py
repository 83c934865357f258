#!/usr/bin/env python3
"""What integrator accuracy the MDP needs: the transitions, values and policy of the
paper's MDP built at a sweep of Boost.Odeint tolerances, each against a build at --ref-rtol.

A step's error moves its next state by about that error, which moves the barycentric weights by
error / mesh spacing (spacings 0.05 m, 0.2 rad/s, 0.4 rad/s on the paper's mesh): far below the
interpolation's own error at any tolerance here. What a looser tolerance does change is the
outcome of rows near a boundary (scuff or strike, fall or not), which changes rewards and values
discontinuously. This measures both, on the problems the results are made of:

  flat    the paper's mesh on flat ground (X1m has 4 nodes: every X1m has the same rows), the
          default actions (21 alpha_des, toe-off 2), the default model and control
  rough   the rough preset at scale 0.25 (where the optimal policy walks; docs/results.md) on the
          scan's 35 x 15 x 14 x 14 mesh

Per tolerance: the rows whose outcome differs from the reference's, the largest reward and
successor-weight difference over rows both complete, and after modified policy iteration (gamma
0.99) the largest |J - J_ref| relative to J_ref's maximum, the nodes whose greedy action differs
among those the reference walks from, and the build's time (informative only: builds share the
machine).

  .venv/bin/python bench/tolerance_mdp.py            # both problems, 7 tolerances: ~5 min on 2 cores
  .venv/bin/python bench/tolerance_mdp.py --quick    # flat only, 3 tolerances, small mesh

Writes bench/results/tolerance_mdp.json (--quick: tolerance_mdp_quick.json).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import cgopt

HERE = Path(__file__).resolve().parent
RTOLS = (1e-4, 1e-5, 1e-6, 3e-7, 1e-7, 5e-8, 1e-8)


def problem(name: str, quick: bool):
    paper = cgopt.MeshSpec.paper()
    if name == "flat":
        counts = [4, 8, 8, 8] if quick else [4] + list(paper.count[1:])
        terrain = cgopt.Terrain.flat()
    elif name == "rough":
        counts = [35, 15, 14, 14]
        terrain = cgopt.terrain_preset("rough", 0.25).terrain
    else:
        raise SystemExit(f"tolerance_mdp: unknown problem {name!r}; allowed: flat, rough")
    mesh = cgopt.MeshSpec(counts, paper.min, [terrain.period] + list(paper.max[1:]))
    return cgopt.ModelParams(), cgopt.ControlParams(), terrain, mesh, cgopt.ActionSet.paper_default()


def build(prob, rtol: float, threads: int):
    model, control, terrain, mesh, actions = prob
    ip = cgopt.IntegratorParams(rtol=rtol, atol=rtol * 0.1)
    t0 = time.perf_counter()
    T = cgopt.build_transitions(model, control, terrain, mesh, actions, cgopt.SimulatorParams(ip), threads)
    seconds = time.perf_counter() - t0
    sol = cgopt.value_iteration(T, cgopt.SolverParams(threads=threads))
    return T, sol, seconds


def compare(T, sol, R, ref_sol) -> dict:
    out, ref_out = np.asarray(T.outcome), np.asarray(R.outcome)
    differ = out != ref_out
    both_ok = (out == 0) & (ref_out == 0)
    succ, ref_succ = np.asarray(T.successor), np.asarray(R.successor)
    same_cell = both_ok & np.all(succ == ref_succ, axis=2)
    w, ref_w = np.asarray(T.weight), np.asarray(R.weight)
    J, ref_J = np.asarray(sol.value), np.asarray(ref_sol.value)
    walking = ref_J > 0
    pol, ref_pol = np.asarray(sol.policy), np.asarray(ref_sol.policy)
    return {
        "rows": int(out.size),
        "outcome_differs": int(differ.sum()),
        "outcome_differs_fraction": float(differ.mean()),
        "reward_max_diff": float(np.max(np.abs(np.asarray(T.reward) - np.asarray(R.reward))[both_ok]))
        if both_ok.any()
        else None,
        "rows_in_another_simplex": int((both_ok & ~same_cell).sum()),
        "weight_max_diff_same_simplex": float(np.max(np.abs(w - ref_w)[same_cell]))
        if same_cell.any()
        else None,
        "J_max": float(J.max()),
        "J_max_ref": float(ref_J.max()),
        "J_max_abs_diff_relative": float(np.max(np.abs(J - ref_J)) / ref_J.max()),
        "J_mean_abs_diff_relative": float(np.mean(np.abs(J - ref_J)) / ref_J.max()),
        "walking_nodes": int((J > 0).sum()),
        "walking_nodes_ref": int(walking.sum()),
        "policy_differs_where_ref_walks": int((pol != ref_pol)[walking].sum()),
        "policy_differs_fraction": float((pol != ref_pol)[walking].mean()) if walking.any() else None,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--problems", default=None, help="flat,rough (quick: flat)")
    ap.add_argument("--ref-rtol", type=float, default=1e-11)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    names = (args.problems or ("flat" if args.quick else "flat,rough")).split(",")
    rtols = (1e-5, 1e-7, 5e-8) if args.quick else RTOLS
    results = {
        "command": " ".join(["bench/tolerance_mdp.py"] + (argv if argv is not None else sys.argv[1:])),
        "ref_rtol": args.ref_rtol,
        "default_rtol": cgopt.IntegratorParams().rtol,
        "problems": {},
    }
    for name in names:
        prob = problem(name, args.quick)
        print(f"== {name}: mesh {list(prob[3].count)}, reference rtol {args.ref_rtol:g}", flush=True)
        R, ref_sol, ref_s = build(prob, args.ref_rtol, args.threads)
        rows = []
        for rtol in rtols:
            T, sol, s = build(prob, rtol, args.threads)
            c = compare(T, sol, R, ref_sol) | {"rtol": rtol, "build_seconds": s}
            rows.append(c)
            print(
                f"  rtol {rtol:.0e}: outcomes differ {c['outcome_differs']} / {c['rows']} "
                f"({100 * c['outcome_differs_fraction']:.3f} %), reward {c['reward_max_diff']:.1e} m, "
                f"J {100 * c['J_max_abs_diff_relative']:.3f} % of J_max (mean {100 * c['J_mean_abs_diff_relative']:.4f} %), "
                f"policy differs at {c['policy_differs_where_ref_walks']} of {c['walking_nodes_ref']} walking nodes; "
                f"build {s:.1f} s",
                flush=True,
            )
        results["problems"][name] = {
            "mesh": list(prob[3].count),
            "reference_build_seconds": ref_s,
            "rows": rows,
        }
    path = args.json or HERE / "results" / (
        "tolerance_mdp_quick.json" if args.quick else "tolerance_mdp.json"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1) + "\n")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
