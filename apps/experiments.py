#!/usr/bin/env python3
"""The experiments of Byl & Tedrake 2008 (ICRA), Sections III and IV, on this project's model.

    python apps/experiments.py strategies     [--quick] [--out DIR] [--mesh N1xN2xN3xN4]
    python apps/experiments.py one_step       [--quick] [--out DIR] [--mesh ...]
    python apps/experiments.py rough_limits   [--quick] [--out DIR] [--rough-scales 1 0.25]
    python apps/experiments.py interpolation  [--quick] [--out DIR] [--mesh ...] [--starts 200]
    python apps/experiments.py scan           [--quick] [--out DIR] [--mesh 35x15x14x14] [--iterations 3]
                                              [--scan-strategies pd_toe pd_only] [--scan-terrains rough ...]
    python apps/experiments.py gaits          [--quick] [--out DIR]   (flat-ground period-one gaits)
    python apps/experiments.py airborne       [--quick] [--out DIR]   (mesh states a toe-off lifts)
    python apps/experiments.py ledger         [--quick] [--out DIR] [--mesh ...] [--one-step-scales ...]
    python apps/experiments.py all            [--quick] [--out DIR]
    every subcommand: [--toe-extension at_vertical|when_clear] [--toe-off sequential|simultaneous|unchecked]

Meshes: strategies, one_step and interpolation default to 70x15x14x14 (the paper's table with half
its X1m nodes, 10 cm apart; --mesh 140x15x14x14 is the paper's); flat ground always uses 4 X1m
nodes (X1m is irrelevant there). rough_limits compares meshes (70x15x14x14, finer velocities
70x15x21x21, finer X2m 70x22x14x14, the paper's), gamma 0.99 / 0.999, and two larger action sets
(the impulse chosen per step in 0..2, or in 2, 3, 4 kg m/s). The scan defaults to 35x15x14x14.

Each subcommand writes <out>/<experiment>/results.csv and results.md (one row per case) and its
figures (PNG; the strategies experiment also writes one GIF of its best trial). Transitions are
cached in <out>/cache/<sha1 of transitions_identity>.trn and reused when the identity matches, so a
rerun only re-solves and re-simulates. --quick runs a small-mesh smoke version (about a minute).

Python orchestrates and draws; every number comes from the cgopt core (build_transitions,
value_iteration, walking_set, run_trial, trial_metrics, terrain_stats). The model is never changed
here: the strategies are the paper's three low-level controllers with the paper's gains.

Conventions (see docs/results.md):
- The start of every policy trial is a mesh node of largest value (the first of the `--starts-top`
  highest-value nodes that walks longest is reported as "best of k"; "argmax" is the single best
  node).
- "walks" means a trial reached the full duration without a fall.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import cgopt

PAPER_MESH = (140, 15, 14, 14)
DEFAULT_MESH = (70, 15, 14, 14)  # the paper's, with half the X1m nodes (10 cm apart): fits the time budget
QUICK_MESH = (35, 10, 10, 10)


def counts_for(tname: str, counts):
    """On flat ground X1m is irrelevant (every X1m node has the same transitions), so 4 nodes do."""
    return (4,) + tuple(counts[1:]) if tname == "flat" else tuple(counts)

# ---------------------------------------------------------------------------------------------
# Strategies and terrains


def paper_alphas() -> list[float]:
    return list(cgopt.ActionSet.paper_default().alpha_des)


def strategy(name: str):
    """(ControlParams, ActionSet) of a low-level strategy (paper, Section II-D)."""
    if name == "pd_only":
        return cgopt.ControlParams(100.0, 10.0), cgopt.ActionSet(paper_alphas(), [0.0])
    if name == "pd_only_wide":  # PD only with smaller set points too: 21 alpha_des 5..45 deg
        return cgopt.ControlParams(100.0, 10.0), cgopt.ActionSet(list(np.radians(np.linspace(5, 45, 21))), [0.0])
    if name == "toe_only":  # no torque: alpha_des is irrelevant, one constant impulse
        return cgopt.ControlParams.passive(), cgopt.ActionSet([math.radians(30.0)], [2.0])
    if name == "toe_only_grid":  # the paper's first setting: 21 impulses 0..2
        return cgopt.ControlParams.passive(), cgopt.ActionSet([math.radians(30.0)],
                                                              list(np.linspace(0.0, 2.0, 21)))
    if name == "pd_toe":
        return cgopt.ControlParams(), cgopt.ActionSet.paper_default()
    if name == "pd_toe_p_grid":  # ours: both of the paper's control choices at once, P chosen per step
        return cgopt.ControlParams(), cgopt.ActionSet(paper_alphas(), [0.0, 0.5, 1.0, 1.5, 2.0])
    if name == "pd_toe_strong":  # ours: impulses beyond the paper's 2 kg m/s
        return cgopt.ControlParams(), cgopt.ActionSet(paper_alphas(), [2.0, 3.0, 4.0])
    raise ValueError(f"unknown strategy {name!r}")


STRATEGY_LABEL = {
    "pd_only": "PD only (21 alpha_des, P = 0)",
    "pd_only_wide": "PD only (21 alpha_des 5..45 deg, P = 0)",
    "toe_only": "toe-off only (P = 2)",
    "toe_only_grid": "toe-off only (21 P in 0..2)",
    "pd_toe": "PD + toe-off (21 alpha_des, P = 2)",
    "pd_toe_p_grid": "PD + toe-off (21 alpha_des x P in 0, 0.5, .., 2)",
    "pd_toe_strong": "PD + toe-off (21 alpha_des x P in 2, 3, 4)",
}


def terrain_of(name: str, scale: float = 1.0):
    """A preset (the paper's terrains, fixed by their statistics), 'flat', or 'family:<name>'."""
    if name == "flat":
        return cgopt.Terrain.flat(7.0)
    if name.startswith("family:"):
        return cgopt.make_terrain(name.split(":", 1)[1], seed=1, scale=scale)
    return cgopt.terrain_preset(name, scale).terrain


def terrain_statistics(name: str, scale: float = 1.0) -> dict:
    """SD, max-to-min (detrended, over the part the paper's numbers describe) and gaps."""
    if name == "flat":
        return {"sd_cm": 0.0, "max_to_min_cm": 0.0, "gap_mean_cm": 0.0, "gap_max_cm": 0.0, "grade_deg": 0.0}
    if name.startswith("family:"):
        s = cgopt.terrain_stats(terrain_of(name, scale))
    else:
        s = cgopt.terrain_preset(name, scale).measured()
    return {"sd_cm": 100 * s.detrended.sd, "max_to_min_cm": 100 * s.detrended.max_to_min,
            "gap_mean_cm": 100 * s.gap_mean if s.gap_count else 0.0,
            "gap_max_cm": 100 * s.gap_max if s.gap_count else 0.0, "grade_deg": s.net_slope_deg}


def parse_mesh(text: str) -> tuple[int, int, int, int]:
    parts = tuple(int(p) for p in text.lower().split("x"))
    if len(parts) != 4 or min(parts) < 2:
        raise argparse.ArgumentTypeError(f"--mesh wants N1xN2xN3xN4 (each >= 2), got {text!r}")
    return parts


def mesh_spec(counts) -> "cgopt.MeshSpec":
    p = cgopt.MeshSpec.paper()
    return cgopt.MeshSpec(list(counts), p.min, p.max)


def failure_name(code: int) -> str:
    if code == cgopt.LEFT_MESH:
        return "left_mesh"
    if code == cgopt.INVALID_NODE:
        return "invalid_node"
    return cgopt.STEP_FAILURES[code]


# ---------------------------------------------------------------------------------------------
# Pipeline pieces with a transitions cache


@dataclass
class Solved:
    terrain: object
    control: object
    actions: object
    spec: object
    T: object
    sol: object
    table: object
    sim: object
    gamma: float
    build_seconds: float = 0.0
    cached: bool = False

    @property
    def model(self):
        return self.sim.model


# The model conventions every experiment of this run uses (--toe-extension, --toe-off).
MODEL_OPTIONS = {"toe_extension": cgopt.ModelParams().toe_extension, "toe_off": cgopt.ModelParams().toe_off}


def model_params():
    """The paper's walker with this run's contact conventions."""
    return cgopt.ModelParams(**MODEL_OPTIONS)


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def transitions(model, control, terrain, spec, actions, cache_dir: Path | None, threads: int = 0):
    simp = cgopt.SimulatorParams()
    ident = cgopt.transitions_identity(model, control, terrain, simp, spec, actions)
    path = None
    if cache_dir is not None:
        cache_dir.mkdir(parents=True, exist_ok=True)
        path = cache_dir / (hashlib.sha1(ident.encode()).hexdigest()[:20] + ".trn")
        if path.exists():
            try:
                return cgopt.Transitions.load(str(path), ident), 0.0, True
            except Exception as e:  # a stale or broken file is rebuilt, never used
                log(f"cache {path.name} not used: {e}")
    t0 = time.time()
    T = cgopt.build_transitions(model, control, terrain, spec, actions, simulator=simp, threads=threads)
    dt = time.time() - t0
    if path is not None:
        T.save(str(path))
    return T, dt, False


def solve(terrain, control, actions, counts, cache_dir, gamma=0.99, T=None) -> Solved:
    model = model_params()
    spec = mesh_spec(counts)
    build_s, cached = 0.0, True
    if T is None:
        T, build_s, cached = transitions(model, control, terrain, spec, actions, cache_dir)
    sol = cgopt.value_iteration(T, cgopt.SolverParams(gamma=gamma, tol=1e-6))
    table = cgopt.PolicyTable(spec, actions, list(sol.policy), list(sol.value), gamma)
    sim = cgopt.StepSimulator(model, control, terrain)
    return Solved(terrain, control, actions, spec, T, sol, table, sim, gamma, build_s, cached)


def top_nodes(sol, k: int) -> np.ndarray:
    v = np.asarray(sol.value)
    k = min(k, v.size)
    idx = np.argpartition(-v, k - 1)[:k]
    return idx[np.argsort(-v[idx])]


def start_state(s: Solved, node: int):
    c = cgopt.Mesh(s.spec).node_coords(np.array([node], dtype=np.int64))[0]
    return cgopt.WalkerState.from_mesh(s.model, s.terrain, *[float(v) for v in c])


def controller(s: Solved, kind: str):
    if kind in ("barycentric", "barycentric_raw", "nearest"):
        return cgopt.policy_controller(s.model, s.terrain, s.table, kind)
    if kind == "lookahead":
        return cgopt.value_lookahead_controller(s.sim, s.table)
    raise ValueError(kind)


def trial_summary(trial, terrain) -> dict:
    m = cgopt.trial_metrics(trial, terrain)
    return {"time_s": m.time, "steps": m.steps, "distance_m": m.distance, "failure": m.failure,
            "step_height_sd_cm": 100 * m.step_height_sd, "step_length_mean_cm": 100 * m.step_length_mean,
            "alpha_sd_deg": math.degrees(m.alpha_sd), "alpha_des_sd_deg": math.degrees(m.alpha_des_sd),
            "alpha_des_mean_deg": math.degrees(m.alpha_des_mean)}


def best_trial(s: Solved, kind: str, duration: float, k: int, record=False):
    """Trial from the argmax node and the best of the k highest-value nodes (longest time)."""
    ctl = controller(s, kind)
    nodes = top_nodes(s.sol, k)
    best, first = None, None
    for n in nodes:
        tr = cgopt.run_trial(s.sim, start_state(s, int(n)), ctl, cgopt.TrialParams(duration=duration))
        if first is None:
            first = tr
        if best is None or (tr.time, tr.distance) > (best[1].time, best[1].distance):
            best = (int(n), tr)
        if not tr.fell:
            break
    if record:  # re-run the best with its trajectory
        tr = cgopt.run_trial(s.sim, start_state(s, best[0]), ctl,
                             cgopt.TrialParams(duration=duration, record_trajectory=True))
        best = (best[0], tr)
    return first, best


def outcome_breakdown(T, nodes_mask=None) -> dict:
    """Fractions of the (node, action) rows by outcome, over valid nodes (or the masked ones)."""
    out = np.asarray(T.outcome)
    mask = out[:, 0] != cgopt.INVALID_NODE
    if nodes_mask is not None:
        mask &= np.asarray(nodes_mask, dtype=bool)
    rows = out[mask]
    if rows.size == 0:
        return {}
    codes, counts = np.unique(rows.ravel(), return_counts=True)
    total = counts.sum()
    return {failure_name(int(c)): float(n) / total for c, n in zip(codes, counts)}


def fmt_breakdown(b: dict, top: int = 4) -> str:
    items = sorted(b.items(), key=lambda kv: -kv[1])[:top]
    return ", ".join(f"{k} {100 * v:.0f}%" for k, v in items)


# ---------------------------------------------------------------------------------------------
# Tables


def write_table(folder: Path, rows: list[dict], title: str, notes: str = "") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    if not rows:
        return
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})

    def cell(v):
        if isinstance(v, float):
            return "nan" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)

    lines = [f"# {title}", "",
             f"Model: toe_extension = {MODEL_OPTIONS['toe_extension']}, toe_off = {MODEL_OPTIONS['toe_off']}.", ""]
    if notes:
        lines += [notes, ""]
    lines += ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(cell(r.get(k, "")) for k in keys) + " |")
    (folder / "results.md").write_text("\n".join(lines) + "\n")


def savefig(fig, path: Path, dpi: int = 80) -> None:
    fig.savefig(path, dpi=dpi)


# ---------------------------------------------------------------------------------------------
# Experiment 1: the three low-level strategies on the paper's terrains


STRATEGY_CASES = [  # in order of priority (the paper's headline result first); pd_only_wide is ours
    ("pd_toe", ["rough", "flat", "flat_gaps", "piecewise_gaps", "downhill", "mild_bumps"]),
    ("toe_only", ["flat", "mild_bumps", "flat_gaps", "piecewise_gaps", "downhill", "rough"]),
    ("pd_only", ["flat_gaps", "piecewise_gaps", "downhill", "flat", "mild_bumps", "rough"]),
    ("toe_only_grid", ["flat", "mild_bumps"]),
    ("pd_only_wide", ["flat", "flat_gaps", "piecewise_gaps"]),
]

PAPER_CLAIM = {
    ("pd_toe", "rough"): "walks 60 s (SD 4.7 cm, max-to-min 19.1 cm)",
    ("pd_only", "flat_gaps"): "negotiated (gaps 11 cm mean, 18 max)",
    ("pd_only", "piecewise_gaps"): "negotiated (SD 1.07 cm, gaps 8/10 cm)",
    ("pd_only", "downhill"): "negotiated (4 deg, SD 1.26 cm)",
    ("pd_only_wide", "flat_gaps"): "negotiated (gaps 11 cm mean, 18 max)",
    ("pd_only_wide", "piecewise_gaps"): "negotiated (SD 1.07 cm, gaps 8/10 cm)",
    ("toe_only", "mild_bumps"): "trips within a few steps",
    ("toe_only_grid", "mild_bumps"): "quickly falls even with P chosen",
    ("toe_only", "flat"): "fragile but steady limit cycle",
}


def run_strategies(args) -> list[dict]:
    out = args.out / "strategies"
    out.mkdir(parents=True, exist_ok=True)
    counts = args.mesh or (QUICK_MESH if args.quick else DEFAULT_MESH)
    duration = 20.0 if args.quick else 60.0
    cases = [c for c in STRATEGY_CASES if not args.strategies or c[0] in args.strategies]
    if args.quick:
        cases = [("pd_toe", ["flat", "rough"]), ("toe_only", ["flat", "mild_bumps"]), ("pd_only", ["flat_gaps"])]
    rows, best_overall = [], None
    for strat, terrains in cases:
        control, actions = strategy(strat)
        for tname in terrains:
            terrain = terrain_of(tname)
            s = solve(terrain, control, actions, counts_for(tname, counts), args.cache)
            ws = np.asarray(cgopt.walking_set(s.T, list(s.sol.policy)))
            st = terrain_statistics(tname)
            row = {"strategy": strat, "terrain": tname, "mesh": "x".join(map(str, counts_for(tname, counts))),
                   "terrain_sd_cm": st["sd_cm"], "terrain_max_to_min_cm": st["max_to_min_cm"],
                   "J_max_m": float(np.max(s.sol.value)), "walking_nodes": int(ws.sum()),
                   "build_s": s.build_seconds}
            for kind in ("barycentric", "lookahead"):
                first, (node, best) = best_trial(s, kind, duration, args.starts_top,
                                                 record=(kind == "lookahead"))
                row[f"{kind}_argmax_time_s"] = first.time
                b = trial_summary(best, terrain)
                row[f"{kind}_best_time_s"] = b["time_s"]
                row[f"{kind}_best_steps"] = b["steps"]
                row[f"{kind}_failure"] = b["failure"]
                if kind == "lookahead":
                    row["step_height_sd_cm"] = b["step_height_sd_cm"]
                    row["alpha_sd_deg"] = b["alpha_sd_deg"]
                    fig = cgopt.plot_footholds(terrain, best, title=f"{STRATEGY_LABEL[strat]} on {tname}: "
                                               f"{b['steps']} steps, {b['time_s']:.1f} s, {b['failure']}")
                    savefig(fig, out / f"footholds_{strat}_{tname}.png")
                    if strat == "toe_only" or (strat == "pd_toe" and tname in ("flat", "rough")):
                        fig = cgopt.plot_dynamic_states(best, t_range=(0.0, min(best.time, 10.0)),
                                                        show_set_point=strat.startswith("pd"))
                        savefig(fig, out / f"states_{strat}_{tname}.png")
                    score = (b["time_s"] >= duration - 1e-9, tname != "flat", b["distance_m"])
                    if strat == "pd_toe" and (best_overall is None or score > best_overall[0]):
                        best_overall = (score, terrain, best, f"{strat}_{tname}")
            row["outcomes_all_rows"] = fmt_breakdown(outcome_breakdown(s.T))
            out_codes = np.asarray(s.T.outcome)
            viable = (out_codes == 0).any(axis=1)
            row["valid_nodes"] = int((out_codes[:, 0] != cgopt.INVALID_NODE).sum())
            row["viable_nodes"] = int(viable.sum())
            row["outcomes_viable_rows"] = fmt_breakdown(outcome_breakdown(s.T, viable))
            row["paper"] = PAPER_CLAIM.get((strat, tname), "")
            rows.append(row)
            log(f"strategies {strat} {tname}: J_max {row['J_max_m']:.2f} m, bary {row['barycentric_best_time_s']:.1f} s "
                f"({row['barycentric_failure']}), lookahead {row['lookahead_best_time_s']:.1f} s ({row['lookahead_failure']})")
            if strat == "pd_toe" and tname in ("rough", "flat_gaps"):
                fixed = {}
                c = cgopt.Mesh(s.spec).node_coords(np.array([int(top_nodes(s.sol, 1)[0])], dtype=np.int64))[0]
                fixed = {2: float(c[2]), 3: float(c[3])}
                savefig(cgopt.plot_value_slice(s.spec, s.sol.value, dims=(0, 1), fixed=fixed, terrain=terrain),
                        out / f"value_slice_{strat}_{tname}.png")
                savefig(cgopt.plot_policy_slice(s.spec, s.sol.policy, s.actions, dims=(0, 1), fixed=fixed,
                                                values=s.sol.value, terrain=terrain),
                        out / f"policy_slice_{strat}_{tname}.png")
            write_table(out, rows, "Low-level strategies on the paper's terrains",
                        _strategies_notes(counts, duration, args.starts_top))
    if best_overall is not None and not args.no_gif:
        _, terrain, tr, label = best_overall
        cgopt.animate_walker(model_params(), terrain, tr, str(out / f"walker_{label}.gif"),
                             fps=10, max_frames=80 if not args.quick else 30, dpi=50, size=(4.5, 2.8))
    return rows


def _strategies_notes(counts, duration, k):
    return (f"Mesh {'x'.join(map(str, counts))}, gamma 0.99, trials of {duration:g} s. "
            f"`*_argmax_time_s`: from the node of largest value; `*_best_*`: the best of the {k} "
            "highest-value nodes. lookahead = value_lookahead_controller. Outcomes: fractions of "
            "(node, action) rows over valid nodes (a node is invalid when no heel strike can produce it), "
            "and over viable nodes (some action completes a step).")


# ---------------------------------------------------------------------------------------------
# Experiment 2: the one-step planner against the optimal policy


def flat_cycle_coords(nominal_deg: float = 30.0, steps: int = 30):
    """(X2m, X3m, X4m) of the flat-ground PD + toe-off gait the one-step planner settles into
    (30 deg: this model's gait, docs/model.md), after `steps` steps from the default start."""
    model, control = model_params(), cgopt.ControlParams()
    flat = cgopt.Terrain.flat(7.0)
    sim = cgopt.StepSimulator(model, control, flat)
    s0 = cgopt.WalkerState.from_mesh(model, flat, 0.0, -0.4916, -1.0293, 0.6516)
    planner = cgopt.one_step_planner(sim, cgopt.paper_one_step_sequence(nominal_deg, 15, 1), 2.0)
    tr = cgopt.run_trial(sim, s0, planner, cgopt.TrialParams(duration=1e9, max_steps=steps))
    c = tr.steps[-1].outcome.next.to_mesh(model, flat)
    return c.x2, c.dtheta1, c.dtheta2


def run_one_step(args) -> list[dict]:
    """The one-step planner (paper Section II-E) beside the optimal policy on the rough preset.

    Two kinds of start: (a) the mesh node of largest value (the optimal policy's best start), and
    (b) "cycle" starts: the flat-ground gait's post-collision state (flat_cycle_coords) put down at
    14 places along the terrain (every 0.5 m), like the paper's walker that first reached a limit
    cycle; every controller walks from each, and the table gives the median and the best trial.
    """
    out = args.out / "one_step"
    out.mkdir(parents=True, exist_ok=True)
    counts = args.mesh or (QUICK_MESH if args.quick else DEFAULT_MESH)
    duration = 20.0 if args.quick else 60.0
    scales = [1.0] if args.quick else args.one_step_scales
    n_places = 4 if args.quick else 14
    control, actions = strategy("pd_toe")
    cyc = flat_cycle_coords()
    rows = []
    for scale in scales:
        terrain = terrain_of("rough", scale)
        s = solve(terrain, control, actions, counts, args.cache)
        s999 = solve(terrain, control, actions, counts, args.cache, gamma=0.999, T=s.T)
        st = terrain_statistics("rough", scale)
        planners = {
            "optimal_barycentric": controller(s, "barycentric"),
            "optimal_lookahead": controller(s, "lookahead"),
            "optimal_lookahead_gamma0.999": controller(s999, "lookahead"),
            "one_step_28": cgopt.one_step_planner(s.sim, cgopt.paper_one_step_sequence(28, 15, 1), 2.0),
            "one_step_30": cgopt.one_step_planner(s.sim, cgopt.paper_one_step_sequence(30, 15, 1), 2.0),
        }
        if not args.quick:
            planners["n_step_2"] = cgopt.n_step_planner(s.sim, actions, 2)
        argmax_start = start_state(s, int(top_nodes(s.sol, 1)[0]))
        cycle_starts = [cgopt.WalkerState.from_mesh(s.model, terrain, float(x1), *cyc)
                        for x1 in np.arange(n_places) * terrain.period / n_places]
        best_trials = {}
        for name, ctl in planners.items():
            for start_kind, starts in (("argmax", [argmax_start]), ("cycle", cycle_starts)):
                trials = [cgopt.run_trial(s.sim, s0, ctl, cgopt.TrialParams(duration=duration)) for s0 in starts]
                k = int(np.argmax([t.time + 1e-6 * t.distance for t in trials]))
                best = cgopt.run_trial(s.sim, starts[k], ctl,
                                       cgopt.TrialParams(duration=duration, record_trajectory=True))
                r = {"terrain": "rough", "scale": scale, "terrain_sd_cm": st["sd_cm"],
                     "terrain_max_to_min_cm": st["max_to_min_cm"], "controller": name, "start": start_kind,
                     "starts": len(starts), "walked_full": sum(not t.fell for t in trials),
                     "median_time_s": float(np.median([t.time for t in trials]))}
                r.update({("best_" + k2 if k2 in ("time_s", "steps", "failure") else k2): v
                          for k2, v in trial_summary(best, terrain).items()})
                rows.append(r)
                log(f"one_step rough x{scale}: {name} [{start_kind}] best {r['best_time_s']:.1f} s, "
                    f"median {r['median_time_s']:.1f} s, full {r['walked_full']}/{len(starts)}")
                if start_kind == "cycle" or name.startswith("optimal"):
                    prev = best_trials.get(name)
                    if prev is None or best.time > prev.time:
                        best_trials[name] = best
        for name, tr in best_trials.items():
            m = trial_summary(tr, terrain)
            savefig(cgopt.plot_footholds(terrain, tr, title=f"rough x{scale:g}, {name}: {m['steps']} steps, "
                                         f"{m['time_s']:.1f} s"), out / f"footholds_rough{scale:g}_{name}.png")
            if name in ("optimal_lookahead", "one_step_30", "one_step_28"):
                savefig(cgopt.plot_dynamic_states(tr, t_range=(0.0, min(tr.time, 10.0))),
                        out / f"states_rough{scale:g}_{name}.png")
        write_table(out, rows, "One-step planner vs the optimal policy on the rough terrain",
                    f"PD + toe-off, mesh {'x'.join(map(str, counts))}, gamma 0.99 (and 0.999), {duration:g} s. "
                    "start argmax: the node of largest value; start cycle: the flat-ground 30 deg gait's "
                    f"post-collision state put down at {n_places} places along the terrain (median and best "
                    "over them; the best trial's metrics). Paper: optimal SD 3.3 cm / alpha 5.9 deg; "
                    "one-step 5.0 cm / 8.8 deg, both > 60 s at SD 4.7 cm.")
    return rows


# ---------------------------------------------------------------------------------------------
# Experiment 3: interpolation study on the gaps


def gap_study(s: Solved, kind: str, starts, duration: float) -> dict:
    """Trials of one controller from each start node: how many end with a foot in a gap.

    A trial ends at its first fall, so `landed_in_gap` counts trials (= gap landings). For each
    such trial the stance-toe x of the failed step and its swing toe's x at the strike (from the
    pre-strike state `outcome.end`) are kept; the latter lies in a gap.
    """
    ctl = controller(s, kind)
    fails, times, steps, toe_x = {}, [], 0, []
    for n in starts:
        tr = cgopt.run_trial(s.sim, start_state(s, int(n)), ctl, cgopt.TrialParams(duration=duration))
        fails[tr.failure] = fails.get(tr.failure, 0) + 1
        times.append(tr.time)
        steps += tr.successful_steps
        if tr.failure == "landed_in_gap":
            end = tr.steps[-1].outcome.end
            leg = s.model.a + s.model.b
            toe_x.append(end.x + leg * (math.cos(end.theta1) + math.cos(end.theta1 + end.theta2)))
    return {"starts": len(starts), "failures": fails, "landed_in_gap": fails.get("landed_in_gap", 0),
            "walked_full": fails.get("none", 0), "median_time_s": float(np.median(times)) if times else float("nan"),
            "steps_total": steps, "gap_toe_x": toe_x}


def run_interpolation(args) -> list[dict]:
    out = args.out / "interpolation"
    out.mkdir(parents=True, exist_ok=True)
    counts = args.mesh or (QUICK_MESH if args.quick else DEFAULT_MESH)
    duration = 10.0 if args.quick else 30.0
    n_starts = args.starts or (20 if args.quick else 200)
    rng = np.random.default_rng(1)
    rows = []
    strategies = ["pd_toe"] if args.quick else ["pd_only", "pd_toe"]
    for strat in strategies:
        control, actions = strategy(strat)
        terrain = terrain_of("flat_gaps")
        s = solve(terrain, control, actions, counts, args.cache)
        ws = np.flatnonzero(np.asarray(cgopt.walking_set(s.T, list(s.sol.policy))))
        pool = ws if ws.size else top_nodes(s.sol, 1000)
        starts = rng.choice(pool, size=min(n_starts, pool.size), replace=False)
        for kind in ("barycentric", "barycentric_raw", "nearest", "lookahead"):
            g = gap_study(s, kind, starts, duration)
            r = {"strategy": strat, "controller": kind, "starts": g["starts"],
                 "start_pool": "walking set" if ws.size else "top-value nodes",
                 "landed_in_gap": g["landed_in_gap"],
                 "landed_in_gap_pct": 100.0 * g["landed_in_gap"] / max(g["starts"], 1),
                 "walked_full": g["walked_full"], "median_time_s": g["median_time_s"],
                 "steps_total": g["steps_total"],
                 "gap_landings_per_1000_steps": 1000.0 * g["landed_in_gap"] / max(g["steps_total"], 1),
                 "other_failures": ", ".join(f"{k} {v}" for k, v in sorted(g["failures"].items())
                                             if k not in ("none", "landed_in_gap"))}
            rows.append(r)
            log(f"interpolation {strat} {kind}: gap {r['landed_in_gap']}/{r['starts']}, full {r['walked_full']}")
        write_table(out, rows, "Interpolation study on flat_gaps",
                    f"Mesh {'x'.join(map(str, counts))}, gamma 0.99; starts drawn (seed 1) from the "
                    f"walking set of the policy; trials of {duration:g} s; a trial ends at its first fall.")
    return rows


# ---------------------------------------------------------------------------------------------
# Experiment 2b: what limits walking on the rough terrain (the model is never changed)


def last_step_context(trial, terrain) -> dict:
    """Where the trial fell: the failed step's start foothold and the height change of its last
    completed step (+ uphill)."""
    if not trial.fell or not trial.steps:
        return {}
    x = [st.outcome.start.x for st in trial.steps]
    r = {"fall_x_mod_period": float(terrain.wrap(x[-1]))}
    if len(x) >= 2:
        r["last_step_rise_cm"] = 100 * float(terrain.height(x[-1]) - terrain.height(x[-2]))
    return r


def dead_end_mass(T, viable) -> float:
    """Over the successful rows of viable nodes: the mean interpolation weight on successor nodes
    from which no action completes a step [%]. High = steps succeed but lead nowhere."""
    succ = np.asarray(T.successor)[viable]
    w = np.asarray(T.weight)[viable]
    ok = np.asarray(T.outcome)[viable] == 0
    s, w = succ[ok], w[ok]
    valid = s >= 0
    dead = np.zeros_like(w)
    dead[valid] = (~np.asarray(viable)[s[valid]]).astype(float)
    return float(100.0 * (w * dead).sum(axis=1).mean()) if len(w) else float("nan")


def run_rough_limits(args) -> list[dict]:
    out = args.out / "rough_limits"
    out.mkdir(parents=True, exist_ok=True)
    duration = 20.0 if args.quick else 60.0
    if args.quick:
        variants = [("coarse", (20, 8, 8, 8), 0.99), ("coarse", (20, 8, 8, 8), 0.999)]
    else:
        default = (70, 15, 14, 14)
        variants = [("default", default, 0.99), ("default", default, 0.999),
                    ("finer velocities", (70, 15, 21, 21), 0.99), ("finer velocities", (70, 15, 21, 21), 0.999),
                    ("finer X2m", (70, 22, 14, 14), 0.99), ("paper", PAPER_MESH, 0.99), ("paper", PAPER_MESH, 0.999),
                    ("P chosen in 0..2", default, 0.99, "pd_toe_p_grid"),
                    ("P in 2, 3, 4", default, 0.99, "pd_toe_strong")]
        if args.mesh:
            variants = [("given", tuple(args.mesh), 0.99), ("given", tuple(args.mesh), 0.999)]
    rows = []
    for scale in ([1.0] if args.quick else args.rough_scales):
        terrain = terrain_of("rough", scale)
        for label, counts, gamma, *strat in variants:
            control, actions = strategy(strat[0] if strat else "pd_toe")
            s = solve(terrain, control, actions, counts, args.cache, gamma=gamma)
            codes = np.asarray(s.T.outcome)
            viable = (codes == 0).any(axis=1)
            r = {"scale": scale, "variant": label, "mesh": "x".join(map(str, counts)), "gamma": gamma,
                 "actions": actions.size,
                 "J_max_m": float(np.max(s.sol.value)),
                 "walking_nodes": int(np.asarray(cgopt.walking_set(s.T, list(s.sol.policy))).sum()),
                 "viable_nodes": int(viable.sum()),
                 "valid_nodes": int((codes[:, 0] != cgopt.INVALID_NODE).sum())}
            for kind in ("barycentric", "lookahead"):
                _, (_, tr) = best_trial(s, kind, duration, args.starts_top)
                r[f"{kind}_time_s"] = tr.time
                r[f"{kind}_steps"] = tr.successful_steps
                r[f"{kind}_failure"] = tr.failure
                if kind == "lookahead":
                    r.update(last_step_context(tr, terrain))
            r["outcomes_all_rows"] = fmt_breakdown(outcome_breakdown(s.T), 5)
            r["outcomes_viable_rows"] = fmt_breakdown(outcome_breakdown(s.T, viable), 5)
            r["viable_steps_into_dead_nodes_pct"] = dead_end_mass(s.T, viable)
            rows.append(r)
            log(f"rough_limits x{scale} {label} {r['mesh']} gamma {gamma}: J_max {r['J_max_m']:.2f}, "
                f"bary {r['barycentric_time_s']:.1f} s ({r['barycentric_failure']}), lookahead "
                f"{r['lookahead_time_s']:.1f} s ({r['lookahead_failure']})")
            write_table(out, rows, "What limits PD + toe-off on the rough terrain",
                        f"Trials of {duration:g} s from the best of the {args.starts_top} highest-value nodes. "
                        "Outcome fractions over valid nodes' rows and over viable nodes' rows.")
    return rows


# ---------------------------------------------------------------------------------------------
# Experiment 5: period-one gaits on flat ground, and the toe-off-only gait's basin

# Seeds for the fixed-point search: near the gaits of both toe conventions, and a coarse grid.
GAIT_SEEDS = [np.array(z) for z in ([-0.49, -1.03, 0.65], [-0.465, -1.07, 0.60], [-0.24, -0.66, 0.08],
                                     [-0.35, -0.9, 0.4], [-0.6, -1.3, 1.0], [-0.3, -0.8, 0.2])]
GAIT_SEEDS += [np.array([x2, d1, d2]) for x2 in (-0.3, -0.45, -0.6) for d1 in (-0.8, -1.1, -1.4)
               for d2 in (0.2, 0.6, 1.0)]


TIGHT = cgopt.SimulatorParams(cgopt.IntegratorParams(rtol=1e-11, atol=1e-12))


def flat_gait(sim, alpha: float, impulse: float, near=()):
    """A period-one gait of `sim` on flat ground, searched from the given nearby gaits' states first
    (continuation in alpha_des), then from GAIT_SEEDS. None if no seed reaches one."""
    for z0 in list(near) + GAIT_SEEDS:
        try:
            fp = cgopt.find_fixed_point(sim, z0, alpha_des=alpha, impulse=impulse)
        except (ValueError, RuntimeError):
            fp = None
        if fp is not None:
            return fp
    return None


def converges(sim, z, alpha: float, impulse: float, z_star, steps: int = 300) -> bool:
    """Whether `steps` steps from z succeed and end at least 10 times closer to the gait z_star."""
    d0 = np.linalg.norm(z - z_star)
    for _ in range(steps):
        try:
            z, _ = cgopt.return_map(sim, z, alpha, impulse)
        except ValueError:  # not a post-collision state (e.g. the feet too far apart)
            return False
        if z is None:
            return False
    return bool(np.linalg.norm(z - z_star) <= 0.1 * d0 + 1e-9)


def basin(sim, fp, alpha: float, impulse: float, radii, samples: int, rng) -> dict:
    """Fraction of starts that converge onto the gait, at each relative perturbation radius r: each
    mesh coordinate of the fixed point multiplied by (1 + r u), u uniform in [-1, 1]."""
    out = {}
    for r in radii:
        ok = 0
        for _ in range(samples):
            z = fp.z * (1.0 + r * rng.uniform(-1.0, 1.0, 3))
            ok += converges(sim, z, alpha, impulse, fp.z)
        out[r] = ok / samples
    return out


def bumps_trial(model, control, fp, alpha: float, impulse: float, n_places: int) -> dict:
    """The gait's post-collision state put down on the mild_bumps preset at n_places places (every
    period / n_places m): steps walked before a fall (60 s at most) and why the walks ended."""
    terrain = terrain_of("mild_bumps")
    sim = cgopt.StepSimulator(model, control, terrain, TIGHT)
    steps, failures = [], {}
    for x1 in np.arange(n_places) * terrain.period / n_places:
        s0 = cgopt.WalkerState.from_mesh(model, terrain, float(x1), *map(float, fp.z))
        tr = cgopt.run_trial(sim, s0, cgopt.Action(alpha, impulse), cgopt.TrialParams(duration=60.0))
        steps.append(tr.successful_steps)
        failures[tr.failure] = failures.get(tr.failure, 0) + 1
    return {"bumps_median_steps": float(np.median(steps)), "bumps_max_steps": int(max(steps)),
            "bumps_walked_60s": failures.get("none", 0),
            "bumps_failures": ", ".join(f"{k} {v}" for k, v in sorted(failures.items()))}


def run_gaits(args) -> list[dict]:
    out = args.out / "gaits"
    out.mkdir(parents=True, exist_ok=True)
    alphas_deg = [24, 28, 32] if args.quick else list(range(20, 41, 2))
    impulses = [0.0, 2.0] if args.quick else [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
    terrain = cgopt.Terrain.flat()
    model = model_params()
    rows = []
    for strat, kp in (("pd_toe", 100.0), ("toe_only", 0.0)):
        # Tolerances tight enough for Newton and for a finite-difference Jacobian (h = 1e-6).
        sim = cgopt.StepSimulator(model, cgopt.ControlParams(kp=kp, kd=kp / 10), terrain, TIGHT)
        for impulse in impulses:
            if strat == "toe_only" and impulse == 0.0:
                continue  # no energy input on flat ground: no gait
            grid = alphas_deg if strat == "pd_toe" else [30]
            found = {}
            for a_deg in grid:  # continuation upward, then downward for the set points still missing
                fp = flat_gait(sim, math.radians(a_deg), impulse, [f.z for f in found.values()][-1:])
                if fp is not None:
                    found[a_deg] = fp
            for a_deg in reversed(grid):
                if a_deg not in found and found:
                    nearest = min(found, key=lambda a: abs(a - a_deg))
                    fp = flat_gait(sim, math.radians(a_deg), impulse, [found[nearest].z])
                    if fp is not None:
                        found[a_deg] = fp
            for a_deg in grid:
                fp = found.get(a_deg)
                row = {"strategy": strat, "impulse": impulse, "alpha_des_deg": a_deg if kp else "(none)",
                       "exists": fp is not None}
                if fp is not None:
                    row.update(stable=fp.stable, max_abs_eig=float(np.max(np.abs(fp.eigenvalues))),
                               step_length_m=fp.step_length, period_s=fp.period,
                               speed_m_s=fp.step_length / fp.period,
                               crossed_after_vertical=fp.outcome.legs_crossed_after_gate,
                               x2=float(fp.z[0]), dtheta1=float(fp.z[1]), dtheta2=float(fp.z[2]))
                    if fp.stable and (strat == "toe_only" or impulse == 2.0):  # the paper's impulse
                        radii = [0.01, 0.03] if args.quick else [0.01, 0.02, 0.05, 0.1, 0.2]
                        frac = basin(sim, fp, math.radians(a_deg), impulse, radii,
                                     10 if args.quick else 100, np.random.default_rng(0))
                        row.update({f"basin_{r:g}": v for r, v in frac.items()})
                    if strat == "toe_only":  # the paper's test: the flat-ground cycle meets mild bumps
                        row.update(bumps_trial(model, sim.control, fp, math.radians(a_deg), impulse,
                                               4 if args.quick else 14))
                rows.append(row)
                log(f"gaits {strat} P={impulse} alpha={a_deg}: " + (
                    f"step {fp.step_length:.3f} m, |lambda| {row['max_abs_eig']:.3f}, crossed after vertical "
                    f"{row['crossed_after_vertical']}" if fp is not None else "none"))
    write_table(out, rows, "Period-one gaits on flat ground",
                "Fixed points of the step-to-step map at rtol 1e-11 (cgopt.find_fixed_point, continued in alpha_des up "
                "and down from the neighbouring set points' gaits, then from 33 fixed seeds). toe_only: no hip torque (alpha_des has no effect). basin_r (toe_only, and "
                "PD + toe-off at the paper's 2 kg m/s): fraction of 100 starts that walk 300 steps and end at least 10 times closer to the gait "
                "than they started, when each mesh coordinate of the fixed point is multiplied by (1 + r u), u uniform in [-1, 1]. "
                "bumps_*: the toe-only gait's state put down at 14 places on mild_bumps (the paper's Section III-B "
                "test, bumps 1/12 of the rough terrain's): median and most steps before a fall, and why the walks ended.")
    return rows


# ---------------------------------------------------------------------------------------------
# Experiment 6: which mesh states a toe-off sends airborne, under each toe-off model


def airborne_map(terrain, counts, impulse: float) -> dict:
    """Per toe-off model, which valid mesh nodes a push of `impulse` sends airborne (the test does
    not depend on alpha_des or on the toe extension: it acts before the swing)."""
    spec = mesh_spec(counts)
    mesh = cgopt.Mesh(spec)
    coords = mesh.node_coords(np.arange(mesh.num_nodes, dtype=np.int64))
    base = model_params()
    models = {m: cgopt.ModelParams(toe_extension=base.toe_extension, toe_off=m)
              for m in ("sequential", "simultaneous")}
    valid, flags, reasons = [], {m: [] for m in models}, {m: {} for m in models}
    for c in coords:
        try:
            s = cgopt.WalkerState.from_mesh(base, terrain, *map(float, c))
        except ValueError:
            continue
        pre = cgopt.rewind(base, s)
        n_lead = np.array([-float(terrain.slope_at(s.x)), 1.0])
        n_trail = np.array([-float(terrain.slope_at(pre.x)), 1.0])
        valid.append(c)
        for m, model in models.items():
            k = cgopt.toe_off_strike(model, pre, impulse, n_lead, n_trail)
            flags[m].append(k.airborne != "none")
            reasons[m][k.airborne] = reasons[m].get(k.airborne, 0) + 1
    return {"coords": np.array(valid), "flags": {m: np.array(v) for m, v in flags.items()},
            "reasons": reasons}


def run_airborne(args) -> list[dict]:
    out = args.out / "airborne"
    out.mkdir(parents=True, exist_ok=True)
    counts = (4, 15, 14, 14) if not args.quick else (4, 6, 6, 6)
    rows = []
    for tname in ("flat", "rough"):
        terrain = terrain_of(tname)
        c = counts if tname == "flat" else ((35 if args.quick else 140),) + counts[1:]
        for impulse in (1e-9, 1.0, 2.0):  # 1e-9: whether the node could come out of a heel strike at all
            a = airborne_map(terrain, c, impulse)
            coords = a["coords"]
            for m, f in a["flags"].items():
                row = {"terrain": tname, "mesh": "x".join(map(str, c)), "impulse": impulse, "toe_off": m,
                       "valid_nodes": len(f), "airborne_pct": 100.0 * f.mean(),
                       "reasons": ", ".join(f"{k} {v}" for k, v in sorted(a["reasons"][m].items()))}
                if f.any():
                    for j, name in ((1, "x2"), (2, "dtheta1"), (3, "dtheta2")):
                        row[f"{name}_range_airborne"] = f"{coords[f, j].min():.3g} .. {coords[f, j].max():.3g}"
                    # the share of nodes airborne in each third of the X3m = dtheta1 range
                    d1 = coords[:, 2]
                    edges = np.quantile(d1, [0, 1 / 3, 2 / 3, 1])
                    for lo, hi, lab in zip(edges[:-1], edges[1:], ("fast", "medium", "slow")):
                        sel = (d1 >= lo) & (d1 <= hi)
                        row[f"airborne_pct_{lab}_dtheta1"] = 100.0 * f[sel].mean()
                seq, sim = a["flags"]["sequential"], a["flags"]["simultaneous"]
                row["differs_from_sequential_pct"] = 100.0 * (f != seq).mean()
                rows.append(row)
                log(f"airborne {tname} P={impulse} {m}: {row['airborne_pct']:.1f} % of {len(f)} nodes")
            if tname == "flat" and impulse == 2.0:
                fig = _airborne_figure(coords, a["flags"], impulse)
                savefig(fig, out / "airborne_flat_P2.png")
    write_table(out, rows, "Mesh states a toe-off sends airborne",
                "Every valid mesh node (a post-collision state with both feet on the ground) rewound to its "
                "pre-collision state and pushed with P. sequential: the leading toe's velocity after the push "
                "no longer points into the ground (the paper's test); simultaneous: the ground impulse at the "
                "leading toe would pull, or the trailing toe would not leave the ground. impulse 1e-9: the test "
                "at a vanishing push, i.e. whether the node's own pre-collision state strikes at all (a node "
                "whose rewound leading toe moves up, or whose plain strike leaves the trailing toe on the "
                "ground, is no outcome of a heel strike: with P = 0 no test is made). 'fast/medium/slow "
                "dtheta1': thirds of the X3m range (fast = most negative).")
    return rows


def _airborne_figure(coords, flags, impulse):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 4))
    for i, (m, f) in enumerate(flags.items()):
        ax = fig.add_subplot(1, len(flags), i + 1)
        grid = {}
        for c, v in zip(coords, f):
            grid.setdefault((c[2], c[3]), []).append(v)
        keys = sorted(grid)
        ax.scatter([k[0] for k in keys], [k[1] for k in keys], c=[np.mean(grid[k]) for k in keys],
                   cmap="Reds", vmin=0, vmax=1, s=40, marker="s")
        ax.set_xlabel(r"$X_{3m} = \dot\theta_1$ [rad/s]")
        ax.set_ylabel(r"$X_{4m} = \dot\theta_2$ [rad/s]")
        ax.set_title(f"{m}: share of X2m nodes airborne (P = {impulse:g})", fontsize=9)
    fig.subplots_adjust(bottom=0.16, wspace=0.3)
    return fig


# ---------------------------------------------------------------------------------------------
# Experiment 7: the energy ledger of the optimal policy's walk on the rough terrain


def run_ledger(args) -> list[dict]:
    """Step by step, where the energy of the optimal policy's longest walk on the rough preset
    goes, and what the step it falls in would have needed (energy_ledger.hpp)."""
    out = args.out / "ledger"
    out.mkdir(parents=True, exist_ok=True)
    counts = args.mesh or (QUICK_MESH if args.quick else DEFAULT_MESH)
    control, actions = strategy("pd_toe")
    rows = []
    for scale in ([1.0] if args.quick else args.one_step_scales):
        terrain = terrain_of("rough", scale)
        s = solve(terrain, control, actions, counts, args.cache)
        _, (_, trial) = best_trial(s, "lookahead", 60.0, args.starts_top)
        weight = s.model.total_mass * s.model.g
        for i, st in enumerate(trial.steps):
            e, o = st.energy, st.outcome
            # The potential energy the stance leg must gain to reach vertical with the legs as at launch:
            # a lower bound on the kinetic energy the step needs (the swing leg's motion aside).
            up = cgopt.WalkerState(o.launch.x, math.pi / 2, o.launch.theta2, 0.0, 0.0)
            vault = cgopt.potential_energy(s.model, up, float(terrain.height(o.launch.x))) - e.launch_potential
            rows.append({"scale": scale, "step": i, "x1": o.start.x % terrain.period, "failure": o.failure,
                         "alpha_des_deg": math.degrees(st.action.alpha_des),
                         "kinetic_after_strike_J": e.launch_kinetic, "vault_energy_J": vault,
                         "toe_off_work_J": e.toe_off_work,
                         "collision_loss_J": e.collision_loss, "hip_work_J": e.hip_work,
                         "rise_cm": 100 * e.rise, "rise_energy_J": weight * e.rise,
                         "energy_change_J": e.end - e.pre_strike, "residual_J": e.residual()})
        savefig(cgopt.plot_energy_ledger(trial, s.model,
                                         title=f"rough x{scale:g}: optimal (lookahead), {trial.successful_steps} "
                                               f"steps, {trial.failure}"),
                out / f"ledger_rough{scale:g}.png")
        log(f"ledger rough x{scale}: {trial.successful_steps} steps, {trial.failure}")
    write_table(out, rows, "Energy ledger of the optimal policy on the rough terrain",
                "PD + toe-off, value lookahead from the best of the highest-value nodes, one row per step "
                "(the last one is the failed step). rise_energy = m_total g rise, the potential energy a step's "
                "rise takes; the kinetic energy after the strike is what the walker has to pay it with. vault_energy: "
                "the potential energy the stance leg gains in reaching vertical with the legs as at the strike "
                "(a lower bound on the kinetic energy a step needs, the swing leg's motion aside).")
    return rows


# ---------------------------------------------------------------------------------------------
# Experiment 4: terrain scan (bisection on the scale)


def walks_at(strat: str, tname: str, scale: float, counts, args, duration: float) -> tuple[bool, dict]:
    control, actions = strategy(strat)
    terrain = terrain_of(tname, scale)
    s = solve(terrain, control, actions, counts, args.cache)
    info = {"J_max_m": float(np.max(s.sol.value))}
    ok = False
    for kind in ("barycentric", "lookahead"):
        _, (_, tr) = best_trial(s, kind, duration, args.starts_top)
        info[f"{kind}_time_s"] = tr.time
        info[f"{kind}_failure"] = tr.failure
        ok = ok or not tr.fell
    return ok, info


def bisect_scale(strat, tname, counts, args, duration, hi=2.0, iterations=5, log_fn=log):
    """Largest scale in [0, hi_cap] at which walks_at holds, by bisection (walking assumed monotone)."""
    evals = []

    def test(sc):
        ok, info = walks_at(strat, tname, sc, counts, args, duration)
        evals.append((sc, ok, info))
        log_fn(f"scan {strat} {tname} scale {sc:.4g}: {'walks' if ok else 'falls'} {info}")
        return ok

    if not test(0.0):
        return 0.0, None, evals
    lo = 0.0
    while test(hi):  # grow the bracket
        lo, hi = hi, 2 * hi
        if hi > 16:
            return lo, None, evals
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi, evals


def run_scan(args) -> list[dict]:
    out = args.out / "scan"
    out.mkdir(parents=True, exist_ok=True)
    counts = args.mesh or ((20, 8, 8, 8) if args.quick else (35, 15, 14, 14))
    duration = 15.0 if args.quick else 30.0
    iters = args.iterations if args.iterations is not None else (2 if args.quick else 4)
    cases = [(s, t) for s in (args.scan_strategies or ["pd_toe", "pd_only"])
             for t in (args.scan_terrains or ["flat_gaps", "piecewise_gaps", "downhill", "rough"])]
    if args.quick:
        cases = [("pd_toe", "rough")]
    rows = []
    for strat, tname in cases:
        lo, hi, evals = bisect_scale(strat, tname, counts, args, duration, hi=args.scan_hi, iterations=iters)
        st = terrain_statistics(tname, lo)
        r = {"strategy": strat, "terrain": tname, "mesh": "x".join(map(str, counts)),
             "largest_walking_scale": lo, "smallest_failing_scale": hi if hi is not None else float("nan"),
             "sd_cm_at_scale": st["sd_cm"], "max_to_min_cm_at_scale": st["max_to_min_cm"],
             "gap_mean_cm_at_scale": st["gap_mean_cm"], "gap_max_cm_at_scale": st["gap_max_cm"],
             "evaluations": len(evals),
             "trace": "; ".join(f"{sc:.3g}:{'W' if ok else 'F'}" for sc, ok, _ in evals)}
        rows.append(r)
        write_table(out, rows, "Terrain scan: the largest scale with continuous walking",
                    f"Mesh {'x'.join(map(str, counts))}, gamma 0.99; walking = the barycentric policy or the "
                    f"value lookahead walks {duration:g} s from one of the {args.starts_top} highest-value "
                    f"nodes; bisection with {iters} halvings after bracketing from scale {args.scan_hi:g}.")
    return rows


# ---------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", choices=["strategies", "one_step", "rough_limits", "interpolation", "scan",
                                           "gaits", "airborne", "ledger", "all"])
    ap.add_argument("--quick", action="store_true", help="small-mesh smoke version (about a minute)")
    ap.add_argument("--out", type=Path, default=Path("runs/experiments"))
    ap.add_argument("--cache", type=Path, default=None, help="transitions cache (default <out>/cache)")
    ap.add_argument("--mesh", type=parse_mesh, default=None, help="mesh counts N1xN2xN3xN4")
    ap.add_argument("--starts", type=int, default=None, help="interpolation: number of starts")
    ap.add_argument("--starts-top", type=int, default=5, help="trials start from the k best nodes")
    ap.add_argument("--iterations", type=int, default=None, help="scan: bisection halvings")
    ap.add_argument("--scan-hi", type=float, default=1.0, help="scan: first upper scale tried")
    ap.add_argument("--scan-strategies", nargs="*", default=None)
    ap.add_argument("--scan-terrains", nargs="*", default=None,
                    help="presets, or family:<name> for cgopt.make_terrain families")
    ap.add_argument("--no-gif", action="store_true")
    ap.add_argument("--strategies", nargs="*", default=None,
                    help="strategies: only these strategies (default: all of STRATEGY_CASES)")
    ap.add_argument("--one-step-scales", type=float, nargs="*", default=[1.0, 0.25, 0.1],
                    help="one_step: scales of the rough preset")
    ap.add_argument("--rough-scales", type=float, nargs="*", default=[1.0],
                    help="rough_limits: scales of the rough preset")
    ap.add_argument("--toe-extension", choices=["at_vertical", "when_clear"], default=MODEL_OPTIONS["toe_extension"],
                    help="when the swing toe extends (docs/model.md)")
    ap.add_argument("--toe-off", choices=["sequential", "simultaneous", "unchecked"], default=MODEL_OPTIONS["toe_off"],
                    help="the toe-off's impulse model (docs/model.md)")
    args = ap.parse_args(argv)
    MODEL_OPTIONS.update(toe_extension=args.toe_extension, toe_off=args.toe_off)
    log(f"model: toe_extension = {args.toe_extension}, toe_off = {args.toe_off}")
    args.cache = args.cache or args.out / "cache"
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    todo = (["strategies", "one_step", "rough_limits", "interpolation", "scan", "gaits", "airborne", "ledger"]
            if args.experiment == "all" else [args.experiment])
    for name in todo:
        {"strategies": run_strategies, "one_step": run_one_step, "rough_limits": run_rough_limits,
         "interpolation": run_interpolation,
         "scan": run_scan, "gaits": run_gaits,
         "airborne": run_airborne, "ledger": run_ledger}[name](args)
    log(f"done in {time.time() - t0:.0f} s; results in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
