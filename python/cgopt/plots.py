"""Figures in the manner of Byl & Tedrake 2008: footholds on the periodic terrain (Figs 4, 6, 8),
dynamic states against time (Figs 7, 9), slices of the value function and policy, and an animated
GIF of the walker on its terrain.

Every function draws with matplotlib's object API on an Agg canvas (no pyplot, no change of the
global backend), takes an optional Axes (or sequence of Axes) to draw into and returns the Figure.
The numbers come from the C++ core (``trial_metrics``, ``Terrain.outline``/``gaps_between``/
``wrap``, ``Mesh.nearest_node``/``node_coords``, ``walker_points``); this module only reshapes and
draws. matplotlib is imported on first use, so ``import cgopt`` works without it.

Units: x and heights in metres, angles in rad (``degrees=True`` where offered), angular velocities
in rad/s, alpha_des in the policy plots in degrees.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import _core
from .terrain_plot import FILL_COLOR, GAP_COLOR, GROUND_COLOR, _new_figure, _solid_intervals
from .terrain_plot import plot_terrain as _draw_terrain

#: Axis labels of the four meshing variables (paper, Section II-B).
MESH_LABELS = (
    "$X_{1m}$: stance-toe x on the terrain [m]",
    "$X_{2m}$: swing toe x relative to stance toe [m]",
    r"$X_{3m} = \dot\theta_1$ [rad/s]",
    r"$X_{4m} = \dot\theta_2$ [rad/s]",
)
MESH_SHORT = ("X1m", "X2m", "X3m", "X4m")
MESH_UNITS = ("m", "m", "rad/s", "rad/s")

STANCE_COLOR = "tab:blue"
SWING_COLOR = "tab:orange"
FOOTHOLD_COLOR = "tab:blue"


def _figure_and_axes(ax, width: float, height: float):
    if ax is None:
        ax = _new_figure(width, height).subplots()
    return ax.figure, ax


def _stacked_axes(ax, n: int, width: float, height: float, who: str):
    """n Axes stacked with a shared x axis on a new figure, or the n Axes the caller gave."""
    if ax is None:
        fig = _new_figure(width, height)
        return fig, list(fig.subplots(n, 1, sharex=True))
    axes = list(ax)
    if len(axes) != n:
        raise ValueError(f"{who} needs {n} Axes, got {len(axes)}")
    return axes[0].figure, axes


def _shade_gaps(ax, terrain, x_begin: float, x_end: float, label: bool = True):
    """Red hatched vertical bands over the terrain's gaps in [x_begin, x_end]."""
    for i, (start, end) in enumerate(terrain.gaps_between(x_begin, x_end)):
        ax.axvspan(
            start,
            end,
            facecolor=GAP_COLOR,
            alpha=0.25,
            edgecolor=GAP_COLOR,
            hatch="//",
            linewidth=0,
            zorder=0,
            label="gap" if (label and i == 0) else None,
        )


# ---------------------------------------------------------------------------------------------
# Terrain and footholds


def plot_terrain(
    terrain,
    periods: float = 1.0,
    ax=None,
    x_begin: float = 0.0,
    footholds=None,
    title: str | None = None,
    legend: bool = True,
):
    """The terrain's profile over ``periods`` periods from ``x_begin``, gaps as red hatched columns
    and risers vertical (drawn by :func:`cgopt.terrain_plot.plot_terrain`). footholds: absolute x
    of stance toes to mark on the ground. Returns the Figure."""
    fig, ax = _figure_and_axes(ax, 10.0, 2.6)
    _draw_terrain(
        terrain, periods=periods, x_begin=x_begin, ax=ax, footholds=footholds, title=title, legend=legend
    )
    return fig


def _footholds_of(terrain, trial_or_footholds) -> np.ndarray:
    """Absolute foothold x of a TrialResult, a TrialMetrics or an array of x."""
    if isinstance(trial_or_footholds, _core.TrialResult):
        return np.asarray(_core.trial_metrics(trial_or_footholds, terrain).foothold_x)
    if isinstance(trial_or_footholds, _core.TrialMetrics):
        return np.asarray(trial_or_footholds.foothold_x)
    return np.asarray(trial_or_footholds, dtype=float).reshape(-1)


def plot_footholds(
    terrain, trial_or_footholds, periods: int = 1, ax=None, title: str | None = None, markersize: float = 3.0
):
    """The paper's Figs 6 and 8: where on the periodic terrain the walker put its feet.

    trial_or_footholds: a TrialResult (its footholds via ``trial_metrics``), a TrialMetrics, or the
    absolute x of the footholds in walking order. Upper panel: one dot per foothold at x mod period
    (repeated in each of ``periods`` periods), at height = its step number, the earliest lowest;
    gaps are shaded. Lower panel: the terrain over the same periods with the footholds on it.
    ax: None (a new two-panel figure), a pair (dots Axes, terrain Axes), or one Axes (dots only).
    Returns the Figure.
    """
    if periods < 1:
        raise ValueError(f"periods must be >= 1, got {periods}")
    x = _footholds_of(terrain, trial_or_footholds)
    period = terrain.period
    phase = np.asarray(terrain.wrap(x), dtype=float).reshape(-1)
    index = np.arange(len(x))
    if ax is None:
        fig = _new_figure(10.0, 5.0)
        dots_ax, ground_ax = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    elif hasattr(ax, "plot"):
        fig, dots_ax, ground_ax = ax.figure, ax, None
    else:
        dots_ax, ground_ax = ax
        fig = dots_ax.figure
    x_end = periods * period

    _shade_gaps(dots_ax, terrain, 0.0, x_end)
    for k in range(periods):
        dots_ax.plot(
            phase + k * period,
            index,
            "o",
            color=FOOTHOLD_COLOR,
            markersize=markersize,
            linestyle="none",
            label="footholds" if k == 0 else None,
            zorder=2,
        )
    for k in range(1, periods):
        dots_ax.axvline(k * period, color="0.5", linestyle=":", linewidth=1)
    dots_ax.set_xlim(0.0, x_end)
    dots_ax.set_ylim(-1, max(len(x), 1))
    dots_ax.set_ylabel("step number\n(earliest lowest)")
    dots_ax.legend(loc="upper right", fontsize="small", framealpha=0.8)
    if title:
        dots_ax.set_title(title)
    if ground_ax is None:
        dots_ax.set_xlabel(f"x mod {period:g} m [m]")
    else:
        repeated = np.concatenate([phase + k * period for k in range(periods)]) if len(x) else []
        _draw_terrain(
            terrain,
            periods=periods,
            x_begin=0.0,
            ax=ground_ax,
            footholds=repeated,
            legend=False,
            show_periods=periods > 1,
        )
        ground_ax.set_xlabel(f"x mod {period:g} m [m]")
    if ax is None:
        fig.tight_layout()
    return fig


def plot_walk(terrain, trial_or_footholds, ax=None, title: str | None = None, markersize: float = 30.0):
    """The walk on its terrain: the ground profile under the footholds, the footholds coloured by step
    number (earliest dark, a colour bar), in true units.

    Upper panel: the whole walk, absolute x. Lower panel: one terrain period with every foothold
    wrapped into it (x mod period), so that the places the walker returns to lap after lap stand
    out. Both panels share one height axis in metres; its label states the vertical exaggeration
    the panel's shape imposes (heights drawn k times their horizontal scale).
    trial_or_footholds: as in :func:`plot_footholds`. ax: None (a new figure) or a pair of Axes.
    Returns the Figure.
    """
    x = _footholds_of(terrain, trial_or_footholds)
    if ax is None:
        fig = _new_figure(10.0, 5.6)
        fig.set_layout_engine("constrained")  # the shared colour bar beside both panels
        walk_ax, lap_ax = fig.subplots(2, 1)
    else:
        walk_ax, lap_ax = ax
        fig = walk_ax.figure
    period = terrain.period
    steps = np.arange(len(x))
    colours = {"c": steps, "cmap": "viridis", "vmin": 0, "vmax": max(len(x) - 1, 1), "s": markersize}
    if len(x):
        begin, end = float(x.min()) - 0.5, float(x.max()) + 0.5
    else:
        begin, end = 0.0, period
    _draw_terrain(terrain, periods=(end - begin) / period, x_begin=begin, ax=walk_ax, legend=False)
    walk_ax.scatter(x, terrain.height(x), zorder=5, edgecolors="k", linewidths=0.3, **colours)
    walk_ax.set_title(title if title else f"the walk: {len(x)} footholds over {end - begin - 1.0:.1f} m")
    _draw_terrain(terrain, periods=1.0, x_begin=0.0, ax=lap_ax, legend=True)
    phase = np.asarray(terrain.wrap(x), dtype=float).reshape(-1)
    dots = lap_ax.scatter(phase, terrain.height(phase), zorder=5, edgecolors="k", linewidths=0.3, **colours)
    lap_ax.set_title(f"every foothold in one terrain period (x mod {period:g} m)", fontsize="medium")
    lap_ax.set_xlabel(f"x mod {period:g} m [m]")
    lo = min(walk_ax.get_ylim()[0], lap_ax.get_ylim()[0])
    hi = max(walk_ax.get_ylim()[1], lap_ax.get_ylim()[1])
    for a in (walk_ax, lap_ax):
        a.set_ylim(lo, hi)
    fig.colorbar(dots, ax=[walk_ax, lap_ax], label="step number", pad=0.01)
    fig.canvas.draw()  # the axes' final shapes, for their exaggeration
    for a in (walk_ax, lap_ax):
        box = a.get_window_extent()
        (x0, x1), (y0, y1) = a.get_xlim(), a.get_ylim()
        k = (box.height / (y1 - y0)) / (box.width / (x1 - x0))  # pixels per metre, up over across
        a.set_ylabel(f"height [m]\n(heights ×{k:.0f})" if k >= 1.5 else "height [m]")
    return fig


def plot_walking_slice(
    spec, walking, dims=(0, 1), fixed=None, ax=None, terrain=None, title: str | None = None, marks=None
):
    """A 2-D slice of the walking set: the nodes from which the policy never reaches the fall state on
    the discretized dynamics (``cgopt.walking_set``, run folders' walking.npy).

    walking: bool per node. dims, fixed, terrain, marks: as in :func:`plot_value_slice`. Returns the
    Figure.
    """
    from matplotlib.colors import ListedColormap

    walking = np.asarray(walking, dtype=bool).reshape(-1)
    if walking.size != spec.num_nodes:
        raise ValueError(f"walking has {walking.size} entries, the mesh has {spec.num_nodes} nodes")
    nodes, xa, xb, fixed_coords = _slice(spec, dims, fixed)
    fig, ax = _figure_and_axes(ax, 7.0, 4.5)
    colours = ("0.85", "tab:green")
    ax.pcolormesh(
        xa, xb, walking[nodes].astype(float), shading="nearest", cmap=ListedColormap(colours), vmin=0, vmax=1
    )
    inside = int(walking[nodes].sum())
    ax.fill([], [], color=colours[1], label=f"walking set ({inside} of {nodes.size} nodes here)")
    ax.fill([], [], color=colours[0], label="reaches the fall state")
    _label_slice(ax, dims, fixed_coords, title, terrain, marks)
    return fig


# ---------------------------------------------------------------------------------------------
# Dynamic states


def _trajectory_of(trial):
    traj = trial.trajectory
    if len(traj["t"]) == 0:
        raise ValueError("the trial has no trajectory: run it with TrialParams(record_trajectory=True)")
    return traj


def _break_at_steps(t, y, stance_x):
    """t and y with a NaN row inserted wherever the stance toe changes (a heel strike), so lines do
    not join the pre-strike sample to the post-strike one."""
    cut = np.flatnonzero(np.diff(stance_x) != 0) + 1
    t = np.insert(np.asarray(t, dtype=float), cut, np.nan)
    y = np.insert(np.asarray(y, dtype=float), cut, np.nan, axis=0)
    return t, y


def plot_dynamic_states(
    trial, ax=None, degrees: bool = False, t_range=None, title: str | None = None, show_set_point: bool = True
):
    """The paper's Figs 7 and 9: theta1, theta2, dtheta1 and dtheta2 of a trial against time.

    trial: a TrialResult run with ``record_trajectory=True``. Heel strikes are thin vertical lines;
    a fall is a red cross at the end. With show_set_point the commanded set point of each step,
    alpha_des + pi (the paper's "selected set-point for alpha (X2 = alpha + pi)"), is drawn dashed in
    the theta2 panel. degrees: angles in degrees (rates stay in rad/s). t_range: (t0, t1) to zoom.
    ax: None or a sequence of four Axes. Returns the Figure.
    """
    traj = _trajectory_of(trial)
    t, y = _break_at_steps(traj["t"], traj["y"], traj["stance_x"])
    fig, axes = _stacked_axes(ax, 4, 10.0, 7.5, "plot_dynamic_states")
    scale = 180.0 / np.pi if degrees else 1.0
    unit = "deg" if degrees else "rad"
    labels = (
        rf"$X_1 = \theta_1$ [{unit}]",
        rf"$X_2 = \theta_2$ [{unit}]",
        r"$X_4 = \dot\theta_1$ [rad/s]",
        r"$X_3 = \dot\theta_2$ [rad/s]",
    )
    scales = (scale, scale, 1.0, 1.0)
    colors = (STANCE_COLOR, SWING_COLOR, STANCE_COLOR, SWING_COLOR)
    for j, a in enumerate(axes):
        a.plot(t, y[:, j] * scales[j], color=colors[j], linewidth=1.2)
        a.set_ylabel(labels[j])
        a.grid(True, alpha=0.3)

    strikes = [s.t_start + s.outcome.duration for s in trial.steps if s.outcome.ok]
    for a in axes:
        for ts in strikes:
            a.axvline(ts, color="0.6", linewidth=0.6, zorder=0)
    if show_set_point and trial.steps:
        t_set, v_set = [], []
        for s in trial.steps:
            t_set += [s.t_start, s.t_start + s.outcome.duration, np.nan]
            v_set += [s.action.alpha_des + np.pi] * 2 + [np.nan]
        axes[1].plot(
            t_set,
            np.asarray(v_set) * scale,
            "--",
            color="k",
            linewidth=1,
            label=r"set point $\alpha_{des} + \pi$",
        )
        axes[1].legend(loc="best", fontsize="small", framealpha=0.8)
    if trial.fell:
        t_end = trial.steps[-1].t_start + trial.steps[-1].outcome.duration
        for j, a in enumerate(axes):
            a.plot(
                [t_end],
                [y[-1, j] * scales[j]],
                "x",
                color="tab:red",
                markersize=8,
                label=f"fell: {trial.failure}" if j == 0 else None,
            )
        axes[0].legend(loc="upper right", fontsize="small", framealpha=0.8)
    axes[-1].set_xlabel("time [s]")
    if t_range is not None:
        axes[-1].set_xlim(*t_range)
    if title:
        axes[0].set_title(title)
    if ax is None:
        fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------------------------
# Value function and policy slices


def plot_energy_ledger(trial, model, ax=None, title: str | None = None, include_first: bool = False):
    """The energy ledger of a trial, step by step (energy_ledger.hpp; ``TrialStep.energy``).

    Top: what moves energy in each step [J]: toe-off work and hip work (in), the opening strike's
    collision loss (out), and, as dots, the potential energy the terrain's rise takes,
    m_total g rise (NaN for a failed last step). Bottom: the mechanical energy before each step's
    opening strike and, on the right axis, |ledger residual| = |end - (start + work - loss)|,
    which stays at the integrator's tolerance. A walker that falls backward shows the rise it
    could not pay for. model: the ModelParams of the trial. ax: None or two Axes. The first step's
    opening strike is the start state rewound (the trial starts at a post-collision state), not a
    strike the walker made: it is left out unless include_first. Returns the Figure.
    """
    steps = list(trial.steps)
    if not steps:
        raise ValueError("plot_energy_ledger needs a trial with at least one step")
    first = 0 if include_first or len(steps) == 1 else 1
    e = [s.energy for s in steps][first:]
    k = np.arange(first, len(steps))
    fig, axes = _stacked_axes(ax, 2, 9.0, 6.0, "plot_energy_ledger")
    top, bottom = axes
    width = 0.27
    top.bar(k - width, [x.toe_off_work for x in e], width, label="toe-off work", color="tab:green")
    top.bar(k, [x.hip_work for x in e], width, label="hip work", color="tab:blue")
    top.bar(k + width, [-x.collision_loss for x in e], width, label="collision loss", color="tab:red")
    weight = model.total_mass * model.g
    top.plot(k, [weight * x.rise for x in e], "k.", label=r"$m_{total}\,g$ rise")
    top.axhline(0.0, color="0.5", linewidth=0.6)
    top.set_ylabel("energy per step [J]")
    top.legend(fontsize=8, loc="best")
    top.grid(True, alpha=0.3)
    bottom.plot(k, [x.pre_strike for x in e], "o-", color="k", markersize=3)
    bottom.set_ylabel("energy before the strike [J]")
    bottom.set_xlabel("step")
    bottom.grid(True, alpha=0.3)
    twin = bottom.twinx()
    twin.semilogy(k, [max(abs(x.residual()), 1e-16) for x in e], "x", color="tab:purple", markersize=4)
    twin.set_ylabel("|ledger residual| [J]", color="tab:purple")
    if title is None:
        title = (
            f"energy ledger: fell in step {len(steps) - 1} ({trial.failure})"
            if trial.fell
            else f"energy ledger: {len(steps)} steps"
        )
    top.set_title(title)
    return fig


def _slice(spec, dims, fixed):
    """Node indices (n_b, n_a) and node coordinates of a 2-D slice of the mesh.

    dims = (a, b): the free dimensions (a along x, b along y). fixed: {dim: value} or a sequence of
    four values (free entries ignored) for the other two dimensions, snapped to the nearest node by
    the C++ Mesh; default: the middle node. Returns (nodes, xa, xb, fixed_coords).
    """
    mesh = _core.Mesh(spec)
    a, b = dims
    if a == b or not {a, b} <= {0, 1, 2, 3}:
        raise ValueError(f"dims must be two different mesh dimensions in 0..3, got {dims}")
    count = list(spec.count)
    lo, hi = list(spec.min), list(spec.max)
    point = [0.5 * (lo[d] + hi[d]) for d in range(4)]
    if fixed is not None:
        items = fixed.items() if isinstance(fixed, Mapping) else enumerate(fixed)
        for d, v in items:
            if v is not None and d not in (a, b):
                point[int(d)] = float(v)
    node = mesh.nearest_node(point)
    if node < 0:
        raise ValueError(f"the fixed values {point} lie outside the mesh")
    # Node index = i0 + n0 (i1 + n1 (i2 + n2 i3)): C order over (i3, i2, i1, i0).
    shape = tuple(reversed(count))
    base = list(reversed(np.unravel_index(node, shape)))  # (i0, i1, i2, i3)
    ib, ia = np.meshgrid(np.arange(count[b]), np.arange(count[a]), indexing="ij")
    idx = [np.full(ia.shape, base[d]) for d in range(4)]
    idx[a], idx[b] = ia, ib
    nodes = np.ravel_multi_index(tuple(reversed(idx)), shape)
    coords = mesh.node_coords(nodes.reshape(-1).astype(np.int64)).reshape(*nodes.shape, 4)
    return nodes, coords[0, :, a], coords[:, 0, b], coords[0, 0]


def _slice_title(dims, fixed_coords):
    others = [d for d in range(4) if d not in dims]
    return ", ".join(f"{MESH_SHORT[d]} = {fixed_coords[d]:.3g} {MESH_UNITS[d]}" for d in others)


def plot_value_slice(
    spec,
    values,
    dims=(0, 1),
    fixed=None,
    ax=None,
    terrain=None,
    title: str | None = None,
    cmap: str = "viridis",
    marks=None,
):
    """A 2-D slice of the value function J over the mesh (paper, Section II-B).

    spec: the MeshSpec the values belong to; values: J per node [m] (``Solution.value``).
    dims: the two free dimensions (0 X1m, 1 X2m, 2 X3m = dtheta1, 3 X4m = dtheta2), first along x.
    fixed: the values of the other two ({dim: value}), snapped to the nearest node; default the
    middle. terrain: if given and X1m is a free dimension, its gaps are marked along that axis.
    marks: None, or (a, b) coordinate arrays of points to circle in red (a trial's steps, say; labelled
    "trial steps"). Returns the Figure.
    """
    values = np.asarray(values, dtype=float).reshape(-1)
    if values.size != spec.num_nodes:
        raise ValueError(f"values has {values.size} entries, the mesh has {spec.num_nodes} nodes")
    nodes, xa, xb, fixed_coords = _slice(spec, dims, fixed)
    fig, ax = _figure_and_axes(ax, 7.0, 4.5)
    mesh = ax.pcolormesh(xa, xb, values[nodes], shading="nearest", cmap=cmap)
    fig.colorbar(mesh, ax=ax, label="value J [m]")
    _label_slice(ax, dims, fixed_coords, title, terrain, marks)
    return fig


def plot_policy_slice(
    spec,
    policy,
    actions,
    dims=(0, 1),
    fixed=None,
    values=None,
    ax=None,
    terrain=None,
    title: str | None = None,
    cmap: str = "viridis",
    marks=None,
):
    """A 2-D slice of the policy: the alpha_des [deg] each node commands.

    policy: action index per node (``Solution.policy``); actions: the ActionSet it indexes.
    values: J per node, optional: nodes with J = 0 (every action falls; their action is only the
    tie-break) are drawn grey. dims, fixed, terrain, marks: as in plot_value_slice. Returns the Figure.
    """
    policy = np.asarray(policy).reshape(-1)
    if policy.size != spec.num_nodes:
        raise ValueError(f"policy has {policy.size} entries, the mesh has {spec.num_nodes} nodes")
    alpha_deg = np.degrees([actions.action(i).alpha_des for i in range(actions.size)])
    nodes, xa, xb, fixed_coords = _slice(spec, dims, fixed)
    p = policy[nodes]
    shown = np.where((p >= 0) & (p < actions.size), alpha_deg[np.clip(p, 0, actions.size - 1)], np.nan)
    if values is not None:
        v = np.asarray(values, dtype=float).reshape(-1)[nodes]
        shown = np.where(v > 0, shown, np.nan)
    fig, ax = _figure_and_axes(ax, 7.0, 4.5)
    ax.set_facecolor("0.8")  # masked nodes: every action falls
    mesh = ax.pcolormesh(
        xa,
        xb,
        np.ma.masked_invalid(shown),
        shading="nearest",
        cmap=cmap,
        vmin=alpha_deg.min(),
        vmax=alpha_deg.max(),
    )
    fig.colorbar(mesh, ax=ax, label=r"$\alpha_{des}$ [deg]")
    _label_slice(ax, dims, fixed_coords, title, terrain, marks)
    if values is not None:
        ax.text(
            0.99,
            0.01,
            "grey: falls under every action",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize="small",
        )
    return fig


def _label_slice(ax, dims, fixed_coords, title, terrain, marks=None):
    a, b = dims
    if marks is not None:
        ma, mb = (np.asarray(m, dtype=float).reshape(-1) for m in marks)
        ax.plot(ma, mb, "o", mfc="none", mec="red", ms=5, linestyle="none", label="trial steps")
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="upper left", fontsize="small", framealpha=0.8)
    ax.set_xlabel(MESH_LABELS[a])
    ax.set_ylabel(MESH_LABELS[b])
    ax.set_title(title if title else _slice_title(dims, fixed_coords), fontsize="medium")
    if terrain is not None and 0 in dims:
        for start, end in terrain.gaps_between(0.0, terrain.period):
            if a == 0:
                ax.axvspan(start, end, facecolor="none", edgecolor=GAP_COLOR, hatch="//", linewidth=0)
            else:
                ax.axhspan(start, end, facecolor="none", edgecolor=GAP_COLOR, hatch="//", linewidth=0)


# ---------------------------------------------------------------------------------------------
# Animation


def _ground(ax, terrain, x_begin: float, x_end: float, floor: float):
    """The ground over [x_begin, x_end] filled down to ``floor``; gaps open down to it, red."""
    gaps = terrain.gaps_between(x_begin, x_end)
    for a, b in _solid_intervals(x_begin, x_end, gaps):
        xs, hs = terrain.outline(a, b)
        ax.fill_between(xs, hs, floor, color=FILL_COLOR, linewidth=0, zorder=1)
        ax.plot(xs, hs, color=GROUND_COLOR, linewidth=1.5, zorder=3)
    for start, end in gaps:
        ax.axvspan(
            start, end, facecolor=GAP_COLOR, alpha=0.3, hatch="//", edgecolor=GAP_COLOR, linewidth=0, zorder=2
        )


class _WalkerFigure:
    """The walker's stick figure on an Axes (stance leg blue, swing leg orange, point masses as
    dots), moved to a pose of ``walker_points`` by ``show``, which also centres the view on the hip."""

    def __init__(self, ax):
        self.ax = ax
        (self.stance_line,) = ax.plot([], [], "-", color=STANCE_COLOR, linewidth=2.5, zorder=5)
        (self.swing_line,) = ax.plot([], [], "-", color=SWING_COLOR, linewidth=2.5, zorder=5)
        (self.legs_mass,) = ax.plot([], [], "o", color="k", markersize=4, zorder=6)
        (self.hip_mass,) = ax.plot([], [], "o", color="k", markersize=7, zorder=6)

    def show(self, points, toe_y: float, window: float, leg: float):
        st, sm, hip, wm, wt = (
            points[k] for k in ("stance_toe", "stance_mass", "hip", "swing_mass", "swing_toe")
        )
        self.stance_line.set_data([st[0], hip[0]], [st[1], hip[1]])
        self.swing_line.set_data([hip[0], wt[0]], [hip[1], wt[1]])
        self.legs_mass.set_data([sm[0], wm[0]], [sm[1], wm[1]])
        self.hip_mass.set_data([hip[0]], [hip[1]])
        self.ax.set_xlim(hip[0] - window / 2, hip[0] + window / 2)
        self.ax.set_ylim(toe_y - 0.45 * leg, toe_y + 1.25 * leg)


def plot_qsd(spec, qsd, ax=None, title: str | None = None):
    """The quasi-stationary distribution of a stochastic-terrain chain over (X2, X3), summed over
    X4 and the history nodes: where a walker that has not fallen is found (docs/metastability.md).

    spec: the stochastic mesh (``stochastic_mesh(mesh, history_nodes)``), qsd: one probability per
    node (``chain_spectrum(Q).qsd``, qsd.npy). A 1-D mesh (``MeshSpec.line``: the rimless wheel's
    omega) is drawn as the probability per node against its coordinate. Returns the Figure.
    """
    qsd = np.asarray(qsd, dtype=float).reshape(-1)
    c = spec.count
    if qsd.size != spec.num_nodes:
        raise ValueError(f"qsd has {qsd.size} entries, the mesh has {spec.num_nodes} nodes")
    if spec.dims == 1:
        fig, ax = _figure_and_axes(ax, 5.5, 4.2)
        ax.plot(np.linspace(spec.min[0], spec.max[0], c[0]), qsd, color="tab:blue")
        ax.set_xlabel(r"$\omega$: post-collision stance-spoke speed [rad/s]")
        ax.set_ylabel("probability per node")
        ax.set_title(title or "quasi-stationary distribution")
        fig.tight_layout()
        return fig
    grid = qsd.reshape(c[3], c[2], c[1], c[0]).sum(axis=(0, 3))  # (X3, X2): X1m is fastest
    fig, ax = _figure_and_axes(ax, 5.5, 4.2)
    im = ax.imshow(
        grid,
        origin="lower",
        aspect="auto",
        extent=[spec.min[1], spec.max[1], spec.min[2], spec.max[2]],
        cmap="viridis",
    )
    fig.colorbar(im, ax=ax, label="probability")
    ax.set_xlabel("X2: swing toe relative to stance toe [m]")
    ax.set_ylabel("X3: stance-leg angular velocity [rad/s]")
    ax.set_title(title or "quasi-stationary distribution")
    fig.tight_layout()
    return fig


_AXIS_LABELS = {
    1: "X2: swing toe relative to stance toe [m]",
    2: "X3: stance-leg angular velocity [rad/s]",
    3: "X4: swing-leg relative angular velocity [rad/s]",
}


def plot_leaf_boxes(mesh, at, dims=(1, 2), qsd=None, ax=None, title: str | None = None):
    """The leaf boxes of a refined mesh (``VariableMesh``, a refined run's mesh_splits.npy) that the
    2-D slice through the point ``at`` along ``dims`` cuts, drawn as rectangles coloured by their
    depth (halvings from the uniform cell): where the refinement spent its nodes. With ``qsd`` (one
    probability per node, qsd.npy), every node holding probability is marked, projected onto the
    slice's plane, with an area proportional to it: where the walker that has not fallen is.
    A 1-D mesh (the rimless wheel's omega) is drawn as its leaf intervals' depths, with the QSD's
    density (each node's probability over the interval it stands for). Returns the Figure.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    if mesh.dims == 1:
        return _plot_leaf_intervals(mesh, qsd, ax, title)
    at = np.asarray(at, dtype=float)
    if at.size != mesh.dims or len(dims) != 2 or not all(0 <= d < mesh.dims for d in dims):
        raise ValueError(f"plot_leaf_boxes: a point of {mesh.dims} coordinates and two of its dimensions")
    others = [d for d in range(mesh.dims) if d not in dims]
    spec = mesh.spec
    rects, depths = [], []
    for b in mesh.leaves():
        lo, hi = np.asarray(mesh.box_lower(int(b))), np.asarray(mesh.box_upper(int(b)))
        # Half-open, as VariableMesh.locate: a point on a face belongs to the upper box (the last
        # box of a dimension keeps its upper face).
        if all(lo[d] <= at[d] < hi[d] or at[d] == hi[d] == spec.max[d] for d in others):
            i, j = dims
            rects.append(Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j]))
            depths.append(mesh.box_depth(int(b)))
    if not rects:
        raise ValueError("plot_leaf_boxes: the slice through `at` cuts no leaf (is it inside the mesh?)")
    fig, ax = _figure_and_axes(ax, 6.0, 4.6)
    boxes = PatchCollection(rects, cmap="viridis", edgecolor="0.3", linewidth=0.3)
    boxes.set_array(np.asarray(depths, dtype=float))
    ax.add_collection(boxes)
    fig.colorbar(boxes, ax=ax, label="depth (halvings of the uniform cell)")
    if qsd is not None:
        qsd = np.asarray(qsd, dtype=float).reshape(-1)
        if qsd.size != mesh.num_nodes:
            raise ValueError(f"qsd has {qsd.size} entries, the mesh has {mesh.num_nodes} nodes")
        points = mesh.node_points()
        on = qsd > 1e-3 * qsd.max()
        ax.scatter(
            points[on, dims[0]],
            points[on, dims[1]],
            s=60 * qsd[on] / qsd.max(),
            color="tab:red",
            alpha=0.5,
            linewidths=0,
            label="QSD, every node projected (area)",
        )
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlim(spec.min[dims[0]], spec.max[dims[0]])
    ax.set_ylim(spec.min[dims[1]], spec.max[dims[1]])
    ax.set_xlabel(_AXIS_LABELS.get(dims[0], f"mesh dimension {dims[0]}"))
    ax.set_ylabel(_AXIS_LABELS.get(dims[1], f"mesh dimension {dims[1]}"))
    fixed = ", ".join(f"x{d + 1} = {at[d]:.3g}" for d in others)
    ax.set_title(title or f"{len(rects)} leaf boxes on the slice {fixed}")
    fig.tight_layout()
    return fig


def _plot_leaf_intervals(mesh, qsd, ax, title):
    """plot_leaf_boxes of a 1-D mesh: each leaf interval's depth, and the QSD's density."""
    leaves = mesh.leaves()
    lo = np.array([mesh.box_lower(int(b))[0] for b in leaves])
    hi = np.array([mesh.box_upper(int(b))[0] for b in leaves])
    depth = np.array([mesh.box_depth(int(b)) for b in leaves])
    fig, ax = _figure_and_axes(ax, 6.0, 4.2)
    ax.bar(lo, depth, width=hi - lo, align="edge", color="tab:blue", alpha=0.6, label="leaf depth")
    ax.set_xlabel(r"$\omega$: post-collision stance-spoke speed [rad/s]")
    ax.set_ylabel("depth (halvings of the uniform cell)")
    if qsd is not None:
        x = mesh.node_points()[:, 0]
        order = np.argsort(x)
        x, p = x[order], np.asarray(qsd, dtype=float)[order]
        # A node's probability over the interval it stands for (half-way to its neighbours): the
        # density, which does not depend on how densely the nodes lie.
        width = np.gradient(x)
        q = ax.twinx()
        q.plot(x, p / width, color="tab:red", label="QSD density")
        q.set_ylabel("QSD density [per rad/s]")
    ax.set_title(title or f"{len(leaves)} leaf intervals, {mesh.num_nodes} nodes")
    fig.tight_layout()
    return fig


def plot_walk_survival(
    steps_to_fall,
    lambda2: float | None = None,
    predicted: float | None = None,
    skip: int = 0,
    ax=None,
    title: str | None = None,
):
    """The fraction of Monte Carlo walks still standing after k steps (log scale), against the
    chain: from k = skip on (a few mixing times), a metastable walker keeps standing with
    probability lambda2 per step, drawn through the walks' fraction at skip; the vertical line is
    the chain's MFPT from the start (``predicted``), the dotted one the walks' mean. Returns the
    Figure."""
    steps = np.sort(np.asarray(steps_to_fall, dtype=float))
    if steps.size == 0:
        raise ValueError("no walks")
    fig, ax = _figure_and_axes(ax, 6.0, 4.2)
    # The survival curve changes only where a walk ends: drawn through those step counts.
    k = np.unique(np.concatenate([[0.0], steps]))
    standing = 1.0 - np.searchsorted(steps, k, side="right") / steps.size  # fell at step <= k
    ax.step(
        k,
        np.maximum(standing, 0.5 / steps.size),
        where="post",
        color="k",
        label=f"{steps.size} walks, mean {steps.mean():.1f} steps",
    )
    if lambda2 is not None and skip <= steps.max():
        at_skip = 1.0 - np.searchsorted(steps, skip, side="right") / steps.size
        tail = np.linspace(skip, steps.max(), 200)
        ax.plot(
            tail,
            at_skip * lambda2 ** (tail - skip),
            "C0--",
            label=f"chain: lambda2 = {lambda2:.4f} per step from k = {skip}",
        )
    if predicted is not None:
        ax.axvline(predicted, color="C3", lw=1, label=f"chain MFPT from the start: {predicted:.1f}")
    ax.axvline(steps.mean(), color="k", lw=1, ls=":")
    ax.set_yscale("log")
    ax.set_ylim(0.5 / steps.size, 1.05)
    ax.set_xlabel("steps k")
    ax.set_ylabel("fraction of walks standing after k steps")
    ax.set_title(title or "Monte Carlo walks on fresh terrain")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def walker_image(model, terrain, state, window: float = 2.5, size=(6.0, 4.0), dpi: int = 80, text: str = ""):
    """An RGB image (height, width, 3) of uint8 of the walker in ``state`` (a WalkerState) on its
    terrain, drawn as ``animate_walker`` draws its frames; ``text`` is written in the top left.
    window: width of the view [m]."""
    fig = _new_figure(*size)
    fig.set_dpi(dpi)
    ax = fig.subplots()
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.14, top=0.97)
    leg = model.leg_length
    toe_y = float(terrain.height(state.x))
    _ground(ax, terrain, state.x - window, state.x + 2.0 * window, floor=toe_y - 2.0 * leg)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("height [m]")
    ax.set_aspect("equal")
    _WalkerFigure(ax).show(_core.walker_points(model, state, toe_y), toe_y, window, leg)
    ax.text(0.02, 0.95, text, transform=ax.transAxes, va="top", fontsize="small")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def animate_walker(
    model,
    terrain,
    trial,
    path,
    fps: float = 20.0,
    speed: float = 1.0,
    window: float = 2.5,
    max_frames: int | None = None,
    dpi: int = 80,
    size=(6.0, 4.0),
):
    """Write an animated GIF of the walker (stick figure: stance leg blue, swing leg orange, point
    masses as dots) on its terrain, following it along; the frames are drawn on the Agg canvas and
    written by Pillow (each reduced to 64 colours by its fast octree quantizer).

    trial: a TrialResult with a trajectory (``record_trajectory=True``); frames are the samples
    nearest to every ``speed / fps`` seconds of trial time (at most ``max_frames``). window: width
    of the view [m]. Returns the Figure (of the last frame).
    """
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
    from PIL import Image

    traj = _trajectory_of(trial)
    t = np.asarray(traj["t"], dtype=float)
    y = np.asarray(traj["y"], dtype=float)
    stance_x = np.asarray(traj["stance_x"], dtype=float)
    frame_t = np.arange(t[0], t[-1] + 1e-12, speed / fps)
    if max_frames is not None:
        frame_t = frame_t[:max_frames]
    samples = np.minimum(np.searchsorted(t, frame_t), len(t) - 1)

    points = []
    for i in samples:
        state = _core.WalkerState(stance_x[i], *y[i])
        toe_y = float(terrain.height(stance_x[i]))
        points.append((toe_y, _core.walker_points(model, state, toe_y)))

    fig = _new_figure(*size)
    ax = fig.subplots()
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.97)
    leg = model.leg_length
    x_lo = float(stance_x.min()) - window
    x_hi = float(stance_x.max()) + window
    toe_heights = np.array([p[0] for p in points])
    _ground(ax, terrain, x_lo, x_hi, floor=float(toe_heights.min()) - 2.0 * leg)
    ax.set_aspect("equal")
    # No tick labels: the view moves with the walker, and redrawing its ticks was most of a frame's
    # cost. The text gives the hip's x; a bar gives the scale.
    ax.set_xticks([])
    ax.set_yticks([])
    ax.add_artist(
        AnchoredSizeBar(ax.transData, 0.5, "0.5 m", "lower right", frameon=False, size_vertical=0.01)
    )
    walker = _WalkerFigure(ax)
    clock = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize="small")

    fig.set_dpi(dpi)
    frames = []
    for k, (toe_y, p) in enumerate(points):
        walker.show(p, toe_y, window, leg)
        status = f"t = {frame_t[k]:5.2f} s   hip x = {p['hip'][0]:6.2f} m"
        if trial.fell and k == len(points) - 1:
            status += f"   fell: {trial.failure}"
        clock.set_text(status)
        fig.canvas.draw()
        rgb = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3])
        frames.append(rgb.quantize(colors=64, method=Image.Quantize.FASTOCTREE))
    frames[0].save(str(path), save_all=True, append_images=frames[1:], duration=round(1000.0 / fps), loop=0)
    return fig
