"""cg_solve end to end on a small configuration: exit codes, run-folder files, errors, round trip."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path
from small_job import small_job_template

SMALL = small_job_template()


def run(args, **kw):
    return subprocess.run([cg_solve_path(), *args], capture_output=True, text=True, **kw)


def png_pixels(path):
    Image = pytest.importorskip("PIL.Image")
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def assert_png_is_figure(path, fig, dpi):
    """The PNG at `path` has exactly the pixels of `fig` saved at `dpi`."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    buffer.seek(0)
    np.testing.assert_array_equal(png_pixels(path), png_pixels(buffer), err_msg=str(path))


def test_version_and_help():
    assert cgopt.__version__ in run(["--version"]).stdout
    out = run(["--help"]).stdout
    assert "--stage" in out and "config" in out


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """The small job run once (cg_solve CONFIG: every stage), shared by the tests that only read its
    run folder: (its configuration, its run folder)."""
    tmp = tmp_path_factory.mktemp("small")
    cfg = tmp / "small.ini"
    cfg.write_text(SMALL.format(dir=tmp / "run"))
    r = run([str(cfg)])
    assert r.returncode == 0, r.stderr
    return cfg, tmp / "run"


def test_full_run_writes_the_run_folder(small_run, tmp_path):
    cfg, run_dir = small_run
    names = {p.name for p in run_dir.iterdir()}
    assert {
        "config.resolved.ini",
        "transitions.trn",
        "value.npy",
        "policy.npy",
        "walking.npy",
        "residuals.npy",
        "steps.csv",
        "summary.json",
    } <= names
    assert not any(n.endswith(".tmp") for n in names)
    n = 28 * 8 * 8 * 8
    value, policy, walking = (np.load(run_dir / f) for f in ("value.npy", "policy.npy", "walking.npy"))
    assert value.shape == (n,) and value.dtype == np.float64
    assert policy.dtype == np.int32 and policy.min() >= 0 and policy.max() < 7
    assert walking.dtype == np.uint8 and walking.sum() > 0
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["solve"]["converged"]
    assert summary["trial"]["time"] >= 10.0 and not summary["trial"]["fell"]
    assert summary["transitions"]["rows"] == n * 7
    rows = (run_dir / "steps.csv").read_text().strip().splitlines()
    assert rows[0].startswith("step,") and len(rows) - 1 == summary["trial"]["steps"]
    # The same numbers from Python on the same transitions.
    T = cgopt.Transitions.load(str(run_dir / "transitions.trn"))
    sol = cgopt.value_iteration(T, cgopt.SolverParams())
    np.testing.assert_array_equal(sol.value, value)
    # A second run reuses the cache (run in a copy of the folder, which the other tests read).
    again = tmp_path / "run"
    shutil.copytree(run_dir, again)
    r2 = run([str(cfg), "-o", str(again)])
    assert r2.returncode == 0 and "loaded" in r2.stderr
    assert json.loads((again / "summary.json").read_text())["transitions"]["source"] == "cache"


def test_resolved_configuration_reproduces_the_run(small_run, tmp_path):
    _, a = small_run
    resolved = (a / "config.resolved.ini").read_text().replace(str(a), str(tmp_path / "b"))
    (tmp_path / "resolved.ini").write_text(resolved)
    assert run([str(tmp_path / "resolved.ini"), "--stage", "all"]).returncode == 0
    for f in ("value.npy", "policy.npy"):
        np.testing.assert_array_equal(np.load(a / f), np.load(tmp_path / "b" / f))
    assert (tmp_path / "b" / "steps.csv").read_text() == (a / "steps.csv").read_text()


def test_stages_run_alone(tmp_path):
    cfg = tmp_path / "small.ini"
    cfg.write_text(SMALL.format(dir=tmp_path / "run"))
    r = run([str(cfg), "--stage", "solve"])
    assert r.returncode == 1 and "build stage first" in r.stderr
    assert run([str(cfg), "--stage", "build"]).returncode == 0
    assert (tmp_path / "run" / "transitions.trn").exists() and not (tmp_path / "run" / "value.npy").exists()
    assert run([str(cfg), "--stage", "solve"]).returncode == 0
    assert (tmp_path / "run" / "value.npy").exists() and not (tmp_path / "run" / "steps.csv").exists()
    assert run([str(cfg), "--stage", "simulate"]).returncode == 0
    assert (tmp_path / "run" / "steps.csv").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ("[model]\nm = -1\n", "m: value -1 out of range"),
        ("[model]\nmass = 2\n", "unknown key 'mass' in [model]"),
        ("[modle]\n", "unknown section [modle]"),
        ("[solver]\ngamma = abc\n", "expected a number"),
        ("[solver]\nmethod = newton\n", "allowed: jacobi, gauss_seidel, modified_pi"),
        ("[model]\ntoe_extension = sometimes\n", "allowed: at_vertical, when_clear; got 'sometimes'"),
        ("[trial]\ncontroller = magic\n", "policy_barycentric"),
        ("[mesh]\nx2_count = 1\n", "allowed: 2 to 100000"),
        ("[actions]\nalpha_min_deg = 40\nalpha_max_deg = 30\n", "alpha_max_deg must exceed"),
        ("just text\n", "malformed line"),
    ],
)
def test_configuration_errors_name_the_problem_and_write_nothing(tmp_path, text, message):
    cfg = tmp_path / "bad.ini"
    cfg.write_text(text + f"[output]\ndir = {tmp_path / 'run'}\n")
    r = run([str(cfg)])
    assert r.returncode == 2
    assert message in r.stderr and "bad.ini:" in r.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_python_front_end_gives_the_same_run(small_run, tmp_path):
    cfg, shell = small_run
    from_python = cgopt.run(cgopt.load_config(cfg), tmp_path / "python")
    from_shell = cgopt.load_run(shell)
    np.testing.assert_array_equal(from_python.value, from_shell.value)
    np.testing.assert_array_equal(from_python.policy, from_shell.policy)
    for k in from_shell.steps:
        np.testing.assert_array_equal(from_python.steps[k], from_shell.steps[k])
    assert from_python.summary["trial"] == {
        **from_shell.summary["trial"],
        "seconds": from_python.summary["trial"]["seconds"],
    }
    assert from_shell.transitions().num_rows == 28 * 8 * 8 * 8 * 7
    pngs = cgopt.plot_run(from_shell, out_dir=tmp_path / "figures")  # the shared folder is left as it is
    assert [p.name for p in pngs] == [
        "footholds.png",
        "value_slice.png",
        "policy_slice.png",
        "walking_slice.png",
    ]
    # Each PNG is the figure of the run's own files: drawn again here from steps.csv (the stance
    # toes: each step's start, and the last landing if that step completed), value.npy,
    # policy.npy and walking.npy, pixel for pixel.
    steps = from_shell.steps
    footholds = (
        np.append(steps["x"], steps["x"][-1] + steps["step_length"][-1]) if steps["ok"][-1] else steps["x"]
    )
    terrain, spec = from_shell.terrain, from_shell.config.mesh
    value, policy = np.load(shell / "value.npy"), np.load(shell / "policy.npy")
    walking = np.load(shell / "walking.npy").astype(bool)
    # The slices are taken at the (X3m, X4m) node pair most steps start nearest to: on this uniform
    # mesh, each velocity rounded to its nearest node.
    lo, hi, n = (np.array(v, dtype=float) for v in (spec.min, spec.max, spec.count))
    near = [
        np.rint((steps[k] - lo[d]) / (hi[d] - lo[d]) * (n[d] - 1)).astype(int)
        for d, k in ((2, "dtheta1"), (3, "dtheta2"))
    ]
    pairs, counts = np.unique(np.column_stack(near), axis=0, return_counts=True)
    best = pairs[np.argmax(counts)]
    at = [lo[d] + best[i] * (hi[d] - lo[d]) / (n[d] - 1) for i, d in ((0, 2), (1, 3))]
    there = (near[0] == best[0]) & (near[1] == best[1])
    visited = cgopt.run_folder.most_visited_velocities(from_shell)
    assert (visited.dtheta1, visited.dtheta2) == pytest.approx(at, abs=1e-12)
    np.testing.assert_array_equal(visited.steps, there)
    trial = from_shell.summary["trial"]
    walk_title = (
        f"{trial['controller']}: {trial['time']:.1f} s, {trial['steps']} steps, {trial['distance']:.1f} m, "
        + (f"fell ({trial['failure']})" if trial["fell"] else "did not fall")
    )
    where = (
        f"at the trial's most visited (X3m, X4m) = ({at[0]:.2f}, {at[1]:.2f}) rad/s\n"
        f"({int(there.sum())} of {len(there)} steps start nearest to it)"
    )
    slice_args = {
        "fixed": {2: at[0], 3: at[1]},
        "terrain": terrain,
        "marks": (np.mod(steps["x"], terrain.period)[there], steps["x2"][there]),
    }
    direct = [
        cgopt.plots.plot_walk(terrain, footholds, title=walk_title),
        cgopt.plots.plot_value_slice(spec, value, title=f"value J {where}", **slice_args),
        cgopt.plots.plot_policy_slice(
            spec, policy, from_shell.config.actions, values=value, title=f"policy {where}", **slice_args
        ),
        cgopt.plots.plot_walking_slice(spec, walking, title=f"walking set {where}", **slice_args),
    ]
    for fig in direct[1:]:
        fig.axes[0].title.set_fontsize("small")
    for png, fig in zip(pngs, direct):
        assert_png_is_figure(png, fig, dpi=100)


@pytest.mark.slow
def test_scan_stage_brackets_the_largest_walking_scale(tmp_path):
    cfg = tmp_path / "scan.ini"
    cfg.write_text(
        SMALL.format(dir=tmp_path / "scan") + "[terrain]\ntype = preset\npreset = flat_gaps\n"
        "[scan]\nmax_scale = 3\niterations = 2\n"
    )
    r = run([str(cfg), "--stage", "scan"])
    assert r.returncode == 0, r.stderr
    scan = json.loads((tmp_path / "scan" / "scan.json").read_text())
    probes = {p["scale"]: p for p in scan["probes"]}
    assert probes[0.0]["walks"] and probes[0.0]["gap_max"] == 0.0  # scale 0: the gaps vanish
    assert probes[scan["largest_walking_scale"]]["walks"]
    assert not probes[scan["first_failing_scale"]]["walks"]
    assert scan["largest_walking_scale"] < scan["first_failing_scale"]
    assert probes[3.0]["gap_max"] == pytest.approx(3 * 0.18)  # the preset's 18 cm gap, scaled
    assert len((tmp_path / "scan" / "scan.csv").read_text().strip().splitlines()) == len(probes) + 1


def plot_run_command():
    """The cgopt-plot-run console script beside this Python (the venv), or on PATH."""
    import shutil
    import sys

    for c in (str(Path(sys.executable).parent / "cgopt-plot-run"), shutil.which("cgopt-plot-run")):
        if c and Path(c).exists():
            return c
    pytest.skip("cgopt-plot-run not installed (pip install -e .)")


@pytest.mark.slow
@pytest.mark.parametrize("start", ["given", "best_node"])
def test_plot_run_draws_the_trial_of_a_run_folder(small_run, tmp_path, start):
    cfg = tmp_path / "small.ini"
    cfg.write_text(
        SMALL.format(dir=tmp_path / "run").replace("duration = 10", f"duration = 2\nstart = {start}")
    )
    # The small job's transitions are small_run's cache (the same mesh, actions and terrain): this
    # run solves and walks its own trial on them.
    (tmp_path / "run").mkdir()
    shutil.copy(small_run[1] / "transitions.trn", tmp_path / "run")
    assert run([str(cfg), "-q"]).returncode == 0
    gif = start == "given"  # the GIF once: it takes a few seconds
    # The command is given the run folder, or (the other time) the configuration file naming it.
    target = tmp_path / "run" if gif else cfg
    r = subprocess.run([plot_run_command(), str(target)] + ["--gif"] * gif, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = ["footholds.png", "value_slice.png", "policy_slice.png", "walking_slice.png", "states.png"]
    names += ["walker.gif"] * gif
    assert [Path(line).name for line in r.stdout.split()] == names
    # The command's PNGs are the library's plot_run figures of the folder, pixel for pixel
    # (test_python_front_end_gives_the_same_run checks those against the run's files).
    again = cgopt.plot_run(tmp_path / "run", out_dir=tmp_path, states=True)
    assert [p.name for p in again] == names[:5]
    for p in again:
        np.testing.assert_array_equal(png_pixels(tmp_path / "run" / p.name), png_pixels(p), err_msg=p.name)
    if gif:  # 10 frames per second of the trial (2 s here), the last at or before its end
        Image = pytest.importorskip("PIL.Image")
        trial_time = json.loads((tmp_path / "run" / "summary.json").read_text())["trial"]["time"]
        with Image.open(tmp_path / "run" / "walker.gif") as im:
            assert im.n_frames == int(np.floor(trial_time * 10 + 1e-9)) + 1
    # The replayed trial is the run's: same footholds and outcome as steps.csv.
    folder = cgopt.load_run(tmp_path / "run")
    trial = cgopt.run_folder.replay_trial(folder)
    np.testing.assert_allclose([s.outcome.start.x for s in trial.steps], folder.steps["x"], atol=1e-9, rtol=0)
    assert trial.time == pytest.approx(folder.summary["trial"]["time"], abs=1e-9)
    # A folder without a trial is refused (checked once).
    if gif:
        assert subprocess.run([plot_run_command(), str(tmp_path)], capture_output=True).returncode == 2
