"""The terrain from Python: numpy in and out, validation, families and presets (statistics against
independent numpy computations and the paper's numbers), CSV files, trips, and plots."""

import math

import numpy as np
import pytest

import cgopt

CM = 0.01


def stepped():
    return cgopt.Terrain.from_knots(
        np.array([0.0, 1.0, 2.5, 4.0, 5.5]),
        np.array([0.0, 0.05, -0.02, 0.03, 0.01]),
        7.0,
        grade=-0.05,
        gaps=[(3.0, 3.2), (6.0, 6.5)],
        steps=np.array([[2.5, 0.04], [4.7, -0.06]]),
    )


def dense_stats(terrain, a, b, n=200_001, skip=None, detrend=False):
    """Mean, SD, max-to-min by dense sampling with numpy (trapezoid weights), skipping a mask."""
    x = np.linspace(a, b, n)
    h = terrain.height(x) - (terrain.grade * x if detrend else 0.0)
    keep = ~terrain.in_gap(x)
    if skip is not None:
        keep &= ~skip(x)
    w = np.full(n, 1.0)
    w[0] = w[-1] = 0.5
    w = w * keep
    mean = np.sum(w * h) / np.sum(w)
    sd = math.sqrt(np.sum(w * (h - mean) ** 2) / np.sum(w))
    return mean, sd, float(h[keep].max() - h[keep].min())


def test_queries_take_and_return_numpy_arrays():
    t = stepped()
    x = np.linspace(-7, 14, 24).reshape(4, 6)
    for name in ("height", "height_left", "slope_at", "in_gap", "wrap"):
        out = getattr(t, name)(x)
        assert isinstance(out, np.ndarray) and out.shape == (4, 6)
        scalar = [getattr(t, name)(float(v)) for v in x.ravel()]
        np.testing.assert_array_equal(out.ravel(), scalar)
    assert isinstance(t.knot_x, np.ndarray) and t.knot_x.shape == (5,)
    np.testing.assert_array_equal(t.gap_array, [[3.0, 3.2], [6.0, 6.5]])
    np.testing.assert_array_equal(t.step_array, [[2.5, 0.04], [4.7, -0.06]])
    xs, hs = t.one_period()
    assert xs[0] == 0.0 and xs[-1] == 7.0 and np.all(np.diff(xs) >= 0)
    np.testing.assert_allclose(np.interp(1.7, xs, hs), t.height(1.7), atol=1e-12)
    xs, hs = t.sample(0.0, 7.0, 50)
    assert xs.shape == hs.shape == (50,)


def test_height_is_periodic_up_to_the_grade_and_jumps_only_at_steps():
    t = stepped()
    rng = np.random.default_rng(0)
    x = rng.uniform(-10, 10, 1000)
    np.testing.assert_allclose(t.height(x + 14.0) - t.height(x), t.grade * 14.0, atol=1e-12)
    eps = 1e-9
    jump = t.height(x + eps) - t.height(x - eps)
    near = np.array([t.riser_near(v, 1e-6) is not None for v in x])
    assert np.all(np.abs(jump[~near]) < 1e-7)
    for s in t.steps:
        assert t.height(s.x) - t.height_left(s.x) == pytest.approx(s.jump, abs=1e-12)
    r = t.riser_near(9.5 + 1e-9, 1e-6)
    assert r.x == pytest.approx(9.5) and r.jump == pytest.approx(0.04)
    assert r.upper - r.lower == pytest.approx(0.04)
    assert t.riser_between(0.0, 2.4) is None


@pytest.mark.parametrize(
    "build, reason",
    [
        (lambda: cgopt.Terrain.from_knots([0, 2, 1], [0, 0, 0]), "not sorted"),
        (lambda: cgopt.Terrain.from_knots([0, 1, 1], [0, 0, 0]), "duplicate knot"),
        (lambda: cgopt.Terrain.from_knots([0, 3, 7], [0, 0.1, 0.2]), "does not close"),
        (lambda: cgopt.Terrain.from_knots([0], [0], gaps=[(1, 2), (1.5, 2.5)]), "overlap"),
        (lambda: cgopt.Terrain.from_knots([0, np.nan], [0, 0]), "not finite"),
        (lambda: cgopt.Terrain.from_knots([0], [0], steps=[(1.0, np.nan)]), "not finite"),
        (lambda: cgopt.Terrain.from_knots([0], [0], period=0.0), "period must be finite and > 0"),
        (lambda: cgopt.Terrain.from_knots([0], [0], period=-7.0), "period must be finite and > 0"),
        (lambda: cgopt.Terrain.from_knots([0], [0], steps=[(1.0, 0.0)]), "zero jump"),
        (lambda: cgopt.Terrain.from_knots([0], [0], gaps=[(1, 2, 3)]), "pairs of two numbers"),
    ],
)
def test_bad_input_is_refused_with_its_reason(build, reason):
    with pytest.raises(ValueError, match=reason):
        build()


def test_statistics_agree_with_numpy():
    t = stepped()
    st = cgopt.terrain_stats(t)
    mean, sd, mtm = dense_stats(t, 0.0, 7.0)
    assert st.height.mean == pytest.approx(mean, abs=1e-6)
    assert st.height.sd == pytest.approx(sd, abs=1e-6)
    assert st.height.max_to_min == pytest.approx(mtm, abs=1e-4)
    _, sd_d, mtm_d = dense_stats(t, 0.0, 7.0, detrend=True)
    assert st.detrended.sd == pytest.approx(sd_d, abs=1e-6)
    assert st.detrended.max_to_min == pytest.approx(mtm_d, abs=1e-4)
    widths = t.gap_array[:, 1] - t.gap_array[:, 0]
    assert st.gap_mean == pytest.approx(widths.mean()) and st.gap_max == pytest.approx(widths.max())
    # Over an interval, with a stretch excluded.
    st2 = t.stats(begin=-2.0, end=9.0, exclude=[(1.0, 2.0)])
    skip = lambda x: (t.wrap(x) >= 1.0) & (t.wrap(x) < 2.0)  # noqa: E731
    _, sd2, _ = dense_stats(t, -2.0, 9.0, skip=skip)
    assert st2.height.sd == pytest.approx(sd2, abs=1e-6)
    assert st.as_dict()["detrended"]["sd"] == st.detrended.sd
    # Footholds: SD of step-to-step heights.
    f = np.cumsum(np.random.default_rng(1).uniform(0.2, 0.6, 50))
    fs = cgopt.foothold_stats(t, f)
    assert fs.steps == 49
    assert fs.step_height_sd == pytest.approx(np.std(np.diff(t.height(f))), rel=1e-12)
    assert fs.step_length_mean == pytest.approx(np.mean(np.diff(f)), rel=1e-12)


# The paper's numbers (Byl & Tedrake 2008, Section III), checked by numpy on dense samples.
PAPER = {
    "flat_gaps": dict(gap_mean=11 * CM, gap_max=18 * CM),
    "piecewise_gaps": dict(sd=1.07 * CM, max_to_min=5.15 * CM, gap_mean=8 * CM, gap_max=10 * CM),
    "downhill": dict(detrended_sd=1.26 * CM, detrended_max_to_min=6.15 * CM, grade_deg=-4.0),
    "rough": dict(sd=4.7 * CM, max_to_min=19.1 * CM),
    "mild_bumps": dict(sd=4.7 / 12 * CM, max_to_min=19.1 / 12 * CM),
}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_presets_match_the_paper(name):
    p = cgopt.terrain_preset(name)
    t = p.terrain
    figures = PAPER[name]
    excluded = p.stats_options.exclude

    def skip(x):
        u = t.wrap(x)
        out = np.zeros_like(x, dtype=bool)
        for g in excluded:
            out |= (u >= g.start) & (u < g.end)
        return out

    _, sd, mtm = dense_stats(t, 0.0, t.period, skip=skip)
    _, sd_d, mtm_d = dense_stats(t, 0.0, t.period, skip=skip, detrend=True)
    widths = t.gap_array[:, 1] - t.gap_array[:, 0]
    if "sd" in figures:
        assert sd == pytest.approx(figures["sd"], rel=0.01)
        assert mtm == pytest.approx(figures["max_to_min"], rel=0.02)
    if "detrended_sd" in figures:
        assert sd_d == pytest.approx(figures["detrended_sd"], rel=0.01)
        assert mtm_d == pytest.approx(figures["detrended_max_to_min"], rel=0.02)
    if "grade_deg" in figures:
        assert math.degrees(math.atan(t.grade)) == pytest.approx(figures["grade_deg"], abs=1e-9)
    if "gap_mean" in figures:
        assert widths.mean() == pytest.approx(figures["gap_mean"], rel=0.01)
        assert widths.max() == pytest.approx(figures["gap_max"], rel=0.01)
    # The C++ statistics agree with numpy's.
    m = p.measured()
    assert m.detrended.sd == pytest.approx(sd_d, rel=1e-4)
    assert p.name == name and p.description


def test_families_are_seeded_and_scaled():
    assert set(cgopt.TERRAIN_FAMILIES) >= {
        "flat",
        "slope",
        "piecewise_slopes",
        "gaps",
        "bumpy_grade",
        "rolling_bumps",
        "steps",
        "stairs",
        "rough",
    }
    x = np.linspace(0, 7, 701)
    for name in cgopt.TERRAIN_FAMILIES:
        a = cgopt.make_terrain(name, seed=3)
        b = cgopt.Terrain.family(name, seed=3)
        np.testing.assert_array_equal(a.height(x), b.height(x))
        big = cgopt.make_terrain(name, seed=3, scale=2.0)
        np.testing.assert_allclose(big.stats().detrended.sd, 2 * a.stats().detrended.sd, atol=1e-12)
    spec = cgopt.FamilySpec(seed=9, height_sd=0.03)
    assert cgopt.make_terrain("rough", spec).stats().height.sd == pytest.approx(0.03)
    lower = cgopt.make_terrain("rough", spec, height_sd=0.01)
    assert lower.stats().height.sd == pytest.approx(0.01)
    with pytest.raises(TypeError, match="unknown terrain family parameter 'bumpiness'"):
        cgopt.make_terrain("rough", bumpiness=3)
    with pytest.raises(ValueError, match="unknown terrain family 'moon'"):
        cgopt.make_terrain("moon")
    g = cgopt.add_random_gaps(cgopt.Terrain.preset("rough"), gap_mean=0.05, gap_max=0.08)
    assert g.stats().gap_mean == pytest.approx(0.05)


def test_csv_round_trip_and_errors(tmp_path):
    t = stepped()
    path = tmp_path / "ground.csv"
    t.save_csv(str(path))
    u = cgopt.Terrain.from_csv(str(path))
    x = np.linspace(-7, 14, 3001)
    np.testing.assert_allclose(u.height(x), t.height(x), atol=1e-12)
    np.testing.assert_array_equal(u.in_gap(x), t.in_gap(x))
    bad = tmp_path / "bad.csv"
    bad.write_text("x,h\n0,0\n2,0\n1,0\n")
    with pytest.raises(ValueError, match=r"bad\.csv:4: knots are not sorted"):
        cgopt.load_terrain_csv(str(bad))


def test_a_toe_swinging_into_a_riser_trips():
    assert "trip" in cgopt.STEP_FAILURES
    model = cgopt.ModelParams()
    outcomes = {}
    for rise, x in [(0.10, 0.47), (0.01, 0.488)]:
        t = cgopt.Terrain.from_knots([0.0], [0.0], steps=[(x, rise), (3.0, -rise)])
        sim = cgopt.StepSimulator(model, cgopt.ControlParams(), t)
        s = cgopt.WalkerState.from_mesh(model, t, 0.0, -0.49, -1.03, 0.65)
        outcomes[rise], _ = sim.step(s, math.radians(30), 2.0)
    assert outcomes[0.10].failure == "trip"
    assert outcomes[0.01].ok and outcomes[0.01].next.x > 0.488


def test_plot_draws_several_periods_with_gaps(tmp_path):
    pytest.importorskip("matplotlib")
    PIL = pytest.importorskip("PIL.Image")
    t = cgopt.terrain_preset("piecewise_gaps").terrain
    ax = cgopt.plot_terrain(t, periods=2.5, footholds=np.arange(0.1, 17, 0.45))
    assert ax.get_xlim() == (0.0, 17.5)
    gaps = t.gaps_between(0.0, 17.5)
    assert len(gaps) == 2 * len(t.gaps) + sum(g.start < 3.5 for g in t.gaps)
    # The ground line never runs across a gap, and every gap has its shaded column.
    for line in ax.get_lines():
        if line.get_label() in ("ground", "_child0") or line.get_color() == "0.2":
            xs = np.asarray(line.get_xdata())
            for a, b in gaps:
                assert not np.any((xs > a + 1e-12) & (xs < b - 1e-12))
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert {"ground", "gap", "footholds"} <= set(labels)
    spans = [p for p in ax.patches if p.get_hatch() == "//"]
    assert len(spans) == len(gaps)
    # save_terrain_plot writes terrain_figure's figure: the PNG's pixels are that figure's, one row
    # per terrain, each titled.
    both = [t, cgopt.Terrain.preset("rough")]
    out = cgopt.save_terrain_plot(
        both, tmp_path / "terrain.png", periods=2, titles=["piecewise", "rough"], dpi=50
    )
    fig = cgopt.terrain_plot.terrain_figure(both, periods=2, titles=["piecewise", "rough"])
    assert [a.get_title() for a in fig.axes] == ["piecewise", "rough"]
    fig.savefig(tmp_path / "direct.png", dpi=50)
    with PIL.open(out) as saved, PIL.open(tmp_path / "direct.png") as direct:
        assert saved.size == (round(12.0 * 50), round(2 * 2.6 * 50))
        assert np.array_equal(np.asarray(saved), np.asarray(direct))
