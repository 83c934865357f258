"""Bad input, faults and long runs (docs/robustness.md): clear errors from every entry, integrator
failures counted, interrupted builds resumed bit-identically (Ctrl-C, the progress callback and
kill -9), corrupted files rebuilt, and the same results for any number of threads."""

import json
import math
import os
import signal
import struct
import subprocess

import numpy as np
import pytest

import cgopt
from conftest import cg_solve_path, held_build_env, wait_until_held
from small_job import small_job_template

MESH = cgopt.MeshSpec([14, 6, 6, 6], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])


def acts():
    return cgopt.ActionSet(np.radians([26.0, 30.0, 34.0, 38.0]).tolist(), [2.0])


def build(**kw):
    return cgopt.build_transitions(
        cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(), MESH, acts(), **kw
    )


def assert_identical(a, b):
    assert a.identity == b.identity
    for name in ("successor", "weight", "reward", "outcome"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.fixture(scope="module")
def reference():
    return build(threads=2)


# --- validation ---------------------------------------------------------------------------------


@pytest.fixture
def sim():
    return cgopt.StepSimulator(cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat())


def start(model=None, terrain=None):
    return cgopt.WalkerState.from_mesh(
        model or cgopt.ModelParams(), terrain or cgopt.Terrain.flat(), 0.0, -0.49, -1.03, 0.65
    )


@pytest.mark.parametrize("field", ["x", "theta1", "theta2", "dtheta1", "dtheta2"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_step_from_a_non_finite_state_is_a_value_error(sim, field, bad):
    s = start()
    setattr(s, field, bad)
    with pytest.raises(ValueError, match="state must be finite"):
        sim.step(s, math.radians(30), 2.0)


def test_a_step_from_a_state_with_a_foot_off_the_ground_is_a_value_error(sim):
    s = start()
    s.theta2 -= 0.05
    with pytest.raises(ValueError, match="swing toe is .* above the ground"):
        sim.step(s, math.radians(30), 2.0)
    # A state made on another terrain: the swing toe is inside a bump of this one.
    bump = cgopt.Terrain.from_knots([0.0, 0.2, 0.5, 0.8], [0.0, 0.0, 0.1, 0.0])
    on_bump = cgopt.StepSimulator(cgopt.ModelParams(), cgopt.ControlParams(), bump)
    s = cgopt.WalkerState.from_mesh(cgopt.ModelParams(), cgopt.Terrain.flat(), 1.0, -0.5, -1.03, 0.65)
    with pytest.raises(ValueError, match="below the ground"):
        on_bump.step(s, math.radians(30), 2.0)


def test_nan_actions_are_value_errors(sim):
    with pytest.raises(ValueError, match="alpha_des"):
        sim.step(start(), math.nan, 2.0)
    with pytest.raises(ValueError, match="impulse"):
        sim.step(start(), 0.5, math.inf)
    with pytest.raises(ValueError):
        cgopt.Action(math.nan, 2.0)
    with pytest.raises(ValueError):
        cgopt.ActionSet([0.5, math.nan], [2.0])


def test_step_batch_checks_every_row_before_stepping(sim):
    states = np.array([start().as_array()] * 4)
    alpha, impulse = np.full(4, 0.5), np.full(4, 2.0)
    bad = states.copy()
    bad[2, 3] = math.nan
    with pytest.raises(ValueError, match="row 2: state must be finite"):
        sim.step_batch(bad, alpha, impulse)
    bad = states.copy()
    bad[1, 2] += 0.1
    with pytest.raises(ValueError, match="row 1: state: the swing toe"):
        sim.step_batch(bad, alpha, impulse)
    with pytest.raises(ValueError, match="row 3"):
        sim.step_batch(states, np.array([0.5, 0.5, 0.5, math.nan]), impulse)
    with pytest.raises(ValueError, match="shape"):
        sim.step_batch(states, alpha[:3], impulse)
    with pytest.raises(ValueError, match="shape"):
        sim.step_batch(states.reshape(2, 10), alpha, impulse)
    with pytest.raises(TypeError):
        sim.step_batch(np.array([["a"] * 5] * 4), alpha, impulse)
    assert sim.step_batch(states, alpha, impulse)["ok"].all()


def test_mesh_queries_refuse_nan(reference):
    mesh = cgopt.Mesh(MESH)
    for f in (mesh.interpolate, mesh.nearest_node):
        with pytest.raises(ValueError, match="finite"):
            f([math.nan, -0.5, -1.0, 0.5])
        with pytest.raises(ValueError, match="finite"):
            f([0.0, -0.5, math.inf, 0.5])
    assert mesh.interpolate([0.0, -0.5, -10.0, 0.5]) is None  # outside: the fall state, not an error
    with pytest.raises(IndexError):
        mesh.node_coords(np.array([MESH.num_nodes], dtype=np.int64))
    with pytest.raises(ValueError):
        mesh.node_coords(np.zeros((2, 2), dtype=np.int64))


def test_policy_tables_and_walking_sets_refuse_mismatched_input(reference):
    n = MESH.num_nodes
    with pytest.raises(ValueError, match="policy has 3 entries"):
        cgopt.PolicyTable(MESH, acts(), [0, 0, 0], [0.0] * n)
    with pytest.raises(ValueError, match="value has"):
        cgopt.PolicyTable(MESH, acts(), [0] * n, [0.0] * (n + 1))
    with pytest.raises(ValueError, match="out of range"):
        cgopt.PolicyTable(MESH, acts(), [4] * n, [0.0] * n)
    with pytest.raises(ValueError, match="finite"):
        cgopt.PolicyTable(MESH, acts(), [0] * n, [math.nan] * n)
    with pytest.raises(ValueError, match="not an action index"):
        cgopt.walking_set(reference, [7] * n)
    with pytest.raises(ValueError, match="entries"):
        cgopt.walking_set(reference, [0] * (n - 1))


def test_parameters_meshes_and_terrains_refuse_degenerate_values():
    for kw in ({"m": 0.0}, {"mh": -1.0}, {"a": math.nan}, {"b": 0.0}, {"g": math.inf}):
        with pytest.raises(ValueError, match="ModelParams"):
            cgopt.ModelParams(**kw)
    with pytest.raises(ValueError, match="count"):
        cgopt.MeshSpec([14, 1, 6, 6], MESH.min, MESH.max)
    with pytest.raises(ValueError, match="min < max"):
        cgopt.MeshSpec([14, 6, 6, 6], MESH.min, [7.0, -0.15, -3.0, 5.1])
    with pytest.raises(ValueError, match="at least one"):
        cgopt.ActionSet([], [2.0])
    with pytest.raises(ValueError, match="terrain period"):
        cgopt.build_transitions(
            cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(period=6.0), MESH, acts()
        )
    with pytest.raises(ValueError, match="overflows"):
        cgopt.Terrain.from_knots([0.0, 1e-300], [1e308, -1e308])
    with pytest.raises(ValueError, match="vertices"):
        cgopt.Terrain.preset("rough").outline(0.0, 1e13)
    with pytest.raises(ValueError):
        cgopt.SolverParams(gamma=1.0)
    with pytest.raises(ValueError, match="threads"):
        build(threads=-2)


def test_a_transitions_file_with_rows_out_of_range_is_refused_despite_its_checksum(reference, tmp_path):
    path = tmp_path / "t.trn"
    reference.save(str(path))
    data = bytearray(path.read_bytes())
    # Locate the successor array: magic (8), version (4), identity length (8), identity, nodes (8),
    # actions (4), the node range held (8 + 8; docs/transitions.md); then put node index 10**6
    # into the first row that does not fall.
    assert struct.unpack_from("<I", data, 8)[0] == 2
    id_len = struct.unpack_from("<Q", data, 12)[0]
    start_ = 20 + id_len + 12 + 16
    row = int(np.flatnonzero(reference.successor.reshape(-1, 5)[:, 0] >= 0)[0])
    struct.pack_into("<i", data, start_ + 20 * row, 10**6)
    h = 1469598103934665603  # FNV-1a 64 of everything before the stored checksum
    for byte in bytes(data[:-8]):
        h = ((h ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    struct.pack_into("<Q", data, len(data) - 8, h)
    path.write_bytes(bytes(data))
    with pytest.raises(cgopt.TransitionsFileError, match="out of range"):
        cgopt.Transitions.load(str(path))


# --- integrator failures ------------------------------------------------------------------------


def test_integrator_failures_are_step_outcomes_with_the_cvode_message():
    model, terrain = cgopt.ModelParams(), cgopt.Terrain.flat()
    cvode = cgopt.IntegratorParams(kind="cvode")
    few = cgopt.IntegratorParams(kind="cvode")
    few.max_internal_steps = 3
    cases = [
        (cgopt.ControlParams(), few, "max_internal_steps"),
        (cgopt.ControlParams(kp=0.0, kd=1e100), cvode, "CV_CONV_FAILURE"),
        (cgopt.ControlParams(kp=1.7e308, kd=10.0), cvode, "CV_FIRST_RHSFUNC_ERR"),
        (cgopt.ControlParams(kp=1e20, kd=10.0), cgopt.IntegratorParams(), "odeint: non-finite"),
    ]
    for control, integrator, message in cases:
        sim = cgopt.StepSimulator(model, control, terrain, cgopt.SimulatorParams(integrator))
        o, _ = sim.step(start(), math.radians(30), 2.0)
        assert o.failure == "integrator_failure" and message in o.message, (message, o.message)


def test_a_build_with_integrator_failures_completes_and_reports_them():
    stiff = cgopt.ControlParams(kp=0.0, kd=1e100)
    sp = cgopt.SimulatorParams(cgopt.IntegratorParams(kind="cvode"))
    report = cgopt.BuildReport()
    T = cgopt.build_transitions(
        cgopt.ModelParams(), stiff, cgopt.Terrain.flat(), MESH, acts(), sp, threads=2, report=report
    )
    failed = T.outcome == cgopt.STEP_FAILURES.index("integrator_failure")
    assert failed.any() and (~failed).any()  # the other rows fail for their own reasons
    assert report.first_failure_row == int(np.flatnonzero(failed.ravel())[0])
    assert "CV_CONV_FAILURE" in report.first_failure_message
    assert report.exceptions == 0


def test_cg_solve_counts_integrator_failures_in_the_summary(tmp_path):
    cfg, run = job(tmp_path, "stiff", x1=7)
    cfg.write_text(cfg.read_text() + "[control]\nkp = 0\nkd = 1e100\n[integrator]\nkind = cvode\n")
    r = cg_solve(cfg, "--stage", "build", "-q")
    assert r.returncode == 0, r.stderr
    info = json.loads((run / "summary.json").read_text())["transitions"]
    assert info["outcomes"]["integrator_failure"] > 0
    assert "CV_CONV_FAILURE" in info["first_integrator_failure"]["message"]


def test_a_trial_from_a_state_off_the_ground_is_a_value_error(sim):
    s = start()
    s.theta1 += 0.1
    with pytest.raises(ValueError, match="swing toe"):
        cgopt.run_trial(sim, s, cgopt.Action(0.5, 2.0), cgopt.TrialParams(duration=1.0))


# --- checkpoints ----------------------------------------------------------------------------------


def interrupted(path, fraction=0.4):
    """A build stopped by its progress callback once `fraction` of the rows are done (one thread:
    the callback then runs after every chunk, so the stop is certain on a loaded machine)."""
    with pytest.raises(ValueError, match="stopped.*saved in the checkpoint"):
        build(
            threads=1,
            checkpoint=path,
            checkpoint_interval=0.0,
            progress_interval=0.0,
            progress=lambda done, total: done < fraction * total,
        )
    assert path.exists()


def test_a_build_stopped_by_its_callback_resumes_bit_identically(reference, tmp_path):
    path = tmp_path / "t.partial"
    interrupted(path)
    messages, report = [], cgopt.BuildReport()
    T = build(threads=2, checkpoint=path, log=messages.append, report=report)
    assert 0 < report.resumed_nodes < MESH.num_nodes
    assert report.resumed_nodes + report.built_nodes == MESH.num_nodes
    assert "resuming with" in messages[0]
    assert_identical(T, reference)
    assert not path.exists()


@pytest.mark.parametrize(
    "damage, message",
    [
        ("truncate", "truncated record"),
        ("flip", "corrupted record"),
        ("header", "not used"),
        ("garbage", "not used"),
    ],
)
def test_a_damaged_checkpoint_is_detected_and_its_nodes_rebuilt(reference, tmp_path, damage, message):
    path = tmp_path / "t.partial"
    interrupted(path, 0.6)
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[:-5]
    elif damage == "flip":
        data[len(data) // 2] ^= 0x10
    elif damage == "header":
        data[30] ^= 0x01  # inside the identity text
    else:
        data = bytearray(os.urandom(len(data)))
    path.write_bytes(bytes(data))
    messages, report = [], cgopt.BuildReport()
    T = build(threads=2, checkpoint=path, log=messages.append, report=report)
    assert message in messages[0], messages
    assert_identical(T, reference)


def test_a_checkpoint_of_another_configuration_is_ignored(tmp_path):
    path = tmp_path / "t.partial"
    interrupted(path)
    messages = []
    other = cgopt.ActionSet(np.radians([26.0, 30.0, 34.0, 39.0]).tolist(), [2.0])
    T = cgopt.build_transitions(
        cgopt.ModelParams(),
        cgopt.ControlParams(),
        cgopt.Terrain.flat(),
        MESH,
        other,
        checkpoint=path,
        log=messages.append,
    )
    assert "different configuration" in messages[0]
    assert_identical(
        T,
        cgopt.build_transitions(
            cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(), MESH, other
        ),
    )


# --- cg_solve: kill -9, corrupted caches, thread counts -------------------------------------------


JOB = small_job_template({"mesh": {"x1_count": "{x1}"}, "solver": {"method": "{method}"}})


def job(tmp_path, name, x1=28, method="modified_pi"):
    cfg = tmp_path / f"{name}.ini"
    cfg.write_text(JOB.format(x1=x1, method=method, dir=tmp_path / name))
    return cfg, tmp_path / name


def cg_solve(*args):
    return subprocess.run([cg_solve_path(), *map(str, args)], capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_cg_solve_killed_with_sigkill_mid_build_resumes(tmp_path):
    cfg, run = job(tmp_path, "killed", x1=7)  # 3584 nodes, 224 chunks: the hold is mid-build
    partial = run / "transitions.trn.partial"
    # With a checkpoint interval of 0 the calling thread appends every finished chunk after each of
    # its own; the build holds once its checkpoint has 8 records (cg_solve's test hold): killed
    # there, for certain mid-build and with records to resume from, however fast the machine.
    p = subprocess.Popen(
        [cg_solve_path(), str(cfg), "-j2", "-q", "--checkpoint-interval", "0"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=held_build_env(tmp_path / "ready", "records:8"),
    )
    [(_, records)] = wait_until_held(p, [tmp_path / "ready.0"])
    assert records >= 8
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert partial.exists() and not (run / "transitions.trn").exists()
    r = cg_solve(cfg, "-j2", "--stage", "build")
    assert r.returncode == 0, r.stderr
    assert "resuming with" in r.stderr
    summary = json.loads((run / "summary.json").read_text())["transitions"]
    assert summary["source"] == "resumed" and summary["resumed_nodes"] > 0
    assert not partial.exists()
    ref_cfg, ref = job(tmp_path, "reference", x1=7)
    assert cg_solve(ref_cfg, "-j2", "--stage", "build", "-q").returncode == 0
    assert (run / "transitions.trn").read_bytes() == (ref / "transitions.trn").read_bytes()


def test_cg_solve_ctrl_c_mid_build_keeps_a_checkpoint_and_exits_130(tmp_path):
    cfg, run = job(tmp_path, "sigint", x1=7)  # 3584 nodes
    partial = run / "transitions.trn.partial"
    # One thread, no checkpoint write due during the build (interval 1000 s); the build holds after
    # 2000 nodes (cg_solve's test hold) and Ctrl-C reaches it there, mid-build for certain.
    p = subprocess.Popen(
        [cg_solve_path(), str(cfg), "-j1", "--checkpoint-interval", "1000"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=held_build_env(tmp_path / "ready", "nodes:2000"),
    )
    [(built, records)] = wait_until_held(p, [tmp_path / "ready.0"])
    assert built >= 2000 and records == 0
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=60)[1]
    assert p.returncode == 130, err
    assert "saved in the checkpoint" in err and "resumes" in err
    # The nodes finished when it stopped, all of them, were written on the way out.
    saved = int(err.split(" of 3584 nodes are saved")[0].split()[-1])
    assert saved == built and partial.exists()
    r = cg_solve(cfg, "-j2", "--stage", "build")
    assert r.returncode == 0 and "resuming with" in r.stderr, r.stderr
    assert json.loads((run / "summary.json").read_text())["transitions"]["resumed_nodes"] == saved


@pytest.mark.slow
def test_cg_solve_rebuilds_a_corrupted_cache(tmp_path):
    cfg, run = job(tmp_path, "cache", x1=2)  # 1024 nodes: a 0.35 MB cache
    assert cg_solve(cfg, "--stage", "build", "-q").returncode == 0
    good = (run / "transitions.trn").read_bytes()
    for damaged in (
        good[: len(good) // 3],
        good[:-1] + bytes([good[-1] ^ 1]),
        good[:100] + bytes([good[100] ^ 4]) + good[101:],
    ):
        (run / "transitions.trn").write_bytes(damaged)
        r = cg_solve(cfg, "--stage", "build")
        assert r.returncode == 0 and "cache not used" in r.stderr and "rebuilding" in r.stderr, r.stderr
        assert "cache_rejected" in json.loads((run / "summary.json").read_text())["transitions"]
        assert (run / "transitions.trn").read_bytes() == good


@pytest.mark.slow
def test_cg_solve_gives_identical_files_for_one_and_two_threads(tmp_path):
    outputs = {}
    for threads in (1, 2):
        # 7168 nodes: at least the 4096 from which the solvers' loops over the nodes use the threads.
        cfg, run = job(tmp_path, f"j{threads}", x1=14)
        assert cg_solve(cfg, f"-j{threads}", "-q").returncode == 0
        outputs[threads, "modified_pi"] = {
            f: (run / f).read_bytes()
            for f in ("transitions.trn", "value.npy", "policy.npy", "walking.npy", "steps.csv")
        }
        # Jacobi on the cached transitions (the cache's identity does not depend on the solver).
        cfg.write_text(cfg.read_text().replace("method = modified_pi", "method = jacobi"))
        assert cg_solve(cfg, f"-j{threads}", "-q").returncode == 0
        outputs[threads, "jacobi"] = {
            f: (run / f).read_bytes() for f in ("value.npy", "policy.npy", "steps.csv")
        }
    for method in ("modified_pi", "jacobi"):
        for f, data in outputs[1, method].items():
            assert outputs[2, method][f] == data, (method, f)
