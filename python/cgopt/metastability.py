"""Metastability on stochastic terrain: mean first-passage time (MFPT) of the step-to-step chain.

The chain of a policy on the 3-D mesh (``cgopt.build_stochastic_transitions``) is substochastic on
the mesh nodes: Q[s, s'] is the probability that a step from node s lands (barycentrically) on s',
and 1 - sum_s' Q[s, s'] the probability that it falls (or leaves the mesh). Then (Byl & Tedrake,
"Metastable Walking Machines", IJRR 2009; docs/metastability.md):

- per-state MFPT m: the expected number of steps until the fall, counting the falling step,
  from (I - Q) m = 1 (scipy's sparse LU);
- lambda_2: the largest eigenvalue of Q (the second of the whole chain, whose first, 1, is the
  fall state's), its left eigenvector the quasi-stationary distribution (ARPACK through scipy);
  a walker that has mixed falls with probability 1 - lambda_2 per step: MFPT = 1 / (1 - lambda_2),
  which is exactly qsd . m;
- mixing time: 1 / ln(|lambda_2| / |lambda_3|) steps, the e-folding time of the transient
  toward the quasi-stationary distribution.

Policies (``solve_policy``): policy iteration on the sample-mixed rows, maximising either the
expected discounted distance (the paper's objective) or the expected number of steps before a
fall (reward 1 per step, gamma -> 1). The C++ value iteration works on deterministic 5-slot rows;
the mixed rows here have up to 5 K successors, and scipy's sparse solves are the well-kept tool.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


@dataclass
class StochasticMdp:
    """The stochastic MDP with its terrain samples merged (duplicate successors summed)."""

    P: sp.csr_matrix  # (nodes * actions, nodes): row node * actions + action
    fall: np.ndarray  # (nodes, actions): probability of the absorbing fall state
    distance: np.ndarray  # (nodes, actions): expected distance of the step [m]
    num_nodes: int
    num_actions: int


def stochastic_mdp(transitions) -> StochasticMdp:
    """Merges ``StochasticTransitions``' K sample rows per (node, action) into one sparse row.

    Each sample row's barycentric weights (float32 in the file) are renormalised to sum to 1 in
    float64, so a row's probabilities and its fall probability sum to 1 to rounding.
    """
    T = transitions.samples
    N, A, K = T.num_nodes, transitions.num_actions, transitions.num_samples
    succ = np.asarray(T.successor).reshape(N, A, K, 5)
    w = np.asarray(T.weight, dtype=np.float64).reshape(N, A, K, 5)
    q = np.asarray(transitions.sample_weight)
    falls = succ[..., 0] < 0
    total = w.sum(axis=-1, keepdims=True)
    w = np.divide(w, total, out=np.zeros_like(w), where=total > 0)
    prob = w * q[None, None, :, None]
    keep = (~falls)[..., None] & (prob > 0)
    rows = np.broadcast_to(np.arange(N * A).reshape(N, A, 1, 1), succ.shape)
    P = sp.csr_matrix((prob[keep], (rows[keep], succ[keep])), shape=(N * A, N))
    P.sum_duplicates()
    fall = (falls * q).sum(axis=-1)
    reward = np.asarray(T.reward).reshape(N, A, K)
    return StochasticMdp(P, fall, (reward * q).sum(axis=-1), N, A)


def policy_rows(mdp: StochasticMdp, policy) -> np.ndarray:
    """Row indices of P for a policy (an action per node)."""
    policy = np.asarray(policy, dtype=np.int64)
    if policy.shape != (mdp.num_nodes,):
        raise ValueError(f"policy: expected {mdp.num_nodes} actions (one per node), got shape {policy.shape}")
    if policy.min() < 0 or policy.max() >= mdp.num_actions:
        raise ValueError(f"policy: actions must lie in [0, {mdp.num_actions})")
    return np.arange(mdp.num_nodes) * mdp.num_actions + policy


def policy_chain(mdp: StochasticMdp, policy) -> sp.csr_matrix:
    """Q: the policy's substochastic step-to-step matrix over the mesh nodes."""
    return mdp.P[policy_rows(mdp, policy)].tocsr()


def _check_chain(Q) -> sp.csr_matrix:
    Q = sp.csr_matrix(Q, dtype=np.float64)
    n, m = Q.shape
    if n != m:
        raise ValueError(f"chain: Q must be square, got {Q.shape}")
    if Q.nnz and Q.data.min() < 0:
        raise ValueError("chain: Q has negative entries")
    rows = np.asarray(Q.sum(axis=1)).ravel()
    if rows.size and rows.max() > 1 + 1e-9:
        raise ValueError(f"chain: a row of Q sums to {rows.max()} > 1")
    return Q


def mfpt_per_state(Q, gamma: float = 1.0) -> np.ndarray:
    """Expected steps to the fall from each node, counting the falling step: (I - gamma Q) m = 1.

    With gamma < 1 the steps are discounted (m = sum_t gamma^t P(alive at t)), which bounds m by
    1 / (1 - gamma) where a closed set of nodes never falls. Raises ValueError if I - Q is singular
    (some nodes never fall) or the solution is not finite.
    """
    Q = _check_chain(Q)
    n = Q.shape[0]
    M = (sp.identity(n, format="csc") - gamma * Q).tocsc()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", spla.MatrixRankWarning)
            m = spla.spsolve(M, np.ones(n))
    except (RuntimeError, spla.MatrixRankWarning) as e:
        raise ValueError(f"mfpt: I - Q is singular ({e}): some nodes never fall; use gamma < 1") from None
    if not np.all(np.isfinite(m)) or m.min() < 1 - 1e-9:
        raise ValueError("mfpt: I - Q is (numerically) singular: some nodes never fall; use gamma < 1")
    return m


@dataclass
class Spectrum:
    lambda2: float  # largest eigenvalue of Q (second of the chain with the fall state)
    lambda3: float  # modulus of the next eigenvalue (0 if none)
    qsd: np.ndarray  # quasi-stationary distribution over the nodes (sums to 1)

    @property
    def mfpt(self) -> float:
        """1 / (1 - lambda_2): steps to the fall from the quasi-stationary distribution."""
        return math.inf if self.lambda2 >= 1 else 1.0 / (1.0 - self.lambda2)

    @property
    def mixing_time(self) -> float:
        """1 / ln(lambda_2 / |lambda_3|) steps: how fast a walk forgets where it started."""
        if self.lambda3 <= 0:
            return 0.0
        if self.lambda3 >= self.lambda2:
            return math.inf
        return 1.0 / math.log(self.lambda2 / self.lambda3)


def spectrum(Q, dense_below: int = 64) -> Spectrum:
    """lambda_2, |lambda_3| and the quasi-stationary distribution of Q (ARPACK; dense for small Q).

    Q is non-negative, so its largest eigenvalue is real with a non-negative left eigenvector
    (Perron-Frobenius); ARPACK's "largest magnitude" finds it.
    """
    Q = _check_chain(Q)
    n = Q.shape[0]
    if n < dense_below:
        vals, vecs = np.linalg.eig(Q.toarray().T)
    else:
        k = min(3, n - 2)
        vals, vecs = spla.eigs(Q.T.tocsr(), k=k, which="LM", tol=1e-12, maxiter=20 * n)
    order = np.argsort(-np.abs(vals))
    vals, vecs = vals[order], vecs[:, order]
    lam2 = float(vals[0].real)
    v = np.real(vecs[:, 0])
    v = v * np.sign(v.sum()) if v.sum() != 0 else np.abs(v)
    v = np.clip(v, 0.0, None)
    qsd = v / v.sum()
    lam3 = float(np.abs(vals[1])) if len(vals) > 1 else 0.0
    return Spectrum(lam2, lam3, qsd)


@dataclass
class MfptAnalysis:
    m: np.ndarray  # per-node MFPT [steps]
    spectrum: Spectrum
    fall: np.ndarray  # per-node fall probability of one step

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
            "mfpt_qsd_linear": float(s.qsd @ self.m),
            "mixing_time": s.mixing_time,
            "mfpt_max": float(self.m.max()),
            "fall_probability_qsd": float(s.qsd @ self.fall),
        }


def analyse(Q, gamma: float = 1.0) -> MfptAnalysis:
    """Per-state MFPT, spectrum and one-step fall probability of a chain Q."""
    Q = _check_chain(Q)
    fall = 1.0 - np.asarray(Q.sum(axis=1)).ravel()
    return MfptAnalysis(mfpt_per_state(Q, gamma), spectrum(Q), np.clip(fall, 0.0, 1.0))


@dataclass
class PolicySolution:
    policy: np.ndarray
    value: np.ndarray
    iterations: int


def solve_policy(
    mdp: StochasticMdp,
    objective: str = "distance",
    gamma: float = 0.99,
    initial=None,
    max_iterations: int = 200,
) -> PolicySolution:
    """Policy iteration on the merged rows: objective "distance" (expected discounted distance,
    the paper's) or "steps" (reward 1 per step, falling step included: with gamma -> 1 the value
    is the MFPT). Ties keep the current action, then go to the lowest index."""
    if objective == "distance":
        reward = mdp.distance
    elif objective == "steps":
        reward = np.ones((mdp.num_nodes, mdp.num_actions))
    else:
        raise ValueError(f"solve_policy: objective must be 'distance' or 'steps', got {objective!r}")
    if not 0 < gamma <= 1:
        raise ValueError(f"solve_policy: gamma must lie in (0, 1], got {gamma}")
    N, A = mdp.num_nodes, mdp.num_actions
    policy = np.argmax(reward, axis=1) if initial is None else np.asarray(initial, dtype=np.int64).copy()
    idx = np.arange(N)
    for it in range(1, max_iterations + 1):
        rows = policy_rows(mdp, policy)
        M = (sp.identity(N, format="csc") - gamma * mdp.P[rows]).tocsc()
        value = spla.spsolve(M, reward[idx, policy])
        if not np.all(np.isfinite(value)):
            raise ValueError("solve_policy: the policy's chain has nodes that never fall; use gamma < 1")
        q = reward + gamma * (mdp.P @ value).reshape(N, A)
        best = np.argmax(q, axis=1)
        scale = max(1.0, float(np.abs(value).max()))
        improve = q[idx, best] > q[idx, policy] + 1e-10 * scale
        if not improve.any():
            return PolicySolution(policy, value, it)
        policy = np.where(improve, best, policy)
    raise ValueError(f"solve_policy: no convergence in {max_iterations} iterations")


@dataclass
class MonteCarlo:
    mean: float  # mean steps to fall
    half_width: float  # 95 % confidence half-width (normal approximation)
    walks: int
    censored: int  # walks that reached max_steps (their counts make the mean a lower bound)
    speed: float  # total distance / total time [m/s]

    def as_dict(self) -> dict:
        return {
            "mc_mean": self.mean,
            "mc_ci95": [self.mean - self.half_width, self.mean + self.half_width],
            "mc_walks": self.walks,
            "mc_censored": self.censored,
            "mc_speed": self.speed,
        }


def summarise_walks(walks: dict, censored_code: int) -> MonteCarlo:
    """Mean steps to fall with its 95 % interval, from ``run_stochastic_walks``' arrays."""
    steps = np.asarray(walks["steps_to_fall"], dtype=np.float64)
    n = steps.size
    sd = steps.std(ddof=1) if n > 1 else 0.0
    time = float(np.sum(walks["time"]))
    return MonteCarlo(
        float(steps.mean()),
        1.959963984540054 * sd / math.sqrt(n),
        n,
        int(np.sum(np.asarray(walks["end"]) == censored_code)),
        float(np.sum(walks["distance"])) / time if time > 0 else 0.0,
    )
