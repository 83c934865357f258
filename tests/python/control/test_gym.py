"""cgopt.gym: the footstep environment against Gymnasium's checker, seeding, vector envs, and
run_trial (the optimal policy through the environment is the same trial, to the bit)."""

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import cgopt  # noqa: E402
from cgopt.gym import ENV_ID, GAIT_START, CompassGaitFootstepEnv  # noqa: E402
from cgopt.gym.baselines import controller_policy, random_policy, run_episode, table_policy  # noqa: E402
from conftest import run_with_address_space_cap  # noqa: E402

SMALL = cgopt.MeshSpec([28, 8, 8, 8], [0.0, -0.85, -3.0, -0.1], [7.0, -0.15, -0.4, 5.1])


def check(env):
    with warnings.catch_warnings():
        # Natural units: unbounded velocities, an action Box in radians and kg m/s.
        warnings.filterwarnings("ignore", message=".*infinity.*")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(env.unwrapped)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"impulse": 2.0},
        {"actions": (np.radians([20.0, 28.0, 36.0]).tolist(), [1.0, 2.0])},
        {"terrain": "rough", "terrain_window": 10, "terrain_spacing": 0.1},
        {"terrain_family": "gaps", "terrain_spec": {"scale": 1.0}, "terrain_window": 5},
    ],
    ids=["box", "fixed_impulse", "discrete", "preset_window", "family"],
)
def test_environment_passes_gymnasium_env_checker(kwargs):
    check(gymnasium.make(ENV_ID, render_mode="rgb_array", **kwargs))


def test_observation_is_the_wrapped_mesh_state_and_the_terrain_ahead():
    env = CompassGaitFootstepEnv(terrain="rough", terrain_window=8, terrain_spacing=0.07)
    start = cgopt.WalkerState.from_mesh(env.model, env.terrain, 7.0 * 3 + 1.25, -0.45, -1.2, 0.6)
    obs, _ = env.reset(seed=0, options={"state": start})
    assert obs.dtype == np.float64 and obs.shape == (12,)
    np.testing.assert_allclose(obs[:4], [1.25, -0.45, -1.2, 0.6], atol=1e-12)  # X1m wraps
    ahead = start.x + 0.07 * np.arange(1, 9)
    np.testing.assert_array_equal(obs[4:], env.terrain.height(ahead) - env.terrain.height(start.x))
    assert np.ptp(obs[4:]) > 0  # the rough terrain is not flat


def test_state_is_a_copy_that_later_steps_leave_alone():
    env = CompassGaitFootstepEnv()
    env.reset(seed=0)
    before = env.state
    kept = before.as_array()
    env.step(np.array([math.radians(30), 2.0]))
    np.testing.assert_array_equal(before.as_array(), kept)
    assert env.state.x > before.x


def test_terrain_window_reads_gaps_as_gap_height():
    terrain = cgopt.Terrain.flat().with_gaps([(0.3, 0.5)])
    env = CompassGaitFootstepEnv(terrain=terrain, terrain_window=6, terrain_spacing=0.1, gap_height=-0.5)
    obs, _ = env.reset(options={"state": (0.0, -0.45, -1.2, 0.6)})
    np.testing.assert_array_equal(obs[4:], [0.0, 0.0, -0.5, -0.5, 0.0, 0.0])


def test_same_seed_gives_the_same_episode_and_another_seed_another():
    def episode(seed):
        env = gymnasium.make(ENV_ID, terrain="rough", terrain_window=4, max_time=5.0)
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        while True:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            trace += [obs, np.array([reward, terminated, truncated])]
            if terminated or truncated:
                return np.concatenate(trace)

    a, b, c = episode(7), episode(7), episode(8)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_terrain_family_is_drawn_from_the_reset_seed():
    env = CompassGaitFootstepEnv(terrain_family="rough", terrain_spec={"scale": 2.0})
    _, info = env.reset(seed=3)
    first = env.terrain.knot_h
    assert env.reset(seed=3)[1] == info
    np.testing.assert_array_equal(env.terrain.knot_h, first)
    expected = cgopt.make_terrain("rough", seed=info["terrain_seed"], scale=2.0)
    np.testing.assert_array_equal(expected.knot_h, first)
    env.reset(seed=4)
    assert not np.array_equal(env.terrain.knot_h, first)


def test_family_seeds_without_a_terrain_are_passed_over():
    # About 1 in 10 seeds of the gaps family cannot meet both the mean and the maximum gap width.
    def first_draw(seed):
        return int(gymnasium.utils.seeding.np_random(seed)[0].integers(0, 2**31))

    def makes_terrain(terrain_seed):
        try:
            cgopt.make_terrain("gaps", seed=terrain_seed)
            return True
        except ValueError:
            return False

    seed = next(s for s in range(1000) if not makes_terrain(first_draw(s)))
    env = CompassGaitFootstepEnv(terrain_family="gaps")
    _, info = env.reset(seed=seed)
    assert info["terrain_seed"] != first_draw(seed) and makes_terrain(info["terrain_seed"])
    assert env.reset(seed=seed)[1] == info


@pytest.fixture(scope="module")
def flat_policy():
    model, control, terrain = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    actions = cgopt.ActionSet(np.radians(np.linspace(25, 40, 7)).tolist(), [1.0, 2.0])
    T = cgopt.build_transitions(model, control, terrain, SMALL, actions, threads=2)
    sol = cgopt.value_iteration(T, cgopt.SolverParams())
    table = cgopt.PolicyTable(SMALL, actions, sol.policy, sol.value, 0.99)
    return model, control, terrain, table


@pytest.mark.parametrize("agent", ["observation", "controller"])
@pytest.mark.parametrize("terrain_name", ["flat", "downhill"])
def test_optimal_policy_through_the_environment_is_run_trial_to_the_bit(flat_policy, terrain_name, agent):
    # On the downhill preset the flat-ground policy falls (after 19 steps): the failing step matches too.
    model, control, flat, table = flat_policy
    terrain = flat if terrain_name == "flat" else cgopt.terrain_preset("downhill").terrain
    controller = cgopt.policy_controller(model, terrain, table, "policy_barycentric")
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    params = cgopt.TrialParams(duration=15.0)
    trial = cgopt.run_trial(cgopt.StepSimulator(model, control, terrain), s0, controller, params)

    env = gymnasium.make(ENV_ID, terrain=terrain, model=model, control=control, max_time=params.duration)
    policy = table_policy(table) if agent == "observation" else controller_policy(controller)
    obs, _ = env.reset(seed=0, options={"state": s0})
    rewards, states, actions, end = [], [], [], None
    while end is None:
        action = policy(obs, env)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(action)
        rewards.append(reward)
        states.append(env.unwrapped.state.as_array())
        if terminated or truncated:
            end = info.get("failure", "none")

    assert len(trial.steps) == len(rewards) > 10
    for k, step in enumerate(trial.steps):
        np.testing.assert_array_equal(actions[k], [step.action.alpha_des, step.action.impulse])
        assert rewards[k] == step.outcome.distance
        expected = step.outcome.next if step.outcome.ok else step.outcome.start
        np.testing.assert_array_equal(states[k], expected.as_array())
    assert end == trial.failure and env.unwrapped.time == trial.time
    assert sum(rewards) == pytest.approx(trial.distance, abs=1e-12)
    assert trial.fell == (terrain_name == "downhill")


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_environments_repeat_the_single_environment(mode):
    n, steps = 3, 6
    envs = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode=mode, terrain="rough", max_time=2.0)
    try:
        obs, _ = envs.reset(seed=11)
        envs.action_space.seed(5)
        batches = [envs.action_space.sample() for _ in range(steps)]
        got = [obs] + [envs.step(a)[0] for a in batches]
    finally:
        envs.close()
    # Sub-environment i is seeded with 11 + i; autoreset happens on the step after an episode ends.
    for i in range(n):
        env = gymnasium.make(ENV_ID, terrain="rough", max_time=2.0)
        obs, _ = env.reset(seed=11 + i)
        np.testing.assert_array_equal(got[0][i], obs)
        done = False
        for k, a in enumerate(batches):
            if done:
                obs, _ = env.reset()
                done = False
            else:
                obs, _, terminated, truncated, _ = env.step(a[i])
                done = terminated or truncated
            np.testing.assert_array_equal(got[k + 1][i], obs)


def test_episode_truncates_at_the_step_and_time_limits():
    env = CompassGaitFootstepEnv(max_steps=5)
    walk = controller_policy(cgopt.Action(math.radians(30), 2.0))
    r = run_episode(env, walk, seed=0, options={"state": GAIT_START})
    assert (r.steps, r.failure) == (5, "none")
    env = CompassGaitFootstepEnv(max_time=3.0)
    r = run_episode(env, walk, seed=0, options={"state": GAIT_START})
    assert r.failure == "none" and 3.0 <= r.time < 3.0 + 1.0 and r.distance > 1.0


def test_random_policy_episode_ends_with_a_named_failure():
    env = CompassGaitFootstepEnv(terrain="rough")
    env.action_space.seed(0)
    r = run_episode(env, random_policy, seed=0)
    assert r.failure in cgopt.STEP_FAILURES and r.failure != "none"


def test_render_draws_an_rgb_image():
    env = CompassGaitFootstepEnv(terrain="rough", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 4  # walker and ground drawn, not blank
    assert CompassGaitFootstepEnv().render() is None


def test_bad_input_raises_errors_naming_it():
    with pytest.raises(ValueError, match="unknown terrain preset 'moon'"):
        CompassGaitFootstepEnv(terrain="moon")
    with pytest.raises(ValueError, match="unknown terrain_family 'moon'"):
        CompassGaitFootstepEnv(terrain_family="moon")
    with pytest.raises(ValueError, match="not both"):
        CompassGaitFootstepEnv(terrain="rough", terrain_family="rough")
    with pytest.raises(ValueError, match="FamilySpec.scale"):
        CompassGaitFootstepEnv(terrain_family="rough", terrain_spec={"scale": -1.0})
    with pytest.raises(ValueError, match="must not set 'seed'"):
        CompassGaitFootstepEnv(terrain_family="rough", terrain_spec={"seed": 3})
    with pytest.raises(ValueError, match="reward must be one of .*distance_minus_work"):
        CompassGaitFootstepEnv(reward="energy")
    with pytest.raises(ValueError, match="work_weight must be a finite number >= 0, got -1"):
        CompassGaitFootstepEnv(reward="distance_minus_work", work_weight=-1)
    with pytest.raises(ValueError, match="alpha_range"):
        CompassGaitFootstepEnv(alpha_range=(0.5, 0.2))
    with pytest.raises(ValueError, match="terrain_window.* from 0 to 10000 heights, got -1"):
        CompassGaitFootstepEnv(terrain_window=-1)
    env = CompassGaitFootstepEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="outside the action space"):
        env.step(np.array([math.radians(60), 2.0]))
    discrete = CompassGaitFootstepEnv(actions=cgopt.ActionSet.paper_default())
    discrete.reset(seed=0)
    with pytest.raises(ValueError, match=r"index in \[0, 21\)"):
        discrete.step(21)


def test_a_terrain_window_beyond_its_bound_is_refused_before_allocating():
    # A billion heights per observation took 24 GB until the kernel killed the process: under a
    # 1 GB address-space cap the environment must refuse it, naming the argument and the bound.
    r = run_with_address_space_cap(
        "import gymnasium, cgopt.gym\n"
        "try:\n"
        "    gymnasium.make('cgopt/CompassGaitFootstep-v0', terrain_window=10**9)\n"
        "except ValueError as e:\n"
        "    print(e)\n"
    )
    assert r.returncode == 0, r.stderr
    assert "terrain_window" in r.stdout and "from 0 to 10000" in r.stdout and "1000000000" in r.stdout
    assert cgopt._core.TerrainWindow.MAX_COUNT == 10000
    with pytest.raises(ValueError, match="got 1000000000000000000000000000000"):
        CompassGaitFootstepEnv(terrain_window=10**30)  # beyond any C++ integer: still named
    with pytest.raises(TypeError, match="must be an integer, got 2.5"):
        CompassGaitFootstepEnv(terrain_window=2.5)  # not truncated to 2
    assert CompassGaitFootstepEnv(terrain_window=10000).observation_space.shape == (10004,)
    with pytest.raises(ValueError, match="max_steps must be an integer >= 1, got 2.5"):
        CompassGaitFootstepEnv(max_steps=2.5)


def test_step_before_reset_or_after_the_episode_ended_needs_a_reset():
    env = CompassGaitFootstepEnv(terrain="rough")
    walk = np.array([math.radians(30), 2.0])
    with pytest.raises(gymnasium.error.ResetNeeded, match="before reset"):
        env.step(walk)  # the unwrapped env (gymnasium.make adds OrderEnforcing)
    env.reset(seed=0)
    env.action_space.seed(0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
    assert terminated
    with pytest.raises(gymnasium.error.ResetNeeded, match=f"terminated: {info['failure']}.*call reset"):
        env.step(walk)  # no more rewards after a fall
    env.reset(seed=1)
    env.step(walk)  # a reset starts a new episode
    short = CompassGaitFootstepEnv(max_steps=2)
    short.reset(seed=0, options={"state": GAIT_START})
    short.step(walk)
    assert short.step(walk)[3]  # truncated at the step limit
    with pytest.raises(gymnasium.error.ResetNeeded, match="truncated"):
        short.step(walk)


def test_actions_of_the_wrong_shape_or_type_are_refused_not_truncated():
    env = CompassGaitFootstepEnv()
    env.reset(seed=0)
    for bad in (np.array([0.5, 2.0, 1.0]), np.array([0.5]), 0.5, np.array([[0.5, 2.0]])):
        with pytest.raises(ValueError, match=r"shape \(2,\)"):
            env.step(bad)
    env.step(np.array([0.5, 2.0]))
    fixed = CompassGaitFootstepEnv(impulse=2.0)
    fixed.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        fixed.step(np.array([0.5, 2.0]))
    fixed.step(np.array([0.5]))
    discrete = CompassGaitFootstepEnv(actions=cgopt.ActionSet.paper_default())
    discrete.reset(seed=0)
    for bad in (2.7, np.float64(3.0), True, "3", np.array([3])):
        with pytest.raises(ValueError, match=r"integer index in \[0, 21\)"):
            discrete.step(bad)
    discrete.step(np.int64(3))
    discrete.step(np.array(4))


def test_the_work_reward_charges_the_ledgers_positive_work_per_weight():
    # Driven by one fixed action, the environment's steps are run_trial's: each step's positive work
    # is its ledger's toe-off work plus the hip's positive work, and the episode's rewards sum to the
    # distance less work_weight x positive work / (m_total g), so distance (1 - work_weight x CoT).
    model, control = cgopt.ModelParams(), cgopt.ControlParams()
    terrain = cgopt.Terrain.flat()
    action = cgopt.Action(math.radians(30), 2.0)
    s0 = cgopt.WalkerState.from_mesh(model, terrain, 0.0, -0.49, -1.03, 0.65)
    params = cgopt.TrialParams(duration=8.0)
    trial = cgopt.run_trial(cgopt.StepSimulator(model, control, terrain), s0, action, params)
    metrics = cgopt.trial_metrics(trial, terrain)
    env = gymnasium.make(
        ENV_ID, terrain=terrain, max_time=params.duration, reward="distance_minus_work", work_weight=0.5
    )
    env.reset(seed=0, options={"state": s0})
    rewards, works, done = [], [], False
    while not done:
        _, reward, terminated, truncated, info = env.step(np.array([action.alpha_des, action.impulse]))
        rewards.append(reward)
        works.append(info["positive_work"])
        done = terminated or truncated
    assert len(works) == len(trial.steps) > 10
    for w, step in zip(works, trial.steps):
        assert w == step.energy.toe_off_work + step.energy.hip_positive_work
    weight = model.total_mass * model.g
    assert sum(works) == pytest.approx(metrics.positive_work, rel=1e-12)
    assert sum(rewards) == pytest.approx(metrics.distance - 0.5 * metrics.positive_work / weight, rel=1e-12)
    cot = cgopt.cost_of_transport(metrics, model)
    assert sum(rewards) == pytest.approx(metrics.distance * (1 - 0.5 * cot), rel=1e-12)
