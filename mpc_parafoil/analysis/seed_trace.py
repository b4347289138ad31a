"""The exact elements of ``seed6``'s wind-axes Jacobian, reached from the seed's formulas by
named corrections.

:func:`trace_seed_elements` explains every element of the seed's A and B (eqs. 6.33-6.50) as a
chain of :data:`CORRECTIONS` (derivation errors, approximations, differences of the model);
:func:`seed6_closed_form` collects the last link of every chain into a
:class:`~mpc_parafoil.analysis.linearize.LinearModel`, which the tests hold against CasADi's
Jacobian. :mod:`mpc_parafoil.analysis.seed_linear` hands these names on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mpc_parafoil.analysis.linearize import WIND_STATES, LinearModel
from mpc_parafoil.analysis.seed_elements import (
    SeedPoint,
    element_index,
    operating_point,
    seed_elements,
    seed_factors,
    wind_point,
)
from mpc_parafoil.analysis.trim_point import TrimPoint
from mpc_parafoil.errors import ModelError
from mpc_parafoil.model import INPUT_NAMES
from mpc_parafoil.model.vehicle import Vehicle

__all__ = [
    "AGREE_RTOL",
    "CLOSE_RTOL",
    "CORRECTIONS",
    "ZERO_ATOL",
    "Category",
    "Correction",
    "ElementTrace",
    "seed6_closed_form",
    "trace_seed_elements",
]

_NZ = len(WIND_STATES)
Chains = dict[str, list[tuple[str, float]]]  # element -> (correction code, value after it)

Category = Literal["derivation", "approximation", "model"]

#: Relative difference up to which an element agrees with the exact Jacobian.
AGREE_RTOL = 1e-9
#: Relative difference up to which an element is "close" (model-structure effects of a few %).
CLOSE_RTOL = 0.10
#: Absolute size (SI units) below which an exact Jacobian entry counts as zero.
ZERO_ATOL = 1e-8


@dataclass(frozen=True)
class Correction:
    """One named link in the chain from the seed's formula to the exact Jacobian.

    Attributes
    ----------
    code : str
        Key of :data:`CORRECTIONS`, e.g. ``"D-S"`` (derivation: missing ``S``).
    category : {"derivation", "approximation", "model"}
        ``derivation``: an error in the algebra (sign, missing factor, wrong coefficient, a term
        the seed's own equations contain but its linearization leaves out); ``approximation``: a
        term lost by a simplification (``alpha0 ~ 0``); ``model``: ``seed6`` (the seed's code)
        is a different model from the one section 6.3 linearizes.
    text : str
        What is corrected.
    value : float
        The element after this correction (SI units, radians).
    delta : float
        Change made by this correction.
    """

    code: str
    category: Category
    text: str
    value: float
    delta: float


@dataclass(frozen=True)
class ElementTrace:
    """One element of A or B: the seed's value and how it becomes the exact one.

    Attributes
    ----------
    name : str
        ``"A13"``, ``"B72"``: the seed's 1-based numbering.
    row, column : str
        State of the row, state or input of the column.
    equation : str
        Where the seed defines it.
    as_written, consistent : float
        The seed's formula with the vehicle's numbers, literally and with per-degree coefficients
        converted to per radian (0 where the seed has a zero).
    corrections : tuple of Correction
        Starting from ``consistent``; the last value is the exact element of ``seed6``.
    """

    name: str
    row: str
    column: str
    equation: str
    as_written: float
    consistent: float
    corrections: tuple[Correction, ...]

    @property
    def exact(self) -> float:
        """The exact element of ``seed6`` (closed form)."""
        return self.corrections[-1].value if self.corrections else self.consistent

    @property
    def relative_difference(self) -> float:
        """``abs(consistent - exact) / abs(exact)``; inf where only the exact element is 0."""
        diff = abs(self.consistent - self.exact)
        if abs(self.exact) <= ZERO_ATOL:
            return 0.0 if diff <= ZERO_ATOL else math.inf
        return diff / abs(self.exact)

    @property
    def verdict(self) -> Literal["agrees", "close", "wrong"]:
        """``agrees`` (within :data:`AGREE_RTOL`), ``close`` (:data:`CLOSE_RTOL`) or ``wrong``."""
        rel = self.relative_difference
        if rel <= AGREE_RTOL:
            return "agrees"
        return "close" if rel <= CLOSE_RTOL else "wrong"


#: Every correction used by :func:`trace_seed_elements`: code -> (category, what it corrects).
CORRECTIONS: dict[str, tuple[Category, str]] = {
    "D-coef": ("derivation", "wrong coefficient: CDo, CLo, Cmo where the derivative with respect "
               "to VT of q S C needs the full coefficient at trim (rho VT S C)"),
    "D-sign": ("derivation", "sign error: g2 of eq. 6.15 has + cos(beta) sin(phi) cos(theta) "
               "(A24); eq. 6.37 has -(m+A) VT0 dRs, the element list 6.48 drops the minus (A29)"),
    "D-drag": ("derivation", "a drag term in the sideslip equation: eq. 6.37 repeats "
               "-rho VT0 S CDo dVT of eq. 6.36, but at beta = 0 the drag has no side part"),
    "D-Q": ("derivation", "the kinematic +Q of alpha_dot (present in eqs. 6.18 and 6.25) is "
            "left out of eq. 6.38"),
    "D-VT": ("derivation", "missing factor 1/VT0: eq. 6.38 has (m+C) VT0 on the left"),
    "D-S": ("derivation", "missing factor S: the moments are q S b Cn and q S c Cm"),
    "D-rate": ("derivation", "missing factor b/(2 VT0) of the non-dimensional yaw rate "
               "r b/(2 VT) of eq. 4.69"),
    "D-Jy": ("derivation", "wrong inertia factor: (Jyy + m zcg^2)/det(x-z block) where "
             "1/(Jyy + m zcg^2 + IB) belongs; the pitch axis is not coupled to the x-z block"),
    "D-proj": ("derivation", "moment not rotated: the inertia is put in stability axes (eqs. "
               "6.19-6.22) but the body yaw moment is used as the stability-axis one, losing "
               "its part N sin(alpha0) about the stability roll axis"),
    "D-pend": ("derivation", "pendulum moments -m g zcg sin(phi) cos(theta) and -m g zcg "
               "sin(theta) of eq. 4.37 left out (eq. 6.27 keeps Maero only)"),
    "D-quad": ("derivation", "the brake derivative at delta_f0 != 0 needs 2 C_df2 delta_f0"),
    "P-rates": ("approximation", "alpha0 ~ 0: stability-axis rates used as body rates in the "
                "Euler kinematics (eq. 4.26) and in the yaw damping; p = Ps cos a0 - Rs sin a0, "
                "r = Ps sin a0 + Rs cos a0 (the seed's x0 has alpha = 0)"),
    "P-munk": ("approximation", "alpha0 ~ 0 in the Munk moment: eq. 6.27 takes v ~ (VT, VT "
               "sin beta, 0), losing cos(alpha0) in yaw, the roll part -(C-B) VT^2 sin(alpha0) "
               "and the pitch part -(A-C) u w"),
    "M-drag": ("model", "drag direction of eq. 4.36 (seed6): [cos a, 0, -sin a] is not opposite "
               "to the air velocity; along the velocity the drag is CD cos 2a, and it has a "
               "lift-wise part CD sin 2a; it turns the wrong way when alpha changes"),
    "M-am": ("model", "apparent mass diagonal in body axes (m+A along x, m+B along y, m+C along "
             "z) in seed6, not in wind axes as eq. 6.25 writes it; with C >> A this couples "
             "airspeed, angle of attack and pitch rate"),
    "M-body": ("model", "forces fixed in the body x-z plane (eq. 4.36, no side force): sideslip "
               "does not turn the drag, whose side part then cancels the gravity term m g2"),
    "M-jxz": ("model", "product-of-inertia sign: the seed's formulas take the tensor as "
              "[[Jxx, 0, -Jxz], ...] (eq. 4.38) while its code puts +Jxz in it"),
    "M-munk": ("model", "the seed's code (seed6) drops the Munk moment -v x (K v) that eq. 6.26 "
               "keeps"),
    "M-veh": ("model", "coefficients of the vehicle that the seed does not have (Cl_p, Cl_da, "
              "Cl_beta, Cn_beta, Cm_q, CD_alpha2)"),
}


def _chain(name: str, seed: dict[str, tuple[float, str]], written: dict[str, tuple[float, str]],
           steps: list[tuple[str, float]]) -> ElementTrace:
    value, eq = seed.get(name, (0.0, "6.43/6.44: zero"))
    prev = value
    out = []
    for code, val in steps:
        if abs(val - prev) > 1e-13 * max(1.0, abs(val), abs(prev)):
            cat, text = CORRECTIONS[code]
            out.append(Correction(code, cat, text, float(val), float(val - prev)))
            prev = val
    mat, i, j = element_index(name)
    col = WIND_STATES[j] if mat == "A" else INPUT_NAMES[j]
    return ElementTrace(name=name, row=WIND_STATES[i], column=col, equation=eq,
                        as_written=written.get(name, (0.0, ""))[0], consistent=value,
                        corrections=tuple(out))


def trace_seed_elements(
    vehicle: Vehicle, trim: TrimPoint, *, munk_moment: bool = False
) -> tuple[ElementTrace, ...]:
    """Explain every element of the seed's A and B against the exact ``seed6`` Jacobian.

    For each element that the seed writes or that the exact wind-axes Jacobian of ``seed6`` has
    (above :data:`ZERO_ATOL`), the chain starts at the seed's formula in consistent units and
    applies one correction of :data:`CORRECTIONS` at a time, mostly derivation errors and
    approximations first, model differences last; the last value is the exact element in closed
    form. Corrections that change nothing for the given vehicle (e.g. roll damping for the
    seed's, which has none) are omitted. The split between corrections depends on their order;
    their sum does not.

    Parameters
    ----------
    vehicle : Vehicle
        Any vehicle flown with ``seed6``.
    trim : TrimPoint
        A ``seed6`` straight glide of that vehicle.
    munk_moment : bool
        Compare with ``seed6`` built with ``ModelOptions(munk_moment=True)`` (the seed's eq. 6.26
        keeps the Munk moment, its code does not), linearized at the same point.

    Returns
    -------
    tuple of ElementTrace
        In the order A (row by row), then B.
    """
    if trim.formulation != "seed6":
        raise ModelError(f"trim: expected a trim of formulation 'seed6', got {trim.formulation!r}")
    o = operating_point(vehicle, trim)
    seed = seed_elements(o, "consistent")
    written = seed_elements(o, "as_written")
    st_ = {**_force_chains(vehicle, o), **_moment_chains(o, munk_moment)}
    order = sorted(st_, key=lambda n: (n[0], int(n[1]), int(n[2])))
    traces = [_chain(n, seed, written, st_[n]) for n in order]
    return tuple(t for t in traces
                 if t.consistent != 0.0 or t.as_written != 0.0 or abs(t.exact) > ZERO_ATOL)


def _force_chains(vehicle: Vehicle, o: SeedPoint) -> Chains:
    """The chains of the force and kinematic rows (``VT, beta, alpha, phi, theta, psi``):
    element name -> ``(correction, value after it)``."""
    r, k, QS, V, m, g, rho, S = o.raw, o.k, o.QS, o.V, o.m, o.g, o.rho, o.S
    sa, ca, st, ct = math.sin(o.a), math.cos(o.a), math.sin(o.th), math.cos(o.th)
    s2, c2 = math.sin(2 * o.a), math.cos(2 * o.a)
    mA, mB, mC = m + o.Am, m + o.Bm, m + o.Cmass
    # aerodynamic derivatives per radian at the trim (a_c: canopy angle in the file's unit)
    a_c = k * (o.a - vehicle.canopy.rigging)
    CLa = k * r["CL_alpha"]
    CDa = k * r["CD_alpha"] + 2 * k * r["CD_alpha2"] * a_c
    CLd = r["CL_ds"]
    CDd = r["CD_ds"] + 2 * r["CD_ds2"] * o.ds
    CL, CD = o.CL, o.CD
    # body-axes forces of eq. 4.36 at trim and their derivatives (alpha, delta_s)
    Fx, Fz = QS * (CL * sa - CD * ca), QS * (-CL * ca + CD * sa)
    Fxa = QS * (CLa * sa + CL * ca - CDa * ca + CD * sa)
    Fza = QS * (-CLa * ca + CL * sa + CDa * sa + CD * ca)
    Fxd, Fzd = QS * (CLd * sa - CDd * ca), QS * (-CLd * ca + CDd * sa)
    return {
        "A11": [("D-coef", -2 * QS * CD / (V * mA)),
                ("M-drag", -2 * QS * CD * c2 / (V * mA)),
                ("M-am", 2 / V * (ca * Fx / mA + sa * Fz / mC))],
        "A13": [("M-veh", (-QS * CDa + m * g * math.cos(o.a - o.th)) / mA),
                ("M-drag", QS * (CL - CDa * c2 + CD * s2) / mA),
                ("M-am", ca * Fxa / mA + sa * Fza / mC)],
        "A15": [("M-am", -m * g * (ca * ct / mA + sa * st / mC))],
        "A18": [("M-am", V * sa * ca * (mA / mC - mC / mA))],
        "A21": [("D-drag", 0.0)],
        "A22": [("M-body", 0.0)],
        "A24": [("D-sign", m * g * ct / (mB * V))],
        "A27": [("M-am", sa * ca * (mC - mA) / mB)],
        "A29": [("D-sign", -mA / mB), ("M-am", -(mA * ca**2 + mC * sa**2) / mB)],
        "A31": [("D-coef", -rho * S * CL / mC),
                ("M-drag", rho * S * (-CL + CD * s2) / mC),
                ("M-am", 2 / V**2 * (ca * Fz / mC - sa * Fx / mA))],
        "A33": [("M-drag", QS * (-CLa + CDa * s2 + CD * c2) / (mC * V)),
                ("M-am", (ca * Fza / mC - sa * Fxa / mA) / V)],
        "A35": [("M-am", m * g * (sa * ct / mA - ca * st / mC) / V)],
        "A38": [("D-Q", 1.0), ("M-am", ca**2 * mA / mC + sa**2 * mC / mA)],
        "A47": [("P-rates", ca + math.tan(o.th) * sa)],
        "A49": [("P-rates", -sa + math.tan(o.th) * ca)],
        "A58": [],
        "A67": [("P-rates", sa / ct)],
        "A69": [("P-rates", ca / ct)],
        "B11": [("D-quad", -QS * CDd / mA),
                ("M-drag", -QS * CDd * c2 / mA),
                ("M-am", ca * Fxd / mA + sa * Fzd / mC)],
        "B31": [("D-VT", -QS * CLd / (mC * V)),
                ("M-drag", QS * (-CLd + CDd * s2) / (mC * V)),
                ("M-am", (ca * Fzd / mC - sa * Fxd / mA) / V)],
    }


def _moment_chains(o: SeedPoint, munk_moment: bool) -> Chains:
    """The chains of the moment rows (``Ps, Q, Rs``): element name -> ``(correction, value
    after it)``; ``munk_moment`` keeps the Munk moment in the exact elements."""
    r, k, QS, V, m, g, rho, S = o.raw, o.k, o.QS, o.V, o.m, o.g, o.rho, o.S
    sa, ca, ct = math.sin(o.a), math.cos(o.a), math.cos(o.th)
    c2 = math.cos(2 * o.a)
    Cma = k * r["Cm_alpha"]
    Cmd = r["Cm_ds"] + 2 * r["Cm_ds2"] * o.ds
    Cm = o.Cm
    # seed6 inertia J_1 + m zcg^2 + K_I; d(Ps)/dt = GL7 L + GN7 N, d(Rs)/dt = GL9 L + GN9 N
    mz2 = m * o.z**2
    ja, jd, jc, Jy = o.Jxx + mz2 + o.IA, o.Jzz + o.IC, o.Jxz, o.Jyy + mz2 + o.IB
    det = ja * jd - jc**2
    GN7, GN9 = (ja * sa - jc * ca) / det, (ja * ca + jc * sa) / det
    GL7, GL9 = (jd * ca - jc * sa) / det, -(jd * sa + jc * ca) / det
    f7w, f8w, f9w = seed_factors(o, o.Jxz)
    f7m, _, f9m = seed_factors(o, -o.Jxz)
    # body moment derivatives, N m per unit of the variable
    qsb = QS * o.b
    Nr, Lp = qsb * k * r["Cn_r"] * o.b / (2 * V), qsb * k * r["Cl_p"] * o.b / (2 * V)
    Nda, Lda = qsb * r["Cn_da"], qsb * r["Cl_da"]
    Nb, Lb = qsb * k * r["Cn_beta"], qsb * k * r["Cl_beta"]
    pend = -m * g * o.z * ct
    yaw_munk, roll_munk = -(o.Bm - o.Am) * V**2, -(o.Cmass - o.Bm) * V**2
    qsc_Jy = QS * o.c / Jy
    st_: Chains = {}
    for row, f_w, f_m, GN, GL in (("7", f7w, f7m, GN7, GL7), ("9", f9w, f9m, GN9, GL9)):
        munk = GN * yaw_munk * ca + GL * roll_munk * sa
        kept = munk if munk_moment else 0.0
        st_[f"A{row}2"] = [("M-jxz", f_m * yaw_munk), ("D-proj", GN * yaw_munk),
                           ("P-munk", munk), ("M-munk", kept), ("M-veh", kept + GL * Lb + GN * Nb)]
        st_[f"A{row}4"] = [("D-pend", GL * pend)]
        st_[f"A{row}7"] = [("P-rates", GN * Nr * sa), ("M-veh", GN * Nr * sa + GL * Lp * ca)]
        st_[f"A{row}9"] = [("D-S", f_w * qsb * k * r["Cn_r"]), ("D-rate", f_w * Nr),
                           ("M-jxz", f_m * Nr), ("D-proj", GN * Nr), ("P-rates", GN * Nr * ca),
                           ("M-veh", GN * Nr * ca - GL * Lp * sa)]
        st_[f"B{row}2"] = [("D-S", f_w * Nda), ("M-jxz", f_m * Nda), ("D-proj", GN * Nda),
                           ("M-veh", GN * Nda + GL * Lda)]
    a81, a83 = 2 * qsc_Jy * Cm / V, qsc_Jy * Cma
    pitch_munk = o.Cmass - o.Am  # d/d(u w) of the Munk pitch moment -(A - C) u w
    st_["A81"] = [("D-S", f8w * rho * V * S * o.c * r["Cm0"]),
                  ("D-coef", f8w * rho * V * S * o.c * Cm), ("D-Jy", a81)]
    st_["A83"] = [("D-S", f8w * QS * o.c * Cma), ("D-Jy", a83)]
    if munk_moment:
        st_["A81"].append(("P-munk", a81 + 2 * pitch_munk * V * sa * ca / Jy))
        st_["A83"].append(("P-munk", a83 + pitch_munk * V**2 * c2 / Jy))
    st_["A85"] = [("D-pend", pend / Jy)]
    st_["A88"] = [("M-veh", qsc_Jy * k * r["Cm_q"] * o.c / (2 * V))]
    st_["B81"] = [("D-quad", f8w * 0.5 * rho * V**2 * o.c * Cmd),
                  ("D-S", f8w * QS * o.c * Cmd), ("D-Jy", qsc_Jy * Cmd)]
    return st_


def seed6_closed_form(
    vehicle: Vehicle, trim: TrimPoint, *, munk_moment: bool = False
) -> LinearModel:
    """The exact wind-axes linearization of ``seed6`` at a straight glide, in closed form.

    What eqs. 6.36-6.50 become when derived without error for the seed's own model (its code):
    the last value of every chain of :func:`trace_seed_elements`. It equals
    ``linearize(build_model(vehicle, "seed6"), trim, axes="wind")`` to rounding (tested).

    Parameters
    ----------
    vehicle : Vehicle
        Any vehicle flown with ``seed6``.
    trim : TrimPoint
        A ``seed6`` straight glide of that vehicle.
    munk_moment : bool
        Include the Munk moment (``ModelOptions(munk_moment=True)``), at the same point.

    Returns
    -------
    LinearModel
        ``axes="wind"``, ``formulation="seed6-closed-form"``.
    """
    A = np.zeros((_NZ, _NZ))
    B = np.zeros((_NZ, len(INPUT_NAMES)))
    for t in trace_seed_elements(vehicle, trim, munk_moment=munk_moment):
        mat, i, j = element_index(t.name)
        (A if mat == "A" else B)[i, j] = t.exact
    return LinearModel(
        A=A, B=B, E=np.zeros((_NZ, 3)), state_names=WIND_STATES, input_names=INPUT_NAMES,
        x0=wind_point(trim), u0=np.array(trim.u, dtype=float), xdot0=np.zeros(_NZ),
        axes="wind", formulation="seed6-closed-form", vehicle=vehicle.name,
        meta={"munk_moment": munk_moment, "delta_s": float(trim.u[0])},
    )
