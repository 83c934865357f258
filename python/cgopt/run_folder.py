"""Run folders from Python: load a configuration, run it, load the results back, plot them.

The same INI file drives ``cg_solve`` and :func:`run`; both call the C++ pipeline
(``cgopt._core.run_config``), so the same configuration gives the same files.

``cgopt-plot-run RUN_DIR [--gif]`` (:func:`main`; scripts/run.sh calls it after cg_solve) draws a
run folder's figures into it: footholds.png (the walk on its terrain), states.png (the trial's dynamic
states), the value, policy and walking-set slices at the trial's most visited (X3m, X4m) when the run
solved (on a refined mesh, [mesh] refine: mesh_leaves.png, its leaf boxes on that slice, instead),
and walker.gif with --gif; for [terrain] type = stochastic, qsd.png (the policy's quasi-stationary
distribution; a refined chain: mesh_leaves.png) and walks.png (the walks' survival against the
chain's prediction).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _core


def load_config(path) -> _core.Config:
    """Parse a configuration file (raises cgopt.ConfigError naming the file, line and key); warns
    when the file sets no key (an empty file runs every built-in default)."""
    config = _core.Config.load(str(path))
    if config.keys_set == 0:
        warnings.warn(
            f"{path} sets no key: every key takes its built-in default (cg_solve --defaults lists the keys)",
            stacklevel=2,
        )
    return config


def run(config, output_dir=None, stage: str = "all", threads: int = 0, verbosity: int = 0) -> RunFolder:
    """Run the pipeline (stage: all | build | solve | simulate) and load the run folder."""
    if not isinstance(config, _core.Config):
        config = load_config(config)
    out = str(output_dir) if output_dir is not None else config.output_dir
    _core.run_config(config, out, stage, threads, verbosity)
    return load_run(out)


@dataclass
class RunFolder:
    """What a run wrote; arrays are None when their stage did not run."""

    path: Path
    config: _core.Config
    summary: dict
    value: np.ndarray | None = None  #: J per node [m]
    policy: np.ndarray | None = None  #: action index per node
    walking: np.ndarray | None = None  #: bool per node
    residuals: np.ndarray | None = None  #: Bellman residual per greedy sweep
    steps: dict = field(default_factory=dict)  #: steps.csv columns as arrays

    @property
    def terrain(self):
        return self.config.terrain()

    def transitions(self):
        """The cached transitions, verified against this configuration."""
        cfg = self.config
        identity = _core.transitions_identity(
            cfg.model, cfg.control, cfg.terrain(), cfg.simulator, cfg.mesh, cfg.actions
        )
        return _core.Transitions.load(str(self.path / "transitions.trn"), identity)

    def footholds(self) -> np.ndarray:
        """Stance-toe x of every foothold of the trial (the last step's landing included)."""
        # the compass gait's steps.csv has step_length, a walker trial's (walker_trial_csv) distance
        length = self.steps["step_length"] if "step_length" in self.steps else self.steps["distance"]
        x, ok = self.steps["x"], self.steps["ok"]
        if len(x) == 0:
            return x
        last = x[-1] + length[-1] if ok[-1] else x[-1]
        return np.append(x, last) if ok[-1] else x.copy()


def load_run(path) -> RunFolder:
    path = Path(path)
    config = _core.Config.load(str(path / "config.resolved.ini"))
    summary = json.loads((path / "summary.json").read_text())
    run = RunFolder(path=path, config=config, summary=summary)
    for name in ("value", "policy", "walking", "residuals"):
        f = path / f"{name}.npy"
        if f.exists():
            setattr(run, name, np.load(f))
    if run.walking is not None:
        run.walking = run.walking.astype(bool)
    csv = path / "steps.csv"
    if csv.exists():
        table = np.genfromtxt(csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
        table = np.atleast_1d(table)
        run.steps = {n: np.asarray(table[n]) for n in table.dtype.names}
        run.steps["ok"] = run.steps["ok"].astype(bool)
    return run


def replay_trial(run: RunFolder | str | Path):
    """The run's trial again, with its trajectory (cgopt.TrialResult).

    The simulate stage keeps the trial's steps (steps.csv), not its continuous motion. This walks
    the same walker, terrain and integrator ([model], [terrain], [simulator] of the run's
    configuration) from the same start ([initial], or the node `summary.json` names as the start)
    with the actions steps.csv recorded, one per step, through the same C++ trial code with the
    trajectory recorded. steps.csv stores the actions to 12 digits, so the replay can differ from
    the run at rounding level; ValueError if its footholds or outcome do not match steps.csv.
    """
    if not isinstance(run, RunFolder):
        run = load_run(run)
    if not run.steps or len(run.steps["x"]) == 0:
        raise ValueError(f"{run.path}: no trial steps (steps.csv): was the simulate stage run?")
    cfg, terrain = run.config, run.terrain
    sim = _core.StepSimulator(cfg.model, cfg.control, terrain, cfg.simulator)
    node = run.summary.get("trial", {}).get("start_node")
    if node is not None and "refine" in run.summary:  # a node of the refined mesh
        start = np.load(run.path / "mesh_nodes.npy")[node]
    elif node is not None:
        start = _core.Mesh(cfg.mesh).node_coords(np.array([node], dtype=np.int64))[0]
    else:
        start = cfg.initial.as_array()
    s0 = _core.WalkerState.from_mesh(cfg.model, terrain, *[float(v) for v in start])
    actions = [_core.Action(float(a), float(p)) for a, p in zip(run.steps["alpha_des"], run.steps["impulse"])]
    taken = iter(actions)
    params = _core.TrialParams(
        duration=cfg.trial.duration,
        max_steps=len(actions),
        record_trajectory=True,
        trajectory_dt=cfg.trial.trajectory_dt,
    )
    trial = _core.run_trial(sim, s0, lambda state: next(taken), params)
    x = np.array([st.outcome.start.x for st in trial.steps])
    recorded = run.steps["x"]
    if (
        len(x) != len(recorded)
        or not np.allclose(x, recorded, rtol=0, atol=1e-6)
        or bool(trial.steps[-1].outcome.ok) != bool(run.steps["ok"][-1])
    ):
        raise ValueError(
            f"{run.path}: the replayed trial ({len(x)} steps) does not match steps.csv "
            f"({len(recorded)} steps)"
        )
    return trial


def plot_run(
    run: RunFolder | str | Path, out_dir=None, states: bool = False, gif: bool = False
) -> list[Path]:
    """The standard figures of a run folder as PNGs: the walk on its terrain (footholds.png), and the
    value, policy and walking-set slices when the run solved (a refined mesh's leaf boxes,
    mesh_leaves.png, instead); with states, the trial's dynamic states
    (states.png, the first 10 s); with gif, an animation of the walker (walker.gif, the first 15 s at
    10 frames per second). Both replay the trial (:func:`replay_trial`). out_dir (default: the run
    folder) is created if missing."""
    from . import plots

    if not isinstance(run, RunFolder):
        run = load_run(run)
    out = Path(out_dir) if out_dir is not None else run.path
    out.mkdir(parents=True, exist_ok=True)
    if "stochastic" in run.summary:
        return _plot_stochastic_run(run, out)
    written = []
    if run.summary.get("model", {}).get("walker") == "rimless_wheel":
        # the wheel on a deterministic terrain: its footholds (no compass-gait slices or replay)
        if run.steps:
            fig = plots.plot_walk(run.terrain, run.footholds(), title=_walk_title(run))
            written.append(out / "footholds.png")
            fig.savefig(written[-1], dpi=100)
        return written
    if run.steps:
        fig = plots.plot_walk(run.terrain, run.footholds(), title=_walk_title(run))
        written.append(out / "footholds.png")
        fig.savefig(written[-1], dpi=100)
    if run.value is not None and "refine" in run.summary:  # the MDP on a refined mesh ([mesh] refine)
        written.append(_plot_refined_leaves(run, out, plots))
    elif run.value is not None:
        written += _plot_slices(run, out, plots)
    if run.steps and (states or gif):
        trial = replay_trial(run)
        if states:
            t = run.summary.get("trial", {})
            title = f"{t.get('controller', 'trial')}: {trial.time:.1f} s, {trial.successful_steps} steps" + (
                f", fell: {trial.failure}" if trial.fell else ""
            )
            fig = plots.plot_dynamic_states(trial, t_range=(0.0, min(trial.time, 10.0)), title=title)
            written.append(out / "states.png")
            fig.savefig(written[-1], dpi=100)
        if gif:
            written.append(out / "walker.gif")
            plots.animate_walker(
                run.config.model, run.terrain, trial, written[-1], fps=10, max_frames=150, dpi=60
            )
    return written


@dataclass
class VisitedVelocities:
    """The (X3m, X4m) mesh node pair a trial's steps start nearest to most often."""

    dtheta1: float  #: X3m of the pair [rad/s]
    dtheta2: float  #: X4m of the pair [rad/s]
    steps: np.ndarray  #: per trial step: its start is nearest to this pair (bool)


def most_visited_velocities(run: RunFolder) -> VisitedVelocities | None:
    """The (X3m, X4m) node pair that the most trial steps start nearest to (each step's start state
    from steps.csv, snapped to its nearest mesh node by the C++ Mesh); None without steps."""
    if not run.steps or len(run.steps["x"]) == 0:
        return None
    spec = run.config.mesh
    mesh = _core.Mesh(spec)
    x1 = np.asarray(run.terrain.wrap(run.steps["x"]), dtype=float).reshape(-1)
    points = np.column_stack([x1, run.steps["x2"], run.steps["dtheta1"], run.steps["dtheta2"]])
    nodes = np.array([mesh.nearest_node([float(v) for v in p]) for p in points])
    inside = nodes >= 0
    if not inside.any():
        return None
    shape = tuple(reversed(list(spec.count)))  # node = i0 + n0 (i1 + n1 (i2 + n2 i3))
    i3, i2, _, _ = np.unravel_index(nodes[inside], shape)
    pairs, counts = np.unique(np.column_stack([i2, i3]), axis=0, return_counts=True)
    best = pairs[np.argmax(counts)]  # ties: the lowest (i2, i3)
    node = int(np.ravel_multi_index((best[1], best[0], 0, 0), shape))
    coords = mesh.node_coords(np.array([node], dtype=np.int64))[0]
    on_pair = np.zeros(len(nodes), dtype=bool)
    on_pair[np.flatnonzero(inside)[(i2 == best[0]) & (i3 == best[1])]] = True
    return VisitedVelocities(float(coords[2]), float(coords[3]), on_pair)


def _walk_title(run: RunFolder) -> str:
    t = run.summary.get("trial", {})
    verdict = f"fell ({t.get('failure')})" if t.get("fell") else "did not fall"
    return (
        f"{t.get('controller', 'trial')}: {t.get('time', 0.0):.1f} s, {t.get('steps', 0)} steps, "
        f"{t.get('distance', 0.0):.1f} m, {verdict}"
    )


def _plot_slices(run: RunFolder, out: Path, plots) -> list[Path]:
    """value_slice.png, policy_slice.png and walking_slice.png over (X1m, X2m), at the trial's most
    visited (X3m, X4m) (the mesh's middle without a trial), the steps that start there circled."""
    spec, terrain = run.config.mesh, run.terrain
    visited = most_visited_velocities(run)
    fixed, marks, where = None, None, "at the mesh's middle (X3m, X4m)"
    if visited is not None:
        fixed = {2: visited.dtheta1, 3: visited.dtheta2}
        x1 = np.asarray(terrain.wrap(run.steps["x"]), dtype=float).reshape(-1)
        marks = (x1[visited.steps], run.steps["x2"][visited.steps])
        where = (
            f"at the trial's most visited (X3m, X4m) = ({visited.dtheta1:.2f}, {visited.dtheta2:.2f}) rad/s\n"
            f"({int(visited.steps.sum())} of {len(visited.steps)} steps start nearest to it)"
        )
    common = {"fixed": fixed, "terrain": terrain, "marks": marks}
    figures = {
        "value_slice.png": plots.plot_value_slice(spec, run.value, title=f"value J {where}", **common),
        "policy_slice.png": plots.plot_policy_slice(
            spec, run.policy, run.config.actions, values=run.value, title=f"policy {where}", **common
        ),
    }
    if run.walking is not None:
        figures["walking_slice.png"] = plots.plot_walking_slice(
            spec, run.walking, title=f"walking set {where}", **common
        )
    written = []
    for name, fig in figures.items():
        fig.axes[0].title.set_fontsize("small")
        written.append(out / name)
        fig.savefig(written[-1], dpi=100)
    return written


def _plot_refined_leaves(run: RunFolder, out: Path, plots) -> Path:
    """mesh_leaves.png of a refined deterministic run: the leaf boxes over (X1m, X2m) at the trial's
    most visited (X3m, X4m) (the mesh's middle without a trial), coloured by depth."""
    spec = run.config.mesh
    tree = _core.VariableMesh.from_splits(spec, np.load(run.path / "mesh_splits.npy"))
    visited = most_visited_velocities(run)
    if visited is not None:
        velocities, where = (visited.dtheta1, visited.dtheta2), "the trial's most visited (X3m, X4m)"
    else:
        velocities, where = tuple(0.5 * (spec.min[d] + spec.max[d]) for d in (2, 3)), "the mesh's middle"
    at = [spec.min[0], spec.min[1], *velocities]
    title = (
        f"refined mesh ({tree.num_nodes} nodes) at {where} = ({velocities[0]:.2f}, {velocities[1]:.2f}) rad/s"
    )
    fig = plots.plot_leaf_boxes(tree, at, dims=(0, 1), title=title)
    fig.axes[0].title.set_fontsize("small")
    fig.savefig(out / "mesh_leaves.png", dpi=100)
    return out / "mesh_leaves.png"


def _stochastic_run_mesh(run: RunFolder):
    """The chain's mesh of a stochastic run folder: the compass gait's stochastic mesh, or for
    [model] walker = rimless_wheel the line over omega of config.resolved.ini's [rimless_wheel]."""
    if run.summary.get("model", {}).get("walker", "compass_gait") != "rimless_wheel":
        return _core.stochastic_mesh(run.config.mesh, run.config.stochastic.history_nodes)
    import configparser

    resolved = configparser.ConfigParser(inline_comment_prefixes=(";",))
    resolved.read(run.path / "config.resolved.ini")
    wheel = resolved["rimless_wheel"]
    return _core.MeshSpec.line(
        int(wheel["omega_count"]), float(wheel["omega_min"]), float(wheel["omega_max"])
    )


def _plot_stochastic_run(run: RunFolder, out: Path) -> list[Path]:
    """qsd.png and walks.png of a [terrain] type = stochastic run folder."""
    from . import plots

    written = []
    report = run.summary.get("mfpt")  # absent when the run did not solve (the arrays may be stale)
    objective = report[report["objective"]] if report else None
    qsd = run.path / "qsd.npy"
    splits = run.path / "mesh_splits.npy"
    if report and qsd.exists() and "refine" in run.summary:  # a refined chain ([mesh] refine)
        tree = _core.VariableMesh.from_splits(_stochastic_run_mesh(run), np.load(splits))
        c = run.config
        start = [
            _core.history_coordinate(c.stochastic, c.stochastic.mean()),
            c.initial.x2,
            c.initial.dtheta1,
            c.initial.dtheta2,
        ]
        title = f"refined mesh ({tree.num_nodes} nodes)" + (" through [initial]" if tree.dims > 1 else "")
        fig = plots.plot_leaf_boxes(
            tree, start[: tree.dims], qsd=np.load(qsd), title=title + ", with the QSD"
        )
        written.append(out / "mesh_leaves.png")
        fig.savefig(written[-1], dpi=100)
    elif report and qsd.exists():
        spec = _stochastic_run_mesh(run)
        who = (
            "the fixed action"
            if report["objective"] == "fixed"
            else f"the {report['objective']}-optimal policy"
        )
        fig = plots.plot_qsd(spec, np.load(qsd), title=f"QSD of {who}")
        written.append(out / "qsd.png")
        fig.savefig(written[-1], dpi=100)
    walks = run.path / "walks.csv"
    if walks.exists():
        table = np.atleast_1d(np.genfromtxt(walks, delimiter=",", names=True, dtype=None, encoding="utf-8"))
        fig = plots.plot_walk_survival(
            table["steps_to_fall"],
            lambda2=objective["lambda2"] if objective else None,
            predicted=objective["mfpt_start"] if objective else None,
            skip=run.summary.get("walks", {}).get("after_mixing", {}).get("skip", 0),
        )
        written.append(out / "walks.png")
        fig.savefig(written[-1], dpi=100)
    return written


def main(argv=None) -> int:
    """cgopt-plot-run: a run folder's figures, written into it."""
    ap = argparse.ArgumentParser(
        prog="cgopt-plot-run",
        description="Draw a cg_solve run folder's figures into it: "
        "footholds.png, states.png (dynamic states), value_slice.png, policy_slice.png and "
        "walking_slice.png (when the run solved), walker.gif with --gif.",
    )
    ap.add_argument("run", type=Path, help="the run folder, or a configuration file (its [output] dir)")
    ap.add_argument("--gif", action="store_true", help="also walker.gif (the first 15 s)")
    ap.add_argument("--out", type=Path, default=None, help="write the figures here instead")
    args = ap.parse_args(argv)
    try:
        folder = Path(load_config(args.run).output_dir) if args.run.is_file() else args.run
        run = load_run(folder)
        written = plot_run(run, args.out, states=bool(run.steps), gif=args.gif and bool(run.steps))
    except (OSError, ValueError) as e:  # cgopt.ConfigError is a ValueError
        print(f"cgopt-plot-run: {e}", file=sys.stderr)
        return 2
    for p in written:
        print(p)
    return 0
