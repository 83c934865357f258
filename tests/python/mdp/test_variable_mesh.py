"""The variable-resolution mesh and the refinements from Python (variable_mesh.hpp,
chain_refinement.hpp, mdp_refinement.hpp; docs/variable_mesh.md): the bindings reach the C++ tree
(depth 0 interpolates as the uniform Mesh, splits add shared corner nodes), and the refined chain
and MDP report what they stepped and what they re-weighted."""

import math

import numpy as np
import pytest

import cgopt
from cgopt import metastability as ms

SMALL = cgopt.MeshSpec([8, 4, 4, 4], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])


def wheel_samples(sd_deg=3.0, k=16):
    t = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=-math.radians(8.0), slope_sd=math.radians(sd_deg), samples=k
    )
    return cgopt.terrain_samples(t)


def test_depth_zero_interpolates_as_the_uniform_mesh():
    mesh, tree = cgopt.Mesh(SMALL), cgopt.VariableMesh(SMALL)
    assert tree.num_nodes == tree.num_uniform_nodes == SMALL.num_nodes
    rng = np.random.default_rng(1)
    for _ in range(300):
        x = [rng.uniform(-1.0, 8.0), rng.uniform(-0.9, -0.1), rng.uniform(-3.1, -0.3), rng.uniform(-0.2, 5.2)]
        a, b = mesh.interpolate(x), tree.interpolate(x)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a[0], b[0])
            np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(tree.node_points(), mesh.node_coords(np.arange(SMALL.num_nodes)))


def test_splits_add_corner_nodes_shared_with_neighbours():
    tree = cgopt.VariableMesh(cgopt.MeshSpec.line(5, 0.0, 4.0))
    assert tree.split(1) == [5]  # [1, 2] halved: node 5 at 1.5
    assert tree.node_points()[5, 0] == 1.5
    leaf = tree.locate([1.75])
    assert tree.box_depth(leaf) == 1
    assert tree.box_corners(leaf) == [5, 2]
    nodes, weights = tree.interpolate([1.75])
    assert nodes[0] == 5 and weights[0] == pytest.approx(0.5)
    assert tree.nearest_node([1.6]) == 5
    with pytest.raises(ValueError, match="not a leaf"):
        tree.split(1)
    plane = cgopt.VariableMesh(SMALL)
    first = plane.split(0, 0)
    assert len(first) == 8  # 2^(4-1) midpoints
    assert plane.num_leaves == plane.num_boxes - 1


def test_refined_chain_keeps_its_budget_and_steps_only_new_nodes():
    wheel = cgopt.RimlessWheel()
    samples = wheel_samples()
    start = wheel.fixed_point(math.radians(8.0))
    spec = cgopt.MeshSpec.line(41, 0.0, 4.0)
    uniform = cgopt.refine_walker_chain(wheel, samples, spec, [start], rounds=0)
    st = cgopt.build_walker_transitions(wheel, samples, spec)
    a = ms.analyse(ms.policy_chain(ms.stochastic_mdp(st), np.zeros(41, dtype=np.int32)), solver="iterative")
    nodes, weights = cgopt.Mesh(spec).interpolate([start, 0.0, 0.0, 0.0])
    assert uniform.mfpt_start == pytest.approx(float(np.dot(weights, a.m[nodes])), rel=1e-12)
    r = cgopt.refine_walker_chain(wheel, samples, spec, [start], budget_nodes=100)
    assert r.mesh.num_nodes == 100 and r.stopped == "budget"
    assert r.rounds[0].rows_simulated == 41 * 16
    for prev, cur in zip(r.rounds, r.rounds[1:]):
        assert cur.rows_simulated == (cur.nodes - prev.nodes) * 16
        assert cur.rows_reweighted == prev.nodes * 16
    assert len(r.analysis.m) == 100
    with pytest.raises(ValueError, match="allowed: mfpt, fall, mfpt_and_fall"):
        cgopt.refine_walker_chain(wheel, samples, spec, [start], criterion="nonsense")


def test_refined_mdp_solves_every_round_on_the_tree():
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    actions = cgopt.ActionSet(np.radians([25.0, 32.0, 40.0]).tolist(), [2.0])
    r = cgopt.refine_mdp(model, control, cgopt.Terrain.flat(), SMALL, actions, rounds=2, threads=2)
    assert r.mesh.num_nodes > SMALL.num_nodes
    assert len(r.solution.value) == r.mesh.num_nodes == r.transitions.num_nodes
    assert r.rounds[0].rows_simulated == SMALL.num_nodes * 3
    assert r.rounds[1].rows_simulated == (r.rounds[1].nodes - r.rounds[0].nodes) * 3
    assert r.rounds[0].marked >= r.rounds[0].splits > 0


def test_the_controllers_look_a_refined_policy_up_on_its_leaves():
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    actions = cgopt.ActionSet(np.radians([25.0, 32.0, 40.0]).tolist(), [2.0])
    sim = cgopt.StepSimulator(model, control, terrain)
    start = cgopt.WalkerState.from_mesh(model, terrain, 0.3, -0.4916, -1.0293, 0.6516)
    params = cgopt.TrialParams(duration=5)

    def trials(table):
        return [
            cgopt.run_trial(sim, start, cgopt.policy_controller(model, terrain, table, kind), params)
            for kind in ("policy_barycentric", "policy_nearest")
        ] + [cgopt.run_trial(sim, start, cgopt.value_lookahead_controller(sim, table), params)]

    def actions_taken(trial):
        return [(s.action.alpha_des, s.action.impulse) for s in trial.steps]

    # Without rounds the refined table is the uniform one: the same trials, step for step.
    r0 = cgopt.refine_mdp(model, control, terrain, SMALL, actions, rounds=0, threads=2)
    uniform = cgopt.PolicyTable(SMALL, actions, r0.solution.policy, r0.solution.value)
    tree0 = cgopt.PolicyTable(SMALL, actions, r0.solution.policy, r0.solution.value, refined=r0.mesh)
    for a, b in zip(trials(uniform), trials(tree0)):
        assert actions_taken(a) == actions_taken(b) and a.time == b.time and len(a.steps) > 1
    # Refined: at every node, the new ones included, the nearest-node policy is the node's own action.
    r = cgopt.refine_mdp(model, control, terrain, SMALL, actions, rounds=2, threads=2)
    table = cgopt.PolicyTable(SMALL, actions, r.solution.policy, r.solution.value, refined=r.mesh)
    assert table.num_nodes == r.mesh.num_nodes > SMALL.num_nodes
    taken = cgopt.policy_actions(table, r.mesh.node_points(), kind="policy_nearest")
    own = [actions.action(int(a)).alpha_des for a in r.solution.policy]
    np.testing.assert_array_equal(taken[:, 0], own)
    # The controller takes what policy_actions gives at the state's mesh coordinates.
    ctrl = cgopt.policy_controller(model, terrain, table, "policy_barycentric")
    for p in r.mesh.node_points()[SMALL.num_nodes :: 97]:
        s = cgopt.WalkerState.from_mesh(model, terrain, *p)
        m = s.to_mesh(model, terrain)
        expected = cgopt.policy_actions(table, np.array([[m.x1, m.x2, m.dtheta1, m.dtheta2]]))[0]
        assert (ctrl(s).alpha_des, ctrl(s).impulse) == tuple(expected)
    assert all(t.time > 0 for t in trials(table))
    # A table whose tree is of another mesh, or whose policy is of the uniform mesh, is refused.
    with pytest.raises(ValueError, match="refined mesh is of"):
        cgopt.PolicyTable(
            SMALL,
            actions,
            r.solution.policy,
            r.solution.value,
            refined=cgopt.VariableMesh(cgopt.MeshSpec([8, 4, 4, 5], SMALL.min, SMALL.max)),
        )
    with pytest.raises(ValueError, match="entries, the mesh"):
        cgopt.PolicyTable(SMALL, actions, r0.solution.policy, r0.solution.value, refined=r.mesh)


def test_the_policy_occupation_is_the_discounted_chain_from_the_starts():
    # On a uniform tree: nu = d0 + gamma P^T nu, d0 the starts' barycentric weights, solved densely.
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    actions = cgopt.ActionSet(np.radians([25.0, 32.0, 40.0]).tolist(), [2.0])
    r = cgopt.refine_mdp(model, control, cgopt.Terrain.flat(), SMALL, actions, rounds=0, threads=2)
    T, policy, gamma = r.transitions, np.asarray(r.solution.policy), 0.9
    starts = [[0.3, -0.4916, -1.0293, 0.6516], [1.1, -0.45, -1.2, 0.5]]
    nu = cgopt.policy_occupation(r.mesh, T, policy, gamma, starts)
    n = r.mesh.num_nodes
    P = np.zeros((n, n))
    succ, weight = np.asarray(T.successor).reshape(-1, 5), np.asarray(T.weight).reshape(-1, 5)
    for k in range(n):
        row = k * T.num_actions + policy[k]
        if succ[row, 0] >= 0:
            np.add.at(P[k], succ[row], weight[row])
    d0 = np.zeros(n)
    for x in starts:
        nodes, w = r.mesh.interpolate(x)
        np.add.at(d0, nodes, w)
    expected = np.linalg.solve(np.eye(n) - gamma * P.T, d0)
    np.testing.assert_allclose(nu, expected, rtol=1e-8, atol=1e-12)
    assert nu.sum() > d0.sum() == pytest.approx(len(starts))


def test_the_value_criterion_counts_a_landing_outside_the_mesh_as_a_fall():
    # X2m in [-0.30, -0.25]: from the start's leaf every action's step lands longer, outside the
    # mesh, where the MDP counts a fall worth 0; its centre's backup is then 0, as is the value
    # interpolated there, and nothing is marked. (Scored as the step's reward, the leaf was split.)
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    spec = cgopt.MeshSpec([8, 3, 4, 4], [0.0, -0.30, -3.0, -0.1], [7.0, -0.25, -0.4, 5.1])
    actions = cgopt.ActionSet(np.radians([22.0, 30.0, 38.0]).tolist(), [2.0])
    start = [0.3, -0.275, -1.0, 0.6]
    r = cgopt.refine_mdp(model, control, terrain, spec, actions, criterion="value", rounds=1, starts=[start])
    tree = cgopt.VariableMesh(spec)
    centre = tree.box_centre(tree.locate(start))
    nodes, w = tree.interpolate(centre)
    assert np.dot(w, np.asarray(r.solution.value)[nodes]) == 0.0
    sim = cgopt.StepSimulator(model, control, terrain)
    for alpha in actions.alpha_des:
        out, _ = sim.step(cgopt.WalkerState.from_mesh(model, terrain, *centre), alpha, 2.0)
        assert out.ok and out.distance > 0.3
        assert tree.locate(list(out.next.to_mesh(model, terrain).as_array())) == -1
    assert r.rounds[0].marked == 0 and r.stopped == "no marked box"


def test_the_value_criterion_refines_where_the_policy_goes_from_its_starts():
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    actions = cgopt.ActionSet(np.radians([25.0, 32.0, 40.0]).tolist(), [2.0])
    start = [0.3, -0.4916, -1.0293, 0.6516]
    r = cgopt.refine_mdp(
        model,
        control,
        cgopt.Terrain.flat(),
        SMALL,
        actions,
        criterion="value",
        rounds=2,
        threads=2,
        starts=[start],
    )
    assert r.mesh.num_nodes > SMALL.num_nodes and r.rounds[0].splits > 0
    assert r.rounds[0].rows_simulated == SMALL.num_nodes * 3
    # Only the leaves the chain reaches from the start are scored: far fewer centres than leaves,
    # and a centre is stepped once (the second round steps only new leaves' centres).
    assert 0 < r.rounds[0].centre_steps < 3 * r.rounds[0].leaves
    assert r.rounds[1].centre_steps < r.rounds[0].centre_steps + 3 * r.rounds[1].leaves
    with pytest.raises(ValueError, match="start inside the mesh"):
        cgopt.refine_mdp(model, control, cgopt.Terrain.flat(), SMALL, actions, criterion="value", rounds=1)
