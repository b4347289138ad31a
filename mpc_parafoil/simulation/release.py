"""The seed's release state: level flight at the release airspeed, moving with the air mass."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model.base import STATE_NAMES
from mpc_parafoil.world.wind import wind_source

__all__ = ["release_state"]

Array = npt.NDArray[np.float64]
WindLike = Any  # None | (3,) | Callable[[float, Array], ArrayLike] | object with .at(t, pos)

_POSITION = [STATE_NAMES.index(n) for n in ("pN", "pE", "pU")]
_ALTITUDE = STATE_NAMES.index("pU")
_YAW = STATE_NAMES.index("psi")
_VELOCITY = [STATE_NAMES.index(n) for n in ("u", "v", "w")]


def release_state(
    altitude: float = 200.0,
    u: float = 7.0,
    w: float = 2.0,
    heading_deg: float = 0.0,
    wind: WindLike = None,
) -> Array:
    """The seed's release state (App. A: ``U = 7, W = 2`` m/s, level, no rates) at an altitude.

    The release velocity is relative to the air: an aircraft drops the vehicle moving with the
    air mass, so in a wind the inertial body velocity is ``[u, 0, w] + C_bi wind``.

    Parameters
    ----------
    altitude : float
        Release altitude, m (up).
    u, w : float
        Body x and z velocity relative to the air, m/s.
    heading_deg : float
        Yaw angle, deg (0 = north, positive clockwise from above).
    wind : optional
        The wind at release: a NEU vector (m/s), a callable ``w(t, position)`` or an object
        with ``at(t, position)`` (evaluated at t = 0); ``None`` for still air.

    Returns
    -------
    (12,) array
        The ``rigid6`` state in the order of :data:`~mpc_parafoil.model.STATE_NAMES`. The
        release state of a ``ninedof`` model (both bodies aligned, C at its place) is
        ``model.from_rigid6(release_state(...))``, i.e.
        :func:`~mpc_parafoil.model.dynamics.ninedof.from_rigid6`; for 12-state models that is the
        state itself.
    """
    x = np.zeros(len(STATE_NAMES))
    x[_ALTITUDE], x[_YAW] = altitude, np.deg2rad(heading_deg)
    x[_VELOCITY] = [u, 0.0, w]
    if wind is not None:
        w0 = np.asarray(wind_source(wind).at(0.0, x[_POSITION]), dtype=float).ravel()
        c_bi = np.asarray(ca.DM(dcm_body_from_ned(0.0, 0.0, x[_YAW])))
        x[_VELOCITY] += c_bi @ np.array([w0[0], w0[1], -w0[2]])
    return x
