"""The feasibility maps' tube test (studies/feasibility.py, issue 36 item 4) against a case with a known answer."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_SPEC = importlib.util.spec_from_file_location(
    "feasibility", Path(__file__).resolve().parents[1] / "studies" / "feasibility.py"
)
feasibility = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(feasibility)


@pytest.mark.parametrize(("slope", "band"), [(2.0, 0.1), (1.0, 0.0), (0.5, 3.0)])
def test_the_tube_speed_of_a_ramp(slope, band):
    """A stroke ramp s* = a t over T inside a band b: the slowest path starts at the band's top and ends at its
    bottom, so it needs v = max(a - 2 b / T, 0); the bisection finds it."""
    za = np.linspace(0.0, 10.0, 41)  # deg; at 1 deg/s the times are the zeniths
    s_star = slope * za[:, None] * np.ones((1, 3))
    v = feasibility._tube_speed(s_star, band, za, 1.0, slope)
    assert v == pytest.approx(max(slope - 2 * band / 10.0, 0.0), rel=1e-9, abs=1e-12)
