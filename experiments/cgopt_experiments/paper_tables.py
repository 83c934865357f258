"""The tables of docs/results.md, rendered from the rows of the paper's runs (paper.py).

Each renderer takes the rows of one section (every run's rows, with ``toe_extension`` and
``toe_off`` first, as docs/data/<section>/results.csv holds them) and returns a Markdown table.
They choose, order and format; they compute nothing but ranges and counts of what the rows say.
A case a run did not produce is shown as "–".
"""

from __future__ import annotations

import math

from cgopt import ToeExtension, ToeOffModel

from .tables import markdown_table
from .vocabulary import STRATEGY_CASES

DASH = "–"
WHEN_CLEAR, AT_VERTICAL = ToeExtension.when_clear, ToeExtension.at_vertical
SEQUENTIAL, SIMULTANEOUS = ToeOffModel.sequential, ToeOffModel.simultaneous
BOTH = (AT_VERTICAL, WHEN_CLEAR)  # the tables' column order


def _where(rows, **match) -> list[dict]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def _one(rows, **match) -> dict | None:
    found = _where(rows, **match)
    return found[0] if found else None


def _num(v) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def _signed(v: float, digits: int) -> str:
    """'+1.30', '−0.41' (a true minus sign), '0' for zero."""
    if v == 0:
        return "0"
    return f"{v:+.{digits}f}".replace("-", "−")


def _pct(v) -> str:
    x = _num(v)
    return DASH if math.isnan(x) else f"{100 * x:.0f} %"


def _deg_runs(values, step: float = 2.0) -> str:
    """'22°–26°' (a run of set points `step` apart), runs joined by ', '."""
    vals = sorted(values)
    if not vals:
        return DASH
    runs, start, prev = [], vals[0], vals[0]
    for v in vals[1:] + [None]:
        if v is not None and v - prev <= step + 1e-9:
            prev = v
            continue
        runs.append(f"{start:g}°" if start == prev else f"{start:g}°–{prev:g}°")
        if v is not None:
            start = prev = v
    return ", ".join(runs)


def _span(values, fmt: str) -> str:
    vals = [v for v in values if not math.isnan(v)]
    return f"{min(vals):{fmt}}–{max(vals):{fmt}}" if vals else DASH


def _trial(time_s, steps, failure) -> str:
    """'**60.2 s**' for a walk that did not fall, else '4.6 s (6 steps), fell_backward'."""
    if failure == "none":
        return f"**{_num(time_s):.1f} s**"
    return f"{_num(time_s):.1f} s ({steps} steps), {failure}"


def _counts(text: str) -> dict:
    """{'a': 3, 'b': 1} from the rows' 'a 3, b 1' (solving.count_text)."""
    out = {}
    for item in str(text).split(", "):
        if item:
            name, n = item.rsplit(" ", 1)
            out[name] = int(n)
    return out


# ---------------------------------------------------------------------------------------------
# 1. gaits


def _gaits(rows, e, strategy="pd_toe", impulse=None):
    match = {"toe_extension": e, "toe_off": SEQUENTIAL, "strategy": strategy, "exists": True}
    if impulse is not None:
        match["impulse"] = impulse
    return _where(rows, **match)


def gaits_pd_toe(rows) -> str:
    """Per impulse: the set points with a PD + toe-off gait under each convention; for when_clear
    the gaits whose legs cross after vertical, their step lengths, speeds and largest |eigenvalue|."""
    impulses = sorted({r["impulse"] for r in _where(rows, strategy="pd_toe", exists=True)})
    body = []
    for p in impulses:
        wc = _gaits(rows, WHEN_CLEAR, impulse=p)
        crossed = [r["alpha_des_deg"] for r in wc if r.get("crossed_after_vertical") is True]
        body.append(
            [f"{p:g}"]
            + [_deg_runs([r["alpha_des_deg"] for r in _gaits(rows, e, impulse=p)]) for e in BOTH]
            + [
                ", ".join(f"{a:g}°" for a in sorted(crossed)) or DASH,
                _span([_num(r["step_length_m"]) for r in wc], ".2f"),
                _span([_num(r["speed_m_s"]) for r in wc], ".2f"),
                _span([_num(r["max_abs_eig"]) for r in wc], ".2f"),
            ]
        )
    return markdown_table(
        [
            "PD + toe-off, P [kg·m/s]",
            "`at_vertical`: α_des with a gait",
            "`when_clear`: α_des with a gait",
            "`when_clear` only: crossed after vertical",
            "`when_clear`: step length [m]",
            "speed [m/s]",
            "max \\|λ\\|",
        ],
        body,
    )


def _basin(r) -> str:
    if r is None:
        return "no gait"
    if r.get("stable") is not True:
        return "unstable"
    return " / ".join(_pct(r.get(f"basin_{x}")) for x in ("0.01", "0.05", "0.2"))


def gaits_basins(rows) -> str:
    """The basins of the PD + toe-off gaits at the paper's P = 2 under each convention."""
    alphas = sorted({r["alpha_des_deg"] for r in _where(rows, strategy="pd_toe", impulse=2.0, exists=True)})
    body = [
        [f"PD + toe-off, α_des = {a:g}°"]
        + [_basin(_one(_gaits(rows, e, impulse=2.0), alpha_des_deg=a)) for e in BOTH]
        for a in alphas
    ]
    return markdown_table(
        ["gait", "`at_vertical`: r = 1 % / 5 % / 20 %", "`when_clear`: r = 1 % / 5 % / 20 %"], body
    )


def gaits_toe_only(rows) -> str:
    """The toe-off-only gaits under when_clear: step length, |eigenvalue|, basin, and the mild bumps."""
    body = []
    for r in sorted(_gaits(rows, WHEN_CLEAR, strategy="toe_only"), key=lambda r: r["impulse"]):
        bumps = f"{_num(r['bumps_median_steps']):g} / {r['bumps_max_steps']}; {r['bumps_failures']}"
        body.append(
            [
                f"{r['impulse']:g}",
                f"{_num(r['step_length_m']):.2f}",
                f"{_num(r['max_abs_eig']):.3f}",
                _basin(r),
                bumps,
            ]
        )
    return markdown_table(
        [
            "P [kg·m/s]",
            "step length [m]",
            "max \\|λ\\|",
            "basin r = 1 % / 5 % / 20 %",
            "on the mild bumps (14 starts): median / most steps, how they ended",
        ],
        body,
    )


# ---------------------------------------------------------------------------------------------
# 2. strategies


def _strategy_cells(r) -> list[str]:
    if r is None:
        return [DASH] * 3
    return [
        f"{_num(r['J_max_m']):.2f} / {r['walking_nodes']}",
        _trial(r["barycentric_best_time_s"], r["barycentric_best_steps"], r["barycentric_failure"]),
        _trial(r["lookahead_best_time_s"], r["lookahead_best_steps"], r["lookahead_failure"]),
    ]


def strategies_table(rows) -> str:
    """Every case of STRATEGY_CASES: J_max / walking nodes and the best trials, per convention."""
    body = []
    for strat, terrains in STRATEGY_CASES:
        for t in terrains:
            cells = [
                _strategy_cells(_one(rows, toe_extension=e, toe_off=SEQUENTIAL, strategy=strat, terrain=t))
                for e in BOTH
            ]
            if any(c != [DASH] * 3 for c in cells):
                body.append([strat, t] + cells[0] + cells[1])
    header = ["strategy", "terrain"] + [
        f"{e}: {h}" for e in BOTH for h in ("J_max [m] / walking nodes", "barycentric", "lookahead")
    ]
    return markdown_table(header, body)


# ---------------------------------------------------------------------------------------------
# 3. one_step and the toe-off models


def _argmax(r) -> str:
    if r is None:
        return DASH
    if r["walked_full"] == r["starts"]:
        return f"**{_num(r['best_time_s']):.1f} s**"
    return f"{_num(r['best_time_s']):.1f} s ({r['best_steps']} steps)"


def _cycle(r) -> str:
    if r is None:
        return DASH
    return (
        f"{_num(r['median_time_s']):.1f} s / {r['walked_full']} of {r['starts']} "
        f"(best {_num(r['best_time_s']):.1f} s)"
    )


def _cases(rows, key: str) -> list:
    """The values of `key` in order of first appearance."""
    seen = []
    for r in rows:
        if r[key] not in seen:
            seen.append(r[key])
    return seen


def _nested(rows, outer: str, inner: str):
    """The (outer, inner) pairs of values the rows hold, in order of first appearance."""
    for a in _cases(rows, outer):
        for b in _cases(_where(rows, **{outer: a}), inner):
            yield a, b


def one_step_table(rows) -> str:
    """Per scale and controller: the argmax start's trial and the cycle starts, per convention; the
    when_clear cycle starts' longest trial's step-height and alpha SDs."""
    rows = _where(rows, toe_off=SEQUENTIAL)
    body = []
    for scale, name in _nested(rows, "scale", "controller"):
        cells = []
        for e in BOTH:
            m = {"toe_extension": e, "scale": scale, "controller": name}
            cells += [_argmax(_one(rows, start="argmax", **m)), _cycle(_one(rows, start="cycle", **m))]
        c = _one(rows, toe_extension=WHEN_CLEAR, scale=scale, controller=name, start="cycle")
        sds = f"{_num(c['step_height_sd_cm']):.2f} cm, {_num(c['alpha_sd_deg']):.1f}°" if c else DASH
        body.append([f"{scale}", name] + cells + [sds])
    header = [
        "scale",
        "controller",
        "at_vertical: argmax",
        "at_vertical: cycle starts median / walked 60 s",
        "when_clear: argmax",
        "when_clear: cycle starts median / walked 60 s",
        "when_clear: longest cycle-start trial's SDs (step height, α)",
    ]
    return markdown_table(header, body)


def _argmax_and_cycle(rows, **m) -> str:
    a, c = _one(rows, start="argmax", **m), _one(rows, start="cycle", **m)
    if a is None or c is None:
        return DASH
    t = (
        f"**{_num(a['best_time_s']):.1f} s**"
        if a["walked_full"] == a["starts"]
        else f"{_num(a['best_time_s']):.1f} s"
    )
    return f"{t} / {c['walked_full']} of {c['starts']}"


def toe_off_table(rows) -> str:
    """Per convention, toe-off model and scale: the argmax start's time / cycle starts that walk,
    for the optimal policy and the one-step planners."""
    body = []
    for e in (WHEN_CLEAR, AT_VERTICAL):
        for p, scale in _nested(_where(rows, toe_extension=e), "toe_off", "scale"):
            sub = _where(rows, toe_extension=e, toe_off=p, scale=scale)
            cells = [
                _argmax_and_cycle(sub, controller=name)
                for name in ("optimal_barycentric", "optimal_lookahead", "one_step_28", "one_step_30")
            ]
            c = _one(sub, controller="optimal_barycentric", start="cycle")
            body.append([e, p, f"{scale}"] + cells + [c["best_failure"] if c else DASH])
    return markdown_table(
        [
            "toe extension",
            "toe-off model",
            "scale",
            "optimal (barycentric): argmax / cycle starts walked 60 s",
            "optimal (lookahead)",
            "one-step from 28°",
            "one-step from 30°",
            "why the barycentric policy's longest cycle-start trial ended",
        ],
        body,
    )


def toe_off_toe_only_table(rows) -> str:
    """Toe-off alone per terrain under each convention and toe-off model: the lookahead's best trial."""
    body = []
    for e in (WHEN_CLEAR, AT_VERTICAL):
        sub = _where(rows, toe_extension=e)
        for t in _cases(sub, "terrain"):
            cells = []
            for p in ToeOffModel:
                r = _one(sub, toe_off=p, terrain=t)
                cells.append(
                    _trial(r["lookahead_best_time_s"], r["lookahead_best_steps"], r["lookahead_failure"])
                    if r
                    else DASH
                )
            body.append([e, t] + cells)
    return markdown_table(["toe extension", "terrain", "`sequential`", "`simultaneous`", "`unchecked`"], body)


# ---------------------------------------------------------------------------------------------
# 4. interpolation, 5. scan


def interpolation_table(rows) -> str:
    """Per strategy and controller: trials that landed in a gap / walked 30 s / other falls."""
    rows = _where(rows, toe_off=SEQUENTIAL)
    body = []
    for strat, kind in _nested(rows, "strategy", "controller"):
        cells = []
        for e in BOTH:
            r = _one(rows, toe_extension=e, strategy=strat, controller=kind)
            cells.append(
                DASH
                if r is None
                else f"{r['landed_in_gap']} ({_num(r['landed_in_gap_pct']):.1f} %) / {r['walked_full']} / "
                f"{r['other_failures'] or 'none'}"
            )
        body.append([strat, kind] + cells)
    return markdown_table(
        [
            "strategy",
            "controller",
            "at_vertical: in a gap / walked 30 s / other falls",
            "when_clear: in a gap / walked 30 s / other falls",
        ],
        body,
    )


def _scale_cell(r) -> str:
    if r is None:
        return DASH
    hi = _num(r["smallest_failing_scale"])
    return f"**{_num(r['largest_walking_scale']):.3f}** ({'none' if math.isnan(hi) else f'{hi:.3f}'})"


def scan_table(rows) -> str:
    """Per terrain: the largest walking scale (first failing) per convention, and the when_clear
    terrain's statistics at that scale."""
    rows = _where(rows, toe_off=SEQUENTIAL)
    body = []
    for t in _cases(rows, "terrain"):
        wc = _one(rows, toe_extension=WHEN_CLEAR, terrain=t)
        stats = []
        if wc is not None and _num(wc["sd_cm_at_scale"]) > 0:
            stats.append(
                f"SD {_num(wc['sd_cm_at_scale']):.2f} cm, max-min {_num(wc['max_to_min_cm_at_scale']):.1f} cm"
            )
        if wc is not None and _num(wc["gap_mean_cm_at_scale"]) > 0:
            stats.append(
                f"gaps mean {_num(wc['gap_mean_cm_at_scale']):.1f} cm, "
                f"max {_num(wc['gap_max_cm_at_scale']):.1f} cm"
            )
        stats = "; ".join(stats) or DASH
        body.append([t] + [_scale_cell(_one(rows, toe_extension=e, terrain=t)) for e in BOTH] + [stats])
    return markdown_table(
        [
            "terrain",
            "`at_vertical`: largest walking scale (first failing)",
            "`when_clear`: largest walking scale (first failing)",
            "`when_clear`: terrain at that scale",
        ],
        body,
    )


# ---------------------------------------------------------------------------------------------
# 6. ledger, 7. airborne

#: The ledger table shows the last LEDGER_STEPS steps of every walk that fell at these scales.
LEDGER_SCALES = (1.0, 0.5)
LEDGER_STEPS = 3


def ledger_table(rows) -> str:
    """The last steps of each optimal walk that fell (scales LEDGER_SCALES), per convention."""
    body = []
    for e in (WHEN_CLEAR, AT_VERTICAL):
        for scale in LEDGER_SCALES:
            walk = sorted(
                _where(rows, toe_extension=e, toe_off=SEQUENTIAL, scale=scale), key=lambda r: r["step"]
            )
            if not walk or walk[-1]["failure"] == "none":
                continue
            shown = walk[-LEDGER_STEPS:]
            top_rise = max((_num(r["rise_cm"]) for r in shown[:-1]), default=math.nan)
            for i, r in enumerate(shown):
                failed = r["failure"] != "none"
                rise = _num(r["rise_cm"])
                rise_text = "" if math.isnan(rise) else _signed(rise, 1)
                vault = f"{_num(r['vault_energy_J']):.2f}"
                body.append(
                    [
                        f"`{e}`, scale {scale:g}" if i == 0 else "",
                        f"{r['step']}",
                        f"{_num(r['x1']):.2f}",
                        f"{_num(r['kinetic_after_strike_J']):.2f}",
                        f"**{vault}**" if failed else vault,
                        f"{_num(r['toe_off_work_J']):.2f}",
                        f"{_num(r['collision_loss_J']):.2f}",
                        _signed(_num(r["hip_work_J"]), 2),
                        f"**{rise_text}**" if rise_text and rise == top_rise else rise_text,
                        f"**{r['failure'].replace('_', ' ')}**" if failed else "step",
                    ]
                )
    return markdown_table(
        [
            "convention",
            "step",
            "x mod 7 [m]",
            "kinetic energy after the strike [J]",
            "vault [J]",
            "toe-off work [J]",
            "collision loss [J]",
            "hip work [J]",
            "rise [cm]",
            "outcome",
        ],
        body,
    )


def airborne_table(rows) -> str:
    """Per terrain and push: the share of valid nodes each toe-off model calls airborne."""
    body = []
    for t, p in _nested(rows, "terrain", "impulse"):
        seq = _one(rows, terrain=t, impulse=p, toe_off_model=SEQUENTIAL)
        sim = _one(rows, terrain=t, impulse=p, toe_off_model=SIMULTANEOUS)
        sim_cell = DASH
        if sim is not None:
            c = _counts(sim["reasons"])
            sim_cell = (
                f"{_num(sim['airborne_pct']):.1f} % ({c.get('ground_pulls', 0)} / "
                f"{c.get('trailing_toe_stays', 0)})"
            )
        body.append(
            [
                f"{t} ({(seq or sim)['mesh']})",
                f"→ 0 ({p:.0e})".replace("e-0", "e-") if p < 1e-6 else f"{p:g}",
                f"{_num(seq['airborne_pct']):.1f} %" if seq else DASH,
                sim_cell,
                f"{_num(sim['differs_from_sequential_pct']):.1f} %" if sim else DASH,
            ]
        )
    return markdown_table(
        [
            "terrain (mesh)",
            "push P [kg·m/s]",
            "`sequential`: airborne nodes",
            "`simultaneous`: airborne nodes (ground pulls / trailing toe stays)",
            "the two verdicts differ",
        ],
        body,
    )


#: The generated tables of docs/results.md, by marker name.
RENDERERS = {
    "gaits_pd_toe": gaits_pd_toe,
    "gaits_basins": gaits_basins,
    "gaits_toe_only": gaits_toe_only,
    "strategies": strategies_table,
    "one_step": one_step_table,
    "interpolation": interpolation_table,
    "scan": scan_table,
    "ledger": ledger_table,
    "airborne": airborne_table,
    "toe_off": toe_off_table,
    "toe_off_toe_only": toe_off_toe_only_table,
}
#: The section of paper.SECTIONS each table is rendered from.
SECTION_OF = {name: ("gaits" if name.startswith("gaits") else name) for name in RENDERERS}
