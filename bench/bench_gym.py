#!/usr/bin/env python3
"""Footsteps per second of the Gymnasium environment (cgopt.gym), on one core.

Rows (each the best of --repeat runs of --steps footsteps):
  simulator   StepSimulator.step_batch over the gait's post-collision states: the C++ step with no
              Python per step, the floor
  session     FootstepSession.step alone: the one C++ call per footstep (simulator step,
              observation), the environment's floor
  raw env     CompassGaitFootstepEnv.step, no wrappers
  make env    gymnasium.make(...).step: with Gymnasium's default wrappers (order enforcing, the
              passive checker)
  vector sync / vector async   gymnasium.make_vec with --num-envs sub-environments: footsteps
              (sub-environment steps) per second; async runs its workers on the machine's cores

Every row walks the flat-ground gait with a fixed action (alpha_des = 30 deg, impulse 2 kg m/s,
its episodes cut at 60 s of walking and reset), so the time is the simulator's step plus each
layer's overhead; --random uses uniformly random actions instead (shorter episodes, more resets).

  OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/bench_gym.py [--steps 50000] [--num-envs 4]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # see run_benchmarks.py

import gymnasium
import numpy as np

import cgopt
import cgopt.gym
from cgopt.gym import ENV_ID, CompassGaitFootstepEnv

ACTION = np.array([math.radians(30.0), 2.0])


def best_rate(run, steps: int, repeat: int) -> float:
    """Footsteps per second, best of `repeat` runs of `run(steps)`."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        run(steps)
        best = min(best, time.perf_counter() - t0)
    return steps / best


def simulator_batch(steps: int):
    """(simulator, states, alpha_des, impulse) for step_batch: the gait's states, repeated."""
    m, c, t = cgopt.ModelParams(), cgopt.ControlParams(), cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(m, c, t)
    s = cgopt.WalkerState.from_mesh(m, t, *cgopt.gym.GAIT_START)
    gait = []
    for _ in range(90):  # 60 s of walking
        gait.append(s.as_array())
        s = sim.step(s, *ACTION.tolist())[0].next
    states = np.resize(np.array(gait), (steps, 5))
    return sim, states, np.full(steps, ACTION[0]), np.full(steps, ACTION[1])


def session_loop(steps: int):
    env = CompassGaitFootstepEnv(terrain=cgopt.Terrain.flat())
    env.reset(seed=0)
    session, start = env.unwrapped._session, env.unwrapped.state
    alpha, impulse = ACTION.tolist()
    t = 0.0
    for _ in range(steps):
        _, failure, _, duration = session.step(alpha, impulse)
        t += duration
        if failure or t >= 60.0:
            session.reset(start)
            t = 0.0


def env_loop(env, random: bool):
    def run(steps: int):
        env.reset(seed=0)
        env.action_space.seed(0)
        for _ in range(steps):
            a = env.action_space.sample() if random else ACTION
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()

    return run


def vector_loop(envs, random: bool):
    n = envs.num_envs
    batch = np.tile(ACTION, (n, 1))

    def run(steps: int):
        envs.reset(seed=0)
        envs.action_space.seed(0)
        for _ in range(steps // n):
            envs.step(envs.action_space.sample() if random else batch)

    return run


def main(argv=None):
    p = argparse.ArgumentParser(description="footsteps per second of cgopt.gym")
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--random", action="store_true", help="random actions instead of the gait's")
    p.add_argument("--json", help="also write the rates to this JSON file")
    args = p.parse_args(argv)

    flat = cgopt.Terrain.flat()
    sim, *batch = simulator_batch(args.steps)
    rows = {"simulator": best_rate(lambda n: sim.step_batch(*batch), args.steps, args.repeat)}
    rows["session"] = best_rate(session_loop, args.steps, args.repeat)
    rows["raw env"] = best_rate(
        env_loop(CompassGaitFootstepEnv(terrain=flat), args.random), args.steps, args.repeat
    )
    rows["make env"] = best_rate(
        env_loop(gymnasium.make(ENV_ID, terrain=flat), args.random), args.steps, args.repeat
    )
    for mode in ("sync", "async"):
        envs = gymnasium.make_vec(ENV_ID, num_envs=args.num_envs, vectorization_mode=mode, terrain=flat)
        try:
            rows[f"vector {mode} ({args.num_envs} envs)"] = best_rate(
                vector_loop(envs, args.random), args.steps, args.repeat
            )
        finally:
            envs.close()

    print(
        f"footsteps per second ({'random' if args.random else 'gait'} actions, {args.steps} steps, best of {args.repeat}; load {os.getloadavg()[0]:.2f})"
    )
    for name, rate in rows.items():
        print(f"  {name:28s} {rate:10.0f} /s   {1e6 / rate:6.1f} us/step")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rates_per_s": rows, "args": vars(args), "load": os.getloadavg()}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
