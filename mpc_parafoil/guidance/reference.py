r"""References over a prediction horizon: the heading and the positions an MPC should track.

Both look ``N`` steps of ``dt`` ahead from the current estimate and predict the vehicle's
progress along the path with the ground speed of the wind triangle (the estimated wind, the
vehicle's horizontal airspeed, the track flown).

:func:`heading_reference` gives the desired heading ``psi_d[k]``, ``k = 1..N``, for a
heading-tracking MPC such as Slegers and Costello's (cost ``sum Q (psi_d - psi)^2 + R
delta_a^2``, 1 s steps, 10 s horizon; REFERENCES.md section 3). Two ways to map the desired
``x-y`` path into it:

``method="pursuit"`` (default)
    Roll a kinematic vehicle forward under the line-of-sight law that combines the path's
    track with a pursuit of the path:

    .. math::

        \chi_d = \chi_p(s) - \arctan(e / L), \qquad L = \max(k_a G, L_{min}),

    with ``e`` the cross-track error (positive right), ``s`` the closest point, ``chi_p`` the
    path's track there (each corner spread over ``L`` of path) and ``L`` the seed's lookahead
    distance (``G`` the segment glide ratio; ``chi_d`` points at the point ``L`` ahead on the
    path's tangent). ``psi_d[k]`` is the heading that flies ``chi_d`` in the wind at the
    predicted position ``k``. A cross-track error decays like ``exp(-s / L)`` with no
    overshoot; on a curve the law follows the tangent, so, unlike a pursuit of a point on the
    path, it does not cut inside. Past the path's end it heads back to the end point. With
    ``max_turn_rate`` the roll-out starts at the current heading and turns at most that fast,
    so the reference is one the vehicle can fly.

``method="lagrange"``
    Slegers and Costello's mapping as we read it: Lagrange interpolating polynomials
    ``N(sigma)``, ``E(sigma)`` through the current position and ``lagrange_points`` path
    points spaced ``L`` apart ahead of the closest point (``sigma`` the chord length between
    them), the vehicle advanced along the curve at the wind-triangle ground speed, and
    ``psi_d`` the heading that flies the curve's tangent; after the last node the path itself.
    The paper fits ``y(x)``; the parametric form here also works for paths that run
    north-south or turn back. The published details beyond REFERENCES.md are unverified.

Both reproduce a straight path exactly when the vehicle is on it. docs/guidance.md compares
them on a point-mass glider (smoothness of the reference, cross-track error of a glider that
follows ``psi_d[1]`` each second). Pursuit is the default: its reference asks for 0.35-0.6 of
the Lagrange reference's heading rate and 0.35-0.55 of its heading acceleration (Lagrange asks
for up to 2.3 times the vehicle's largest turn rate), and it does not overshoot a line;
Lagrange captures the path faster.

:func:`position_reference` gives the path points the vehicle should pass over the horizon, for a
position-tracking NMPC.

Headings and tracks are rad clockwise from north and continuous (unwrapped from the current
heading); positions ``[N, E, U]`` m; times s.
"""

from __future__ import annotations

from mpc_parafoil.guidance.heading import METHODS, HeadingReference, heading_reference
from mpc_parafoil.guidance.position import PositionReference, position_reference

__all__ = [
    "METHODS",
    "HeadingReference",
    "PositionReference",
    "heading_reference",
    "position_reference",
]
