"""Trial metrics from Python and the paper-style figures (cgopt.plots): every plot runs on a short
real trial and writes a PNG; the walker's GIF has several frames."""

import math

import numpy as np
import pytest

import cgopt

pytest.importorskip("matplotlib")
PIL = pytest.importorskip("PIL.Image")

# Footholds on flat ground under alpha_des = 30 deg are about 0.49 m apart: the fifth lands in this gap.
GAP = (2.40, 2.55)


@pytest.fixture(scope="module")
def setup():
    model = cgopt.ModelParams()
    terrain = cgopt.Terrain.flat().with_gaps([GAP])
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), terrain)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    trial = cgopt.run_trial(
        sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=6.0, record_trajectory=True)
    )
    return model, terrain, trial


@pytest.fixture(scope="module")
def small_solution():
    """A tiny MDP on flat ground with a gap: enough for value and policy slices."""
    model = cgopt.ModelParams()
    terrain = cgopt.Terrain.flat().with_gaps([GAP])
    spec = cgopt.MeshSpec([14, 5, 4, 4], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])
    actions = cgopt.ActionSet([math.radians(a) for a in (26.0, 30.0, 34.0)], [2.0])
    T = cgopt.build_transitions(model, cgopt.ControlParams(), terrain, spec, actions, threads=2)
    sol = cgopt.value_iteration(T, cgopt.SolverParams(gamma=0.9, tol=1e-6))
    return terrain, spec, actions, sol


def check_png(fig, path):
    fig.savefig(path, dpi=60)
    with PIL.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] > 100 and im.size[1] > 100


def test_the_trial_falls_into_the_gap(setup):
    _, _, trial = setup
    assert trial.fell and trial.failure == "landed_in_gap"
    assert trial.successful_steps == 4


def test_trial_metrics_agree_with_the_table(setup):
    model, terrain, trial = setup
    m = cgopt.trial_metrics(trial, terrain)
    tab = cgopt.trial_table(trial, model, terrain)
    assert m.steps == trial.successful_steps and m.fell and m.failure == "landed_in_gap"
    assert len(m.foothold_x) == m.steps + 1 and len(tab["x"]) == len(trial.steps)
    ok = tab["ok"]
    assert ok.dtype == bool and ok[:-1].all() and not ok[-1]
    assert cgopt.STEP_FAILURES[tab["failure"][-1]] == "landed_in_gap"
    assert np.isnan(tab["step_length"][-1]) and np.isnan(tab["alpha_at_strike"][-1])
    np.testing.assert_allclose(np.diff(m.foothold_x), tab["step_length"][:-1], atol=1e-12)
    np.testing.assert_allclose(m.alpha_at_strike, tab["alpha_at_strike"][:-1])
    np.testing.assert_allclose(m.foothold_phase, np.mod(m.foothold_x, terrain.period), atol=1e-12)
    assert m.alpha_sd == pytest.approx(np.std(m.alpha_at_strike), abs=1e-12)
    assert m.step_height_sd == 0.0  # flat ground
    assert m.alpha_des_sd == 0.0  # a fixed action
    d = m.as_dict()
    assert d["steps"] == m.steps and d["failure"] == "landed_in_gap"
    for key in (
        "t_start",
        "duration",
        "foothold_h",
        "alpha_des",
        "impulse",
        "x1",
        "x2",
        "dtheta1",
        "dtheta2",
    ):
        assert tab[key].shape == (len(trial.steps),)


def test_plot_terrain_writes_png(setup, tmp_path):
    _, terrain, _ = setup
    fig = cgopt.plots.plot_terrain(terrain, periods=1)
    assert fig.axes[0].get_xlabel() == "x [m]"
    check_png(fig, tmp_path / "terrain.png")


@pytest.mark.parametrize("kind", ["trial", "metrics", "array"])
def test_plot_footholds_takes_trials_metrics_or_positions(setup, tmp_path, kind):
    model, terrain, trial = setup
    data = {
        "trial": trial,
        "metrics": cgopt.trial_metrics(trial, terrain),
        "array": cgopt.trial_metrics(trial, terrain).foothold_x,
    }[kind]
    fig = cgopt.plot_footholds(terrain, data, periods=2, title="footholds")
    dots_ax, ground_ax = fig.axes
    x_dots, y_dots = dots_ax.lines[0].get_data()
    assert len(x_dots) == trial.successful_steps + 1
    np.testing.assert_array_equal(y_dots, np.arange(len(x_dots)))  # earliest lowest
    assert ground_ax.get_xlabel().endswith("[m]")
    check_png(fig, tmp_path / f"footholds_{kind}.png")


def test_plot_footholds_into_one_axes(setup, tmp_path):
    _, terrain, trial = setup
    fig = cgopt.plot_footholds(terrain, trial)
    ax = cgopt.plots._new_figure(6, 3).subplots()
    assert cgopt.plot_footholds(terrain, trial, ax=ax) is ax.figure
    check_png(ax.figure, tmp_path / "footholds_one.png")
    assert len(fig.axes) == 2


def test_plot_dynamic_states_writes_png(setup, tmp_path):
    _, _, trial = setup
    fig = cgopt.plot_dynamic_states(trial, title="states")
    assert len(fig.axes) == 4
    assert fig.axes[-1].get_xlabel() == "time [s]"
    check_png(fig, tmp_path / "states.png")
    check_png(cgopt.plot_dynamic_states(trial, degrees=True, t_range=(0.0, 2.0)), tmp_path / "states_deg.png")


def test_plot_dynamic_states_needs_a_trajectory(setup):
    model, terrain, _ = setup
    sim = cgopt.StepSimulator(model, cgopt.ControlParams(), terrain)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    bare = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=1.0))
    with pytest.raises(ValueError, match="record_trajectory"):
        cgopt.plot_dynamic_states(bare)


def test_plot_value_and_policy_slices_write_png(small_solution, tmp_path):
    terrain, spec, actions, sol = small_solution
    fig = cgopt.plot_value_slice(spec, sol.value, dims=(0, 1), fixed={2: -1.0, 3: 0.6}, terrain=terrain)
    image = fig.axes[0].collections[0].get_array()
    assert image.shape == (spec.count[1], spec.count[0])
    assert np.nanmax(image) <= np.max(sol.value) + 1e-12
    check_png(fig, tmp_path / "value.png")
    fig = cgopt.plot_policy_slice(
        spec, sol.policy, actions, dims=(2, 3), fixed={0: 1.0, 1: -0.5}, values=sol.value
    )
    shown = fig.axes[0].collections[0].get_array()
    assert shown.shape == (spec.count[3], spec.count[2])
    allowed = np.degrees(actions.alpha_des)
    assert all(np.isclose(allowed, v).any() for v in shown.compressed())
    check_png(fig, tmp_path / "policy.png")
    with pytest.raises(ValueError, match="nodes"):
        cgopt.plot_value_slice(spec, sol.value[:-1])


def test_animate_walker_writes_a_gif_with_frames(setup, tmp_path):
    model, terrain, trial = setup
    path = tmp_path / "walker.gif"
    cgopt.animate_walker(model, terrain, trial, path, fps=10, max_frames=12, dpi=50)
    with PIL.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
