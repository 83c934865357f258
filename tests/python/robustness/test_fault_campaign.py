"""The fault campaign (docs/robustness.md, "The fault campaign"): two runs into one run
folder or one cache, full disks and failed writes, duplicate INI keys, exit codes, the resolved
configuration's folder, NaN coordinates, allocations beyond the memory limit and the first
checkpoint. Each test reproduces its fault (memory limits with setrlimit in a subprocess, a full
disk on a small tmpfs in a private mount namespace, write failures with a file-size limit)."""

import fcntl
import math
import os
import re
import resource
import shutil
import signal
import socket
import subprocess
import time

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path, run_with_address_space_cap

JOB = """
[mesh]
x1_count = {x1}
x2_count = {n}
dtheta1_count = {n}
dtheta2_count = {n}
[actions]
alpha_min_deg = 25
alpha_max_deg = 40
alpha_count = 7
[trial]
duration = 5
[output]
dir = {dir}
{extra}"""


def job(tmp_path, name, x1=7, n=6, extra=""):
    """A small job (7 x 6 x 6 x 6 nodes x 7 actions: 10 584 rows, a fraction of a second)."""
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(JOB.format(x1=x1, n=n, dir=tmp_path / name, extra=extra))
    return cfg, tmp_path / name


def cg_solve(*args, **kw):
    return subprocess.run(
        [cg_solve_path(), *map(str, args)], capture_output=True, text=True, timeout=300, **kw
    )


def hold_lock(path):
    """Takes the lock a running cg_solve would hold on `path` (flock, its PID written in)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    f = open(path, "w")
    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    f.write(f"pid {os.getpid()} on {socket.gethostname()}\n")
    f.flush()
    return f


def no_temporaries(folder):
    return not [p.name for p in folder.rglob("*") if ".tmp" in p.name]


# --- 3. locks and temporary names ---------------------------------------------------------------


def test_a_second_run_into_a_busy_run_folder_refuses_naming_the_first_runs_pid(tmp_path):
    cfg, run = job(tmp_path, "busy", x1=224, n=8)  # a build of a few seconds
    first = subprocess.Popen([cg_solve_path(), str(cfg), "-j1", "-q", "--stage", "build"])
    try:
        deadline = time.time() + 60
        while time.time() < deadline and f"pid {first.pid} " not in _text(run / "run.lock"):
            time.sleep(0.01)
        other_cfg, _ = job(tmp_path, "other", extra="[model]\nm = 3\n")  # another config, same folder
        for config in (cfg, other_cfg):
            r = cg_solve(config, "-o", run, "--stage", "build")
            if first.poll() is not None:
                pytest.skip("the first run finished before the second started")
            assert r.returncode == 1, r.stderr
            assert f"the run folder {run} is in use by another run (pid {first.pid} on " in r.stderr
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(timeout=60)
    # The first run's folder holds its own files only: one configuration, its checkpoint.
    assert "m = 2 " in (run / "config.resolved.ini").read_text()
    assert no_temporaries(run)


def _text(path):
    try:
        return path.read_text()
    except OSError:
        return ""


def test_a_held_lock_stops_the_run_before_it_writes_and_is_released_with_its_holder(tmp_path):
    cfg, run = job(tmp_path, "held")
    lock = hold_lock(run / "run.lock")
    r = cg_solve(cfg)
    assert r.returncode == 1 and f"(pid {os.getpid()} on " in r.stderr, r.stderr
    assert sorted(p.name for p in run.iterdir()) == ["run.lock"]  # nothing written
    lock.close()  # the holder is gone: the next run goes ahead
    r = cg_solve(cfg, "-q", "--stage", "build")
    assert r.returncode == 0, r.stderr
    assert f"pid {os.getpid()}" not in (run / "run.lock").read_text()  # the new holder's PID


def test_an_explicit_shared_cache_is_locked_for_the_whole_run(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    cache = shared / "t.trn"
    cfg, run = job(tmp_path, "a", extra=f"transitions_cache = {cache}\n")
    lock = hold_lock(shared / "t.trn.lock")
    r = cg_solve(cfg, "-q")
    assert (
        r.returncode == 1
        and f"the transitions cache {cache} is in use by another run (pid {os.getpid()}" in r.stderr
    )
    lock.close()
    assert cg_solve(cfg, "-q", "--stage", "build").returncode == 0 and cache.exists()


def test_under_mpirun_rank_0_alone_locks_and_every_rank_stops_alike(tmp_path):
    from mpi_launch import mpirun

    cfg, run = job(tmp_path, "mpi")
    lock = hold_lock(run / "run.lock")
    r = mpirun(2, cfg, "-j1")
    assert r.returncode == 1, r.stderr
    assert "cg_solve (rank 0): " in r.stderr and f"in use by another run (pid {os.getpid()}" in r.stderr
    assert sorted(p.name for p in run.iterdir()) == ["run.lock"]  # nothing written by either rank
    lock.close()


def test_temporary_files_of_killed_runs_are_removed_and_live_ones_kept(tmp_path):
    cfg, run = job(tmp_path, "stale")
    run.mkdir()
    dead = run / "transitions.trn.tmp.999999999.0123abcd"  # no such process
    alive = run / f"value.npy.tmp.{os.getpid()}.0123abcd"
    dead.write_bytes(b"x" * 1000)
    alive.write_bytes(b"x")
    assert cg_solve(cfg, "--stage", "build", "-q").returncode == 0
    assert not dead.exists() and alive.exists()


# --- 4. failed writes and free space --------------------------------------------------------------


def in_small_filesystem(tmp_path, size, script):
    """Runs the shell `script` with $FS the mount point of a fresh tmpfs of `size`, in a private
    mount namespace (unshare: nothing outside sees the mount); skips where that is not allowed."""
    unshare = shutil.which("unshare")
    if unshare is None or subprocess.run([unshare, "-rm", "true"], capture_output=True).returncode != 0:
        pytest.skip("no private mount namespaces here (unshare -rm)")
    fs = tmp_path / "fs"
    fs.mkdir()
    env = {**os.environ, "FS": str(fs), "CG_SOLVE": cg_solve_path()}
    return subprocess.run(
        [unshare, "-rm", "sh", "-c", f'mount -t tmpfs -o size={size} cgopt "$FS" && {script}'],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )


def test_a_cache_and_checkpoint_that_cannot_fit_are_refused_before_the_build(tmp_path):
    # 28 x 8 x 8 x 8 nodes x 7 actions: a 4.9 MB cache and as big a checkpoint, on a 6 MB disk.
    cfg = tmp_path / "c.ini"
    cfg.write_text(JOB.format(x1=28, n=8, dir=tmp_path / "fs" / "run", extra=""))
    r = in_small_filesystem(tmp_path, "6m", '"$CG_SOLVE" ' + str(cfg) + '; echo "status $?"; ls -a "$FS/run"')
    assert "status 1" in r.stdout, r.stderr
    assert re.search(
        r"the transitions cache \S+ and its build checkpoint needs 9\.8\d MB on \S+, but only "
        r"[\d.]+ MB are free there \(No space left on device\)",
        r.stderr,
    ), r.stderr
    assert "transitions.trn.partial" not in r.stdout and ".tmp" not in r.stdout


def test_a_full_disk_fails_the_write_with_the_systems_reason_and_leaves_no_temporary_file(tmp_path):
    cfg, _ = job(tmp_path, "full")
    script = (
        'cat /dev/zero > "$FS/filler" 2>/dev/null; "$CG_SOLVE" '
        + str(cfg)
        + ' -o "$FS/run"; echo "status $?"; ls -a "$FS/run"'
    )
    r = in_small_filesystem(tmp_path, "1m", script)
    assert "status 1" in r.stdout, r.stderr
    assert "cannot write " in r.stderr and "config.resolved.ini: No space left on device" in r.stderr, (
        r.stderr
    )
    assert ".tmp" not in r.stdout


def _file_size_limit(limit):
    def set_limit():  # in the child: writes beyond `limit` bytes fail with EFBIG, not SIGXFSZ
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))

    return set_limit


def test_a_cache_write_that_fails_mid_file_removes_its_temporary_and_names_the_reason(tmp_path):
    cfg, run = job(tmp_path, "fsize")  # a 0.5 MB cache; files may not grow past 256 kB
    r = cg_solve(cfg, "--stage", "build", preexec_fn=_file_size_limit(1 << 18))
    assert r.returncode == 1, r.stderr
    assert (
        "checkpoint writes stopped: checkpoint: cannot append to" in r.stderr and "File too large" in r.stderr
    )
    assert re.search(
        r"cannot write \S+transitions\.trn: File too large \(the temporary file \S+"
        r"transitions\.trn\.tmp\.\d+\.[0-9a-f]{8} was removed\)",
        r.stderr,
    ), r.stderr
    assert no_temporaries(run) and not (run / "transitions.trn").exists()


def test_transitions_save_onto_a_folder_leaves_no_temporary_file(tmp_path):
    T = cgopt.build_transitions(
        cgopt.ModelParams(),
        cgopt.ControlParams(),
        cgopt.Terrain.flat(),
        cgopt.MeshSpec([14, 2, 2, 2], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1]),
        cgopt.ActionSet([0.5], [2.0]),
    )
    (tmp_path / "t.trn").mkdir()
    with pytest.raises(cgopt.TransitionsFileError, match="it is a folder"):
        T.save(str(tmp_path / "t.trn"))
    with pytest.raises(cgopt.TransitionsFileError, match="No such file or directory"):
        T.save(str(tmp_path / "missing" / "t.trn"))
    assert no_temporaries(tmp_path)


# --- 5. duplicate keys and sections ----------------------------------------------------------------


@pytest.mark.parametrize(
    "text, message",
    [
        ("[model]\nm = 2\nmh = 3\nm = 3\n", r"f\.ini:4: \[model\] m is set twice \(first at f\.ini:2\)"),
        (
            "[model]\nm = 2\n[control]\nkp = 1\n[model]\na = 0.4\n",
            r"f\.ini:5: section \[model\] appears twice \(first at f\.ini:1\)",
        ),
        (
            "[model]\nm = 2\n  3\n",
            r"f\.ini:3: an indented line continues the value of \[model\] m \(set at f\.ini:2\)",
        ),
        (
            "[actions]\nalpha_max_deg = 30\n\nalpha_min_deg = 40\n",
            r"alpha_max_deg must exceed alpha_min_deg \(\[actions\] alpha_min_deg = 40 at f\.ini:4, "
            r"\[actions\] alpha_max_deg = 30 at f\.ini:2\)",
        ),
        (
            "[mesh]\nx2_max = -0.5\nx2_min = -0.1\n",
            r"x2_min < x2_max.*\(\[mesh\] x2_min = -0\.1 at f\.ini:3, \[mesh\] x2_max = -0\.5 at f\.ini:2\)",
        ),
        (
            "[terrain]\ntype = gaps\ngap_max = 0.05\n",
            r"gap_max = 0\.05 is not allowed: >= gap_mean \(\[terrain\] type = gaps at f\.ini:2, "
            r"\[terrain\] gap_mean = 0\.11 \(default\), \[terrain\] gap_max = 0\.05 at f\.ini:3\)",
        ),
    ],
    ids=["key", "section", "continuation", "min_above_max", "mesh_range", "one_key_default"],
)
def test_repeated_and_conflicting_keys_are_refused_naming_every_line(tmp_path, text, message):
    with pytest.raises(cgopt.ConfigError, match=message):
        cgopt.Config.parse(text, "f.ini")
    cfg = tmp_path / "f.ini"
    cfg.write_text(text + f"[output]\ndir = {tmp_path / 'run'}\n")
    r = cg_solve(cfg)
    assert r.returncode == 2 and re.search(message.replace(r"f\.ini", r"\S*f\.ini"), r.stderr), r.stderr
    assert not (tmp_path / "run").exists()


# --- 6. exit codes of bad input ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["{missing}"], "cannot open the configuration file (No such file or directory)"),
        (["{tmp}"], "is a folder, not a configuration file"),
        (["{cfg}", "--checkpoint-interval", "-1"], "must be a number of seconds from 0 to 1e6, got '-1'"),
        (["{cfg}", "--checkpoint-interval", "nan"], "got 'nan'"),
        (["{cfg}", "-j", "100000"], "Value 100000 not in range 0 to 1024"),
        (["{cfg}", "-j", "-1"], "Value -1 not in range 0 to 1024"),
        (["{cfg}", "-j1", "-j", "100000"], "--threads"),
        (["{cfg}", "--stage", "everything"], "--stage"),
        (["{cfg}", "-o", "{cfg}"], "exists and is not a folder"),
    ],
    ids=[
        "missing",
        "folder",
        "negative_interval",
        "nan_interval",
        "many_threads",
        "negative_threads",
        "threads_twice",
        "bad_stage",
        "output_is_a_file",
    ],
)
def test_bad_input_exits_2_before_anything_is_written(tmp_path, args, message):
    cfg, run = job(tmp_path, "bad")
    subs = {"missing": tmp_path / "missing.ini", "tmp": tmp_path, "cfg": cfg}
    r = cg_solve(*[a.format(**subs) for a in args])
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert message in r.stderr, r.stderr
    assert not re.search(r"\d{30}", r.stderr)  # sane numbers (no 309-digit bound)
    assert not run.exists()


# --- 7. the resolved configuration names the folder used ------------------------------------------


def test_the_resolved_configuration_records_the_output_folder_actually_used(tmp_path):
    cfg, configured = job(tmp_path, "configured")
    used = tmp_path / "used"
    assert cg_solve(cfg, "-o", used, "--stage", "build", "-q").returncode == 0
    resolved = (used / "config.resolved.ini").read_text()
    assert f"\ndir = {used}    ;" in resolved and str(configured) not in resolved
    (tmp_path / "again.ini").write_text(resolved)
    r = cg_solve(tmp_path / "again.ini", "--stage", "build")
    assert r.returncode == 0 and f"transitions: loaded {used / 'transitions.trn'}" in r.stderr, r.stderr
    assert not configured.exists()


# --- 8. NaN coordinates ------------------------------------------------------------------------------


def test_public_entry_points_refuse_nan_coordinates_instead_of_returning_nan():
    nan = math.nan
    model, flat = cgopt.ModelParams(), cgopt.Terrain.flat()
    stepped = cgopt.Terrain.from_knots([0.0, 2.0], [0.0, 0.1], gaps=[(1.0, 1.2)], steps=[(3.0, 0.02)])
    good = cgopt.WalkerState.from_mesh(model, flat, 0.0, -0.49, -1.03, 0.65)
    bad = cgopt.WalkerState(good.x, nan, good.theta2, good.dtheta1, good.dtheta2)
    stochastic = cgopt.StochasticTerrainParams(history_nodes=3)
    q = np.array([1.8, nan])
    calls = {
        "height": lambda: flat.height(nan),
        "height array": lambda: stepped.height(np.array([0.5, nan])),
        "height_left": lambda: stepped.height_left(math.inf),
        "slope_at": lambda: flat.slope_at(nan),
        "in_gap": lambda: stepped.in_gap(nan),
        "wrap": lambda: flat.wrap(-math.inf),
        "riser_near": lambda: stepped.riser_near(nan, 0.1),
        "riser_between": lambda: stepped.riser_between(0.0, nan),
        "gaps_between": lambda: stepped.gaps_between(nan, 1.0),
        "to_mesh": lambda: bad.to_mesh(model, flat),
        "swing_toe_dx": lambda: bad.swing_toe_dx(model),
        "heel_strike": lambda: cgopt.heel_strike(model, bad),
        "rewind": lambda: cgopt.rewind(model, bad),
        "kinetic_energy": lambda: cgopt.kinetic_energy(model, bad),
        "potential_energy": lambda: cgopt.potential_energy(model, good, nan),
        "walker_points": lambda: cgopt.walker_points(model, bad, 0.0),
        "mass_matrix": lambda: cgopt.mass_matrix(model, nan),
        "dynamics_bias": lambda: cgopt.dynamics_bias(model, q, q),
        "pre_strike_momentum_map": lambda: cgopt.pre_strike_momentum_map(model, q),
        "toe_off_strike": lambda: cgopt.toe_off_strike(model, bad, 2.0, [0, 1], [0, 1]),
        "leading_toe_velocity": lambda: cgopt.leading_toe_velocity_after_toe_off(model, good, nan),
        "history_coordinate": lambda: cgopt.history_coordinate(stochastic, nan),
        "history_value": lambda: cgopt.history_value(stochastic, nan),
        "ground_ahead": lambda: cgopt.ground_ahead(stochastic, nan),
        "ground profile height": lambda: cgopt.reference_ground_behind(stochastic).height(nan),
        "from_mesh": lambda: cgopt.WalkerState.from_mesh(model, flat, nan, -0.49, -1.03, 0.65),
        "mesh interpolate": lambda: cgopt.Mesh(cgopt.MeshSpec.paper()).interpolate([0.0, nan, -1.0, 0.5]),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="finite") as e:
            call()
        assert "nan" in str(e.value).lower() or "inf" in str(e.value).lower() or "finite" in str(e.value), (
            name
        )
    assert math.isfinite(flat.height(3.5)) and flat.height(3.5) == 0.0


# --- 9. the smaller ones -----------------------------------------------------------------------------


def test_the_solve_stage_with_a_damaged_cache_says_so_without_promising_a_rebuild(tmp_path):
    cfg, run = job(tmp_path, "damaged")
    assert cg_solve(cfg, "--stage", "build", "-q").returncode == 0
    data = (run / "transitions.trn").read_bytes()
    (run / "transitions.trn").write_bytes(data[: len(data) // 2])
    r = cg_solve(cfg, "--stage", "solve")
    assert r.returncode == 1 and "rebuilding" not in r.stderr, r.stderr
    assert (
        f"the transitions cache {run / 'transitions.trn'} cannot be used (" in r.stderr
        and "truncated" in r.stderr
    )
    assert "run the build stage first" in r.stderr


def test_an_empty_configuration_warns_that_no_key_was_set(tmp_path):
    empty = tmp_path / "empty.ini"
    empty.write_text("# nothing but a comment\n")
    r = cg_solve(empty, "-o", tmp_path / "run", "--stage", "solve")  # stops at once: no cache
    assert (
        f"warning: {empty} sets no key: every key takes its built-in default (8.64 million transitions"
        in r.stderr
    )
    with pytest.warns(UserWarning, match="sets no key"):
        assert cgopt.load_config(empty).keys_set == 0
    assert cgopt.Config.parse("[model]\nm = 2\n").keys_set == 1


@pytest.mark.parametrize(
    "cache, message",
    [
        ("{tmp}/no/such/folder/t.trn", "its folder {tmp}/no/such/folder does not exist (create it first"),
        ("{tmp}", "transitions_cache = {tmp} is a folder: name a file in it"),
    ],
    ids=["missing_folder", "a_folder"],
)
def test_a_cache_path_that_cannot_be_written_is_refused_at_start(tmp_path, cache, message):
    cfg, run = job(tmp_path, "cache", extra="transitions_cache = " + cache.format(tmp=tmp_path) + "\n")
    r = cg_solve(cfg)
    assert r.returncode == 2 and message.format(tmp=tmp_path) in r.stderr, r.stderr
    assert not run.exists() and no_temporaries(tmp_path)


def test_a_mesh_needing_terabytes_is_refused_with_the_memory_it_needs(tmp_path):
    extra = "[mesh]\nx1_count = 1000\nx2_count = 1000\ndtheta1_count = 1000\ndtheta2_count = 2\n"
    cfg = tmp_path / "huge.ini"
    cfg.write_text(f"[output]\ndir = {tmp_path / 'run'}\n" + extra)
    r = cg_solve(cfg, "--stage", "build")
    assert r.returncode == 1, r.stderr
    assert (
        "the transitions of 2000000000 nodes x 21 actions (49 bytes per row) needs 2.06 TB of memory"
        in r.stderr
    )
    assert "(the nodes are the product of the [mesh] counts" in r.stderr  # what to change
    assert "bad_alloc" not in r.stderr


def test_allocations_beyond_the_address_space_limit_are_refused_naming_bytes_and_limit():
    r = run_with_address_space_cap(
        "import cgopt\n"
        "acts = cgopt.ActionSet([0.4, 0.5, 0.6, 0.7], [2.0])\n"
        "lo, hi = [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1]\n"
        "for build in (lambda: cgopt.build_transitions(cgopt.ModelParams(), cgopt.ControlParams(),\n"
        "                  cgopt.Terrain.flat(), cgopt.MeshSpec([1000, 100, 100, 2], lo, hi), acts),\n"
        "              lambda: cgopt.build_stochastic_transitions(cgopt.ModelParams(), cgopt.ControlParams(),\n"
        "                  cgopt.StochasticTerrainParams(samples=256, history_nodes=256),\n"
        "                  cgopt.MeshSpec([1, 20, 20, 20], lo, hi), acts)):\n"
        "    try:\n"
        "        build()\n"
        "    except MemoryError as e:\n"
        "        print(e)\n"
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == (
        "the transitions of 20000000 nodes x 4 actions (49 bytes per row) needs 3.92 GB of memory; "
        "this process may use at most 1.07 GB (RLIMIT_AS (ulimit -v))"
    )
    assert (
        lines[1].startswith("the transitions of 2048000 nodes x 1024 actions") and "needs 103 GB" in lines[1]
    )


@pytest.mark.parametrize(
    "family, fields, named",
    [
        ("rough", {"sample_spacing": 1e-9}, "sample_spacing = 1e-09"),
        ("rough", {"period": 1e9}, "sample_spacing = 0.01"),  # a huge period: as many knots
        ("piecewise_slopes", {"segment_length": 1e-9}, "segment_length = 1e-09"),
        ("steps", {"tread": 1e-9}, "tread = 1e-09"),
        ("stairs", {"tread": 1e-9}, "tread = 1e-09"),
        ("gaps", {"gap_spacing": 1e-9, "gap_mean": 1e-9}, "gap_spacing + gap_mean = 2e-09"),
    ],
)
def test_terrain_families_refuse_lengths_that_would_make_more_than_a_million_elements(family, fields, named):
    with pytest.raises(ValueError, match=re.escape(named) + " is not allowed: at least period / 1e6"):
        cgopt.Terrain.family(family, **fields)


def test_python_arguments_are_named_when_of_the_wrong_kind():
    with pytest.raises(
        TypeError, match=r"gaps must be a sequence of \(start, end\) pairs of numbers.*got 'abc'"
    ):
        cgopt.Terrain.from_knots([0.0], [0.0], gaps="abc")
    with pytest.raises(TypeError, match=r"steps must be a sequence of \(x, jump\) pairs"):
        cgopt.Terrain.from_knots([0.0], [0.0], steps=[(1.0, "up")])
    p = cgopt.SolverParams(method=cgopt.SolverMethod.jacobi)
    assert p.method == "jacobi"
    p.method = cgopt.SolverMethod.gauss_seidel
    assert p.method == "gauss_seidel"
    with pytest.raises(
        TypeError, match=r"SolverParams.method: takes a name \(jacobi, gauss_seidel, modified_pi, petsc\)"
    ):
        p.method = 3
    with pytest.raises(
        cgopt.ConfigError, match=r"tol: value 1e-320 out of range; allowed: >= 2\.2250738585072014e-308"
    ):
        cgopt.Config.parse("[solver]\ntol = 1e-320\n")
    with pytest.raises(ValueError, match="SolverParams.tol: value 1e-320 out of range"):
        cgopt.SolverParams(tol=1e-320)
    assert cgopt.SolverParams(tol=1e-300).tol == 1e-300  # "never stop early", as the sweep benchmarks use it


# --- 10. the first checkpoint comes early -----------------------------------------------------------


def test_the_first_checkpoint_is_written_after_a_second_not_after_the_interval(tmp_path):
    mesh = cgopt.MeshSpec([14, 6, 6, 6], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])
    acts = cgopt.ActionSet(np.radians([26.0, 30.0, 34.0, 38.0]).tolist(), [2.0])
    path = tmp_path / "t.partial"
    started = time.perf_counter()
    sizes = []  # the checkpoint's size seen between 1.2 and 1.5 s into the build

    def slow(done, total):  # about 1.5 s for the 189 chunks of one thread
        time.sleep(0.008)
        if 1.2 < time.perf_counter() - started < 1.5:
            sizes.append(path.stat().st_size)
        return True

    cgopt.build_transitions(
        cgopt.ModelParams(),
        cgopt.ControlParams(),
        cgopt.Terrain.flat(),
        mesh,
        acts,
        threads=1,
        checkpoint=path,
        checkpoint_interval=1000.0,
        progress=slow,
        progress_interval=0.0,
    )
    assert sizes, "the build ended before 1.2 s"
    # The header alone is ~1 kB; a record of one chunk (16 nodes x 4 rows) is 3.2 kB. With a 1000 s
    # interval the chunks were written after 1 s (the first interval), not at the end.
    assert min(sizes) > 10 * 3136
