"""The planner's last fallback: the path before the final flown at two brakes.

At one brake ``b`` a release close to the target can be out of every pattern's reach: the
shortest air-frame path is longer than the air path ``V(b) T`` the altitude gives, at every
brake (the fast brakes glide flattest but turn widest, at the turn-rate cap; the slow ones turn
tightest but sink more per metre). Flying only the last turn of the pattern at a second brake
``b2``, and the release run, the first turn, the straight and the final at ``b1``, takes the
flat glide of one and the tight turn of the other.

The path is a CSC Dubins word (:func:`~mpc_parafoil.guidance.dubins.dubins`) from the end of the
release run, its first turn of the air radius ``R(b1) = V(b1) / plan_rate(b1)`` and its last of
``R(b2)``, to the final entry ``FE`` (placed for ``b1`` by
:func:`~mpc_parafoil.guidance.approach.approach`) moved to ``FE - w T`` in the air frame, ``T``
the path's own flight time ``(run + first turn + straight) / V(b1) + last turn / V(b2)``
(a fixed point: ``T`` depends on the end through the path, with a contraction ``|w| / V``).
What is left of the altitude to the final entry, ``D - s(b1) T_1 - s(b2) T_2``, is a
continuous function of ``b2``; it is sampled on ``[0, max_brake]`` (with the budget's
``control_brake``, where the turn-rate cap stops binding and ``R`` is smallest for the
sink) and solved for 0 by bisection between samples of opposite sign, for each ``b1`` of the
planner's brake grid and each CSC word. Every solution burns the altitude exactly with the
shortest path of its two radii: it exists only where one brake leaves the path a little too
long (what the regular search refuses), never where a plan at one brake is found (the planner
tries it last). Positions ``[N, E, U]`` in m, angles rad clockwise from north, winds
north-east-up in m/s.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from mpc_parafoil.guidance._common import Array
from mpc_parafoil.guidance.air_path import AirPath
from mpc_parafoil.guidance.approach import (
    Approach,
    BrakePart,
    approach,
    brake_part,
    final_tracks,
)
from mpc_parafoil.guidance.dubins import CSC, Prim, dubins, prim_length
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.targets import Target
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = ["leftover", "two_brake_paths"]

FIRST_BRAKES = 6  # b1 in [0, max_brake], as the planner's brake grid
SECOND_SAMPLES = 16  # samples of b2 in [0, max_brake] before bisection
_BISECTIONS = 30
_FIXED_POINT = 30  # secant steps on the flight time
_END_TOL = 1e-4  # m, how far the air end may still move
_LEFT_TOL = 1e-4  # m of altitude, largest mismatch accepted


def leftover(ap: Approach, height: float, w: Array, word: str, first: BrakePart,
             last: BrakePart) -> tuple[float, list[Prim], Array] | None:
    """The CSC ``word`` of ``ap`` (its final and release run at ``first``) with its last turn
    at ``last``, ending where its own flight time puts the final entry in the air: the altitude
    left over at the final entry (m, > 0: the path is too short), its primitives and its air
    end; ``None`` when the word does not exist or the end does not settle. ``height`` is the
    release altitude, m. The flight time is the root of ``T(t) - t``, ``T(t)`` the time of the
    path to ``FE - w t``, by secant steps from the straight glide's time at ``first``."""
    pb, w_h = ap.problem, math.hypot(w[0], w[1])

    def flown(t: float) -> tuple[float, list[Prim], Array, float, float] | None:
        end = ap.final_entry[:2] - w[:2] * t
        prims = dubins(word, pb.run_end, pb.psi0, end, pb.psi_f, first.radius, last.radius)
        if prims is None:
            return None
        l1 = pb.run + prim_length(prims[0]) + prim_length(prims[1])
        l2 = prim_length(prims[2])
        return l1 / first.speed + l2 / last.speed, prims, end, l1, l2

    t_a = pb.length / first.speed  # a straight glide at the first brake
    r_a = flown(t_a)
    if r_a is None:
        return None
    t_b = r_a[0]
    for _ in range(_FIXED_POINT):
        r_b = flown(t_b)
        if r_b is None:
            return None
        h_a, h_b = r_a[0] - t_a, r_b[0] - t_b
        if abs(h_b) * w_h < _END_TOL:
            drop = height - float(ap.final_entry[2])
            return (drop - first.sink * r_b[3] / first.speed - last.sink * r_b[4] / last.speed,
                    r_b[1], r_b[2])
        t_next = t_b - h_b * (t_b - t_a) / (h_b - h_a) if h_b != h_a else r_b[0]
        t_a, r_a, t_b = t_b, r_b, t_next
    return None


def _air_path(ap: Approach, prims: list[Prim], end: Array, word: str, first: BrakePart,
              last: BrakePart) -> tuple[Approach, AirPath]:
    """The approach moved to the air end and the labelled path with its brake profile."""
    pb = ap.problem
    head = [(("approach", "release run"), ("line", pb.start.copy(), pb.run_end))] \
        if pb.run > 0 else []
    body = [(("approach", "approach"), prims[0]), (("approach", "approach"), prims[1]),
            (("approach", "last turn"), prims[2])]
    one = (first.brake, first.speed, first.sink)
    profile = (*[one] * (len(head) + 2), (last.brake, last.speed, last.sink))
    name = f"two brakes {word}, last turn at brake {last.brake:.3f}"
    length = pb.run + sum(prim_length(p) for p in prims)
    air = AirPath((*head, *body), name, 0, 0.0, ("two brakes", word, 0.0, 0, ""), profile)
    return replace(ap, problem=replace(pb, end=end, length=length)), air


def _roots(samples: list[tuple[float, list[Prim], Array] | None], grid: Array
           ) -> Iterator[tuple[float, float]]:
    """Brackets ``(lo, hi)`` of the sign changes of the sampled altitude left over where it is
    continuous: both ends exist and no turn of the word wraps through a full circle between
    them (its angle jumps by more than pi; the length, hence the altitude, jumps by a circle)."""
    for j in range(len(grid) - 1):
        a, b = samples[j], samples[j + 1]
        if a is None or b is None or a[0] * b[0] > 0.0:
            continue
        if any(abs(pa[5] - pb[5]) > math.pi for pa, pb in zip(a[1], b[1], strict=True)
               if pa[0] == "arc"):
            continue
        yield float(grid[j]), float(grid[j + 1])


def two_brake_paths(p0: Array, heading: float, target: Target, envelope: GlideEnvelope,
                    w: Array, s: PlannerSettings, budget: TurnBudget, final_length: float
                    ) -> Iterator[tuple[Approach, AirPath]]:
    """Every two-brake path (module docstring) of one final length, lazily: for each final
    track, first brake and CSC word, one per sign change of the altitude left over in the
    second brake."""
    grid = np.linspace(0.0, s.max_brake, SECOND_SAMPLES)
    if 0.0 < budget.control_brake < s.max_brake:
        grid = np.unique(np.append(grid, budget.control_brake))
    seconds = [brake_part(envelope, budget, float(b)) for b in grid]
    for chi_f in final_tracks(target, p0, w, s):
        for b1 in np.linspace(0.0, s.max_brake, FIRST_BRAKES):
            ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, final_length,
                          float(b1))
            if ap is None:
                continue
            first = brake_part(envelope, budget, float(b1))
            for word in CSC:
                samples = [leftover(ap, p0[2], w, word, first, last) for last in seconds]
                for lo, hi in _roots(samples, grid):
                    found = _bisect(ap, p0[2], w, word, first, envelope, budget, lo, hi)
                    if found is not None:
                        yield _air_path(ap, *found[:2], word, first, found[2])


def _bisect(ap: Approach, height: float, w: Array, word: str, first: BrakePart,
            envelope: GlideEnvelope, budget: TurnBudget, lo: float, hi: float
            ) -> tuple[list[Prim], Array, BrakePart] | None:
    """The second brake in ``[lo, hi]`` whose path leaves no altitude over (to 1 mm)."""
    def at(b: float) -> tuple[float, list[Prim], Array, BrakePart] | None:
        last = brake_part(envelope, budget, b)
        r = leftover(ap, height, w, word, first, last)
        return None if r is None else (*r, last)

    a, z = at(lo), at(hi)
    if a is None or z is None:
        return None
    for _ in range(_BISECTIONS):
        best = min((a, z), key=lambda r: abs(r[0]))
        if abs(best[0]) < _LEFT_TOL:
            return best[1], best[2], best[3]
        mid = at(0.5 * (lo + hi))
        if mid is None:
            return None
        if (mid[0] > 0.0) == (a[0] > 0.0):
            lo, a = 0.5 * (lo + hi), mid
        else:
            hi, z = 0.5 * (lo + hi), mid
    return None
