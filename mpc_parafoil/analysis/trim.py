"""Steady flight: straight glides and steady turns found by Newton's method on the model.

For inputs ``(delta_s, delta_a)`` in still air the unknowns are
``z = [phi, theta, u, v, w, p, q, r]`` and the equations are ``d/dt`` of the same eight states
equal to zero. Position and heading are free (heading is set to zero): the dynamics do not depend
on them, so a straight glide has ``psi_dot = 0`` and a steady turn a constant ``psi_dot``.

The Jacobian is CasADi's exact one. The first guess comes from a short simulation of the
straight glide; turns are reached by continuation in ``delta_a`` from the straight glide, so that
stiff formulations (``seed6`` with the seed's per-degree yaw damping) need no simulation of a turn.

Two-body formulations (``ninedof``) have more unknowns (the payload's attitude and rates);
:func:`trim` hands them to :func:`trim_ninedof`, which returns the same :class:`TrimPoint`
(:mod:`mpc_parafoil.analysis.trim_point`, handed on here).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.trim_point import TrimPoint
from mpc_parafoil.errors import ModelError, SimulationError, TrimError
from mpc_parafoil.model import STATE_NAMES, TWO_BODY_FORMULATIONS, ParafoilModel, build_model
from mpc_parafoil.model.dynamics.ninedof import NINEDOF_STATE_NAMES, from_rigid6
from mpc_parafoil.model.integrators import rk4_step, rk4_steps

__all__ = ["TRIM_STATES", "TrimPoint", "trim", "trim_ninedof"]

TRIM_STATES: tuple[str, ...] = ("phi", "theta", "u", "v", "w", "p", "q", "r")
_IDX = np.array([STATE_NAMES.index(n) for n in TRIM_STATES])
_N, _E, _UP, _PSI = (STATE_NAMES.index(n) for n in ("pN", "pE", "pU", "psi"))
_U, _W = STATE_NAMES.index("u"), STATE_NAMES.index("w")
_ROLL_PITCH = [STATE_NAMES.index("phi"), STATE_NAMES.index("theta")]

# unknowns of a two-body trim: all states but position and canopy heading (psi_p is solved as
# the relative heading psi_p - psi); equations: their derivatives, psi_p' - psi' for psi_p
_NX9 = len(NINEDOF_STATE_NAMES)
_NINEDOF_TRIM_IDX = tuple(i for i, n in enumerate(NINEDOF_STATE_NAMES)
                          if n not in ("pN", "pE", "pU", "psi"))
_PSI9, _PSI_P = NINEDOF_STATE_NAMES.index("psi"), NINEDOF_STATE_NAMES.index("psi_p")
_BEFORE_PSI_P = [i for i in _NINEDOF_TRIM_IDX if i < _PSI_P]
_AFTER_PSI_P = slice(_PSI_P + 1, _NX9)

Array = npt.NDArray[np.float64]


def _residual_function(model: ParafoilModel) -> ca.Function:
    z = ca.SX.sym("z", len(_IDX))
    u = ca.SX.sym("u", model.nu)
    x = ca.SX.zeros(model.nx)
    for k, i in enumerate(_IDX):
        x[int(i)] = z[k]
    res = model.dynamics(x, u, ca.DM.zeros(3))[_IDX.tolist()]
    return ca.Function("trim_residual", [z, u], [res, ca.jacobian(res, z)], ["z", "u"], ["r", "J"])


def _newton(
    f: ca.Function, z: Array, u: Array, tol: float, max_iter: int
) -> tuple[Array, float, int]:
    r, J = (np.asarray(v, dtype=float) for v in f(z, u))
    r = r.ravel()
    norm = float(np.max(np.abs(r)))
    for it in range(1, max_iter + 1):
        if norm <= tol and it > 1:  # always take one polishing step
            return z, norm, it - 1
        # least squares: seed6 has a neutral sideslip mode, so its Jacobian can be singular
        step = np.linalg.lstsq(J, -r, rcond=1e-13)[0]
        lam = 1.0
        while lam > 1e-6:
            z_try = z + lam * step
            r_try, J_try = (np.asarray(v, dtype=float) for v in f(z_try, u))
            n_try = float(np.max(np.abs(r_try)))
            if np.isfinite(n_try) and (n_try < norm * (1.0 - 1e-4 * lam) or n_try <= tol):
                z, r, J, norm = z_try, r_try.ravel(), J_try, n_try
                break
            lam *= 0.5
        else:
            break
    return z, norm, max_iter


def _initial_guess(model: ParafoilModel, delta_s: float) -> Array:
    """Settle a straight glide by simulation (60 s, RK4 at 0.01 s)."""
    x0 = np.zeros(len(STATE_NAMES))
    x0[_UP], x0[_U], x0[_W] = 1.0e4, 7.0, 2.0
    steps = rk4_steps(rk4_step(model), 6000)
    xs = np.asarray(steps(x0, [delta_s, 0.0], [0.0, 0.0, 0.0], 0.01))
    x_end = xs[:, -1]
    if not np.all(np.isfinite(x_end)):
        raise TrimError(
            f"{model.formulation} straight glide at delta_s = {delta_s}: expected the 60 s "
            "simulation used as first guess to stay finite, got a divergence"
        )
    return x_end[_IDX]


def _check_physical(
    model: ParafoilModel, x: Array, sink: float, beta: float, delta_s: float, delta_a: float
) -> None:
    """Reject roots of the trim equations that are not a flight (e.g. flying sideways)."""
    where = f"{model.formulation} trim at delta_s = {delta_s}, delta_a = {delta_a}"
    if not sink > 0.0:
        raise TrimError(f"{where}: expected a descending glide, got a sink rate of {sink:.3g} m/s")
    if abs(beta) > np.deg2rad(45.0):
        raise TrimError(f"{where}: expected |sideslip| < 45 deg, got {np.rad2deg(beta):.1f} deg "
                        "(a root of the equations that is not a flight)")
    if np.any(np.abs(x[_ROLL_PITCH]) > np.deg2rad(85.0)):
        raise TrimError(f"{where}: expected |roll|, |pitch| < 85 deg, got "
                        f"{np.rad2deg(x[_ROLL_PITCH]).round(1).tolist()} deg")


def trim(
    model: ParafoilModel,
    delta_s: float,
    delta_a: float = 0.0,
    *,
    tol: float = 1e-10,
    max_iter: int = 60,
    continuation_steps: int = 8,
    guess: TrimPoint | None = None,
) -> TrimPoint:
    """Find the steady glide (``delta_a = 0``) or steady turn of a model in still air.

    Parameters
    ----------
    model : ParafoilModel
        Any formulation; ``ninedof`` goes to
        :func:`trim_ninedof` (Newton from the mapped ``rigid6``
        trim, or from ``guess``; ``max_iter`` and ``continuation_steps`` do not apply).
    delta_s : float
        Symmetric brake in [0, 1].
    delta_a : float
        Asymmetric brake in [-1, 1]; non-zero gives a steady turn.
    tol : float
        Max-abs residual of the eight trimmed derivatives to reach (SI units).
    max_iter : int
        Newton iterations per continuation step.
    continuation_steps : int
        Equal ``delta_a`` increments from the straight glide to the requested turn.
    guess : TrimPoint, optional
        Start from this point instead (a neighbouring trim, e.g. in a sweep).

    Returns
    -------
    TrimPoint

    Raises
    ------
    TrimError
        If the inputs are out of range or Newton's method does not reach ``tol``.
    """
    lo, hi = model.input_lower, model.input_upper
    for name, val, a, b in (("delta_s", delta_s, lo[0], hi[0]), ("delta_a", delta_a, lo[1], hi[1])):
        if not (np.isfinite(val) and a <= val <= b):
            raise TrimError(f"{name}: expected a value in [{a}, {b}], got {val}")
    if model.formulation in TWO_BODY_FORMULATIONS:
        return _trim_two_body(model, delta_s, delta_a, tol, guess)
    z, norm, total_it = _solve(model, delta_s, delta_a, tol, max_iter, continuation_steps, guess)
    if not norm <= tol:
        hint = ""
        if model.formulation == "seed6" and delta_a != 0.0:
            hint = (" (seed6 has no side force, so nothing balances the centripetal force of a "
                    "turn and no steady turn exists; use rigid6)")
        raise TrimError(
            f"{model.formulation} trim at delta_s = {delta_s}, delta_a = {delta_a}: expected a "
            f"residual <= {tol:g}, got {norm:.3g}{hint}"
        )
    x = np.zeros(model.nx)
    x[_IDX] = z
    u = np.array([delta_s, delta_a], dtype=float)
    tp = _trim_point(model, x, u, model.xdot(x, u), norm, total_it)
    _check_physical(model, x, tp.sink_rate, tp.beta, delta_s, delta_a)
    return tp


def _solve(model: ParafoilModel, delta_s: float, delta_a: float, tol: float, max_iter: int,
           continuation_steps: int, guess: TrimPoint | None) -> tuple[Array, float, int]:
    """Newton from ``guess``, else from the simulated straight glide and by continuation in
    ``delta_a``: the unknowns, the residual and the iterations taken."""
    f = _residual_function(model)
    total_it = 0
    if guess is not None:
        z = guess.x[_IDX].copy()
        z, norm, it = _newton(f, z, np.array([delta_s, delta_a]), tol, max_iter)
        total_it += it
        if norm > tol:
            guess = None  # fall back to the full path below
    if guess is None:
        try:
            z = _initial_guess(model, delta_s)
        except SimulationError as exc:  # pragma: no cover - defensive
            raise TrimError(str(exc)) from exc
        z, norm, it = _newton(f, z, np.array([delta_s, 0.0]), tol, max_iter)
        total_it += it
        targets = (
            list(np.linspace(0.0, delta_a, continuation_steps + 1)[1:]) if delta_a != 0.0 else []
        )
        for da in targets:
            z, norm, it = _newton(f, z, np.array([delta_s, da]), tol, max_iter)
            total_it += it
    return z, norm, total_it


def _trim_point(model: ParafoilModel, x: Array, u: Array, xd: Array, residual: float,
                iterations: int) -> TrimPoint:
    """The :class:`TrimPoint` of a solved state ``x`` with inputs ``u`` and derivative ``xd``."""
    V, alpha, beta = model.air(x)
    horiz = float(np.hypot(xd[_N], xd[_E]))
    sink = float(-xd[_UP])
    return TrimPoint(
        formulation=model.formulation,
        vehicle=model.vehicle.name,
        x=x,
        u=u,
        airspeed=V,
        alpha=alpha,
        beta=beta,
        glide_ratio=horiz / sink if sink > 0 else float("inf"),
        sink_rate=sink,
        horizontal_speed=horiz,
        turn_rate=float(xd[_PSI]),
        residual=residual,
        iterations=iterations,
    )


def _trim_two_body(
    model: ParafoilModel, delta_s: float, delta_a: float, tol: float, guess: TrimPoint | None
) -> TrimPoint:
    """:func:`trim` of ``ninedof``; a guess that does not converge falls back to the default."""
    if guess is not None:
        if guess.formulation != model.formulation or guess.x.size != model.nx:
            raise TrimError(f"guess: expected a trim of {model.formulation} ({model.nx} states), "
                            f"got one of {guess.formulation} ({guess.x.size} states)")
        try:
            return trim_ninedof(model, delta_s, delta_a, tol=tol, guess=guess.x)
        except TrimError:
            pass  # start again from the mapped rigid6 trim
    return trim_ninedof(model, delta_s, delta_a, tol=tol)


def trim_ninedof(
    model: ParafoilModel,
    delta_s: float,
    delta_a: float = 0.0,
    *,
    tol: float = 1e-10,
    guess: npt.ArrayLike | None = None,
) -> TrimPoint:
    """Steady glide or steady turn of a ``ninedof`` model in still air, by Newton's method.

    Unknowns: all states but position and canopy heading (``psi = 0``; ``psi_p`` is the relative
    heading); equations: their derivatives zero, the payload heading rate equal to the canopy's.
    The first guess is the ``rigid6`` trim of the same vehicle mapped by
    :func:`~mpc_parafoil.model.dynamics.ninedof.from_rigid6`.

    Parameters
    ----------
    model : ParafoilModel
        A ``ninedof`` model.
    delta_s, delta_a : float
        Brakes, in the input box.
    tol : float
        Max-abs residual to reach (SI units).
    guess : (18,) array, optional
        First guess instead of the mapped ``rigid6`` trim.

    Raises
    ------
    TrimError
        If the inputs are out of range or Newton's method fails.
    """
    if model.formulation != "ninedof":
        raise ModelError(f"model: expected formulation 'ninedof', got {model.formulation!r}")
    lo, hi = model.input_lower, model.input_upper
    for name, val, a, b in (("delta_s", delta_s, lo[0], hi[0]), ("delta_a", delta_a, lo[1], hi[1])):
        if not (np.isfinite(val) and a <= val <= b):
            raise TrimError(f"{name}: expected a value in [{a}, {b}], got {val}")
    if guess is None:
        rigid = trim(build_model(model.vehicle, "rigid6", model.options), delta_s, delta_a)
        x_guess = from_rigid6(rigid.x, model.vehicle)
    else:
        x_guess = np.asarray(guess, dtype=float).ravel()
        if x_guess.size != _NX9 or not np.all(np.isfinite(x_guess)):
            raise ModelError(f"guess: expected {_NX9} finite values, got {x_guess.size}")
    idx = list(_NINEDOF_TRIM_IDX)
    z = ca.SX.sym("z", len(idx))
    u = ca.SX.sym("u", model.nu)
    x = ca.SX.zeros(_NX9)
    for k, i in enumerate(idx):
        x[i] = z[k]
    f = model.dynamics(x, u, ca.DM.zeros(3))
    res = ca.vertcat(f[_BEFORE_PSI_P], f[_PSI_P] - f[_PSI9], f[_AFTER_PSI_P])
    solver = ca.rootfinder("ninedof_trim", "newton", ca.Function("g", [z, u], [res]),
                           {"abstol": tol, "max_iter": 100, "error_on_fail": False})
    z0 = x_guess[idx].copy()
    z0[idx.index(_PSI_P)] -= x_guess[_PSI9]  # relative heading
    u0 = np.array([delta_s, delta_a], dtype=float)
    zs = np.asarray(solver(z0, u0), dtype=float).ravel()
    x_trim = np.zeros(_NX9)
    x_trim[idx] = zs
    xd = model.xdot(x_trim, u0)
    norm = float(np.max(np.abs(np.concatenate([xd[_BEFORE_PSI_P], [xd[_PSI_P] - xd[_PSI9]],
                                                 xd[_AFTER_PSI_P]]))))
    if not (np.isfinite(norm) and norm <= max(tol, 1e-9)):
        raise TrimError(f"ninedof trim at delta_s = {delta_s}, delta_a = {delta_a}: expected a "
                        f"residual <= {tol:g}, got {norm:.3g}")
    return _trim_point(model, x_trim, u0, xd, norm, int(solver.stats().get("iter_count", 0)))
