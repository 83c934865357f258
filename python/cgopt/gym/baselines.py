"""Baselines for the footstep environment: cgopt's controllers (the optimal policy of
``value_iteration`` among them) and a random policy, run over seeded episodes (docs/gym.md).

A policy here is a callable ``policy(observation, env) -> action``. ``table_policy`` acts on the
observation alone: its mesh coordinates are the numbers ``policy_controller`` interpolates at, so
the solved policy acts as in ``run_trial``; ``controller_policy`` wraps any cgopt Controller (or an
Action) and reads the environment's post-collision state, as ``run_trial`` gives it to the
controller. Either way an episode repeats the trial bit for bit.

    python -m cgopt.gym.baselines --terrain flat --mesh 70x15x14x14 --episodes 20

solves the MDP of the environment's terrain, then prints the table of docs/gym.md (mean distance
and steps of the optimal policy and of a uniformly random one over the same seeded starts).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..vocabulary import ControllerKind
from .footstep_env import CompassGaitFootstepEnv


@dataclass
class Episode:
    distance: float  #: summed reward: metres walked
    steps: int  #: footsteps taken, the failed one included
    time: float  #: time walked [s]
    failure: str  #: the failure that ended it, or "none" (truncated)


def controller_policy(controller) -> Callable:
    """A policy from a cgopt Controller (or a fixed Action) for the 2-D Box action space: it
    queries the controller at the environment's post-collision state, as run_trial does."""
    if isinstance(controller, _core.Action):
        fixed = np.array([controller.alpha_des, controller.impulse])
        return lambda obs, env: fixed.copy()

    def act(obs, env):
        a = controller(env.unwrapped.state)
        return np.array([a.alpha_des, a.impulse])

    return act


def table_policy(table: _core.PolicyTable, kind: str = ControllerKind.policy_barycentric) -> Callable:
    """The solved policy as a policy of the observation (2-D Box action space): ``policy_actions``
    at its mesh coordinates, the first four entries."""

    def act(obs, env):
        return _core.policy_actions(table, obs[np.newaxis], kind)[0]

    return act


def random_policy(obs, env):
    """A uniformly random action (the action space's own generator)."""
    return env.action_space.sample()


def run_episode(env, policy: Callable, seed: int | None = None, options: dict | None = None) -> Episode:
    """One episode from reset(seed, options) until termination or truncation."""
    obs, _ = env.reset(seed=seed, options=options)
    distance, steps, failure = 0.0, 0, "none"
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, env))
        distance += reward
        steps += 1
        if terminated:
            failure = info["failure"]
        if terminated or truncated:
            return Episode(distance, steps, env.unwrapped.time, failure)


def solve_policy(env: CompassGaitFootstepEnv, mesh: _core.MeshSpec, actions: _core.ActionSet, gamma=0.99):
    """The optimal policy (a PolicyTable) of the environment's fixed terrain, on `mesh` with X1m
    spanning the terrain's period."""
    u = env.unwrapped
    spec = _core.MeshSpec(mesh.count, mesh.min, [u.terrain.period, *mesh.max[1:]])
    T = _core.build_transitions(u.model, u.control, u.terrain, spec, actions)
    sol = _core.value_iteration(T, _core.SolverParams(gamma=gamma, tol=1e-6))
    return _core.PolicyTable(spec, actions, sol.policy, sol.value, gamma)


def _mesh_arg(text: str) -> _core.MeshSpec:
    counts = [int(c) for c in text.lower().split("x")]
    if len(counts) != 4:
        raise argparse.ArgumentTypeError(f"--mesh must be four counts like 70x15x14x14, got {text!r}")
    paper = _core.MeshSpec.paper()
    return _core.MeshSpec(counts, paper.min, paper.max)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--terrain", default="flat", help="a preset or 'flat' (the policy needs a fixed terrain)")
    p.add_argument("--scale", type=float, default=1.0, help="the preset's scale (terrain_preset)")
    p.add_argument("--mesh", type=_mesh_arg, default=_mesh_arg("70x15x14x14"))
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--max-time", type=float, default=60.0, help="episode time limit [s]")
    args = p.parse_args(argv)

    terrain = (
        _core.Terrain.flat()
        if args.terrain == "flat"
        else _core.terrain_preset(args.terrain, args.scale).terrain
    )
    env = CompassGaitFootstepEnv(terrain=terrain, max_time=args.max_time)
    actions = _core.ActionSet.paper_default()
    started = time.perf_counter()
    optimal = table_policy(solve_policy(env, args.mesh, actions))
    mesh = "x".join(str(c) for c in args.mesh.count)
    print(f"solved the {mesh} mesh x {actions.size} actions in {time.perf_counter() - started:.0f} s")
    print(
        f"\n{args.episodes} episodes (seeds 0..{args.episodes - 1}), terrain {args.terrain} (scale {args.scale:g}), at most {args.max_time:g} s"
    )
    print("| policy | mean distance [m] | mean steps | fell | mean time [s] |\n|---|---|---|---|---|")
    for name, policy in (
        ("optimal (value iteration, barycentric)", optimal),
        ("random (uniform in the Box)", random_policy),
    ):
        env.action_space.seed(12345)
        runs = [run_episode(env, policy, seed=s) for s in range(args.episodes)]
        fell = sum(r.failure != "none" for r in runs)
        print(
            f"| {name} | {np.mean([r.distance for r in runs]):.2f} | {np.mean([r.steps for r in runs]):.1f} "
            f"| {fell}/{len(runs)} | {np.mean([r.time for r in runs]):.2f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
