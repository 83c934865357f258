"""Cost of transport as the objective ([control] objective = cost_of_transport, docs/actuation.md):
a row's reward is its distance less work_weight x its positive work per weight, the rows are the
distance objective's otherwise; the policy ledger splits a policy's value into its discounted
distance and work; work-charging policies trade distance for work monotonically, and cg_solve's
prediction of a trial's cost of transport is what the trial measures."""

import json
import math

import numpy as np
import pytest

import cgopt

MODEL = cgopt.ModelParams()
WEIGHT = MODEL.total_mass * MODEL.g
FLAT = cgopt.Terrain.flat()
# Flat ground: X1m does not matter (one node); pushes of 0 to 2 kg m/s, so the work can be saved.
SPEC = cgopt.MeshSpec([1, 8, 8, 8], [0.0, -0.75, -2.4, -0.1], [FLAT.period, -0.2, -0.6, 3.0])
ACTIONS = cgopt.ActionSet(np.radians([20.0, 26.0, 32.0, 38.0]).tolist(), [0.0, 1.0, 2.0])


def charging(work_weight):
    c = cgopt.ControlParams()
    c.objective = "cost_of_transport"
    c.work_weight = work_weight
    return c


@pytest.fixture(scope="module")
def plain_rows():
    return cgopt.build_transitions(MODEL, cgopt.ControlParams(), FLAT, SPEC, ACTIONS, threads=2)


def test_the_objective_changes_the_rewards_only_by_the_ledgers_work(plain_rows):
    charged = cgopt.build_transitions(MODEL, charging(2.0), FLAT, SPEC, ACTIONS, threads=2)
    for field in ("successor", "weight", "outcome"):
        np.testing.assert_array_equal(getattr(charged, field), getattr(plain_rows, field), err_msg=field)
    walked = plain_rows.outcome == 0
    work = (plain_rows.reward - charged.reward)[walked] * WEIGHT / 2.0
    assert work.min() >= -1e-12 and work.max() > 1.0  # a push of 2 kg m/s does about 0.4 J
    # The default objective leaves the identity as it was; the charged one names itself.
    assert "objective" not in plain_rows.identity
    assert "objective=cost_of_transport work_weight=2" in charged.identity
    # Each row's work is the energy ledger's of the same step: toe-off work plus positive hip work.
    sim = cgopt.StepSimulator(MODEL, cgopt.ControlParams(), FLAT)
    sim.measure_hip_work = True
    mesh = cgopt.Mesh(SPEC)
    nodes, actions = np.nonzero(walked)
    for k, a in list(zip(nodes, actions))[:: max(1, len(nodes) // 6)]:
        x = mesh.node_coords(np.array([k]))[0]
        action = ACTIONS.action(int(a))
        outcome = sim.step(cgopt.WalkerState.from_mesh(MODEL, FLAT, *x), action.alpha_des, action.impulse)[0]
        e = cgopt.step_energy(MODEL, FLAT, outcome, action.impulse)
        row_work = (plain_rows.reward[k, a] - charged.reward[k, a]) * WEIGHT / 2.0
        assert row_work == pytest.approx(e.toe_off_work + e.hip_positive_work, rel=1e-9, abs=1e-12)


def test_on_a_refined_mesh_the_ledger_splits_the_value_node_by_node():
    solver = cgopt.SolverParams(gamma=0.95, tol=1e-11)
    walker = cgopt.CompassGaitOnTerrain(MODEL, cgopt.control_measuring_work(charging(0.0)), FLAT, ACTIONS)
    r = cgopt.refine_mdp(
        MODEL, charging(1.0), FLAT, SPEC, ACTIONS, solver=solver, criterion="policy", rounds=2, threads=2
    )
    assert r.mesh.num_nodes > SPEC.num_nodes
    ledger = cgopt.policy_ledger(walker, r.mesh, r.transitions, r.solution.policy, solver.gamma, 1e-12, 2)
    assert ledger.distance.shape == (r.mesh.num_nodes,) and ledger.work.max() > 0
    np.testing.assert_allclose(r.solution.value, ledger.distance - ledger.work / WEIGHT, atol=1e-8)


def test_the_ledger_splits_the_value_and_charging_work_trades_distance_for_it():
    solver = cgopt.SolverParams(gamma=0.95, tol=1e-11)
    walker = cgopt.CompassGaitOnTerrain(MODEL, cgopt.control_measuring_work(charging(0.0)), FLAT, ACTIONS)
    fronts = []
    for lam in (0.0, 1.0, 4.0):
        T = cgopt.build_transitions(MODEL, charging(lam), FLAT, SPEC, ACTIONS, threads=2)
        sol = cgopt.value_iteration(T, solver)
        ledger = cgopt.policy_ledger(walker, SPEC, T, sol.policy, solver.gamma, tol=1e-12, threads=2)
        # The value is the discounted distance less the charged discounted work, node by node.
        np.testing.assert_allclose(sol.value, ledger.distance - lam * ledger.work / WEIGHT, atol=1e-8)
        # From one node: the same numbers wherever its chain reaches, from fewer steps.
        best = int(np.argmax(sol.value))
        part = cgopt.policy_ledger(walker, SPEC, T, sol.policy, solver.gamma, 1e-12, 2, from_nodes=[best])
        reached = part.distance != 0
        assert reached[best] and part.stepped_nodes < ledger.stepped_nodes
        np.testing.assert_allclose(part.distance[reached], ledger.distance[reached], atol=1e-9)
        np.testing.assert_allclose(part.work[reached], ledger.work[reached], atol=1e-9)
        fronts.append((ledger.distance, ledger.work))
    # Optimal policies at every node: a larger work_weight never buys more work, nor more distance
    # (exchange argument; to the solver's tolerance), and here it buys strictly less work somewhere.
    for (d0, w0), (d1, w1) in zip(fronts, fronts[1:]):
        assert np.all(w1 <= w0 + 1e-6) and np.all(d1 <= d0 + 1e-6)
        assert np.any(w1 < w0 - 1e-3)


def test_the_objective_is_refused_where_it_means_nothing():
    bad = {
        "[control]\nwork_weight = 1\n": "work_weight applies only to objective = cost_of_transport",
        "[model]\nwalker = rimless_wheel\n[terrain]\ntype = slope\n[control]\nobjective = cost_of_transport\n": (
            "rimless wheel does no actuator work"
        ),
    }
    for text, message in bad.items():
        with pytest.raises(cgopt.ConfigError, match=message):
            cgopt.Config.parse(text, "<test>")


def test_the_value_lookahead_scores_a_step_by_the_objectives_reward(plain_rows):
    # Under a heavy work weight the lookahead takes, at each state, the action whose charged reward
    # plus discounted value of its landing is largest, recomputed here from the ledger of each step.
    lam, gamma = 8.0, 0.95
    T = cgopt.build_transitions(MODEL, charging(lam), FLAT, SPEC, ACTIONS, threads=2)
    sol = cgopt.value_iteration(T, cgopt.SolverParams(gamma=gamma, tol=1e-11))
    table = cgopt.PolicyTable(SPEC, ACTIONS, sol.policy, sol.value, gamma)
    mesh = cgopt.Mesh(SPEC)
    charged = cgopt.value_lookahead_controller(cgopt.StepSimulator(MODEL, charging(lam), FLAT), table)
    plain = cgopt.value_lookahead_controller(cgopt.StepSimulator(MODEL, cgopt.ControlParams(), FLAT), table)
    sim = cgopt.StepSimulator(MODEL, cgopt.ControlParams(), FLAT)
    sim.measure_hip_work = True
    differ = 0
    for x in ([0.0, -0.49, -1.03, 0.65], [0.0, -0.45, -1.2, 0.4], [0.0, -0.55, -0.9, 0.9]):
        s = cgopt.WalkerState.from_mesh(MODEL, FLAT, *x)
        scores = []
        for a in range(ACTIONS.size):
            action = ACTIONS.action(a)
            o = sim.step(s, action.alpha_des, action.impulse)[0]
            if not o.ok:
                scores.append(0.0)
                continue
            e = cgopt.step_energy(MODEL, FLAT, o, action.impulse)
            landing = mesh.interpolate(o.next.to_mesh(MODEL, FLAT).as_array().tolist())
            v = 0.0 if landing is None else float(np.dot(landing[1], sol.value[landing[0]]))
            scores.append(o.distance - lam * (e.toe_off_work + e.hip_positive_work) / WEIGHT + gamma * v)
        want = ACTIONS.action(int(np.argmax(scores)))
        got = charged(s)
        assert (got.alpha_des, got.impulse) == (want.alpha_des, want.impulse)
        differ += (plain(s).alpha_des, plain(s).impulse) != (got.alpha_des, got.impulse)
    assert differ > 0  # scoring by distance alone would choose otherwise somewhere


def test_cg_solves_predicted_cost_of_transport_is_the_trials(tmp_path):
    # The work-charging policy on flat ground, walked 30 s from its best node: the chain's discounted
    # work per weight and distance is the cost of transport the trial measures (5 % target; measured
    # 0.2 %). Under objective = distance the prediction is written too.
    text = """
[terrain]
type = flat
period = 1
[mesh]
x1_count = 1
[actions]
alpha_min_deg = 15
alpha_max_deg = 45
alpha_count = 11
impulse_min = 0
impulse_max = 2
impulse_count = 5
[control]
objective = cost_of_transport
work_weight = 1
[trial]
duration = 30
controller = policy_barycentric
start = best_node
"""
    summary = json.loads(cgopt.run_config(cgopt.Config.parse(text, "<test>"), str(tmp_path), threads=2))
    trial, predicted = summary["trial"], summary["prediction"]
    assert not trial["fell"] and trial["steps"] > 20
    assert trial["cost_of_transport"] == pytest.approx(predicted["cost_of_transport"], rel=0.05)
    assert 0.0 < trial["cost_of_transport"] < 0.1 and math.isfinite(predicted["discounted_distance"])


def test_the_stochastic_chain_charges_the_same_work():
    # On random slopes each (node, sample) row is charged its own step's work: the rows are the
    # distance objective's, the rewards less work_weight x work / weight, work >= 0.
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(1), samples=3
    )
    spec = cgopt.MeshSpec([1, 5, 4, 4], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])
    plain = cgopt.build_stochastic_transitions(
        MODEL, cgopt.ControlParams(), terrain, spec, ACTIONS, threads=2
    )
    charged = cgopt.build_stochastic_transitions(MODEL, charging(3.0), terrain, spec, ACTIONS, threads=2)
    a, b = plain.samples, charged.samples
    for field in ("successor", "weight", "outcome"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    work = (a.reward - b.reward)[a.outcome == 0] * WEIGHT / 3.0
    assert work.min() >= -1e-12 and work.max() > 1.0
    assert "objective=cost_of_transport" in b.identity and "objective" not in a.identity


def test_walks_on_random_ground_count_each_steps_work():
    # With slope SD 0 a walk is the trial on level ground: the same steps, so the same positive work
    # (the energy ledger's toe-off and positive hip work), and the walks' pooled cost of transport.
    x0 = [0.0, -0.4916, -1.0293, 0.6516]
    level = cgopt.StochasticTerrainParams(model="slope", mean_slope=0.0, slope_sd=0.0, samples=1)
    action = cgopt.Action(math.radians(30), 2.0)
    walks = cgopt.run_stochastic_walks(
        MODEL,
        cgopt.ControlParams(),
        level,
        cgopt.MeshCoords(*x0),
        action=action,
        params=cgopt.StochasticWalkParams(walks=3, max_steps=5),
    )
    sim = cgopt.StepSimulator(MODEL, cgopt.ControlParams(), cgopt.Terrain.flat(7.0))
    trial = cgopt.run_trial(
        sim,
        cgopt.WalkerState.from_mesh(MODEL, cgopt.Terrain.flat(7.0), *x0),
        action,
        cgopt.TrialParams(duration=100.0, max_steps=5),
    )
    steps = trial.steps[:5]
    work = sum(st.energy.toe_off_work + st.energy.hip_positive_work for st in steps)
    np.testing.assert_allclose(walks["positive_work"], work, rtol=1e-9)
    np.testing.assert_allclose(walks["distance"], sum(st.outcome.distance for st in steps), rtol=1e-9)
    pooled = cgopt.metastability.summarise_walks(walks)
    assert pooled.cost_of_transport(MODEL) == pytest.approx(work / (WEIGHT * walks["distance"][0]), rel=1e-12)
    with pytest.raises(ValueError, match="weight must be finite and > 0"):
        cgopt.metastability._core.summarise_walks(walks, skip=0).cost_of_transport(0.0)
    # Walks recorded without their work count none.
    del walks["positive_work"]
    assert cgopt.metastability.summarise_walks(walks).positive_work == 0.0


def test_the_stochastic_ledger_splits_the_value_and_sums_to_the_fall():
    # On random slopes, per node: the work-charging policy's value is its discounted distance less
    # the charged discounted work, each from the walker's own steps averaged over the samples; at
    # gamma = 1 the sums run to the fall, (I - Q) v = r.
    lam, gamma = 1.0, 0.95
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(2), samples=4
    )
    spec = cgopt.MeshSpec([1, 8, 7, 7], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])
    st = cgopt.build_stochastic_transitions(MODEL, charging(lam), terrain, spec, ACTIONS, threads=2)
    mdp = cgopt.metastability.stochastic_mdp(st)
    best = cgopt.metastability.solve_policy(mdp, "distance", gamma)
    walker = cgopt.CompassGaitOnStochasticTerrain(
        MODEL, cgopt.control_measuring_work(charging(lam)), terrain, ACTIONS
    )
    mesh = cgopt.stochastic_mesh(spec, 1)
    ledger = cgopt.stochastic_policy_ledger(walker, mesh, st, mdp, best.policy, gamma, threads=2)
    np.testing.assert_allclose(best.value, ledger.distance - lam * ledger.work / WEIGHT, atol=1e-10)
    assert ledger.work.max() > 1.0 and ledger.stepped_nodes > mdp.num_nodes
    Q = cgopt.metastability.policy_chain(mdp, best.policy)
    whole = cgopt.stochastic_policy_ledger(walker, mesh, st, mdp, best.policy, threads=2)
    step_work = ledger.work - gamma * (Q @ ledger.work)  # each node's own expected step work
    np.testing.assert_allclose(
        whole.work, cgopt.metastability.chain_values(Q, step_work), rtol=1e-8, atol=1e-8
    )
    assert np.all(whole.distance >= ledger.distance - 1e-12)
    np.testing.assert_array_equal(
        cgopt.metastability.chain_values(Q, np.ones(mdp.num_nodes)), cgopt.metastability.mfpt_per_state(Q)
    )
