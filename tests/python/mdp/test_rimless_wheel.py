"""The rimless wheel (docs/rimless_wheel.md): the C++ map against the independent NumPy one, the
chain built by the project's own mesh/chain/MFPT code against the integral-equation reference
(with the chain's own K-point slope quadrature, and with the continuous density), the Monte Carlo
walks against both, and cg_solve's walker = rimless_wheel job with its errors."""

import json
import math
import subprocess

import numpy as np
import pytest

import cgopt
from cgopt import metastability as ms
from cgopt_experiments import rimless_reference as ref
from cgopt_experiments import rimless_wheel as study
from conftest import cg_solve_path


def test_cpp_map_is_the_closed_form_of_the_reference():
    wheel = cgopt.RimlessWheel(cgopt.RimlessWheelParams(spokes=6, leg_length=0.9))
    numpy_wheel = ref.Wheel(spokes=6, leg_length=0.9)
    rng = np.random.default_rng(3)
    omega = rng.uniform(0.0, 4.0, 400)
    for gamma in np.radians([-25.0, -8.0, 0.0, 4.0, 8.0, 20.0, 35.0]):
        survives, nxt = numpy_wheel.step(omega, gamma)
        cpp = wheel.next_omega(omega, -gamma)  # terrain value: negative downhill
        np.testing.assert_array_equal(np.isfinite(cpp), survives)
        np.testing.assert_allclose(cpp[survives], nxt[survives], rtol=1e-14)
        assert wheel.vault_omega_squared(gamma) == pytest.approx(
            float(numpy_wheel.vault_omega_squared(gamma))
        )


def test_fixed_point_formula_is_the_maps_fixed_point():
    wheel = cgopt.RimlessWheel()
    gamma = math.radians(8.0)
    w = wheel.fixed_point(gamma)
    assert w == pytest.approx(ref.Wheel().fixed_point(gamma), rel=1e-14)
    assert wheel.step([w], 0, -gamma).next[0] == pytest.approx(w, rel=1e-13)


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="spokes"):
        cgopt.RimlessWheelParams(spokes=2)
    with pytest.raises(ValueError, match="leg_length"):
        cgopt.RimlessWheelParams(leg_length=0.0)


@pytest.mark.parametrize("sd_deg", [8.0, 4.0])
def test_chain_mfpt_converges_to_the_integral_equation_with_the_same_samples(sd_deg):
    # The same K = 16 Gauss-Hermite slopes in both: what is left is the mesh's interpolation (and
    # the reference's own grid error: m jumps where a sample's survival switches, so both converge
    # as O(h); 3000 grid nodes hold it to ~0.1 %).
    terrain = study.terrain(8.0, sd_deg, samples=16)
    wheel = cgopt.RimlessWheel()
    start = wheel.fixed_point(math.radians(8.0))
    exact = ref.solve_mfpt(ref.Wheel(), 8.0, sd_deg, nodes=3000, samples=study.reference_samples(terrain)).at(
        start
    )
    errors = [
        abs(study.chain_mfpt(wheel, terrain, n)["mfpt_start"] / exact - 1.0) for n in (101, 1001, 10001)
    ]
    assert errors[-1] < 0.003, errors
    assert errors[0] > errors[1] > errors[-1] or errors[-1] < 0.001, errors


def test_continuous_reference_is_converged_in_its_grid():
    a = ref.solve_mfpt(ref.Wheel(), 8.0, 4.0, nodes=600).at(1.4456)
    b = ref.solve_mfpt(ref.Wheel(), 8.0, 4.0, nodes=1200).at(1.4456)
    assert a == pytest.approx(b, rel=1e-6)


def test_monte_carlo_walks_fall_inside_the_interval_of_the_reference():
    wheel = cgopt.RimlessWheel()
    terrain = study.terrain(8.0, 8.0, samples=32)
    start = wheel.fixed_point(math.radians(8.0))
    exact = ref.solve_mfpt(ref.Wheel(), 8.0, 8.0, nodes=800).at(start)
    s = ms.summarise_walks(
        cgopt.run_walker_walks(wheel, terrain, [start], params=cgopt.StochasticWalkParams(walks=100000))
    )
    assert s.censored == 0
    # Twice the 95 % half-width: 3.9 standard errors (the walks are seeded: the test is deterministic).
    assert abs(s.mean - exact) < 2.0 * s.half_width, (s.mean, s.half_width, exact)


RIMLESS = """
[model]
walker = rimless_wheel
[rimless_wheel]
omega_count = 401
[terrain]
type = stochastic
[stochastic]
mean_slope_deg = -8
slope_sd_deg = 6
samples = 16
[trial]
controller = fixed
[walks]
walks = 2000
[initial]
omega = 1.4456
[output]
dir = {dir}
"""


def test_cg_solve_runs_the_rimless_wheel(tmp_path):
    cfg = tmp_path / "rw.ini"
    cfg.write_text(RIMLESS.format(dir=tmp_path / "run"))
    r = subprocess.run([cg_solve_path(), str(cfg), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = tmp_path / "run"
    mfpt = json.loads((run / "mfpt.json").read_text())
    assert mfpt["nodes"] == 401 and mfpt["samples"] == 16
    summary = json.loads((run / "summary.json").read_text())
    assert summary["model"]["walker"] == "rimless_wheel"
    # The same chain from Python: the per-node MFPT at the start agrees.
    chain = study.chain_mfpt(cgopt.RimlessWheel(), study.terrain(8.0, 6.0, samples=16), 401, start=1.4456)
    assert mfpt["fixed"]["mfpt_start"] == pytest.approx(chain["mfpt_start"], rel=1e-12)
    lo, hi = summary["walks"]["ci95"]
    assert lo - 0.5 * (hi - lo) < mfpt["fixed"]["mfpt_start"] < hi + 0.5 * (hi - lo)
    assert len(np.load(run / "mfpt.npy")) == 401
    # The run folder's figures: the QSD over omega (one probability per node, the run's qsd.npy)
    # and the walks' survival.
    pytest.importorskip("matplotlib")
    assert [p.name for p in cgopt.plot_run(run)] == ["qsd.png", "walks.png"]
    qsd = np.load(run / "qsd.npy")
    line = cgopt.plots.plot_qsd(cgopt.MeshSpec.line(401, 0.0, 4.0), qsd).axes[0].lines[0]
    np.testing.assert_array_equal(line.get_ydata(), qsd)
    np.testing.assert_allclose(line.get_xdata(), np.linspace(0.0, 4.0, 401))


@pytest.mark.parametrize(
    "extra, message",
    [
        ("[rimless_wheel]\nspokes = 2\n", "spokes"),
        ("[rimless_wheel]\nleg_length = 0\n", "leg_length"),
        ("[model]\nspokes = 8\n", "belongs in [rimless_wheel]"),
        ("[rimless_wheel]\nwalker = rimless_wheel\n", "belongs in [model]"),
    ],
)
def test_bad_rimless_configurations_are_named(tmp_path, extra, message):
    base = "[terrain]\ntype = stochastic\n[trial]\ncontroller = fixed\n"
    text = extra if extra.startswith("[model]") else "[model]\nwalker = rimless_wheel\n" + extra
    cfg = tmp_path / "bad.ini"
    cfg.write_text(text + base)
    r = subprocess.run([cg_solve_path(), str(cfg), "--resolved"], capture_output=True, text=True)
    assert r.returncode != 0
    assert message in r.stderr, r.stderr


def test_wheel_keys_are_refused_for_the_compass_gait(tmp_path):
    cfg = tmp_path / "cg.ini"
    cfg.write_text("[rimless_wheel]\nspokes = 6\n")
    r = subprocess.run([cg_solve_path(), str(cfg), "--resolved"], capture_output=True, text=True)
    assert r.returncode != 0 and "only with [model] walker = rimless_wheel" in r.stderr, r.stderr


def test_cg_solve_on_a_constant_slope_counts_the_never_falling_chain(tmp_path):
    # type = slope: one sample of SD 0; from the fixed point the passive wheel on 8 deg never falls:
    # the Krylov solvers cannot converge, the LU takes over and finds an MFPT limited by rounding
    # (or, where I - Q is exactly singular, the discounted 1e9 steps); every walk is censored.
    cfg = tmp_path / "slope.ini"
    cfg.write_text(
        "[model]\nwalker = rimless_wheel\n[rimless_wheel]\nomega_count = 401\n[terrain]\ntype = slope\n"
        f"slope_deg = -8\n[trial]\ncontroller = fixed\n[walks]\nwalks = 10\nmax_steps = 1000\n"
        f"[initial]\nomega = 1.0\n[output]\ndir = {tmp_path / 'run'}\n"
    )
    r = subprocess.run([cg_solve_path(), str(cfg)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "analysed with the sparse LU instead" in r.stdout + r.stderr
    mfpt = json.loads((tmp_path / "run" / "mfpt.json").read_text())
    assert mfpt["samples"] == 1
    assert mfpt["fixed"]["mfpt_start"] > 1e8
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["walks"]["censored"] == 10
