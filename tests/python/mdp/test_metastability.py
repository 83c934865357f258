"""Metastability: MFPT of chains with known answers, the stochastic MDP's rows, and the
predicted MFPT against Monte Carlo walks on fresh terrain (docs/metastability.md)."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

import cgopt
from cgopt import metastability as ms


def test_uniform_leak_chain_has_mfpt_one_over_p():
    # Every node falls with probability p: the time to fall is geometric, E = 1 / p exactly.
    p = 0.05
    rng = np.random.default_rng(3)
    M = rng.random((6, 6))
    Q = (1 - p) * M / M.sum(axis=1, keepdims=True)
    a = ms.analyse(sp.csr_matrix(Q))
    np.testing.assert_allclose(a.m, 1 / p, rtol=1e-12)
    assert a.spectrum.lambda2 == pytest.approx(1 - p, rel=1e-12)
    assert a.spectrum.mfpt == pytest.approx(1 / p, rel=1e-10)


def test_two_state_chain_matches_the_closed_form():
    Q = np.array([[0.5, 0.3], [0.2, 0.6]])
    m = ms.mfpt_per_state(sp.csr_matrix(Q))
    np.testing.assert_allclose(m, np.linalg.solve(np.eye(2) - Q, np.ones(2)), rtol=1e-14)
    # By hand: I - Q = [[0.5, -0.3], [-0.2, 0.4]], det 0.14, so m = (0.7, 0.7) / 0.14 = (5, 5).
    np.testing.assert_allclose(m, [5.0, 5.0], rtol=1e-14)
    s = ms.spectrum(sp.csr_matrix(Q))
    lam = 0.8  # trace 1.1, det 0.24: eigenvalues 0.8 and 0.3
    assert s.lambda2 == pytest.approx(lam, rel=1e-14)
    assert s.lambda3 == pytest.approx(0.3, rel=1e-12)
    # The quasi-stationary walker falls with probability 1 - lambda2 per step: qsd . m = 1/(1-lambda2).
    assert s.qsd @ m == pytest.approx(s.mfpt, rel=1e-12)
    assert s.mixing_time == pytest.approx(1 / math.log(0.8 / 0.3), rel=1e-12)


def test_eigen_and_linear_mfpt_agree_on_a_large_sparse_chain():
    # A ring walk with a leak that grows away from node 0, against the dense eigenvalues.
    n = 400
    leak = 1e-4 + 0.02 * (np.arange(n) / n) ** 2
    stay = 1 - leak
    rows = np.repeat(np.arange(n), 3)
    cols = np.stack([np.arange(n), (np.arange(n) + 1) % n, (np.arange(n) - 1) % n], axis=1).ravel()
    vals = (stay[:, None] * np.array([0.5, 0.25, 0.25])).ravel()
    Q = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    a = ms.analyse(Q)
    assert a.spectrum.qsd.min() >= 0 and a.spectrum.qsd.sum() == pytest.approx(1)
    assert a.spectrum.qsd @ a.m == pytest.approx(a.spectrum.mfpt, rel=1e-8)
    dense = np.linalg.eigvals(Q.toarray())
    assert a.spectrum.lambda2 == pytest.approx(np.max(dense.real), rel=1e-10)
    modulus = np.sort(np.abs(dense))[::-1]
    assert a.spectrum.lambda3 == pytest.approx(modulus[1], rel=1e-3)
    np.testing.assert_allclose(a.m, np.linalg.solve(np.eye(n) - Q.toarray(), np.ones(n)), rtol=1e-10)


def test_a_chain_that_never_falls_is_refused_unless_discounted():
    Q = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="never fall"):
        ms.mfpt_per_state(Q)
    np.testing.assert_allclose(ms.mfpt_per_state(Q, gamma=0.9), 10.0)
    with pytest.raises(ValueError, match="sums to"):
        ms.mfpt_per_state(sp.csr_matrix(np.array([[0.7, 0.6], [0.0, 0.0]])))


SMALL = cgopt.MeshSpec([1, 8, 7, 7], [0.0, -0.75, -2.4, 0.0], [1.0, -0.2, -0.6, 2.8])


@pytest.fixture(scope="module")
def step_height_mdp():
    terrain = cgopt.StochasticTerrainParams(model="step_height", height_sd=0.01, samples=6)
    actions = cgopt.ActionSet(np.radians([25, 30, 35]).tolist(), [2.0])
    st = cgopt.build_stochastic_transitions(
        cgopt.ModelParams(), cgopt.ControlParams(), terrain, SMALL, actions, threads=2
    )
    return terrain, actions, st, ms.stochastic_mdp(st)


def test_merged_rows_are_probability_distributions(step_height_mdp):
    terrain, actions, st, mdp = step_height_mdp
    assert st.samples.num_actions == 3 * 6
    np.testing.assert_allclose(st.sample_weight.sum(), 1.0, rtol=1e-14)
    total = np.asarray(mdp.P.sum(axis=1)).reshape(mdp.num_nodes, 3) + mdp.fall
    np.testing.assert_allclose(total, 1.0, atol=1e-12)
    # Duplicates merged: no row holds a successor twice, and rows mix several samples.
    P = mdp.P.tocsr()
    for r in range(0, P.shape[0], 37):
        cols = P.indices[P.indptr[r] : P.indptr[r + 1]]
        assert len(np.unique(cols)) == len(cols)
    assert np.diff(P.indptr).max() > 5


def test_zero_sd_recovers_the_deterministic_rows():
    terrain = cgopt.StochasticTerrainParams(model="step_height", height_sd=0.0, samples=3)
    actions = cgopt.ActionSet(np.radians([28, 32]).tolist(), [2.0])
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    st = cgopt.build_stochastic_transitions(model, control, terrain, SMALL, actions, threads=2)
    mdp = ms.stochastic_mdp(st)
    D = cgopt.build_transitions(
        model, control, cgopt.Terrain.flat(1.0), cgopt.stochastic_mesh(SMALL), actions, threads=2
    )
    for k in range(0, D.num_nodes, 5):
        for a in range(2):
            if D.successor[k, a, 0] < 0:
                assert mdp.fall[k, a] == pytest.approx(1.0)
                continue
            expect = np.zeros(D.num_nodes)
            w = D.weight[k, a].astype(np.float64)
            np.add.at(expect, D.successor[k, a], w / w.sum())
            np.testing.assert_allclose(mdp.P[k * 2 + a].toarray().ravel(), expect, atol=1e-12)
            assert mdp.distance[k, a] == pytest.approx(D.reward[k, a], rel=1e-12)


def test_mfpt_optimal_policy_walks_longer_than_the_distance_optimal(step_height_mdp):
    *_, mdp = step_height_mdp
    dist = ms.solve_policy(mdp, "distance", gamma=0.99)
    steps = ms.solve_policy(mdp, "steps", gamma=1 - 1e-9, initial=dist.policy)
    m_dist = ms.mfpt_per_state(ms.policy_chain(mdp, dist.policy), gamma=1 - 1e-9)
    m_steps = ms.mfpt_per_state(ms.policy_chain(mdp, steps.policy), gamma=1 - 1e-9)
    # Policy iteration's value is the MFPT of its policy, and it is optimal node by node.
    np.testing.assert_allclose(steps.value, m_steps, rtol=1e-8)
    assert np.all(m_steps >= m_dist * (1 - 1e-9))
    # No single action switch improves it (Bellman optimality).
    q = 1 + (mdp.P @ m_steps).reshape(mdp.num_nodes, mdp.num_actions) * (1 - 1e-9)
    assert np.all(q.max(axis=1) <= m_steps * (1 + 1e-8))


# A box around the PD + toe-off gait (alpha_des 30 deg, P = 2) on slopes N(0, 3 deg); leaving it is
# the chain's fall state, and the walks are told so (mesh_exit_is_fall).
BOX = cgopt.MeshSpec([1, 20, 18, 18], [0.0, -0.75, -1.7, -0.1], [1.0, -0.25, -0.5, 2.5])
GAIT = [-0.49159122, -1.0292783, 0.65155971]  # its flat-ground fixed point (limit_cycle.py)


def chain_and_walks(history_nodes, walks=1000):
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    action = cgopt.Action(math.radians(30), 2.0)
    terrain = cgopt.StochasticTerrainParams(
        model="slope", mean_slope=0.0, slope_sd=math.radians(3), samples=8, history_nodes=history_nodes
    )
    acts = cgopt.ActionSet([action.alpha_des], [action.impulse])
    st = cgopt.build_stochastic_transitions(model, control, terrain, BOX, acts, threads=2)
    mdp = ms.stochastic_mdp(st)
    a = ms.analyse(ms.policy_chain(mdp, np.zeros(mdp.num_nodes, dtype=int)))
    mesh = cgopt.Mesh(cgopt.stochastic_mesh(BOX, history_nodes))
    predicted = a.at(mesh, *GAIT, history=cgopt.history_coordinate(terrain, 0.0))
    params = cgopt.StochasticWalkParams(walks=walks, max_steps=100000, mesh_exit_is_fall=True, threads=2)
    runs = {}
    for reseat in (False, True):
        params.reseat = reseat
        w = cgopt.run_stochastic_walks(
            model, control, terrain, cgopt.MeshCoords(0, *GAIT), action, BOX, params=params
        )
        runs[reseat] = ms.summarise_walks(w)
    return predicted, runs[False], runs[True]


@pytest.mark.slow
def test_predicted_mfpt_matches_monte_carlo_on_fresh_terrain():
    # With the previous step's slope kept (history_nodes = 5) the chain is the walker's, up to the
    # mesh: its MFPT lies inside the Monte Carlo mean's 95 % interval (measured: 5.8 vs 5.8 +- 0.3).
    predicted, fresh, reseat = chain_and_walks(history_nodes=5)
    assert fresh.censored == 0 and 2 < fresh.mean < 1e4
    assert abs(predicted - fresh.mean) <= fresh.half_width
    # The walker carries the previous ground; reseating it on what a node assumes changes nothing.
    assert reseat.mean == fresh.mean


def test_three_d_chain_predicts_the_reseated_walker_not_the_fresh_one():
    # The 3-D state (history_nodes = 1) drops the previous slope: the chain then describes a walker put back
    # on the mean-slope ground after every step, which walks about three times longer than the
    # walker on fresh terrain (docs/metastability.md).
    predicted, fresh, reseat = chain_and_walks(history_nodes=1)
    assert reseat.mean > 2 * fresh.mean
    assert abs(predicted - reseat.mean) < abs(predicted - fresh.mean)


def test_a_stopped_stochastic_build_resumes_from_its_checkpoint_bit_identically(step_height_mdp, tmp_path):
    terrain, actions, reference, _ = step_height_mdp
    args = (cgopt.ModelParams(), cgopt.ControlParams(), terrain, SMALL, actions)
    path = tmp_path / "s.partial"
    with pytest.raises(ValueError, match="stopped"):
        cgopt.build_stochastic_transitions(
            *args,
            threads=1,
            checkpoint=path,
            checkpoint_interval=0.0,
            progress_interval=0.0,
            progress=lambda done, total: done < 0.4 * total,
        )
    assert path.exists()
    report = cgopt.BuildReport()
    st = cgopt.build_stochastic_transitions(*args, threads=2, checkpoint=path, report=report)
    assert 0 < report.resumed_nodes < st.samples.num_nodes
    assert report.resumed_nodes + report.built_nodes == st.samples.num_nodes
    for field in ("successor", "weight", "reward", "outcome"):
        np.testing.assert_array_equal(getattr(st.samples, field), getattr(reference.samples, field))
    assert not path.exists()


def test_walks_can_execute_the_policy_as_the_chain_does():
    # lookup = sampled_corner takes the action of a simplex corner drawn by its barycentric weight.
    # On ground with no noise a policy of one action walks exactly as the nearest-node lookup does;
    # a policy of two actions gives walks that are reproducible and independent of the threads.
    spec = cgopt.MeshSpec([1, 6, 5, 5], [0.0, -0.75, -1.7, -0.1], [1.0, -0.25, -0.5, 2.5])
    acts = cgopt.ActionSet([math.radians(28), math.radians(32)], [2.0])
    level = cgopt.StochasticTerrainParams(model="slope", mean_slope=0.0, slope_sd=0.0, samples=1)
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    n = cgopt.Mesh(cgopt.stochastic_mesh(spec, 1)).num_nodes
    start = cgopt.MeshCoords(0, *GAIT)

    def walks(policy, lookup, threads=2, terrain=level):
        params = cgopt.StochasticWalkParams(walks=20, max_steps=40, threads=threads)
        return cgopt.run_stochastic_walks(
            model,
            control,
            terrain,
            start,
            mesh=spec,
            actions=acts,
            policy=policy,
            params=params,
            lookup=lookup,
        )

    one = [1] * n
    for key, value in walks(one, "nearest").items():
        np.testing.assert_array_equal(walks(one, "sampled_corner")[key], value, err_msg=key)
    two = [k % 2 for k in range(n)]
    slopes = cgopt.StochasticTerrainParams(model="slope", mean_slope=0.0, slope_sd=math.radians(1), samples=4)
    a, b = walks(two, "sampled_corner", 1, slopes), walks(two, "sampled_corner", 2, slopes)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    with pytest.raises(ValueError, match="'nearest' or 'sampled_corner'"):
        walks(one, "barycentric")
