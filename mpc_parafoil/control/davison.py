"""Davison's servo design: the augmented pair, its controllability, the gains, default poles.

The continuous-time mathematics of :class:`~mpc_parafoil.control.pole_placement.PolePlacement`
(its module docstring gives the law): :func:`check_controllability` (PBH at every eigenvalue, the
plant's controllability, Davison's rank condition), :func:`davison_gains`
(:func:`scipy.signal.place_poles` on the augmented pair) and :func:`default_poles` from the
open-loop modes of the wind-axes linearization.
"""

from __future__ import annotations

import math
import warnings
from typing import Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.linearize import WIND_STATES, LinearModel
from mpc_parafoil.errors import SolverError

__all__ = [
    "AUGMENTED_STATES",
    "INPUTS",
    "LAT",
    "LON",
    "OUTPUTS",
    "PATTERN_SPREAD",
    "augment",
    "check_controllability",
    "check_poles",
    "davison_gains",
    "default_poles",
    "sorted_poles",
]

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]

OUTPUTS: tuple[str, ...] = ("alpha", "psi")
AUGMENTED_STATES: tuple[str, ...] = (*WIND_STATES, "xi_alpha", "xi_psi")
INPUTS: tuple[str, ...] = ("delta_s", "delta_a")
# blocks of the augmented state: longitudinal with delta_s, lateral with delta_a
LON: tuple[int, ...] = tuple(AUGMENTED_STATES.index(n)
                             for n in ("VT", "alpha", "theta", "Q", "xi_alpha"))
LAT: tuple[int, ...] = tuple(AUGMENTED_STATES.index(n)
                             for n in ("beta", "phi", "psi", "Ps", "Rs", "xi_psi"))
PATTERN_SPREAD = 1.25
"""Ratio of natural frequencies between successive placed pairs of :func:`default_poles`."""


def augment(A: Array, B: Array, C: Array) -> tuple[Array, Array]:
    """Davison's augmented pair ``([[A, 0], [C, 0]], [[B], [0]])`` of ``A`` (n, n), ``B``
    (n, m) and ``C`` (p, n), as in :func:`davison_gains`."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return (np.block([[A, np.zeros((n, p))], [C, np.zeros((p, p))]]),
            np.vstack([B, np.zeros((p, m))]))


def sorted_poles(p: npt.ArrayLike) -> CArray:
    """Poles sorted by real part, then imaginary part (1/s).

    Parameters
    ----------
    p : array of complex
        Poles, 1/s.
    """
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
    Aa, Ba = augment(A_, B_, C_)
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


def check_poles(poles: npt.ArrayLike, n: int, rank_b: int) -> CArray:
    """``poles`` as a complex array if they can be placed: ``n`` finite, stable, in conjugate
    pairs, none repeated more than ``rank_b`` times; else :class:`SolverError`.

    Parameters
    ----------
    poles : array of complex
        Requested closed-loop poles, 1/s.
    n : int
        Their expected number (states + integrators).
    rank_b : int
        Rank of the augmented input matrix.
    """
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size != n:
        raise SolverError(f"poles: expected {n} closed-loop poles (states + integrators), "
                          f"got {p.size}")
    if not np.all(np.isfinite(p)):
        raise SolverError(f"poles: expected finite values, got {[_fmt(v) for v in p]}")
    if np.any(p.real >= 0.0):
        bad = [_fmt(v) for v in p if v.real >= 0.0]
        raise SolverError(f"poles: expected real parts < 0 (a stable closed loop), got {bad}")
    if not np.allclose(sorted_poles(p), sorted_poles(p.conj()), rtol=1e-12, atol=0.0):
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
    Aa, Ba = augment(A_, B_, C_)
    want = check_poles(poles, n + p, int(np.linalg.matrix_rank(Ba)))
    import scipy.signal  # here: its import takes about a second, and only the design needs it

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
        Continuous wind-axes model (states :data:`~mpc_parafoil.analysis.linearize.WIND_STATES`).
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
        return tuple(complex(v) for v in sorted_poles(p))
    out: list[complex] = []
    for idx in (LON[:-1], LAT[:-1]):
        blk = lin.A[np.ix_(idx, idx)]
        out += list(sorted_poles(_block_poles(np.linalg.eigvals(blk), 1, bandwidth, damping,
                                         keep_damping)))
    return tuple(complex(v) for v in out)
