"""The compass gait behind the walker interface (cgopt/simulation/compass_gait_walker.hpp): the generic
walker builders give the compass gait's own transitions bit for bit, a node's steps taken together
(step_all, the swing before the gate shared) are the steps taken one by one, and the walker's map
walked by run_walker_walks is the reseated Monte Carlo walker's (docs/rimless_wheel.md, "One
interface")."""

import math

import numpy as np
import pytest

import cgopt

MODEL, CONTROL = cgopt.ModelParams(), cgopt.ControlParams()
# A bumpy terrain, so X1m matters, and a mesh with nodes of every kind of row.
BUMPY = cgopt.Terrain.from_knots([0.0, 0.5, 1.0, 1.5], [0.0, 0.03, -0.02, 0.01], 2.0)
SPEC = cgopt.MeshSpec([8, 6, 4, 4], [0.0, -2.2, -3.0, -0.1], [2.0, -0.15, -0.4, 5.1])
ACTIONS = cgopt.ActionSet(np.radians([22.0, 30.0, 38.0]).tolist(), [0.0, 2.0])


def same_rows(a, b):
    assert a.num_nodes == b.num_nodes and a.num_actions == b.num_actions
    for field in ("successor", "weight", "reward", "outcome"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_the_walker_builder_gives_build_transitions_rows_bit_for_bit():
    walker = cgopt.CompassGaitOnTerrain(MODEL, CONTROL, BUMPY, ACTIONS)
    mine = cgopt.build_deterministic_walker_transitions(walker, SPEC, threads=2)
    theirs = cgopt.build_transitions(MODEL, CONTROL, BUMPY, SPEC, ACTIONS, threads=2)
    same_rows(mine, theirs)
    outcomes = set(np.unique(theirs.outcome).tolist())
    # Walked, left the mesh, invalid nodes and failed steps are all among the rows compared.
    assert {0, cgopt.LEFT_MESH, cgopt.INVALID_NODE} <= outcomes and len(outcomes) > 3
    # The same rows, filed under the walker chain's identity (its own cache entry).
    assert mine.identity != theirs.identity and walker.identity() in mine.identity


def test_the_stochastic_compass_gait_gives_build_stochastic_transitions_rows_bit_for_bit():
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(3), samples=4, history_nodes=3
    )
    spec = cgopt.MeshSpec([1, 6, 5, 5], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])
    walker = cgopt.CompassGaitOnStochasticTerrain(MODEL, CONTROL, terrain, ACTIONS)
    samples = cgopt.terrain_samples(terrain)
    mine = cgopt.build_walker_transitions(walker, samples, cgopt.stochastic_mesh(spec, 3), threads=2)
    theirs = cgopt.build_stochastic_transitions(MODEL, CONTROL, terrain, spec, ACTIONS, threads=2)
    same_rows(mine.samples, theirs.samples)
    assert mine.num_actions == theirs.num_actions == ACTIONS.size


def steps_key(steps):
    return [(s.ok, s.failure, tuple(s.next), s.distance, s.duration) for s in steps]


@pytest.mark.parametrize("x", [[0.25, -0.5, -1.5, 1.0], [1.1, -0.3, -1.0, 0.5], [0.6, -0.7, -2.5, 3.0]])
def test_a_nodes_steps_taken_together_are_its_steps_one_by_one(x):
    walker = cgopt.CompassGaitOnTerrain(MODEL, CONTROL, BUMPY, ACTIONS)
    together = walker.step_all(x, 0.0)
    assert steps_key(together) == steps_key([walker.step(x, a, 0.0) for a in range(ACTIONS.size)])
    # and each is StepSimulator's step from the node's state under that action
    sim = cgopt.StepSimulator(MODEL, CONTROL, BUMPY)
    s = cgopt.WalkerState.from_mesh(MODEL, BUMPY, *x)
    for a, step in enumerate(together):
        act = ACTIONS.action(a)
        o, _ = sim.step(s, act.alpha_des, act.impulse)
        assert step.ok == o.ok and step.distance == o.distance
        if o.ok:
            m = o.next.to_mesh(MODEL, BUMPY)
            assert tuple(step.next) == (m.x1, m.x2, m.dtheta1, m.dtheta2)
        else:
            assert walker.failure_name(step.failure) == o.failure


def test_a_state_no_step_starts_from_fails_every_action_by_name():
    walker = cgopt.CompassGaitOnTerrain(MODEL, CONTROL, BUMPY, ACTIONS)
    terrain = cgopt.StochasticTerrainParams(model="slope", slope_sd=math.radians(2), samples=3)
    stochastic = cgopt.CompassGaitOnStochasticTerrain(MODEL, CONTROL, terrain, ACTIONS)
    # Toes farther apart than two legs, and a state that is not a number: no step, no exception.
    for w in (walker, stochastic):
        for x in ([0.0, -2.5, -1.0, 1.0], [0.0, math.nan, -1.0, 1.0]):
            for s in w.step_all(x, 0.0) + [w.step(x, 0, 0.0)]:
                assert not s.ok and s.failure == cgopt.INVALID_NODE
                assert w.failure_name(s.failure) == "invalid_node"
    assert walker.failure_name(5) == "scuff" and walker.state_names == ["x1", "x2", "dtheta1", "dtheta2"]


def test_bad_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match="actions"):
        cgopt.CompassGaitOnTerrain(MODEL, CONTROL, BUMPY, cgopt.ActionSet([], [0.0]))
    long_legs = cgopt.ModelParams()
    long_legs.a = long_legs.b = 1.5
    with pytest.raises(ValueError, match="reach beyond the step ground"):
        cgopt.CompassGaitOnStochasticTerrain(long_legs, CONTROL, cgopt.StochasticTerrainParams(), ACTIONS)


def test_the_walkers_map_is_the_reseated_monte_carlo_walker():
    # run_walker_walks steps the walker's own map: the mesh state on the ground a node assumes, which
    # is what run_stochastic_walks' reseat mode puts the walker back on after every step. Same seeds,
    # same draws: the same walks.
    action = cgopt.Action(math.radians(30), 2.0)
    acts = cgopt.ActionSet([action.alpha_des], [action.impulse])
    gait = [-0.49159122, -1.0292783, 0.65155971]  # the flat-ground fixed point of this action
    for history_nodes in (1, 4):
        terrain = cgopt.StochasticTerrainParams(  # slopes N(-4 deg, 3 deg): the default mean, downhill
            model="slope", slope_sd=math.radians(3), samples=8, history_nodes=history_nodes, seed=7
        )
        walker = cgopt.CompassGaitOnStochasticTerrain(MODEL, CONTROL, terrain, acts)
        params = cgopt.StochasticWalkParams(walks=40, max_steps=200, threads=2)
        start_x1 = cgopt.history_coordinate(terrain, terrain.mean_slope)  # the walks start on the mean slope
        mine = cgopt.run_walker_walks(walker, terrain, [start_x1, *gait], params=params)
        params.reseat = True
        theirs = cgopt.run_stochastic_walks(
            MODEL, CONTROL, terrain, cgopt.MeshCoords(0, *gait), action, params=params
        )
        for key in ("steps_to_fall", "end"):
            np.testing.assert_array_equal(mine[key], theirs[key], err_msg=key)
        np.testing.assert_allclose(mine["distance"], theirs["distance"], rtol=1e-9)
        assert 1 < np.mean(mine["steps_to_fall"]) < 200  # walks that fall, and not at once


@pytest.mark.parametrize(
    "terrain",
    [cgopt.Terrain.flat(), cgopt.Terrain.from_knots([0.0, 0.5, 1.0, 1.5], [0.0, 0.01, -0.005, 0.004], 2.0)],
)
def test_the_generic_trial_walks_the_compass_gait_as_its_own_trial_does(terrain):
    # run_walker_trial steps the walker's map from mesh coordinates; run_trial passes the simulator's
    # own next state back in. They differ only by the round trip through the mesh coordinates.
    action = cgopt.Action(math.radians(30), 2.0)
    gait = [-0.49159122, -1.0292783, 0.65155971]
    params = cgopt.TrialParams()
    params.duration = 30.0
    own = cgopt.run_trial(
        cgopt.StepSimulator(MODEL, CONTROL, terrain),
        cgopt.WalkerState.from_mesh(MODEL, terrain, 0.0, *gait),
        action,
        params,
    )
    walker = cgopt.CompassGaitOnTerrain(
        MODEL, CONTROL, terrain, cgopt.ActionSet([action.alpha_des], [action.impulse])
    )
    generic = cgopt.run_walker_trial(walker, [0.0, *gait], action=0, params=params)
    assert not own.fell and not generic["fell"]
    assert generic["successful_steps"] == own.successful_steps > 40
    assert generic["total_distance"] == pytest.approx(own.distance, rel=1e-11)
    assert generic["time"] == pytest.approx(own.time, rel=1e-11)


def test_the_compass_gaits_stochastic_chain_refines_as_any_walkers_does():
    from cgopt import metastability as ms

    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(3), samples=4
    )
    acts = cgopt.ActionSet([math.radians(30)], [2.0])
    walker = cgopt.CompassGaitOnStochasticTerrain(MODEL, CONTROL, terrain, acts)
    box = cgopt.MeshSpec([1, 6, 5, 5], [0.0, -0.75, -1.7, -0.1], [1.0, -0.25, -0.5, 2.5])
    spec = cgopt.stochastic_mesh(box, 1)
    start = [0.0, -0.49159122, -1.0292783, 0.65155971]
    samples = cgopt.terrain_samples(terrain)
    # Without rounds: the MFPT of build_stochastic_transitions' chain, interpolated at the start.
    uniform = cgopt.refine_walker_chain(walker, samples, spec, start, rounds=0, threads=2)
    st = cgopt.build_stochastic_transitions(MODEL, CONTROL, terrain, box, acts, threads=2)
    a = ms.analyse(ms.policy_chain(ms.stochastic_mdp(st), np.zeros(spec.num_nodes, dtype=np.int32)))
    nodes, weights = cgopt.Mesh(spec).interpolate(start)
    assert uniform.mfpt_start == pytest.approx(float(np.dot(weights, a.m[nodes])), rel=1e-9)
    # Refined: every round steps only the nodes it added, K rows each.
    r = cgopt.refine_walker_chain(walker, samples, spec, start, budget_nodes=2 * spec.num_nodes, threads=2)
    assert spec.num_nodes < r.mesh.num_nodes <= 2 * spec.num_nodes  # a split in 3-D adds several nodes
    assert r.rounds[0].rows_simulated == spec.num_nodes * 4
    for prev, cur in zip(r.rounds, r.rounds[1:]):
        assert cur.rows_simulated == (cur.nodes - prev.nodes) * 4
    assert np.isfinite(r.mfpt_start) and r.mfpt_start > 1
