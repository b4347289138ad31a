"""Wind fields for the simulator: the WindField base, constant wind, shear and discrete gusts.

Every field is a frozen dataclass, validated on construction, with one method
``at(t, position) -> (3,)``: the velocity of the air (m/s) in inertial north-east-**up**
components at time ``t`` (s) and position ``(pN, pE, pU)`` (m, ``pU`` the altitude above the
ground). That is the interface :func:`~mpc_parafoil.simulation.simulate.simulate` accepts. Fields
compose with ``+`` into a :class:`CompositeWind`, the sum of its parts::

    wind = LogShear(4.0, 270.0) + DrydenTurbulence(level="light", seed=1, dt=0.01,
                                                   airspeed=9.0, duration=60.0,
                                                   release_altitude=150.0, sink_rate=3.0)

Directions are meteorological: ``from_deg`` is where the wind blows **from**, degrees clockwise
from north, so ``from_deg = 270`` (a westerly) moves the air towards +east.

The Dryden turbulence (:class:`~mpc_parafoil.world.turbulence.DrydenTurbulence`,
:func:`~mpc_parafoil.world.turbulence.dryden_parameters`, ``LEVELS``) lives in
:mod:`mpc_parafoil.world.turbulence`, which builds on the base here; this module re-exports those
names (imported on first use, so either module can be imported first) and :func:`wind_from_spec`
combines both. See ``docs/wind.md``.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, short_repr
from mpc_parafoil.errors import SimulationError, WindError
from mpc_parafoil.world._wind_common import (
    _DIRECTION,
    _SPEED,
    _altitude,
    _downwind,
    _set,
    _time,
    _validate,
)
from mpc_parafoil.world.turbulence import LEVELS, DrydenTurbulence, dryden_parameters
from mpc_parafoil.world.wind_base import FT, KNOT, CompositeWind, WindField

__all__ = [
    "FT",
    "KNOT",
    "LEVELS",
    "CompositeWind",
    "ConstantWind",
    "DrydenTurbulence",
    "LogShear",
    "OneMinusCosineGust",
    "PowerLawShear",
    "WindField",
    "WindSource",
    "dryden_parameters",
    "gusts",
    "wind_from_spec",
    "wind_function",
    "wind_source",
]

Array = npt.NDArray[np.float64]

@dataclass(frozen=True)
class ConstantWind(WindField):
    """Uniform, steady wind.

    Attributes
    ----------
    speed : float
        Horizontal wind speed, m/s (>= 0).
    from_deg : float
        Direction the wind blows from, deg clockwise from north, in [0, 360]
        (270 = from the west: the air moves towards +east).
    up : float
        Vertical air velocity, m/s, positive up (e.g. a thermal); default 0.
    """

    speed: float
    from_deg: float
    up: float = 0.0
    _neu: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _validate(self, {"speed": _SPEED, "from_deg": _DIRECTION,
                         "up": ("in m/s", lambda v: True)})
        _set(self, "_neu", self.speed * _downwind(self.from_deg) + np.array([0.0, 0.0, self.up]))

    @classmethod
    def from_neu(cls, velocity: npt.ArrayLike) -> ConstantWind:
        """The constant wind whose air velocity is ``velocity``.

        Parameters
        ----------
        velocity : (3,) array
            North, east, up velocity of the air, m/s. A zero horizontal part gives
            ``from_deg = 0``.

        Returns
        -------
        ConstantWind
        """
        v = np.asarray(velocity, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise WindError(f"ConstantWind.from_neu: expected 3 finite north-east-up components "
                            f"in m/s, got {np.asarray(velocity).tolist()}")
        speed = math.hypot(v[0], v[1])
        from_deg = math.degrees(math.atan2(-v[1], -v[0])) % 360.0 if speed > 0.0 else 0.0
        return cls(speed, from_deg, float(v[2]))

    def at(self, t: float, position: npt.ArrayLike) -> Array:
        return np.array(self._neu)


class _Shear(WindField):
    """Horizontal wind from ``from_deg`` whose speed depends on the altitude only."""

    from_deg: float
    _dir: Array

    @abstractmethod
    def speed(self, altitude: float) -> float:
        """Wind speed at an altitude.

        Parameters
        ----------
        altitude : float
            Altitude above the ground, m.

        Returns
        -------
        float
            Horizontal wind speed, m/s.
        """

    def at(self, t: float, position: npt.ArrayLike) -> Array:
        return self.speed(_altitude(position)) * self._dir


@dataclass(frozen=True)
class LogShear(_Shear):
    """Logarithmic boundary-layer profile (MIL-F-8785C), horizontal, from one direction.

    .. math::

        W(h) = W_\\mathrm{ref} \\frac{\\ln(h / z_0)}{\\ln(h_\\mathrm{ref} / z_0)}
        \\quad (h > z_0), \\qquad W(h) = 0 \\quad (h \\le z_0)

    with ``h`` the altitude ``position[2]`` (m above the ground).

    Attributes
    ----------
    speed_ref : float
        Wind speed at ``h_ref``, m/s (>= 0); with the default ``h_ref`` it is W20.
    from_deg : float
        Direction the wind blows from, deg clockwise from north, in [0, 360].
    h_ref : float
        Reference altitude, m (> z0); default 6.096 m = 20 ft.
    z0 : float
        Roughness length, m (> 0); default 0.0457 m (0.15 ft, MIL-F-8785C).
    """

    speed_ref: float
    from_deg: float
    h_ref: float = 20.0 * FT
    z0: float = 0.0457
    _dir: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _validate(self, {"speed_ref": _SPEED, "from_deg": _DIRECTION,
                         "z0": ("> 0 m", lambda v: v > 0.0),
                         "h_ref": (f"> z0 = {self.z0} m", lambda v: v > self.z0)})
        _set(self, "_dir", _downwind(self.from_deg))

    def speed(self, altitude: float) -> float:
        if altitude <= self.z0:
            return 0.0
        return self.speed_ref * math.log(altitude / self.z0) / math.log(self.h_ref / self.z0)


@dataclass(frozen=True)
class PowerLawShear(_Shear):
    """Power-law boundary-layer profile, horizontal, from one direction.

    .. math::

        W(h) = W_\\mathrm{ref} (h / h_\\mathrm{ref})^{p} \\quad (h > 0), \\qquad
        W(h) = 0 \\quad (h \\le 0)

    with ``h`` the altitude ``position[2]`` (m above the ground).

    Attributes
    ----------
    speed_ref : float
        Wind speed at ``h_ref``, m/s (>= 0).
    from_deg : float
        Direction the wind blows from, deg clockwise from north, in [0, 360].
    h_ref : float
        Reference altitude, m (> 0); default 6.096 m = 20 ft.
    exponent : float
        Exponent ``p`` in (0, 1]; default 1/7 (neutral boundary layer over open terrain).
    """

    speed_ref: float
    from_deg: float
    h_ref: float = 20.0 * FT
    exponent: float = 1.0 / 7.0
    _dir: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _validate(self, {"speed_ref": _SPEED, "from_deg": _DIRECTION,
                         "h_ref": ("> 0 m", lambda v: v > 0.0),
                         "exponent": ("in (0, 1]", lambda v: 0.0 < v <= 1.0)})
        _set(self, "_dir", _downwind(self.from_deg))

    def speed(self, altitude: float) -> float:
        if altitude <= 0.0:
            return 0.0
        return self.speed_ref * (altitude / self.h_ref) ** self.exponent


# ------------------------------------------------------------------------------------ gusts
@dataclass(frozen=True)
class OneMinusCosineGust(WindField):
    """Discrete "1 - cosine" gust in time.

    .. math::

        w(t) = \\frac{a}{2} \\left(1 - \\cos \\frac{2 \\pi (t - t_0)}{T}\\right)
        \\quad (t_0 \\le t \\le t_0 + T), \\qquad 0 \\text{ otherwise}

    The simulator samples the wind at its step times and holds it over the step, so ``length_s``
    should span many steps.

    Attributes
    ----------
    start : float
        Start time ``t_0``, s (>= 0).
    length_s : float
        Duration ``T``, s (> 0).
    amplitude : (3,) tuple
        Peak air velocity ``a`` (reached at mid-gust), north-east-up, m/s; any 3-sequence is
        accepted and stored as a tuple of floats.
    """

    start: float
    length_s: float
    amplitude: tuple[float, float, float]

    def __post_init__(self) -> None:
        _validate(self, {"start": (">= 0 s", lambda v: v >= 0.0),
                         "length_s": ("> 0 s", lambda v: v > 0.0)})
        a = float_array(self.amplitude)
        if a is None:
            raise WindError(f"OneMinusCosineGust.amplitude: expected 3 finite north-east-up "
                            f"components in m/s, got {short_repr(self.amplitude)}")
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise WindError(f"OneMinusCosineGust.amplitude: expected 3 finite north-east-up "
                            f"components in m/s, got {np.asarray(self.amplitude).tolist()}")
        _set(self, "amplitude", (float(a[0]), float(a[1]), float(a[2])))

    def at(self, t: float, position: npt.ArrayLike) -> Array:
        s = _time(t) - self.start
        if s < 0.0 or s > self.length_s:
            return np.zeros(3)
        return 0.5 * (1.0 - math.cos(2.0 * math.pi * s / self.length_s)) * np.array(
            self.amplitude
        )


def gusts(*specs: tuple[float, float, npt.ArrayLike]) -> CompositeWind:
    """Several 1 - cosine gusts as one field.

    Parameters
    ----------
    specs : tuple
        One ``(start, length_s, amplitude)`` positional argument per gust (see
        :class:`OneMinusCosineGust`).

    Returns
    -------
    CompositeWind

    Examples
    --------
    >>> g = gusts((5.0, 2.0, (0.0, 3.0, 0.0)), (20.0, 4.0, (0.0, 0.0, -1.5)))
    >>> g.at(6.0, (0.0, 0.0, 50.0)).tolist()
    [0.0, 3.0, 0.0]
    """
    if not specs:
        raise WindError("gusts: expected at least one (start, length_s, amplitude), got none")
    parts: list[WindField] = []
    for i, spec in enumerate(specs):
        if not isinstance(spec, tuple) or len(spec) != 3:
            raise WindError(f"gusts: expected (start, length_s, amplitude) triples, "
                            f"got {spec!r} at position {i}")
        parts.append(OneMinusCosineGust(spec[0], spec[1], spec[2]))  # type: ignore[arg-type]
    return CompositeWind(tuple(parts))


# ------------------------------------------------------------------------------ convenience
def wind_from_spec(
    speed: float = 0.0,
    from_deg: float = 0.0,
    shear: Literal["none", "log", "power"] = "none",
    turbulence: Literal["none", "light", "moderate", "severe"] = "none",
    seed: int | None = None,
    dt: float = 0.01,
    airspeed: float | None = None,
    duration: float | None = None,
    release_altitude: float | None = None,
    sink_rate: float | None = None,
) -> CompositeWind:
    """Mean wind (constant or sheared) plus optional Dryden turbulence, as one field.

    Parameters
    ----------
    speed : float
        Mean wind speed, m/s: everywhere (``shear="none"``) or at 20 ft (6.096 m) for shear.
    from_deg : float
        Direction the wind blows from, deg clockwise from north, in [0, 360]; also the ``u``
        axis of the turbulence.
    shear : {"none", "log", "power"}
        Constant wind, :class:`LogShear` or :class:`PowerLawShear` (1/7) with their defaults.
    turbulence : {"none", "light", "moderate", "severe"}
        Dryden turbulence level (:class:`DrydenTurbulence`), or none.
    seed : int or None
        Seed of the turbulence; required with turbulence.
    dt : float
        Turbulence sample step, s: the simulator's step.
    airspeed : float or None
        Filter airspeed ``V``, m/s; required with turbulence.
    duration : float or None
        Length of the turbulence realisation, s; required with turbulence.
    release_altitude : float or None
        Start of the nominal turbulence profile, m; required with turbulence.
    sink_rate : float or None
        Nominal sink rate of the profile, m/s; required with turbulence.

    Returns
    -------
    CompositeWind
        Mean wind first, then turbulence.
    """
    if shear == "none":
        parts: list[WindField] = [ConstantWind(speed, from_deg)]
    elif shear == "log":
        parts = [LogShear(speed, from_deg)]
    elif shear == "power":
        parts = [PowerLawShear(speed, from_deg)]
    else:
        raise WindError(f"shear: expected one of ['log', 'none', 'power'], got {shear!r}")
    if turbulence != "none":
        from mpc_parafoil.world.turbulence import (  # circular at module level
            LEVELS,
            DrydenTurbulence,
        )

        if turbulence not in LEVELS:
            raise WindError(f"turbulence: expected one of ['light', 'moderate', 'none', "
                            f"'severe'], got {turbulence!r}")
        given = {"seed": seed, "airspeed": airspeed, "duration": duration,
                 "release_altitude": release_altitude, "sink_rate": sink_rate}
        for name, value in given.items():
            if value is None:
                raise WindError(f"{name}: expected a value with turbulence={turbulence!r}, "
                                f"got None")
        parts.append(DrydenTurbulence(
            seed=seed, dt=dt, airspeed=airspeed, duration=duration,  # type: ignore[arg-type]
            release_altitude=release_altitude, sink_rate=sink_rate,  # type: ignore[arg-type]
            from_deg=from_deg, level=turbulence,
        ))
    return CompositeWind(tuple(parts))


@dataclass(frozen=True)
class WindSource:
    """Any accepted wind form, normalised: ``at(t, position) -> (3,)`` NEU m/s, and the vector
    when the wind is constant (the simulator's fast path).

    Attributes
    ----------
    at : callable
        ``at(t, position) -> (3,) array``: the wind at time ``t`` (s) and NEU position (m).
    constant : (3,) array or None
        The wind when it is one constant vector, else ``None``.
    """

    at: Callable[[float, npt.NDArray[np.float64]], npt.NDArray[np.float64]]
    constant: npt.NDArray[np.float64] | None = None


def wind_source(wind: Any) -> WindSource:
    """Normalise a wind given as ``None`` (still air), a (3,) vector, a callable
    ``w(t, position)`` or a :class:`WindField` (any object with ``at(t, position)``).

    Parameters
    ----------
    wind : None, (3,) array, callable or object with ``at(t, position)``
        North-east-up wind, m/s.

    Raises
    ------
    SimulationError
        If a vector is not 3 finite components.
    """
    if wind is None:
        const = np.zeros(3)
        return WindSource(lambda t, pos: const, const)
    if hasattr(wind, "at"):
        return WindSource(lambda t, pos: np.asarray(wind.at(t, pos), dtype=float))
    if callable(wind):
        return WindSource(lambda t, pos: np.asarray(wind(t, pos), dtype=float))
    const = np.asarray(wind, dtype=float).ravel()
    if const.size != 3 or not np.all(np.isfinite(const)):
        raise SimulationError(f"wind: expected 3 finite north-east-up components in m/s, "
                              f"got {np.asarray(wind).tolist()}")
    return WindSource(lambda t, pos: const, const)


def wind_function(wind: Any) -> tuple[Callable[[float, Array], Array], Array | None]:
    """Any accepted wind form as ``w(t, position) -> (3,)``, plus the vector when constant
    (:func:`wind_source`, as a pair).

    Parameters
    ----------
    wind : None, (3,) array, callable or object with ``at(t, position)``
        North-east-up wind, m/s.
    """
    source = wind_source(wind)
    return source.at, source.constant
