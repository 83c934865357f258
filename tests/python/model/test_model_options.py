"""The model's two contact conventions end to end: ModelParams, the INI file, the transitions
identity, cg_solve's summary, and the gaits each convention has on flat ground."""

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path
from small_job import small_job_template

#: The options of issues 28 and 30 (docs/model.md; the objective: docs/actuation.md): omitted from
#: records at their defaults.
MODEL_OPTIONS = {
    "legs": "point",
    "hip_torque_forces": "with_reaction",
    "toe_off_timing": "rewound",
    "collision": "plastic",
}
CONTROL_OPTIONS = {
    "torque_window": "after_vertical",
    "torque_on_angle": math.radians(100.0),
    "torque_limit": 0.0,
    "objective": "distance",
    "work_weight": 0.0,
}


def test_model_params_take_both_options_and_refuse_unknown_names():
    m = cgopt.ModelParams(toe_extension="when_clear", toe_off="simultaneous")
    assert (m.toe_extension, m.toe_off) == ("when_clear", "simultaneous")
    assert "when_clear" in repr(m)
    m.toe_off = "unchecked"
    assert m.toe_off == "unchecked"
    with pytest.raises(ValueError, match="allowed: at_vertical, when_clear; got 'sometimes'"):
        cgopt.ModelParams(toe_extension="sometimes")
    with pytest.raises(ValueError, match="allowed: sequential, simultaneous, unchecked; got 'later'"):
        m.toe_off = "later"


def test_configuration_reads_writes_and_checks_the_options():
    c = cgopt.Config.parse("[model]\ntoe_extension = when_clear\ntoe_off = simultaneous\n")
    assert (c.model.toe_extension, c.model.toe_off) == ("when_clear", "simultaneous")
    again = cgopt.Config.parse(c.to_ini())
    assert (again.model.toe_extension, again.model.toe_off) == ("when_clear", "simultaneous")
    with pytest.raises(cgopt.ConfigError, match="toe_extension"):
        cgopt.Config.parse("[model]\ntoe_extension = telescoping\n")


def test_every_option_has_its_own_transitions_identity():
    terrain, spec, actions = cgopt.Terrain.flat(), cgopt.MeshSpec.paper(), cgopt.ActionSet.paper_default()
    idents = {
        cgopt.transitions_identity(
            cgopt.ModelParams(toe_extension=e, toe_off=o),
            cgopt.ControlParams(),
            terrain,
            cgopt.SimulatorParams(),
            spec,
            actions,
        )
        for e in ("at_vertical", "when_clear")
        for o in ("sequential", "simultaneous", "unchecked")
    }
    assert len(idents) == 6


def test_cg_solve_records_the_model_and_the_energy_ledger(tmp_path):
    cfg = tmp_path / "wc.ini"
    job = small_job_template(
        {
            "model": {"toe_extension": "when_clear"},
            "mesh": {"x1_count": 4},
            "trial": {"controller": "fixed"},
            "action": {"alpha_des_deg": 28},
            "initial": {"x2": -0.465, "dtheta1": -1.0659, "dtheta2": 0.6028},
        }
    )
    cfg.write_text(job.format(dir=tmp_path / "run"))
    r = subprocess.run([cg_solve_path(), str(cfg)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    # Every field, but the options left out at their defaults (parameter_fields.hpp).
    model = cgopt.ModelParams(toe_extension="when_clear", toe_off="sequential").to_dict()
    assert summary["model"] == {k: v for k, v in model.items() if k not in MODEL_OPTIONS}
    control = cgopt.ControlParams().to_dict()
    assert summary["control"] == {k: v for k, v in control.items() if k not in CONTROL_OPTIONS}
    assert (
        "toe_extension=when_clear"
        in cgopt.Transitions.load(str(tmp_path / "run" / "transitions.trn")).identity
    )
    steps = cgopt.load_run(tmp_path / "run").steps
    assert summary["trial"]["time"] >= 10 and not summary["trial"]["fell"]  # the 28 deg gait walks
    assert np.all(np.abs(steps["ledger_residual"]) < 1e-5)
    assert np.all(steps["toe_off_work"] > 0) and np.all(steps["collision_loss"] > 0)


TIGHT = cgopt.SimulatorParams(cgopt.IntegratorParams(rtol=1e-11, atol=1e-12))  # for Newton's Jacobian


def _gait(
    toe_extension,
    alpha_deg,
    impulse,
    kp=100.0,
    seeds=([-0.47, -1.07, 0.6], [-0.24, -0.66, 0.08], [-0.49, -1.03, 0.65]),
):
    model = cgopt.ModelParams(toe_extension=toe_extension)
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(kp=kp, kd=kp / 10), cgopt.Terrain.flat(), TIGHT)
    for z0 in seeds:
        fp = cgopt.find_fixed_point(sim, z0, alpha_des=math.radians(alpha_deg), impulse=impulse)
        if fp is not None:
            return fp
    return None


def test_the_28_degree_gait_exists_only_with_the_telescoping_toe():
    # Its legs cross after the stance leg is vertical: an extended toe would be driven into the ground.
    fp = _gait("when_clear", 28.0, 2.0)
    assert fp is not None and fp.stable and fp.outcome.legs_crossed_after_gate
    assert fp.outcome.extension_time > fp.outcome.gate_time
    assert _gait("at_vertical", 28.0, 2.0) is None
    # Where the legs cross before vertical (30 deg) the two conventions give the same gait.
    a, b = _gait("at_vertical", 30.0, 2.0), _gait("when_clear", 30.0, 2.0)
    assert a is not None and b is not None
    np.testing.assert_allclose(a.z, b.z, atol=1e-8)  # Newton may take other paths to it


def test_toe_off_alone_has_a_stable_gait_only_with_the_telescoping_toe():
    fp = _gait("when_clear", 30.0, 0.5, kp=0.0)
    assert fp is not None and fp.stable and fp.outcome.legs_crossed_after_gate
    assert _gait("at_vertical", 30.0, 0.5, kp=0.0) is None


def test_energy_ledger_plot(tmp_path):
    model = cgopt.ModelParams(toe_extension="when_clear")
    terrain = cgopt.terrain_preset("mild_bumps").terrain
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), terrain)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.465, -1.0659, 0.6028)
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(28), 2.0), cgopt.TrialParams(duration=8))
    table = cgopt.trial_table(trial, model, terrain)
    assert np.all(np.abs(table["ledger_residual"]) < 1e-6)
    np.testing.assert_allclose(table["energy_end"][:-1], table["energy_pre_strike"][1:], atol=1e-10)
    # The figure draws the ledger of every step but the first (its opening strike is the start
    # state rewound): toe-off and hip work and the collision loss as bars, the energy before each
    # strike as a line, as the steps' own ledgers say.
    fig = cgopt.plot_energy_ledger(trial, model)
    top, bottom = fig.axes[:2]
    ledgers = [s.energy for s in trial.steps][1:]
    toe, hip, loss = (top.containers[i] for i in range(3))
    np.testing.assert_allclose([b.get_height() for b in toe], [e.toe_off_work for e in ledgers])
    np.testing.assert_allclose([b.get_height() for b in hip], [e.hip_work for e in ledgers])
    np.testing.assert_allclose([b.get_height() for b in loss], [-e.collision_loss for e in ledgers])
    np.testing.assert_allclose(bottom.lines[0].get_ydata(), [e.pre_strike for e in ledgers])
    np.testing.assert_allclose(bottom.lines[0].get_xdata(), np.arange(1, len(trial.steps)))
    fig.savefig(tmp_path / "ledger.png")


def test_toe_off_alone_cycle_trips_on_mild_bumps_within_a_few_steps():
    # The paper's Section III-B test: the impulse-only walker (P = 2) on its flat-ground cycle meets
    # bumps 1/12 of the rough terrain's and trips after a few steps. (Its map has a second, unstable
    # fixed point nearby: test_the_toe_off_only_cycle_has_the_unstable_neighbour_the_docs_cite.)
    fp = _gait("when_clear", 30.0, 2.0, kp=0.0, seeds=([-0.49, -1.05, 0.575],))
    assert fp is not None and fp.stable
    model = cgopt.ModelParams(toe_extension="when_clear")
    bumps = cgopt.terrain_preset("mild_bumps").terrain
    sim = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), bumps, TIGHT)
    flat = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), cgopt.Terrain.flat(), TIGHT)
    for x1 in (0.0, 2.5, 5.0):
        s0 = cgopt.WalkerState.from_mesh(model, bumps, x1, *map(float, fp.z))
        trial = cgopt.run_trial(sim, s0, cgopt.Action(0.5, 2.0), cgopt.TrialParams(duration=60))
        assert trial.fell and trial.successful_steps < 15
    on_flat = cgopt.run_trial(
        flat,
        cgopt.WalkerState.from_mesh(model, cgopt.Terrain.flat(), 0.0, *map(float, fp.z)),
        cgopt.Action(0.5, 2.0),
        cgopt.TrialParams(duration=60),
    )
    assert not on_flat.fell  # on the cycle itself it walks


def test_the_toe_off_only_cycle_has_the_unstable_neighbour_the_docs_cite():
    # docs/results.md (section 1) cites docs/data/gaits/toe_only_fixed_points.json: Newton from 27
    # seeds around the P = 2 cycle reaches that cycle and one unstable fixed point. Recomputed here
    # with the script that wrote the file; the committed numbers must still be what it gives.
    import sys

    root = Path(__file__).resolve().parents[3]
    sys.path.insert(0, str(root / "scripts"))
    try:
        import toe_only_fixed_points
    finally:
        sys.path.remove(str(root / "scripts"))
    committed = json.loads((root / "docs/data/gaits/toe_only_fixed_points.json").read_text())
    now = toe_only_fixed_points.compute()
    assert [f["stable"] for f in now["fixed_points"]] == [True, False]
    assert len(committed["fixed_points"]) == len(now["fixed_points"])
    for c, n in zip(committed["fixed_points"], now["fixed_points"]):
        np.testing.assert_allclose(n["z"], c["z"], atol=1e-8)
        np.testing.assert_allclose(n["abs_eigenvalues"], c["abs_eigenvalues"], atol=1e-5)
        assert n["residual"] < 1e-9
    unstable = now["fixed_points"][1]
    # The numbers the docs print, rounded as printed.
    assert [round(v, 3) for v in unstable["z"]] == [-0.492, -1.076, 0.542]
    assert round(unstable["abs_eigenvalues"][0], 2) == 1.67


def test_the_new_options_take_their_names_and_default_to_the_paper():
    m, c = cgopt.ModelParams(), cgopt.ControlParams()
    for name, default in MODEL_OPTIONS.items():
        assert getattr(m, name) == default
    for name, default in CONTROL_OPTIONS.items():
        assert getattr(c, name) == (
            default if isinstance(default, str) else pytest.approx(default, rel=1e-15)
        )
    assert cgopt.LegMass.names() == ["point", "uniform_rod"]
    assert cgopt.HipTorqueForces.names() == ["with_reaction", "swing_leg_only"]
    assert cgopt.ToeOffTiming.names() == ["rewound", "after_strike", "before_next_strike"]
    assert cgopt.CollisionModel.names() == ["plastic", "trailing_toe_lifts"]
    assert cgopt.TorqueWindow.names() == ["after_vertical", "from_strike", "from_stance_angle"]
    rods = cgopt.ModelParams(legs=cgopt.LegMass.uniform_rod)
    assert rods.leg_inertia == pytest.approx(2.0 / 12.0)
    with pytest.raises(ValueError, match="a = b"):
        cgopt.ModelParams(legs="uniform_rod", a=0.4, b=0.6).validate()
    with pytest.raises(ValueError, match="allowed: after_vertical, from_strike, from_stance_angle"):
        cgopt.ControlParams(torque_window="early")
    with pytest.raises(ValueError, match="torque_limit"):
        cgopt.ControlParams(torque_limit=-1.0)
    limited = cgopt.ControlParams(torque_limit=5.0)
    assert limited.pd_torque(0.5, 0.0, 0.0) == 5.0 and limited.pd_torque(0.5, 0.48, 0.0) == pytest.approx(2.0)
    assert cgopt.ControlParams(torque_window="from_strike").torque_on_theta1 == math.inf
    mix = cgopt.ModelParams.with_mass_distribution(4.0, 0.3)
    assert mix.total_mass == pytest.approx(6.0) and mix.mh / mix.m == pytest.approx(4.0)
    assert mix.a == pytest.approx(0.3) and mix.leg_length == pytest.approx(1.0)


def _identity(model=None, control=None, actions=None):
    return cgopt.transitions_identity(
        model or cgopt.ModelParams(),
        control or cgopt.ControlParams(),
        cgopt.Terrain.flat(),
        cgopt.SimulatorParams(),
        cgopt.MeshSpec.paper(),
        actions or cgopt.ActionSet.paper_default(),
    )


def test_the_identity_names_an_option_only_when_it_differs_from_the_paper():
    paper = _identity()
    for name in [*MODEL_OPTIONS, *CONTROL_OPTIONS]:
        assert f" {name}=" not in paper
    variants = {
        "legs=uniform_rod": _identity(model=cgopt.ModelParams(legs="uniform_rod")),
        "hip_torque_forces=swing_leg_only": _identity(
            model=cgopt.ModelParams(hip_torque_forces="swing_leg_only")
        ),
        "toe_off_timing=after_strike": _identity(model=cgopt.ModelParams(toe_off_timing="after_strike")),
        "toe_off_timing=before_next_strike": _identity(
            model=cgopt.ModelParams(toe_off_timing="before_next_strike")
        ),
        "collision=trailing_toe_lifts": _identity(model=cgopt.ModelParams(collision="trailing_toe_lifts")),
        "torque_window=from_strike": _identity(control=cgopt.ControlParams(torque_window="from_strike")),
        "torque_limit=5": _identity(control=cgopt.ControlParams(torque_limit=5.0)),
        "kp=50": _identity(control=cgopt.ControlParams(kp=50.0)),
        "objective=cost_of_transport work_weight=2": _identity(
            control=cgopt.ControlParams(objective="cost_of_transport", work_weight=2.0)
        ),
    }
    for text, identity in variants.items():
        assert text in identity
    angle = _identity(
        control=cgopt.ControlParams(torque_window="from_stance_angle", torque_on_angle=math.radians(110))
    )
    assert "torque_window=from_stance_angle" in angle and "torque_on_angle=" in angle
    assert len({paper, angle, *variants.values()}) == len(variants) + 2
    # Explicitly set to its default, an option is the paper's model: the same identity, the same cache.
    assert (
        _identity(model=cgopt.ModelParams(legs="point"), control=cgopt.ControlParams(torque_limit=0.0))
        == paper
    )


def test_the_configuration_reads_the_options_and_resolves_defaults_as_before():
    text = (
        "[model]\nlegs = uniform_rod\ntoe_off_timing = before_next_strike\ncollision = trailing_toe_lifts\n"
        "hip_torque_forces = swing_leg_only\n[control]\ntorque_window = from_stance_angle\n"
        "torque_on_angle_deg = 110\ntorque_limit = 12\nkp = 80\n"
        "[actions]\nimpulse_min = 0\nimpulse_max = 6\nimpulse_count = 5\n"
    )
    c = cgopt.Config.parse(text)
    assert (c.model.legs, c.model.toe_off_timing, c.model.collision) == (
        "uniform_rod",
        "before_next_strike",
        "trailing_toe_lifts",
    )
    assert c.control.torque_on_angle == pytest.approx(math.radians(110)) and c.control.torque_limit == 12.0
    assert list(c.actions.impulse) == [0.0, 1.5, 3.0, 4.5, 6.0]  # no cap at the paper's 2 kg m/s
    resolved = c.to_ini()
    for line in (
        "legs = uniform_rod",
        "torque_window = from_stance_angle",
        "torque_on_angle_deg = 110",
        "torque_limit = 12",
    ):
        assert line in resolved
    again = cgopt.Config.parse(resolved)
    assert (
        again.control.torque_window == "from_stance_angle"
        and again.model.hip_torque_forces == "swing_leg_only"
    )
    default = cgopt.Config.parse("").to_ini()
    assert "torque_window" not in default and "legs" not in default  # the resolved file of today's jobs
    assert "torque_window = after_vertical" in cgopt.Config.parse("").to_ini(every_key=True)
    with pytest.raises(cgopt.ConfigError, match="torque_on_angle_deg"):
        cgopt.Config.parse("[control]\ntorque_on_angle_deg = 80\n")
    with pytest.raises(cgopt.ConfigError, match="a = b"):
        cgopt.Config.parse("[model]\nlegs = uniform_rod\na = 0.3\nb = 0.7\n")


@pytest.mark.parametrize(
    "model, control",
    [
        (dict(legs="uniform_rod"), {}),
        (dict(toe_off_timing="after_strike"), {}),
        (dict(toe_off_timing="before_next_strike"), {}),
        ({}, dict(torque_window="from_strike", torque_limit=10.0)),
        (dict(hip_torque_forces="swing_leg_only"), {}),
    ],
)
def test_a_trial_under_an_option_keeps_its_energy_ledger_closed(model, control):
    m, c = cgopt.ModelParams(**model), cgopt.ControlParams(**control)
    terrain = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(m, c, terrain)
    s0 = cgopt.WalkerState.from_mesh(m, terrain, 0.0, -0.465, -1.0659, 0.6028)
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(28), 3.0), cgopt.TrialParams(duration=5.0))
    assert len(trial.steps) >= 1
    for step in trial.steps:
        e = step.energy
        # A saturating torque's kinks cost the hip work's quadrature its order (docs/model.md).
        assert abs(e.residual()) < (1e-4 if c.torque_limit > 0 else 1e-5)
        assert e.toe_off_work >= 0.0


def test_cost_of_transport_is_the_actuators_positive_work_per_weight_and_distance():
    model = cgopt.ModelParams()
    flat = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), flat)
    s0 = cgopt.WalkerState.from_mesh(model, flat, 0.0, -0.465, -1.0659, 0.6028)
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(28), 2.0), cgopt.TrialParams(duration=10))
    table = cgopt.trial_table(trial, model, flat)
    m = cgopt.trial_metrics(trial, flat)
    ok = table["ok"]
    # The sums are the successful steps' ledgers; the hip's positive work bounds its net work.
    assert m.toe_off_work == pytest.approx(table["toe_off_work"][ok].sum(), rel=1e-12)
    assert m.hip_positive_work == pytest.approx(table["hip_positive_work"][ok].sum(), rel=1e-12)
    assert np.all(table["hip_positive_work"] >= np.maximum(table["hip_work"], 0.0))
    assert m.positive_work == pytest.approx(m.toe_off_work + m.hip_positive_work, rel=1e-15)
    cot = cgopt.cost_of_transport(m, model)
    assert cot == pytest.approx(m.positive_work / (model.total_mass * model.g * m.distance), rel=1e-15)
    # This PD gait's hip works against itself: about 2.6 J in and nearly as much out per step.
    assert m.hip_positive_work > 5 * m.toe_off_work and 0.05 < cot < 0.2  # measured 0.109 over 20 s
    # A larger push adds the work the ledger says: toe-off work grows with the impulse.
    weak = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(28), 1.0), cgopt.TrialParams(duration=3))
    assert weak.steps[0].energy.toe_off_work < trial.steps[0].energy.toe_off_work
    # A passive walker has no hip work, and a trial without distance no cost of transport.
    passive = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), flat)
    tp = cgopt.run_trial(passive, s0, cgopt.Action(math.radians(28), 0.0), cgopt.TrialParams(duration=3))
    assert all(st.energy.hip_positive_work == 0.0 for st in tp.steps)
    slow = cgopt.WalkerState.from_mesh(model, flat, 0.0, -0.465, -0.1, 0.0)  # falls back at once
    fell = cgopt.run_trial(sim, slow, cgopt.Action(math.radians(28), 0.0), cgopt.TrialParams(duration=3))
    assert fell.fell and fell.distance == 0.0
    assert math.isnan(cgopt.cost_of_transport(cgopt.trial_metrics(fell, flat), model))
