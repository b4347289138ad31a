"""The seed's hand linearization at a point: its numbers and its elements as written.

The operating point of eqs. 6.33-6.50 (:class:`SeedPoint`: the vehicle's numbers at a straight
glide) and every element the seed writes (:func:`seed_elements`), shared by
:mod:`mpc_parafoil.analysis.seed_linear` (the seed's model as written) and
:mod:`mpc_parafoil.analysis.seed_trace` (the chains of corrections to the exact Jacobian).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.linearize import WIND_STATES
from mpc_parafoil.analysis.trim_point import TrimPoint
from mpc_parafoil.errors import ModelError
from mpc_parafoil.model import STATE_NAMES
from mpc_parafoil.model.apparent_mass import lissaman_brown
from mpc_parafoil.model.vehicle import Vehicle

__all__ = [
    "SeedPoint",
    "Units",
    "element_index",
    "operating_point",
    "seed_elements",
    "seed_factors",
    "wind_point",
]

Array = npt.NDArray[np.float64]
Units = Literal["as_written", "consistent"]

_VT, _BETA, _ALPHA, _PHI, _THETA = (WIND_STATES.index(n)
                                    for n in ("VT", "beta", "alpha", "phi", "theta"))
_RATES = [WIND_STATES.index(n) for n in ("Ps", "Q", "Rs")]


@dataclass(frozen=True)
class SeedPoint:
    """Everything the seed's formulas need, evaluated at a trim point (SI units, radians).

    Attributes
    ----------
    m, g, rho : float
        Mass (kg), gravity (m/s^2), air density (kg/m^3).
    S, b, c, z : float
        Canopy area (m^2), span and chord (m), height of the canopy above the mass centre (m).
    V, a, th, ds : float
        Airspeed ``VT0`` (m/s), body angle of attack ``alpha0`` and pitch ``theta0`` (rad),
        symmetric brake.
    k : float
        Degrees per unit of the coefficients' angles (180/pi per degree, else 1).
    raw : dict
        The aerodynamic coefficients as the vehicle file holds them.
    CL, CD, Cm : float
        Lift, drag and pitch-moment coefficients at the trim.
    Am, Bm, Cmass, IA, IB, IC : float
        Lissaman-Brown apparent masses (kg) and inertias (kg m^2).
    Jxx, Jyy, Jzz, Jxz : float
        Inertia of the vehicle file, kg m^2.
    """

    m: float
    g: float
    rho: float
    S: float
    b: float
    c: float
    z: float
    V: float
    a: float
    th: float
    ds: float
    k: float
    raw: dict[str, float]
    CL: float
    CD: float
    Cm: float
    Am: float
    Bm: float
    Cmass: float
    IA: float
    IB: float
    IC: float
    Jxx: float
    Jyy: float
    Jzz: float
    Jxz: float

    @property
    def QS(self) -> float:
        """Dynamic pressure times area at the trim, N."""
        return 0.5 * self.rho * self.V**2 * self.S


def wind_point(trim: TrimPoint) -> Array:
    """Wind-axes state ``[VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]`` of a trim.

    Parameters
    ----------
    trim : TrimPoint
        A trim of a 12-state formulation.
    """
    x = dict(zip(STATE_NAMES, (float(s) for s in trim.x), strict=True))
    phi, theta, psi = x["phi"], x["theta"], x["psi"]
    u, v, w, p, q, r = x["u"], x["v"], x["w"], x["p"], x["q"], x["r"]
    VT = math.sqrt(u * u + v * v + w * w)
    al = math.atan2(w, u)
    return np.array([VT, math.asin(v / VT), al, phi, theta, psi,
                     p * math.cos(al) + r * math.sin(al), q,
                     -p * math.sin(al) + r * math.cos(al)])


def operating_point(vehicle: Vehicle, trim: TrimPoint) -> SeedPoint:
    """The numbers of the seed's formulas at a straight glide of ``vehicle``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose numbers go into the formulas.
    trim : TrimPoint
        A straight glide of it.

    Raises
    ------
    ModelError
        If the trim is of another vehicle or not a straight glide.
    """
    if trim.vehicle != vehicle.name:
        raise ModelError(f"trim: expected a trim of vehicle {vehicle.name!r}, got one of "
                         f"{trim.vehicle!r}")
    z0 = wind_point(trim)
    if max(abs(z0[_BETA]), abs(z0[_PHI])) > 1e-6 or np.max(np.abs(z0[_RATES])) > 1e-8 \
            or abs(float(trim.u[1])) > 1e-12:
        raise ModelError(
            "trim: expected a straight glide (beta = phi = 0, no rotation, delta_a = 0; seed "
            f"eqs. 6.6-6.9, 6.28-6.32), got beta = {z0[_BETA]:.3g} rad, phi = {z0[_PHI]:.3g} "
            f"rad, rates {np.round(z0[_RATES], 9).tolist()} rad/s, delta_a = "
            f"{float(trim.u[1]):g}"
        )
    ae, cp = vehicle.aero, vehicle.canopy
    k = 180.0 / math.pi if ae.convention == "seed_per_degree" else 1.0
    ds = float(trim.u[0])
    a_c = k * (z0[_ALPHA] - cp.rigging)  # canopy angle of attack in the coefficients' unit
    A, B, C, IA, IB, IC = (float(x) for x in lissaman_brown(vehicle, z0[_ALPHA] - cp.rigging))
    J = vehicle.mass.inertia_matrix
    return SeedPoint(
        m=vehicle.mass.mass, g=vehicle.environment.gravity, rho=vehicle.environment.air_density,
        S=cp.area, b=cp.span, c=cp.chord, z=-cp.position[2], V=float(z0[_VT]),
        a=float(z0[_ALPHA]), th=float(z0[_THETA]), ds=ds, k=k,
        raw={name: float(getattr(ae, name)) for name in (
            "CL0", "CL_alpha", "CL_ds", "CD0", "CD_alpha", "CD_alpha2", "CD_ds", "CD_ds2",
            "Cl_beta", "Cl_p", "Cl_da", "Cm0", "Cm_alpha", "Cm_q", "Cm_ds", "Cm_ds2",
            "Cn_beta", "Cn_r", "Cn_da")},
        CL=ae.CL0 + ae.CL_alpha * a_c + ae.CL_ds * ds,
        CD=ae.CD0 + ae.CD_alpha * a_c + ae.CD_alpha2 * a_c**2 + ae.CD_ds * ds + ae.CD_ds2 * ds**2,
        Cm=ae.Cm0 + ae.Cm_alpha * a_c + ae.Cm_ds * ds + ae.Cm_ds2 * ds**2,
        Am=A, Bm=B, Cmass=C, IA=IA, IB=IB, IC=IC,
        Jxx=float(J[0, 0]), Jyy=float(J[1, 1]), Jzz=float(J[2, 2]), Jxz=float(J[0, 2]),
    )


def seed_factors(o: SeedPoint, jxz: float) -> tuple[float, float, float]:
    """The inertia factors of eqs. 6.39-6.41 (Ps, Q and Rs rows) with a given ``Jxz``.

    Parameters
    ----------
    o : SeedPoint
        The operating point.
    jxz : float
        Product of inertia put into the formulas, kg m^2.
    """
    mz2 = o.m * o.z**2
    det = (o.Jxx + o.IA + mz2) * (o.Jzz + o.IC) - jxz**2
    f7 = (0.5 * (o.Jxx - o.Jzz + o.IA - o.IC + mz2) * math.sin(2 * o.a)
          + jxz * math.cos(2 * o.a)) / det
    f8 = (o.Jyy + mz2) / det
    f9 = ((o.Jxx + o.IA + mz2) * math.cos(o.a) ** 2 + (o.Jzz + o.IC) * math.sin(o.a) ** 2
          - jxz * math.sin(2 * o.a)) / det
    return f7, f8, f9


def seed_elements(o: SeedPoint, units: Units) -> dict[str, tuple[float, str]]:
    """Eqs. 6.33-6.50 as written: element name -> (value, equation).

    Parameters
    ----------
    o : SeedPoint
        The operating point.
    units : {"as_written", "consistent"}
        The coefficients as the file holds them, or the per-degree ones per radian.
    """
    kc = o.k if units == "consistent" else 1.0
    r = o.raw
    m, g, V, a, th, S, rho = o.m, o.g, o.V, o.a, o.th, o.S, o.rho
    qv2 = 0.5 * rho * V**2
    mA, mB, mC = m + o.Am, m + o.Bm, m + o.Cmass
    sa, ca, st, ct = math.sin(a), math.cos(a), math.sin(th), math.cos(th)
    f7, f8, f9 = seed_factors(o, o.Jxz)
    munk = -(o.Bm - o.Am) * V**2
    return {
        "A11": (-rho * V * S * r["CD0"] / mA, "6.36, 6.48"),
        "A13": ((-qv2 * S * kc * r["CD_alpha"] + m * g * (sa * st + ca * ct)) / mA, "6.36, 6.48"),
        "A15": (-m * g * (sa * st + ca * ct) / mA, "6.36, 6.48"),
        "A21": (-rho * S * r["CD0"] / mB, "6.37, 6.48"),
        "A22": (m * g * (ca * st - sa * ct) / (mB * V), "6.37, 6.48"),
        "A24": (-m * g * ct / (mB * V), "6.37, 6.48"),
        "A29": (mA / mB, "6.48 (eq. 6.37: minus)"),
        "A31": (-rho * S * r["CL0"] / mC, "6.38, 6.48"),
        "A33": ((-qv2 * S * kc * r["CL_alpha"] + m * g * (ca * st - sa * ct)) / (mC * V),
                "6.38, 6.48"),
        "A35": (m * g * (sa * ct - ca * st) / (mC * V), "6.38, 6.48"),
        "A47": (1.0, "6.33, 6.48"),
        "A49": (math.tan(th), "6.33, 6.48"),
        "A58": (1.0, "6.34, 6.48"),
        "A69": (1.0 / ct, "6.35, 6.48"),
        "A72": (f7 * munk, "6.39, 6.49"),
        "A79": (f7 * qv2 * o.b * kc * r["Cn_r"], "6.39, 6.49"),
        "A81": (f8 * rho * V * o.c * r["Cm0"], "6.40, 6.49"),
        "A83": (f8 * qv2 * o.c * kc * r["Cm_alpha"], "6.40, 6.49 (eq. 6.40: b)"),
        "A92": (f9 * munk, "6.41, 6.49"),
        "A99": (f9 * qv2 * o.b * kc * r["Cn_r"], "6.41, 6.49"),
        "B11": (-qv2 * S * r["CD_ds"] / mA, "6.36, 6.50"),
        "B31": (-qv2 * S * r["CL_ds"] / mC, "6.38, 6.50"),
        "B72": (f7 * qv2 * o.b * r["Cn_da"], "6.39, 6.50"),
        "B81": (f8 * qv2 * o.c * r["Cm_ds"], "6.40, 6.50 (eq. 6.40: b)"),
        "B92": (f9 * qv2 * o.b * r["Cn_da"], "6.41, 6.50"),
    }


def element_index(name: str) -> tuple[str, int, int]:
    """``"A13"`` -> ``("A", 0, 2)``: the matrix and the 0-based row and column of an element.

    Parameters
    ----------
    name : str
        The seed's 1-based name of an element of A or B.
    """
    return name[0], int(name[1]) - 1, int(name[2]) - 1
