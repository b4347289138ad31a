"""Exact linearization of a model about a trim point, discretization and reduced models.

Every matrix here comes from CasADi's symbolic Jacobians of the model's own ``dynamics``; nothing
is differenced numerically.

Two coordinate sets are offered:

* ``axes="body"``: the model's own states but the position, ``[phi, theta, psi, u, v, w, p, q,
  r]`` (plus ``pN, pE, pU`` in front when navigation states are kept); any formulation, e.g.
  ``ninedof`` with the payload's ``phi_p, theta_p, psi_p, p_p, q_p, r_p`` after them;
* ``axes="wind"``: the seed's section 6.3 states ``[VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]``
  with ``VT = |v|``, ``beta = asin(v / VT)``, ``alpha = atan2(w, u)`` of the mass-centre velocity
  (air-relative in the still air of a trim) and the stability-axis rates
  ``Ps = p cos(alpha) + r sin(alpha)``, ``Rs = -p sin(alpha) + r cos(alpha)``. The wind-axes model
  is the exact linearization of the transformed nonlinear system ``dz/dt = (dz/dx) f(x(z))``,
  built symbolically from the explicit inverse map. 12-state formulations only.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.trim_point import TrimPoint
from mpc_parafoil.errors import ModelError
from mpc_parafoil.model import STATE_NAMES, ParafoilModel

__all__ = [
    "BODY_STATES",
    "WIND_STATES",
    "LinearModel",
    "discretize",
    "lateral_model",
    "linearize",
    "linearize_ninedof",
    "longitudinal_model",
    "reduce",
    "wind_axes_state",
]

Axes = Literal["body", "wind"]
Array = npt.NDArray[np.float64]

NAV_STATES: tuple[str, ...] = ("pN", "pE", "pU")
BODY_STATES: tuple[str, ...] = ("phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
WIND_STATES: tuple[str, ...] = ("VT", "beta", "alpha", "phi", "theta", "psi", "Ps", "Q", "Rs")
UNITS: dict[str, str] = {
    "pN": "m", "pE": "m", "pU": "m", "phi": "rad", "theta": "rad", "psi": "rad",
    "u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "VT": "m/s", "beta": "rad", "alpha": "rad", "Ps": "rad/s", "Q": "rad/s", "Rs": "rad/s",
    "phi_p": "rad", "theta_p": "rad", "psi_p": "rad", "p_p": "rad/s", "q_p": "rad/s",
    "r_p": "rad/s",
}
WIND_INPUTS: tuple[str, ...] = ("wind_N", "wind_E", "wind_U")
_NAV, _NB = len(NAV_STATES), len(BODY_STATES)  # the navigation states come first


@dataclass(frozen=True)
class LinearModel:
    """A linear (deviation) model ``dx' = A x' + B u' + E w'`` about an operating point.

    ``x' = x - x0``, ``u' = u - u0``, ``w'`` the wind (the operating point is in still air).
    For a discrete model (``dt`` set), ``x'[k+1] = A x'[k] + B u'[k] + E w'[k]`` with inputs held
    over each sample (zero-order hold).

    Attributes
    ----------
    A, B, E : array
        State, input and wind matrices (SI units and radians).
    state_names, input_names, disturbance_names : tuple of str
        Names in the order of the rows/columns.
    x0, u0 : array
        Operating point in the model's coordinates.
    xdot0 : array
        Derivative at the operating point (non-zero for ``psi`` in a steady turn and for kept
        navigation states).
    axes : {"body", "wind"}
        Coordinate set.
    formulation, vehicle : str
        Where it came from.
    dt : float or None
        Sample time of a discrete model, s; ``None`` for continuous time.
    meta : dict
        Operating-point notes (brakes, turn rate, airspeed; how a reduced model was made).
    """

    A: Array
    B: Array
    E: Array
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    x0: Array
    u0: Array
    xdot0: Array
    axes: str
    formulation: str
    vehicle: str
    disturbance_names: tuple[str, ...] = WIND_INPUTS
    dt: float | None = None
    meta: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        n, m = len(self.state_names), len(self.input_names)
        for name, mat, shape in (("A", self.A, (n, n)), ("B", self.B, (n, m)),
                                 ("E", self.E, (n, len(self.disturbance_names)))):
            if np.shape(mat) != shape:
                raise ModelError(f"LinearModel.{name}: expected shape {shape}, got {np.shape(mat)}")
            if not np.all(np.isfinite(mat)):
                raise ModelError(f"LinearModel.{name}: expected finite entries")

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return len(self.input_names)

    @property
    def state_units(self) -> tuple[str, ...]:
        """SI unit of each state."""
        return tuple(UNITS.get(s, "") for s in self.state_names)

    def index(self, name: str) -> int:
        """Row of a state by name."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise ModelError(f"state name: expected one of {list(self.state_names)}, "
                             f"got {name!r}") from None

    def eigenvalues(self) -> npt.NDArray[np.complex128]:
        """Eigenvalues of A (1/s for continuous models), sorted by real part."""
        ev = np.asarray(np.linalg.eigvals(self.A), dtype=complex)
        return ev[np.lexsort((ev.imag, ev.real))]

    def discretize(self, dt: float) -> LinearModel:
        """Zero-order-hold discretization; see :func:`discretize`."""
        return discretize(self, dt)

    def to_control(self) -> Any:
        """Convert to ``control.StateSpace`` (needs the optional ``python-control`` package).

        Outputs are the full state (C = I, D = 0); inputs are the control inputs only.
        """
        try:
            import control
        except ImportError as exc:
            raise ModelError(
                "to_control: expected the optional package python-control "
                "(pip install 'mpc_parafoil[control]'), got ImportError"
            ) from exc
        C = np.eye(self.nx)
        D = np.zeros((self.nx, self.nu))
        args = (self.A, self.B, C, D) if self.dt is None else (self.A, self.B, C, D, self.dt)
        return control.ss(*args, inputs=list(self.input_names), outputs=list(self.state_names),
                          states=list(self.state_names))

    def response(self, dx0: npt.ArrayLike, du: Any, t: npt.ArrayLike) -> Array:
        """Deviation-state response on a uniform time grid (exact for piecewise-constant inputs).

        Parameters
        ----------
        dx0 : (nx,) array
            Initial deviation from the operating point.
        du : (nu,) array or callable ``du(t) -> (nu,)``
            Input deviation, held over each interval of ``t``.
        t : (N,) array
            Uniform time grid, s, starting at 0 (continuous models only).

        Returns
        -------
        (N, nx) array
        """
        if self.dt is not None:
            raise ModelError("response: expected a continuous-time model, got a discrete one")
        t = np.asarray(t, dtype=float)
        h = float(t[1] - t[0]) if t.size > 1 else 0.0
        d = discretize(self, h) if h > 0 else self
        out = np.empty((t.size, self.nx))
        out[0] = np.asarray(dx0, dtype=float)
        for k in range(t.size - 1):
            u_k = np.asarray(du(t[k]) if callable(du) else du, dtype=float)
            out[k + 1] = d.A @ out[k] + d.B @ u_k
        return out


def discretize(lin: LinearModel, dt: float) -> LinearModel:
    """Zero-order-hold discretization by the matrix exponential of the augmented matrix.

    .. math::
        \\exp\\left(\\begin{bmatrix} A & [B\\;E] \\\\ 0 & 0 \\end{bmatrix} dt\\right)
        = \\begin{bmatrix} A_d & [B_d\\;E_d] \\\\ 0 & I \\end{bmatrix}

    Parameters
    ----------
    lin : LinearModel
        A continuous-time model.
    dt : float
        Sample time, s.
    """
    if lin.dt is not None:
        raise ModelError(f"discretize: expected a continuous-time model, got dt = {lin.dt}")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ModelError(f"dt: expected a positive sample time in s, got {dt}")
    n, m, k = lin.nx, lin.nu, len(lin.disturbance_names)
    big = np.zeros((n + m + k, n + m + k))
    big[:n, :n] = lin.A
    big[:n, n : n + m] = lin.B
    big[:n, n + m :] = lin.E
    import scipy.linalg  # deferred: keeps the package import (and the CLI's --help) fast

    ex = scipy.linalg.expm(big * dt)
    return replace(lin, A=ex[:n, :n], B=ex[:n, n : n + m], E=ex[:n, n + m :], dt=float(dt))


def _body_to_wind(xb: Any) -> Any:
    """``[phi, theta, psi, u, v, w, p, q, r] -> [VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]``."""
    phi, theta, psi, u, v, w, p, q, r = (xb[i] for i in range(_NB))
    VT = ca.sqrt(u**2 + v**2 + w**2)
    beta = ca.asin(v / VT)
    alpha = ca.atan2(w, u)
    Ps = p * ca.cos(alpha) + r * ca.sin(alpha)
    Rs = -p * ca.sin(alpha) + r * ca.cos(alpha)
    return ca.vertcat(VT, beta, alpha, phi, theta, psi, Ps, q, Rs)


def _wind_to_body(z: Any) -> Any:
    """Inverse of :func:`_body_to_wind`."""
    VT, beta, alpha, phi, theta, psi, Ps, Q, Rs = (z[i] for i in range(_NB))
    u = VT * ca.cos(alpha) * ca.cos(beta)
    v = VT * ca.sin(beta)
    w = VT * ca.sin(alpha) * ca.cos(beta)
    p = Ps * ca.cos(alpha) - Rs * ca.sin(alpha)
    r = Ps * ca.sin(alpha) + Rs * ca.cos(alpha)
    return ca.vertcat(phi, theta, psi, u, v, w, p, Q, r)


@functools.cache
def _to_wind() -> ca.Function:
    """The CasADi Function of :func:`_body_to_wind` on a (9,) body state, built on first use."""
    xb = ca.SX.sym("xb", _NB)
    return ca.Function("body_to_wind", [xb], [_body_to_wind(xb)])


def wind_axes_state(x: npt.ArrayLike) -> Array:
    """Wind-axes coordinates ``[VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]`` of a state.

    Parameters
    ----------
    x : (12,) or (9,) array
        A model state (navigation states first if 12), SI units.
    """
    x_ = np.asarray(x, dtype=float).ravel()
    if x_.size not in (_NB, _NAV + _NB) or not np.all(np.isfinite(x_)):
        raise ModelError(f"x: expected {_NB} or {_NAV + _NB} finite values, got {x_.size}")
    return np.asarray(_to_wind()(x_[-_NB:]), dtype=float).ravel()


def _operating_point(model: ParafoilModel, trim: TrimPoint, axes: Axes,
                     heading: float | None) -> tuple[Array, Array]:
    """The checked state and input of :func:`linearize`'s operating point, turned to
    ``heading``."""
    if trim.formulation != model.formulation or trim.vehicle != model.vehicle.name:
        raise ModelError(
            f"trim: expected a trim of {model.formulation} on {model.vehicle.name}, got one of "
            f"{trim.formulation} on {trim.vehicle}"
        )
    if axes not in ("body", "wind"):
        raise ModelError(f"axes: expected 'body' or 'wind', got {axes!r}")
    if model.state_names[:_NAV] != NAV_STATES:
        raise ModelError(f"model states: expected {list(NAV_STATES)} first, got "
                         f"{list(model.state_names[:_NAV])}")
    if axes == "wind" and model.state_names != STATE_NAMES:
        raise ModelError(f"axes: expected 'body' for {model.formulation} ({model.nx} states); "
                         f"'wind' needs the 12 states {list(STATE_NAMES)}")
    x_op = np.array(trim.x, dtype=float)
    if x_op.size != model.nx:
        raise ModelError(f"trim.x: expected {model.nx} values, got {x_op.size}")
    if heading is not None:
        if not np.isfinite(heading):
            raise ModelError(f"heading: expected a finite angle in rad, got {heading}")
        yaw = [i for i, n in enumerate(model.state_names) if n == "psi" or n.startswith("psi_")]
        x_op[yaw] += heading - x_op[model.state_index("psi")]
    return x_op, np.array(trim.u, dtype=float)


def linearize(
    model: ParafoilModel,
    trim: TrimPoint,
    axes: Axes = "body",
    *,
    keep_navigation: bool = False,
    heading: float | None = None,
) -> LinearModel:
    """Exact linear model of ``model`` about a trim point (straight glide or steady turn).

    Parameters
    ----------
    model : ParafoilModel
        The formulation to linearize (must be the one the trim was computed on).
    trim : TrimPoint
        Operating point, from :func:`~mpc_parafoil.analysis.trim.trim`.
    axes : {"body", "wind"}
        Coordinates: the model's states after the position (``nx - 3`` of them), or the seed's
        wind-axes states (module docstring; 12-state formulations only).
    keep_navigation : bool
        Keep ``pN, pE, pU`` as the first three states (dropped by default, as in the seed).
    heading : float, optional
        Heading ``psi`` of the operating point, rad (default: the trim's, zero). Every yaw
        state (``psi``, and ``psi_p`` of ``ninedof``) turns by the same angle.

    Returns
    -------
    LinearModel

    Raises
    ------
    ModelError
        On a trim of another model, unknown axes, ``axes="wind"`` on a model that is not a
        12-state one, or a model whose first states are not ``pN, pE, pU``.
    """
    x_op, u_op = _operating_point(model, trim, axes, heading)
    nav = ca.SX.sym("nav", _NAV)
    u = ca.SX.sym("u", model.nu)
    wind = ca.SX.sym("wind", 3)
    z = ca.SX.sym("z", model.nx - _NAV)
    if axes == "body":
        x_full = ca.vertcat(nav, z)
        dz = model.dynamics(x_full, u, wind)[_NAV:]
        names = tuple(model.state_names[_NAV:])
        z_op = x_op[_NAV:]
    else:
        xb = _wind_to_body(z)
        x_full = ca.vertcat(nav, xb)
        xb_sym = ca.SX.sym("xb", _NB)
        T_jac = ca.Function("body_to_wind_jac", [xb_sym],
                            [ca.jacobian(_body_to_wind(xb_sym), xb_sym)])
        dz = T_jac(xb) @ model.dynamics(x_full, u, wind)[_NAV:]
        names = WIND_STATES
        z_op = np.asarray(ca.Function("body_to_wind", [xb_sym], [_body_to_wind(xb_sym)])(
            x_op[_NAV:])).ravel()
    if keep_navigation:
        states = ca.vertcat(nav, z)
        rhs = ca.vertcat(model.dynamics(x_full, u, wind)[:_NAV], dz)
        names = NAV_STATES + names
        s_op = np.concatenate([x_op[:_NAV], z_op])
    else:
        # the dynamics do not depend on position; fix it at the operating point
        states = z
        rhs = ca.substitute(dz, nav, ca.DM(x_op[:_NAV]))
        s_op = z_op
    jac = ca.Function(
        "linearization", [states, u, wind],
        [rhs, ca.jacobian(rhs, states), ca.jacobian(rhs, u), ca.jacobian(rhs, wind)],
        ["z", "u", "wind"], ["zdot", "A", "B", "E"],
    )
    zdot, A, B, E = (np.asarray(v, dtype=float) for v in jac(s_op, u_op, np.zeros(3)))
    return LinearModel(
        A=A, B=B, E=E, state_names=names, input_names=model.input_names,
        x0=s_op, u0=u_op, xdot0=zdot.ravel(), axes=axes,
        formulation=model.formulation, vehicle=model.vehicle.name,
        meta={"delta_s": float(u_op[0]), "delta_a": float(u_op[1]),
              "turn_rate": trim.turn_rate, "airspeed": trim.airspeed},
    )


def reduce(
    lin: LinearModel,
    keep: tuple[str, ...] | list[str],
    inputs: tuple[str, ...] | list[str] | None = None,
    method: Literal["truncate", "residualize"] = "truncate",
) -> LinearModel:
    """Reduce a linear model to a subset of its states.

    Parameters
    ----------
    lin : LinearModel
        A continuous-time model.
    keep : sequence of str
        States to keep, in the order wanted.
    inputs : sequence of str, optional
        Inputs to keep (default: all).
    method : {"truncate", "residualize"}
        ``truncate`` drops the other states (their coupling into the kept ones is lost);
        ``residualize`` sets the derivatives of the dropped states to zero and eliminates them
        (singular perturbation: exact DC gain, needs the dropped block to be invertible). Dropped
        states that no state depends on (heading, positions) are removed without elimination.
    """
    if lin.dt is not None:
        raise ModelError("reduce: expected a continuous-time model")
    if method not in ("truncate", "residualize"):
        raise ModelError(f"method: expected 'truncate' or 'residualize', got {method!r}")
    k1 = [lin.index(s) for s in keep]
    dropped = [i for i in range(lin.nx) if i not in k1]
    # a dropped state that no state depends on (heading, positions) is simply removed
    k2 = [i for i in dropped if np.any(lin.A[:, i] != 0.0)] if method == "residualize" else dropped
    ins = list(lin.input_names) if inputs is None else list(inputs)
    try:
        iu = [lin.input_names.index(n) for n in ins]
    except ValueError:
        raise ModelError(f"inputs: expected names from {list(lin.input_names)}, "
                         f"got {ins}") from None
    A, B, E = lin.A, lin.B[:, iu], lin.E
    A11, A12 = A[np.ix_(k1, k1)], A[np.ix_(k1, k2)]
    A21, A22 = A[np.ix_(k2, k1)], A[np.ix_(k2, k2)]
    if method == "truncate" or not k2:
        Ar, Br, Er = A11, B[k1], E[k1]
    else:
        cond = np.linalg.cond(A22)
        if not np.isfinite(cond) or cond > 1e12:
            raise ModelError(
                f"residualize: expected an invertible block of dropped states "
                f"{[lin.state_names[i] for i in k2]}, got condition number {cond:.3g}"
            )
        X = np.linalg.solve(A22, np.column_stack([A21, B[k2], E[k2]]))
        n1, m = len(k1), len(iu)
        Ar = A11 - A12 @ X[:, :n1]
        Br = B[k1] - A12 @ X[:, n1 : n1 + m]
        Er = E[k1] - A12 @ X[:, n1 + m :]
    return replace(
        lin, A=Ar, B=Br, E=Er, state_names=tuple(keep), input_names=tuple(ins),
        x0=lin.x0[k1], u0=lin.u0[iu], xdot0=lin.xdot0[k1],
        meta={**lin.meta, "reduced_by": method,
              "dropped": [lin.state_names[i] for i in dropped]},
    )


LATERAL_STATES: tuple[str, ...] = ("phi", "psi", "p", "r")
LONGITUDINAL_STATES: tuple[str, ...] = ("u", "w", "theta", "q")


def lateral_model(
    lin: LinearModel, method: Literal["truncate", "residualize"] = "residualize"
) -> LinearModel:
    """The Slegers-Costello lateral model: states ``[phi, psi, p, r]``, input ``delta_a``.

    Obtained from a body-axes linearization by eliminating the other states (``v`` and the
    longitudinal ones). The default, residualization, keeps the quasi-steady sideslip that a
    yaw rate builds up (``docs/linearization.md`` compares both methods).

    Parameters
    ----------
    lin : LinearModel
        Body-axes continuous-time model (navigation states dropped).
    method : {"truncate", "residualize"}
        Elimination method; see :func:`reduce`.
    """
    if lin.axes != "body":
        raise ModelError(f"lateral_model: expected a body-axes model, got axes = {lin.axes!r}")
    return reduce(lin, LATERAL_STATES, ("delta_a",), method)


def longitudinal_model(
    lin: LinearModel, method: Literal["truncate", "residualize"] = "truncate"
) -> LinearModel:
    """Longitudinal model for glide-slope control: states ``[u, w, theta, q]``, input ``delta_s``.

    At a straight glide the longitudinal and lateral states are decoupled, so truncation is exact
    there; in a turn, residualization keeps the lateral coupling's steady part.

    Parameters
    ----------
    lin : LinearModel
        Body-axes continuous-time model (navigation states dropped).
    method : {"truncate", "residualize"}
        Elimination method; see :func:`reduce`.
    """
    if lin.axes != "body":
        raise ModelError(
            f"longitudinal_model: expected a body-axes model, got axes = {lin.axes!r}"
        )
    return reduce(lin, LONGITUDINAL_STATES, ("delta_s",), method)


def linearize_ninedof(model: ParafoilModel, trim: TrimPoint) -> LinearModel:
    """Exact linear model of ``ninedof`` about a trim point (position dropped, 15 states).

    The body-axes :func:`~mpc_parafoil.analysis.linearize.linearize` of the model, which also keeps
    the navigation states or turns the heading on request.

    Parameters
    ----------
    model : ParafoilModel
        A ``ninedof`` model.
    trim : TrimPoint
        From :func:`~mpc_parafoil.analysis.trim.trim_ninedof` on the same model.

    Returns
    -------
    LinearModel
        States ``phi, theta, psi, u, v, w, p, q, r, phi_p, theta_p, psi_p, p_p, q_p, r_p``.
    """
    if model.formulation != "ninedof":
        raise ModelError(f"model: expected formulation 'ninedof', got {model.formulation!r}")
    return linearize(model, trim)
