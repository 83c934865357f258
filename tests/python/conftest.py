import math

import pytest

import cgopt


@pytest.fixture
def paper_model():
    return cgopt.ModelParams()


@pytest.fixture
def tight():
    """Simulator parameters tight enough for Newton on the step-to-step map."""
    return cgopt.SimulatorParams(cgopt.IntegratorParams(rtol=1e-11, atol=1e-12))


def deg(x):
    return math.radians(x)
