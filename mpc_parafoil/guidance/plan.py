"""What the planner returns: a :class:`Plan` (the path database and how it was made) of
:class:`Leg` s."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import Array, _deg
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.targets import Target
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = ["Leg", "LegKind", "Plan"]

LegKind = Literal["approach", "energy", "final"]


@dataclass(frozen=True)
class Leg:
    """A run of consecutive path segments with one purpose.

    Attributes
    ----------
    kind : {"approach", "energy", "final"}
        What the leg is for.
    name : str
        Which part of the pattern (e.g. ``"approach"``, ``"2 orbits"``, ``"S-turn out"``).
    first_segment : int
        Index of its first segment (and of its first waypoint).
    n_segments : int
        Number of segments.
    length : float
        Horizontal length over the ground, m.
    drop : float
        Altitude lost, m.
    brake : float
        Planned symmetric brake the leg is flown at (NaN: not stated).
    """

    kind: LegKind
    name: str
    first_segment: int
    n_segments: int
    length: float
    drop: float
    brake: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``brake`` ``None`` when not stated)."""
        return {"kind": self.kind, "name": self.name, "first_segment": self.first_segment,
                "n_segments": self.n_segments, "length_m": self.length, "drop_m": self.drop,
                "glide_ratio": self.length / self.drop,
                "brake": self.brake if math.isfinite(self.brake) else None}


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
        Wind the plan was made for, north-east-up, m/s (only its horizontal part is used).
    release_heading : float
        Heading at the start of the path, rad clockwise from north.
    initial_track : float
        Ground track of the first segment, rad.
    turn_radius : float
        Radius of every planned turn in the air, m (``V / turn_rate``).
    final_track : float
        Ground track of the final, rad.
    final_glide_ratio : float
        Ground glide ratio of the final.
    glide_limits : (S, 2) array
        Unmargined ground glide range of each segment.
    authority : float
        Length-weighted mean over the segments of the fraction of each segment's drop range
        the plan uses (0: best glide, 1: steepest, 0.5: mid-range).
    loops : int
        Full orbits.
    pattern : str
        Which family, Dubins word and free parameter.
    extension : float
        The family's free parameter, m.
    settings : PlannerSettings
        Settings used.
    time : float
        When the plan was made, s.
    brake : float
        Planned symmetric brake: of the whole path, or of a two-brake plan's release run and
        final (``segment_brakes`` says which segments are flown at another).
    turn_rate : float
        Planned turn rate at ``brake``, rad/s (the budget's ``plan_rate`` there).
    airspeed, sink_rate : float
        Straight-glide horizontal airspeed and sink at ``brake``, m/s.
    segment_authority : (S,) array
        The authority fraction of each segment.
    last_resort : bool
        True when the plan needs the unmargined glide range somewhere (no plan fitted with the
        margin): flown at one end of the glide range, with little brake authority left.
    objective : float
        Value of the selection objective (smaller is better).
    budget : TurnBudget or None
        The turn-rate budget the plan was made with (its ``controller_rate`` is the reference's
        cap).
    segment_brakes : (S,) array
        Planned brake of each segment; empty: every segment at ``brake``.
    other_brakes : tuple of (float, float, float)
        ``(brake, airspeed, sink_rate)`` of each brake of ``segment_brakes`` other than
        ``brake`` (m/s); empty for a plan at one brake.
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
    brake: float = math.nan
    turn_rate: float = math.nan
    airspeed: float = math.nan
    sink_rate: float = math.nan
    segment_authority: Array = field(default_factory=lambda: np.zeros(0), repr=False)
    last_resort: bool = False
    objective: float = math.nan
    budget: TurnBudget | None = field(default=None, repr=False)
    segment_brakes: Array = field(default_factory=lambda: np.zeros(0), repr=False)
    other_brakes: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        b = np.asarray(self.segment_brakes, dtype=float).ravel()
        if b.size and (b.size != self.path.n_segments or not np.all(np.isfinite(b))):
            raise GuidanceError(f"Plan.segment_brakes: expected none or {self.path.n_segments} "
                                f"finite brakes (one per segment), got {b.size}")
        object.__setattr__(self, "segment_brakes", b)

    @property
    def brakes(self) -> Array:
        """Planned brake of each segment, ``(S,)``."""
        if self.segment_brakes.size:
            return self.segment_brakes
        return np.full(self.path.n_segments, self.brake)

    def brake_parts(self) -> list[dict[str, float]]:
        """Each planned brake, ``brake`` first: its airspeed and sink (m/s), the turn rate
        there (the budget's ``plan_rate``, deg/s), the air radius of its turns (m) and the
        share of the path length flown at it."""
        lengths, brakes = self.path.segment_lengths(), self.brakes
        out = []
        for b, v, sink in ((self.brake, self.airspeed, self.sink_rate), *self.other_brakes):
            rate = self.budget.plan_rate(b) if self.budget is not None else self.turn_rate
            out.append({"brake": float(b), "airspeed_m_s": float(v), "sink_rate_m_s": float(sink),
                        "turn_rate_deg_s": math.degrees(rate), "air_radius_m": float(v / rate),
                        "length_share": float(lengths[brakes == b].sum()
                                              / max(float(lengths.sum()), 1e-12))})
        return out

    @property
    def final_entry(self) -> Array:
        """First waypoint of the final leg, ``[N, E, U]`` m."""
        return np.array(self.path.waypoints[self.legs[-1].first_segment])

    def ground_turn_radii(self) -> tuple[float, float]:
        """Smallest and largest radius of curvature of the planned turns over the ground, m:
        ``(V -+ |w|)^2 / (V omega)`` on the upwind and downwind sides of a trochoid (over the
        planned brakes)."""
        w = math.hypot(self.wind[0], self.wind[1])
        parts = [(self.airspeed, self.turn_rate)]
        if self.budget is not None:
            parts += [(v, self.budget.plan_rate(b)) for b, v, _ in self.other_brakes]
        return (min((v - w) ** 2 / (v * om) for v, om in parts),
                max((v + w) ** 2 / (v * om) for v, om in parts))

    def leg_of_segment(self, segment: int) -> Leg:
        """The leg that holds a segment index."""
        for leg in self.legs:
            if leg.first_segment <= segment < leg.first_segment + leg.n_segments:
                return leg
        raise GuidanceError(f"segment: expected an index in [0, {self.path.n_segments}), "
                            f"got {segment}")

    def to_dict(self) -> dict[str, Any]:
        """JSON form: waypoints, legs, segments with their glide ratios, limits, brake
        authority and planned brake, the turn radii and rates (per planned brake), totals."""
        p = self.path
        segments = p.to_dict()["segments"]
        auth = self.segment_authority.tolist() if self.segment_authority.size else \
            [None] * len(segments)
        for seg, (lo, hi), a, b in zip(segments, self.glide_limits.tolist(), auth,
                                       self.brakes.tolist(), strict=True):
            seg.update(kind=self.leg_of_segment(seg["index"]).kind, glide_min=lo, glide_max=hi,
                       authority=a, brake=b)
        g_lo, g_hi = self.ground_turn_radii()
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
            "brake_authority": auth,
            "turns": {"air_radius_m": self.turn_radius,
                      "turn_rate_deg_s": math.degrees(self.turn_rate),
                      "ground_radius_min_m": g_lo, "ground_radius_max_m": g_hi,
                      "by_brake": self.brake_parts(),
                      "budget": self.budget.to_dict() if self.budget is not None else None},
            "totals": {"length_m": p.length(), "drop_m": p.top - p.bottom,
                       "segments": p.n_segments, "loops": self.loops, "pattern": self.pattern,
                       "extension_m": self.extension, "authority": self.authority,
                       "brake": self.brake, "brakes": [q["brake"] for q in self.brake_parts()],
                       "airspeed_m_s": self.airspeed,
                       "sink_rate_m_s": self.sink_rate, "last_resort": self.last_resort,
                       "objective": self.objective, "turn_radius_m": self.turn_radius,
                       "final_track_deg": _deg(self.final_track),
                       "final_glide_ratio": self.final_glide_ratio,
                       "final_entry": self.final_entry.tolist(), "margin": self.settings.margin},
            "time_s": self.time,
        }
