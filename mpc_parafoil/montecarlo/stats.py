r"""Statistics of a study: circular error probable, hit rates, and their confidence intervals.

* CEP50 and CEP90 are the 50 % and 90 % quantiles of the miss distances (linear interpolation
  between order statistics, :func:`numpy.quantile`'s default). Their 95 % intervals are
  percentile bootstraps: ``B`` resamples with replacement, from a generator seeded explicitly.
* A hit rate's 95 % interval is the Wilson score interval

  .. math::

     \frac{\hat p + \frac{z^2}{2n} \pm z \sqrt{\frac{\hat p (1 - \hat p)}{n}
     + \frac{z^2}{4 n^2}}}{1 + \frac{z^2}{n}}, \qquad z = 1.959964,

  which stays inside [0, 1] and is sensible at 0 or n hits, unlike the normal approximation.
* The difference of two hit rates has Newcombe's hybrid score interval (his method 10), built
  from the two Wilson intervals ``[l_i, u_i]`` around ``p_i``:

  .. math::

     p_1 - p_2 - \sqrt{(p_1 - l_1)^2 + (u_2 - p_2)^2}, \quad
     p_1 - p_2 + \sqrt{(u_1 - p_1)^2 + (p_2 - l_2)^2}.

  It treats the two groups as independent, which is conservative when they fly the same
  seeds (positively correlated outcomes).
* A comparison of two controllers uses the drops both flew (same seeds: common random numbers)
  and a paired bootstrap of the difference of a quantile, resampling the pairs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import StudyError

__all__ = ["Z95", "bootstrap_quantile", "newcombe_difference", "paired_quantile_difference",
           "wilson_interval"]

Z95 = 1.959963984540054
"""Two-sided 95 % standard normal quantile."""

Array = npt.NDArray[np.float64]


def wilson_interval(hits: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    hits : int
        Successes, ``0 <= hits <= n``.
    n : int
        Trials; ``n = 0`` gives ``(nan, nan)``.
    z : float
        Standard normal quantile (default: 95 % two-sided).

    Returns
    -------
    (low, high) : tuple of float
    """
    if not 0 <= hits <= n:
        raise StudyError(f"wilson_interval: expected 0 <= hits <= n, got hits = {hits}, n = {n}")
    if n == 0:
        return math.nan, math.nan
    p = hits / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    low = 0.0 if hits == 0 else max(0.0, centre - half)
    high = 1.0 if hits == n else min(1.0, centre + half)
    return low, high


def newcombe_difference(hits_1: int, n_1: int, hits_2: int, n_2: int,
                        z: float = Z95) -> tuple[float, float, float]:
    """Difference of two hit rates ``p_1 - p_2`` with Newcombe's hybrid score interval.

    Parameters
    ----------
    hits_1, n_1 : int
        Successes and trials of the first group.
    hits_2, n_2 : int
        Successes and trials of the second group.
    z : float
        Standard normal quantile (default: 95 % two-sided).

    Returns
    -------
    (difference, low, high) : tuple of float
        ``nan`` when a group has no trials.
    """
    if n_1 == 0 or n_2 == 0:
        return math.nan, math.nan, math.nan
    p1, p2 = hits_1 / n_1, hits_2 / n_2
    l1, u1 = wilson_interval(hits_1, n_1, z)
    l2, u2 = wilson_interval(hits_2, n_2, z)
    d = p1 - p2
    return d, d - math.hypot(p1 - l1, u2 - p2), d + math.hypot(u1 - p1, p2 - l2)


def bootstrap_quantile(values: Sequence[float] | Array, q: float, seed: int,
                       resamples: int = 2000, level: float = 0.95
                       ) -> tuple[float, float, float]:
    """A quantile and its percentile-bootstrap interval.

    Parameters
    ----------
    values : sequence of float
        Finite samples (e.g. miss distances, m).
    q : float
        Quantile in [0, 1] (0.5 for CEP50).
    seed : int
        Seed of the resampling generator.
    resamples : int
        Bootstrap resamples ``B``.
    level : float
        Coverage of the interval.

    Returns
    -------
    (estimate, low, high) : tuple of float
        NaN for no samples; the interval collapses to the estimate for one sample.
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    estimate = float(np.quantile(x, q))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(resamples, x.size))
    boot = np.quantile(x[idx], q, axis=1)
    tail = (1.0 - level) / 2.0
    return estimate, float(np.quantile(boot, tail)), float(np.quantile(boot, 1.0 - tail))


def paired_quantile_difference(a: Sequence[float] | Array, b: Sequence[float] | Array,
                               q: float, seed: int, resamples: int = 2000,
                               level: float = 0.95) -> tuple[float, float, float]:
    """``quantile(a) - quantile(b)`` over paired samples, with a paired-bootstrap interval.

    Parameters
    ----------
    a, b : sequence of float
        Paired samples (same length; pair ``k`` flew the same seed).
    q : float
        Quantile in [0, 1].
    seed : int
        Seed of the resampling generator.
    resamples : int
        Bootstrap resamples of the pairs.
    level : float
        Coverage of the interval.

    Returns
    -------
    (difference, low, high) : tuple of float
    """
    xa, xb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if xa.shape != xb.shape:
        raise StudyError(f"paired_quantile_difference: expected samples of the same length, "
                         f"got {xa.size} and {xb.size}")
    if xa.size == 0:
        return math.nan, math.nan, math.nan
    diff = float(np.quantile(xa, q) - np.quantile(xb, q))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, xa.size, size=(resamples, xa.size))
    boot = np.quantile(xa[idx], q, axis=1) - np.quantile(xb[idx], q, axis=1)
    tail = (1.0 - level) / 2.0
    return diff, float(np.quantile(boot, tail)), float(np.quantile(boot, 1.0 - tail))
