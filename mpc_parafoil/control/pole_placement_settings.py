"""Settings of the Davison pole-placement controller, validated on construction."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mpc_parafoil._checks import float_array, is_finite, short_repr
from mpc_parafoil.errors import SolverError

__all__ = ["AntiWindup", "PolePlacementSettings"]

AntiWindup = Literal["conditional", "back_calculation", "none"]


@dataclass(frozen=True)
class PolePlacementSettings:
    """Settings of the Davison pole-placement controller.

    Attributes
    ----------
    dt : float
        Sample time, s. The law is designed in continuous time; it runs with the input held over
        ``dt`` and forward-Euler integrators. With the default poles the sampled loop's
        spectral radius at 0.05 s is 0.98024, against ``exp(-0.4 dt) = 0.98020``; the fast
        open-loop modes (to -89 1/s) are left where they are, so the law need not act on them.
    design_brake : float
        Symmetric brake of the straight glide the plant is linearized about.
    bandwidth, damping, keep_damping : float
        Default poles, see :func:`~mpc_parafoil.control.davison.default_poles` (rad/s, -, -).
    poles : tuple of complex, optional
        The 11 closed-loop poles instead of the default, 1/s (order: see
        :func:`~mpc_parafoil.control.davison.default_poles` for each ``structure``).
    structure : {"decoupled", "coupled"}
        ``decoupled`` (default): at a straight glide the longitudinal block (with ``delta_s``,
        ``alpha``) and the lateral one (``delta_a``, ``psi``) are uncoupled, and each is placed
        on its own (single input: unique gains), so an ``alpha`` command does not move the
        heading. ``coupled``: :func:`scipy.signal.place_poles` on the whole augmented pair, as
        in the seed (its gains mix the channels).
    anti_windup : {"conditional", "back_calculation", "none"}
        ``conditional``: an integrator is held while a saturated input would be driven further
        into saturation by it; ``back_calculation``: the integrators are bled by
        ``back_calculation_gain (u_sat - u)`` mapped through ``Ki^-1``; ``none``.
    back_calculation_gain : float
        Rate at which the unsaturated command is pulled back to the limit, 1/s (``<= 1/dt``).
    u_lower, u_upper : tuple of float
        Input box ``[delta_s, delta_a]`` (within the model's [0, 1] x [-1, 1]).
    wrap_heading : bool
        Wrap the heading error ``psi - psi_ref`` to ``[-pi, pi)``.
    rank_tol : float
        Tolerance of the controllability rank tests.
    """

    dt: float = 0.05
    design_brake: float = 0.5
    bandwidth: float = 0.5
    damping: float = 0.8
    keep_damping: float = 0.6
    poles: tuple[complex, ...] | None = None
    structure: Literal["decoupled", "coupled"] = "decoupled"
    anti_windup: AntiWindup = "conditional"
    back_calculation_gain: float = 2.0
    u_lower: tuple[float, float] = (0.0, -1.0)
    u_upper: tuple[float, float] = (1.0, 1.0)
    wrap_heading: bool = True
    rank_tol: float = 1e-10

    def __post_init__(self) -> None:
        checks: dict[str, tuple[str, Callable[[Any], bool]]] = {
            "dt": ("> 0 s", lambda v: v > 0.0),
            "design_brake": ("in [0, 1]", lambda v: 0.0 <= v <= 1.0),
            "bandwidth": ("> 0 rad/s", lambda v: v > 0.0),
            "damping": ("in (0, 1]", lambda v: 0.0 < v <= 1.0),
            "keep_damping": ("in [0, 1]", lambda v: 0.0 <= v <= 1.0),
            "back_calculation_gain": ("in (0, 1/dt] 1/s",
                                      lambda v: 0.0 < v * self.dt <= 1.0),
            "rank_tol": ("in (0, 1)", lambda v: 0.0 < v < 1.0),
        }
        for name, (expected, ok) in checks.items():
            value = getattr(self, name)
            if not is_finite(value) or not ok(value):
                raise SolverError(f"PolePlacementSettings.{name}: expected a valid value "
                                  f"({expected}; see the docstring), got {short_repr(value)}")
        for name, choices in (("structure", ("decoupled", "coupled")),
                              ("anti_windup", ("conditional", "back_calculation", "none"))):
            if not isinstance(getattr(self, name), str) or getattr(self, name) not in choices:
                raise SolverError(f"PolePlacementSettings.{name}: expected one of "
                                  f"{list(choices)}, got {getattr(self, name)!r}")
        if not isinstance(self.wrap_heading, bool):
            raise SolverError(f"PolePlacementSettings.wrap_heading: expected a bool, got "
                              f"{self.wrap_heading!r}")
        if self.poles is not None:
            if not isinstance(self.poles, tuple) or not all(
                    (isinstance(p, complex) and is_finite(p.real) and is_finite(p.imag))
                    or is_finite(p) for p in self.poles):
                raise SolverError(f"PolePlacementSettings.poles: expected a tuple of finite "
                                  f"numbers, 1/s, got {self.poles!r}")
        lo, hi = float_array(self.u_lower), float_array(self.u_upper)
        box_ok = (lo is not None and hi is not None and lo.shape == hi.shape == (2,)
                  and bool(np.all(np.isfinite(lo))) and bool(np.all(np.isfinite(hi)))
                  and bool(np.all(lo < hi)))
        if not box_ok:
            raise SolverError(f"PolePlacementSettings.u_lower, u_upper: expected two finite "
                              f"pairs with u_lower < u_upper, got {short_repr(self.u_lower)}, "
                              f"{short_repr(self.u_upper)}")
