"""Pole placement with integral action (Davison), the seed's section 6.5.1.

Plant: the exact wind-axes linearization (:func:`~mpc_parafoil.linearize.linearize`,
``axes="wind"``, navigation states dropped) about the straight glide at the design brake,
``z = [VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]``, inputs ``u = [delta_s, delta_a]`` (the
seed's ``[delta_f, delta_a]``). Outputs (seed eq. 6.53) ``y = C z = [alpha, psi]``: ``alpha`` is
the wind-axes angle of attack ``atan2(w, u)`` of the mass-centre air velocity (the body angle,
about 10 deg above the canopy angle from the chord that :class:`~mpc_parafoil.trim.TrimPoint`
reports), ``psi`` the heading. The seed calls the second output the track; its ``C`` picks the
heading, which differs from the track by the crab angle in wind.

Davison's servo adds ``xi`` with ``d xi/dt = y - r`` (seed eqs. 6.54-6.59):

.. math::
    \\dot{\\bar z} = \\begin{bmatrix} A & 0 \\\\ C & 0 \\end{bmatrix} \\bar z
        + \\begin{bmatrix} B \\\\ 0 \\end{bmatrix} u
        + \\begin{bmatrix} 0 \\\\ -I \\end{bmatrix} r, \\qquad
    u = u_0 - K (z - z_0) - K_i \\xi

and ``[K, K_i]`` from :func:`scipy.signal.place_poles` on the augmented pair. The reference
enters only through the integrators, as in the seed. Before placing, the augmented pair is
checked: the PBH rank test at every eigenvalue, the controllability of ``(A, B)`` and Davison's
condition ``rank [[A, B], [C, 0]] = n + p``; a failure raises :class:`SolverError` naming the
mode no input moves (``seed6``, whose course is uncontrollable, fails here).

The law is designed in continuous time and run at the sample time ``dt`` (input held, the
integrators advanced by forward Euler); the constructor checks that the sampled loop is stable.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt
import scipy.signal

from mpc_parafoil._checks import float_array, is_finite, short_repr
from mpc_parafoil.control.base import AttitudeReference, Fallback, SolveStatus, StepResult
from mpc_parafoil.errors import ModelError, SolverError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.linearize import WIND_STATES, LinearModel, discretize, linearize, wind_axes_state
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.performance import performance
from mpc_parafoil.polar import GlidePolar
from mpc_parafoil.trim import trim

if TYPE_CHECKING:
    from mpc_parafoil.navigation import Estimate

__all__ = [
    "AUGMENTED_STATES",
    "OUTPUTS",
    "PolePlacement",
    "PolePlacementSettings",
    "alpha_for_glide_ratio",
    "check_controllability",
    "davison_gains",
    "default_poles",
]

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]

OUTPUTS: tuple[str, ...] = ("alpha", "psi")
AUGMENTED_STATES: tuple[str, ...] = (*WIND_STATES, "xi_alpha", "xi_psi")
INPUTS: tuple[str, ...] = ("delta_s", "delta_a")
# blocks of the augmented state: longitudinal with delta_s, lateral with delta_a
LON: tuple[int, ...] = (0, 2, 4, 7, 9)      # VT, alpha, theta, Q, xi_alpha
LAT: tuple[int, ...] = (1, 3, 5, 6, 8, 10)  # beta, phi, psi, Ps, Rs, xi_psi
PATTERN_SPREAD = 1.25
"""Ratio of natural frequencies between successive placed pairs of :func:`default_poles`."""


def _augment(A: Array, B: Array, C: Array) -> tuple[Array, Array]:
    """Davison's augmented pair ``([[A, 0], [C, 0]], [[B], [0]])``."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return (np.block([[A, np.zeros((n, p))], [C, np.zeros((p, p))]]),
            np.vstack([B, np.zeros((p, m))]))


def _sorted(p: npt.ArrayLike) -> CArray:
    p_ = np.asarray(p, dtype=complex)
    return p_[np.lexsort((p_.imag, p_.real))]


def _fmt(p: complex) -> str:
    return f"{p.real:.4g}" if p.imag == 0 else f"{p.real:.4g}{p.imag:+.4g}j"


def _combination(vec: CArray, names: tuple[str, ...]) -> str:
    v = np.real(vec * np.exp(-1j * np.angle(vec[np.argmax(np.abs(vec))])))
    v = v / v[np.argmax(np.abs(v))]
    return " ".join(f"{c:+.3g} {n}" for c, n in zip(v, names, strict=True) if abs(c) > 0.01)


def _pbh(A: Array, B: Array, tol: float) -> tuple[complex, float, CArray] | None:
    """Worst PBH mode ``(lambda, ratio, left vector)`` if one is below ``tol``, else None."""
    n = A.shape[0]
    scale = float(np.linalg.svd(np.hstack([A, B]), compute_uv=False)[0]) or 1.0
    worst: tuple[complex, float, CArray] | None = None
    lams = list(np.linalg.eigvals(A))
    if any(abs(lam) < 1e-6 * scale for lam in lams):
        lams.append(0.0)  # a defective zero is computed slightly off it
    for lam in lams:
        U, s, _ = np.linalg.svd(np.hstack([lam * np.eye(n) - A, B]))
        ratio = float(s[-1] / scale)
        if ratio < tol and (worst is None or ratio < worst[1]):
            worst = (complex(lam), ratio, U[:, -1])
    return worst


def check_controllability(A: npt.ArrayLike, B: npt.ArrayLike, C: npt.ArrayLike,
                          rank_tol: float = 1e-10,
                          names: tuple[str, ...] | None = None) -> None:
    """Check that Davison's augmented pair can have all its poles placed.

    Three rank tests, each relative to the largest singular value of the matrices involved:
    the PBH test of the augmented pair ``([[A, 0], [C, 0]], [[B], [0]])`` at each of its
    eigenvalues, the PBH test of ``(A, B)``, and Davison's condition
    ``rank [[A, B], [C, 0]] = n + p`` (no transmission zero at ``s = 0``).

    Parameters
    ----------
    A : (n, n) array
        State matrix, 1/s.
    B : (n, m) array
        Input matrix.
    C : (p, n) array
        Output matrix (``p <= m``).
    rank_tol : float
        Singular values below ``rank_tol`` times the largest count as zero.
    names : tuple of str, optional
        Names of the ``n`` states, for the message (default ``x0, x1, ...``).

    Raises
    ------
    SolverError
        If the augmented pair is not controllable; the message gives the mode and the
        combination of states that no input moves, and which of the two conditions fails.
    """
    A_, B_, C_ = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C))
    n, m, p = A_.shape[0], B_.shape[1], C_.shape[0]
    if A_.shape != (n, n) or B_.shape[0] != n or C_.shape[1] != n or p > m:
        raise SolverError(f"check_controllability: expected A (n, n), B (n, m), C (p, n) with "
                          f"p <= m, got {A_.shape}, {B_.shape}, {C_.shape}")
    names = names if names is not None and len(names) == n else tuple(f"x{i}" for i in range(n))
    xi_names = tuple(f"xi_{names[int(np.flatnonzero(row)[0])]}" if np.count_nonzero(row) == 1
                     else f"xi_{i}" for i, row in enumerate(C_))
    aug_names = (*names, *xi_names)
    Aa, Ba = _augment(A_, B_, C_)
    M = np.block([[A_, B_], [C_, np.zeros((p, m))]])
    s = np.linalg.svd(M, compute_uv=False)
    rank = int(np.sum(s > rank_tol * s[0]))
    plant = _pbh(A_, B_, rank_tol)
    aug = _pbh(Aa, Ba, rank_tol)
    if aug is None and plant is None and rank == n + p:
        return
    parts = []
    if aug is not None:
        lam, ratio, vec = aug
        parts.append(f"an uncontrollable mode at lambda = {_fmt(lam)} (PBH ratio {ratio:.2g} < "
                     f"rank_tol {rank_tol:g}), no input moves {_combination(vec, aug_names)}")
    if plant is not None:
        lam, ratio, vec = plant
        parts.append(f"the plant (A, B) itself is uncontrollable at lambda = {_fmt(lam)} "
                     f"(combination {_combination(vec, names)})")
    if rank < n + p:
        parts.append(f"Davison's condition fails: expected rank [[A, B], [C, 0]] = n + p = "
                     f"{n + p}, got {rank} (smallest singular value ratio {s[-1] / s[0]:.2g}), "
                     "a transmission zero at s = 0")
    raise SolverError("controllability: expected a controllable augmented pair "
                      "([[A, 0], [C, 0]], [[B], [0]]), got " + "; ".join(parts))


def _check_poles(poles: npt.ArrayLike, n: int, rank_b: int) -> CArray:
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size != n:
        raise SolverError(f"poles: expected {n} closed-loop poles (states + integrators), "
                          f"got {p.size}")
    if not np.all(np.isfinite(p)):
        raise SolverError(f"poles: expected finite values, got {[_fmt(v) for v in p]}")
    if np.any(p.real >= 0.0):
        bad = [_fmt(v) for v in p if v.real >= 0.0]
        raise SolverError(f"poles: expected real parts < 0 (a stable closed loop), got {bad}")
    if not np.allclose(_sorted(p), _sorted(p.conj()), rtol=1e-12, atol=0.0):
        raise SolverError(f"poles: expected complex poles in conjugate pairs, got "
                          f"{[_fmt(v) for v in p]}")
    for v in p:
        mult = int(np.sum(np.abs(p - v) <= 1e-9 * max(1.0, abs(v))))
        if mult > rank_b:
            raise SolverError(f"poles: expected no pole repeated more than rank B = {rank_b} "
                              f"times (scipy.signal.place_poles), got {_fmt(v)} {mult} times")
    return p


def davison_gains(A: npt.ArrayLike, B: npt.ArrayLike, C: npt.ArrayLike, poles: npt.ArrayLike,
                  rank_tol: float = 1e-10) -> tuple[Array, Array]:
    """Davison's servo gains: ``u = -K x - Ki xi``, ``d xi/dt = C x - r``.

    Parameters
    ----------
    A : (n, n) array
        State matrix, 1/s.
    B : (n, m) array
        Input matrix.
    C : (p, n) array
        Output matrix.
    poles : (n + p,) array
        Closed-loop poles of the augmented system, 1/s: real parts < 0, complex ones in conjugate
        pairs, none repeated more than ``rank B`` times.
    rank_tol : float
        Tolerance of the rank tests of :func:`check_controllability`.

    Returns
    -------
    K : (m, n) array
        State feedback.
    Ki : (m, p) array
        Integral gain.

    Raises
    ------
    SolverError
        If the augmented pair is not controllable, the poles are malformed, or
        :func:`scipy.signal.place_poles` fails or misses a pole by more than 1e-6 (relative).
    """
    A_, B_, C_ = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, C))
    check_controllability(A_, B_, C_, rank_tol)
    n, p = A_.shape[0], C_.shape[0]
    Aa, Ba = _augment(A_, B_, C_)
    want = _check_poles(poles, n + p, int(np.linalg.matrix_rank(Ba)))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # YT not converged: still exact poles
            res = scipy.signal.place_poles(Aa, Ba, want)
    except ValueError as exc:
        raise SolverError(f"place_poles: expected the poles {[_fmt(v) for v in want]} to be "
                          f"placeable with rank B = {np.linalg.matrix_rank(Ba)}, got: {exc}"
                          ) from exc
    Kfull = np.asarray(res.gain_matrix, dtype=float)
    got = np.linalg.eigvals(Aa - Ba @ Kfull)
    miss = max(float(np.min(np.abs(got - w))) / max(1.0, abs(w)) for w in want)
    if miss > 1e-6:
        raise SolverError(f"place_poles: expected the closed-loop poles within 1e-6 (relative) "
                          f"of the requested ones, got a miss of {miss:.3g}")
    return Kfull[:, :n], Kfull[:, n:]


def _pattern(k: int, bandwidth: float, damping: float) -> list[complex]:
    """``k`` poles from ``bandwidth`` up: pairs of damping ``damping``, successive pairs
    :data:`PATTERN_SPREAD` times faster, then (odd ``k``) one real pole at the next frequency;
    for ``damping = 1``, ``k`` real poles spread the same way (never a repeated pole)."""
    if damping >= 1.0:
        return [-bandwidth * PATTERN_SPREAD**i for i in range(k)]
    out: list[complex] = []
    i = 0
    while k - len(out) >= 2:
        pair = bandwidth * PATTERN_SPREAD**i * complex(-damping, math.sqrt(1.0 - damping**2))
        out += [pair, pair.conjugate()]
        i += 1
    if len(out) < k:
        out.append(-bandwidth * PATTERN_SPREAD**i)
    return out


def _block_poles(ev: npt.ArrayLike, n_int: int, bandwidth: float, damping: float,
                 keep_damping: float) -> list[complex]:
    kept: list[complex] = []
    slow = n_int
    for lam in np.asarray(ev, dtype=complex):
        w = abs(lam)
        if w < bandwidth or lam.real >= 0.0:
            slow += 1
            continue
        if -lam.real / w >= keep_damping:
            kept.append(complex(lam))
        else:  # poorly damped: same natural frequency, damping raised
            kept.append(w * complex(-damping, math.copysign(math.sqrt(1.0 - damping**2),
                                                            lam.imag)))
    return kept + _pattern(slow, bandwidth, damping)


def default_poles(lin: LinearModel, bandwidth: float = 0.5, damping: float = 0.8,
                  keep_damping: float = 0.6,
                  structure: Literal["decoupled", "coupled"] = "decoupled"
                  ) -> tuple[complex, ...]:
    """The default closed-loop poles, derived from the open-loop modes of ``lin``.

    Each open-loop pole with natural frequency ``|lambda| >= bandwidth`` stays where it is if
    its damping is at least ``keep_damping``, else it keeps its natural frequency and gets the
    damping ``damping``. The slower poles (the heading integrator, any slow or unstable mode)
    and the two integrator poles are placed at ``bandwidth``: pairs of damping ``damping``,
    successive pairs :data:`PATTERN_SPREAD` times faster, a last real pole if their number is
    odd.

    Parameters
    ----------
    lin : LinearModel
        Continuous wind-axes model (states :data:`~mpc_parafoil.linearize.WIND_STATES`).
    bandwidth : float
        Natural frequency of the placed slow poles, rad/s.
    damping : float
        Damping ratio of the placed poles.
    keep_damping : float
        Least damping ratio of an open-loop mode that is kept unchanged.
    structure : {"decoupled", "coupled"}
        ``decoupled``: the first 5 poles belong to the longitudinal block
        ``[VT, alpha, theta, Q, xi_alpha]``, the last 6 to the lateral block
        ``[beta, phi, psi, Ps, Rs, xi_psi]``; ``coupled``: the 11 poles, sorted.

    Returns
    -------
    tuple of complex
        11 poles, 1/s.
    """
    if lin.state_names != WIND_STATES or lin.dt is not None:
        raise SolverError(f"lin: expected a continuous model with states {list(WIND_STATES)}, "
                          f"got {list(lin.state_names)} (dt = {lin.dt})")
    if structure not in ("decoupled", "coupled") or not bandwidth > 0.0 or \
            not 0.0 < damping <= 1.0 or not 0.0 <= keep_damping <= 1.0:
        raise SolverError(f"default_poles: expected structure 'decoupled' or 'coupled', "
                          f"bandwidth > 0, damping in (0, 1], keep_damping in [0, 1], got "
                          f"{structure!r}, {bandwidth!r}, {damping!r}, {keep_damping!r}")
    if structure == "coupled":
        p = _block_poles(np.linalg.eigvals(lin.A), 2, bandwidth, damping, keep_damping)
        return tuple(complex(v) for v in _sorted(p))
    out: list[complex] = []
    for idx in (LON[:-1], LAT[:-1]):
        blk = lin.A[np.ix_(idx, idx)]
        out += list(_sorted(_block_poles(np.linalg.eigvals(blk), 1, bandwidth, damping,
                                         keep_damping)))
    return tuple(complex(v) for v in out)


def alpha_for_glide_ratio(model: ParafoilModel, glide_ratio: float,
                          polar: GlidePolar | None = None) -> float:
    """Wind-axes angle of attack reference for a glide ratio commanded by the guidance.

    The brake is read from the glide polar (:meth:`GlidePolar.brake_for_glide_ratio`, the
    branch from best glide to the steepest glide), the straight glide at that brake is trimmed,
    and its wind-axes ``alpha = atan2(w, u)`` returned.

    Parameters
    ----------
    model : ParafoilModel
        The formulation the controller is designed on.
    glide_ratio : float
        Wanted still-air glide ratio (horizontal over vertical speed).
    polar : GlidePolar, optional
        A polar of ``model`` (default: :func:`~mpc_parafoil.polar.glide_polar` of it, 11 trims).

    Returns
    -------
    float
        ``alpha`` reference, rad.

    Raises
    ------
    ModelError
        If ``polar`` is of another model or ``glide_ratio`` is outside its range.
    """
    polar = polar if polar is not None else performance(model).polar()
    if (polar.formulation, polar.vehicle) != (model.formulation, model.vehicle.name):
        raise ModelError(f"polar: expected a polar of {model.formulation} on "
                         f"{model.vehicle.name}, got one of {polar.formulation} on "
                         f"{polar.vehicle}")
    tp = trim(model, polar.brake_for_glide_ratio(float(glide_ratio)))
    return float(wind_axes_state(tp.x)[2])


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
        Default poles, see :func:`default_poles` (rad/s, -, -).
    poles : tuple of complex, optional
        The 11 closed-loop poles instead of the default, 1/s (order: see
        :func:`default_poles` for each ``structure``).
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


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


class PolePlacement:
    """Davison's pole placement with integral action on ``alpha`` and ``psi`` (module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The formulation it is designed on (normally ``rigid6``).
    settings : PolePlacementSettings, optional
        Sample time, poles, anti-windup, limits.
    linear : LinearModel, optional
        A continuous wind-axes model at an equilibrium to design on instead of the straight glide
        at ``settings.design_brake``.

    Attributes
    ----------
    K : (2, 9) array
        State feedback on the wind-axes deviation ``z - z0``.
    Ki : (2, 2) array
        Integral gain on ``xi = int (y - r) dt``.
    linear : LinearModel
        The design model; ``linear.x0``, ``linear.u0`` are ``z0``, ``u0``.
    poles : (11,) complex array
        The requested poles, 1/s.
    fallbacks : int
        Steps given non-finite numbers (state, wind or references), which returned the safe
        command (the design trim's brakes, saturated) instead of the law's.
    """

    def __init__(self, model: ParafoilModel, settings: PolePlacementSettings | None = None,
                 linear: LinearModel | None = None) -> None:
        self.model = model
        self.settings = s = settings or PolePlacementSettings()
        self.fallbacks = 0
        lo, hi = np.asarray(s.u_lower, dtype=float), np.asarray(s.u_upper, dtype=float)
        if np.any(lo < model.input_lower) or np.any(hi > model.input_upper):
            raise SolverError(f"u_lower, u_upper: expected a box within the model's "
                              f"{model.input_lower.tolist()} .. {model.input_upper.tolist()}, "
                              f"got {lo.tolist()} .. {hi.tolist()}")
        self.u_lower, self.u_upper = lo, hi
        if linear is None:
            linear = linearize(model, performance(model).trim(s.design_brake, 0.0), "wind")
        where = f"PolePlacement on {linear.vehicle} ({linear.formulation})"
        if linear.state_names != WIND_STATES or linear.input_names != INPUTS or \
                linear.dt is not None:
            raise SolverError(f"{where}: expected a continuous model with states "
                              f"{list(WIND_STATES)} and inputs {list(INPUTS)}, got "
                              f"{list(linear.state_names)}, {list(linear.input_names)}, "
                              f"dt = {linear.dt}")
        if float(np.max(np.abs(linear.xdot0))) > 1e-8:
            raise SolverError(f"{where}: expected an equilibrium (a straight glide), got "
                              f"max |xdot0| = {np.max(np.abs(linear.xdot0)):.3g}")
        if np.any(linear.u0 <= lo) or np.any(linear.u0 >= hi):
            raise SolverError(f"{where}: expected the design input {linear.u0.tolist()} "
                              f"inside the box {lo.tolist()} .. {hi.tolist()}")
        self.linear = linear
        A, B = linear.A, linear.B
        C = np.zeros((2, 9))
        C[0, WIND_STATES.index("alpha")] = C[1, WIND_STATES.index("psi")] = 1.0
        self.C = C
        try:
            check_controllability(A, B, C, s.rank_tol, WIND_STATES)
        except SolverError as exc:
            hint = (" (seed6 has no side force: the asymmetric brake turns the nose but not the "
                    "track; see docs/linearization.md and use rigid6)"
                    if linear.formulation == "seed6" else "")
            raise SolverError(f"{where} at delta_s = {linear.u0[0]:g}: {exc}{hint}") from exc
        poles = s.poles if s.poles is not None else default_poles(
            linear, s.bandwidth, s.damping, s.keep_damping, s.structure)
        self.poles = np.asarray(poles, dtype=complex)
        self.K, self.Ki = self._design(A, B, C, s)
        self._Ki_inv: Array = np.zeros((2, 2))
        if s.anti_windup == "back_calculation":
            if np.linalg.cond(self.Ki) > 1e10:
                raise SolverError(f"back_calculation: expected an invertible Ki, got condition "
                                  f"number {np.linalg.cond(self.Ki):.3g}")
            self._Ki_inv = np.asarray(np.linalg.inv(self.Ki), dtype=np.float64)
        rho = float(np.max(np.abs(self.discrete_closed_loop_poles())))
        if rho >= 1.0:
            raise SolverError(f"{where}: expected a stable sampled loop at dt = {s.dt:g} s, got "
                              f"spectral radius {rho:.4g}; shorten dt or slow the poles")
        self.reset()

    def _design(self, A: Array, B: Array, C: Array, s: PolePlacementSettings
                ) -> tuple[Array, Array]:
        n_aug = len(AUGMENTED_STATES)
        _check_poles(self.poles, n_aug, 2)
        if s.structure == "coupled":
            return davison_gains(A, B, C, self.poles, s.rank_tol)
        Aa, Ba = _augment(A, B, C)
        norm = max(float(np.max(np.abs(Aa))), float(np.max(np.abs(Ba))))
        cross = max(float(np.max(np.abs(Aa[np.ix_(LON, LAT)]))),
                    float(np.max(np.abs(Aa[np.ix_(LAT, LON)]))),
                    float(np.max(np.abs(Ba[list(LON), 1]))),
                    float(np.max(np.abs(Ba[list(LAT), 0]))))
        if cross > 1e-9 * norm:
            raise SolverError(f"structure='decoupled': expected uncoupled longitudinal and "
                              f"lateral blocks (a straight glide), got a coupling of "
                              f"{cross / norm:.3g} relative; use structure='coupled'")
        Kfull = np.zeros((2, n_aug))
        for j, (idx, poles) in enumerate(((LON, self.poles[:5]), (LAT, self.poles[5:]))):
            st = list(idx[:-1])
            try:
                K, Ki = davison_gains(A[np.ix_(st, st)], B[st, j:j + 1], C[j:j + 1, st], poles,
                                      s.rank_tol)
            except SolverError as exc:
                block = ("longitudinal", "lateral")[j]
                raise SolverError(f"{block} block {[AUGMENTED_STATES[i] for i in idx]}: "
                                  f"{exc}") from exc
            Kfull[j, st] = K[0]
            Kfull[j, idx[-1]] = Ki[0, 0]
        return Kfull[:, :9], Kfull[:, 9:]

    # ------------------------------------------------------------------ analysis
    def augmented(self) -> tuple[Array, Array]:
        """The augmented pair ``([[A, 0], [C, 0]], [[B], [0]])`` of the design."""
        return _augment(self.linear.A, self.linear.B, self.C)

    def closed_loop_poles(self) -> CArray:
        """Eigenvalues of the continuous closed loop ``A_aug - B_aug [K, Ki]``, 1/s, sorted."""
        Aa, Ba = self.augmented()
        return _sorted(np.linalg.eigvals(Aa - Ba @ np.hstack([self.K, self.Ki])))

    def discrete_closed_loop_poles(self) -> CArray:
        """Eigenvalues of the loop as run: ZOH plant at ``dt``, forward-Euler integrators."""
        dt = self.settings.dt
        d = discretize(self.linear, dt)
        M = np.block([[d.A - d.B @ self.K, -d.B @ self.Ki], [dt * self.C, np.eye(2)]])
        ev = np.linalg.eigvals(M)
        return ev[np.argsort(-np.abs(ev))]

    # ------------------------------------------------------------------ running
    def reset(self) -> None:
        """Zero the integrators and forget the engagement heading."""
        self.xi = np.zeros(2)
        self._psi0: float | None = None

    def step(self, t: float, estimate: Estimate, reference: AttitudeReference) -> StepResult:
        """One step of the :class:`~mpc_parafoil.control.base.Controller` contract:
        :meth:`solve` on the estimate's state and wind.

        Parameters
        ----------
        t : float
            Time, s (the law does not depend on it).
        estimate : Estimate
            Navigation output.
        reference : AttitudeReference
            Angle of attack and heading to hold, rad.
        """
        return self.solve(estimate.x, reference.alpha, reference.heading, wind=estimate.wind)

    def solve(self, x: npt.ArrayLike, alpha_ref: float, psi_ref: float,
              wind: npt.ArrayLike = (0.0, 0.0, 0.0)) -> StepResult:
        """One sample of the law; advances the integrators by ``dt``.

        The heading of the operating point is the measured ``psi`` at the first step after
        construction or :meth:`reset` (the dynamics do not depend on heading, so this is the
        same linear model and the engagement is bumpless).

        Parameters
        ----------
        x : (12,) array
            Model state (SI units, rad).
        alpha_ref : float
            Wind-axes angle of attack reference, rad (:func:`alpha_for_glide_ratio`).
        psi_ref : float
            Heading reference, rad.
        wind : (3,) array
            Wind at the vehicle, north-east-up, m/s (``alpha`` and ``VT`` are air-relative).

        Returns
        -------
        StepResult
            ``u = [delta_s, delta_a]`` (absolute, saturated); ``info`` holds ``u_unsaturated``,
            ``saturated``, ``error`` ``[alpha - alpha_ref, psi - psi_ref]`` (rad), ``xi`` (after
            the update) and ``integrating``. Non-finite numbers in ``x``, ``wind`` or the
            references give the safe command instead, the design trim's brakes (status
            ``FAILED``, ``Fallback.SAFE_COMMAND``, counted in :attr:`fallbacks`; the
            integrators are left as they are), like the MPCs' fallback.

        Raises
        ------
        SolverError
            If ``x`` or ``wind`` has the wrong size, or a reference is not a number.
        """
        t0 = time.perf_counter()
        x_ = np.asarray(x, dtype=float).ravel()
        w_ = np.asarray(wind, dtype=float).ravel()
        if x_.size != 12:
            raise SolverError(f"x: expected 12 finite state values, got {x_.size}: {x_}")
        if w_.size != 3:
            raise SolverError(f"wind: expected 3 finite values, m/s, got {w_}")
        for name, val in (("alpha_ref", alpha_ref), ("psi_ref", psi_ref)):
            if isinstance(val, bool) or not isinstance(val, int | float | np.floating):
                raise SolverError(f"{name}: expected a finite angle in rad, got {val!r}")
        if not (np.all(np.isfinite(x_)) and np.all(np.isfinite(w_))
                and math.isfinite(alpha_ref) and math.isfinite(psi_ref)):
            self.fallbacks += 1
            u_safe = np.clip(self.linear.u0, self.u_lower, self.u_upper)
            return StepResult(u=u_safe, status=SolveStatus.FAILED,
                              fallback=Fallback.SAFE_COMMAND,
                              solve_time=time.perf_counter() - t0, plan=u_safe[None, :],
                              info={"reason": "non-finite input"})
        s = self.settings
        xa = x_.copy()
        if np.any(w_ != 0.0):
            C_bi = np.asarray(dcm_body_from_ned(*x_[3:6]), dtype=float)
            xa[6:9] -= C_bi @ np.array([w_[0], w_[1], -w_[2]])
        z = wind_axes_state(xa)
        if self._psi0 is None:
            self._psi0 = float(z[5])
        dz = z - self.linear.x0
        dz[5] = z[5] - self._psi0
        e_psi = z[5] - psi_ref
        e = np.array([z[2] - alpha_ref, _wrap(e_psi) if s.wrap_heading else e_psi])
        u_raw = self.linear.u0 - self.K @ dz - self.Ki @ self.xi
        u = np.clip(u_raw, self.u_lower, self.u_upper)
        high, low = u_raw > self.u_upper, u_raw < self.u_lower
        integrating = np.ones(2, dtype=bool)
        if s.anti_windup == "conditional":
            du = -self.Ki * e[None, :]  # du[j, i]: push of integrator i on input j
            worse = (high[:, None] & (du > 0.0)) | (low[:, None] & (du < 0.0))
            integrating = ~np.any(worse, axis=0)
            self.xi = self.xi + s.dt * e * integrating
        elif s.anti_windup == "back_calculation":
            self.xi = self.xi + s.dt * (e - s.back_calculation_gain * self._Ki_inv @ (u - u_raw))
        else:
            self.xi = self.xi + s.dt * e
        info: dict[str, Any] = {"u_unsaturated": u_raw, "saturated": high | low, "error": e,
                                "xi": self.xi.copy(), "integrating": integrating}
        return StepResult(u=u, status=SolveStatus.NOT_AN_OPTIMIZER,
                          solve_time=time.perf_counter() - t0, plan=u[None, :], info=info)
