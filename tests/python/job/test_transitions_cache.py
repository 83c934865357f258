"""cgopt.obtain_transitions, the transitions cache that cg_solve's build stage and the studies share
(cpp/include/cgopt/job/transitions_cache.hpp): a file is used only when its identity matches and it
is intact, a build resumes from its checkpoint bit-identically, the cache is locked, and what a
stage that may not build says."""

import fcntl
import math

import numpy as np
import pytest

import cgopt

MODEL = cgopt.ModelParams()
CONTROL = cgopt.ControlParams(kp=100, kd=10)
TERRAIN = cgopt.Terrain.flat(period=7.0)
MESH = cgopt.MeshSpec([2, 6, 6, 6], cgopt.MeshSpec.paper().min, cgopt.MeshSpec.paper().max)
ACTIONS = cgopt.ActionSet([math.radians(a) for a in (20, 30, 40)], [2.0])


def obtain(cache, **kw):
    return cgopt.obtain_transitions(MODEL, CONTROL, TERRAIN, MESH, ACTIONS, cache=cache, **kw)


def same_rows(a, b):
    for name in ("successor", "weight", "reward", "outcome"):
        assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name))), name


@pytest.fixture(scope="module")
def reference():
    return cgopt.build_transitions(MODEL, CONTROL, TERRAIN, MESH, ACTIONS)


def test_a_build_is_cached_and_the_file_is_then_loaded(reference, tmp_path):
    cache = tmp_path / "t.trn"
    lines = []
    T, info = obtain(cache, log=lines.append)
    same_rows(T, reference)
    assert info["source"] == "built" and info["built_nodes"] == MESH.num_nodes
    assert info["cache"] == str(cache) and cache.exists()
    assert not (tmp_path / "t.trn.partial").exists()  # the checkpoint goes once the file is written
    again, info = obtain(cache, log=lines.append)
    same_rows(again, reference)
    assert info["source"] == "cache" and "load_seconds" in info
    assert f"transitions: loaded {cache}" in lines


def test_without_a_cache_it_builds_and_writes_nothing(reference, tmp_path):
    T, info = obtain(None)
    same_rows(T, reference)
    assert info["source"] == "built" and "cache" not in info


def test_a_damaged_or_foreign_file_is_rebuilt_never_used(reference, tmp_path):
    cache = tmp_path / "t.trn"
    obtain(cache)
    cache.write_bytes(cache.read_bytes()[:1000])
    lines = []
    T, info = obtain(cache, log=lines.append)
    same_rows(T, reference)
    assert info["source"] == "built" and "cache_rejected" in info
    assert any("cache not used" in line and "rebuilding" in line for line in lines)
    # A file of another configuration at this path: its identity does not match.
    other = cgopt.ControlParams(kp=50, kd=10)
    cgopt.obtain_transitions(MODEL, other, TERRAIN, MESH, ACTIONS, cache=cache)
    T, info = obtain(cache)
    same_rows(T, reference)
    assert info["source"] == "built" and "identity" in info["cache_rejected"]


def test_an_interrupted_build_resumes_from_its_checkpoint_bit_identically(reference, tmp_path):
    cache = tmp_path / "t.trn"
    partial = tmp_path / "t.trn.partial"
    # Stopped by its progress callback after the first chunk: the checkpoint keeps what was built.
    with pytest.raises(ValueError):
        cgopt.build_transitions(
            MODEL,
            CONTROL,
            TERRAIN,
            MESH,
            ACTIONS,
            checkpoint=partial,
            checkpoint_interval=0.0,
            progress_interval=0.0,
            progress=lambda done, total: done == 0,
        )
    assert partial.exists()
    T, info = obtain(cache, checkpoint_interval=0.0)
    same_rows(T, reference)
    assert info["source"] == "resumed" and info["resumed_nodes"] > 0
    assert info["resumed_nodes"] + info["built_nodes"] == MESH.num_nodes
    assert not partial.exists() and cache.exists()


def test_a_stage_that_may_not_build_says_what_is_missing(tmp_path):
    cache = tmp_path / "t.trn"
    with pytest.raises(RuntimeError, match="no transitions cache at"):
        obtain(cache, may_build=False)
    with pytest.raises(RuntimeError, match="there is no cache"):
        obtain(None, may_build=False)
    cache.write_bytes(b"not a transitions file")
    with pytest.raises(RuntimeError, match="cannot be used"):
        obtain(cache, may_build=False)
    assert cache.read_bytes() == b"not a transitions file"  # refused, not replaced


def test_a_cache_another_holder_locks_is_refused_untouched(tmp_path):
    cache = tmp_path / "t.trn"
    with open(str(cache) + ".lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(cgopt.LockHeld, match="the transitions cache"):
            obtain(cache)
    assert not cache.exists() and not (tmp_path / "t.trn.partial").exists()
    obtain(cache)  # released: the build goes ahead


def test_a_log_callback_that_raises_stops_with_its_error(tmp_path):
    def log(line):
        raise KeyError("from the log")

    with pytest.raises(KeyError, match="from the log"):
        obtain(tmp_path / "t.trn", log=log)
