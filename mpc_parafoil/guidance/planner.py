"""Path planning: from a release point to a target, as a feasible path database ``Gamma(h)``.

:func:`plan` builds a :class:`~mpc_parafoil.guidance.path.PathDatabase` from the release point
and heading to a :class:`GroundTarget` or a :class:`WindowTarget` in a constant wind, and
:class:`~mpc_parafoil.guidance.replan.Replanner` rebuilds it in flight when the vehicle or the
wind has left the plan.
Positions are ``[N, E, U]`` in m, angles rad clockwise from north, winds north-east-up in m/s.

Pattern (horizontal)::

    release run -> Dubins path (or S-turn) -> k loiter loops -> turn to final -> [x] -> final
    '-------------- approach / energy -------'  '-- energy --'  '-- approach --'        'final'

* **final**: a straight leg of ``final_length`` on the final track ``chi_f`` at the middle of
  the margined ground glide range of that track, so that the controller has authority both
  ways; it starts at the final entry ``FE`` at the altitude that glide ratio demands. A window
  is approached against its outward normal (``chi_f = normal + 180 deg``): the leg crosses the
  facade plane at the window centre and ends ``window_overshoot`` beyond it. A ground target
  is approached into the wind (straight in from the release in calm air, or on
  ``GroundTarget.final_track_deg``) and the leg ends on the target.
* **approach**: a straight run along the initial ground track (time for the canopy to settle
  after opening), then a Dubins path (turn-straight-turn or turn-turn-turn) onto the final
  entry; its last turn is the *turn to final*.
* **energy management**: ``k`` whole *loiter loops* (a descending spiral) on the circle of the
  turn to final, close to the target, give the coarse length; one continuous parameter of the
  pattern family gives the fine length: a larger radius of the first, the last or all turns,
  a longer release run, an extension ``x`` of the final centreline (a "trombone"), or an
  S-turn through a via point beside the longest straight of the shortest path.

Turns are polygons of ``polygon_sides`` chords per full circle with their vertices on circles
of radius at least

.. math::

    R = k_s \\max\\left(R_{min}, \\frac{(V_{h,max} + |w_h|)^2}{V_{h,max}\\,\\omega_{max}}\\right)

(``k_s = turn_safety``): the second term is the ground circle whose downwind point needs the
largest turn rate the vehicle has, flying at its fastest straight horizontal airspeed.

Altitude: a segment of horizontal length ``L_i`` on the track ``chi_i`` can be flown at any
ground glide ratio in ``[lo_i (1 + m), hi_i (1 - m)]`` of :meth:`GlideEnvelope.ground_glide_range`
in the wind, margin ``m``, i.e. it may drop between ``a_i = L_i / (hi_i (1 - m))`` and
``b_i = L_i / (lo_i (1 + m))``. With ``D`` the altitude between the release and ``FE``, every
approach and energy segment drops ``a_i + f (b_i - a_i)`` with one *authority* fraction
``f = (D - sum a) / (sum b - sum a)``, so the path descends exactly ``D`` and then the final's
drop. The search sweeps each family's parameter upward for each ``k`` until ``f`` (which falls
as the path grows) crosses 0.5, refines the crossing by bisection, and keeps the pattern with
``f`` nearest 0.5 and then the smallest extent from ``FE``. Before a window, every point and
turn keeps ``facade_clearance`` outside the facade plane (the facade is taken as an infinite
vertical plane). The result is checked by :meth:`PathDatabase.validate` in the same wind with
the same margin.

A Dubins vehicle cannot fly every length between two poses: close to the final entry there
are gaps between the shortest paths and the next family (a loop is ``2 pi R`` long). A
release in such a gap, or too far, is refused with a :class:`~mpc_parafoil.errors.GuidanceError`
that gives the altitude to burn and what the patterns can burn.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, is_integer, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import TWO_PI, Array, _deg, _t, _vec3
from mpc_parafoil.guidance.envelope import GlideEnvelope, glide_limits
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.patterns import LegKind, _Geometry, _search
from mpc_parafoil.guidance.targets import GroundTarget, Target, WindowCrossing, WindowTarget

if TYPE_CHECKING:  # replan imports plan from here; resolved lazily by __getattr__ below
    from mpc_parafoil.guidance.replan import ReplanEvent, Replanner

__all__ = [
    "GroundTarget",
    "Leg",
    "Plan",
    "PlannerSettings",
    "ReplanEvent",
    "Replanner",
    "Target",
    "WindowCrossing",
    "WindowTarget",
    "glide_limits",
    "plan",
    "turn_radius",
]

_FINAL: tuple[LegKind, str] = ("final", "final")
_REPLAN = ("ReplanEvent", "Replanner")


def __getattr__(name: str) -> Any:
    """``ReplanEvent`` and ``Replanner`` from :mod:`mpc_parafoil.guidance.replan` (lazily: that
    module imports :func:`plan` from here)."""
    if name in _REPLAN:
        from mpc_parafoil.guidance import replan

        return getattr(replan, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------------- settings
_Rule = tuple[str, Callable[[Any], bool]]
_POS: _Rule = ("a positive number", lambda v: v > 0.0)
_NONNEG: _Rule = ("a number >= 0", lambda v: v >= 0.0)


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of :func:`plan` and :class:`~mpc_parafoil.guidance.replan.Replanner` (lengths in m,
    times in s).

    Attributes
    ----------
    margin : float
        Fraction by which every segment's ground glide range is shrunk at both ends
        (default 0.05). warg-2006 spans glide ratios 2.11-2.83 only; on a downwind track in a
        3.66 m/s wind the range is 3.53-4.07, which a margin above 0.07 empties.
    turn_safety : float
        Turn radius over the wind-corrected minimum (module docstring), >= 1 (default 1.5).
    final_length : float
        Final approach length, m (default 60: about 5 heading-loop time constants of ~1.2 s,
        slower than the 0.76 s roll pendulum, at the fastest still-air ground speed 9.3 m/s).
    window_overshoot : float
        Length of the final beyond the facade plane, m (default 3).
    facade_clearance : float
        Smallest distance outside the facade plane of everything before the final, m
        (default 10).
    release_run : float
        Straight run along the initial ground track before the first turn, m (default 15).
    polygon_sides : int
        Chords per full circle, 8 to 720 (default 24, i.e. 15 deg each).
    max_loops : int
        Most loiter loops searched, 0 to 1000 (default 30).
    calm_wind : float
        Horizontal wind below which a ground target is approached straight in, m/s
        (default 0.25).
    min_replan_interval : float
        Shortest time between two re-plans, s (default 5).
    wind_change : float
        Change of the wind estimate that triggers a re-plan, m/s (default 1).
    max_deviation : float
        Horizontal distance from ``Gamma(h)`` that triggers a re-plan, m (default 30).
    rejoin_drop : float
        Altitude below the vehicle at which the rejoin point ``Gamma(h - rejoin_drop)`` is taken
        for the rejoin glide-ratio check, m (default 10).
    freeze_height : float
        No re-plan on the final approach below this height above the path's end, m (default 30).
    """

    margin: float = 0.05
    turn_safety: float = 1.5
    final_length: float = 60.0
    window_overshoot: float = 3.0
    facade_clearance: float = 10.0
    release_run: float = 15.0
    polygon_sides: int = 24
    max_loops: int = 30
    calm_wind: float = 0.25
    min_replan_interval: float = 5.0
    wind_change: float = 1.0
    max_deviation: float = 30.0
    rejoin_drop: float = 10.0
    freeze_height: float = 30.0

    def __post_init__(self) -> None:
        rules: dict[str, _Rule] = {
            "margin": ("in [0, 0.5)", lambda v: 0.0 <= v < 0.5),
            "turn_safety": ("a number >= 1", lambda v: v >= 1.0),
            "final_length": _POS, "window_overshoot": _POS, "facade_clearance": _NONNEG,
            "release_run": _NONNEG,
            "polygon_sides": ("an integer in [8, 720]", lambda v: 8 <= v <= 720),
            "max_loops": ("an integer in [0, 1000]", lambda v: 0 <= v <= 1000),
            "calm_wind": _NONNEG,
            "min_replan_interval": _NONNEG, "wind_change": _POS, "max_deviation": _POS,
            "rejoin_drop": _POS, "freeze_height": _NONNEG,
        }
        for f in fields(self):
            value = getattr(self, f.name)
            expected, ok = rules[f.name]
            integer = f.name in ("polygon_sides", "max_loops")
            good_type = is_integer(value) if integer else is_finite(value)
            if not good_type or not ok(value):
                raise GuidanceError(f"PlannerSettings.{f.name}: expected {expected}, "
                                    f"got {short_repr(value)}")


# ---------------------------------------------------------------------------- turn radius
def turn_radius(envelope: GlideEnvelope, wind: npt.ArrayLike, safety: float = 1.0) -> float:
    """Radius of the planned turns over the ground, m (formula in the module docstring).

    Parameters
    ----------
    envelope : GlideEnvelope
        Needs ``min_turn_radius`` and ``max_turn_rate`` (built with the turn performance).
    wind : (3,) array
        Wind, north-east-up, m/s.
    safety : float
        Factor >= 1 on the minimum.
    """
    if not math.isfinite(envelope.min_turn_radius) or not envelope.max_turn_rate > 0.0:
        raise GuidanceError(
            f"envelope: expected turn performance (a finite min_turn_radius and a positive "
            f"max_turn_rate) to size the turns, got {envelope.min_turn_radius} m and "
            f"{envelope.max_turn_rate} rad/s (build it with GlideEnvelope.from_polar(polar, "
            f"turns))")
    w = _vec3("wind", wind)
    v = float(envelope.horizontal_speed.max())
    return safety * max(envelope.min_turn_radius,
                        (v + math.hypot(w[0], w[1]))**2 / (v * envelope.max_turn_rate))


# ---------------------------------------------------------------------------- plan objects
@dataclass(frozen=True)
class Leg:
    """A run of consecutive path segments with one purpose.

    Attributes
    ----------
    kind : {"approach", "energy", "final"}
        What the leg is for.
    name : str
        Which part of the pattern (e.g. ``"turn to final"``, ``"loiter"``).
    first_segment : int
        Index of its first segment (and of its first waypoint).
    n_segments : int
        Number of segments.
    length : float
        Horizontal length, m.
    drop : float
        Altitude lost, m.
    """

    kind: LegKind
    name: str
    first_segment: int
    n_segments: int
    length: float
    drop: float

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {"kind": self.kind, "name": self.name, "first_segment": self.first_segment,
                "n_segments": self.n_segments, "length_m": self.length, "drop_m": self.drop,
                "glide_ratio": self.length / self.drop}


@dataclass(frozen=True)
class Plan:
    """A planned path and how it was made.

    Attributes
    ----------
    path : PathDatabase
        The waypoints ``[N, E, U]``, m.
    legs : tuple of Leg
        The legs in flight order; they cover every segment once.
    target : GroundTarget or WindowTarget
        What the path delivers to.
    wind : (3,) array
        Wind the plan was made for, north-east-up, m/s.
    release_heading : float
        Heading at the start of the path, rad clockwise from north.
    initial_track : float
        Ground track of the first segment, rad.
    turn_radius : float
        Radius of every turn, m.
    final_track : float
        Ground track of the final, rad.
    final_glide_ratio : float
        Ground glide ratio of the final.
    glide_limits : (S, 2) array
        Margined ground glide range of each segment.
    authority : float
        Fraction ``f`` of each approach and energy segment's drop range used (0.5: mid-range).
    loops : int
        Loiter loops.
    pattern : str
        Which pattern family (Dubins word and radii, or S-turn and offset).
    extension : float
        Extension of the final centreline, m.
    settings : PlannerSettings
        Settings used.
    time : float
        When the plan was made, s.
    """

    path: PathDatabase
    legs: tuple[Leg, ...]
    target: Target
    wind: Array
    release_heading: float
    initial_track: float
    turn_radius: float
    final_track: float
    final_glide_ratio: float
    glide_limits: Array
    authority: float
    loops: int
    pattern: str
    extension: float
    settings: PlannerSettings = field(repr=False)
    time: float = 0.0

    @property
    def final_entry(self) -> Array:
        """First waypoint of the final leg, ``[N, E, U]`` m."""
        return np.array(self.path.waypoints[self.legs[-1].first_segment])

    def leg_of_segment(self, segment: int) -> Leg:
        """The leg that holds a segment index."""
        for leg in self.legs:
            if leg.first_segment <= segment < leg.first_segment + leg.n_segments:
                return leg
        raise GuidanceError(f"segment: expected an index in [0, {self.path.n_segments}), "
                            f"got {segment}")

    def to_dict(self) -> dict[str, Any]:
        """JSON form: waypoints, legs, segments with their glide ratios and limits, totals."""
        p = self.path
        segments = p.to_dict()["segments"]
        for seg, (lo, hi) in zip(segments, self.glide_limits.tolist(), strict=True):
            seg.update(kind=self.leg_of_segment(seg["index"]).kind, glide_min=lo, glide_max=hi)
        return {
            "target": self.target.to_dict(),
            "wind_m_s": self.wind.tolist(),
            "release": {"position": p.waypoints[0].tolist(),
                        "heading_deg": _deg(self.release_heading),
                        "initial_track_deg": _deg(self.initial_track)},
            "waypoints": p.waypoints.tolist(),
            "legs": [leg.to_dict() for leg in self.legs],
            "required_glide_ratios": p.required_glide_ratios().tolist(),
            "segments": segments,
            "totals": {"length_m": p.length(), "drop_m": p.top - p.bottom,
                       "segments": p.n_segments, "loops": self.loops, "pattern": self.pattern,
                       "extension_m": self.extension, "authority": self.authority,
                       "turn_radius_m": self.turn_radius,
                       "final_track_deg": _deg(self.final_track),
                       "final_glide_ratio": self.final_glide_ratio,
                       "final_entry": self.final_entry.tolist(), "margin": self.settings.margin},
            "time_s": self.time,
        }



# ---------------------------------------------------------------------------- planner
def _final_tracks(target: Target, p0: Array, wind: Array, settings: PlannerSettings
                  ) -> list[float]:
    """Final tracks to try, in order of preference, rad."""
    if isinstance(target, WindowTarget):
        return [target.approach_track]
    if target.final_track_deg is not None:
        return [math.radians(target.final_track_deg) % TWO_PI]
    d = target.position[:2] - p0[:2]
    if math.hypot(wind[0], wind[1]) >= settings.calm_wind:
        first = math.atan2(-wind[1], -wind[0])  # into the wind
    else:
        first = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-9 else 0.0  # straight in
    steps = [0.0, *(sign * a for a in range(30, 180, 30) for sign in (1, -1)), 180.0]
    return [(first + math.radians(a)) % TWO_PI for a in steps]


def _plan_on(chi_f: float, p0: Array, release_heading: float, target: Target,
             envelope: GlideEnvelope, w: Array, s: PlannerSettings, time: float) -> Plan:
    """Plan with the final on the track ``chi_f``."""
    radius = turn_radius(envelope, w, s.turn_safety)
    window = target if isinstance(target, WindowTarget) else None
    g_lo, g_hi = glide_limits(envelope, [chi_f], w, s.margin)[0]
    if not g_lo <= g_hi:
        raise GuidanceError(
            f"final track {_deg(chi_f):.1f} deg: expected a ground glide range in the wind "
            f"{np.round(w, 2).tolist()} m/s with margin {s.margin:g}, got "
            f"[{g_lo:.3f}, {g_hi:.3f}]")
    g_f = 0.5 * (g_lo + g_hi)
    u = _t(chi_f)
    aim = target.centre if isinstance(target, WindowTarget) else target.position
    fe = np.array([*(aim[:2] - s.final_length * u), aim[2] + s.final_length / g_f])
    ends = [np.array(aim)]
    if window is not None:
        ends.append(np.array([*(aim[:2] + s.window_overshoot * u),
                              aim[2] - s.window_overshoot / g_f]))
    drop = float(p0[2] - fe[2])
    if drop <= 0.0:
        raise GuidanceError(
            f"release_position: expected an altitude above the final-entry altitude "
            f"{fe[2]:.1f} m ({s.final_length:g} m of final at glide ratio {g_f:.3f}), "
            f"got {p0[2]:.1f} m")
    v_mid = 0.5 * float(envelope.horizontal_speed.min() + envelope.horizontal_speed.max())
    ground = v_mid * _t(release_heading) + w[:2]
    chi0 = math.atan2(ground[1], ground[0]) if np.hypot(*ground) > 0.1 else release_heading
    geo = _Geometry(p0[:2], chi0, fe[:2], chi_f, radius, envelope, w, s, window)
    pat, loops, f = _search(geo, drop)
    pts, labels, limits, a, b = pat.with_loops(loops)
    alt = p0[2] - np.concatenate([[0.0], np.cumsum(a + f * (b - a))])
    alt[-1] = fe[2]
    wp = np.vstack([np.column_stack([pts, alt]), *ends])
    labels = [*labels, *[_FINAL] * len(ends)]
    limits = np.vstack([limits, glide_limits(envelope, [chi_f] * len(ends), w, s.margin)])
    path = PathDatabase(wp)
    path.validate(envelope, w, s.margin)
    legs: list[Leg] = []
    lengths, seg_drops = path.segment_lengths(), -np.diff(wp[:, 2])
    for i, (kind, name) in enumerate(labels):
        if legs and (legs[-1].kind, legs[-1].name) == (kind, name):
            last = legs[-1]
            legs[-1] = Leg(kind, name, last.first_segment, last.n_segments + 1,
                           last.length + float(lengths[i]), last.drop + float(seg_drops[i]))
        else:
            legs.append(Leg(kind, name, i, 1, float(lengths[i]), float(seg_drops[i])))
    return Plan(path=path, legs=tuple(legs), target=target, wind=w,
                release_heading=float(release_heading), initial_track=chi0 % TWO_PI,
                turn_radius=radius, final_track=chi_f, final_glide_ratio=g_f,
                glide_limits=limits, authority=f, loops=loops, pattern=pat.family,
                extension=pat.extension, settings=s, time=float(time))


def plan(release_position: npt.ArrayLike, release_heading: float, target: Target,
         envelope: GlideEnvelope, wind: npt.ArrayLike = (0.0, 0.0, 0.0),
         settings: PlannerSettings | None = None, *, time: float = 0.0) -> Plan:
    """Plan a feasible path from a release point to a target (see the module docstring).

    A ground target without ``final_track_deg`` is approached into the wind if a pattern fits
    there with an authority in [0.25, 0.75], else on the first track that does among 30, 60,
    ... 180 deg either side of it, else on the track whose authority is nearest 0.5.

    Parameters
    ----------
    release_position : (3,) array
        ``[N, E, U]`` where the path starts, m.
    release_heading : float
        Heading there, rad clockwise from north; the path starts along the ground track that
        this heading gives in the wind at the mid-range horizontal airspeed.
    target : GroundTarget or WindowTarget
        Where the path ends.
    envelope : GlideEnvelope
        The vehicle's limits, with turn performance.
    wind : (3,) array
        Constant wind, north-east-up, m/s.
    settings : PlannerSettings, optional
        Defaults of :class:`PlannerSettings` when omitted.
    time : float
        Time stamp stored in the plan, s.

    Returns
    -------
    Plan
        Its path passes ``path.validate(envelope, wind, settings.margin)``.

    Raises
    ------
    GuidanceError
        For malformed arguments, a wind the vehicle cannot make headway in, a target out of
        reach (with the distance, the altitude and the best ground glide), a release inside
        the building or below the final-entry altitude, or no pattern that fits.
    """
    s = PlannerSettings() if settings is None else settings
    if not isinstance(s, PlannerSettings):
        raise GuidanceError(f"settings: expected PlannerSettings, got {type(s).__name__}")
    if not isinstance(target, GroundTarget | WindowTarget):
        raise GuidanceError(f"target: expected a GroundTarget or WindowTarget, "
                            f"got {type(target).__name__}")
    if not isinstance(envelope, GlideEnvelope):
        raise GuidanceError(f"envelope: expected a GlideEnvelope, got {type(envelope).__name__}")
    p0, w = _vec3("release_position", release_position), _vec3("wind", wind)
    if not (is_finite(release_heading) and is_finite(time)):
        raise GuidanceError(f"release_heading, time: expected finite numbers in rad and s, "
                            f"got {release_heading!r}, {time!r}")
    w_h, v_max = math.hypot(w[0], w[1]), float(envelope.horizontal_speed.max())
    if w_h >= v_max:
        raise GuidanceError(
            f"wind: expected a horizontal wind below the fastest horizontal airspeed "
            f"{v_max:.2f} m/s, got {w_h:.2f} m/s (the vehicle cannot make headway into it)")
    aim = target.centre if isinstance(target, WindowTarget) else target.position
    if isinstance(target, WindowTarget) and float(target.outside_distance(p0)[0]) <= 0.0:
        raise GuidanceError(
            f"release_position: expected it outside the facade (on the side of the normal "
            f"{target.normal_deg:g} deg), got {-float(target.outside_distance(p0)[0]):.1f} m "
            f"inside")
    # reachability along the straight line to the aim point (a necessary condition)
    dist, height = float(np.hypot(*(aim[:2] - p0[:2]))), float(p0[2] - aim[2])
    bearing = math.atan2(aim[1] - p0[1], aim[0] - p0[0]) if dist > 0.0 else 0.0
    best = float(glide_limits(envelope, [bearing], w, s.margin)[0, 1])
    if height <= 0.0 or not (math.isfinite(best) and dist <= best * height):
        raise GuidanceError(
            f"target: expected it within reach, got {dist:.1f} m away with {height:.1f} m of "
            f"altitude; the best ground glide ratio on the track {_deg(bearing):.1f} deg in the "
            f"wind {np.round(w, 2).tolist()} m/s is {best:.3f} (margin {s.margin:g}), reaching "
            f"{max(best, 0.0) * max(height, 0.0):.1f} m")
    first: GuidanceError | None = None
    tracks, found = _final_tracks(target, p0, w, s), None
    for chi_f in tracks:
        try:
            cand = _plan_on(chi_f, p0, float(release_heading), target, envelope, w, s,
                            float(time))
        except GuidanceError as exc:
            first = first or exc
            continue
        if found is None or abs(cand.authority - 0.5) < abs(found.authority - 0.5):
            found = cand
        if abs(found.authority - 0.5) <= 0.25:
            break
    if found is not None:
        return found
    assert first is not None
    direct = _direct_plan(tracks[0], p0, float(release_heading), target, envelope, w, s,
                          float(time))
    if direct is not None:
        return direct
    if len(tracks) == 1:
        raise first
    raise GuidanceError(f"{first} (on the preferred final track; none of the others fits "
                        f"either: {', '.join(f'{_deg(c):.0f}' for c in tracks[1:])} deg)"
                        ) from None


MAX_DIRECT_KINK = math.radians(45.0)


def _direct_plan(chi_f: float, p0: Array, release_heading: float, target: Target,
                 envelope: GlideEnvelope, w: Array, s: PlannerSettings, time: float
                 ) -> Plan | None:
    """A straight-in plan, used when no turning pattern fits: one straight segment from the
    release to the final entry, then the final at its mid-range glide ratio when the first
    segment can take the rest of the drop inside its margined range; otherwise the first
    segment flies the nearest end of its range and the final the rest (the only plans whose
    final is not at mid-range, ``pattern == "direct"``).

    Returns ``None`` unless that path validates (every segment inside the margined envelope)
    and the kink at the final entry is at most 45 deg: a short release from almost on the
    approach line in a strong wind is flown straight in instead of being refused.
    """
    aim = target.centre if isinstance(target, WindowTarget) else target.position
    t_hat = _t(chi_f)
    entry_xy = aim[:2] - t_hat * s.final_length
    d1 = entry_xy - p0[:2]
    l1 = float(np.hypot(*d1))
    if l1 < 1.0:
        return None
    chi1 = math.atan2(d1[1], d1[0])
    kink = abs((chi1 - chi_f + math.pi) % (2 * math.pi) - math.pi)
    if kink > MAX_DIRECT_KINK:
        return None
    drop = float(p0[2] - aim[2])
    if drop <= 0.0:
        return None
    limits = glide_limits(envelope, [chi1, chi_f], w, s.margin)
    if not np.all(np.isfinite(limits)) or np.any(limits[:, 1] < limits[:, 0]):
        return None
    g2 = 0.5 * float(limits[1, 0] + limits[1, 1])
    rest = drop - s.final_length / g2
    if rest <= 0.0:
        return None
    g1 = l1 / rest
    lo1, hi1 = limits[0]
    if not lo1 <= g1 <= hi1:
        g1 = float(np.clip(g1, lo1, hi1))
        rest2 = drop - l1 / g1
        if rest2 <= 0.0:
            return None
        g2 = s.final_length / rest2
        if not limits[1, 0] <= g2 <= limits[1, 1]:
            return None
    f = float((g1 - lo1) / (hi1 - lo1)) if hi1 > lo1 else 0.5
    overshoot = s.window_overshoot if isinstance(target, WindowTarget) else 0.0
    pts = [p0, np.array([*entry_xy, p0[2] - l1 / g1]), np.array(aim, dtype=float)]
    if overshoot > 0.0:
        pts.append(np.array([*(aim[:2] + t_hat * overshoot), aim[2] - overshoot / g2]))
    path = PathDatabase(np.array(pts))
    if not path.is_feasible(envelope, w, s.margin * 0.999):
        return None
    n_final = path.n_segments - 1
    legs = (Leg("approach", "straight in", 0, 1, l1, l1 / g1),
            Leg("final", "final", 1, n_final, s.final_length + overshoot,
                (s.final_length + overshoot) / g2))
    return Plan(path=path, legs=legs, target=target, wind=w, release_heading=release_heading,
                initial_track=chi1, turn_radius=float("nan"), final_track=chi_f,
                final_glide_ratio=float(g2),
                glide_limits=glide_limits(envelope, path.segment_tracks(), w, s.margin),
                authority=f, loops=0, pattern="direct", extension=0.0, settings=s, time=time)

