"""The Python API's refinement checkpoints (cgopt.refine_mdp and cgopt.refine_walker_chain with
`checkpoint=`, refinement_checkpoint.hpp): Ctrl-C stops a refinement after a round with
KeyboardInterrupt and its checkpoint saved; the next call resumes it to the uninterrupted result,
bit for bit, and removes the file; a checkpoint of another refinement, or a damaged file, is named in
a warning, not used, and left as it was by a call that saves nothing."""

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import cgopt

MESH = cgopt.MeshSpec([12, 6, 5, 5], [0.0, -0.75, -2.4, 0.0], [7.0, -0.2, -0.6, 2.8])
START = [0.0, -0.4916, -1.0293, 0.6516]


def interrupt_once_saved(refine, path):
    """refine(checkpoint=path, checkpoint_interval=0), this module's function, saving every round,
    in a Python process of its own (Ctrl-C reaches the main thread only, and a pytest-xdist worker
    runs its tests in another), sent SIGINT as soon as the file exists: it ends with
    KeyboardInterrupt and keeps the file. The process installs Python's SIGINT handler itself: one
    started in the background inherits SIGINT ignored, and Python then installs none."""
    script = (
        "import signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import test_refinement_checkpoint as t\n"
        "try:\n"
        f"    t.{refine.__name__}(checkpoint={str(path)!r}, checkpoint_interval=0)\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(130)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not path.exists() and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.001)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=120)[1]
    assert p.returncode == 130, err
    assert path.exists()


def refine(rounds=60, **kw):
    actions = cgopt.ActionSet(np.radians([25.0, 30.0, 35.0]).tolist(), [2.0])
    terrain = cgopt.terrain_preset("rough", 0.25).terrain
    return cgopt.refine_mdp(
        cgopt.ModelParams(),
        cgopt.ControlParams(),
        terrain,
        MESH,
        actions,
        criterion="value",
        rounds=rounds,
        growth=0.05,
        budget_nodes=4 * MESH.num_nodes,
        starts=[START],
        threads=2,
        **kw,
    )


def assert_same_refinement(a, b):
    np.testing.assert_array_equal(a.mesh.splits(), b.mesh.splits())
    np.testing.assert_array_equal(a.solution.value, b.solution.value)
    np.testing.assert_array_equal(a.solution.policy, b.solution.policy)
    assert [(r.nodes, r.rows_simulated, r.rows_reweighted, r.splits, r.centre_steps) for r in a.rounds] == [
        (r.nodes, r.rows_simulated, r.rows_reweighted, r.splits, r.centre_steps) for r in b.rounds
    ]
    assert a.stopped == b.stopped


def test_an_interrupted_mdp_refinement_resumes_from_its_checkpoint_to_the_same_result(tmp_path):
    whole = refine()
    path = tmp_path / "refine.partial"
    interrupt_once_saved(refine, path)
    said = []
    resumed = refine(checkpoint=path, log=said.append)
    assert len(said) == 1 and said[0].startswith(f"refine: resuming from {path}: "), said
    assert not path.exists()
    assert_same_refinement(resumed, whole)
    assert len(whole.rounds) > 3


def test_a_damaged_checkpoint_is_named_and_not_used(tmp_path):
    path = tmp_path / "refine.partial"
    path.write_bytes(b"not a checkpoint")
    with pytest.warns(UserWarning, match="damaged"):
        r = refine(rounds=2, checkpoint=path)
    assert_same_refinement(r, refine(rounds=2))
    assert path.read_bytes() == b"not a checkpoint"  # not this call's: it saved nothing


def refine_chain(**kw):
    # The compass gait at a fixed 30 deg on slopes N(0, 1.5 deg): a chain over 1 x 8 x 7 x 7 nodes.
    terrain = cgopt.StochasticTerrainParams(
        model="slope", slope_sd=np.radians(1.5), samples=4, history_nodes=1
    )
    walker = cgopt.CompassGaitOnStochasticTerrain(
        cgopt.ModelParams(), cgopt.ControlParams(), terrain, cgopt.ActionSet([np.radians(30.0)], [2.0])
    )
    spec = cgopt.stochastic_mesh(cgopt.MeshSpec([1, 8, 7, 7], [0, -0.75, -2.4, 0], [1, -0.2, -0.6, 2.8]), 1)
    return cgopt.refine_walker_chain(
        walker,
        cgopt.terrain_samples(terrain),
        spec,
        START,
        **{"rounds": 15, "growth": 0.05, "budget_nodes": 20000, **kw},
    )


def test_an_interrupted_chain_refinement_resumes_from_its_checkpoint_to_the_same_result(tmp_path):
    whole = refine_chain()
    path = tmp_path / "chain.partial"
    interrupt_once_saved(refine_chain, path)
    # Another refinement's checkpoint (of 15 rounds, given to one of 1) is named, not used, and
    # left as it was.
    other = tmp_path / "other.partial"
    shutil.copy(path, other)
    with pytest.warns(UserWarning, match="of another configuration"):
        refine_chain(rounds=1, checkpoint=other, checkpoint_interval=1e6)
    assert other.read_bytes() == path.read_bytes()
    said = []
    resumed = refine_chain(checkpoint=path, log=said.append)
    assert len(said) == 1 and said[0].startswith(f"refine: resuming from {path}: "), said
    assert not path.exists()
    np.testing.assert_array_equal(resumed.mesh.splits(), whole.mesh.splits())
    np.testing.assert_array_equal(resumed.analysis.m, whole.analysis.m)
    assert resumed.mfpt_start == whole.mfpt_start and resumed.stopped == whole.stopped
    assert [(r.nodes, r.rows_simulated, r.centre_steps, r.mfpt_start) for r in resumed.rounds] == [
        (r.nodes, r.rows_simulated, r.centre_steps, r.mfpt_start) for r in whole.rounds
    ]
