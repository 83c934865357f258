"""Study: which model did the paper simulate? The paper's observations that need no
value iteration, each measured under each implementation variant (docs/model.md, "Model and control
options"), as a pass/fail table.

Observations (the paper's claims, the criteria fixed before any run; nothing is tuned):
  (i)   a stable 28 deg period-one gait with PD + 2 kg m/s on flat ground: a fixed point of the
        step-to-step map at alpha_des = 28 deg, P = 2, with every Floquet multiplier |lambda| < 1;
  (ii)  the toe-off-only P = 2 cycle is fragile: a stable flat-ground cycle without hip torque
        exists, and from none of 14 places on the mild_bumps preset (the paper's bumps, 1/12 of
        the rough terrain's) does it walk 60 s;
  (iii) Fig. 3 on a 4 deg downhill slope: the PD walker's peak swing-leg angular velocity is more
        than 2x the passive walker's, and it walks 9 % +- 4.5 % faster. The passive walker is the
        variant's model without torque or toe-off; the PD walker has no toe-off and the paper's
        nominal set point, 28 deg (the paper does not give Fig. 3's). Both are period-one gaits.
        Beside the verdict, iii_holds_at_alpha_deg lists the set points of 10..40 deg (step 2) at
        which the same criterion holds: context, not a verdict.
  (iv)-(viii) need value iteration: forensics_policies.py states them and their criteria.
The variants run one at a time, then a few pairs. Verdicts are computed here from the rows. The
value-iteration observations use POLICY_MESH; the checked variants' (the default model unless told,
every variant with check_variants=["all"]) are run again on CHECK_MESHES and compared verdict by
verdict (mesh_check/; docs/forensics.md, "The mesh check").
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import cgopt

from . import forensics_policies as policies
from .gaits import TIGHT, bumps_trial, flat_gait
from .solving import Context
from .tables import cell, markdown_table, write_table

#: The variants: name -> (ModelParams fields, ControlParams fields) beyond the context's model.
VARIANTS = {
    "paper (defaults)": ({}, {}),
    "torque from_strike": ({}, {"torque_window": "from_strike"}),
    "torque from 100 deg": ({}, {"torque_window": "from_stance_angle", "torque_on_angle": math.radians(100)}),
    "swing_leg_only (diagnostic)": ({"hip_torque_forces": "swing_leg_only"}, {}),
    "toe-off after_strike": ({"toe_off_timing": "after_strike"}, {}),
    "toe-off before_next_strike": ({"toe_off_timing": "before_next_strike"}, {}),
    "m = 5 kg / mh = 10 kg": ({"m": 5.0, "mh": 10.0}, {}),
    "uniform_rod legs": ({"legs": "uniform_rod"}, {}),
    "collision trailing_toe_lifts": ({"collision": "trailing_toe_lifts"}, {}),
}
#: Plausible pairs: two departures from the text a code could make together.
PAIRS = {
    "from_strike + uniform_rod": ({"legs": "uniform_rod"}, {"torque_window": "from_strike"}),
    "from_strike + before_next_strike": (
        {"toe_off_timing": "before_next_strike"},
        {"torque_window": "from_strike"},
    ),
    "uniform_rod + before_next_strike": ({"legs": "uniform_rod", "toe_off_timing": "before_next_strike"}, {}),
}

#: The mesh of (iv)-(viii) for every variant: the paper's X2m-X4m counts with X1m nodes 10 cm apart.
#: The coarsest whose verdicts the paper's mesh leaves unchanged under every variant
#: (docs/forensics.md, "The mesh check"); 35 x 10 x 10 x 10 turned four of them.
POLICY_MESH = (70, 15, 14, 14)
#: The finer mesh on which the checked variants' (iv)-(viii) run again: the paper's 140 x 15 x 14 x 14.
CHECK_MESHES = ((140, 15, 14, 14),)
#: check_variants=["all"]: every variant run is checked.
CHECK_ALL = "all"
#: --quick: a smoke mesh, and one finer one to check it against.
QUICK_POLICY_MESH = (8, 5, 5, 5)
QUICK_CHECK_MESHES = ((10, 5, 5, 5),)

NOMINAL_ALPHA = math.radians(28.0)
#: Set points [deg] of the PD walker swept for (iii)'s context column (not the verdict).
SWEEP_DEG = list(range(10, 42, 2))
SLOPE = math.radians(-4.0)
#: A passive gait's neighbourhood on a few-degree slope (the classical walker's on 3 deg, DESIGN.md).
SLOPE_SEEDS = [np.array([-0.5347, -1.0924, 0.7150]), np.array([-0.45, -1.2, 0.6])]


def _model(ctx: Context, fields: dict) -> cgopt.ModelParams:
    d = ctx.model.to_dict()
    d.update(fields)
    m = cgopt.ModelParams(**d)
    m.validate()
    return m


def _control(fields: dict, passive: bool = False) -> cgopt.ControlParams:
    c = cgopt.ControlParams(**fields)
    if passive:
        c.kp = c.kd = 0.0
    return c


def _gait(sim, alpha, impulse, seeds=()):
    fp = flat_gait(sim, alpha, impulse, seeds)
    return fp, (float(np.max(np.abs(fp.eigenvalues))) if fp is not None else math.nan)


def observe_gait_28(model, control_fields: dict) -> dict:
    """(i): the 28 deg PD + 2 kg m/s gait on flat ground."""
    sim = cgopt.StepSimulator(model, _control(control_fields), cgopt.Terrain.flat(), TIGHT)
    fp, lam = _gait(sim, NOMINAL_ALPHA, 2.0)
    return {
        "i_exists": fp is not None,
        "i_max_abs_lambda": lam,
        "i_step_m": fp.step_length if fp is not None else math.nan,
        "i_pass": bool(fp is not None and fp.stable),
    }


def observe_toe_only(model, control_fields: dict, n_places: int) -> dict:
    """(ii): the toe-off-only P = 2 cycle on flat ground, then put down on the mild bumps."""
    passive = _control(control_fields, passive=True)
    sim = cgopt.StepSimulator(model, passive, cgopt.Terrain.flat(), TIGHT)
    fp, lam = _gait(sim, NOMINAL_ALPHA, 2.0)
    row = {
        "ii_exists": fp is not None,
        "ii_max_abs_lambda": lam,
        "ii_stable": bool(fp is not None and fp.stable),
    }
    if fp is not None and fp.stable:
        b = bumps_trial(model, passive, fp, NOMINAL_ALPHA, 2.0, n_places)
        row.update(ii_bumps_walked_60s=b["bumps_walked_60s"], ii_bumps_median_steps=b["bumps_median_steps"])
        row["ii_pass"] = b["bumps_walked_60s"] == 0
    else:
        row["ii_pass"] = False
    return row


def _peak_and_speed(sim, fp, alpha: float, impulse: float) -> tuple[float, float, float]:
    """Peak |swing-leg angular velocity| (absolute, dtheta1 + dtheta2) and peak |dtheta2| [rad/s]
    over one step of the gait, and its speed [m/s]."""
    s = cgopt.WalkerState.from_mesh(sim.model, sim.terrain, 0.0, *map(float, fp.z))
    outcome, tr = sim.step(s, alpha, impulse, trajectory=True, dt=0.0005)
    y = tr["y"]
    return (
        float(np.max(np.abs(y[:, 2] + y[:, 3]))),
        float(np.max(np.abs(y[:, 3]))),
        outcome.distance / outcome.duration,
    )


def observe_fig3(model, control_fields: dict, sweep: bool = True) -> dict:
    """(iii): the passive and the PD walker (no toe-off, 28 deg) on the 4 deg downhill slope; with
    `sweep`, the set points of SWEEP_DEG at which the criterion would hold (context, not a verdict)."""
    slope = cgopt.Terrain.slope(SLOPE)
    passive_sim = cgopt.StepSimulator(model, _control(control_fields, passive=True), slope, TIGHT)
    pd_sim = cgopt.StepSimulator(model, _control(control_fields), slope, TIGHT)
    p_fp, p_lam = _gait(passive_sim, 0.0, 0.0, SLOPE_SEEDS)
    d_fp, d_lam = _gait(pd_sim, NOMINAL_ALPHA, 0.0, SLOPE_SEEDS)
    row = {
        "iii_passive_gait": p_fp is not None,
        "iii_passive_lambda": p_lam,
        "iii_pd_gait": d_fp is not None,
        "iii_pd_lambda": d_lam,
    }
    if p_fp is None or d_fp is None:
        row["iii_pass"] = False
        return row
    p_peak, p_peak_rel, p_speed = _peak_and_speed(passive_sim, p_fp, 0.0, 0.0)
    d_peak, d_peak_rel, d_speed = _peak_and_speed(pd_sim, d_fp, NOMINAL_ALPHA, 0.0)
    row.update(
        iii_peak_ratio=d_peak / p_peak,
        iii_peak_ratio_dtheta2=d_peak_rel / p_peak_rel,
        iii_speed_gain_pct=100.0 * (d_speed / p_speed - 1.0),
        iii_passive_speed=p_speed,
    )
    row["iii_pass"] = _fig3_holds(p_fp, d_fp, row["iii_peak_ratio"], row["iii_speed_gain_pct"])
    if not sweep:
        row["iii_holds_at_alpha_deg"] = "not run"
        return row
    # Not a verdict (the paper gives no set point for Fig. 3): where else the criterion would hold.
    holds, near = [], [d_fp.z]
    for a_deg in SWEEP_DEG:
        fp = flat_gait(pd_sim, math.radians(a_deg), 0.0, near)
        if fp is None:
            continue
        near = [fp.z]
        peak, _, speed = _peak_and_speed(pd_sim, fp, math.radians(a_deg), 0.0)
        if _fig3_holds(p_fp, fp, peak / p_peak, 100.0 * (speed / p_speed - 1.0)):
            holds.append(a_deg)
    row["iii_holds_at_alpha_deg"] = " ".join(map(str, holds)) or "none"
    return row


def _fig3_holds(passive_fp, pd_fp, peak_ratio: float, speed_gain_pct: float) -> bool:
    """Fig. 3's claim: both gaits stable, peak ratio > 2, speed gain 9 % +- 4.5 %."""
    return bool(passive_fp.stable and pd_fp.stable and peak_ratio > 2.0 and abs(speed_gain_pct - 9.0) <= 4.5)


#: The verdict table's columns: (row key, header), (i)-(viii).
VERDICT_COLUMNS = (
    ("i_pass", "(i) 28 deg gait"),
    ("ii_pass", "(ii) fragile toe-off cycle"),
    ("iii_pass", "(iii) Fig. 3 on 4 deg"),
    ("iv_pass", "(iv) PD, flat gaps"),
    ("v_pass", "(v) PD, piecewise gaps"),
    ("vi_pass", "(vi) PD + toe-off, rough"),
    ("vii_pass", "(vii) one-step, rough"),
    ("viii_pass", "(viii) statistics"),
)


def _word(passed) -> str:
    """A verdict, a bool or its text as results.csv holds it, as pass/fail."""
    return "pass" if _true(passed) else "fail"


def verdict_table(rows: list[dict]) -> str:
    """The variant x observation table of pass/fail, from the rows (the columns they have)."""
    columns = [(k, h) for k, h in VERDICT_COLUMNS if any(k in r for r in rows)]
    body = [[r["variant"]] + [_word(r[k]) if k in r else "" for k, _ in columns] for r in rows]
    return markdown_table(["variant"] + [h for _, h in columns], body)


def _g(v) -> str:
    """A measurement (a number, or its text as results.csv holds it) to 3 significant digits."""
    return cell(float(v))


def gait_numbers_table(rows: list[dict]) -> str:
    """(i)-(iii)'s measurements per variant (rows as run() returns them or as results.csv reads them)."""
    header = [
        "variant",
        "(i) max \\|λ\\|",
        "(i) step [m]",
        "(ii) max \\|λ\\|",
        "(ii) median steps on the bumps",
    ]
    header += ["(iii) passive \\|λ\\|", "(iii) PD \\|λ\\|", "(iii) peak ratio", "(iii) speed gain [%]"]
    header += ["(iii) holds at α_des [deg]"]
    body = []
    for r in rows:
        cells = [r["variant"], _g(r["i_max_abs_lambda"]), _g(r["i_step_m"]), _g(r["ii_max_abs_lambda"])]
        cells += [_g(r.get("ii_bumps_median_steps", math.nan)), _g(r["iii_passive_lambda"])]
        cells += [_g(r["iii_pd_lambda"]), _g(r.get("iii_peak_ratio", math.nan))]
        cells += [_g(r.get("iii_speed_gain_pct", math.nan)), str(r.get("iii_holds_at_alpha_deg", ""))]
        body.append(cells)
    return markdown_table(header, body)


def policy_numbers_table(rows: list[dict]) -> str:
    """(iv)-(viii)'s measurements per variant: walk times [s] (lookahead / barycentric), the
    one-step planner's full walks / starts and longest walk, (viii)'s statistics (as above)."""
    header = ["variant", "(iv) flat gaps [s]", "(v) piecewise gaps [s]", "(vi) rough [s]"]
    header += ["(vii) walked / starts, longest [s]", "(viii a) optimal: height SD [cm] / α SD [deg]"]
    header += ["(viii b) one-step: height SD / α SD", "(viii c) downhill: shortest–longest step [cm]"]
    body = []
    for r in rows:
        walks = [
            f"{_g(r[f'{o}_lookahead_time_s'])} / {_g(r[f'{o}_barycentric_time_s'])}"
            for o in ("iv", "v", "vi")
        ]
        one_step = f"{r['vii_walked_full']} / {r['vii_starts']}, {_g(r['vii_best_time_s'])}"
        stats = [
            f"{_g(r[f'{p}_height_sd_cm'])} / {_g(r[f'{p}_alpha_sd_deg'])}"
            for p in ("viii_optimal", "viii_one_step")
        ]
        steps = f"{_g(r['viii_downhill_min_step_cm'])}–{_g(r['viii_downhill_max_step_cm'])}"
        body.append([r["variant"], *walks, one_step, *stats, steps])
    return markdown_table(header, body)


def mesh_check_table(rows: list[dict]) -> str:
    """The mesh check's verdicts and its main measurements, one line per (variant, mesh)."""
    header = ["variant", "mesh", *(f"({o})" for o in policies.OBSERVATIONS), "(viii) a / b / c"]
    header += ["unchanged", "(iv) / (v) / (vi) lookahead [s]", "(viii a) height SD [cm] / α SD [deg]"]
    body = []
    for r in rows:
        parts = " / ".join(_word(r[f"viii_{p}_pass"]) for p in ("optimal", "one_step", "downhill"))
        times = " / ".join(_g(r[f"{o}_lookahead_time_s"]) for o in ("iv", "v", "vi"))
        stats = f"{_g(r['viii_optimal_height_sd_cm'])} / {_g(r['viii_optimal_alpha_sd_deg'])}"
        verdicts = [_word(r[f"{o}_pass"]) for o in policies.OBSERVATIONS]
        body.append(
            [
                r["variant"],
                r["mesh"],
                *verdicts,
                parts,
                "yes" if _true(r["unchanged"]) else "no",
                times,
                stats,
            ]
        )
    return markdown_table(header, body)


def _true(v) -> bool:
    """A verdict, from a row (bool) or from results.csv (its text)."""
    return v == "True" if isinstance(v, str) else bool(v)


def observe_variant(
    ctx: Context,
    model_fields: dict,
    control_fields: dict,
    counts,
    duration: float,
    n_places: int,
    quick: bool,
) -> dict:
    """Every observation, (i)-(viii), of one variant: its measurements and verdicts (quick: without
    (iii)'s set-point sweep)."""
    model = _model(ctx, model_fields)
    row = {}
    row.update(observe_gait_28(model, control_fields))
    row.update(observe_toe_only(model, control_fields, n_places))
    row.update(observe_fig3(model, control_fields, sweep=not quick))
    row.update(policies.observe(replace(ctx, model=model), control_fields, counts, duration, n_places))
    row.update(policies.verdicts(row))
    return row


def mesh_check(
    ctx: Context,
    model_fields: dict,
    control_fields: dict,
    coarse_row: dict,
    meshes,
    duration: float,
    n_places: int,
) -> list[dict]:
    """(iv)-(viii) of one variant on finer meshes after its row on the sweep's mesh: one row per mesh
    (its verdicts, whether each equals the sweep mesh's, its measurements)."""
    vctx = replace(ctx, model=_model(ctx, model_fields))
    finer = []
    for counts in meshes:
        r = policies.observe(vctx, control_fields, counts, duration, n_places)
        r.update(policies.verdicts(r))
        finer.append(r)
    keys = list(finer[0]) if finer else []
    rows = []
    for r in [{k: coarse_row[k] for k in keys}] + finer:
        verdicts = {k: r[k] for k in keys if k.endswith("_pass")}
        unchanged = all(v == coarse_row[k] for k, v in verdicts.items())
        rows.append({"mesh": r["policy_mesh"], **verdicts, "unchanged": unchanged, **r})
        ctx.log(f"forensics mesh check {r['policy_mesh']}: verdicts unchanged {unchanged}")
    return rows


def run(
    ctx: Context,
    out: Path,
    quick: bool = False,
    mesh=None,
    variants=None,
    check_meshes=None,
    check_variants=None,
) -> list[dict]:
    """Every variant alone, then the pairs, through (i)-(viii) with (iv)-(viii) on `mesh`
    (POLICY_MESH); right after each of `check_variants` (default: the paper's model), its
    (iv)-(viii) again on `check_meshes` (CHECK_MESHES), into mesh_check/. variants: only these
    (names of VARIANTS or PAIRS); check_variants=["all"] checks every variant run. quick: the
    variants alone, QUICK_POLICY_MESH checked on QUICK_CHECK_MESHES, 20 s trials, 4 places, no
    sweep of (iii)'s set points."""
    known = {**VARIANTS, **PAIRS}
    check_all = list(check_variants or []) == [CHECK_ALL]
    unknown = [
        v for v in list(variants or []) + ([] if check_all else list(check_variants or [])) if v not in known
    ]
    if unknown:
        raise ValueError(
            f"unknown forensics variant(s) {unknown}; known: {', '.join(known)} "
            f"(check_variants also takes {CHECK_ALL!r} alone)"
        )
    out = Path(out) / "forensics"
    out.mkdir(parents=True, exist_ok=True)
    selected = {v: known[v] for v in variants} if variants else (dict(VARIANTS) if quick else known)
    counts = tuple(mesh or (QUICK_POLICY_MESH if quick else POLICY_MESH))
    if check_meshes is None:
        check_meshes = QUICK_CHECK_MESHES if quick else CHECK_MESHES
    if check_all:
        checked = set(selected)
    else:
        checked = set(check_variants) if check_variants else {next(iter(VARIANTS))}
    duration = 20.0 if quick else policies.PAPER_DURATION
    n_places = 4 if quick else 14
    rows, check_rows = [], []
    for name, (model_fields, control_fields) in selected.items():
        t0, c0 = time.perf_counter(), time.process_time()
        row = {"variant": name}
        row.update(observe_variant(ctx, model_fields, control_fields, counts, duration, n_places, quick))
        rows.append(row)
        verdicts = ", ".join(f"{h.split(' ')[0]} {_word(row[k])}" for k, h in VERDICT_COLUMNS)
        ctx.log(
            f"forensics {name}: {verdicts} ({time.perf_counter() - t0:.0f} s wall, "
            f"{time.process_time() - c0:.0f} s CPU)"
        )
        _write(out, rows, ctx)
        if check_meshes and name in checked:
            checks = mesh_check(ctx, model_fields, control_fields, row, check_meshes, duration, n_places)
            check_rows += [{"variant": name, **r} for r in checks]
            write_table(
                out / "mesh_check",
                check_rows,
                "Forensics: (iv)-(viii) on the sweep's mesh and on finer meshes",
                "unchanged: every verdict equals the variant's on the sweep's mesh (its first row).",
                ctx.conventions,
            )
            (out / "mesh_check" / "verdicts.md").write_text(mesh_check_table(check_rows) + "\n")
    return rows


def _write(out: Path, rows: list[dict], ctx: Context) -> None:
    write_table(
        out,
        rows,
        "Forensics: the paper's observations under each model variant",
        "Observations " + __doc__.split("Observations", 1)[1].strip() + "\n\n" + policies.__doc__.strip(),
        ctx.conventions,
    )
    (out / "verdicts.md").write_text(verdict_table(rows) + "\n")
    numbers = gait_numbers_table(rows) + "\n\n" + policy_numbers_table(rows)
    (out / "numbers.md").write_text(numbers + "\n")
