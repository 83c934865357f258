#!/usr/bin/env python3
"""Work-precision diagram of one step of the compass-gait walker.

Each solver runs over a sweep of tolerances on a fixed set of starts; each setting gives a point
(error, cost per step). A speed-up is then read at equal error, interpolated along each solver's
work-precision front (bench/equal_error.py), never as a ratio of two settings of different accuracy.

Problems (both documented in docs/benchmarks.md):
  paper    the paper's walker (m = mh = 2 kg, a = b = 0.5 m) under the PD law (Kp 100, Kd 10),
           alpha_des 30 deg and a 2 kg m/s toe-off on flat ground, from --states mesh states drawn
           uniformly over the paper's mesh ranges (--seed); the starts whose reference step
           completes are timed. Solvers: cgopt (Boost.Odeint and CVODE), and the plain-Python model
           of bench/scipy_reference.py with scipy's DOP853, RK45 and LSODA.
  passive  the classical passive walker (m = 5, mh = 10, a = b = 0.5; no torque, no toe-off) on a
           0.0525 rad (3.0 deg) slope, from --passive-starts perturbations of its limit cycle's
           post-collision state: the problem pydrake's CompassGait models, so Drake's step is
           compared there (when `import pydrake` works; `pip install drake`).

Error of a setting: over the starts both it and the reference complete, the largest
|next post-collision state - reference| (x, theta1, theta2, dtheta1, dtheta2; m, rad, rad/s) and
the largest |strike time - reference| (s); the step error is the larger of the two. Reference:
cgopt CVODE at rtol = atol = 1e-13, checked against cgopt Boost.Odeint at 1e-13 (and, on the paper
problem, the scipy model with DOP853 at 1e-13). A setting that ends a reference step differently
(another failure, or a failure where the reference completes) is an outcome mismatch; settings with
more mismatches than the solver's fewest are drawn hollow and left out of its front.

  .venv/bin/python bench/work_precision.py              # full run, about 10 minutes on 2 cores
  .venv/bin/python bench/work_precision.py --quick      # smoke run, about a minute

Writes bench/results/work_precision.json (--quick: work_precision_quick.json) and the figure
docs/figures/work_precision.png (--figure; none with --quick unless asked).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # see run_benchmarks.py

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cgopt  # noqa: E402
import equal_error  # noqa: E402
import run_benchmarks as rb  # noqa: E402
import scipy_reference as ref  # noqa: E402

REFERENCE_TOL = 1e-13
EQUAL_ERRORS = (1e-6, 1e-8, 1e-10)
PASSIVE_SLOPE = 0.0525  # [rad], pydrake's CompassGaitParams default (3.0 deg)


@dataclass
class Problem:
    name: str
    model: object
    control: object
    terrain: object
    alpha_des: float
    impulse: float
    states: np.ndarray  # (n, 5): x, theta1, theta2, dtheta1, dtheta2
    description: str


@dataclass
class Outcomes:
    names: list  # failure names per start ("none": completed)
    next: np.ndarray  # (n, 5), NaN where the step failed
    duration: np.ndarray  # (n,) strike time [s], NaN where the step failed


@dataclass
class Point:
    """One setting of one solver."""

    solver: str
    setting: str
    tol: float
    us_per_step: float
    step_error: float
    next_error: float
    time_error: float
    mismatches: int
    compared: int
    note: str = ""
    extra: dict = field(default_factory=dict)


# ------------------------------------------------------------------------------------------------
# Problems


def paper_problem(n: int, seed: int) -> Problem:
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    states = rb.cpp_states(model, terrain, rb.draw_mesh_states(n, seed))
    return Problem(
        "paper",
        model,
        control,
        terrain,
        math.radians(30.0),
        2.0,
        states,
        f"paper walker, PD + toe-off (alpha_des 30 deg, 2 kg m/s), flat ground, {n} mesh states (seed {seed})",
    )


def passive_problem(n: int, seed: int) -> Problem:
    model = cgopt.ModelParams(m=5.0, mh=10.0, a=0.5, b=0.5)
    control, terrain = cgopt.ControlParams.passive(), cgopt.Terrain.slope(-PASSIVE_SLOPE)
    tight = cgopt.SimulatorParams(cgopt.IntegratorParams(kind="cvode", rtol=1e-12, atol=1e-12))
    fp = cgopt.find_fixed_point(
        cgopt.StepSimulator(model, control, terrain, tight), [-0.55, -1.05, 0.75], alpha_des=0.0, impulse=0.0
    )
    if fp is None:
        raise SystemExit("work_precision: the passive walker's limit cycle was not found")
    rng = np.random.default_rng(seed)
    spread = np.array([0.02, 0.05, 0.1])  # X2m [m], X3m, X4m [rad/s]
    states = []
    for i in range(n):
        z = fp.z + (0.0 if i == 0 else rng.uniform(-1, 1, 3) * spread)
        s = cgopt.WalkerState.from_mesh(model, terrain, 0.0, *[float(v) for v in z])
        states.append((s.x, s.theta1, s.theta2, s.dtheta1, s.dtheta2))
    return Problem(
        "passive",
        model,
        control,
        terrain,
        0.0,
        0.0,
        np.array(states),
        f"classical passive walker on a {PASSIVE_SLOPE} rad slope, its limit cycle and {n - 1} "
        f"perturbations (seed {seed})",
    )


# ------------------------------------------------------------------------------------------------
# Solvers: each returns (outcomes on every start, a function that steps the timed starts)


def cgopt_solver(p: Problem, kind: str, rtol: float, max_step: float | None = None):
    ip = cgopt.IntegratorParams(kind=kind, rtol=rtol, atol=rtol * 0.1)
    if max_step is not None:
        ip.max_step = max_step
    sim = cgopt.StepSimulator(p.model, p.control, p.terrain, cgopt.SimulatorParams(ip))

    def run(states):
        n = len(states)
        return sim.step_batch(states, np.full(n, p.alpha_des), np.full(n, p.impulse))

    r = run(p.states)
    ok = r["ok"]
    out = Outcomes(
        [cgopt.STEP_FAILURES[f] for f in r["failure"]],
        np.where(ok[:, None], r["next"], np.nan),
        np.where(ok, r["duration"], np.nan),
    )
    return out, run


def scipy_walker(p: Problem) -> ref.Walker:
    m, c = p.model, p.control
    return ref.Walker(m=m.m, mh=m.mh, a=m.a, b=m.b, g=m.g, kp=c.kp, kd=c.kd, toe_extension=m.toe_extension)


def scipy_solver(p: Problem, method: str, rtol: float, max_step: float):
    walker, integ = scipy_walker(p), ref.Integrator(method, rtol, rtol * 0.1, max_step)

    def run(states):
        return ref.step_many(walker, states, p.alpha_des, p.impulse, integ)

    res = run(p.states)
    out = Outcomes(
        [r.failure for r in res],
        np.array([r.next if r.ok else (np.nan,) * 5 for r in res]),
        np.array([r.duration if r.ok else np.nan for r in res]),
    )
    return out, run


class DrakeStep:
    """One step of pydrake's CompassGait from a cgopt post-collision state, stopped by a monitor at
    the first foot collision (its witness function). Drake's angles are absolute from the vertical (stance: hip ahead of
    the toe > 0; swing: foot ahead < 0), its toe position runs along the ramp:
    theta1 = pi/2 - stance, theta2 = pi + stance - swing, dtheta1 = -stancedot,
    dtheta2 = stancedot - swingdot, x = toe cos(slope)."""

    def __init__(self, p: Problem, scheme: str, accuracy: float, max_step: float):
        from pydrake.examples import CompassGait
        from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
        from pydrake.systems.framework import EventStatus

        m = p.model
        self.cg = CompassGait()
        self.sim = Simulator(self.cg)
        self.ctx = self.sim.get_mutable_context()
        self.cg.get_input_port(0).FixValue(self.ctx, [0.0])
        # CompassGaitParams: mass_hip, mass_leg, length_leg, center_of_mass_leg (from the hip), g, slope
        self.ctx.get_mutable_numeric_parameter(0).SetFromVector(
            [m.mh, m.m, m.a + m.b, m.b, m.g, PASSIVE_SLOPE]
        )
        integ = ResetIntegratorFromFlags(self.sim, scheme, max_step)
        integ.set_target_accuracy(accuracy)
        self.ctx.SetAccuracy(accuracy)
        self.monitor_calls = 0
        done = EventStatus.ReachedTermination(self.cg, "foot collision")
        idle = EventStatus.DidNothing()
        slope = PASSIVE_SLOPE

        # Drake applies a witnessed collision at the start of the step after the one that isolated
        # it: stop at the isolating step's end (CompassGait's own witness, swing foot ahead and on
        # the ramp) and let AdvancePendingEvents() apply the collision, with no time integrated.
        def monitor(ctx):
            self.monitor_calls += 1
            st, sw = ctx.get_continuous_state_vector().CopyToVector()[:2]
            return done if max(2 * slope - st - sw, sw - st) <= 0.0 else idle

        self.monitor = monitor
        self.sim.set_monitor(monitor)
        self.max_time = 3.0

    def step(self, s):
        x, th1, th2, d1, d2 = s
        stance, stancedot = math.pi / 2 - th1, -d1
        swing, swingdot = math.pi + stance - th2, stancedot - d2
        self.ctx.SetTime(0.0)
        self.ctx.SetContinuousState([stance, swing, stancedot, swingdot])
        toe0 = x / math.cos(PASSIVE_SLOPE)
        self.ctx.SetDiscreteState([toe0])
        self.sim.Initialize()
        self.sim.AdvanceTo(self.max_time)
        t = self.ctx.get_time()
        self.sim.AdvancePendingEvents()
        toe = self.ctx.get_discrete_state_vector().GetAtIndex(0)
        if toe == toe0:
            return None
        st, sw, std, swd = self.ctx.get_continuous_state_vector().CopyToVector()
        return (toe * math.cos(PASSIVE_SLOPE), math.pi / 2 - st, math.pi + st - sw, -std, std - swd), t


def drake_solver(p: Problem, scheme: str, accuracy: float, max_step: float = 0.05):
    d = DrakeStep(p, scheme, accuracy, max_step)

    def run(states):
        return [d.step(s) for s in states]

    res = run(p.states)
    out = Outcomes(
        ["none" if r else "no_collision" for r in res],
        np.array([r[0] if r else (np.nan,) * 5 for r in res]),
        np.array([r[1] if r else np.nan for r in res]),
    )
    return out, run, d


def drake_available() -> str:
    try:
        import pydrake  # noqa: F401
        from pydrake.examples import CompassGait  # noqa: F401
    except ImportError as e:
        return f"pydrake not importable ({e}); pip install drake"
    return ""


# ------------------------------------------------------------------------------------------------
# Errors, timing, fronts


def errors(ref_out: Outcomes, out: Outcomes) -> tuple[float, float, int, int]:
    """(next-state error, strike-time error, outcome mismatches, starts compared)."""
    mism = sum(a != b for a, b in zip(ref_out.names, out.names))
    both = [i for i, (a, b) in enumerate(zip(ref_out.names, out.names)) if a == b == "none"]
    if not both:
        return math.nan, math.nan, mism, 0
    ne = float(np.max(np.abs(out.next[both] - ref_out.next[both])))
    te = float(np.max(np.abs(out.duration[both] - ref_out.duration[both])))
    return ne, te, mism, len(both)


def measure(solver: str, setting: str, tol: float, ref_out: Outcomes, out: Outcomes, run, timed, reps: int):
    ne, te, mism, n = errors(ref_out, out)
    run(timed)  # warm up
    best, _, _ = rb.best_time(lambda: run(timed), reps)
    pt = Point(solver, setting, tol, best / len(timed) * 1e6, max(ne, te), ne, te, mism, n)
    rb.log(
        f"  {solver:18s} {setting:22s} {pt.us_per_step:10.1f} us/step  error {pt.step_error:.1e} "
        f"(state {ne:.1e}, time {te:.1e})  {mism} mismatches"
    )
    return pt


def cost_at(points: list[Point], err: float) -> tuple[float | None, bool]:
    return equal_error.cost_at([(q.step_error, q.us_per_step, q.mismatches) for q in points], err)


def ratios(points: dict[str, list[Point]], baseline: str) -> dict:
    """cost(solver) / cost(baseline) at each of EQUAL_ERRORS, where both fronts reach it."""
    out = {}
    for err in EQUAL_ERRORS:
        base, base_exact = cost_at(points[baseline], err)
        row = {"baseline_us": base, "baseline_interpolated": base_exact}
        for s, pts in points.items():
            if s == baseline:
                continue
            c, exact = cost_at(pts, err)
            ratio = c / base if (c is not None and base is not None) else None
            row[s] = {"us": c, "interpolated": exact, "ratio": ratio}
        out[f"{err:.0e}"] = row
    return out


# ------------------------------------------------------------------------------------------------
# Sweeps


def tolerances(lo: int, hi: int) -> list[float]:
    """1e-lo, 3e-(lo+1), 1e-(lo+1), ..., 1e-hi: two settings per decade, loosest first."""
    out = [10.0**-lo]
    for k in range(lo + 1, hi + 1):
        out += [3 * 10.0**-k, 10.0**-k]
    return out


def sweep_cgopt(p, ref_out, timed, tols, reps) -> dict[str, list[Point]]:
    pts = {}
    # The default max_step (0.05 s) bounds the step for the graze check on bumpy ground; on these
    # uniform grounds a longer one is also correct, shown as "max_step 1".
    for name, kind, max_step in (
        ("cgopt odeint", "odeint", None),
        ("cgopt odeint max_step 1", "odeint", 1.0),
        ("cgopt cvode", "cvode", None),
    ):
        pts[name] = [
            measure(name, f"rtol {r:.0e}", r, ref_out, *cgopt_solver(p, kind, r, max_step), timed, reps)
            for r in tols
        ]
    return pts


def sweep_scipy(p, ref_out, timed, grid, reps) -> dict[str, list[Point]]:
    pts = {}
    for method, max_step, tols in grid:
        name = f"scipy {method}" + ("" if math.isfinite(max_step) else " unbounded")
        pts[name] = [
            measure(
                name,
                f"rtol {r:.0e} max_step {max_step}",
                r,
                ref_out,
                *scipy_solver(p, method, r, max_step),
                timed,
                reps,
            )
            for r in tols
        ]
    return pts


def sweep_drake(p, ref_out, timed, schemes, accuracies, reps) -> dict[str, list[Point]]:
    pts = {}
    for scheme in schemes:
        name = f"drake {scheme}"
        pts[name] = []
        for acc in accuracies:
            out, run, d = drake_solver(p, scheme, acc)
            d.monitor_calls = 0
            pt = measure(name, f"accuracy {acc:.0e}", acc, ref_out, out, run, timed, reps)
            # The monitor (a Python callback after every simulator step) is part of the timed work:
            # its own cost per call, measured on the same context, is reported beside it.
            calls = d.monitor_calls / ((reps + 1) * len(timed))
            t0 = time.perf_counter()
            for _ in range(20000):
                d.monitor(d.ctx)
            per_call = (time.perf_counter() - t0) / 20000 * 1e6
            pt.extra = {"monitor_calls_per_step": calls, "monitor_us_per_call": per_call}
            pt.note = f"includes about {calls * per_call:.1f} us of Python monitor calls per step"
            pts[name].append(pt)
    return pts


def reference(p: Problem) -> tuple[Outcomes, dict]:
    ref_out, _ = cgopt_solver(p, "cvode", REFERENCE_TOL)
    chk, _ = cgopt_solver(p, "odeint", REFERENCE_TOL)
    ne, te, mism, n = errors(ref_out, chk)
    info = {
        "solver": f"cgopt cvode rtol = atol = {REFERENCE_TOL:g}",
        "outcomes": {f: ref_out.names.count(f) for f in sorted(set(ref_out.names))},
        "odeint_check": {"next_error": ne, "time_error": te, "mismatches": mism, "compared": n},
    }
    rb.log(
        f"  reference {info['solver']}: odeint at {REFERENCE_TOL:g} differs by {ne:.1e} (state), "
        f"{te:.1e} s (time), {mism} mismatches over {n}"
    )
    return ref_out, info


def figure(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    probs = [k for k in ("paper", "passive") if k in results["problems"]]
    fig, axes = plt.subplots(1, len(probs), figsize=(6.2 * len(probs), 4.8), squeeze=False)
    for ax, name in zip(axes[0], probs):
        pr = results["problems"][name]
        for solver, pts in pr["points"].items():
            fewest = min(q["mismatches"] for q in pts)
            ok = [q for q in pts if q["mismatches"] == fewest]
            bad = [q for q in pts if q["mismatches"] > fewest]
            (line,) = ax.loglog(
                [q["step_error"] for q in ok],
                [q["us_per_step"] for q in ok],
                "o-",
                ms=4,
                label=solver + (f" ({fewest} mismatch at every setting)" if fewest else ""),
            )
            if bad:
                ax.loglog(
                    [q["step_error"] for q in bad],
                    [q["us_per_step"] for q in bad],
                    "o",
                    mfc="none",
                    color=line.get_color(),
                    ms=5,
                )
        default = [
            q for q in pr["points"].get("cgopt odeint", []) if q["tol"] == results["cgopt_defaults"]["rtol"]
        ]
        if default:
            ax.loglog(default[0]["step_error"], default[0]["us_per_step"], "k*", ms=11, label="cgopt default")
        for e in EQUAL_ERRORS:
            ax.axvline(e, color="0.85", lw=0.8, zorder=0)
        ax.set_xlabel("step error (max over starts of next state [m, rad, rad/s] and strike time [s])")
        ax.set_ylabel("µs per step (one core)")
        ax.set_title(f"{name}: {pr['starts_timed']} starts", fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        "One step of the compass gait: work against precision (hollow: more outcome mismatches)", fontsize=11
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_problem(p: Problem, args, solvers: dict) -> dict:
    rb.log(f"\n== {p.name}: {p.description}")
    ref_out, ref_info = reference(p)
    ok_idx = np.array([i for i, f in enumerate(ref_out.names) if f == "none"])
    if len(ok_idx) == 0:
        raise SystemExit(f"work_precision: no {p.name} start completes its reference step")
    timed = p.states[ok_idx]
    points = {}
    for sweep in solvers.values():
        points.update(sweep(p, ref_out, timed))
    return {
        "description": p.description,
        "starts": len(p.states),
        "starts_timed": int(len(ok_idx)),
        "reference": ref_info,
        "points": {k: [asdict(q) for q in v] for k, v in points.items()},
        "ratios_vs_cgopt_odeint": ratios(points, "cgopt odeint"),
        "_points": points,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: fewer starts, tolerances, repetitions")
    ap.add_argument("--states", type=int, default=None, help="paper problem starts (200; quick 30)")
    ap.add_argument("--passive-starts", type=int, default=None, help="passive problem starts (50; quick 10)")
    ap.add_argument("--seed", type=int, default=20080519, help="start draws (run_benchmarks.py's)")
    ap.add_argument("--problems", default="paper,passive")
    ap.add_argument("--no-drake", action="store_true", help="leave pydrake out even if it imports")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    args = ap.parse_args(argv)
    q = args.quick
    n_paper = args.states or (30 if q else 200)
    n_passive = args.passive_starts or (10 if q else 50)
    problems = [s.strip() for s in args.problems.split(",") if s.strip()]
    unknown = set(problems) - {"paper", "passive"}
    if unknown:
        ap.error(f"--problems: unknown {sorted(unknown)}; allowed: paper, passive")
    json_path = args.json or HERE / "results" / ("work_precision_quick.json" if q else "work_precision.json")
    fig_path = args.figure or (None if q else HERE.parent / "docs" / "figures" / "work_precision.png")
    cpp_reps, py_reps = (3, 1) if q else (15, 3)
    cpp_tols = tolerances(3, 7) if q else tolerances(3, 12)
    # the default setting and the previous one (rtol 5e-8) are on the diagram whatever the sweep
    cpp_tols = sorted(set(cpp_tols) | {cgopt.IntegratorParams().rtol, 5e-8}, reverse=True)
    py_tols = [1e-4, 1e-7, 1e-10] if q else tolerances(3, 11)
    drake_note = "left out (--no-drake)" if args.no_drake else drake_available()
    t_start = time.time()
    results = {
        "command": " ".join(["bench/work_precision.py"] + (argv if argv is not None else sys.argv[1:])),
        "machine": {"cpu": rb.cpu_model(), "cores": os.cpu_count(), "load_average_start": rb.load_average()},
        "cgopt_defaults": cgopt.IntegratorParams().to_dict(),
        "equal_errors": list(EQUAL_ERRORS),
        "drake": drake_note or "included",
        "problems": {},
    }
    rb.log(
        f"work_precision: load average {results['machine']['load_average_start']}; drake: {results['drake']}"
    )
    for name in problems:
        if name == "paper":
            p = paper_problem(n_paper, args.seed)
            grid = [
                ("DOP853", 0.05, py_tols),
                ("DOP853", math.inf, py_tols),
                ("RK45", 0.05, py_tols[:-2] or py_tols),
            ]
            grid.append(("LSODA", 0.05, py_tols))
            solvers = {
                "cgopt": partial(sweep_cgopt, tols=cpp_tols, reps=cpp_reps),
                "scipy": partial(sweep_scipy, grid=grid, reps=py_reps),
            }
        else:
            p = passive_problem(n_passive, args.seed)
            solvers = {"cgopt": partial(sweep_cgopt, tols=cpp_tols, reps=cpp_reps)}
            if not drake_note:
                accs = [1e-3, 1e-6, 1e-9] if q else [10.0**-k for k in range(2, 12)]
                solvers["drake"] = partial(
                    sweep_drake, schemes=("runge_kutta3", "runge_kutta5"), accuracies=accs, reps=py_reps
                )
        results["problems"][name] = run_problem(p, args, solvers)
    for name, pr in results["problems"].items():
        rb.log(f"\n{name}: µs per step at equal error, and the ratio to cgopt odeint")
        for err, row in pr["ratios_vs_cgopt_odeint"].items():
            cells = [f"cgopt odeint {row['baseline_us']:.1f}" if row["baseline_us"] else "cgopt odeint -"]
            for s, v in row.items():
                if isinstance(v, dict):
                    cells.append(f"{s} {v['us']:.0f} ({v['ratio']:.0f}x)" if v["ratio"] else f"{s} -")
            rb.log(f"  {err}: " + ", ".join(cells))
        pr.pop("_points")
    results["machine"]["load_average_end"] = rb.load_average()
    results["seconds"] = time.time() - t_start
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(results, indent=1, default=float) + "\n")
    rb.log(f"\nwrote {json_path} ({results['seconds']:.0f} s)")
    if fig_path:
        figure(results, fig_path)
        rb.log(f"wrote {fig_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
