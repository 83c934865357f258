"""A plain-Python reference of one step of the compass gait walker: numpy + scipy's ``solve_ivp``.

This is the program a user would write instead of cgopt's C++ step simulator, and the benchmark's
point of comparison (bench/run_benchmarks.py, section "step"). It is written from the model's
description (docs/model.md: the model, its conventions and "A step"), not translated from the C++ code, so that
it is also an independent check of the physics:

- Swing dynamics from the Lagrangian of three point masses (legs' masses m at a from the toes, hip
  mass mh), coordinates theta1 (stance leg, absolute, counter-clockwise from +x) and theta2 (swing
  leg relative to the stance leg), hip torque on theta2.
- Passive phase until the stance leg is vertical (theta1 = pi/2), swing toe retracted; then the toe
  extends (below the ground: scuff) and the PD torque tau = kp (alpha_des - alpha) - kd dalpha acts.
- Heel strike: the swing toe crossing the ground downward ahead of the stance toe. At or behind it,
  or the legs crossing once the toe is extended (theta2 = pi, the swing toe then passes through the
  stance toe's point): a scuff.
- The impact map as a rigid-body impulse problem on the floating-base walker (toe position + two
  angles, 4 DOF): the leading toe stops (perfectly inelastic, no slip), the trailing toe leaves the
  ground freely, the toe-off impulse P acts at the trailing toe along its leg. That is conservation
  of angular momentum about the leading toe (with P's moment added) and of the trailing leg's about
  the hip, derived differently from the C++ code (which writes those two momenta directly).
- Toe-off: rewind the mesh state to its pre-collision state (inverting the impact map), apply P with
  the walker free of the ground, require the leading toe to still move into the ground (else:
  airborne), and strike again.

Scope: flat ground (height 0) only, which is what the benchmark uses. Events are located by
``solve_ivp``'s own root finding on its dense output (sign changes at step ends only), with the same
largest step (0.05 s) as cgopt's default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

HALF_PI = 0.5 * math.pi
SCUFF_TOLERANCE = 1e-6  # [m]: a strike this close to (or behind) the stance toe is a scuff


@dataclass(frozen=True)
class Walker:
    """Paper model (Byl & Tedrake 2008, Section II-A) and PD gains; SI units."""

    m: float = 2.0
    mh: float = 2.0
    a: float = 0.5
    b: float = 0.5
    g: float = 9.81
    kp: float = 100.0
    kd: float = 10.0
    max_step_time: float = 3.0  # [s] a step lasting longer fails (time_limit)
    toe_extension: str = "when_clear"  # or "at_vertical" (docs/model.md)

    @property
    def l(self) -> float:  # noqa: E743 (the leg length)
        return self.a + self.b


# ---------------------------------------------------------------------------------------------
# Kinematics of the floating-base walker: q = (x_toe, y_toe, theta1, theta2), trailing/stance toe
# at (x_toe, y_toe). Jacobians of the point masses and of the leading (swing) toe.


def _jacobians(w: Walker, th1: float, th2: float):
    """(masses, [J_i] 2x4 for the three point masses, J_lead 2x4, lead position relative to toe)."""
    phi = th1 + th2
    s1, c1, sp, cp = math.sin(th1), math.cos(th1), math.sin(phi), math.cos(phi)
    l, a, b = w.l, w.a, w.b
    # d/dtheta of (cos t, sin t) is (-sin t, cos t)
    J_stance = np.array([[1.0, 0.0, -a * s1, 0.0], [0.0, 1.0, a * c1, 0.0]])
    J_hip = np.array([[1.0, 0.0, -l * s1, 0.0], [0.0, 1.0, l * c1, 0.0]])
    J_swing = np.array([[1.0, 0.0, -l * s1 - b * sp, -b * sp], [0.0, 1.0, l * c1 + b * cp, b * cp]])
    J_lead = np.array([[1.0, 0.0, -l * s1 - l * sp, -l * sp], [0.0, 1.0, l * c1 + l * cp, l * cp]])
    lead = np.array([l * (c1 + cp), l * (s1 + sp)])
    return (w.m, w.mh, w.m), (J_stance, J_hip, J_swing), J_lead, lead


def _floating_mass_matrix(masses, jacobians) -> np.ndarray:
    M = np.zeros((4, 4))
    for mass, J in zip(masses, jacobians):
        M += mass * J.T @ J
    return M


def _impact_velocities(
    w: Walker, th1: float, th2: float, dth1: float, dth2: float, impulse: float
) -> tuple[float, float]:
    """Angular velocities (dtheta1, dtheta2), still in the pre-strike labelling, just after the
    leading toe strikes (and the trailing toe pushes off with `impulse` along its leg)."""
    masses, jacobians, J_lead, _ = _jacobians(w, th1, th2)
    M = _floating_mass_matrix(masses, jacobians)
    dq_minus = np.array([0.0, 0.0, dth1, dth2])  # the stance toe is pinned before the strike
    J_trail = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    push = impulse * np.array([math.cos(th1), math.sin(th1)])
    # [M  -J_lead^T] [dq+   ]   [M dq- + J_trail^T push]
    # [J_lead   0  ] [Lambda] = [0                     ]
    K = np.zeros((6, 6))
    K[:4, :4] = M
    K[:4, 4:] = -J_lead.T
    K[4:, :4] = J_lead
    rhs = np.zeros(6)
    rhs[:4] = M @ dq_minus + J_trail.T @ push
    sol = np.linalg.solve(K, rhs)
    return sol[2], sol[3]


def heel_strike(w: Walker, pre: tuple, impulse: float = 0.0) -> tuple:
    """Pre-collision state (x, th1, th2, dth1, dth2) -> post-collision state (legs swap roles)."""
    x, th1, th2, dth1, dth2 = pre
    d1, d2 = _impact_velocities(w, th1, th2, dth1, dth2, impulse)
    new_x = x + w.l * (math.cos(th1) + math.cos(th1 + th2))
    # New stance leg = old swing leg, pointing from the new stance toe to the hip: angle phi - pi.
    # New swing leg points from the hip to the old stance toe: angle th1 + pi, relative 2 pi - th2.
    return (new_x, th1 + th2 - math.pi, 2.0 * math.pi - th2, d1 + d2, -d2)


def rewind(w: Walker, post: tuple) -> tuple:
    """The pre-collision state whose heel strike (no toe-off) gives `post`."""
    x, th1, th2, dth1, dth2 = post
    pre_th1, pre_th2 = th1 + th2 - math.pi, 2.0 * math.pi - th2  # the relabelling is an involution
    # The impact map is linear in the velocities: assemble it column by column and invert it.
    A = np.zeros((2, 2))
    for j, e in enumerate(((1.0, 0.0), (0.0, 1.0))):
        d1, d2 = _impact_velocities(w, pre_th1, pre_th2, e[0], e[1], 0.0)
        A[:, j] = (d1 + d2, -d2)
    pre_d1, pre_d2 = np.linalg.solve(A, np.array([dth1, dth2]))
    pre_x = x - w.l * (math.cos(pre_th1) + math.cos(pre_th1 + pre_th2))
    return (pre_x, pre_th1, pre_th2, float(pre_d1), float(pre_d2))


def leading_toe_velocity_after_toe_off(w: Walker, pre: tuple, impulse: float) -> np.ndarray:
    """Velocity of the leading toe after the toe-off impulse alone, the walker free of the ground."""
    _, th1, th2, dth1, dth2 = pre
    masses, jacobians, J_lead, _ = _jacobians(w, th1, th2)
    M = _floating_mass_matrix(masses, jacobians)
    generalized = np.array([impulse * math.cos(th1), impulse * math.sin(th1), 0.0, 0.0])
    dq = np.array([0.0, 0.0, dth1, dth2]) + np.linalg.solve(M, generalized)
    return J_lead @ dq


def from_mesh(w: Walker, x1: float, x2: float, dth1: float, dth2: float) -> tuple:
    """Post-collision state with both toes on flat ground: stance toe at x1, swing toe at x1 + x2."""
    half = 0.5 * x2
    height = math.sqrt(w.l * w.l - half * half)  # hip above the midpoint of the toes
    th1 = math.atan2(height, half)  # stance toe -> hip
    phi = math.atan2(-height, half) % (2.0 * math.pi)  # hip -> swing toe
    return (x1, th1, phi - th1, dth1, dth2)


# ---------------------------------------------------------------------------------------------
# Swing phase


def _accelerations(w: Walker, th1, th2, dth1, dth2, tau):
    """Lagrange's equations M(q) ddq + C(q, dq) dq + G(q) = (0, tau) for the pinned stance toe."""
    l, a, b, m, mh, g = w.l, w.a, w.b, w.m, w.mh, w.g
    c2, s2 = math.cos(th2), math.sin(th2)
    cphi = math.cos(th1 + th2)
    # Kinetic energy 1/2 [(m a^2 + mh l^2 + m l^2) dth1^2 + m b^2 dphi^2 + 2 m l b cos(th2) dth1 dphi]
    M11 = m * a * a + mh * l * l + m * l * l + m * b * b + 2.0 * m * l * b * c2
    M12 = m * b * b + m * l * b * c2
    M22 = m * b * b
    # dM/dth2 dth2 dq - 1/2 d(dq^T M dq)/dq (M depends on th2 only)
    cor1 = -m * l * b * s2 * (2.0 * dth1 * dth2 + dth2 * dth2)
    cor2 = m * l * b * s2 * dth1 * dth1
    grav1 = g * ((m * a + mh * l + m * l) * math.cos(th1) + m * b * cphi)
    grav2 = g * m * b * cphi
    r1 = -cor1 - grav1
    r2 = tau - cor2 - grav2
    det = M11 * M22 - M12 * M12
    return (M22 * r1 - M12 * r2) / det, (M11 * r2 - M12 * r1) / det


def _passive_rhs(w: Walker):
    def f(t, y):
        dd1, dd2 = _accelerations(w, y[0], y[1], y[2], y[3], 0.0)
        return (y[2], y[3], dd1, dd2)

    return f


def _controlled_rhs(w: Walker, alpha_des: float):
    def f(t, y):
        tau = w.kp * (alpha_des - (y[1] - math.pi)) - w.kd * y[3]
        dd1, dd2 = _accelerations(w, y[0], y[1], y[2], y[3], tau)
        return (y[2], y[3], dd1, dd2)

    return f


def _event(fun, direction):
    fun.terminal = True
    fun.direction = direction
    return fun


def _passive_events(w: Walker):
    return [
        _event(lambda t, y: y[0] - HALF_PI, -1.0),  # gate: the stance leg passes vertical
        _event(lambda t, y: y[2], +1.0),  # the stance leg stops and falls backward
        _event(lambda t, y: w.l * math.sin(y[0]), -1.0),  # the hip reaches the ground
    ]


def _swing_toe(w: Walker, y):
    """Swing toe relative to the stance toe on flat ground: (dx, height)."""
    return (w.l * (math.cos(y[0]) + math.cos(y[0] + y[1])), w.l * (math.sin(y[0]) + math.sin(y[0] + y[1])))


def _retracted_events(w: Walker):
    return [
        _event(lambda t, y: min(_swing_toe(w, y)), +1.0),  # ahead of the stance toe and clear: extends
        _event(lambda t, y: y[0] - HALF_PI, +1.0),  # back over vertical: falls backward
        _event(lambda t, y: w.l * math.sin(y[0]), -1.0),  # hip on the ground
    ]


def _controlled_events(w: Walker):
    return [
        _event(lambda t, y: w.l * (math.sin(y[0]) + math.sin(y[0] + y[1])), -1.0),  # swing toe height
        _event(lambda t, y: y[0] - HALF_PI, +1.0),  # back over vertical: falls backward
        _event(lambda t, y: w.l * math.sin(y[0]), -1.0),  # hip on the ground
        _event(lambda t, y: y[1] - math.pi, +1.0),  # legs cross with the toe extended: scuff
    ]


@dataclass
class Integrator:
    method: str = "DOP853"
    rtol: float = 1e-8
    atol: float = 1e-9
    max_step: float = 0.05


def _integrate(fun, events, t0, y0, t_end, it: Integrator):
    """(status, event index or -1, t, y): status 'event', 'time_limit' or 'failure'."""
    sol = solve_ivp(
        fun,
        (t0, t_end),
        y0,
        method=it.method,
        rtol=it.rtol,
        atol=it.atol,
        max_step=it.max_step,
        events=events,
    )
    if sol.status == -1:
        return "failure", -1, sol.t[-1], sol.y[:, -1]
    if sol.status == 1:
        first, t_first = -1, math.inf
        for i, te in enumerate(sol.t_events):
            if len(te) and te[0] < t_first:
                first, t_first = i, te[0]
        return "event", first, t_first, sol.y_events[first][0]
    return "time_limit", -1, sol.t[-1], sol.y[:, -1]


@dataclass
class StepResult:
    ok: bool
    failure: str  # cgopt.STEP_FAILURES names: none, fell_backward, hip_hit_ground, time_limit, ...
    next: tuple | None = None  # post-collision state (x, th1, th2, dth1, dth2) if ok
    duration: float = 0.0
    distance: float = 0.0


def step(w: Walker, s: tuple, alpha_des: float, impulse: float, it: Integrator) -> StepResult:
    """One step from the post-collision (mesh) state s = (x, th1, th2, dth1, dth2)."""
    launch = s
    if impulse > 0.0:
        pre = rewind(w, s)
        v = leading_toe_velocity_after_toe_off(w, pre, impulse)
        if v[1] >= 0.0:  # flat ground: the normal is +y
            return StepResult(False, "airborne")
        launch = heel_strike(w, pre, impulse)
        launch = (s[0],) + launch[1:]
    y = np.array(launch[1:], dtype=float)
    t = 0.0
    if y[0] > HALF_PI:
        if y[2] >= 0.0:
            return StepResult(False, "fell_backward")
        status, ev, t, y = _integrate(_passive_rhs(w), _passive_events(w), 0.0, y, w.max_step_time, it)
        if status != "event":
            return StepResult(
                False, "time_limit" if status == "time_limit" else "integrator_failure", duration=t
            )
        if ev != 0:
            return StepResult(False, "fell_backward" if ev == 1 else "hip_hit_ground", duration=t)
        dx, height = _swing_toe(w, y)
        if w.toe_extension == "at_vertical":
            if height < 0.0:  # the swing toe extends: it must not extend into the ground
                return StepResult(False, "scuff", duration=t)
        elif not (dx > 0.0 and height > 0.0):  # retracted until ahead of the stance toe and clear
            status, ev, t, y = _integrate(
                _controlled_rhs(w, alpha_des), _retracted_events(w), t, y, w.max_step_time, it
            )
            if status != "event":
                return StepResult(
                    False, "time_limit" if status == "time_limit" else "integrator_failure", duration=t
                )
            if ev != 0:
                return StepResult(False, "fell_backward" if ev == 1 else "hip_hit_ground", duration=t)
    status, ev, t, y = _integrate(
        _controlled_rhs(w, alpha_des), _controlled_events(w), t, y, w.max_step_time, it
    )
    if status != "event":
        return StepResult(False, "time_limit" if status == "time_limit" else "integrator_failure", duration=t)
    if ev == 1:
        return StepResult(False, "fell_backward", duration=t)
    if ev == 2:
        return StepResult(False, "hip_hit_ground", duration=t)
    if ev == 3:
        return StepResult(False, "scuff", duration=t)
    dx = w.l * (math.cos(y[0]) + math.cos(y[0] + y[1]))
    if dx <= SCUFF_TOLERANCE:
        return StepResult(False, "scuff", duration=t)
    nxt = heel_strike(w, (s[0], y[0], y[1], y[2], y[3]))
    return StepResult(True, "none", nxt, t, nxt[0] - s[0])


def step_many(w: Walker, states, alpha_des: float, impulse: float, it: Integrator) -> list[StepResult]:
    return [step(w, tuple(s), alpha_des, impulse, it) for s in states]
