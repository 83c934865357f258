"""The rimless wheel on deterministic terrains (docs/rimless_wheel.md, "Deterministic terrains"):
its value-iteration policy against every fixed push on a terrain where each fixed push provably
fails, trials that reproduce the closed-form map step by step, the step's closed-form time in the
walks, cg_solve's pipeline for walker = rimless_wheel on a preset terrain (build, value iteration,
trial) and cg_solve's errors for the terrains that do not apply."""

import math
import subprocess

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path

DOWN_DEG, UP_DEG = 10.0, 7.0


def tent_terrain():
    """Down 10 deg for L1, up 7 deg for 6 m: a closed period."""
    up = 6.0
    down = up * math.tan(math.radians(UP_DEG)) / math.tan(math.radians(DOWN_DEG))
    return cgopt.Terrain.from_knots([0.0, down], [0.0, -down * math.tan(math.radians(DOWN_DEG))], down + up)


def pushing_wheel(terrain):
    return cgopt.RimlessWheelOnTerrain(
        cgopt.RimlessWheelParams(push_min=0, push_max=2, push_count=3), terrain
    )


def test_value_iteration_walks_where_every_fixed_push_falls():
    # 8 spokes, l = 1: the fixed point of a push e on slope gamma is omega*^2 = 2 e + 15.02 sin(gamma)
    # (cos^2(2 alpha) = 1/2). Up 7 deg the wheel must have (pushed) omega^2 > 2.54 to vault: e = 0
    # and e = 1 (omega*^2 + 2 = 2.17) fall there within a few steps; e = 2 keeps walking, but down
    # 10 deg its omega* = 2.57 rad/s passes the box's 2.3 (a speed limit: mesh_exit_is_fall). Only
    # pushing on the way up and not on the way down walks on.
    terrain = tent_terrain()
    wheel = pushing_wheel(terrain)
    mesh = cgopt.MeshSpec.periodic_and_line(102, terrain.period, 47, 0.0, 2.3)
    T = cgopt.build_deterministic_walker_transitions(wheel, mesh)
    assert T.num_nodes == 102 * 47 and T.num_actions == 3
    sol = cgopt.value_iteration(T, cgopt.SolverParams())
    assert sol.converged
    params = cgopt.TrialParams(duration=60.0)
    start = [0.0, 1.5]
    best = cgopt.run_walker_trial(
        wheel, start, mesh=mesh, policy=sol.policy, params=params, mesh_exit_is_fall=True
    )
    assert not best["fell"] and best["time"] >= 60.0
    assert set(best["action"]) == {0, 1, 2}
    for action, why in [(0, "fell_backward"), (1, "fell_backward"), (2, "left_mesh")]:
        fixed = cgopt.run_walker_trial(
            wheel, start, action=action, mesh=mesh, params=params, mesh_exit_is_fall=True
        )
        assert fixed["fell"] and fixed["failure_name"] == why, action
        assert fixed["total_distance"] < best["total_distance"] / 10
        last_slope = wheel.slope_at(fixed["start"][-1][0])
        assert (last_slope < 0) if why == "fell_backward" else (last_slope > 0)  # up / down
    # The optimal value dominates every fixed push's: each push alone is a one-action wheel.
    node = cgopt.Mesh(mesh).nearest_node(start + [0.0, 0.0])
    for push in (0.0, 1.0, 2.0):
        alone = cgopt.RimlessWheelOnTerrain(cgopt.RimlessWheelParams(push_min=push), terrain)
        value = cgopt.value_iteration(cgopt.build_deterministic_walker_transitions(alone, mesh)).value
        assert np.all(sol.value >= value - 1e-6 * (1 + value))
        assert sol.value[node] > value[node] + 1.0


def test_trial_steps_are_the_closed_form_map_on_the_slope_at_each_foothold():
    terrain = tent_terrain()
    wheel = pushing_wheel(terrain)
    policy = np.array([0, 1, 2] * 34 * 47, dtype=np.int32)  # any policy: the rows must follow the map
    mesh = cgopt.MeshSpec.periodic_and_line(102, terrain.period, 47, 0.0, 4.0)
    trial = cgopt.run_walker_trial(
        wheel, [0.3, 2.0], mesh=mesh, policy=policy, params=cgopt.TrialParams(duration=20)
    )
    assert len(trial["action"]) > 10
    t = 0.0
    for i, (x, omega) in enumerate(trial["start"]):
        assert trial["t_start"][i] == t
        d = wheel.wheel.step_detail(
            omega, wheel.wheel.push_energy(int(trial["action"][i])), wheel.slope_at(x)
        )
        assert trial["ok"][i] == d.vaults
        if not d.vaults:
            break
        assert trial["next"][i][1] == d.omega_next
        assert trial["duration"][i] == d.duration
        assert trial["next"][i][0] == x + trial["distance"][i]
        t += d.duration
    assert trial["time"] == pytest.approx(t, rel=1e-15)


def test_walks_on_a_constant_slope_take_the_fixed_points_step_time():
    # From the fixed point on a constant slope every step is the same: the walk's time is its steps
    # times the one step's closed-form time.
    wheel = cgopt.RimlessWheel()
    gamma = math.radians(8.0)
    w = wheel.fixed_point(gamma)
    terrain = cgopt.StochasticTerrainParams(mean_slope=-gamma, slope_sd=0.0, samples=1)
    walks = cgopt.run_walker_walks(
        wheel, terrain, [w], params=cgopt.StochasticWalkParams(walks=3, max_steps=500)
    )
    step = wheel.step_detail(w, 0.0, gamma)
    np.testing.assert_allclose(walks["time"], 500 * step.duration, rtol=1e-12)
    assert 0.5 < step.duration < 0.6  # 0.556 s: 1.38 m/s


WHEEL_ON_ROUGH = """
[model]
walker = rimless_wheel
[rimless_wheel]
push_max = 2
push_count = 3
omega_count = 41
x_count = 70
[terrain]
type = preset
preset = rough
scale = 0.5
[trial]
controller = policy_nearest
duration = 10
[initial]
x1 = 0.2
omega = 2.0
[output]
dir = {dir}
"""


def test_the_pipeline_runs_the_wheel_on_a_preset_terrain(tmp_path):
    # cg_solve's pipeline in-process (cgopt.run): build, value iteration, trial.
    run = cgopt.run(cgopt.Config.parse(WHEEL_ON_ROUGH.format(dir=tmp_path / "run")), threads=1)
    assert run.summary["transitions"]["rows"] == 70 * 41 * 3  # nodes x pushes
    assert run.summary["solve"]["converged"]
    assert run.policy.shape == (70 * 41,)
    # The trial the pipeline wrote (steps.csv) is the one Python runs with the run's policy.
    wheel = cgopt.RimlessWheelOnTerrain(cgopt.RimlessWheelParams(push_max=2, push_count=3), run.terrain)
    mesh = cgopt.MeshSpec.periodic_and_line(70, 7.0, 41, 0.0, 4.0)
    trial = cgopt.run_walker_trial(
        wheel, [0.2, 2.0], mesh=mesh, policy=run.policy, params=cgopt.TrialParams(duration=10)
    )
    columns = ["step", "t_start", "x", "omega", "action", "ok", "failure", "distance", "duration"]
    assert list(run.steps) == columns
    np.testing.assert_array_equal(run.steps["action"], trial["action"])
    np.testing.assert_array_equal(run.steps["ok"], trial["ok"])
    np.testing.assert_allclose(run.steps["x"], trial["start"][:, 0], rtol=1e-15)
    np.testing.assert_allclose(run.steps["duration"], trial["duration"], rtol=1e-15)
    assert run.summary["trial"]["distance"] == pytest.approx(trial["total_distance"], rel=1e-14)
    assert run.summary["trial"]["fell"] == trial["fell"]
    pytest.importorskip("matplotlib")
    assert [p.name for p in cgopt.plot_run(run)] == ["footholds.png"]


@pytest.mark.parametrize(
    "terrain, message",
    [
        ("type = steps\n", "does not see a riser"),
        ("type = preset\npreset = rough\nperiod = 5\n", "period"),
    ],
)
def test_terrains_the_wheel_cannot_step_on_are_named(tmp_path, terrain, message):
    cfg = tmp_path / "bad.ini"
    cfg.write_text(f"[model]\nwalker = rimless_wheel\n[terrain]\n{terrain}[trial]\ncontroller = fixed\n")
    r = subprocess.run([cg_solve_path(), str(cfg), "--resolved"], capture_output=True, text=True)
    assert r.returncode != 0
    assert message in r.stderr, r.stderr
