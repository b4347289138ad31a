"""Paths planned in the frame moving with the air, with a free length, and their ground tracks.

At a constant brake the vehicle flies at a constant horizontal airspeed ``V`` and sink ``s``, so
in the frame moving with a constant wind ``w`` its path is a plane curve flown at constant speed
and its turns at a constant rate ``omega`` are circles of radius ``R = V / omega``. A path that
leaves the release at ``t = 0`` and reaches the final entry ``FE`` (ground) at ``t = T`` must end
at ``FE - w T`` in the air frame and be ``V T`` long, where ``T = D / s`` is fixed by the altitude
``D`` to lose before ``FE``. The ground track is ``p(t) = a(t) + w t`` (trochoids in the turns).

The *families* below give paths with one continuous length parameter ``v`` between the start
pose (after the release run) and the end pose, each for every Dubins word:

* ``run``: the release run ``v`` longer, then the word;
* ``final``: the word to ``v`` before the final entry on the final's centreline, then straight
  along it (downwind - base - final with a free downwind leg when the release is near the target,
  a trombone otherwise);
* ``radius``: the word with both turns of radius ``R + v``;
* ``away``: a partial orbit away from the start (right or left, ``v`` m of arc, up to one
  full orbit), then the word;
* ``weave``: S-turns of variable count and amplitude: the longest straight of the shortest path
  flown as ``n`` cycles of arcs ``theta, -2 theta, theta`` of radius ``R + v`` (the amplitude
  grows as ``v`` falls);
* ``S``: an S-turn: the shortest path to a via point ``v`` to one side of the middle of the
  longest straight of the shortest path, crossed parallel to it, then the shortest path on;

and ``k`` full orbits (``2 pi R`` each, a drifting loop over the ground) at the first or the last
turn. :func:`free_length_paths` solves ``length(v) + 2 pi R k = V T`` for ``v`` by sampling and
bisection and returns every solution.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import TWO_PI, Array, _n, _t
from mpc_parafoil.guidance.dubins import (
    CSC,
    WORDS,
    Prim,
    dubins,
    prim_length,
    sample_prim,
    shortest,
)

__all__ = ["AirPath", "AirProblem", "family_specs", "free_length_paths", "ground_samples",
           "profile_samples", "sink_times"]

_SAMPLES = 24  # values of the free parameter per family before bisection
_BISECTIONS = 30
_TOL = 1e-3  # m, largest length error accepted


@dataclass(frozen=True)
class AirProblem:
    """One air-frame planning problem (positions ``[N, E]`` in m, headings rad).

    Attributes
    ----------
    start, psi0 : (2,) array, float
        Release point and heading.
    run : float
        Release run, m.
    end, psi_f : (2,) array, float
        Final entry in the air frame and the heading that flies the final track.
    radius : float
        Air radius of the planned turns, m.
    length : float
        Required air-path length ``V T``, m; with ``turn_sink`` the length of straight glide
        whose sink the path must match (its arcs counted ``1 + turn_sink`` times).
    turn_sink : float
        Extra sink of the planned turns over the straight glide's, >= 0 (default 0).
    """

    start: Array
    psi0: float
    run: float
    end: Array
    psi_f: float
    radius: float
    length: float
    turn_sink: float = 0.0

    @property
    def run_end(self) -> Array:
        return self.start + self.run * _t(self.psi0)

    @cached_property
    def base(self) -> list[Prim] | None:
        """The shortest Dubins path from the end of the release run to the final entry
        (computed once per problem: every S-turn family and its bisection start from it; treat
        it as read-only)."""
        return shortest(self.run_end, self.psi0, self.end, self.psi_f, self.radius)

    def shortest_length(self) -> float:
        """Length of the shortest path (release run included), m."""
        prims = self.base
        return self.run + (math.inf if prims is None else sum(map(prim_length, prims)))


@dataclass(frozen=True)
class AirPath:
    """A solution: labelled primitives in flight order.

    Attributes
    ----------
    prims : tuple
        ``(label, primitive)`` pairs; labels are ``(kind, name)``.
    family : str
        Which family, word and parameter.
    loops : int
        Full orbits.
    extension : float
        Free parameter ``v``, m.
    spec : tuple
        ``(family, word, side, loops, where)``: what :func:`free_length_paths` solves again
        for this path (``only=``).
    profile : tuple
        ``(brake, airspeed, sink)`` of each primitive (brake, m/s, m/s) when the path is not
        flown at one brake; empty (the default): every primitive at the approach's brake.
    """

    prims: tuple[tuple[tuple[str, str], Prim], ...]
    family: str
    loops: int
    extension: float
    spec: tuple[str, str, float, int, str] = ("", "", 0.0, 0, "")
    profile: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.profile and len(self.profile) != len(self.prims):
            raise GuidanceError(f"AirPath.profile: expected one (brake, airspeed, sink) per "
                                f"primitive ({len(self.prims)}), got {len(self.profile)}")

    @property
    def length(self) -> float:
        return float(sum(prim_length(p) for _, p in self.prims))

    def sink_length(self, turn_sink: float) -> float:
        """Length of straight glide that sinks as much, m (arcs ``1 + turn_sink`` times)."""
        return _length(list(self.prims), turn_sink)


def _family_prims(pb: AirProblem, fam: str, word: str, v: float, side: float = 1.0
                  ) -> list[tuple[tuple[str, str], Prim]] | None:
    r, p1 = pb.radius, pb.run_end
    head = [(("approach", "release run"), ("line", pb.start, p1))] if pb.run > 0 else []
    if fam == "run":
        p2 = p1 + v * _t(pb.psi0)
        body = dubins(word, p2, pb.psi0, pb.end, pb.psi_f, r, r)
        if body is None:
            return None
        out = [*head, (("energy", "longer release run"), ("line", p1, p2))] if v > 0 else head
        return [*out, *((("approach", "approach"), p) for p in body)]
    if fam == "final":
        h = pb.end - v * _t(pb.psi_f)
        body = dubins(word, p1, pb.psi0, h, pb.psi_f, r, r)
        if body is None:
            return None
        tail = [(("energy", "downwind and base"), ("line", h, pb.end))] if v > 0 else []
        return [*head, *((("approach", "approach"), p) for p in body), *tail]
    if fam == "away":  # a partial orbit away (side -1: left), then the word
        sigma = int(side)
        c = p1 + sigma * r * _n(pb.psi0)
        arc = ("arc", c, sigma, r, pb.psi0, v / r)
        xy, chi = sample_prim(arc, np.array([v]))
        body = dubins(word, xy[0], float(chi[0]), pb.end, pb.psi_f, r, r)
        if body is None:
            return None
        first = [(("energy", "turn away"), arc)] if v > 0 else []
        return [*head, *first, *((("approach", "approach"), p) for p in body)]
    if fam == "weave":
        return _weave(pb, int(word), side, v, head)
    if fam == "radius":
        body = dubins(word, p1, pb.psi0, pb.end, pb.psi_f, r + v, r + v)
        if body is None:
            return None
        return [*head, *((("energy", "wide turns"), p) for p in body)]
    # S-turn through a via point beside the longest straight of the shortest path
    base = pb.base or []
    lines = [p for p in base if p[0] == "line" and prim_length(p) > 1.0]
    if lines:
        a, b = max(((p[1], p[2]) for p in lines), key=lambda ab: float(np.hypot(*(ab[1] - ab[0]))))
    else:
        a, b = p1, pb.end
    phi = math.atan2(b[1] - a[1], b[0] - a[0])
    q = 0.5 * (a + b) + side * v * _n(phi)
    out_leg, back = shortest(p1, pb.psi0, q, phi, r), shortest(q, phi, pb.end, pb.psi_f, r)
    if out_leg is None or back is None:
        return None
    return [*head, *((("energy", "S-turn out"), p) for p in out_leg),
            *((("energy", "S-turn back"), p) for p in back)]


def _chain(p: Array, h: float, arcs: list[tuple[int, float]], r: float) -> list[Prim]:
    out = []
    for sigma, angle in arcs:
        c = p + sigma * r * _n(h)
        out.append(("arc", c, sigma, r, h, angle))
        h = h + sigma * angle
        p = c - sigma * r * _n(h)
    return out


def _weave(pb: AirProblem, n: int, side: float, v: float,
           head: list[tuple[tuple[str, str], Prim]]) -> list[tuple[tuple[str, str], Prim]] | None:
    """S-turns: the longest straight of the shortest path flown as ``n`` cycles of arcs
    ``theta, -2 theta, theta`` of radius ``R + v`` (``sin theta = L / (4 n (R + v))``)."""
    base = pb.base
    if base is None:
        return None
    lines = [i for i, p in enumerate(base) if p[0] == "line" and prim_length(p) > 1.0]
    if not lines:
        return None
    i = max(lines, key=lambda j: prim_length(base[j]))
    a, b = base[i][1], base[i][2]
    length, rr = prim_length(base[i]), pb.radius + v
    if length > 4 * n * rr:
        return None
    theta = math.asin(length / (4 * n * rr))
    sigma = int(side)
    arcs = [(sigma, theta), (-sigma, 2 * theta), (sigma, theta)] * n
    weave = _chain(a, math.atan2(b[1] - a[1], b[0] - a[0]), arcs, rr)
    label = ("energy", f"S-turns x{n}")
    return [*head, *((("approach", "approach"), p) for p in base[:i]),
            *((label, p) for p in weave), *((("approach", "approach"), p) for p in base[i + 1:])]


def _with_loops(prims: list[tuple[tuple[str, str], Prim]], k: int, where: str
                ) -> list[tuple[tuple[str, str], Prim]] | None:
    """Put ``k`` full orbits on the first (``where="first"``) or last turn."""
    if k == 0:
        return prims
    arcs = [i for i, (_, p) in enumerate(prims) if p[0] == "arc"]
    if not arcs:
        return None
    i = arcs[0] if where == "first" else arcs[-1]
    _, p = prims[i]
    loop = ("arc", p[1], p[2], p[3], p[4], TWO_PI * k)
    return [*prims[:i], (("energy", f"{k} orbit{'s' if k > 1 else ''}"), loop), *prims[i:]]


def _length(prims: list[tuple[tuple[str, str], Prim]] | None, turn_sink: float = 0.0
            ) -> float:
    if prims is None:
        return math.nan
    return float(sum(prim_length(p) * (1.0 + turn_sink if p[0] == "arc" else 1.0)
                     for _, p in prims))


def family_specs() -> list[tuple[str, str, float]]:
    """The ``(family, word, side)`` triples :func:`free_length_paths` searches, in its order."""
    specs = [(f, w, 1.0) for f in ("run", "final") for w in WORDS]
    specs += [("away", w, sd) for w in WORDS for sd in (1.0, -1.0)]
    specs += [("radius", w, 1.0) for w in CSC] + [("S", "", 1.0), ("S", "", -1.0)]
    specs += [("weave", str(n), sd) for n in (1, 2, 3, 4) for sd in (1.0, -1.0)]
    return specs


def _name(fam: str, word: str, side: float, v: float) -> str:
    hand = "right" if side > 0 else "left"
    return (f"{word} S-turn cycle(s) {hand} first, radius +" if fam == "weave" else
            f"S-turn {hand}" if fam == "S" else
            f"turn away {hand} then {word}" if fam == "away" else f"{fam} {word}") + f" {v:.1f} m"


def free_length_paths(pb: AirProblem, max_loops: int,
                      only: tuple[str, str, float, int, str] | None = None
                      ) -> Iterator[AirPath]:
    """The paths of the families (module docstring) whose length is ``pb.length`` (to 1 mm;
    with ``pb.turn_sink`` the arcs count ``1 + turn_sink`` times), lazily: the smallest
    parameter of each family, word, side and number of orbits (``only``: of the one
    :attr:`AirPath.spec`)."""
    r, e = pb.radius, pb.turn_sink
    base = (pb.shortest_length() if e == 0.0 or pb.base is None
            else pb.run + _length([(("", ""), p) for p in pb.base], e))
    if not base <= pb.length + _TOL:
        return
    orbit = TWO_PI * r * (1.0 + e)
    k_max = min(max_loops, int((pb.length - base) / orbit) + 1)
    v_max = TWO_PI * r + 4.0 * r
    grid = v_max * np.linspace(0.0, 1.0, _SAMPLES) ** 1.5
    specs = family_specs() if only is None else [only[:3]]
    loops = range(k_max + 1) if only is None else (only[3],)
    for fam, word, side in specs:
        lengths = np.array([_length(_family_prims(pb, fam, word, float(v), side), e)
                            for v in grid])
        for k in loops:
            need = pb.length - orbit * k
            res = lengths - need
            for j in range(len(grid) - 1):
                if not (np.isfinite(res[j]) and np.isfinite(res[j + 1])) or res[j] * res[j + 1] > 0:
                    continue
                lo, hi, r_lo = float(grid[j]), float(grid[j + 1]), float(res[j])
                for _ in range(_BISECTIONS):
                    mid = 0.5 * (lo + hi)
                    r_mid = _length(_family_prims(pb, fam, word, mid, side), e) - need
                    if not math.isfinite(r_mid):
                        break
                    if (r_mid > 0) == (r_lo > 0):
                        lo, r_lo = mid, r_mid
                    else:
                        hi = mid
                v = hi if abs(_length(_family_prims(pb, fam, word, hi, side), e) - need) < abs(
                    r_lo) else lo
                prims = _family_prims(pb, fam, word, v, side)
                if prims is None or abs(_length(prims, e) - need) > _TOL:
                    continue
                wheres = ("first", "last") if k else ("",)
                for where in (wheres if only is None else (only[4],)):
                    full = _with_loops(prims, k, where)
                    if full is not None:
                        suffix = (f", {k} orbit{'s' if k > 1 else ''} at the {where} turn"
                                  if k else "")
                        yield AirPath(tuple(full), _name(fam, word, side, v) + suffix, k, v,
                                      (fam, word, side, k, where))
                break  # the smallest parameter of this family and k


def _stations(path: AirPath, spacing_deg: float
              ) -> Iterator[tuple[tuple[str, str], Prim, float, Array, int]]:
    """Each primitive with its label, the distance flown before it, the distances along it
    of its sample points (arcs every ``spacing_deg`` of heading, lines by their end) and its
    index in ``path.prims``."""
    s0 = 0.0
    for i, (label, prim) in enumerate(path.prims):
        length = prim_length(prim)
        if length <= 1e-9:
            continue
        m = max(1, math.ceil(math.degrees(prim[5]) / spacing_deg - 1e-9)) if prim[0] == "arc" \
            else 1
        yield label, prim, s0, np.linspace(0.0, length, m + 1)[1:], i
        s0 += length


def ground_samples(path: AirPath, spacing_deg: float, speed: float, wind: Array
                   ) -> tuple[Array, Array, list[tuple[str, str]]]:
    """Ground points ``(M, 2)`` of an air path flown at ``speed`` (m/s; with a
    :attr:`AirPath.profile`, each primitive at its own) in ``wind`` (m/s), their times
    ``(M,)`` (s) and the label of each segment (``M - 1``): arcs every ``spacing_deg`` of
    heading, lines by their ends (a straight line in the air is one over the ground)."""
    pts, times, labels = [np.asarray(path.prims[0][1][1], dtype=float)], [0.0], []
    done = 0.0  # time flown before the primitive, s (with a profile)
    for label, prim, s0, s, i in _stations(path, spacing_deg):
        xy, _ = sample_prim(prim, s)
        if path.profile:
            t = done + s / path.profile[i][1]
            done = float(t[-1])
        else:
            t = (s0 + s) / speed
        pts.extend(xy + np.outer(t, wind[:2]))
        times.extend(t)
        labels.extend([label] * s.size)
    return np.array(pts), np.array(times), labels


def sink_times(path: AirPath, spacing_deg: float, speed: float, turn_sink: float) -> Array:
    """For the points of :func:`ground_samples`, the time (s) a straight glide at ``speed``
    takes to sink as much: arcs count ``1 + turn_sink`` times their length."""
    out, done = [0.0], 0.0
    for _, prim, _, s, _ in _stations(path, spacing_deg):
        f = 1.0 + turn_sink if prim[0] == "arc" else 1.0
        out.extend((done + f * s) / speed)
        done += f * float(s[-1])
    return np.array(out)


def profile_samples(path: AirPath, spacing_deg: float) -> tuple[Array, Array]:
    """For the points of :func:`ground_samples` of a path with a :attr:`AirPath.profile`, the
    altitude lost since the start (m; each primitive sinks at its own rate for its length over
    its own airspeed), and the brake of each segment (``M - 1``)."""
    out, brakes, done = [0.0], [], 0.0
    for _, _, _, s, i in _stations(path, spacing_deg):
        brake, speed, sink = path.profile[i]
        out.extend(done + sink * s / speed)
        done = out[-1]
        brakes.extend([brake] * s.size)
    return np.array(out), np.array(brakes)
