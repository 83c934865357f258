"""The paper's vocabulary: its meshes, low-level strategies, terrains, labels and claims.

Byl & Tedrake 2008, Sections II-D (the three low-level strategies) and III (the terrains). Every
object here is built by the cgopt core (ControlParams, ActionSet, terrain presets, MeshSpec); this
module only names them, so the studies and the tests speak of "pd_toe on rough" and mean the same
walker, controller and terrain.
"""

from __future__ import annotations

import math

import numpy as np

import cgopt

#: The paper's mesh (X1m, X2m, X3m, X4m node counts over MeshSpec.paper()'s ranges).
PAPER_MESH = (140, 15, 14, 14)
#: The paper's mesh with half its X1m nodes (10 cm apart): the single-study default.
DEFAULT_MESH = (70, 15, 14, 14)
#: A small mesh for smoke runs.
QUICK_MESH = (35, 10, 10, 10)


def counts_for(terrain_name: str, counts) -> tuple:
    """The mesh counts used on a terrain: on flat ground X1m is irrelevant (every X1m node has the
    same transitions), so 4 X1m nodes do."""
    return (4,) + tuple(counts[1:]) if terrain_name == "flat" else tuple(counts)


def mesh_name(counts) -> str:
    """'140x15x14x14'."""
    return "x".join(map(str, counts))


def parse_mesh(text: str) -> tuple[int, int, int, int]:
    """'140x15x14x14' -> (140, 15, 14, 14); raises ValueError unless four counts >= 2."""
    parts = tuple(int(p) for p in text.lower().split("x"))
    if len(parts) != 4 or min(parts) < 2:
        raise ValueError(f"a mesh is N1xN2xN3xN4 (each >= 2), got {text!r}")
    return parts


def mesh_spec(counts) -> cgopt.MeshSpec:
    """The paper's mesh ranges with the given node counts."""
    p = cgopt.MeshSpec.paper()
    return cgopt.MeshSpec(list(counts), p.min, p.max)


# ---------------------------------------------------------------------------------------------
# Low-level strategies (paper, Section II-D)


def paper_alphas() -> list[float]:
    """The paper's 21 set points alpha_des [rad], 15..45 deg."""
    return list(cgopt.ActionSet.paper_default().alpha_des)


def strategy(name: str):
    """(ControlParams, ActionSet) of a low-level strategy (paper, Section II-D; names in STRATEGY_LABEL)."""
    if name == "pd_only":
        return cgopt.ControlParams(100.0, 10.0), cgopt.ActionSet(paper_alphas(), [0.0])
    if name == "pd_only_wide":  # PD only with smaller set points too: 21 alpha_des 5..45 deg
        return cgopt.ControlParams(100.0, 10.0), cgopt.ActionSet(
            list(np.radians(np.linspace(5, 45, 21))), [0.0]
        )
    if name == "toe_only":  # no torque: alpha_des is irrelevant, one constant impulse
        return cgopt.ControlParams.passive(), cgopt.ActionSet([math.radians(30.0)], [2.0])
    if name == "toe_only_grid":  # the paper's first setting: 21 impulses 0..2
        return cgopt.ControlParams.passive(), cgopt.ActionSet(
            [math.radians(30.0)], list(np.linspace(0.0, 2.0, 21))
        )
    if name == "pd_toe":
        return cgopt.ControlParams(), cgopt.ActionSet.paper_default()
    if name == "pd_toe_p_grid":  # ours: both of the paper's control choices at once, P chosen per step
        return cgopt.ControlParams(), cgopt.ActionSet(paper_alphas(), [0.0, 0.5, 1.0, 1.5, 2.0])
    if name == "pd_toe_strong":  # ours: impulses beyond the paper's 2 kg m/s
        return cgopt.ControlParams(), cgopt.ActionSet(paper_alphas(), [2.0, 3.0, 4.0])
    raise ValueError(f"unknown strategy {name!r} (known: {', '.join(STRATEGY_LABEL)})")


STRATEGY_LABEL = {
    "pd_only": "PD only (21 alpha_des, P = 0)",
    "pd_only_wide": "PD only (21 alpha_des 5..45 deg, P = 0)",
    "toe_only": "toe-off only (P = 2)",
    "toe_only_grid": "toe-off only (21 P in 0..2)",
    "pd_toe": "PD + toe-off (21 alpha_des, P = 2)",
    "pd_toe_p_grid": "PD + toe-off (21 alpha_des x P in 0, 0.5, .., 2)",
    "pd_toe_strong": "PD + toe-off (21 alpha_des x P in 2, 3, 4)",
}

#: The strategies study's cases, in order of priority (the paper's headline result first);
#: pd_only_wide is ours.
STRATEGY_CASES = [
    ("pd_toe", ["rough", "flat", "flat_gaps", "piecewise_gaps", "downhill", "mild_bumps"]),
    ("toe_only", ["flat", "mild_bumps", "flat_gaps", "piecewise_gaps", "downhill", "rough"]),
    ("pd_only", ["flat_gaps", "piecewise_gaps", "downhill", "flat", "mild_bumps", "rough"]),
    ("toe_only_grid", ["flat", "mild_bumps"]),
    ("pd_only_wide", ["flat", "flat_gaps", "piecewise_gaps"]),
]

#: What the paper says of a (strategy, terrain) case.
PAPER_CLAIM = {
    ("pd_toe", "rough"): "walks 60 s (SD 4.7 cm, max-to-min 19.1 cm)",
    ("pd_only", "flat_gaps"): "negotiated (gaps 11 cm mean, 18 max)",
    ("pd_only", "piecewise_gaps"): "negotiated (SD 1.07 cm, gaps 8/10 cm)",
    ("pd_only", "downhill"): "negotiated (4 deg, SD 1.26 cm)",
    ("pd_only_wide", "flat_gaps"): "negotiated (gaps 11 cm mean, 18 max)",
    ("pd_only_wide", "piecewise_gaps"): "negotiated (SD 1.07 cm, gaps 8/10 cm)",
    ("toe_only", "mild_bumps"): "trips within a few steps",
    ("toe_only_grid", "mild_bumps"): "quickly falls even with P chosen",
    ("toe_only", "flat"): "fragile but steady limit cycle",
}


# ---------------------------------------------------------------------------------------------
# Terrains (paper, Section III; presets fixed by their statistics, docs/terrain.md)


def terrain_of(name: str, scale: float = 1.0):
    """A preset (the paper's terrains), 'flat', or 'family:<name>' (cgopt.make_terrain, seed 1)."""
    if name == "flat":
        return cgopt.Terrain.flat(7.0)
    if name.startswith("family:"):
        return cgopt.make_terrain(name.split(":", 1)[1], seed=1, scale=scale)
    return cgopt.terrain_preset(name, scale).terrain


def terrain_statistics(name: str, scale: float = 1.0) -> dict:
    """SD, max-to-min (detrended, over the part the paper's numbers describe), gaps [cm] and grade [deg]."""
    if name == "flat":
        return {"sd_cm": 0.0, "max_to_min_cm": 0.0, "gap_mean_cm": 0.0, "gap_max_cm": 0.0, "grade_deg": 0.0}
    if name.startswith("family:"):
        s = cgopt.terrain_stats(terrain_of(name, scale))
    else:
        s = cgopt.terrain_preset(name, scale).measured()
    return {
        "sd_cm": 100 * s.detrended.sd,
        "max_to_min_cm": 100 * s.detrended.max_to_min,
        "gap_mean_cm": 100 * s.gap_mean if s.gap_count else 0.0,
        "gap_max_cm": 100 * s.gap_max if s.gap_count else 0.0,
        "grade_deg": s.net_slope_deg,
    }


def failure_name(code: int) -> str:
    """The name of a Transitions.outcome code."""
    if code == cgopt.LEFT_MESH:
        return "left_mesh"
    if code == cgopt.INVALID_NODE:
        return "invalid_node"
    return cgopt.STEP_FAILURES[code]


def model_params(toe_extension: str | None = None, toe_off: str | None = None) -> cgopt.ModelParams:
    """The paper's walker (m = mh = 2 kg, a = b = 0.5 m) with the given contact conventions
    (docs/model.md; None: the default)."""
    base = cgopt.ModelParams()
    return cgopt.ModelParams(
        toe_extension=toe_extension or base.toe_extension, toe_off=toe_off or base.toe_off
    )
