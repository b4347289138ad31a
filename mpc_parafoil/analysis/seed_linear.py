"""The seed's hand-derived linear model (its section 6.3) and what it should have been.

The seed (Tweddle 2006, section 6.3) linearizes its parafoil by hand in wind axes, state
``[VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]``, input ``[delta_f, delta_a]`` (``delta_f`` is
our ``delta_s``), about a straight glide. This module gives three things:

* :func:`seed_analytic_linearization`: eqs. 6.33-6.50 **as written**, element by element, at a
  trim point; with ``units="consistent"`` the per-degree coefficients are converted to per radian
  first, so that unit errors can be told from derivation errors;
* :func:`seed_characteristic_polynomials`: eqs. 6.46-6.47 as written, to compare with
  :func:`subblock_polynomials` (``np.poly`` of the 4x4 blocks);
* :func:`trace_seed_elements`: for every element, the chain of named corrections (derivation
  errors, approximations, differences in the model) that leads from the seed's formula to the
  exact wind-axes Jacobian of ``seed6``, in closed form. :func:`seed6_closed_form` collects the
  last link of every chain into a :class:`~mpc_parafoil.analysis.linearize.LinearModel`; the tests
  check it against CasADi's Jacobian, which is what makes the explanations trustworthy (they live in
  :mod:`mpc_parafoil.analysis.seed_trace`, the seed's numbers at a point in
  :mod:`mpc_parafoil.analysis.seed_elements`; this module hands their names on).

Readings of the mangled text (``docs/linearization.md`` has the full list):

* ``alpha0`` is the **body** angle of attack ``atan2(w, u)`` of the trim, the angle of the seed's
  eq. 6.12 and of its wind-axes rotation 6.17; the coefficients at trim use the canopy angle
  (body minus rigging), but the seed's formulas only need ``CLo, CDo, Cmo`` and slopes;
* ``theta0`` and ``VT0`` are the trim's (the seed's ``x0`` of section 6.3 lists ``alpha = theta
  = 0`` but its elements use ``alpha0, theta0``);
* where an equation and the element list disagree, the element list (6.48-6.50) is implemented:
  ``A29 = (m+A)/(m+B)`` (eq. 6.37 has the minus sign), ``A83, B81`` with the chord (eq. 6.40 has
  ``b``);
* ``Jxz`` is the number of Table 4.1 put into the seed's Stevens & Lewis formulas; ``Cmdf`` is the
  vehicle's linear brake coefficient (the code's value; Table 4.2 swaps it with ``Cmdf2``);
* the inertias are ``J_1`` of the vehicle file plus the ``m zcg^2`` the formulas add, and the
  apparent-mass terms ``A, B, C, IA, IB, IC`` are the vehicle's Lissaman-Brown values at the
  trim's canopy angle of attack (no air density for the seed's vehicle, as in its code).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.linearize import WIND_STATES, LinearModel
from mpc_parafoil.analysis.seed_elements import (
    Units,
    element_index,
    operating_point,
    seed_elements,
    wind_point,
)
from mpc_parafoil.analysis.seed_trace import (
    AGREE_RTOL,
    CLOSE_RTOL,
    CORRECTIONS,
    ZERO_ATOL,
    Correction,
    ElementTrace,
    seed6_closed_form,
    trace_seed_elements,
)
from mpc_parafoil.analysis.trim_point import TrimPoint
from mpc_parafoil.errors import ModelError
from mpc_parafoil.model import INPUT_NAMES
from mpc_parafoil.model.vehicle import Vehicle

__all__ = [
    "AGREE_RTOL",
    "CLOSE_RTOL",
    "CORRECTIONS",
    "LATERAL_BLOCK",
    "LONGITUDINAL_BLOCK",
    "SEED_A_PATTERN",
    "SEED_B_PATTERN",
    "ZERO_ATOL",
    "Correction",
    "ElementTrace",
    "seed6_closed_form",
    "seed_analytic_linearization",
    "seed_characteristic_polynomials",
    "subblock_polynomials",
    "trace_seed_elements",
]

Array = npt.NDArray[np.float64]

_NZ = len(WIND_STATES)

#: Wind-axes states of the seed's lateral and longitudinal 4x4 blocks (eqs. 6.46, 6.47).
LATERAL_BLOCK: tuple[str, ...] = ("beta", "phi", "Ps", "Rs")
LONGITUDINAL_BLOCK: tuple[str, ...] = ("VT", "alpha", "theta", "Q")


def _pattern(rows: list[str]) -> npt.NDArray[np.bool_]:
    return np.array([[ch == "x" for ch in row] for row in rows], dtype=bool)


#: Non-zero pattern of the seed's A, eq. 6.43 (rows and columns in :data:`WIND_STATES` order).
SEED_A_PATTERN = _pattern([
    "x.x.x....", "xx.x....x", "x.x.x....", "......x.x", ".......x.",
    "........x", ".x......x", "x.x......", ".x......x",
])
#: Non-zero pattern of the seed's B, eq. 6.44 (columns ``delta_s, delta_a``).
SEED_B_PATTERN = _pattern(["x.", "..", "x.", "..", "..", "..", ".x", "x.", ".x"])


def seed_analytic_linearization(
    vehicle: Vehicle, trim: TrimPoint, units: Units = "as_written"
) -> LinearModel:
    """The seed's hand-derived wind-axes linear model, eqs. 6.33-6.50, at a straight glide.

    Each element is the seed's formula (this module cites the equation next
    to it) evaluated with the vehicle's numbers at the trim's ``VT0``, body ``alpha0`` and
    ``theta0``; every element the seed's eqs. 6.43-6.44 set to zero is zero. For example

    .. math::
        A_{13} = \\frac{-\\tfrac12 \\rho V_{T0}^2 S C_{D\\alpha}
                 + m g (\\sin\\alpha_0 \\sin\\theta_0 + \\cos\\alpha_0 \\cos\\theta_0)}{m + A}.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose numbers are put into the formulas (the seed's: ``seed-2006-verbatim``).
    trim : TrimPoint
        A straight glide of that vehicle (any formulation; ``seed6`` is the one the formulas
        describe). ``VT0 = |v|``, ``alpha0 = atan2(w, u)`` and ``theta0`` are taken from it.
    units : {"as_written", "consistent"}
        ``as_written``: the coefficients exactly as the vehicle file holds them, multiplying
        deviations in radians, as the seed's formulas would be evaluated (for the seed's
        per-degree vehicle ``CL_alpha, CD_alpha, Cm_alpha`` are per degree and ``Cn_r`` per
        degree of ``r b / 2V``); ``consistent``: those four converted to per radian first.
        Identical for a per-radian vehicle.

    Returns
    -------
    LinearModel
        ``axes="wind"``, states :data:`~mpc_parafoil.analysis.linearize.WIND_STATES`, inputs
        ``(delta_s, delta_a)``, ``E = 0``, ``x0`` the wind-axes trim state,
        ``formulation="seed-analytic"`` and ``meta["units"]``.

    Raises
    ------
    ModelError
        For an unknown ``units``, a trim of another vehicle, or a trim that is not a straight
        glide.
    """
    if units not in ("as_written", "consistent"):
        raise ModelError(f"units: expected 'as_written' or 'consistent', got {units!r}")
    o = operating_point(vehicle, trim)
    A = np.zeros((_NZ, _NZ))
    B = np.zeros((_NZ, len(INPUT_NAMES)))
    for name, (value, _) in seed_elements(o, units).items():
        mat, i, j = element_index(name)
        (A if mat == "A" else B)[i, j] = value
    return LinearModel(
        A=A, B=B, E=np.zeros((_NZ, 3)), state_names=WIND_STATES, input_names=INPUT_NAMES,
        x0=wind_point(trim), u0=np.array(trim.u, dtype=float), xdot0=np.zeros(_NZ),
        axes="wind", formulation="seed-analytic", vehicle=vehicle.name,
        meta={"units": units, "equations": "seed 6.33-6.50", "delta_s": float(trim.u[0])},
    )


def seed_characteristic_polynomials(A: npt.ArrayLike) -> tuple[Array, Array]:
    """Eqs. 6.46 (lateral) and 6.47 (longitudinal) as written, from the elements of ``A``.

    .. math::
        \\lambda^4 - (A_{22} + A_{99})\\lambda^3 + (A_{99}A_{22} - A_{92}A_{29})\\lambda^2
        - (A_{72}A_{24}A_{47} + A_{92}A_{24}A_{49})\\lambda
        + A_{99}A_{72}A_{24}A_{47} - A_{92}A_{24}A_{47}A_{79}

    and eq. 6.47 likewise with ``A11, A13, A15, A31, A33, A35, A58, A81, A83``. They are the
    characteristic polynomials of the :data:`LATERAL_BLOCK` and :data:`LONGITUDINAL_BLOCK`
    sub-blocks for a matrix with the seed's pattern (eq. 6.43); elements outside that pattern
    are ignored.

    Parameters
    ----------
    A : (9, 9) array
        A wind-axes state matrix (the seed's or any other; only the named elements are read).

    Returns
    -------
    lateral, longitudinal : (5,) arrays
        Coefficients, highest power first (the ``np.poly`` convention).
    """
    M = np.asarray(A, dtype=float)
    if M.shape != (_NZ, _NZ):
        raise ModelError(f"A: expected a ({_NZ}, {_NZ}) wind-axes state matrix, got shape "
                         f"{M.shape}")

    def e(ij: int) -> float:
        return float(M[ij // 10 - 1, ij % 10 - 1])

    lateral = np.array([
        1.0,
        -e(22) - e(99),
        e(99) * e(22) - e(92) * e(29),
        -e(72) * e(24) * e(47) - e(92) * e(24) * e(49),
        e(99) * e(72) * e(24) * e(47) - e(92) * e(24) * e(47) * e(79),
    ])  # eq. 6.46
    longitudinal = np.array([
        1.0,
        -e(33) - e(11),
        -e(31) * e(13) + e(33) * e(11),
        -e(81) * e(15) * e(58) - e(83) * e(35) * e(58),
        -e(83) * e(31) * e(15) * e(58) + e(81) * e(15) * e(58) * e(33)
        - e(81) * e(13) * e(35) * e(58) + e(83) * e(35) * e(58) * e(11),
    ])  # eq. 6.47
    return lateral, longitudinal


def subblock_polynomials(A: npt.ArrayLike) -> tuple[Array, Array]:
    """``np.poly`` of the :data:`LATERAL_BLOCK` and :data:`LONGITUDINAL_BLOCK` 4x4 blocks of ``A``.

    Parameters
    ----------
    A : (9, 9) array
        A wind-axes state matrix.

    Returns
    -------
    lateral, longitudinal : (5,) arrays
        Characteristic polynomial coefficients, highest power first.
    """
    M = np.asarray(A, dtype=float)
    if M.shape != (_NZ, _NZ):
        raise ModelError(f"A: expected a ({_NZ}, {_NZ}) wind-axes state matrix, got shape "
                         f"{M.shape}")
    out = []
    for block in (LATERAL_BLOCK, LONGITUDINAL_BLOCK):
        idx = [WIND_STATES.index(s) for s in block]
        out.append(np.real(np.poly(M[np.ix_(idx, idx)])))
    return out[0], out[1]
