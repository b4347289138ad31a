"""Aerodynamic coefficient build-ups and wind-axis force directions.

Two conventions are supported (``AeroCoefficients.convention``):

* ``"per_radian"``: angles and non-dimensional rates in radians (the usual flight-mechanics form);
* ``"seed_per_degree"``: what the seed's code does, angle of attack and sideslip in degrees and the
  body rates passed through ``rad2deg`` before being made non-dimensional.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from mpc_parafoil.model.vehicle import AeroCoefficients

__all__ = ["Coefficients", "coefficients", "wind_axes"]

Sym = Any


@dataclass(frozen=True)
class Coefficients:
    """Non-dimensional force (wind axes) and moment (body axes) coefficients."""

    CL: Sym
    CD: Sym
    CY: Sym
    Cl: Sym
    Cm: Sym
    Cn: Sym


def coefficients(
    aero: AeroCoefficients,
    alpha: Sym,
    beta: Sym,
    rates: Sym,
    airspeed: Sym,
    delta_s: Sym,
    delta_a: Sym,
    span: float,
    chord: float,
) -> Coefficients:
    """Evaluate the coefficient build-up of :class:`~mpc_parafoil.model.vehicle.AeroCoefficients`.

    Parameters
    ----------
    aero : AeroCoefficients
        The vehicle's coefficients and their convention.
    alpha, beta : expression
        Canopy angle of attack (from the chord) and sideslip, rad.
    rates : expression (3,)
        Body angular rates ``[p, q, r]``, rad/s.
    airspeed : expression
        Canopy airspeed, m/s (must be positive).
    delta_s, delta_a : expression
        Symmetric brake in [0, 1] and asymmetric brake in [-1, 1], dimensionless.
    span, chord : float
        Reference span and chord, m.
    """
    if aero.convention == "seed_per_degree":
        k = 180.0 / math.pi
    else:
        k = 1.0
    a = k * alpha
    b = k * beta
    p_hat = k * rates[0] * span / (2.0 * airspeed)
    q_hat = k * rates[1] * chord / (2.0 * airspeed)
    r_hat = k * rates[2] * span / (2.0 * airspeed)
    c = aero
    return Coefficients(
        CL=c.CL0 + c.CL_alpha * a + c.CL_ds * delta_s,
        CD=c.CD0 + c.CD_alpha * a + c.CD_alpha2 * a**2 + c.CD_ds * delta_s + c.CD_ds2 * delta_s**2,
        CY=c.CY_beta * b,
        Cl=c.Cl_beta * b + c.Cl_p * p_hat + c.Cl_da * delta_a,
        Cm=c.Cm0 + c.Cm_alpha * a + c.Cm_q * q_hat + c.Cm_ds * delta_s + c.Cm_ds2 * delta_s**2,
        Cn=c.Cn_beta * b + c.Cn_r * r_hat + c.Cn_da * delta_a,
    )


def wind_axes(alpha_body: Sym, beta: Sym) -> tuple[Sym, Sym, Sym]:
    """Unit vectors of the wind axes in body components.

    ``x_w`` points along the air-relative velocity, ``z_w`` lies in the body x-z plane and points
    down for small angles, ``y_w`` completes the right-handed set. Drag acts along ``-x_w``, side
    force along ``y_w`` and lift along ``-z_w``.

    Parameters
    ----------
    alpha_body : expression
        Body angle of attack ``atan2(w, u)`` of the air-relative velocity, rad.
    beta : expression
        Sideslip ``asin(v / V)``, rad.
    """
    ca_, sa = ca.cos(alpha_body), ca.sin(alpha_body)
    cb, sb = ca.cos(beta), ca.sin(beta)
    x_w = ca.vertcat(ca_ * cb, sb, sa * cb)
    y_w = ca.vertcat(-ca_ * sb, cb, -sa * sb)
    z_w = ca.vertcat(-sa, 0, ca_)
    return x_w, y_w, z_w
