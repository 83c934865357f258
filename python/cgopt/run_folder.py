"""Run folders from Python: load a configuration, run it, load the results back, plot them.

The same INI file drives ``cg_solve`` and :func:`run`; both call the C++ pipeline
(``cgopt._core.run_config``), so the same configuration gives the same files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import _core


def load_config(path) -> _core.Config:
    """Parse a configuration file (raises cgopt.ConfigError naming the file, line and key)."""
    return _core.Config.load(str(path))


def run(config, output_dir=None, stage: str = "all", threads: int = 0, verbosity: int = 0) -> "RunFolder":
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
    value: np.ndarray | None = None      #: J per node [m]
    policy: np.ndarray | None = None     #: action index per node
    walking: np.ndarray | None = None    #: bool per node
    residuals: np.ndarray | None = None  #: Bellman residual per greedy sweep
    steps: dict = field(default_factory=dict)  #: steps.csv columns as arrays

    @property
    def terrain(self):
        return self.config.terrain()

    def transitions(self):
        """The cached transitions, verified against this configuration."""
        cfg = self.config
        identity = _core.transitions_identity(cfg.model, cfg.control, cfg.terrain(), cfg.simulator,
                                              cfg.mesh, cfg.actions)
        return _core.Transitions.load(str(self.path / "transitions.trn"), identity)

    def footholds(self) -> np.ndarray:
        """Stance-toe x of every foothold of the trial (the last step's landing included)."""
        x, ok, length = self.steps["x"], self.steps["ok"], self.steps["step_length"]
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


def plot_run(run: RunFolder | str | Path, out_dir=None) -> list[Path]:
    """The standard figures of a run folder (footholds, value and policy slices) as PNGs."""
    from . import plots

    if not isinstance(run, RunFolder):
        run = load_run(run)
    out = Path(out_dir) if out_dir is not None else run.path
    written = []
    if run.steps:
        fig = plots.plot_footholds(run.terrain, run.footholds(), title="footholds")
        written.append(out / "footholds.png")
        fig.savefig(written[-1], dpi=100)
    if run.value is not None:
        spec = run.config.mesh
        fig = plots.plot_value_slice(spec, run.value, dims=(0, 1), terrain=run.terrain)
        written.append(out / "value_slice.png")
        fig.savefig(written[-1], dpi=100)
        fig = plots.plot_policy_slice(spec, run.policy, run.config.actions, dims=(0, 1), values=run.value,
                                      terrain=run.terrain)
        written.append(out / "policy_slice.png")
        fig.savefig(written[-1], dpi=100)
    return written
