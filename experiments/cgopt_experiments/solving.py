"""Transitions, solutions and trials for the studies: one place that builds, caches, solves and walks.

Transitions come from a :class:`TransitionsStore`: a folder holding one cache file per
configuration, ``<folder>/<first 20 hex digits of sha1(identity)>.trn`` (``identity`` is
``cgopt.transitions_identity``: everything the rows depend on, cgopt's version included). Each file
is loaded or built by ``cgopt.obtain_transitions``, the C++ cache that ``cg_solve``'s build stage
uses (cpp/include/cgopt/job/transitions_cache.hpp): a file is used only if its identity matches
and it is intact, else it is rebuilt; a build keeps its checkpoint in ``<file>.partial`` and
resumes from it bit-identically; the memory and disk are checked first and the file is locked.

Besides the folder, a store keeps the most recently used transitions in memory, up to a byte budget,
so that studies of one run that need the same transitions (the strategies, interpolation, one-step
and ledger studies share several) build them once even without a folder.

Every number comes from the core (``obtain_transitions``, ``value_iteration``, ``run_trial``,
``trial_metrics``); this module only chooses what to call.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

import cgopt

from .vocabulary import failure_name, mesh_spec, model_params


def log(msg: str) -> None:
    """A time-stamped progress line on stdout."""
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def quiet(msg: str) -> None:
    """A log that says nothing."""


@dataclass
class Obtained:
    """Where one request for transitions was served from, and what it cost."""

    identity_sha1: str
    rows: int
    source: str  #: memory | cache | built | resumed
    seconds: float  #: building or loading (wall clock)
    cpu_seconds: float  #: the process's CPU time meanwhile (every thread's)
    label: str = ""  #: who asked (the study's description of the case)


class TransitionsStore:
    """Transitions by identity: from memory, else from a cache folder's file or built
    (``cgopt.obtain_transitions``, see the module's docstring).

    folder: the cache folder (None: no files). memory_bytes: how many bytes of transitions to keep
    in memory between requests (the least recently used are dropped first; 0: none). threads: the
    build's OpenMP threads (0: OpenMP's default, every core). Every request is recorded in
    ``requests`` (an :class:`Obtained`), so a run can say where its time went.
    """

    def __init__(
        self,
        folder: Path | None = None,
        memory_bytes: int = 0,
        threads: int = 0,
        log_fn: Callable[[str], None] = log,
    ):
        self.folder = Path(folder) if folder is not None else None
        self.memory_bytes = int(memory_bytes)
        self.threads = threads
        self.log = log_fn
        self.requests: list[Obtained] = []
        self._memory: OrderedDict[str, cgopt.Transitions] = OrderedDict()

    def path_of(self, identity: str) -> Path | None:
        """The cache file of an identity (None without a folder)."""
        if self.folder is None:
            return None
        return self.folder / (hashlib.sha1(identity.encode()).hexdigest()[:20] + ".trn")

    def obtain(self, model, control, terrain, spec, actions, simulator=None, label: str = ""):
        """The transitions of this configuration (cgopt.Transitions)."""
        simulator = simulator if simulator is not None else cgopt.SimulatorParams()
        identity = cgopt.transitions_identity(model, control, terrain, simulator, spec, actions)
        sha = hashlib.sha1(identity.encode()).hexdigest()
        t0, c0 = time.perf_counter(), time.process_time()
        T, source = self._memory.get(identity), "memory"
        if T is not None:
            self._memory.move_to_end(identity)
        else:
            T, source = self._from_folder_or_built(
                model, control, terrain, spec, actions, simulator, identity
            )
        self._remember(identity, T)
        self.requests.append(
            Obtained(
                sha[:20], int(T.num_rows), source, time.perf_counter() - t0, time.process_time() - c0, label
            )
        )
        return T

    def _from_folder_or_built(self, model, control, terrain, spec, actions, simulator, identity: str):
        path = self.path_of(identity)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
        T, info = cgopt.obtain_transitions(
            model,
            control,
            terrain,
            spec,
            actions,
            simulator=simulator,
            cache=path,
            threads=self.threads,
            log=self.log,
        )
        return T, info["source"]

    def _remember(self, identity: str, T) -> None:
        if self.memory_bytes <= 0:
            return
        self._memory[identity] = T
        self._memory.move_to_end(identity)
        while (
            len(self._memory) > 1 and sum(t.memory_bytes for t in self._memory.values()) > self.memory_bytes
        ):
            self._memory.popitem(last=False)

    def forget(self) -> None:
        """Drop the transitions held in memory."""
        self._memory.clear()


@dataclass
class Context:
    """What every study of one run shares: the walker with the run's contact conventions, where
    transitions come from, how many top-value starts a trial tries, and the log."""

    model: object = field(default_factory=model_params)  #: cgopt.ModelParams
    store: TransitionsStore = field(default_factory=TransitionsStore)
    starts_top: int = 5  #: trials start from the best of this many highest-value nodes
    log: Callable[[str], None] = log

    @property
    def conventions(self) -> dict:
        """The model's contact conventions, {'toe_extension': ..., 'toe_off': ...} (docs/model.md)."""
        return {"toe_extension": self.model.toe_extension, "toe_off": self.model.toe_off}

    def with_conventions(self, toe_extension: str | None = None, toe_off: str | None = None) -> Context:
        """The same context with other contact conventions (None: keep this one's)."""
        c = self.conventions
        return replace(self, model=model_params(toe_extension or c["toe_extension"], toe_off or c["toe_off"]))


# ---------------------------------------------------------------------------------------------
# Solving


@dataclass
class Solved:
    """One solved MDP: its inputs, transitions, solution, policy table and a simulator."""

    terrain: object
    control: object
    actions: object
    spec: object
    T: object
    sol: object
    table: object
    sim: object
    gamma: float

    @property
    def model(self):
        return self.sim.model


def solve(
    ctx: Context, terrain, control, actions, counts, gamma: float = 0.99, T=None, label: str = ""
) -> Solved:
    """Transitions (from ctx.store unless given), value iteration (tol 1e-6) and the policy table."""
    spec = mesh_spec(counts)
    if T is None:
        T = ctx.store.obtain(ctx.model, control, terrain, spec, actions, label=label)
    sol = cgopt.value_iteration(T, cgopt.SolverParams(gamma=gamma, tol=1e-6))
    table = cgopt.PolicyTable(spec, actions, list(sol.policy), list(sol.value), gamma)
    sim = cgopt.StepSimulator(ctx.model, control, terrain)
    return Solved(terrain, control, actions, spec, T, sol, table, sim, gamma)


def top_nodes(sol, k: int) -> np.ndarray:
    """The k nodes of largest value, best first."""
    v = np.asarray(sol.value)
    k = min(k, v.size)
    idx = np.argpartition(-v, k - 1)[:k]
    return idx[np.argsort(-v[idx])]


def start_state(s: Solved, node: int):
    """The post-collision state of a mesh node."""
    c = cgopt.Mesh(s.spec).node_coords(np.array([node], dtype=np.int64))[0]
    return cgopt.WalkerState.from_mesh(s.model, s.terrain, *[float(v) for v in c])


#: The studies' short controller labels (their tables' column names) -> cgopt's controller kinds
#: (docs/controllers.md).
CONTROLLER_KIND = {
    "barycentric": cgopt.ControllerKind.policy_barycentric,
    "barycentric_raw": cgopt.ControllerKind.policy_barycentric_raw,
    "nearest": cgopt.ControllerKind.policy_nearest,
    "lookahead": cgopt.ControllerKind.value_lookahead,
}


def controller(s: Solved, label: str):
    """The controller of the solved MDP that a study's label (CONTROLLER_KIND) names."""
    if label not in CONTROLLER_KIND:
        raise ValueError(f"unknown controller {label!r}; allowed: {', '.join(CONTROLLER_KIND)}")
    kind = CONTROLLER_KIND[label]
    if kind == cgopt.ControllerKind.value_lookahead:
        return cgopt.value_lookahead_controller(s.sim, s.table)
    return cgopt.policy_controller(s.model, s.terrain, s.table, kind)


def trial_summary(trial, terrain) -> dict:
    """A trial's metrics (cgopt.trial_metrics) in table units: s, m, cm, deg."""
    m = cgopt.trial_metrics(trial, terrain)
    return {
        "time_s": m.time,
        "steps": m.steps,
        "distance_m": m.distance,
        "failure": m.failure,
        "step_height_sd_cm": 100 * m.step_height_sd,
        "step_length_mean_cm": 100 * m.step_length_mean,
        "alpha_sd_deg": math.degrees(m.alpha_sd),
        "alpha_des_sd_deg": math.degrees(m.alpha_des_sd),
        "alpha_des_mean_deg": math.degrees(m.alpha_des_mean),
    }


def best_trial(s: Solved, kind: str, duration: float, k: int, record: bool = False):
    """Trials of one controller from the k highest-value nodes, best first, stopping at the first that
    walks the whole duration: (the argmax node's trial, (node, the longest trial)). record: the
    longest is run again with its trajectory."""
    ctl = controller(s, kind)
    best, first = None, None
    for n in top_nodes(s.sol, k):
        tr = cgopt.run_trial(s.sim, start_state(s, int(n)), ctl, cgopt.TrialParams(duration=duration))
        if first is None:
            first = tr
        if best is None or (tr.time, tr.distance) > (best[1].time, best[1].distance):
            best = (int(n), tr)
        if not tr.fell:
            break
    if record:
        tr = cgopt.run_trial(
            s.sim, start_state(s, best[0]), ctl, cgopt.TrialParams(duration=duration, record_trajectory=True)
        )
        best = (best[0], tr)
    return first, best


def viable_nodes(T) -> np.ndarray:
    """Per node: some action completes a step (bool)."""
    return (np.asarray(T.outcome) == 0).any(axis=1)


def valid_node_count(T) -> int:
    """Nodes that are outcomes of a heel strike (not INVALID_NODE)."""
    return int((np.asarray(T.outcome)[:, 0] != cgopt.INVALID_NODE).sum())


def walking_node_count(s: Solved) -> int:
    """Size of the discretized policy's walking set."""
    return int(np.asarray(cgopt.walking_set(s.T, list(s.sol.policy))).sum())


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
    """'none 40%, scuff 30%, ...' (the `top` largest)."""
    items = sorted(b.items(), key=lambda kv: -kv[1])[:top]
    return ", ".join(f"{k} {100 * v:.0f}%" for k, v in items)


def count_text(counts: dict, skip=()) -> str:
    """'a 3, b 1' from {'b': 1, 'a': 3}, sorted by name."""
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()) if k not in skip)
