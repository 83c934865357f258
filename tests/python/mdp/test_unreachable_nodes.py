"""Mesh nodes no strike produces, and interpolation that takes them as no information
(cgopt/mdp/unreachable_nodes.hpp, issue 25): the nodes are exactly those a vanishing push already
sends airborne, a state a real strike leaves is never one, and dropping them renormalises only the
rows that lean on them."""

import math

import numpy as np
import pytest

import cgopt

MODEL = cgopt.ModelParams()
FLAT = cgopt.Terrain.flat()
SPEC = cgopt.MeshSpec([1, 8, 8, 8], [0.0, -0.75, -2.4, -0.1], [FLAT.period, -0.2, -0.6, 3.0])
ACTIONS = cgopt.ActionSet(np.radians([24.0, 30.0, 36.0]).tolist(), [2.0])


def points_of(spec):
    mesh = cgopt.Mesh(spec)
    return mesh.node_coords(np.arange(mesh.num_nodes, dtype=np.int64))


def test_unreachable_nodes_are_those_a_vanishing_push_sends_airborne():
    walker = cgopt.CompassGaitOnTerrain(MODEL, cgopt.ControlParams(), FLAT, ACTIONS)
    points = points_of(SPEC)
    unreachable = cgopt.unreachable_nodes(walker, points, threads=2)
    # The step's own toe-off test at a push of 1e-9 kg m/s, node by node.
    tiny = cgopt.CompassGaitOnTerrain(
        MODEL, cgopt.ControlParams(), FLAT, cgopt.ActionSet([math.radians(30)], [1e-9])
    )
    failure = np.array([tiny.step(p.tolist(), 0, 0.0).failure for p in points])
    airborne = cgopt.STEP_FAILURES.index("airborne")
    np.testing.assert_array_equal(unreachable, (failure == airborne) | (failure == cgopt.INVALID_NODE))
    assert 0.05 < unreachable.mean() < 0.5  # docs/results.md section 7: 15 % of the paper's mesh
    # Every state a real heel strike leaves is reachable.
    landed = [s for p in points[::7] for s in walker.step_all(p.tolist(), 0.0) if s.ok]
    assert len(landed) > 20 and all(walker.strike_produces(list(s.next)) for s in landed)
    with pytest.raises(ValueError, match=r"points must be \(n, 4\)"):
        cgopt.unreachable_nodes(walker, points[:, :3])


def test_the_test_is_the_strikes_not_the_toe_off_models():
    # Whether a strike left the node is physics: the same nodes under the simultaneous toe-off test;
    # with the push before the next strike a node's preimage depends on the push, so only the
    # invalid nodes are marked.
    points = points_of(SPEC)

    def marked(model):
        walker = cgopt.CompassGaitOnTerrain(model, cgopt.ControlParams(), FLAT, ACTIONS)
        return cgopt.unreachable_nodes(walker, points)

    default = marked(MODEL)
    np.testing.assert_array_equal(marked(cgopt.ModelParams(toe_off="simultaneous")), default)
    later = cgopt.ModelParams()
    later.toe_off_timing = "before_next_strike"
    invalid = np.array([_invalid(p) for p in points])
    np.testing.assert_array_equal(marked(later), invalid)
    assert invalid.sum() < default.sum()


def _invalid(x) -> bool:
    try:
        cgopt.WalkerState.from_mesh(MODEL, FLAT, *map(float, x))
    except ValueError:
        return True
    return False


def test_dropping_them_renormalises_only_the_rows_that_lean_on_them():
    walker = cgopt.CompassGaitOnTerrain(MODEL, cgopt.ControlParams(), FLAT, ACTIONS)
    unreachable = cgopt.unreachable_nodes(walker, points_of(SPEC))
    T = cgopt.build_transitions(MODEL, cgopt.ControlParams(), FLAT, SPEC, ACTIONS, threads=2)
    D, changed = cgopt.drop_unreachable_successors(T, unreachable)
    w0, w1 = np.asarray(T.weight, dtype=float), np.asarray(D.weight, dtype=float)
    succ = np.asarray(T.successor)
    landed = np.asarray(T.outcome) == 0
    leans = landed & np.any((w0 > 0) & unreachable[np.maximum(succ, 0)], axis=-1)
    keeps = leans & np.any((w0 > 0) & ~unreachable[np.maximum(succ, 0)], axis=-1)
    assert changed == keeps.sum() > 0
    np.testing.assert_array_equal(w1[~keeps], w0[~keeps])
    np.testing.assert_array_equal(np.asarray(D.successor), succ)
    np.testing.assert_array_equal(np.asarray(D.reward), np.asarray(T.reward))
    moved = w1[keeps]
    assert np.all(moved[unreachable[succ[keeps]]] == 0.0)
    np.testing.assert_allclose(moved.sum(axis=-1), 1.0, rtol=1e-6)
    # The kept corners keep their proportions.
    s = succ[keeps]
    ratio = np.where(
        ~unreachable[s] & (w0[keeps] > 0), moved / np.where(w0[keeps] > 0, w0[keeps], 1.0), np.nan
    )
    spread = np.nanmax(ratio, axis=-1) - np.nanmin(ratio, axis=-1)
    assert np.all(spread < 1e-5 * np.nanmax(ratio, axis=-1))
    with pytest.raises(ValueError, match="flags"):
        cgopt.drop_unreachable_successors(T, unreachable[:-1])


def test_the_refined_chain_can_take_them_as_no_information():
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(3), samples=4
    )
    walker = cgopt.CompassGaitOnStochasticTerrain(
        MODEL, cgopt.ControlParams(), terrain, cgopt.ActionSet([math.radians(30)], [2.0])
    )
    spec = cgopt.stochastic_mesh(
        cgopt.MeshSpec([1, 8, 7, 7], [0.0, -0.75, -1.7, -0.1], [1.0, -0.25, -0.5, 2.5]), 1
    )
    samples = cgopt.terrain_samples(terrain)
    start = [0.0, -0.4916, -1.0293, 0.6516]
    as_falls = cgopt.refine_walker_chain(walker, samples, spec, start, rounds=0)
    as_none = cgopt.refine_walker_chain(walker, samples, spec, start, rounds=0, unreachable="no_information")
    assert as_falls.rounds[-1].rows_renormalised == 0
    unreachable = cgopt.unreachable_nodes(walker, points_of(spec), terrain_value=samples[0].value)
    # On the ground of the strike that left each node (the ground behind it): not the sample's.
    assert unreachable.any() and np.array_equal(
        unreachable, cgopt.unreachable_nodes(walker, points_of(spec), terrain_value=samples[-1].value)
    )
    mine, n = cgopt.drop_unreachable_successors(as_falls.transitions.samples, unreachable)
    assert as_none.rounds[-1].rows_renormalised == n
    np.testing.assert_array_equal(np.asarray(as_none.transitions.samples.weight), np.asarray(mine.weight))
    with pytest.raises(ValueError, match="'fall' or 'no_information'"):
        cgopt.refine_walker_chain(walker, samples, spec, start, rounds=0, unreachable="ignore")
