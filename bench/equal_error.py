"""Cost at equal error: a solver's work-precision front and the cost read off it.

A point is (error, µs per step, outcome mismatches) for one setting of one solver. The front keeps
the settings with the solver's fewest mismatches (normally none; a start that an independent model
classifies differently at every tolerance is a difference of model, not of accuracy, and stays
counted in the results) that are cheaper than every such setting at least as accurate; the cost
of reaching an error is interpolated linearly in log-log between the two front points that bracket
it. Speed-ups are ratios of such costs at one error, never of two settings of different accuracy.
"""

from __future__ import annotations

import math


def front(points) -> list[tuple[float, float]]:
    """(error, µs) of the front, from the least to the most accurate."""
    points = list(points)
    fewest = min((mism for _, _, mism in points), default=0)
    pts = sorted(((e, us) for e, us, mism in points if mism == fewest and e > 0), key=lambda p: p[0])
    out = []
    for e, us in pts:  # most accurate first
        if not out or us < out[-1][1]:
            out.append((e, us))
    return list(reversed(out))


def cost_at(points, err: float) -> tuple[float | None, bool]:
    """(µs per step to reach `err`, whether it is interpolated). Where even the loosest front setting
    is more accurate than `err`, that setting's cost (an upper bound, not interpolated); None where
    the most accurate one does not reach `err` (no extrapolation)."""
    f = front(points)
    if not f:
        return None, False
    x = math.log(err)
    e = [math.log(p[0]) for p in f]
    c = [math.log(p[1]) for p in f]
    if x >= e[0]:
        return f[0][1], math.isclose(x, e[0])
    for i in range(len(f) - 1):
        if e[i] >= x >= e[i + 1]:
            w = (e[i] - x) / (e[i] - e[i + 1])
            return math.exp(c[i] + w * (c[i + 1] - c[i])), True
    return None, False
