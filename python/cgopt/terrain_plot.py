"""Plots of terrains: one or more periods, risers vertical, gaps drawn clearly.

Figures are made with matplotlib's object API on an Agg canvas (no pyplot, no change of the global
backend), so they work headless, in tests and inside other applications. The geometry comes from
the C++ core: ``Terrain.outline`` gives the exact vertices of the profile (two at each step) and
``Terrain.gaps_between`` the gaps in absolute x; this module only draws.

How a terrain is drawn: the ground is a dark line over a filled band; in a gap the line and the fill
stop, the gap's walls drop to the bottom of the plot, and the gap is a red hatched column (labelled
"gap" in the legend). Dotted vertical lines mark the period boundaries; footholds, if given, are
dots on the ground.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._core import Terrain

GROUND_COLOR = "0.2"
FILL_COLOR = "0.85"
GAP_COLOR = "tab:red"


def _new_figure(width: float, height: float):
    """A matplotlib Figure on its own Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _solid_intervals(x_begin: float, x_end: float, gaps: np.ndarray) -> list[tuple[float, float]]:
    """[x_begin, x_end] minus the gaps (sorted, absolute, clipped) as closed intervals."""
    out, a = [], x_begin
    for start, end in gaps:
        if start > a:
            out.append((a, float(start)))
        a = max(a, float(end))
    if a < x_end:
        out.append((a, x_end))
    return out


def plot_terrain(
    terrain: Terrain,
    periods: float = 2.0,
    x_begin: float = 0.0,
    ax=None,
    footholds: Sequence[float] | np.ndarray | None = None,
    title: str | None = None,
    show_periods: bool = True,
    legend: bool = True,
):
    """Draw ``terrain`` over [x_begin, x_begin + periods * period] into ``ax``.

    ax: a matplotlib Axes; None makes a new Agg figure (``ax.figure``). footholds: absolute x of
    stance toes to mark. Returns the Axes. Heights and x are in metres.
    """
    if periods <= 0:
        raise ValueError(f"periods must be > 0, got {periods}")
    if ax is None:
        ax = _new_figure(12.0, 2.6).subplots()
    period = terrain.period
    x_end = x_begin + periods * period
    gaps = terrain.gaps_between(x_begin, x_end)
    _, h_all = terrain.outline(x_begin, x_end)
    lo, hi = float(np.min(h_all)), float(np.max(h_all))
    span = max(hi - lo, 0.05)
    floor = lo - 0.35 * span

    for i, (a, b) in enumerate(_solid_intervals(x_begin, x_end, gaps)):
        xs, hs = terrain.outline(a, b)
        ax.fill_between(xs, hs, floor, color=FILL_COLOR, linewidth=0, zorder=1)
        ax.plot(xs, hs, color=GROUND_COLOR, linewidth=1.5, zorder=3, label="ground" if i == 0 else None)
    for i, (start, end) in enumerate(gaps):
        ax.axvspan(
            start,
            end,
            facecolor=GAP_COLOR,
            alpha=0.3,
            edgecolor=GAP_COLOR,
            hatch="//",
            linewidth=0,
            zorder=2,
            label="gap" if i == 0 else None,
        )
        # The walls of the gap, from the ground at each edge down to the bottom of the plot.
        walls = [x for x in (start, end) if x_begin < x < x_end]
        if walls:
            ax.vlines(
                walls, floor, terrain.height(np.array(walls)), color=GROUND_COLOR, linewidth=1.5, zorder=3
            )
    if show_periods:
        first = np.ceil(x_begin / period) * period
        bounds = [x for x in np.arange(first, x_end + 1e-9, period) if x_begin < x < x_end]
        for j, x in enumerate(bounds):
            ax.axvline(
                x, color="0.4", linestyle=":", linewidth=1, zorder=2.5, label="period" if j == 0 else None
            )
    if footholds is not None and len(footholds) > 0:
        f = np.asarray(footholds, dtype=float)
        f = f[(f >= x_begin) & (f <= x_end)]
        ax.plot(f, terrain.height(f), "o", color="tab:blue", markersize=4, zorder=4, label="footholds")
    ax.set_xlim(x_begin, x_end)
    ax.set_ylim(floor, hi + 0.25 * span)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("height [m]")
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(loc="upper right", fontsize="small", framealpha=0.8)
    return ax


def terrain_figure(
    terrains: Terrain | Sequence[Terrain],
    periods: float = 2.0,
    x_begin: float = 0.0,
    titles: Sequence[str] | None = None,
    footholds=None,
    width: float = 12.0,
    row_height: float = 2.6,
):
    """A Figure (Agg canvas) with one row per terrain, each over ``periods`` periods.

    footholds: None, or one sequence of absolute x per terrain. Returns the Figure.
    """
    if isinstance(terrains, Terrain):
        terrains = [terrains]
    if len(terrains) == 0:
        raise ValueError("terrain_figure needs at least one terrain")
    fig = _new_figure(width, row_height * len(terrains))
    axes = fig.subplots(len(terrains), 1, squeeze=False)[:, 0]
    for i, (t, ax) in enumerate(zip(terrains, axes)):
        plot_terrain(
            t,
            periods=periods,
            x_begin=x_begin,
            ax=ax,
            footholds=None if footholds is None else footholds[i],
            title=None if titles is None else titles[i],
            legend=i == 0,
        )
    fig.tight_layout()
    return fig


def save_terrain_plot(
    terrains: Terrain | Sequence[Terrain], path, periods: float = 2.0, dpi: int = 120, **kwargs
):
    """Write terrain_figure(terrains, periods, **kwargs) to ``path`` (PNG, PDF, SVG by suffix)."""
    fig = terrain_figure(terrains, periods=periods, **kwargs)
    fig.savefig(path, dpi=dpi)
    return path
