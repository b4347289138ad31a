"""Performance tables from trim sweeps: the glide polar and the steady-turn envelope.

:func:`glide_polar` trims straight glides over a range of symmetric brake ``delta_s``;
:func:`turn_performance` trims steady turns over a range of asymmetric brake ``delta_a`` at one
``delta_s``. Both sweep by continuation: each trim starts from its neighbour (``trim(...,
guess=previous)``), turns sweeping outward from the straight glide ``delta_a = 0``, and a gap
wider than :data:`MAX_STEP` between requested values is bridged by unrecorded intermediate trims.
Every row is a :class:`~mpc_parafoil.analysis.trim.TrimPoint` of the same model, so the tables
inherit its residual (max-abs of the trimmed derivatives, ~1e-12).

The guidance layer reads its feasibility limits from these objects: the reachable glide ratio
and sink rate (:meth:`GlidePolar.glide_ratio_range`, :meth:`GlidePolar.sink_rate_range`), the
brake that gives a wanted glide ratio (:meth:`GlidePolar.brake_for_glide_ratio`) and the
tightest turn (:meth:`TurnPerformance.max_turn_rate`, :meth:`TurnPerformance.min_turn_radius`).

Errors: malformed requests (brakes out of range, not increasing, empty; a glide ratio outside
the polar) raise :class:`~mpc_parafoil.errors.ModelError`; a sweep point without a steady flight
raises :class:`~mpc_parafoil.errors.TrimError`. In particular ``seed6`` has no side force, so no
steady turn exists in that formulation: :func:`turn_performance` raises ``TrimError`` at the
first non-zero ``delta_a`` instead of returning rows marked infeasible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.trim import TrimPoint, trim
from mpc_parafoil.errors import ModelError, TrimError
from mpc_parafoil.model import ParafoilModel

__all__ = [
    "DEFAULT_AILERONS",
    "DEFAULT_BRAKES",
    "MAX_STEP",
    "GlidePolar",
    "TurnPerformance",
    "glide_polar",
    "turn_performance",
]

Array = npt.NDArray[np.float64]

DEFAULT_BRAKES: tuple[float, ...] = tuple(float(v) for v in np.linspace(0.0, 1.0, 11).round(12))
"""Default symmetric brake settings of :func:`glide_polar`: 0, 0.1, ..., 1."""

DEFAULT_AILERONS: tuple[float, ...] = tuple(float(v) for v in np.linspace(-1.0, 1.0, 21).round(12))
"""Default asymmetric brake settings of :func:`turn_performance`: -1, -0.9, ..., 1."""

MAX_STEP = 0.125
"""Largest input increment of one continuation step (the trim solver's own, 1/8)."""


def _clean(value: float) -> float | None:
    """A JSON-ready float: ``None`` for NaN and inf."""
    return float(value) if math.isfinite(value) else None


def _as_trims(owner: str, trims: Any) -> tuple[TrimPoint, ...]:
    try:
        return tuple(trims)
    except TypeError:
        raise ModelError(f"{owner}.trims: expected a sequence of TrimPoint, "
                         f"got {type(trims).__name__}") from None


def _check_trims(owner: str, trims: Sequence[TrimPoint], swept: int) -> None:
    """Validate the rows of a table: trim points of one model, swept input strictly increasing."""
    if not trims:
        raise ModelError(f"{owner}.trims: expected at least one TrimPoint, got none")
    for k, tp in enumerate(trims):
        if not isinstance(tp, TrimPoint):
            raise ModelError(f"{owner}.trims[{k}]: expected a TrimPoint, got {type(tp).__name__}")
    first = trims[0]
    for k, tp in enumerate(trims):
        if (tp.formulation, tp.vehicle) != (first.formulation, first.vehicle):
            raise ModelError(
                f"{owner}.trims[{k}]: expected a trim of {first.formulation} on "
                f"{first.vehicle}, got one of {tp.formulation} on {tp.vehicle}"
            )
    values = np.array([tp.u[swept] for tp in trims])
    if np.any(np.diff(values) <= 0.0):
        name = ("delta_s", "delta_a")[swept]
        raise ModelError(
            f"{owner}.trims: expected strictly increasing {name}, got {values.tolist()}"
        )


def _check_sweep(name: str, values: npt.ArrayLike, low: float, high: float) -> Array:
    """Validate a requested sweep: a non-empty, finite, strictly increasing 1-D array in range."""
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{name}: expected a sequence of numbers, got {values!r}") from None
    if arr.ndim != 1:
        raise ModelError(f"{name}: expected a 1-D sequence, got shape {arr.shape}")
    if arr.size == 0:
        raise ModelError(f"{name}: expected at least one value, got none")
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{name}: expected finite values, got {arr.tolist()}")
    if np.any(arr < low) or np.any(arr > high):
        raise ModelError(f"{name}: expected values in [{low:g}, {high:g}], got {arr.tolist()}")
    if np.any(np.diff(arr) <= 0.0):
        raise ModelError(f"{name}: expected strictly increasing values, got {arr.tolist()}")
    return arr


def _continue(
    model: ParafoilModel, start: TrimPoint, target: float, swept: int
) -> TrimPoint:
    """Trim at ``target`` of input ``swept`` by continuation from the neighbouring ``start``."""
    fixed = start.u.copy()
    gap = target - float(start.u[swept])
    steps = max(1, math.ceil(abs(gap) / MAX_STEP - 1e-9))
    point = start
    for value in np.linspace(float(start.u[swept]), target, steps + 1)[1:]:
        fixed[swept] = value  # linspace ends exactly on target
        point = trim(model, float(fixed[0]), float(fixed[1]), guess=point)
    return point


class _TrimRows:
    """Columns common to a table of trims (``self.trims``)."""

    trims: tuple[TrimPoint, ...]

    def __len__(self) -> int:
        return len(self.trims)

    @property
    def formulation(self) -> str:
        """Formulation the table was trimmed on."""
        return self.trims[0].formulation

    @property
    def vehicle(self) -> str:
        """Name of the vehicle."""
        return self.trims[0].vehicle

    @property
    def airspeed(self) -> Array:
        """Canopy airspeed, m/s."""
        return np.array([tp.airspeed for tp in self.trims])

    @property
    def horizontal_speed(self) -> Array:
        """Horizontal speed over the ground in still air, m/s."""
        return np.array([tp.horizontal_speed for tp in self.trims])

    @property
    def sink_rate(self) -> Array:
        """Descent rate, m/s (positive down)."""
        return np.array([tp.sink_rate for tp in self.trims])


@dataclass(frozen=True, eq=False)
class GlidePolar(_TrimRows):
    """Straight glides in still air over symmetric brake: the vehicle's glide polar.

    The rows are the trim points themselves; every column is read from them.

    Attributes
    ----------
    trims : tuple of TrimPoint
        Straight glides (``delta_a = 0``) of one model, ``delta_s`` strictly increasing.
    """

    trims: tuple[TrimPoint, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "trims", _as_trims("GlidePolar", self.trims))
        _check_trims("GlidePolar", self.trims, 0)
        for k, tp in enumerate(self.trims):
            if tp.u[1] != 0.0:
                raise ModelError(f"GlidePolar.trims[{k}]: expected a straight glide "
                                 f"(delta_a = 0), got delta_a = {tp.u[1]:g}")

    @property
    def delta_s(self) -> Array:
        """Symmetric brake of each row, dimensionless in [0, 1]."""
        return np.array([tp.u[0] for tp in self.trims])

    @property
    def glide_ratio(self) -> Array:
        """Horizontal over vertical speed."""
        return np.array([tp.glide_ratio for tp in self.trims])

    @property
    def theta(self) -> Array:
        """Pitch angle of the body, rad (positive nose up)."""
        return np.array([tp.x[4] for tp in self.trims])

    @property
    def alpha(self) -> Array:
        """Canopy angle of attack from the chord, rad."""
        return np.array([tp.alpha for tp in self.trims])

    def glide_ratio_range(self) -> tuple[float, float]:
        """Smallest and largest glide ratio over the brake range (sampled), ``(min, max)``."""
        g = self.glide_ratio
        return float(g.min()), float(g.max())

    def sink_rate_range(self) -> tuple[float, float]:
        """Smallest and largest sink rate over the brake range (sampled), m/s, ``(min, max)``."""
        s = self.sink_rate
        return float(s.min()), float(s.max())

    def airspeed_range(self) -> tuple[float, float]:
        """Smallest and largest canopy airspeed over the brake range (sampled), m/s."""
        v = self.airspeed
        return float(v.min()), float(v.max())

    def brake_for_glide_ratio(self, glide_ratio: float) -> float:
        """Symmetric brake that gives a glide ratio, interpolated in the polar.

        The glide ratio of a parafoil usually rises to a best glide at light brake and falls
        after it, so most values are reached at two brake settings. The one returned lies on
        the branch between the best-glide row and the steepest-glide row (the branch that spans
        the whole range, so the answer is continuous in ``glide_ratio``); between two rows the
        glide ratio is taken as linear in ``delta_s``, exact at the rows.

        Parameters
        ----------
        glide_ratio : float
            Wanted glide ratio (horizontal over vertical speed, still air).

        Returns
        -------
        float
            ``delta_s`` in the polar's brake range.

        Raises
        ------
        ModelError
            If ``glide_ratio`` is not finite or lies outside :meth:`glide_ratio_range`; the
            message names the feasible range.
        """
        g = self.glide_ratio
        ds = self.delta_s
        lo, hi = self.glide_ratio_range()
        if not (math.isfinite(glide_ratio) and lo <= glide_ratio <= hi):
            raise ModelError(
                f"glide_ratio: expected a value in the feasible range [{lo:.6g}, {hi:.6g}] of "
                f"{self.vehicle} ({self.formulation}) over delta_s in [{ds[0]:g}, {ds[-1]:g}], "
                f"got {glide_ratio:g}"
            )
        best, steep = int(np.argmax(g)), int(np.argmin(g))
        if best == steep:  # a flat polar
            return float(ds[best])
        step = 1 if steep > best else -1
        for i in range(best, steep, step):
            j = i + step
            if min(g[i], g[j]) <= glide_ratio <= max(g[i], g[j]):
                if g[i] == g[j]:
                    return float(ds[i])
                frac = (glide_ratio - g[i]) / (g[j] - g[i])
                return float(ds[i] + frac * (ds[j] - ds[i]))
        raise AssertionError("unreachable: the branch spans [min, max]")  # pragma: no cover

    def rows(self) -> list[dict[str, float]]:
        """One dictionary per row, SI units and degrees where named ``_deg``."""
        return [
            {
                "delta_s": float(tp.u[0]),
                "airspeed_m_s": tp.airspeed,
                "horizontal_speed_m_s": tp.horizontal_speed,
                "sink_rate_m_s": tp.sink_rate,
                "glide_ratio": tp.glide_ratio,
                "theta_deg": float(np.rad2deg(tp.x[4])),
                "alpha_deg": float(np.rad2deg(tp.alpha)),
                "residual": tp.residual,
            }
            for tp in self.trims
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: where it came from, the rows and the feasibility limits."""
        return {
            "vehicle": self.vehicle,
            "formulation": self.formulation,
            "rows": self.rows(),
            "limits": {
                "glide_ratio": list(self.glide_ratio_range()),
                "sink_rate_m_s": list(self.sink_rate_range()),
                "airspeed_m_s": list(self.airspeed_range()),
            },
        }


@dataclass(frozen=True, eq=False)
class TurnPerformance(_TrimRows):
    """Steady turns in still air over asymmetric brake at one symmetric brake.

    The rows are the trim points themselves; every column is read from them. Positive
    ``delta_a`` turns right (positive turn rate and bank).

    Attributes
    ----------
    trims : tuple of TrimPoint
        Steady turns (or the straight glide at ``delta_a = 0``) of one model at one
        ``delta_s``, ``delta_a`` strictly increasing.
    """

    trims: tuple[TrimPoint, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "trims", _as_trims("TurnPerformance", self.trims))
        _check_trims("TurnPerformance", self.trims, 1)
        ds = float(self.trims[0].u[0])
        for k, tp in enumerate(self.trims):
            if tp.u[0] != ds:
                raise ModelError(f"TurnPerformance.trims[{k}]: expected delta_s = {ds:g} as "
                                 f"in the first row, got {tp.u[0]:g}")

    @property
    def delta_s(self) -> float:
        """The symmetric brake held in every row, dimensionless."""
        return float(self.trims[0].u[0])

    @property
    def delta_a(self) -> Array:
        """Asymmetric brake of each row, dimensionless in [-1, 1] (positive turns right)."""
        return np.array([tp.u[1] for tp in self.trims])

    @property
    def turn_rate(self) -> Array:
        """Heading rate ``psi_dot``, rad/s (positive turns right)."""
        return np.array([tp.turn_rate for tp in self.trims])

    @property
    def bank(self) -> Array:
        """Roll angle ``phi``, rad (positive right wing down)."""
        return np.array([tp.x[3] for tp in self.trims])

    @property
    def turn_radius(self) -> Array:
        """Ground-track radius in still air, m (``inf`` for the straight glide)."""
        return np.array([tp.turn_radius for tp in self.trims])

    @property
    def sideslip(self) -> Array:
        """Canopy sideslip ``beta``, rad."""
        return np.array([tp.beta for tp in self.trims])

    def max_turn_rate(self) -> float:
        """Largest ``|turn_rate|`` over the rows, rad/s (0 if no row turns)."""
        return float(np.max(np.abs(self.turn_rate)))

    def min_turn_radius(self) -> float:
        """Smallest turn radius over the rows, m (``inf`` if no row turns)."""
        return float(np.min(self.turn_radius))

    def rows(self) -> list[dict[str, float | None]]:
        """One dictionary per row, SI units and degrees where named ``_deg`` (no inf)."""
        return [
            {
                "delta_a": float(tp.u[1]),
                "turn_rate_deg_s": float(np.rad2deg(tp.turn_rate)),
                "bank_deg": float(np.rad2deg(tp.x[3])),
                "turn_radius_m": _clean(tp.turn_radius),
                "sideslip_deg": float(np.rad2deg(tp.beta)),
                "sink_rate_m_s": tp.sink_rate,
                "airspeed_m_s": tp.airspeed,
                "horizontal_speed_m_s": tp.horizontal_speed,
                "residual": tp.residual,
            }
            for tp in self.trims
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: where it came from, the rows and the feasibility limits."""
        return {
            "vehicle": self.vehicle,
            "formulation": self.formulation,
            "delta_s": self.delta_s,
            "rows": self.rows(),
            "limits": {
                "max_turn_rate_deg_s": float(np.rad2deg(self.max_turn_rate())),
                "min_turn_radius_m": _clean(self.min_turn_radius()),
            },
        }


def glide_polar(model: ParafoilModel, brakes: npt.ArrayLike = DEFAULT_BRAKES) -> GlidePolar:
    """Trim straight glides over symmetric brake, by continuation from the first setting.

    Parameters
    ----------
    model : ParafoilModel
        Any formulation.
    brakes : sequence of float
        Symmetric brake settings ``delta_s``, strictly increasing within the model's input box
        [0, 1] (default 0, 0.1, ..., 1).

    Returns
    -------
    GlidePolar

    Raises
    ------
    ModelError
        If ``brakes`` is empty, not a 1-D sequence of finite numbers, outside [0, 1] or not
        strictly increasing.
    TrimError
        If a brake setting has no steady glide.
    """
    ds = _check_sweep("brakes", brakes, float(model.input_lower[0]), float(model.input_upper[0]))
    where = f"glide_polar of {model.vehicle.name} ({model.formulation})"
    trims: list[TrimPoint] = []
    for value in ds:
        try:
            point = trim(model, float(value)) if not trims else _continue(
                model, trims[-1], float(value), 0)
        except TrimError as exc:
            raise TrimError(f"{where}: expected a steady glide at delta_s = {value:g}, got "
                            f"none: {exc}") from exc
        trims.append(point)
    return GlidePolar(tuple(trims))


def turn_performance(
    model: ParafoilModel,
    delta_s: float = 0.0,
    ailerons: npt.ArrayLike = DEFAULT_AILERONS,
) -> TurnPerformance:
    """Trim steady turns over asymmetric brake at one symmetric brake.

    The sweep starts at the straight glide and continues outward in both directions (positive
    values upward from 0, negative values downward from 0), each trim starting from its
    neighbour.

    Parameters
    ----------
    model : ParafoilModel
        A formulation with steady turns (``rigid6``; ``seed6`` has none).
    delta_s : float
        Symmetric brake held in every row, in [0, 1].
    ailerons : sequence of float
        Asymmetric brake settings ``delta_a``, strictly increasing within [-1, 1] (default -1,
        -0.9, ..., 1). Zero need not be among them.

    Returns
    -------
    TurnPerformance

    Raises
    ------
    ModelError
        If ``delta_s`` is out of range, or ``ailerons`` is empty, not a 1-D sequence of finite
        numbers, outside [-1, 1] or not strictly increasing.
    TrimError
        If a setting has no steady turn, as for every ``delta_a != 0`` in ``seed6``.
    """
    lo, hi = float(model.input_lower[0]), float(model.input_upper[0])
    try:
        ds = float(delta_s)
    except (TypeError, ValueError):
        ds = float("nan")
    if not (math.isfinite(ds) and lo <= ds <= hi):
        raise ModelError(f"delta_s: expected a symmetric brake in [{lo:g}, {hi:g}], "
                         f"got {delta_s!r}")
    da = _check_sweep("ailerons", ailerons, float(model.input_lower[1]),
                      float(model.input_upper[1]))
    where = (f"turn_performance of {model.vehicle.name} ({model.formulation}) at "
             f"delta_s = {ds:g}")
    try:
        glide = trim(model, ds)
    except TrimError as exc:
        raise TrimError(f"{where}: expected a straight glide to start from, got none: "
                        f"{exc}") from exc
    rows: dict[float, TrimPoint] = {0.0: glide}
    for branch in (da[da > 0.0], da[da < 0.0][::-1]):
        point = glide
        for value in branch:
            try:
                point = _continue(model, point, float(value), 1)
            except TrimError as exc:
                hint = ""
                if model.formulation == "seed6" and "no steady turn exists" not in str(exc):
                    hint = (" (seed6 has no side force, so nothing balances the centripetal "
                            "force of a turn and no steady turn exists; use rigid6)")
                raise TrimError(f"{where}: expected a steady turn at delta_a = {value:g}, got "
                                f"none{hint}; trim: {exc}") from exc
            rows[float(value)] = point
    return TurnPerformance(tuple(rows[float(v)] for v in da))
