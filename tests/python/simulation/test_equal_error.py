"""bench/equal_error.py: the work-precision front and the cost read off it at equal error."""

import importlib.util
import math
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "equal_error", Path(__file__).resolve().parents[3] / "bench" / "equal_error.py"
)
equal_error = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(equal_error)


def test_cost_is_interpolated_in_log_log_between_bracketing_settings():
    # cost = 10 / sqrt(error): a straight line in log-log, so interpolation is exact on it
    pts = [(e, 10 / math.sqrt(e), 0) for e in (1e-4, 1e-6, 1e-8)]
    for err in (1e-5, 3e-7, 1e-8):
        us, interpolated = equal_error.cost_at(pts, err)
        assert interpolated
        assert us == pytest.approx(10 / math.sqrt(err), rel=1e-12)


def test_dominated_and_mismatching_settings_leave_the_front():
    pts = [(1e-4, 5.0, 0), (1e-5, 50.0, 0), (1e-6, 20.0, 0), (1e-7, 1.0, 3), (1e-8, 80.0, 0)]
    # 1e-5 costs more than the more accurate 1e-6: dominated; 1e-7 has more mismatches
    assert equal_error.front(pts) == [(1e-4, 5.0), (1e-6, 20.0), (1e-8, 80.0)]


def test_no_extrapolation_beyond_the_most_accurate_setting_and_a_bound_below_the_loosest():
    pts = [(1e-4, 5.0, 0), (1e-6, 20.0, 0)]
    assert equal_error.cost_at(pts, 1e-9) == (None, False)
    assert equal_error.cost_at(pts, 1e-2) == (5.0, False)  # the loosest is more accurate: a bound


def test_a_mismatch_every_setting_shares_does_not_empty_the_front():
    pts = [(1e-4, 5.0, 1), (1e-6, 20.0, 1), (1e-8, 10.0, 2)]
    assert equal_error.front(pts) == [(1e-4, 5.0), (1e-6, 20.0)]
