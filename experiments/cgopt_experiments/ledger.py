"""Study: the energy ledger (energy_ledger.hpp) of the optimal policy's longest walk on the rough
preset, step by step: where the energy goes, and what the step it falls in would have needed."""

from __future__ import annotations

import math
from pathlib import Path

import cgopt

from .one_step import DEFAULT_SCALES
from .solving import Context, best_trial, solve
from .tables import savefig, write_table
from .vocabulary import DEFAULT_MESH, QUICK_MESH, strategy, terrain_of


def vault_energy(model, terrain, step) -> float:
    """The potential energy the stance leg must gain to reach vertical with the legs as at the step's
    launch [J]: a lower bound on the kinetic energy the step needs (the swing leg's motion aside)."""
    o = step.outcome
    up = cgopt.WalkerState(o.launch.x, math.pi / 2, o.launch.theta2, 0.0, 0.0)
    return cgopt.potential_energy(model, up, float(terrain.height(o.launch.x))) - step.energy.launch_potential


def run(ctx: Context, out: Path, quick: bool = False, mesh=None, scales=DEFAULT_SCALES) -> list[dict]:
    """PD + toe-off, value lookahead from the best of the highest-value nodes, 60 s, one row per
    step (the last one is the failed step), at each scale of the rough preset (quick: scale 1,
    QUICK_MESH)."""
    out = Path(out) / "ledger"
    out.mkdir(parents=True, exist_ok=True)
    counts = mesh or (QUICK_MESH if quick else DEFAULT_MESH)
    control, actions = strategy("pd_toe")
    rows = []
    for scale in [1.0] if quick else scales:
        terrain = terrain_of("rough", scale)
        s = solve(ctx, terrain, control, actions, counts, label=f"ledger rough x{scale:g}")
        _, (_, trial) = best_trial(s, "lookahead", 60.0, ctx.starts_top)
        weight = s.model.total_mass * s.model.g
        for i, st in enumerate(trial.steps):
            e, o = st.energy, st.outcome
            vault = vault_energy(s.model, terrain, st)
            rows.append(
                {
                    "scale": scale,
                    "step": i,
                    "x1": o.start.x % terrain.period,
                    "failure": o.failure,
                    "alpha_des_deg": math.degrees(st.action.alpha_des),
                    "kinetic_after_strike_J": e.launch_kinetic,
                    "vault_energy_J": vault,
                    "toe_off_work_J": e.toe_off_work,
                    "collision_loss_J": e.collision_loss,
                    "hip_work_J": e.hip_work,
                    "rise_cm": 100 * e.rise,
                    "rise_energy_J": weight * e.rise,
                    "energy_change_J": e.end - e.pre_strike,
                    "residual_J": e.residual(),
                }
            )
        savefig(
            cgopt.plot_energy_ledger(
                trial,
                s.model,
                title=f"rough x{scale:g}: optimal (lookahead), {trial.successful_steps} "
                f"steps, {trial.failure}",
            ),
            out / f"ledger_rough{scale:g}.png",
        )
        ctx.log(f"ledger rough x{scale}: {trial.successful_steps} steps, {trial.failure}")
    write_table(
        out,
        rows,
        "Energy ledger of the optimal policy on the rough terrain",
        "PD + toe-off, value lookahead from the best of the highest-value nodes, one row per step "
        "(the last one is the failed step). rise_energy = m_total g rise, the potential energy a step's "
        "rise takes; the kinetic energy after the strike is what the walker has to pay it with. vault_energy: "
        "the potential energy the stance leg gains in reaching vertical with the legs as at the strike "
        "(a lower bound on the kinetic energy a step needs, the swing leg's motion aside).",
        ctx.conventions,
    )
    return rows
