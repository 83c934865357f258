"""Gymnasium environments backed by cgopt's simulator: one environment step is one footstep.

Needs the optional dependency ``gymnasium`` (``pip install cgopt[gym]``). Importing this package
registers ``cgopt/CompassGaitFootstep-v0`` (docs/gym.md)::

    import gymnasium
    import cgopt.gym  # noqa: F401  (registers the environment)

    env = gymnasium.make("cgopt/CompassGaitFootstep-v0", terrain="rough", terrain_window=20)
"""

import gymnasium

from .footstep_env import GAIT_START, CompassGaitFootstepEnv

ENV_ID = "cgopt/CompassGaitFootstep-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cgopt.gym.footstep_env:CompassGaitFootstepEnv")

__all__ = ["ENV_ID", "GAIT_START", "CompassGaitFootstepEnv"]
