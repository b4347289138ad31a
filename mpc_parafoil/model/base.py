"""The model's base: :class:`ParafoilModel`, its options, state and input names, units, bounds.

What every formulation (``mpc_parafoil/model/dynamics/``) builds on and returns; the formulations
import this module, the vehicle and the frames only, and :mod:`mpc_parafoil.model` (the
registry :func:`~mpc_parafoil.model.build_model`) imports them. A two-body formulation hands
its maps to and from the ``rigid6`` state to the model it builds, so this base needs no
formulation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import ModelError
from mpc_parafoil.model.vehicle import Vehicle

__all__ = [
    "FORMULATIONS",
    "INPUT_DESCRIPTIONS",
    "INPUT_LOWER",
    "INPUT_NAMES",
    "INPUT_UNITS",
    "INPUT_UPPER",
    "STATE_DESCRIPTIONS",
    "STATE_LOWER",
    "STATE_NAMES",
    "STATE_UNITS",
    "STATE_UPPER",
    "TWO_BODY_FORMULATIONS",
    "ModelOptions",
    "ParafoilModel",
    "make_functions",
    "symbols",
]

Formulation = Literal["rigid6", "seed6", "ninedof"]
FORMULATIONS: tuple[str, ...] = get_args(Formulation)
#: Formulations with another state vector (``ninedof``: 18 states, see its module).
TWO_BODY_FORMULATIONS: tuple[str, ...] = ("ninedof",)

STATE_NAMES: tuple[str, ...] = (
    "pN", "pE", "pU", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
)
STATE_UNITS: tuple[str, ...] = (
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
)
STATE_DESCRIPTIONS: tuple[str, ...] = (
    "position north (inertial)", "position east (inertial)", "altitude up (inertial)",
    "roll angle", "pitch angle", "yaw angle (heading)",
    "body x velocity of the mass centre (inertial, body axes)",
    "body y velocity", "body z velocity",
    "roll rate (body)", "pitch rate (body)", "yaw rate (body)",
)
INPUT_NAMES: tuple[str, ...] = ("delta_s", "delta_a")
INPUT_UNITS: tuple[str, ...] = ("1", "1")
INPUT_DESCRIPTIONS: tuple[str, ...] = (
    "symmetric brake, 0 = none, 1 = full",
    "asymmetric brake, right minus left; positive turns right (clockwise from above)",
)
INPUT_LOWER = np.array([0.0, -1.0])
INPUT_UPPER = np.array([1.0, 1.0])
_ANGLE_LIMIT = np.deg2rad(85.0)
STATE_LOWER = np.array(
    [-np.inf, -np.inf, -np.inf, -_ANGLE_LIMIT, -_ANGLE_LIMIT, -np.inf] + [-np.inf] * 6
)
STATE_UPPER = -STATE_LOWER


@dataclass(frozen=True)
class ModelOptions:
    """Switches that select variants of a formulation.

    Attributes
    ----------
    munk_moment : bool
        Keep the steady apparent-mass (Munk) moment ``-v x (K v)``. Off by default: static pitching
        moment data already contain it (REFERENCES section 2); in ``seed6`` keeping it reproduces
        the seed's pitch divergence of its section 4.7.
    """

    munk_moment: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.munk_moment, bool):
            raise ModelError(f"ModelOptions.munk_moment: expected true or false, "
                             f"got {self.munk_moment!r}")


@dataclass(frozen=True)
class ParafoilModel:
    """A parafoil formulation as CasADi functions with named ports.

    Attributes
    ----------
    formulation : str
        ``"rigid6"`` (well-posed rigid body about the mass centre), ``"seed6"`` (the seed's
        Appendix B right-hand side) or ``"ninedof"`` (canopy and payload, 18 states).
    vehicle : Vehicle
        The parameters the functions were built from.
    options : ModelOptions
        Variant switches.
    dynamics : casadi.Function
        ``dynamics(x[nx], u[2], wind[3]) -> xdot[nx]``; ``wind`` in inertial north-east-up, m/s.
    air_data : casadi.Function
        ``air_data(x[nx], wind[3]) -> (airspeed, alpha, beta)``: canopy airspeed (m/s), canopy
        angle of attack measured from the chord (rad) and sideslip (rad).
    state_names, state_units : tuple of str
        ``pN, pE, pU, phi, theta, psi, u, v, w, p, q, r`` and their SI units (``ninedof``
        appends the payload's ``phi_p, theta_p, psi_p, p_p, q_p, r_p``).
    input_names, input_units : tuple of str
        ``delta_s, delta_a`` (dimensionless).
    state_lower, state_upper : (nx,) array
        Validity envelope of the states (roll and pitch within +-85 deg; the rest unbounded).
    input_lower, input_upper : (2,) array
        Input box: ``delta_s`` in [0, 1], ``delta_a`` in [-1, 1].
    rigid6_map, rigid6_inverse : callable or None
        A two-body formulation's maps ``(x, vehicle, body) -> x6`` and ``(x6, vehicle) -> x``
        to and from the ``rigid6`` state (set by the formulation; ``None`` for the 12-state
        ones).
    memo : dict
        Quantities derived from this model once, kept with it (its
        :func:`~mpc_parafoil.analysis.performance.performance`); a new model, also one made by
        ``dataclasses.replace``, starts empty.
    """

    formulation: str
    vehicle: Vehicle
    options: ModelOptions
    dynamics: ca.Function
    air_data: ca.Function
    state_names: tuple[str, ...] = STATE_NAMES
    state_units: tuple[str, ...] = STATE_UNITS
    input_names: tuple[str, ...] = INPUT_NAMES
    input_units: tuple[str, ...] = INPUT_UNITS
    state_lower: npt.NDArray[np.float64] = field(default_factory=lambda: STATE_LOWER.copy())
    state_upper: npt.NDArray[np.float64] = field(default_factory=lambda: STATE_UPPER.copy())
    input_lower: npt.NDArray[np.float64] = field(default_factory=lambda: INPUT_LOWER.copy())
    input_upper: npt.NDArray[np.float64] = field(default_factory=lambda: INPUT_UPPER.copy())
    rigid6_map: Callable[..., npt.NDArray[np.float64]] | None = field(
        default=None, repr=False, compare=False)
    rigid6_inverse: Callable[..., npt.NDArray[np.float64]] | None = field(
        default=None, repr=False, compare=False)
    memo: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return len(self.input_names)

    def state_index(self, name: str) -> int:
        """Index of a state by name."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise ModelError(
                f"state name: expected one of {list(self.state_names)}, got {name!r}"
            ) from None

    def input_index(self, name: str) -> int:
        """Index of an input by name."""
        try:
            return self.input_names.index(name)
        except ValueError:
            raise ModelError(
                f"input name: expected one of {list(self.input_names)}, got {name!r}"
            ) from None

    def xdot(
        self,
        x: npt.ArrayLike,
        u: npt.ArrayLike = (0.0, 0.0),
        wind: npt.ArrayLike = (0.0, 0.0, 0.0),
    ) -> npt.NDArray[np.float64]:
        """Evaluate the dynamics numerically; returns the (nx,) state derivative."""
        x_, u_, w_ = self.check_vectors(x, u, wind)
        return np.asarray(self.dynamics(x_, u_, w_), dtype=float).ravel()

    def air(self, x: npt.ArrayLike, wind: npt.ArrayLike = (0.0, 0.0, 0.0)) -> tuple[float, ...]:
        """Evaluate ``(airspeed, alpha, beta)`` numerically (m/s, rad, rad)."""
        x_, _, w_ = self.check_vectors(x, np.zeros(self.nu), wind)
        return tuple(float(v) for v in self.air_data(x_, w_))

    def to_rigid6(
        self, x: npt.ArrayLike, body: Literal["payload", "canopy"] = "payload"
    ) -> npt.NDArray[np.float64]:
        """The ``rigid6`` state (12,) equivalent to a state of this model.

        A 12-state formulation returns a validated copy of ``x``; ``ninedof`` maps it by
        :func:`~mpc_parafoil.model.dynamics.ninedof.to_rigid6` (system mass centre, attitude and
        rates of ``body``: ``"payload"``, where the navigation sensors sit, or ``"canopy"``).

        Parameters
        ----------
        x : (nx,) array
            A state of this model (SI units, rad).
        body : {"payload", "canopy"}
            Whose attitude and rates a two-body state maps to.
        """
        x_ = self.check_vectors(x, np.zeros(self.nu), np.zeros(3))[0]
        if self.formulation not in TWO_BODY_FORMULATIONS:
            return x_.copy()
        if self.rigid6_map is None:
            raise ModelError(f"to_rigid6: expected the {self.formulation} model's map to "
                             f"rigid6 (set by its formulation), got none")
        return self.rigid6_map(x_, self.vehicle, body)

    def from_rigid6(self, x6: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The state of this model for a ``rigid6`` state (12,), e.g. a release state.

        A 12-state formulation returns a validated copy; ``ninedof`` the rigid motion of both
        bodies (:func:`~mpc_parafoil.model.dynamics.ninedof.from_rigid6`).

        Parameters
        ----------
        x6 : (12,) array
            ``[pN, pE, pU, phi, theta, psi, u, v, w, p, q, r]`` (SI units, rad).
        """
        arr = np.asarray(x6, dtype=float).ravel()
        if arr.size != 12 or not np.all(np.isfinite(arr)):
            raise ModelError(f"x6: expected 12 finite values, got {arr.size}")
        if self.formulation not in TWO_BODY_FORMULATIONS:
            return arr.copy()
        if self.rigid6_inverse is None:
            raise ModelError(f"from_rigid6: expected the {self.formulation} model's map from "
                             f"rigid6 (set by its formulation), got none")
        return self.rigid6_inverse(arr, self.vehicle)

    def check_vectors(
        self, x: npt.ArrayLike, u: npt.ArrayLike, wind: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], ...]:
        """Validate shapes and finiteness of a state, input and wind vector."""
        out = []
        for name, val, n in (("x", x, self.nx), ("u", u, self.nu), ("wind", wind, 3)):
            arr = np.asarray(val, dtype=float).ravel()
            if arr.size != n:
                raise ModelError(f"{name}: expected {n} elements, got {arr.size}")
            if not np.all(np.isfinite(arr)):
                raise ModelError(f"{name}: expected finite values, got {arr.tolist()}")
            out.append(arr)
        return tuple(out)


def symbols() -> tuple[ca.SX, ca.SX, ca.SX]:
    """Fresh ``(x, u, wind)`` SX symbols with the package's dimensions."""
    return ca.SX.sym("x", 12), ca.SX.sym("u", 2), ca.SX.sym("wind", 3)


def make_functions(
    name: str, x: ca.SX, u: ca.SX, wind: ca.SX, xdot: ca.SX, air: tuple[ca.SX, ca.SX, ca.SX]
) -> tuple[ca.Function, ca.Function]:
    """Wrap formulation expressions into the two named-port Functions of a model."""
    dyn = ca.Function(f"{name}_dynamics", [x, u, wind], [xdot], ["x", "u", "wind"], ["xdot"])
    air_f = ca.Function(
        f"{name}_air_data", [x, wind], list(air), ["x", "wind"], ["airspeed", "alpha", "beta"]
    )
    return dyn, air_f
