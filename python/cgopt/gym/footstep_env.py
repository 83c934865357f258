"""The compass-gait walker as a Gymnasium environment whose step is one footstep (docs/gym.md).

At each post-collision state the agent chooses the paper's high-level action (alpha_des, impulse)
and the environment takes one step of cgopt's simulator (``FootstepSession``, the StepSimulator
that ``run_trial`` uses), exactly as a trial does: the state advances on a heel strike, a failed
step ends the episode, and the episode is cut once the walked time reaches ``max_time`` or the
steps ``max_steps`` (``TrialParams.duration`` / ``max_steps``). Driving the environment with a
controller's actions therefore repeats ``run_trial`` with that controller bit for bit.

Observation (float64): the post-collision mesh state (X1m = stance-toe x wrapped into the terrain
period [m], X2m = swing-toe x relative to the stance toe [m], X3m = dtheta1, X4m = dtheta2
[rad/s]), then optionally ``terrain_window`` terrain heights [m] ahead of the stance toe,
``terrain_spacing`` apart, relative to the stance toe's height (a point in a gap reads
``gap_height``). Reward: the distance the stance toe advanced [m] (the paper's reward; 0 for a
failed step), or with ``reward="distance_minus_work"`` that distance less ``work_weight`` times the
step's positive actuator work per weight, W / (m_total g) [m] (toe-off work plus the hip's positive
work, as ``cgopt.cost_of_transport`` counts it: summed over an episode, distance (1 - work_weight
CoT)); ``info["positive_work"]`` is that work [J] either way.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

from .. import _core

#: Mesh coordinates (X1m [m], X2m [m], X3m, X4m [rad/s]) near the flat-ground period-one gait of the
#: paper's walker at alpha_des = 30 deg, impulse 2 kg m/s (the README's example start).
GAIT_START = (0.0, -0.49, -1.03, 0.65)
#: Half-widths of the uniform noise around ``start`` that reset() draws (same units).
DEFAULT_START_NOISE = (0.0, 0.02, 0.05, 0.05)
REWARDS = ("distance", "distance_minus_work")
#: How far past the action space's bounds an action is still taken as given [rad, kg m/s]: an
#: interpolated policy's convex combination of actions at the bounds can round one ulp past them.
BOUND_SLACK = 1e-9


def _terrain_source(terrain, family, spec):
    """(fixed Terrain or None, family name or None) from the ``terrain`` and ``terrain_family``
    arguments."""
    if family is not None:
        if terrain is not None:
            raise ValueError("give terrain (fixed) or terrain_family (drawn at each reset), not both")
        if family not in _core.TERRAIN_FAMILIES:
            raise ValueError(f"unknown terrain_family '{family}': one of {', '.join(_core.TERRAIN_FAMILIES)}")
        return None, family
    if spec:
        raise ValueError("terrain_spec sets the fields of a terrain_family; no terrain_family was given")
    if terrain is None:
        return _core.Terrain.flat(), None
    if isinstance(terrain, _core.Terrain):
        return terrain, None
    if isinstance(terrain, str):
        if terrain not in _core.TERRAIN_PRESETS:
            raise ValueError(
                f"unknown terrain preset '{terrain}': one of {', '.join(_core.TERRAIN_PRESETS)} (or a "
                f"cgopt.Terrain; for a seeded family, terrain_family=...)"
            )
        return _core.terrain_preset(terrain).terrain, None
    raise TypeError(f"terrain must be a cgopt.Terrain or a preset name, got {type(terrain).__name__}")


def _range(name: str, value) -> tuple[float, float]:
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{name} must be finite (low, high) with low < high, got {value!r}")
    return lo, hi


def _is_integer(value) -> bool:
    """Whether value is an integer (Python, NumPy, or a 0-d integer array), not a bool or a float."""
    if isinstance(value, (bool, np.bool_)):
        return False
    try:
        operator.index(value)
    except TypeError:
        return False
    return True


def _box_action(action, size: int, names: str) -> tuple[float, ...]:
    """The entries of a Box action of shape (size,): refused, not truncated, for another shape."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (size,):
        raise ValueError(f"action must have shape ({size},), {names}; got shape {a.shape}: {action!r}")
    return tuple(float(v) for v in a)


def _four(name: str, value) -> tuple[float, float, float, float]:
    v = tuple(float(x) for x in value)
    if len(v) != 4 or not all(math.isfinite(x) for x in v):
        raise ValueError(f"{name} must be 4 finite numbers (X1m, X2m, X3m, X4m), got {value!r}")
    return v


class CompassGaitFootstepEnv(gymnasium.Env):
    """One step per footstep of the compass-gait walker (module docstring; docs/gym.md).

    terrain: a ``cgopt.Terrain`` or a preset name (``TERRAIN_PRESETS``); flat ground by default.
    terrain_family: instead, a family name (``TERRAIN_FAMILIES``) whose terrain is drawn at each
        reset with a seed from the environment's generator; ``terrain_spec`` sets the family's
        other ``FamilySpec`` fields (not its seed).
    actions: an ``ActionSet``, or its (alpha_des values [rad], impulse values [kg m/s]), for a
        Discrete action (the set's action index); otherwise the action is a Box:
        (alpha_des [rad], impulse [kg m/s]) in ``alpha_range`` x ``impulse_range``, or
        (alpha_des,) alone when ``impulse`` fixes the impulse.
    start, start_noise: reset() starts at the mesh coordinates ``start`` plus uniform noise of these
        half-widths, unless ``options={"state": WalkerState or (X1m, X2m, X3m, X4m)}`` gives the
        start exactly.
    max_time [s], max_steps: truncation, as ``TrialParams`` (duration, max_steps) end a trial.
    model, control, simulator: ``ModelParams``, ``ControlParams``, ``SimulatorParams`` (defaults:
        the paper's walker and gains, the default integrator).

    cgopt objects given to ``gymnasium.make`` work, but Gymnasium deep-copies the keywords of a spec
    for ``env.spec.make`` (used by ``check_env``), which they do not support: pass plain values there
    (a preset name, the actions as lists).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        terrain=None,
        terrain_family: str | None = None,
        terrain_spec: dict | None = None,
        model: _core.ModelParams | None = None,
        control: _core.ControlParams | None = None,
        simulator: _core.SimulatorParams | None = None,
        actions: _core.ActionSet | tuple | None = None,
        alpha_range: Sequence[float] = (math.radians(15.0), math.radians(45.0)),
        impulse_range: Sequence[float] = (0.0, 2.0),
        impulse: float | None = None,
        start: Sequence[float] = GAIT_START,
        start_noise: Sequence[float] = DEFAULT_START_NOISE,
        terrain_window: int = 0,
        terrain_spacing: float = 0.05,
        gap_height: float = -1.0,
        max_time: float = 60.0,
        max_steps: int = 1_000_000,
        reward: str = "distance",
        work_weight: float = 1.0,
        render_mode: str | None = None,
    ):
        self.model = model if model is not None else _core.ModelParams()
        self.control = control if control is not None else _core.ControlParams()
        self.simulator_params = simulator if simulator is not None else _core.SimulatorParams()
        self._fixed_terrain, self._family = _terrain_source(terrain, terrain_family, terrain_spec)
        self._terrain_spec = dict(terrain_spec or {})
        if "seed" in self._terrain_spec:
            raise ValueError("terrain_spec must not set 'seed': reset(seed=...) draws the terrain's seed")
        # Any Python integer: the C++ side refuses floats and counts beyond TerrainWindow.MAX_COUNT.
        self._window = _core.TerrainWindow(terrain_window, float(terrain_spacing), float(gap_height))
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if not (work_weight >= 0 and math.isfinite(work_weight)):
            raise ValueError(f"work_weight must be a finite number >= 0, got {work_weight!r}")
        self.reward_kind, self.work_weight = reward, float(work_weight)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        if not (max_time > 0 and math.isfinite(max_time)):
            raise ValueError(f"max_time must be a positive number of seconds, got {max_time!r}")
        if not _is_integer(max_steps) or max_steps < 1:
            raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
        self.max_time, self.max_steps = float(max_time), int(max_steps)
        self._start = _four("start", start)
        self._start_noise = _four("start_noise", start_noise)
        if any(n < 0 for n in self._start_noise):
            raise ValueError(f"start_noise must be >= 0, got {start_noise!r}")

        self.action_space, self._decode = self._action_space(actions, alpha_range, impulse_range, impulse)
        # A terrain for the spaces before the first reset (a family's period is the spec's).
        if self._fixed_terrain is not None:
            self.terrain = self._fixed_terrain
        else:
            self.terrain, _ = self._family_terrain(iter(range(100)))
        self._session = self._new_session(self.terrain)
        leg = self.model.leg_length
        n = self._session.observation_size
        low = np.full(n, -np.inf)
        high = np.full(n, np.inf)
        low[:2] = (0.0, -2.0 * leg)
        high[:2] = (self.terrain.period, 0.0)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._time = 0.0
        self._steps = 0
        #: Why step() needs a reset() first ("" while an episode runs): Gymnasium's contract.
        self._reset_needed = "step() called before reset()"

    # -- actions ---------------------------------------------------------------------------------

    def _action_space(self, actions, alpha_range, impulse_range, impulse):
        """The action space and the function from an action to (alpha_des, impulse)."""
        if actions is not None:
            if not isinstance(actions, _core.ActionSet):
                alphas, impulses = actions  # plain values survive the deep copies of gymnasium's specs
                actions = _core.ActionSet(list(alphas), list(impulses))
            table = [(a.alpha_des, a.impulse) for a in map(actions.action, range(actions.size))]

            def decode_index(action):
                # An integer (Python, NumPy, or a 0-d integer array), never a float truncated.
                if not _is_integer(action) or not 0 <= int(action) < len(table):
                    raise ValueError(f"action must be an integer index in [0, {len(table)}), got {action!r}")
                return table[int(action)]

            return spaces.Discrete(len(table)), decode_index
        a_lo, a_hi = _range("alpha_range", alpha_range)
        if not (-math.pi < a_lo and a_hi < math.pi):
            raise ValueError(f"alpha_range must lie in (-pi, pi) rad, got {alpha_range!r}")
        if impulse is not None:
            fixed = float(impulse)
            if not (fixed >= 0 and math.isfinite(fixed)):
                raise ValueError(f"impulse must be a finite number >= 0 [kg m/s], got {impulse!r}")

            def decode_alpha(action):
                (alpha,) = _box_action(action, 1, "(alpha_des [rad],)")
                if not a_lo - BOUND_SLACK <= alpha <= a_hi + BOUND_SLACK:
                    raise ValueError(f"alpha_des {alpha!r} rad is outside the action space [{a_lo}, {a_hi}]")
                return alpha, fixed

            return spaces.Box(np.array([a_lo]), np.array([a_hi]), dtype=np.float64), decode_alpha
        p_lo, p_hi = _range("impulse_range", impulse_range)
        if p_lo < 0:
            raise ValueError(f"impulse_range must be >= 0 [kg m/s], got {impulse_range!r}")

        def decode_pair(action):
            alpha, push = _box_action(action, 2, "(alpha_des [rad], impulse [kg m/s])")
            if not (
                a_lo - BOUND_SLACK <= alpha <= a_hi + BOUND_SLACK
                and p_lo - BOUND_SLACK <= push <= p_hi + BOUND_SLACK
            ):
                raise ValueError(
                    f"action ({alpha!r}, {push!r}) is outside the action space: alpha_des in [{a_lo}, "
                    f"{a_hi}] rad, impulse in [{p_lo}, {p_hi}] kg m/s"
                )
            return alpha, push

        return spaces.Box(np.array([a_lo, p_lo]), np.array([a_hi, p_hi]), dtype=np.float64), decode_pair

    # -- episodes --------------------------------------------------------------------------------

    def _new_session(self, terrain):
        return _core.FootstepSession(self.model, self.control, terrain, self.simulator_params, self._window)

    def _start_state(self, options) -> _core.WalkerState:
        given = (options or {}).get("state")
        if isinstance(given, _core.WalkerState):
            return given
        if given is not None:
            return _core.WalkerState.from_mesh(self.model, self.terrain, *_four("options['state']", given))
        noise = self.np_random.uniform(-1.0, 1.0, 4) * np.array(self._start_noise)
        return _core.WalkerState.from_mesh(
            self.model, self.terrain, *(np.array(self._start) + noise).tolist()
        )

    def _family_terrain(self, seeds):
        """A terrain of the family and its seed, from the first of `seeds` (100 at most) that the
        family can make a terrain from: a few cannot (e.g. gap widths that cannot meet both the
        mean and the maximum), and are passed over."""
        error = None
        for _, seed in zip(range(100), seeds):
            try:
                return _core.make_terrain(self._family, seed=seed, **self._terrain_spec), seed
            except ValueError as e:
                error = e
        raise ValueError(f"terrain_family '{self._family}' made no terrain from 100 seeds: {error}")

    def _draw_terrain(self):
        """A terrain of the family drawn from the environment's generator (reproducibly: a seed
        without a terrain is passed over for the generator's next one)."""
        return self._family_terrain(int(self.np_random.integers(0, 2**31)) for _ in range(100))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        info = {}
        if self._family is not None:
            self.terrain, info["terrain_seed"] = self._draw_terrain()
            self._session = self._new_session(self.terrain)
        self._session.reset(self._start_state(options))
        self._time = 0.0
        self._steps = 0
        self._reset_needed = ""
        return self._session.observation(), info

    def step(self, action):
        if self._reset_needed:
            raise gymnasium.error.ResetNeeded(
                f"{self._reset_needed}: call reset() to start an episode before step() (Gymnasium's contract)"
            )
        alpha_des, impulse = self._decode(action)
        obs, failure, distance, duration = self._session.step(alpha_des, impulse)
        self._time += duration
        self._steps += 1
        terminated = failure != 0
        truncated = not terminated and (self._time >= self.max_time or self._steps >= self.max_steps)
        work = self._session.last_positive_work
        info = {"positive_work": work}
        if terminated:
            info["failure"] = _core.STEP_FAILURES[failure]
        reward = distance
        if self.reward_kind == "distance_minus_work":
            reward = distance - self.work_weight * work / (self.model.total_mass * self.model.g)
        if terminated:
            self._reset_needed = f"the episode ended (terminated: {info['failure']})"
        elif truncated:
            self._reset_needed = "the episode ended (truncated at the time or step limit)"
        return obs, reward, terminated, truncated, info

    # -- inspection and drawing ------------------------------------------------------------------

    @property
    def state(self) -> _core.WalkerState:
        """The current post-collision state (what a cgopt Controller takes)."""
        return self._session.state

    @property
    def time(self) -> float:
        """Time walked in this episode [s]."""
        return self._time

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from ..plots import walker_image

        return walker_image(
            self.model, self.terrain, self.state, text=f"t = {self._time:5.2f} s, step {self._steps}"
        )
