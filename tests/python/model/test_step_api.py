"""The Python step API: mesh coordinates, single and batched steps, trajectories, errors."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

import cgopt

ROOT = Path(__file__).resolve().parents[3]


def test_version_matches_pyproject():
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert cgopt.__version__ == version


@settings(max_examples=60, deadline=None)
@given(
    x1=st.floats(0, 6.99),
    x2=st.floats(-0.85, -0.15),
    d1=st.floats(-3, -0.4),
    d2=st.floats(-0.1, 5.1),
    slope=st.floats(-0.1, 0.1),
)
def test_mesh_coordinates_round_trip(x1, x2, d1, d2, slope):
    model = cgopt.ModelParams()
    terrain = cgopt.Terrain.slope(slope)
    s = cgopt.WalkerState.from_mesh(model, terrain, x1, x2, d1, d2)
    m = s.to_mesh(model, terrain)
    assert (m.x1, m.x2, m.dtheta1, m.dtheta2) == pytest.approx((x1, x2, d1, d2), abs=1e-12)
    # both toes on the ground, legs of equal length
    p = cgopt.walker_points(model, s, float(terrain.height(s.x)))
    assert p["swing_toe"][1] == pytest.approx(float(terrain.height(p["swing_toe"][0])), abs=1e-12)
    assert s.alpha < 0


def test_from_mesh_rejects_impossible_states():
    model, terrain = cgopt.ModelParams(), cgopt.Terrain.flat()
    with pytest.raises(ValueError, match="cannot both touch"):
        cgopt.WalkerState.from_mesh(model, terrain, 0.0, -2.5, -1.0, 0.0)
    with pytest.raises(ValueError, match="x2"):
        cgopt.WalkerState.from_mesh(model, terrain, 0.0, 0.1, -1.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        cgopt.WalkerState.from_mesh(model, terrain, float("nan"), -0.5, -1.0, 0.0)


def test_bad_parameters_are_refused_with_their_name():
    with pytest.raises(ValueError, match=r"ModelParams\.m"):
        cgopt.ModelParams(m=-1.0)
    with pytest.raises(ValueError, match="impulse"):
        cgopt.Action(0.5, -1.0)
    with pytest.raises(ValueError, match="odeint"):
        cgopt.IntegratorParams(kind="rk4")


def test_batched_steps_equal_single_steps():
    model, terrain = cgopt.ModelParams(), cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), terrain)
    rng = np.random.default_rng(0)
    states = np.array(
        [
            cgopt.WalkerState.from_mesh(
                model, terrain, 0.0, rng.uniform(-0.85, -0.15), rng.uniform(-3, -0.4), rng.uniform(-0.1, 5.1)
            ).as_array()
            for _ in range(40)
        ]
    )
    alpha = np.full(40, math.radians(30))
    impulse = np.full(40, 2.0)
    out = sim.step_batch(states, alpha, impulse)
    assert out["ok"].any() and not out["ok"].all()
    for i in range(40):
        o, _ = sim.step(cgopt.WalkerState(*states[i]), alpha[i], impulse[i])
        assert out["ok"][i] == o.ok
        assert cgopt.STEP_FAILURES[out["failure"][i]] == o.failure
        if o.ok:
            np.testing.assert_array_equal(out["next"][i], o.next.as_array())
            assert out["distance"][i] == o.distance
    with pytest.raises(ValueError, match="shape"):
        sim.step_batch(states[:, :4], alpha, impulse)


def test_trajectory_has_time_state_and_torque():
    model, terrain = cgopt.ModelParams(), cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), terrain)
    s = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    o, tr = sim.step(s, math.radians(30), 2.0, trajectory=True, dt=0.01)
    assert o.ok
    assert tr["y"].shape == (len(tr["t"]), 4)
    assert tr["t"][0] == 0.0 and tr["t"][-1] == pytest.approx(o.duration)
    gate = tr["t"] < o.gate_time
    assert np.all(tr["torque"][gate] == 0.0)
    assert np.any(tr["torque"][~gate] != 0.0)


def test_cg_solve_reports_its_version():
    exe = Path(sys.executable).parent / "cg_solve"
    if not exe.exists():
        pytest.skip("cg_solve is not installed next to this Python")
    out = subprocess.run([str(exe), "--version"], capture_output=True, text=True, check=True).stdout
    assert cgopt.__version__ in out
