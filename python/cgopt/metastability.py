"""Metastability on stochastic terrain: mean first-passage time (MFPT) of the step-to-step chain.

The chain of a policy on the 3-D mesh (``cgopt.build_stochastic_transitions``) is substochastic on
the mesh nodes: Q[s, s'] is the probability that a step from node s lands (barycentrically) on s',
and 1 - sum_s' Q[s, s'] the probability that it falls (or leaves the mesh). Then (Byl & Tedrake,
"Metastable Walking Machines", IJRR 2009; docs/metastability.md):

- per-state MFPT m: the expected number of steps until the fall, counting the falling step,
  from (I - Q) m = 1;
- lambda_2: the largest eigenvalue of Q (the second of the whole chain, whose first, 1, is the
  fall state's), its left eigenvector the quasi-stationary distribution; a walker that has mixed
  falls with probability 1 - lambda_2 per step: MFPT = 1 / (1 - lambda_2), which is exactly qsd . m;
- mixing time: 1 / ln(lambda_2 / |lambda_3|) steps, the e-folding time of the transient
  toward the quasi-stationary distribution.

The numerics are the C++ core's (cpp/include/cgopt/mdp/stochastic/stochastic_mdp.hpp and first_passage.hpp: the
merged rows, policy iteration, sparse LU, inverse and deflated power iteration), the same code
cg_solve runs for ``[terrain] type = stochastic``; this module names them for analysis and
bundles them (``analyse``, ``MfptAnalysis``, ``MonteCarlo``). Matrices are scipy.sparse csr_matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .vocabulary import StochasticObjective

#: The merged MDP: ``P`` ((nodes * actions) x nodes, row node * actions + action), ``fall`` and
#: ``distance`` (nodes x actions), ``num_nodes``, ``num_actions``.
StochasticMdp = _core.StochasticMdp
#: lambda2, lambda3, qsd, mfpt (1 / (1 - lambda2)), mixing_time.
Spectrum = _core.ChainSpectrum


def stochastic_mdp(transitions) -> StochasticMdp:
    """Merges ``StochasticTransitions``' K sample rows per (node, action) into one sparse row.

    Each sample row's barycentric weights (float32 in the file) are renormalised to sum to 1 in
    float64, so a row's probabilities and its fall probability sum to 1 to rounding.
    """
    return _core.merge_terrain_samples(transitions)


def policy_chain(mdp: StochasticMdp, policy):
    """Q: the policy's substochastic step-to-step matrix over the mesh nodes (csr_matrix)."""
    return _core.policy_chain(mdp, np.asarray(policy, dtype=np.int32))


def mfpt_per_state(Q, gamma: float = 1.0, solver: str = "sparse_lu") -> np.ndarray:
    """Expected steps to the fall from each node, counting the falling step: (I - gamma Q) m = 1.

    With gamma < 1 the steps are discounted (m = sum_t gamma^t P(alive at t)), which bounds m by
    1 / (1 - gamma) where a closed set of nodes never falls. Raises ValueError if I - Q is singular
    (some nodes never fall) or the solution is not finite, or if Q is not substochastic.
    """
    return np.asarray(_core.mfpt_per_state(Q, gamma, solver))


def chain_values(Q, reward, gamma: float = 1.0, solver: str = "sparse_lu") -> np.ndarray:
    """The expected sum of per-node rewards until the fall, from each node: (I - gamma Q) v = r.

    ``mfpt_per_state`` is r = 1; with r a node's expected step distance, v is the expected distance
    walked before the fall (``cgopt.stochastic_policy_ledger`` does this for distance and work).
    Raises ValueError as ``mfpt_per_state``, and for a reward not of Q's size or not finite.
    """
    return np.asarray(_core.chain_values(Q, np.asarray(reward, dtype=float), gamma, solver))


def spectrum(Q, solver: str = "sparse_lu") -> Spectrum:
    """lambda_2, |lambda_3| and the quasi-stationary distribution of Q.

    Q is non-negative, so its largest eigenvalue is real with a non-negative left eigenvector
    (Perron-Frobenius), and it is the eigenvalue closest to 1: inverse iteration on I - Q finds it.
    """
    return _core.chain_spectrum(Q, solver=solver)


class MfptAnalysis:
    """A chain's per-node MFPT ``m``, ``spectrum`` and one-step ``fall`` probability (C++
    ``analyse_chain``), with interpolation at a state and the summary numbers."""

    def __init__(self, analysis):
        self._a = analysis
        self.m = np.asarray(analysis.m)
        self.spectrum = analysis.spectrum
        self.fall = np.asarray(analysis.fall)

    def at(self, mesh, x2: float, dtheta1: float, dtheta2: float, history: float = 0.0) -> float:
        """Per-state MFPT interpolated barycentrically at a point of the stochastic mesh (0 outside);
        `history` is the X1m coordinate (``cgopt.history_coordinate`` of the previous drawn value)."""
        b = mesh.interpolate([history, x2, dtheta1, dtheta2])
        if b is None:
            return 0.0
        nodes, weights = b
        return float(np.dot(weights, self.m[nodes]))

    def as_dict(self) -> dict:
        s = self.spectrum
        return {
            "lambda2": s.lambda2,
            "lambda3": s.lambda3,
            "mfpt_eigen": s.mfpt,
            "mfpt_qsd_linear": self._a.mfpt_qsd,
            "mixing_time": s.mixing_time,
            "mfpt_max": self._a.mfpt_max,
            "fall_probability_qsd": self._a.fall_probability_qsd,
        }


def analyse(Q, gamma: float = 1.0, solver: str = "sparse_lu") -> MfptAnalysis:
    """Per-state MFPT, spectrum and one-step fall probability of a chain Q. ``solver``:
    ``sparse_lu`` (exact to rounding) or ``iterative`` (restarted GMRES, for chains whose LU fills in,
    such as the rimless wheel's 1-D chains of 10^4 nodes: cgopt.ChainSolver)."""
    return MfptAnalysis(_core.analyse_chain(Q, gamma, solver))


def solve_policy(
    mdp: StochasticMdp,
    objective: str = StochasticObjective.distance,
    gamma: float = 0.99,
    initial=None,
    max_iterations: int = 200,
):
    """Policy iteration on the merged rows: objective "distance" (expected discounted distance,
    the paper's) or "steps" (reward 1 per step, falling step included: with gamma -> 1 the value
    is the MFPT). Ties keep the current action, then go to the lowest index. Returns ``policy``,
    ``value`` and ``iterations``."""
    initial = [] if initial is None else np.asarray(initial, dtype=np.int32)
    return _core.solve_stochastic_policy(mdp, objective, gamma, initial, max_iterations)


@dataclass
class MonteCarlo:
    mean: float  # mean steps to fall
    half_width: float  # 95 % confidence half-width (normal approximation)
    walks: int
    censored: int  # walks that reached max_steps (their counts make the mean a lower bound)
    speed: float  # total distance / total time [m/s]
    distance: float = 0.0  # total distance of the walks counted [m]
    positive_work: float = 0.0  # their total positive actuator work [J]

    def cost_of_transport(self, model) -> float:
        """The walks' pooled mechanical cost of transport, positive work / (M g distance)."""
        if self.distance <= 0.0:
            return float("nan")
        return self.positive_work / (model.total_mass * model.g * self.distance)

    def as_dict(self) -> dict:
        return {
            "mc_mean": self.mean,
            "mc_ci95": [self.mean - self.half_width, self.mean + self.half_width],
            "mc_walks": self.walks,
            "mc_censored": self.censored,
            "mc_speed": self.speed,
        }


def summarise_walks(walks: dict, *, skip: int = 0) -> MonteCarlo:
    """Mean steps to fall with its 95 % interval, from ``run_stochastic_walks``' arrays. With
    ``skip`` = k: of the walks standing after k steps, their steps beyond k (once k is a few mixing
    times, a Monte Carlo estimate of 1 / (1 - lambda2))."""
    s = _core.summarise_walks(walks, skip=skip)
    return MonteCarlo(s.mean, s.half_width, s.walks, s.censored, s.speed, s.distance, s.positive_work)
