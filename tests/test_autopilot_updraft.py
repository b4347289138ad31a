"""The vertical wind the autopilots plan the rest of the glide with
(mpc_parafoil.flight.glide_energy.expected_updraft): the mean over the time to go of a decaying
first-order gust, checked against a numerical integral of ``w exp(-t / tau)`` with
``tau = h / V`` (the low-altitude Dryden length scale ``L_w = h``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.flight.glide_energy import expected_updraft


@pytest.mark.parametrize("w, h, v, T", [(1.2, 40.0, 7.0, 10.0), (-0.8, 12.0, 6.0, 2.5),
                                        (0.5, 1.0, 9.0, 30.0), (2.0, 60.0, 5.0, 0.3)])
def test_mean_of_the_decaying_gust_over_the_time_to_go(w: float, h: float, v: float,
                                                       T: float) -> None:
    tau = max(h, 3.0) / v
    t = np.linspace(0.0, T, 20001)
    mean = float(np.trapezoid(w * np.exp(-t / tau), t)) / T
    assert expected_updraft(w, h, v, T) == pytest.approx(mean, rel=1e-5)  # trapezoid rule: ~2e-6


def test_limits() -> None:
    assert expected_updraft(1.5, 30.0, 7.0, 1e-9) == pytest.approx(1.5)  # now: the gust itself
    assert expected_updraft(1.5, 30.0, 7.0, math.inf) == 0.0  # never reached: not planned with
    assert expected_updraft(1.5, 30.0, 7.0, 0.0) == 1.5
    assert expected_updraft(0.0, 30.0, 7.0, 5.0) == 0.0  # calm air stays calm, bit for bit
