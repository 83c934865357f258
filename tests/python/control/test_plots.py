"""Trial metrics from Python and the paper-style figures (cgopt.plots): every plot runs on a short
real trial, and what it draws (read back from the figure's artists) is the data it was given."""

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


def check_png(fig, path, dpi=60):
    """The figure written as a PNG of its own size in pixels (the content is checked on the
    figure's artists, against the data drawn)."""
    fig.savefig(path, dpi=dpi)
    with PIL.open(path) as im:
        assert im.format == "PNG"
        assert im.size == (round(fig.get_figwidth() * dpi), round(fig.get_figheight() * dpi))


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


def test_plot_terrain_draws_the_ground_around_the_gap(setup, tmp_path):
    # Flat ground (height 0) over one 7 m period with the gap GAP: the ground is drawn at height 0
    # on both sides of the gap and nowhere inside it, and the gap is one hatched column.
    _, terrain, _ = setup
    fig = cgopt.plots.plot_terrain(terrain, periods=1)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [m]" and ax.get_xlim() == (0.0, 7.0)
    ground = [line for line in ax.get_lines() if line.get_color() == "0.2"]
    pieces = sorted((min(g.get_xdata()), max(g.get_xdata())) for g in ground)
    assert pieces == [(0.0, GAP[0]), (GAP[1], 7.0)]
    assert all(np.all(np.asarray(g.get_ydata()) == 0.0) for g in ground)
    (span,) = [p for p in ax.patches if p.get_hatch() == "//"]
    assert (span.get_x(), span.get_x() + span.get_width()) == pytest.approx(GAP)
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
    assert len(fig.axes) == 2 and len(ax.figure.axes) == 1
    # The dots: every stance toe of the trial (each step's start, and the last landing if the last
    # step completed) at its x mod 7 m, at the height of its step number.
    last = trial.steps[-1].outcome
    footholds = [s.outcome.start.x for s in trial.steps] + ([last.next.x] if last.ok else [])
    x_dots, y_dots = ax.lines[0].get_data()
    np.testing.assert_allclose(x_dots, np.mod(footholds, 7.0), atol=1e-12)
    np.testing.assert_array_equal(y_dots, np.arange(len(footholds)))
    check_png(ax.figure, tmp_path / "footholds_one.png")


def test_plot_walk_puts_every_foothold_on_the_ground_coloured_by_step(tmp_path):
    # On the rough preset (heights of a few cm over 7 m) a made-up walk of 30 footholds 0.5 m apart.
    terrain = cgopt.terrain_preset("rough", 0.5).terrain
    x = 0.3 + 0.5 * np.arange(30)
    fig = cgopt.plot_walk(terrain, x, title="walk")
    walk_ax, lap_ax = fig.axes[:2]
    for ax, xs in ((walk_ax, x), (lap_ax, np.mod(x, terrain.period))):
        (dots,) = ax.collections[-1:]
        offsets = np.asarray(dots.get_offsets())
        np.testing.assert_allclose(offsets[:, 0], xs, atol=1e-12)
        np.testing.assert_allclose(offsets[:, 1], terrain.height(xs), atol=1e-12)  # on the ground
        np.testing.assert_array_equal(dots.get_array(), np.arange(len(x)))  # coloured by step number
        assert ax.get_ylim() == walk_ax.get_ylim() == lap_ax.get_ylim()  # one height axis
        # The label's exaggeration is the panel's: pixels per metre upwards over pixels per metre across.
        box = ax.get_window_extent()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        k = (box.height / (y1 - y0)) / (box.width / (x1 - x0))
        assert ax.get_ylabel() == f"height [m]\n(heights ×{k:.0f})"
    assert walk_ax.get_xlim()[0] <= x[0] and walk_ax.get_xlim()[1] >= x[-1]
    assert lap_ax.get_xlim() == (0.0, terrain.period)
    check_png(fig, tmp_path / "walk.png")


def test_plot_dynamic_states_draws_the_recorded_trajectory(setup, tmp_path):
    _, _, trial = setup
    traj = trial.trajectory
    t, y = np.asarray(traj["t"]), np.asarray(traj["y"])
    for degrees in (False, True):
        fig = cgopt.plot_dynamic_states(trial, title="states", degrees=degrees, t_range=(0.0, 2.0))
        assert len(fig.axes) == 4 and fig.axes[-1].get_xlabel() == "time [s]"
        assert fig.axes[-1].get_xlim() == (0.0, 2.0)
        scale = np.degrees(1.0) if degrees else 1.0
        for j, ax in enumerate(fig.axes):
            # The first line of panel j is coordinate j of every sample (angles scaled), with a
            # NaN break at each heel strike so that strikes are not joined.
            xs, ys = (np.asarray(v, dtype=float) for v in ax.lines[0].get_data())
            keep = ~np.isnan(xs)
            np.testing.assert_array_equal(xs[keep], t)
            np.testing.assert_allclose(ys[keep], y[:, j] * (scale if j < 2 else 1.0), rtol=1e-15)
            assert np.count_nonzero(~keep) == len({s.outcome.start.x for s in trial.steps}) - 1
        # The set point alpha_des + pi over each step, in the theta2 panel.
        set_point = [line for line in fig.axes[1].lines if line.get_linestyle() == "--"][0]
        values = np.asarray(set_point.get_ydata(), dtype=float)
        expected = [(s.action.alpha_des + np.pi) * scale for s in trial.steps]
        np.testing.assert_allclose(values[~np.isnan(values)], np.repeat(expected, 2))
    check_png(fig, tmp_path / "states.png")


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


def test_plot_walking_slice_shows_the_walking_set_and_marks(small_solution, tmp_path):
    terrain, spec, actions, sol = small_solution
    walking = np.zeros(spec.num_nodes, dtype=bool)
    walking[::3] = True
    marks = ([1.0, 2.0], [-0.5, -0.4])
    fig = cgopt.plot_walking_slice(spec, walking, fixed={2: -1.0, 3: 0.6}, terrain=terrain, marks=marks)
    ax = fig.axes[0]
    nodes, _, _, _ = cgopt.plots._slice(spec, (0, 1), {2: -1.0, 3: 0.6})
    np.testing.assert_array_equal(
        np.asarray(ax.collections[0].get_array()).reshape(nodes.shape), walking[nodes]
    )
    (circles,) = [line for line in ax.lines if line.get_label() == "trial steps"]
    np.testing.assert_array_equal(np.asarray(circles.get_data()), np.asarray(marks))
    labels = ax.get_legend_handles_labels()[1]
    assert labels[0] == f"walking set ({int(walking[nodes].sum())} of {nodes.size} nodes here)"
    check_png(fig, tmp_path / "walking.png")
    with pytest.raises(ValueError, match="nodes"):
        cgopt.plot_walking_slice(spec, walking[:-1])


def test_animate_walker_writes_a_gif_with_frames(setup, tmp_path):
    model, terrain, trial = setup
    path = tmp_path / "walker.gif"
    fig = cgopt.animate_walker(model, terrain, trial, path, fps=10, max_frames=12, dpi=50)
    with PIL.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == 12
    # The last frame (t = 1.1 s: 12 frames 0.1 s apart) shows the walker at the trajectory sample
    # at or after that time: its legs are walker_points' segments there.
    traj = trial.trajectory
    i = int(np.searchsorted(traj["t"], 1.1 - 1e-12))
    state = cgopt.WalkerState(traj["stance_x"][i], *traj["y"][i])
    p = cgopt.walker_points(model, state, float(terrain.height(traj["stance_x"][i])))
    stance_line, swing_line = fig.axes[0].lines[-4:-2]
    np.testing.assert_allclose(np.transpose(stance_line.get_data()), [p["stance_toe"], p["hip"]], atol=1e-12)
    np.testing.assert_allclose(np.transpose(swing_line.get_data()), [p["hip"], p["swing_toe"]], atol=1e-12)
