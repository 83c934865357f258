"""cgopt: approximate optimal control of the compass gait walker on rough terrain.

The numerics live in the C++ core (``cgopt._core``); this package re-exports it and adds
analysis helpers (limit cycles, plots). See README.md and docs/.
"""

from ._core import (  # noqa: F401
    STEP_FAILURES,
    Action,
    ControlParams,
    Gap,
    IntegratorKind,
    IntegratorParams,
    MeshCoords,
    ModelParams,
    SimulatorParams,
    StepOutcome,
    StepSimulator,
    Terrain,
    TrialParams,
    TrialResult,
    TrialStep,
    WalkerState,
    __version__,
    dynamics_bias,
    heel_strike,
    kinetic_energy,
    leading_toe_velocity_after_toe_off,
    mass_matrix,
    potential_energy,
    post_strike_momentum_map,
    pre_strike_momentum_map,
    rewind,
    run_trial,
    walker_points,
)
from .limit_cycle import FixedPoint, find_fixed_point, return_map  # noqa: F401
