"""MIL-F-8785C low-altitude Dryden turbulence (h < 1000 ft) as a wind field.

:class:`DrydenTurbulence` realises the three Dryden filters in time along a *nominal* descent
profile (Taylor's frozen-turbulence hypothesis with the filters' airspeed), not from the vehicle's
actual altitude, on the simulator's time grid; :func:`dryden_parameters` gives the intensities and
scale lengths. The filters are discretized exactly (first order in closed form, second order by
Van Loan), so each sample keeps the stationary variance at any step. The field composes with the
other fields of :mod:`mpc_parafoil.world.wind` by ``+``, which also re-exports the public names
here. See ``docs/wind.md``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import WindError
from mpc_parafoil.world._wind_common import _DIRECTION, _SPEED, _downwind, _set, _time, _validate
from mpc_parafoil.world.wind_base import FT, KNOT, WindField

__all__ = ["LEVELS", "DrydenTurbulence", "dryden_parameters"]

Array = npt.NDArray[np.float64]
Level = Literal["light", "moderate", "severe"]

LEVELS: dict[str, float] = {"light": 15.0 * KNOT, "moderate": 30.0 * KNOT, "severe": 45.0 * KNOT}
"""W20 (wind speed at 20 ft, m/s) of each MIL-F-8785C turbulence level: 15, 30, 45 kt."""
LOW_ALTITUDE_LIMIT = 1000.0 * FT
"""Upper limit of the low-altitude Dryden model, m (1000 ft)."""
MIN_ALTITUDE = 10.0 * FT
"""Altitude floor of the turbulence formulas, m (10 ft): below it the 10 ft values are used."""
MAX_SAMPLES = 5_000_000
"""Largest turbulence grid, samples (``duration / dt``)."""
_GRID_TOL = 1e-9  # a time within this fraction of a step of a grid point is on it


def dryden_parameters(altitude: npt.ArrayLike, w20: float) -> tuple[Array, Array]:
    """MIL-F-8785C low-altitude Dryden intensities and scale lengths.

    With ``h`` in feet, floored at 10 ft,

    .. math::

        L_w = h, \\quad L_u = L_v = \\frac{h}{(0.177 + 0.000823 h)^{1.2}}, \\quad
        \\sigma_w = 0.1 W_{20}, \\quad \\sigma_u = \\sigma_v
        = \\frac{\\sigma_w}{(0.177 + 0.000823 h)^{0.4}}

    Parameters
    ----------
    altitude : float or (K,) array
        Altitude above the ground, m (converted to ft inside; at most 1000 ft is meant).
    w20 : float
        Wind speed at 20 ft, m/s.

    Returns
    -------
    sigma : (..., 3) array
        ``sigma_u, sigma_v, sigma_w``, m/s.
    length : (..., 3) array
        ``L_u, L_v, L_w``, m.
    """
    h_ft = np.maximum(np.asarray(altitude, dtype=float), MIN_ALTITUDE) / FT
    d = 0.177 + 0.000823 * h_ft
    l_uv = h_ft / d**1.2 * FT
    sigma_w = 0.1 * w20 * np.ones_like(h_ft)
    sigma_uv = sigma_w / d**0.4
    sigma = np.stack([sigma_uv, sigma_uv, sigma_w], axis=-1)
    length = np.stack([l_uv, l_uv, h_ft * FT], axis=-1)
    return sigma, length


def _first_order(delta: Array) -> tuple[Array, Array]:
    """Exact discretization of ``x' = -x + sqrt(2) n`` (unit white noise) over ``delta``.

    Returns ``(a, s)``: ``x+ = a x + s z``, ``z ~ N(0, 1)``; the stationary variance 1 is kept.
    """
    return np.exp(-delta), np.sqrt(-np.expm1(-2.0 * delta))


def _second_order(delta: Array) -> tuple[Array, Array, Array, Array]:
    """Exact (Van Loan) discretization of ``x1' = -x1 + n, x2' = x1 - x2`` over ``delta``.

    ``Ad = exp(-delta) [[1, 0], [delta, 1]]`` and the noise covariance
    ``Qd = int_0^delta exp(A s) B B^T exp(A^T s) ds`` has the closed form
    ``Qd_ij = int_0^delta s^(i+j) exp(-2 s) ds = (i+j)! / 2^(i+j+1) P(i+j+1, 2 delta)``
    (``P`` the regularized lower incomplete gamma function, accurate for small arguments).
    Returns ``(a, l11, l21, l22)``, ``a = exp(-delta)`` and the Cholesky factor of ``Qd``.
    """
    from scipy.special import gammainc  # deferred: keeps the package import fast

    q11 = 0.5 * gammainc(1.0, 2.0 * delta)
    q12 = 0.25 * gammainc(2.0, 2.0 * delta)
    q22 = 0.25 * gammainc(3.0, 2.0 * delta)
    l11 = np.sqrt(q11)
    l21 = q12 / l11
    l22 = np.sqrt(np.maximum(q22 - l21 * l21, 0.0))
    return np.exp(-delta), l11, l21, l22


_P2 = np.array([[0.5, 0.25], [0.25, 0.25]])
"""Stationary covariance of the second-order filter state."""
_C2 = (math.sqrt(3.0), 1.0 - math.sqrt(3.0))
"""Output map: ``(1 + sqrt(3) s) / (1 + s)^2 = sqrt(3) x1 + (1 - sqrt(3)) x2``."""


def _realise(z: Array, du: Array, dw: Array) -> Array:
    """Unit-variance filter outputs (u, v, w) on the grid from noise ``z`` ``(N + 1, 5)``.

    ``du``, ``dw`` are the normalized steps ``dt V / L`` of the u/v and w filters, ``(N,)``.
    """
    n = z.shape[0]
    au, su = _first_order(du)
    av, v11, v21, v22 = _second_order(du)
    aw, w11, w21, w22 = _second_order(dw)
    c1, c2 = _C2
    r = math.sqrt(0.5)  # Cholesky of _P2: [[r, 0], [r / 2, r / 2]]
    zu, z1, z2, z3, z4 = (z[:, j].tolist() for j in range(5))
    out = np.empty((n, 3))
    xu = zu[0]
    x1, x2 = r * z1[0], 0.5 * r * (z1[0] + z2[0])
    y1, y2 = r * z3[0], 0.5 * r * (z3[0] + z4[0])
    ou, ov, ow = [xu], [c1 * x1 + c2 * x2], [c1 * y1 + c2 * y2]
    coef = zip(au.tolist(), su.tolist(), av.tolist(), v11.tolist(), v21.tolist(), v22.tolist(),
               du.tolist(), aw.tolist(), w11.tolist(), w21.tolist(), w22.tolist(), dw.tolist(),
               strict=True)
    for k, (a0, s0, a1, l11, l21, l22, d1, a2, m11, m21, m22, d2) in enumerate(coef, start=1):
        xu = a0 * xu + s0 * zu[k]
        x1, x2 = a1 * x1 + l11 * z1[k], a1 * (d1 * x1 + x2) + l21 * z1[k] + l22 * z2[k]
        y1, y2 = a2 * y1 + m11 * z3[k], a2 * (d2 * y1 + y2) + m21 * z3[k] + m22 * z4[k]
        ou.append(xu)
        ov.append(c1 * x1 + c2 * x2)
        ow.append(c1 * y1 + c2 * y2)
    out[:, 0], out[:, 1], out[:, 2] = ou, ov, ow
    return out


@dataclass(frozen=True, kw_only=True)
class DrydenTurbulence(WindField):
    """MIL-F-8785C low-altitude Dryden turbulence, precomputed on a time grid.

    Transfer functions (``V`` = ``airspeed``, ``s`` in rad/s), with the intensities ``sigma``
    and scale lengths ``L`` of :func:`dryden_parameters`:

    .. math::

        H_u = \\sigma_u \\sqrt{\\frac{2 L_u}{\\pi V}} \\frac{1}{1 + L_u s / V}, \\quad
        H_v = \\sigma_v \\sqrt{\\frac{L_v}{\\pi V}}
        \\frac{1 + \\sqrt{3} L_v s / V}{(1 + L_v s / V)^2}, \\quad
        H_w \\text{ likewise with } L_w, \\sigma_w.

    PSD convention: ``|H|^2`` is the Dryden PSD one-sided in angular frequency,
    ``Phi_u(omega) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u omega / V)^2)`` with
    ``int_0^inf Phi dω = sigma^2``; the filters are therefore driven by white noise of two-sided
    intensity ``pi`` (equivalently ``sqrt(pi) H`` by unit white noise), so that the realised
    variances equal ``sigma^2``.

    Realisation: along the nominal profile ``h(t) = max(release_altitude - sink_rate t, 10 ft)``
    each filter is written in the normalized time ``tau = V t / L`` with a unit-variance output,
    discretized exactly (Van Loan) over each step ``dt V / L`` (``L`` at the step's midpoint
    altitude) and scaled by ``sigma(h(t_k))``. The discrete filters keep the stationary state
    covariance exactly and start from it, so every sample has variance ``sigma(h(t_k))^2`` at any
    ``dt``. Samples exist at ``t_k = k dt`` for ``k = 0 .. ceil(duration / dt)``, driven by
    ``numpy.random.default_rng(seed)``: the field is a pure function of (seed, parameters, t), and
    a longer ``duration`` extends the same realisation.

    The turbulence is generated **in time along the nominal descent** (Taylor's frozen-turbulence
    hypothesis with the filters' ``V``), not from the vehicle's actual altitude or position:
    ``at`` ignores ``position``.

    Axes: ``u`` along the mean wind, pointing downwind of ``from_deg``; ``v`` horizontal, 90 deg
    clockwise (seen from above) from ``u``; ``w`` vertical, up positive in the output.

    Attributes
    ----------
    seed : int
        Seed of the white noise (>= 0).
    dt : float
        Sample step, s: the simulator's step. Must satisfy ``0 < dt <= pi L_min / V`` (Nyquist
        frequency at or above the fastest filter corner ``V / L_min``).
    airspeed : float
        ``V`` of the filters, m/s (> 0).
    duration : float
        Length of the realisation, s (> 0); ``at`` beyond it is an error.
    release_altitude : float
        Start of the nominal profile, m above the ground, in (0, 304.8] (1000 ft).
    sink_rate : float
        Nominal sink rate of the profile, m/s (>= 0; 0 = constant altitude).
    from_deg : float
        Direction the mean wind blows from, deg clockwise from north, in [0, 360]; fixes the
        ``u`` axis. Default 0.
    level : {"light", "moderate", "severe"} or None
        Intensity level: W20 = 15, 30 or 45 kt. Give exactly one of ``level`` and ``w20``.
    w20 : float or None
        Wind speed at 20 ft, m/s (>= 0), instead of ``level``.
    """

    seed: int
    dt: float
    airspeed: float
    duration: float
    release_altitude: float
    sink_rate: float
    from_deg: float = 0.0
    level: Level | None = None
    w20: float | None = None
    _t: Array = field(init=False, repr=False, compare=False)
    _h: Array = field(init=False, repr=False, compare=False)
    _uvw: Array = field(init=False, repr=False, compare=False)
    _neu: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        own = "DrydenTurbulence"
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) \
                or self.seed < 0:
            raise WindError(f"{own}.seed: expected an integer >= 0, got {self.seed!r}")
        _set(self, "seed", int(self.seed))
        _validate(self, {
            "airspeed": ("> 0 m/s", lambda v: v > 0.0),
            "duration": ("> 0 s", lambda v: v > 0.0),
            "release_altitude": (f"in (0, {LOW_ALTITUDE_LIMIT:.1f}] m (low-altitude model, "
                                 f"h <= 1000 ft)", lambda v: 0.0 < v <= LOW_ALTITUDE_LIMIT),
            "sink_rate": (">= 0 m/s", lambda v: v >= 0.0),
            "from_deg": _DIRECTION,
            "dt": ("> 0 s", lambda v: v > 0.0),
        })
        if (self.level is None) == (self.w20 is None):
            raise WindError(f"{own}: expected exactly one of level and w20, got "
                            f"level={self.level!r}, w20={self.w20!r}")
        if self.level is not None:
            if not isinstance(self.level, str) or self.level not in LEVELS:
                raise WindError(f"{own}.level: expected one of {sorted(LEVELS)}, "
                                f"got {self.level!r}")
            w20 = LEVELS[self.level]
        else:
            _validate(self, {"w20": _SPEED})
            w20 = float(self.w20)
        dt = self.dt
        n = math.ceil(self.duration / dt - _GRID_TOL)
        if n > MAX_SAMPLES:
            raise WindError(f"{own}: expected duration / dt <= {MAX_SAMPLES} samples, got {n} "
                            f"(duration = {self.duration} s, dt = {dt} s)")
        t = dt * np.arange(n + 1)
        h = np.maximum(self.release_altitude - self.sink_rate * t, MIN_ALTITUDE)
        l_min = float(h.min())  # L_w = h is the smallest scale length (L_u >= L_w below 1000 ft)
        limit = math.pi * l_min / self.airspeed
        if dt > limit:
            raise WindError(f"{own}.dt: expected <= pi L_min / V = {limit:.4g} s (L_min = "
                            f"{l_min:.4g} m, V = {self.airspeed} m/s), got {dt}")
        sigma, _ = dryden_parameters(h, w20)
        h_mid = np.maximum(self.release_altitude - self.sink_rate * (t[:-1] + 0.5 * dt),
                           MIN_ALTITUDE)
        _, length = dryden_parameters(h_mid, w20)
        step = dt * self.airspeed / length
        z = np.random.default_rng(self.seed).standard_normal((n + 1, 5))
        uvw = sigma * _realise(z, step[:, 0], step[:, 2])
        d = _downwind(self.from_deg)
        axes = np.array([d, [-d[1], d[0], 0.0], [0.0, 0.0, 1.0]])  # rows: u, v, w in NEU
        neu = uvw @ axes
        for name, arr in (("_t", t), ("_h", h), ("_uvw", uvw), ("_neu", neu)):
            arr.setflags(write=False)
            _set(self, name, arr)

    @property
    def w20_value(self) -> float:
        """W20 in use, m/s (from ``level`` or ``w20``)."""
        return LEVELS[self.level] if self.level is not None else float(self.w20 or 0.0)

    @property
    def times(self) -> Array:
        """Sample times ``k dt``, s, read-only ``(N + 1,)``."""
        return self._t

    @property
    def altitudes(self) -> Array:
        """Nominal profile altitude at each sample, m, read-only ``(N + 1,)``."""
        return self._h

    @property
    def uvw(self) -> Array:
        """Samples along-wind, cross-wind and up (u, v, w), m/s, read-only ``(N + 1, 3)``."""
        return self._uvw

    @property
    def neu(self) -> Array:
        """Samples in north-east-up components, m/s, read-only ``(N + 1, 3)``."""
        return self._neu

    def at(self, t: float, position: npt.ArrayLike) -> Array:
        """The sample of the step containing ``t``, north-east-up, m/s.

        Parameters
        ----------
        t : float
            Time, s, in ``[0, duration]``; a time less than 1e-9 steps before a grid point
            counts as that grid point.
        position : (3,) array
            North, east, up position, m; unused (the turbulence follows the nominal profile).

        Returns
        -------
        (3,) array
        """
        tt = _time(t)
        k = math.floor(tt / self.dt + _GRID_TOL)
        if k < 0 or tt > self.duration + _GRID_TOL * self.dt:
            raise WindError(f"t: expected 0 <= t <= duration = {self.duration} s, got {tt}")
        return np.array(self._neu[k])
