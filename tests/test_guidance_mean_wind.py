"""The mean-wind estimator for guidance (mpc_parafoil.guidance.mean_wind).

Expected values follow from the filter's definition (a first-order low-pass, exactly
discretised): the error to a constant wind decays as ``exp(-t / tau)``, and a gust pulse of
height ``g`` and length ``T`` moves the estimate by ``g (1 - exp(-T / tau))`` at most.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.mean_wind import MeanWindEstimator, MeanWindSettings

TAU = 20.0


def _run(samples, dt=0.05, initial=None):  # type: ignore[no-untyped-def]
    est = MeanWindEstimator(MeanWindSettings(TAU), initial=initial)
    out = [est.update(k * dt, w) for k, w in enumerate(samples)]
    return np.array(out)


def test_converges_to_a_constant_wind_at_the_filter_rate() -> None:
    w = np.array([2.0, -3.0, 0.0])
    n = int(3 * TAU / 0.05) + 1
    out = _run([w] * n, initial=[0.0, 0.0, 0.0])
    t = 0.05 * np.arange(n)
    expected = w[None, :2] * (1.0 - np.exp(-t[:, None] / TAU))
    assert np.max(np.abs(out[:, :2] - expected)) < 1e-9
    assert np.linalg.norm(out[-1] - w) < 0.05 * np.linalg.norm(w)


def test_irregular_sample_spacing_gives_the_same_decay() -> None:
    est = MeanWindEstimator(MeanWindSettings(TAU), initial=[0.0, 0.0, 0.0])
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.5, 200))
    for tk in t:
        out = est.update(float(tk), [1.0, 0.0, 0.0])
    assert out[0] == pytest.approx(1.0 - math.exp(-(t[-1] - t[0]) / TAU), rel=1e-12)


def test_rejects_a_gust() -> None:
    base, gust, length = np.array([3.0, 0.0, 0.0]), np.array([0.0, 3.0, 0.0]), 2.0
    dt = 0.05
    t = dt * np.arange(int(60.0 / dt))
    samples = [base + (gust if 30.0 <= tk < 30.0 + length else 0.0) for tk in t]
    out = _run(samples, dt=dt, initial=base)
    bound = 3.0 * (1.0 - math.exp(-length / TAU))
    assert np.max(np.abs(out[:, 1])) <= bound + 1e-9
    assert np.max(np.abs(out[:, 1])) > 0.9 * bound  # it does respond, by the predicted amount
    assert np.max(np.abs(out[:, 0] - 3.0)) < 1e-12


def test_ignores_vertical_wind() -> None:
    rng = np.random.default_rng(7)
    samples = [np.array([1.0, 1.0, u]) for u in rng.normal(0.0, 2.0, 500)]
    with_vertical = _run(samples)
    without = _run([np.array([1.0, 1.0, 0.0])] * 500)
    assert np.all(with_vertical[:, 2] == 0.0)
    assert np.array_equal(with_vertical, without)


def test_errors() -> None:
    with pytest.raises(GuidanceError, match="time_constant"):
        MeanWindSettings(0.0)
    est = MeanWindEstimator()
    est.update(1.0, [1.0, 0.0, 0.0])
    with pytest.raises(GuidanceError, match="expected a finite time"):
        est.update(0.5, [1.0, 0.0, 0.0])
    with pytest.raises(GuidanceError, match="wind_sample"):
        est.update(2.0, [1.0, 0.0])
