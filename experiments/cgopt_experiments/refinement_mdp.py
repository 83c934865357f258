"""Study: issue 25's deterministic problems, the optimal policy on a refined mesh against uniform
meshes (docs/variable_mesh.md, "Measured: the deterministic problems").

PD + toe-off (the paper's 21 alpha_des, P = 2), gamma 0.99, on the rough preset at scales 0.5 and 1
and on the piecewise-gap preset. For each terrain:
- **Uniform:** the single-study mesh 70 x 15 x 14 x 14 (205 800 nodes) and the paper's
  140 x 15 x 14 x 14 (411 600 nodes).
- **Refined:** `cgopt.refine_mdp` (growth 0.25) from 70 x 15 x 14 x 14 up to 1, 2 and 4 times the
  paper mesh's nodes (the first is the comparison at equal node count, the doubling budgets the
  convergence), by each criterion: `value` (Munos & Moore's influence x variance: the greedy
  policy's discounted occupation from the 14 cycle starts times the value's interpolation error at
  each leaf's centre) and `policy_and_fall` (boxes whose corners disagree on the greedy action or on
  falling, by value spread).
- **Measured for each mesh:** the value at the 14 cycle starts (the paper's flat gait put down every
  0.5 m, as in the one-step study), interpolated on the mesh's own leaves (the uniform mesh is the
  tree of depth zero), and 60 s trials from each start with the barycentric policy, the nearest
  node's action and the value lookahead; the rows stepped and re-weighted per refinement, and
  build-and-solve seconds.

    cgopt-experiments refinement_mdp [--quick] [--out DIR] [--refine-terrains rough:0.5 ...]
                                     [--refine-criteria value policy_and_fall] [--refine-budgets 1 2 4]
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

import cgopt

from .one_step import cycle_starts
from .solving import Solved, controller, solve
from .tables import csv_number, write_table
from .vocabulary import DEFAULT_MESH, PAPER_MESH, mesh_name, mesh_spec, strategy, terrain_of

#: (preset, scale) of issue 25's deterministic problems
TERRAINS = (("rough", 0.5), ("rough", 1.0), ("piecewise_gaps", 1.0))
#: the refinements' budgets, in multiples of the paper mesh's nodes
BUDGET_FACTORS = (1, 2, 4)
CRITERIA = ("value", "policy_and_fall")
CONTROLLERS = ("barycentric", "nearest", "lookahead")
GAMMA, GROWTH, ROUNDS = 0.99, 0.25, 40
DURATION, N_STARTS = 60.0, 14
QUICK = dict(
    terrains=(("rough", 0.5),),
    base=(12, 5, 5, 5),
    uniform=(24, 5, 5, 5),
    factors=(1,),
    criteria=CRITERIA,
    duration=5.0,
    starts=4,
)


def parse_terrain(text: str) -> tuple[str, float]:
    """'<preset>' or '<preset>:<scale>' -> (preset, scale)."""
    name, _, scale = text.partition(":")
    try:
        value = float(scale) if scale else 1.0
    except ValueError:
        raise ValueError(f"a terrain is '<preset>' or '<preset>:<scale>', got {text!r}") from None
    if not name or value <= 0.0:
        raise ValueError(f"a terrain is '<preset>' or '<preset>:<scale>' with scale > 0, got {text!r}")
    return name, value


def start_values(tree, value, model, terrain, starts) -> list[float]:
    """The value interpolated on the tree's leaves at each start's mesh coordinates (NaN outside)."""
    out = []
    for s in starts:
        b = tree.interpolate(mesh_point(model, terrain, s))
        out.append(float("nan") if b is None else float(np.dot(np.asarray(value)[b[0]], b[1])))
    return out


def measure(s: Solved, tree, starts, duration: float) -> dict:
    """The value at the starts and each controller's trials from them."""
    v = start_values(tree, s.sol.value, s.model, s.terrain, starts)
    r = {"value_start_mean": float(np.nanmean(v)), "value_start_min": float(np.nanmin(v))}
    for kind in CONTROLLERS:
        ctl = controller(s, kind)
        trials = [cgopt.run_trial(s.sim, s0, ctl, cgopt.TrialParams(duration=duration)) for s0 in starts]
        r[f"{kind}_walked"] = int(sum(not t.fell for t in trials))
        r[f"{kind}_median_s"] = float(np.median([t.time for t in trials]))
    r["best_walked"] = max(r[f"{k}_walked"] for k in CONTROLLERS)
    return r


def mesh_point(model, terrain, state) -> list[float]:
    """A walker state's mesh coordinates (X1m, X2m, X3m, X4m)."""
    m = state.to_mesh(model, terrain)
    return [m.x1, m.x2, m.dtheta1, m.dtheta2]


def refined_solved(ctx, terrain, control, actions, base, budget: int, criterion: str, starts, threads: int):
    """refine_mdp from the uniform `base` up to `budget` nodes by `criterion` (value: the occupation
    from `starts`), as a Solved on its tree."""
    spec = mesh_spec(base)
    r = cgopt.refine_mdp(
        ctx.model,
        control,
        terrain,
        spec,
        actions,
        solver=cgopt.SolverParams(gamma=GAMMA, tol=1e-6),
        criterion=criterion,
        budget_nodes=budget,
        rounds=ROUNDS,
        growth=GROWTH,
        threads=threads,
        starts=[mesh_point(ctx.model, terrain, s0) for s0 in starts],
    )
    table = cgopt.PolicyTable(
        spec, actions, list(r.solution.policy), list(r.solution.value), GAMMA, refined=r.mesh
    )
    sim = cgopt.StepSimulator(ctx.model, control, terrain)
    return r, Solved(terrain, control, actions, spec, r.transitions, r.solution, table, sim, GAMMA)


def run_terrain(ctx, name, scale, base, uniform, factors, criteria, duration, n_starts, done, add) -> None:
    """The rows of one terrain not in `done` ((terrain, scale, mesh) -> row), each given to `add`."""
    terrain = terrain_of(name, scale)
    control, actions = strategy("pd_toe")
    starts = cycle_starts(ctx.model, terrain, n_starts)
    head = {"terrain": name, "scale": scale}

    def finished(row, s, tree):
        row = {**head, **row, **measure(s, tree, starts, duration)}
        add(row)
        ctx.log(
            f"refinement_mdp {name} x{scale:g} {row['mesh']}: {row['nodes']} nodes, {row['seconds']:.0f} s, "
            f"{row['best_walked']}/{n_starts} walk"
        )

    for counts in (base, uniform):
        label = f"uniform {mesh_name(counts)}"
        if (name, scale, label) in done:
            continue
        t = time.time()
        s = solve(
            ctx, terrain, control, actions, counts, gamma=GAMMA, label=f"refinement_mdp {name} x{scale:g}"
        )
        tree = cgopt.VariableMesh(s.spec)
        finished({"mesh": label, "nodes": tree.num_nodes, "seconds": time.time() - t}, s, tree)
    paper_nodes = int(np.prod(uniform))
    for criterion in criteria:
        for f in factors:
            label = f"refined ({criterion}) to {f} x {mesh_name(uniform)}"
            if (name, scale, label) in done:
                continue
            t = time.time()
            r, s = refined_solved(
                ctx, terrain, control, actions, base, f * paper_nodes, criterion, starts, ctx.store.threads
            )
            row = {
                "mesh": label,
                "nodes": r.mesh.num_nodes,
                "seconds": time.time() - t,
                "leaves": r.mesh.num_leaves,
                "rounds": len(r.rounds),
                "stopped": r.stopped,
                "rows_simulated": int(sum(x.rows_simulated for x in r.rounds)),
                "rows_reweighted": int(sum(x.rows_reweighted for x in r.rounds)),
                "centre_steps": int(sum(x.centre_steps for x in r.rounds)),
            }
            finished(row, s, r.mesh)


def run(ctx, out: Path, quick: bool = False, terrains=None, criteria=None, budgets=None) -> list[dict]:
    """<out>/refinement_mdp/results.csv, results.md and results.json (every row so far: a rerun adds
    the rows it does not find there)."""
    out = Path(out) / "refinement_mdp"
    q = (
        QUICK
        if quick
        else dict(
            terrains=TERRAINS,
            base=DEFAULT_MESH,
            uniform=PAPER_MESH,
            factors=BUDGET_FACTORS,
            criteria=CRITERIA,
            duration=DURATION,
            starts=N_STARTS,
        )
    )
    chosen = [parse_terrain(t) for t in terrains] if terrains else q["terrains"]
    criteria = tuple(criteria or q["criteria"])
    factors = tuple(int(f) for f in budgets) if budgets else q["factors"]
    # Rows already in <out>/refinement_mdp/results.json are kept, not recomputed: a stopped run
    # resumes, and runs of other terrains, criteria or budgets add to the same table.
    saved = out / "results.json"
    rows = json.loads(saved.read_text()) if saved.exists() else []
    done = {(r["terrain"], r["scale"], r["mesh"]) for r in rows}

    def add(row):
        rows.append(row)
        out.mkdir(parents=True, exist_ok=True)
        saved.write_text(json.dumps(rows, indent=1) + "\n")
        write_table(
            out,
            rows,
            "The deterministic MDP refined: issue 25's deterministic problems",
            f"PD + toe-off (21 alpha_des, P = 2), gamma {GAMMA}; uniform {mesh_name(q['base'])} and "
            f"{mesh_name(q['uniform'])}; refined (growth {GROWTH}) from {mesh_name(q['base'])} to multiples "
            f"of the nodes of {mesh_name(q['uniform'])}. value_start_*: the value [m] interpolated at the "
            f"{q['starts']} cycle starts; *_walked: starts whose trial walked {q['duration']:g} s.",
            ctx.conventions,
        )

    for name, scale in chosen:
        run_terrain(
            ctx,
            name,
            scale,
            q["base"],
            q["uniform"],
            factors,
            criteria,
            q["duration"],
            q["starts"],
            done,
            add,
        )
    return rows


def docs_table(rows: list[dict]) -> str:
    """docs/variable_mesh.md's table of the study's rows (from results.csv: values as text or numbers)."""
    num = csv_number
    lines = [
        "| terrain | mesh | nodes | rows stepped (+ centre steps) | mean value at the starts [m] | starts "
        "walking 60 s: barycentric / nearest / lookahead | median barycentric trial [s] | build and solve [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        nodes = int(num(r["nodes"]))
        stepped = num(r.get("rows_simulated", ""))
        centres = num(r.get("centre_steps", ""))
        extra = f" (+ {int(centres)})" if centres > 0 else ""
        lines.append(
            f"| {r['terrain']} × {num(r['scale']):g} | {r['mesh']} | {nodes} "
            f"| {nodes * 21 if math.isnan(stepped) else int(stepped)}{extra} | {num(r['value_start_mean']):.2f} "
            f"| {int(num(r['barycentric_walked']))} / {int(num(r['nearest_walked']))} / "
            f"{int(num(r['lookahead_walked']))} | {num(r['barycentric_median_s']):.1f} | {num(r['seconds']):.0f} |"
        )
    return "\n".join(lines)
