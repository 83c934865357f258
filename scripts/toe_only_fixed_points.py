#!/usr/bin/env python3
"""The fixed points of the toe-off-only walker's step-to-step map near its flat-ground cycle
(docs/results.md, section 1: "a second, unstable fixed point lies next to the P = 2 cycle").

Newton's method (cgopt.find_fixed_point, no warm-up iterations) from a 3 x 3 x 3 grid of seeds,
each mesh coordinate of the stable P = 2 cycle offset by -0.04, 0 or +0.04; every distinct fixed
point reached is kept, with its eigenvalues' moduli. Telescoping toe (when_clear), no hip torque,
toe-off 2 kg m/s, flat ground, rtol 1e-11. Takes about a second.

  .venv/bin/python scripts/toe_only_fixed_points.py      # writes docs/data/gaits/toe_only_fixed_points.json

tests/python/model/test_model_options.py recomputes it and compares with the committed file.
"""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path

import numpy as np

import cgopt

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "gaits" / "toe_only_fixed_points.json"
IMPULSE = 2.0
OFFSETS = (-0.04, 0.0, 0.04)
COMMAND = ".venv/bin/python scripts/toe_only_fixed_points.py"


def _simulator() -> cgopt.StepSimulator:
    model = cgopt.ModelParams(toe_extension="when_clear")
    tight = cgopt.SimulatorParams(cgopt.IntegratorParams(rtol=1e-11, atol=1e-12))
    return cgopt.StepSimulator(model, cgopt.ControlParams.passive(), cgopt.Terrain.flat(), tight)


def compute() -> dict:
    """{'stable_seed': z, 'fixed_points': [{z, abs_eigenvalues, residual, step_length_m, stable}]},
    the fixed points in order of their largest |eigenvalue|."""
    sim = _simulator()
    stable = cgopt.find_fixed_point(sim, [-0.49, -1.05, 0.575], alpha_des=0.0, impulse=IMPULSE)
    if stable is None or not stable.stable:
        raise RuntimeError("the stable toe-off-only cycle was not found")
    found = []
    for d in itertools.product(OFFSETS, repeat=3):
        fp = cgopt.find_fixed_point(
            sim, stable.z + np.array(d), alpha_des=0.0, impulse=IMPULSE, warmup_steps=0
        )
        if fp is not None and not any(np.allclose(fp.z, f.z, atol=1e-6) for f in found):
            found.append(fp)
    found.sort(key=lambda f: float(np.max(np.abs(f.eigenvalues))))
    return {
        "command": COMMAND,
        "model": "when_clear, sequential toe-off; no hip torque; toe-off 2 kg m/s; flat ground; rtol 1e-11",
        "seeds": f"the stable cycle's (X2m, X3m, X4m) + each of {list(OFFSETS)} per coordinate (27 seeds)",
        "stable_cycle": [float(v) for v in stable.z],
        "fixed_points": [
            {
                "z": [float(v) for v in f.z],
                "abs_eigenvalues": sorted((float(v) for v in np.abs(f.eigenvalues)), reverse=True),
                "residual": float(f.residual),
                "step_length_m": float(f.step_length),
                "stable": bool(f.stable),
            }
            for f in found
        ],
    }


def main() -> int:
    OUT.write_text(json.dumps(compute(), indent=1) + "\n")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
