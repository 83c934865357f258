"""Study: period-one gaits on flat ground (fixed points of the step-to-step map, cgopt.limit_cycle)
for PD + toe-off over a grid of set points and impulses, and for toe-off alone; their basins, and
the toe-off-only gait put down on the mild bumps (the paper's Section III-B test)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import cgopt

from .solving import Context, count_text
from .tables import write_table
from .vocabulary import terrain_of

# Seeds for the fixed-point search: near the gaits of both toe conventions, and a coarse grid.
GAIT_SEEDS = [
    np.array(z)
    for z in (
        [-0.49, -1.03, 0.65],
        [-0.465, -1.07, 0.60],
        [-0.24, -0.66, 0.08],
        [-0.35, -0.9, 0.4],
        [-0.6, -1.3, 1.0],
        [-0.3, -0.8, 0.2],
    )
]
GAIT_SEEDS += [
    np.array([x2, d1, d2])
    for x2 in (-0.3, -0.45, -0.6)
    for d1 in (-0.8, -1.1, -1.4)
    for d2 in (0.2, 0.6, 1.0)
]

#: Tolerances tight enough for Newton and for a finite-difference Jacobian (h = 1e-6).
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
    return {
        "bumps_median_steps": float(np.median(steps)),
        "bumps_max_steps": int(max(steps)),
        "bumps_walked_60s": failures.get("none", 0),
        "bumps_failures": count_text(failures),
    }


def _gaits_of(sim, grid, impulse: float) -> dict:
    """{alpha_des [deg]: FixedPoint}: continuation upward through the grid, then from the nearest
    gait found for the set points still missing."""
    found = {}
    for a_deg in grid:
        fp = flat_gait(sim, math.radians(a_deg), impulse, [f.z for f in found.values()][-1:])
        if fp is not None:
            found[a_deg] = fp
    for a_deg in reversed(grid):
        if a_deg not in found and found:
            nearest = min(found, key=lambda a: abs(a - a_deg))
            fp = flat_gait(sim, math.radians(a_deg), impulse, [found[nearest].z])
            if fp is not None:
                found[a_deg] = fp
    return found


def run(ctx: Context, out: Path, quick: bool = False) -> list[dict]:
    """PD + toe-off at alpha_des 20..40 deg (step 2) x P in 0..2.5, toe-off alone at each P > 0
    (quick: 24, 28, 32 deg x P in 0, 2; smaller basins)."""
    out = Path(out) / "gaits"
    out.mkdir(parents=True, exist_ok=True)
    alphas_deg = [24, 28, 32] if quick else list(range(20, 41, 2))
    impulses = [0.0, 2.0] if quick else [0.0, 0.5, 1.0, 1.5, 2.0, 2.5]
    terrain = cgopt.Terrain.flat()
    model = ctx.model
    rows = []
    for strat, kp in (("pd_toe", 100.0), ("toe_only", 0.0)):
        sim = cgopt.StepSimulator(model, cgopt.ControlParams(kp=kp, kd=kp / 10), terrain, TIGHT)
        for impulse in impulses:
            if strat == "toe_only" and impulse == 0.0:
                continue  # no energy input on flat ground: no gait
            grid = alphas_deg if strat == "pd_toe" else [30]
            found = _gaits_of(sim, grid, impulse)
            for a_deg in grid:
                fp = found.get(a_deg)
                row = {
                    "strategy": strat,
                    "impulse": impulse,
                    "alpha_des_deg": a_deg if kp else "(none)",
                    "exists": fp is not None,
                }
                if fp is not None:
                    row.update(
                        stable=fp.stable,
                        max_abs_eig=float(np.max(np.abs(fp.eigenvalues))),
                        step_length_m=fp.step_length,
                        period_s=fp.period,
                        speed_m_s=fp.step_length / fp.period,
                        crossed_after_vertical=fp.outcome.legs_crossed_after_gate,
                        x2=float(fp.z[0]),
                        dtheta1=float(fp.z[1]),
                        dtheta2=float(fp.z[2]),
                    )
                    if fp.stable and (strat == "toe_only" or impulse == 2.0):  # the paper's impulse
                        radii = [0.01, 0.03] if quick else [0.01, 0.02, 0.05, 0.1, 0.2]
                        frac = basin(
                            sim,
                            fp,
                            math.radians(a_deg),
                            impulse,
                            radii,
                            10 if quick else 100,
                            np.random.default_rng(0),
                        )
                        row.update({f"basin_{r:g}": v for r, v in frac.items()})
                    if strat == "toe_only":  # the paper's test: the flat-ground cycle meets mild bumps
                        row.update(
                            bumps_trial(
                                model, sim.control, fp, math.radians(a_deg), impulse, 4 if quick else 14
                            )
                        )
                rows.append(row)
                ctx.log(
                    f"gaits {strat} P={impulse} alpha={a_deg}: "
                    + (
                        f"step {fp.step_length:.3f} m, |lambda| {row['max_abs_eig']:.3f}, crossed after vertical "
                        f"{row['crossed_after_vertical']}"
                        if fp is not None
                        else "none"
                    )
                )
    write_table(
        out,
        rows,
        "Period-one gaits on flat ground",
        "Fixed points of the step-to-step map at rtol 1e-11 (cgopt.find_fixed_point, continued in alpha_des up "
        "and down from the neighbouring set points' gaits, then from 33 fixed seeds). toe_only: no hip torque "
        "(alpha_des has no effect). basin_r (toe_only, and PD + toe-off at the paper's 2 kg m/s): fraction of "
        "100 starts that walk 300 steps and end at least 10 times closer to the gait than they started, when "
        "each mesh coordinate of the fixed point is multiplied by (1 + r u), u uniform in [-1, 1]. bumps_*: "
        "the toe-only gait's state put down at 14 places on mild_bumps (the paper's Section III-B test, bumps "
        "1/12 of the rough terrain's): median and most steps before a fall, and why the walks ended.",
        ctx.conventions,
    )
    return rows
