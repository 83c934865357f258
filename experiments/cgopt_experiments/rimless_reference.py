"""The exact reference for the rimless wheel's chain (docs/rimless_wheel.md): the integral equation
that the mean first-passage time satisfies on random slopes,

    m(w) = 1 + integral over the surviving slopes g of p(g) m(f(w, g)) dg,

solved on a fine grid of w, independently of the mesh code (no cgopt.Mesh, no transitions, no
chain): NumPy/SciPy only. The step-to-step map f is written out here again on purpose, from the
formulas of docs/rimless_wheel.md, so that the C++ map is checked as well (tests/python).

Two discretisations of the slope density p (g ~ N(mu, sigma), g > 0 downhill):

- ``fine``: for each w, Gauss-Legendre panels over the surviving slopes [g_min(w), mu + 10 sigma]
  (g_min(w): the slope below which the wheel cannot vault the stance spoke), the weights rescaled
  so that they sum exactly to the survival probability 1 - Phi((g_min(w) - mu) / sigma): the
  continuous density;
- ``samples``: the K points and weights the chain uses (cgopt.terrain_samples), each surviving or
  not: the same p as the chain, so the difference to the chain is the mesh's interpolation alone.

m between grid points: local cubic Lagrange interpolation (error O(h^4) where m is smooth, as it is
with the continuous density); the grid spans [0, w_max], and states beyond w_max (none with the
default box, which the map leaves invariant) are falls, as the chain counts them. With K samples m
jumps wherever a sample's survival switches (at w_k with w_k^2 = the vault need of slope g_k, and
at the preimages of those points), so any grid method, this one and the chain, converges only as
O(h) there: the ``samples`` reference is accurate to about 0.1 % at 4000 nodes (docs/rimless_wheel.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.special import ndtr


@dataclass(frozen=True)
class Wheel:
    """The rimless wheel: n spokes of length l [m], gravity g [m/s^2], push energy e [J/kg]."""

    spokes: int = 8
    leg_length: float = 1.0
    gravity: float = 9.81
    push: float = 0.0

    @property
    def alpha(self) -> float:
        return math.pi / self.spokes

    def vault_omega_squared(self, gamma):
        """The omega^2 (after the push) needed to pass the top on slope gamma [rad] (0 if none)."""
        gamma = np.asarray(gamma, dtype=float)
        t0, t1 = gamma - self.alpha, gamma + self.alpha
        top = np.clip(0.0, t0, t1)
        need = 2.0 * self.gravity / self.leg_length * (np.cos(top) - np.cos(t0))
        return np.where(t0 < 0.0, need, 0.0)

    def step(self, omega, gamma):
        """(survives, next omega) of one step from omega on slope gamma (arrays broadcast)."""
        omega, gamma = np.broadcast_arrays(np.asarray(omega, float), np.asarray(gamma, float))
        l, g = self.leg_length, self.gravity
        w2 = omega**2 + 2.0 * self.push / l**2
        t0 = gamma - self.alpha
        survives = np.where(t0 < 0.0, w2 > self.vault_omega_squared(gamma), (w2 > 0.0) | (t0 > 0.0))
        minus2 = w2 + 4.0 * g / l * math.sin(self.alpha) * np.sin(gamma)
        nxt = math.cos(2.0 * self.alpha) * np.sqrt(np.maximum(minus2, 0.0))
        return survives, nxt

    def fixed_point(self, gamma: float) -> float:
        c2 = math.cos(2.0 * self.alpha) ** 2
        k = 2.0 * self.push / self.leg_length**2
        k += 4.0 * self.gravity / self.leg_length * math.sin(self.alpha) * math.sin(gamma)
        return math.sqrt(c2 * k / (1.0 - c2))

    def invariant_omega_max(self) -> float:
        """The fixed point on a vertical drop (gamma = 90 deg): no step from [0, w] leaves [0, w]."""
        return self.fixed_point(math.pi / 2)

    def min_surviving_slope(self, omega, lo: float = -1.5, hi: float = 1.5, iterations: int = 80):
        """g_min(w): the wheel vaults on every slope above it (the need falls as the slope grows)."""
        omega = np.asarray(omega, dtype=float)
        w2 = omega**2 + 2.0 * self.push / self.leg_length**2
        a = np.full(omega.shape, lo)
        b = np.full(omega.shape, hi)
        for _ in range(iterations):
            mid = 0.5 * (a + b)
            ok = w2 > self.vault_omega_squared(mid)
            b = np.where(ok, mid, b)
            a = np.where(ok, a, mid)
        return b


def cubic_weights(x, grid_min: float, h: float, n: int):
    """Local cubic Lagrange interpolation on a uniform grid: for each x, 4 node indices and weights
    (near the ends the stencil shifts inwards; x outside [min, max] gets no nodes: NaN index)."""
    x = np.asarray(x, dtype=float)
    s = (x - grid_min) / h
    inside = (s >= 0.0) & (s <= n - 1)
    base = np.clip(np.floor(s).astype(np.int64) - 1, 0, n - 4)
    t = s - base  # position within the 4-node stencil, nodes at 0, 1, 2, 3
    w = np.empty(x.shape + (4,))
    w[..., 0] = -(t - 1) * (t - 2) * (t - 3) / 6.0
    w[..., 1] = t * (t - 2) * (t - 3) / 2.0
    w[..., 2] = -t * (t - 1) * (t - 3) / 2.0
    w[..., 3] = t * (t - 1) * (t - 2) / 6.0
    idx = base[..., None] + np.arange(4)
    return inside, idx, w


def _gauss_legendre_panels(lo, hi, panels: int, points: int):
    """Nodes and weights of `panels` Gauss-Legendre panels of `points` points on each [lo_i, hi_i]."""
    x, w = np.polynomial.legendre.leggauss(points)
    edges = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, panels + 1)[None, :]
    a, b = edges[:, :-1], edges[:, 1:]
    nodes = 0.5 * (a + b)[..., None] + 0.5 * (b - a)[..., None] * x
    weights = 0.5 * (b - a)[..., None] * w
    r = lo.shape[0]
    return nodes.reshape(r, -1), weights.reshape(r, -1)


@dataclass
class Reference:
    omega: np.ndarray  # the grid [rad/s]
    mfpt: np.ndarray  # m at the grid nodes [steps]

    def at(self, omega0: float) -> float:
        h = self.omega[1] - self.omega[0]
        inside, idx, w = cubic_weights(np.array([omega0]), self.omega[0], h, len(self.omega))
        if not inside[0]:
            raise ValueError(f"omega0 = {omega0} lies outside the grid")
        return float(w[0] @ self.mfpt[idx[0]])


def solve_mfpt(
    wheel: Wheel,
    mean_deg: float,
    sd_deg: float,
    nodes: int = 4000,
    omega_max: float | None = None,
    samples: tuple[np.ndarray, np.ndarray] | None = None,
    panels: int = 40,
    points: int = 8,
) -> Reference:
    """m(w) on `nodes` grid points over [0, omega_max] (default: the invariant box).

    mean_deg, sd_deg: the slope g ~ N(mean, sd) in degrees, g > 0 downhill. samples: (g_k [rad],
    w_k) to use the chain's K-point discretisation instead of the continuous density.
    """
    omega_max = wheel.invariant_omega_max() if omega_max is None else omega_max
    grid = np.linspace(0.0, omega_max, nodes)
    h = grid[1] - grid[0]
    mu, sd = math.radians(mean_deg), math.radians(sd_deg)
    if samples is not None:
        g = np.broadcast_to(np.asarray(samples[0], float), (nodes, len(samples[0])))
        pw = np.broadcast_to(np.asarray(samples[1], float), g.shape)
        survives, nxt = wheel.step(grid[:, None], g)
        pw = np.where(survives, pw, 0.0)
    else:
        if sd <= 0.0:
            raise ValueError("the continuous density needs sd > 0 (use samples for sd = 0)")
        lo = np.maximum(wheel.min_surviving_slope(grid), mu - 10.0 * sd)
        hi = np.full(nodes, mu + 10.0 * sd)
        lo = np.minimum(lo, hi)
        g, qw = _gauss_legendre_panels(lo, hi, panels, points)
        density = np.exp(-0.5 * ((g - mu) / sd) ** 2) / (sd * math.sqrt(2.0 * math.pi))
        pw = qw * density
        # The surviving mass exactly: 1 - Phi((g_min - mu) / sd) (0 where even mu + 10 sd fails).
        target = ndtr((mu - lo) / sd) - ndtr(-10.0)
        total = pw.sum(axis=1)
        pw = pw * np.where(total > 0.0, target / np.where(total > 0.0, total, 1.0), 0.0)[:, None]
        survives, nxt = wheel.step(grid[:, None], g)
        pw = np.where(survives, pw, 0.0)
    inside, idx, w = cubic_weights(nxt, 0.0, h, nodes)
    pw = np.where(inside, pw, 0.0)  # beyond omega_max: a fall, as the chain counts it
    rows = np.broadcast_to(np.arange(nodes)[:, None, None], idx.shape)
    vals = pw[..., None] * w
    cols = np.where(inside[..., None], idx, 0)
    if nodes <= 5000:  # dense: the kernel reaches across the grid, so a sparse LU would fill in anyway
        A = np.zeros((nodes, nodes))
        np.add.at(A, (rows.ravel(), cols.ravel()), vals.ravel())
        m = np.linalg.solve(np.eye(nodes) - A, np.ones(nodes))
    else:
        A = sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), (nodes, nodes))
        m = spla.spsolve((sp.identity(nodes, format="csc") - A.tocsc()), np.ones(nodes))
    return Reference(grid, np.asarray(m))
