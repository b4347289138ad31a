"""Dubins paths of a vehicle with a minimum turn radius, as primitives (plane geometry only).

A path between two poses ``(p, chi)`` (``p = [N, E]`` in m, ``chi`` rad clockwise from north) is a
list of primitives: ``("arc", centre, sigma, radius, heading, angle)`` (``sigma = +1`` turns
right, ``-1`` left; ``heading`` at its start, ``angle >= 0`` rad turned) or ``("line", a, b)``.
The planner uses these in the frame moving with the air, where a turn at a constant rate is a
circle (:mod:`mpc_parafoil.guidance.air_path`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpc_parafoil.guidance._common import TWO_PI, Array, _n, _t

__all__ = ["CCC", "CSC", "WORDS", "Prim", "dubins", "prim_length", "sample_prim", "shortest"]

Prim = tuple[Any, ...]
CSC = {"RSR": (1, 1), "RSL": (1, -1), "LSR": (-1, 1), "LSL": (-1, -1)}
CCC = {"RLR": 1, "LRL": -1}
WORDS = (*CSC, *CCC)


def prim_length(prim: Prim) -> float:
    """Length of a primitive, m."""
    if prim[0] == "arc":
        return float(prim[3] * prim[5])
    return float(np.hypot(*(prim[2] - prim[1])))


def sample_prim(prim: Prim, s: Array) -> tuple[Array, Array]:
    """Points ``(M, 2)`` and headings ``(M,)`` at the distances ``s`` (m) along a primitive."""
    if prim[0] == "line":
        a, b = prim[1], prim[2]
        length = max(prim_length(prim), 1e-12)
        chi = math.atan2(b[1] - a[1], b[0] - a[0])
        return a + (s / length)[:, None] * (b - a), np.full(s.shape, chi)
    _, centre, sigma, radius, heading, _ = prim
    theta = heading + sigma * s / radius
    return (centre - sigma * radius * np.column_stack([-np.sin(theta), np.cos(theta)]), theta)


def _heading_on(centre: Array, sigma: int, radius: float, point: Array) -> float:
    v = (centre - point) / (sigma * radius)
    return math.atan2(-v[0], v[1])


def dubins(word: str, pa: Array, chi_a: float, pb: Array, chi_b: float, r1: float,
           r2: float) -> list[Prim] | None:
    """One Dubins word from ``(pa, chi_a)`` to ``(pb, chi_b)``: a turn of radius ``r1``, a
    straight (for RLR and LRL a turn of radius ``r1``), a turn of radius ``r2``; ``None`` when
    the word does not exist between these poses."""
    s1, s2 = CSC.get(word, (CCC.get(word, 0),) * 2)
    c1, c2 = pa + s1 * r1 * _n(chi_a), pb + s2 * r2 * _n(chi_b)
    d = c2 - c1
    dist = float(np.hypot(*d))
    if word in CSC:
        e = s2 * r2 - s1 * r1
        if dist < abs(e) + 1e-9 or dist < 1e-9:
            return None
        psi = math.atan2(d[1], d[0]) - math.atan2(e, math.sqrt(dist**2 - e**2))
        t1, t2 = c1 - s1 * r1 * _n(psi), c2 - s2 * r2 * _n(psi)
        return [("arc", c1, s1, r1, chi_a, (s1 * (psi - chi_a)) % TWO_PI), ("line", t1, t2),
                ("arc", c2, s2, r2, psi, (s2 * (chi_b - psi)) % TWO_PI)]
    if r1 != r2 or not 1e-9 < dist <= 4.0 * r1:
        return None
    best: list[Prim] | None = None
    for sign in (1.0, -1.0):  # the two middle circles touching both end circles
        cm = c1 + 2.0 * r1 * _t(math.atan2(d[1], d[0]) + sign * math.acos(dist / (4.0 * r1)))
        h12 = _heading_on(c1, s1, r1, 0.5 * (c1 + cm))
        h23 = _heading_on(c2, s2, r1, 0.5 * (cm + c2))
        prims = [("arc", c1, s1, r1, chi_a, (s1 * (h12 - chi_a)) % TWO_PI),
                 ("arc", cm, -s1, r1, h12, (-s1 * (h23 - h12)) % TWO_PI),
                 ("arc", c2, s2, r1, h23, (s2 * (chi_b - h23)) % TWO_PI)]
        if best is None or sum(p[5] for p in prims) < sum(p[5] for p in best):
            best = prims
    return best


def shortest(pa: Array, chi_a: float, pb: Array, chi_b: float, r: float) -> list[Prim] | None:
    """The shortest Dubins path of radius ``r`` between two poses (``None`` only for
    degenerate input)."""
    best, best_len = None, math.inf
    for word in WORDS:
        prims = dubins(word, pa, chi_a, pb, chi_b, r, r)
        if prims is not None:
            length = sum(prim_length(p) for p in prims)
            if length < best_len:
                best, best_len = prims, length
    return best
