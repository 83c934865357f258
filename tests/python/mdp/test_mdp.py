"""The step-to-step MDP from Python: transitions on a small mesh, files, value iteration, policies."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cgopt

SMALL = cgopt.MeshSpec([28, 8, 8, 8], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])


def actions(n=7):
    return cgopt.ActionSet(np.radians(np.linspace(25, 40, n)).tolist(), [2.0])


@pytest.fixture(scope="module")
def flat_problem():
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    acts = actions()
    T = cgopt.build_transitions(model, control, terrain, SMALL, acts, threads=2)
    return model, control, terrain, acts, T


def test_transitions_have_valid_rows(flat_problem):
    *_, T = flat_problem
    assert T.num_rows == SMALL.num_nodes * 7
    ok = T.outcome == 0
    falls = T.successor[..., 0] == -1
    assert np.all(falls == ~ok)  # a row falls exactly when its step failed or left the mesh
    w = T.weight[ok]
    assert np.all(w >= 0) and np.allclose(w.sum(axis=-1), 1.0, atol=1e-6)
    assert np.all(T.reward[ok] > 0) and np.all(T.reward[~ok] == 0)
    assert np.all((T.successor[ok] >= 0) & (T.successor[ok] < SMALL.num_nodes))
    assert ok.any() and (~ok).any()
    with pytest.raises(ValueError):
        T.reward[0, 0] = 1.0  # the views are read-only


@pytest.mark.slow
def test_transitions_are_identical_for_one_and_two_threads(flat_problem):
    model, control, terrain, acts, T2 = flat_problem
    T1 = cgopt.build_transitions(model, control, terrain, SMALL, acts, threads=1)
    for name in ("successor", "weight", "reward", "outcome"):
        np.testing.assert_array_equal(getattr(T1, name), getattr(T2, name))


def test_flat_ground_policy_walks(flat_problem):
    model, control, terrain, acts, T = flat_problem
    sol = cgopt.value_iteration(T, cgopt.SolverParams(gamma=0.99, tol=1e-8))
    assert sol.converged and sol.residuals[-1] <= 1e-8
    walking = cgopt.walking_set(T, sol.policy)
    assert walking.sum() > 0
    rows = sol.policy[walking]
    assert np.all(T.reward[np.flatnonzero(walking), rows] > 0.1)  # every walking node steps forward
    assert np.all(sol.value[walking] > 0)
    # Strictly (all successors), interpolation leaks weight onto falling nodes.
    assert cgopt.walking_set(T, sol.policy, "all_successors").sum() <= walking.sum()


def test_solver_methods_agree(flat_problem):
    *_, T = flat_problem
    sols = {
        m: cgopt.value_iteration(T, cgopt.SolverParams(method=m, tol=1e-9))
        for m in cgopt.SolverMethod.names()
        if m != cgopt.SolverMethod.petsc
    }
    for m in ("gauss_seidel", "modified_pi"):
        np.testing.assert_allclose(sols[m].value, sols["jacobi"].value, atol=1e-6)
    assert sols["modified_pi"].iterations < sols["jacobi"].iterations
    assert sols["modified_pi"].converged  # then no evaluation follows the last greedy sweep
    assert sols["modified_pi"].evaluation_steps == 20 * (sols["modified_pi"].iterations - 1)
    assert sols["jacobi"].evaluation_steps == 0


def test_the_module_refuses_the_petsc_method_by_name(flat_problem):
    *_, T = flat_problem
    with pytest.raises(ValueError, match="cg_solve built with PETSc"):
        cgopt.value_iteration(T, cgopt.SolverParams(method="petsc"))


def test_transitions_file_round_trip_and_refusals(flat_problem, tmp_path):
    model, control, terrain, acts, T = flat_problem
    ident = cgopt.transitions_identity(model, control, terrain, cgopt.SimulatorParams(), SMALL, acts)
    assert T.identity == ident
    path = tmp_path / "t.trn"
    T.save(str(path))
    U = cgopt.Transitions.load(str(path), ident)
    np.testing.assert_array_equal(U.successor, T.successor)
    np.testing.assert_array_equal(U.reward, T.reward)
    other = cgopt.transitions_identity(
        cgopt.ModelParams(m=3.0), control, terrain, cgopt.SimulatorParams(), SMALL, acts
    )
    with pytest.raises(cgopt.TransitionsFileError, match="different configuration"):
        cgopt.Transitions.load(str(path), other)
    data = path.read_bytes()
    (tmp_path / "short.trn").write_bytes(data[: len(data) // 2])
    with pytest.raises(cgopt.TransitionsFileError, match="truncated"):
        cgopt.Transitions.load(str(tmp_path / "short.trn"))
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x40
    (tmp_path / "bad.trn").write_bytes(bytes(flipped))
    with pytest.raises(cgopt.TransitionsFileError, match="checksum"):
        cgopt.Transitions.load(str(tmp_path / "bad.trn"))
    assert not (tmp_path / "t.trn.tmp").exists()


def test_paper_impulse_grid_of_21_values_works():
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    tiny = cgopt.MeshSpec([7, 4, 4, 4], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])
    acts = cgopt.ActionSet([math.radians(30), math.radians(35)], np.linspace(0, 2, 21).tolist())
    T = cgopt.build_transitions(model, control, terrain, tiny, acts)
    assert T.num_actions == 42
    assert acts.action(41).impulse == 2.0 and acts.action(1).alpha_des == pytest.approx(math.radians(35))
    # The toe-off matters: rows with different impulses differ.
    assert not np.array_equal(T.reward[:, :2], T.reward[:, -2:])


def test_mesh_period_must_match_the_terrain():
    with pytest.raises(ValueError, match="terrain period"):
        cgopt.build_transitions(
            cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat(period=5.0), SMALL, actions()
        )


def test_progress_can_stop_a_build():
    calls = []

    def progress(done, total):
        calls.append((done, total))
        return False

    big = cgopt.MeshSpec([140, 15, 14, 14], SMALL.min, SMALL.max)
    with pytest.raises(ValueError, match="stopped"):
        cgopt.build_transitions(
            cgopt.ModelParams(),
            cgopt.ControlParams(),
            cgopt.Terrain.flat(),
            big,
            actions(),
            progress=progress,
        )
    assert calls and calls[0][1] == big.num_nodes * 7


def test_progress_exceptions_propagate():
    def progress(done, total):
        raise RuntimeError("boom")

    big = cgopt.MeshSpec([140, 15, 14, 14], SMALL.min, SMALL.max)
    with pytest.raises(RuntimeError, match="boom"):
        cgopt.build_transitions(
            cgopt.ModelParams(),
            cgopt.ControlParams(),
            cgopt.Terrain.flat(),
            big,
            actions(),
            progress=progress,
        )


@pytest.mark.parametrize("kind", ["policy_barycentric", "value_lookahead"])
def test_policy_controllers_walk_on_flat_ground(flat_problem, kind):
    # (The nearest-node policy needs a finer mesh than this 8-node-per-velocity one.)
    model, control, terrain, acts, T = flat_problem
    sol = cgopt.value_iteration(T, cgopt.SolverParams())
    table = cgopt.PolicyTable(SMALL, acts, sol.policy, sol.value, 0.99)
    sim = cgopt.StepSimulator(model, control, terrain)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    if kind == "value_lookahead":
        ctl = cgopt.value_lookahead_controller(sim, table)
    else:
        ctl = cgopt.policy_controller(model, terrain, table, kind)
    assert ctl.name == kind
    trial = cgopt.run_trial(sim, s0, ctl, cgopt.TrialParams(duration=20.0))
    assert not trial.fell, trial.failure
    assert trial.distance > 10.0


@settings(max_examples=200, deadline=None)
@given(x=st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4), wraps=st.integers(-3, 3))
def test_barycentric_weights_property_based(x, wraps):
    mesh = cgopt.Mesh(SMALL)
    lo, hi = np.array(SMALL.min), np.array(SMALL.max)
    p = lo + np.array(x) * (hi - lo)
    p[0] = min(p[0], 6.999)  # X1m in [0, period)
    out = mesh.interpolate(p.tolist())
    assert out is not None
    nodes, w = out
    assert np.all(w >= -1e-15) and abs(w.sum() - 1.0) < 1e-12
    coords = mesh.node_coords(nodes.astype(np.int64))
    # affine exactness in the non-periodic coordinates, and X1m up to the wrap
    np.testing.assert_allclose(w @ coords[:, 1:], p[1:], atol=1e-12)
    shifted = p.copy()
    shifted[0] += wraps * SMALL.period
    nodes2, w2 = mesh.interpolate(shifted.tolist())

    def weight_per_node(ns, ws):  # vertices of (near-)zero weight may differ by rounding
        out = {}
        for n, v in zip(ns.tolist(), ws.tolist()):
            out[n] = out.get(n, 0.0) + v
        return {n: v for n, v in out.items() if v > 1e-9}

    a, b = weight_per_node(nodes, w), weight_per_node(nodes2, w2)
    assert a.keys() == b.keys() and all(abs(a[n] - b[n]) < 1e-9 for n in a)
    # outside a non-periodic range: the fall state, never clamped
    for d in (1, 2, 3):
        q = p.copy()
        q[d] = hi[d] + 1e-9
        assert mesh.interpolate(q.tolist()) is None
