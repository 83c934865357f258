"""Period-one gaits on uniform ground: fixed points of the step-to-step map and their stability.

On flat or constant-slope ground the step-to-step map does not depend on where the stance toe is,
so a post-collision state reduces to z = (X2m, X3m, X4m) = (swing-toe dx [m], dtheta1, dtheta2
[rad/s]). A period-one gait is a fixed point P(z*) = z*; it is stable when every eigenvalue of the
Jacobian dP/dz at z* lies inside the unit circle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._core import StepOutcome, StepSimulator, WalkerState


def _require_uniform(sim: StepSimulator) -> None:
    t = sim.terrain
    if len(t.knot_x) != 1 or len(t.gaps) != 0 or len(t.steps) != 0:
        raise ValueError("return_map needs flat or constant-slope terrain (one knot, no gaps, no steps)")


def return_map(
    sim: StepSimulator, z, alpha_des: float, impulse: float
) -> tuple[np.ndarray | None, StepOutcome]:
    """One step from reduced state z; returns (next z or None if the step failed, outcome)."""
    _require_uniform(sim)
    s = WalkerState.from_mesh(sim.model, sim.terrain, 0.0, float(z[0]), float(z[1]), float(z[2]))
    outcome, _ = sim.step(s, alpha_des, impulse)
    if not outcome.ok:
        return None, outcome
    m = outcome.next.to_mesh(sim.model, sim.terrain)
    return np.array([m.x2, m.dtheta1, m.dtheta2]), outcome


@dataclass
class FixedPoint:
    z: np.ndarray  #: (X2m, X3m, X4m) of the post-collision state
    jacobian: np.ndarray  #: dP/dz at z (3 x 3)
    eigenvalues: np.ndarray  #: of the Jacobian
    residual: float  #: |P(z) - z|
    outcome: StepOutcome  #: the step from z

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.eigenvalues)) < 1.0)

    @property
    def step_length(self) -> float:
        return self.outcome.distance

    @property
    def period(self) -> float:
        return self.outcome.duration


def _jacobian(sim, z, alpha_des, impulse, h):
    J = np.empty((3, 3))
    for j in range(3):
        dz = np.zeros(3)
        dz[j] = h
        zp, _ = return_map(sim, z + dz, alpha_des, impulse)
        zm, _ = return_map(sim, z - dz, alpha_des, impulse)
        if zp is None or zm is None:
            raise RuntimeError("a step failed next to the candidate fixed point")
        J[:, j] = (zp - zm) / (2 * h)
    return J


def _newton(sim, z, alpha_des, impulse, tol, max_newton, h):
    pz, outcome = return_map(sim, z, alpha_des, impulse)
    if pz is None:
        return None
    r = pz - z
    for _ in range(max_newton):
        try:
            J = _jacobian(sim, z, alpha_des, impulse, h)
        except RuntimeError:
            return None
        if np.linalg.norm(r) < tol:
            return FixedPoint(z, J, np.linalg.eigvals(J), float(np.linalg.norm(r)), outcome)
        try:
            dz = np.linalg.solve(J - np.eye(3), -r)
        except np.linalg.LinAlgError:
            return None
        for lam in 0.5 ** np.arange(12):
            zt = z + lam * dz
            if zt[0] >= 0.0:
                continue
            try:
                pt, ot = return_map(sim, zt, alpha_des, impulse)
            except ValueError:  # not a valid post-collision state
                continue
            if pt is not None and np.linalg.norm(pt - zt) < np.linalg.norm(r):
                z, r, outcome = zt, pt - zt, ot
                break
        else:
            return None
    return None


def find_fixed_point(
    sim: StepSimulator,
    z0,
    alpha_des: float,
    impulse: float,
    *,
    warmup_steps: int = 30,
    tol: float = 1e-9,
    max_newton: int = 40,
    h: float = 1e-6,
) -> FixedPoint | None:
    """A fixed point of the step-to-step map near z0, by Newton's method on P(z) - z with
    backtracking (failed steps, such as scuffs and falls, bound the region where P is defined).
    Newton starts at z0; if it fails there, it starts again after up to `warmup_steps` of plain
    iteration (stopping before a failed step), which pulls a stable gait close.
    Returns None if no fixed point is reached."""
    z0 = np.asarray(z0, dtype=float)
    fp = _newton(sim, z0, alpha_des, impulse, tol, max_newton, h)
    if fp is not None:
        return fp
    z = z0
    for _ in range(warmup_steps):
        zn, _ = return_map(sim, z, alpha_des, impulse)
        if zn is None:
            break
        z = zn
    return _newton(sim, z, alpha_des, impulse, tol, max_newton, h)
