"""The planner: a feasible path database ``Gamma(h)`` from a release to a target, in a wind.

:func:`plan` plans in the frame moving with the air (:mod:`mpc_parafoil.guidance.air_path`):
for a planned symmetric brake ``b`` the vehicle glides at ``V(b)`` and sinks at ``s(b)`` (the
polar, interpolated in brake), so the altitude ``D`` to lose before the final entry fixes the
time ``T = D / s`` and the air-path length ``V T``; the final entry moves to ``FE - w T`` in the
air frame. Every path of the free-length families with exactly that length is a candidate; it
is mapped to the ground (``p(t) = a(t) + w t``, altitude ``h0 - s t``), checked clear of the
facade and against the glide envelope (:meth:`PathDatabase.validate` with the margin), and
scored by :func:`objective`. Brakes are tried from mid-range authority outward; a plan that
fits only the unmargined range is a flagged last resort. With no brake and no final length
that reaches, the refusal names what would make the release reachable
(:func:`~mpc_parafoil.guidance.suggest.reach_suggestion`).
Positions are ``[N, E, U]`` in m, angles rad clockwise from north, winds north-east-up in m/s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import TWO_PI, Array, _vec3
from mpc_parafoil.guidance.air_path import (
    AirPath,
    free_length_paths,
    ground_samples,
    profile_samples,
    sink_times,
)
from mpc_parafoil.guidance.approach import Approach, aim_point, approach, final_tracks
from mpc_parafoil.guidance.envelope import GlideEnvelope, glide_limits
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.plan import Leg, Plan
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.suggest import gap_message, reach_suggestion
from mpc_parafoil.guidance.targets import GroundTarget, Target, WindowTarget
from mpc_parafoil.guidance.turn_budget import TurnBudget
from mpc_parafoil.guidance.two_brakes import two_brake_paths

__all__ = ["brake_order", "objective", "plan", "search", "straight_in"]

N_BRAKES = 6  # planned brakes tried in [0, max_brake]
CANDIDATES = 6  # flyable candidates compared per brake
W_AUTHORITY, W_LENGTH, W_FACADE, W_LAST_RESORT, W_LOOP = 4.0, 0.1, 1.0, 10.0, 0.01


def brake_order(envelope: GlideEnvelope, chi_f: float, w: Array, max_brake: float,
                target: float = 0.5) -> list[float]:
    """Planned brakes in ``[0, max_brake]``, nearest the ``target`` authority on the final
    first."""
    brakes = np.linspace(0.0, max_brake, N_BRAKES)
    lo, hi = glide_limits(envelope, [chi_f], w, 0.0)[0]
    auth = []
    for b in brakes:
        v = float(np.interp(b, envelope.delta_s, envelope.horizontal_speed))
        sink = float(np.interp(b, envelope.delta_s, envelope.sink_rate))
        g = envelope.ground_glide_ratios(chi_f, w)  # per polar brake
        g_b = float(np.interp(b, envelope.delta_s, np.nan_to_num(g, nan=v / sink)))
        auth.append(abs((1 / g_b - 1 / hi) / (1 / lo - 1 / hi) - target) if hi > lo else 0.0)
    return [float(b) for _, b in sorted(zip(auth, brakes, strict=True))]


def segment_authority(path: PathDatabase, limits: Array) -> Array:
    """Fraction of each segment's drop range used: 0 at the best glide, 1 at the steepest."""
    g = path.required_glide_ratios()
    with np.errstate(invalid="ignore", divide="ignore"):
        f = (1.0 / g - 1.0 / limits[:, 1]) / (1.0 / limits[:, 0] - 1.0 / limits[:, 1])
    return np.where(np.isfinite(f), f, 0.5)


def objective(path: PathDatabase, authority: Array, clearance: float, s: PlannerSettings,
              last_resort: bool, loops: int, reference_length: float) -> float:
    """Selection objective (smaller is better): ``4 mean((f - f_t)^2)`` length-weighted over the
    segments, plus ``0.1 L / L_ref`` (path length over the straight distance plus the final),
    plus ``(1 - (c - c_0) / c_0)^2`` when the facade clearance ``c`` is below twice the required
    ``c_0``, plus 10 for a last resort and 0.01 per orbit; ``f_t`` is
    ``settings.target_authority``."""
    lengths = path.segment_lengths()
    auth = float(np.sum(lengths * (authority - s.target_authority) ** 2)
                 / max(lengths.sum(), 1e-9))
    j = W_AUTHORITY * auth + W_LENGTH * path.length() / reference_length + W_LOOP * loops
    c0 = s.facade_clearance
    if c0 > 0.0 and math.isfinite(clearance) and clearance < 2.0 * c0:
        j += W_FACADE * (1.0 - (clearance - c0) / c0) ** 2
    return j + (W_LAST_RESORT if last_resort else 0.0)


def _build(ap: Approach, air: AirPath, p0: Array, target: Target, envelope: GlideEnvelope,
           w: Array, s: PlannerSettings, budget: TurnBudget, time: float, heading: float
           ) -> Plan | None:
    """The ground plan of one air path, or ``None`` when it is not clear or not flyable."""
    pts, times, labels = ground_samples(air, 360.0 / s.polygon_sides, ap.airspeed, w)
    if float(np.hypot(*(pts[-1] - ap.final_entry[:2]))) > 1e-3:
        return None
    brakes = np.full(len(labels), ap.brake)
    clearance = math.inf
    if isinstance(target, WindowTarget):
        dense, _, _ = ground_samples(air, 2.0, ap.airspeed, w)
        clearance = float(np.min(target.outside_distance(np.vstack([dense, pts]))))
        if clearance < s.facade_clearance:
            return None
    e = ap.problem.turn_sink
    if air.profile:
        lost, brakes = profile_samples(air, 360.0 / s.polygon_sides)
        alt = p0[2] - lost
    else:
        alt = p0[2] - ap.sink * (times if e == 0.0 else
                                 sink_times(air, 360.0 / s.polygon_sides, ap.airspeed, e))
    alt[-1] = ap.final_entry[2]
    brakes = np.concatenate([brakes, np.full(len(ap.ends), ap.brake)])
    wp = np.vstack([np.column_stack([pts, alt]), *ap.ends])
    try:
        path = PathDatabase(wp)
    except GuidanceError:
        return None
    regular = path.is_feasible(envelope, w, s.margin)
    if not regular and not path.is_feasible(envelope, w, 0.0):
        return None
    limits = glide_limits(envelope, path.segment_tracks(), w, 0.0)
    auth = segment_authority(path, limits)
    labels = [*labels, *[("final", "final")] * len(ap.ends)]
    legs: list[Leg] = []
    lengths, drops = path.segment_lengths(), -np.diff(wp[:, 2])
    for i, (kind, name) in enumerate(labels):
        b = float(brakes[i])
        if legs and (legs[-1].kind, legs[-1].name, legs[-1].brake) == (kind, name, b):
            last = legs[-1]
            legs[-1] = Leg(last.kind, name, last.first_segment, last.n_segments + 1,
                           last.length + float(lengths[i]), last.drop + float(drops[i]), b)
        else:
            legs.append(Leg(kind, name, i, 1, float(lengths[i]), float(drops[i]), b))  # type: ignore[arg-type]
    ref = float(np.hypot(*(aim_point(target)[:2] - p0[:2]))) + ap.problem.radius
    j = objective(path, auth, clearance, s, not regular, air.loops, ref)
    d0 = np.diff(wp[:2, :2], axis=0)[0]
    return Plan(path=path, legs=tuple(legs), target=target, wind=w, release_heading=heading,
                initial_track=math.atan2(d0[1], d0[0]) % TWO_PI, turn_radius=ap.problem.radius,
                final_track=ap.chi_f, final_glide_ratio=ap.glide_final, glide_limits=limits,
                authority=float(np.sum(lengths * auth) / lengths.sum()), loops=air.loops,
                pattern=air.family, extension=air.extension, settings=s, time=time,
                brake=ap.brake, turn_rate=budget.plan_rate(ap.brake), airspeed=ap.airspeed,
                sink_rate=ap.sink, segment_authority=auth, last_resort=not regular,
                objective=j, budget=budget, segment_brakes=brakes,
                other_brakes=tuple(dict.fromkeys(q for q in air.profile if q[0] != ap.brake)))


_DRIFT_ITERATIONS = 12


def _paths(ap: Approach, w: Array, max_loops: int) -> Iterator[tuple[Approach, AirPath]]:
    """The free-length paths of one approach; with turn sink, each moved to the end its own
    flight time gives (``FE - w T``, ``T`` the path's length over the airspeed: the turns
    shorten the time), solved again for the same family until the end moves by < 0.1 mm."""
    for air in free_length_paths(ap.problem, max_loops):
        if ap.problem.turn_sink == 0.0 or not np.any(w[:2]):
            yield ap, air
            continue
        a, path = ap, air
        for _ in range(_DRIFT_ITERATIONS):
            end = ap.final_entry[:2] - w[:2] * (path.length / ap.airspeed)
            if float(np.hypot(*(end - a.problem.end))) < 1e-4:
                yield a, path
                break
            a = replace(ap, problem=replace(ap.problem, end=end))
            nxt = next(free_length_paths(a.problem, max_loops, only=air.spec), None)
            if nxt is None:
                break
            path = nxt


def search(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
           s: PlannerSettings, budget: TurnBudget, time: float,
           finals: tuple[float, ...] | None = None, turn_sink: bool = False
           ) -> tuple[Plan | None, bool]:
    """The best plan (or ``None``) and whether any brake reached the final entry at all
    (final lengths ``finals``, default ``final_length`` then ``min_final_length``; with
    ``turn_sink`` the turns sink as :meth:`TurnBudget.sink_factor` says)."""
    reached, best = False, None
    for final_length in finals or dict.fromkeys((s.final_length, s.min_final_length)):
        for chi_f in final_tracks(target, p0, w, s):
            found = 0
            for brake in brake_order(envelope, chi_f, w, s.max_brake, s.target_authority):
                ap = approach(p0, heading, target, envelope, w, s, budget, chi_f,
                              final_length, brake, turn_sink)
                if ap is None or not ap.problem.shortest_length() <= ap.problem.length:
                    continue
                reached = True
                plans: list[Plan] = []
                for apx, air in _paths(ap, w, s.max_loops):
                    q = _build(apx, air, p0, target, envelope, w, s, budget, time, heading)
                    if q is not None:
                        plans.append(q)
                        if len(plans) >= CANDIDATES:
                            break
                for q in plans:
                    if best is None or q.objective < best.objective:
                        best = q
                found += any(not q.last_resort for q in plans)
                if found >= 1:
                    break
            if best is not None and not best.last_resort:
                return best, reached
        if best is not None:
            return best, reached
    return best, reached


MAX_KINK = math.radians(45.0)


def _final_lengths(values: Sequence[float] | None) -> tuple[float, ...] | None:
    if values is None:
        return None
    out = tuple(float(v) for v in values)
    if not out or not all(is_finite(v) and v > 0.0 for v in out):
        raise GuidanceError(f"final_lengths: expected positive lengths in m, got "
                            f"{list(values)!r}")
    return tuple(dict.fromkeys(out))


def straight_in(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                s: PlannerSettings, budget: TurnBudget, time: float,
                finals: tuple[float, ...] | None = None) -> Plan | None:
    """The last resort: one straight air-frame leg from the release to the final entry at the
    brake that makes its length exactly ``V T`` (bisection in brake), with kinks of at most
    45 deg at both ends (the references round them); flagged ``last_resort``."""
    for final_length in finals or dict.fromkeys((s.final_length, s.min_final_length)):
        chi_f = final_tracks(target, p0, w, s)[0]

        def gap(brake: float, chi_f: float = chi_f, final_length: float = final_length) -> float:
            ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, final_length, brake)
            if ap is None:
                return math.nan
            return ap.problem.length - float(np.hypot(*(ap.problem.end - p0[:2])))

        grid = np.linspace(0.0, s.max_brake, 31)
        vals = [gap(float(b)) for b in grid]
        for j in range(len(grid) - 1):
            lo, hi, g_lo = float(grid[j]), float(grid[j + 1]), vals[j]
            if not (math.isfinite(g_lo) and math.isfinite(vals[j + 1])) or g_lo * vals[j + 1] > 0:
                continue
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                g_mid = gap(mid)
                lo, hi, g_lo = (mid, hi, g_mid) if (g_mid > 0) == (g_lo > 0) else (lo, mid, g_lo)
            ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, final_length, lo)
            if ap is None:
                continue
            d = ap.problem.end - p0[:2]
            psi = math.atan2(d[1], d[0])
            kinks = [abs((psi - a + math.pi) % TWO_PI - math.pi)
                     for a in (heading, ap.problem.psi_f)]
            if max(kinks) > MAX_KINK:
                continue
            pb = replace(ap.problem, run=0.0, length=float(np.hypot(*d)))
            air = AirPath(((("approach", "straight in"), ("line", p0[:2].copy(),
                                                          ap.problem.end.copy())),),
                          "straight in", 0, 0.0)
            q = _build(replace(ap, problem=pb), air, p0, target, envelope, w, s, budget, time,
                       heading)
            if q is not None:
                return replace(q, last_resort=True, objective=q.objective + W_LAST_RESORT)
    return None


def _checked(release_position: npt.ArrayLike, release_heading: float, target: Target,
             envelope: GlideEnvelope, wind: npt.ArrayLike, settings: PlannerSettings | None,
             time: float, budget: TurnBudget | None
             ) -> tuple[PlannerSettings, TurnBudget, Array, Array]:
    """:func:`plan`'s arguments checked: settings, budget, release point, horizontal wind."""
    s = PlannerSettings() if settings is None else settings
    if not isinstance(s, PlannerSettings):
        raise GuidanceError(f"settings: expected PlannerSettings, got {type(s).__name__}")
    if not isinstance(target, GroundTarget | WindowTarget):
        raise GuidanceError(f"target: expected a GroundTarget or WindowTarget, "
                            f"got {type(target).__name__}")
    if not isinstance(envelope, GlideEnvelope):
        raise GuidanceError(f"envelope: expected a GlideEnvelope, got {type(envelope).__name__}")
    b = TurnBudget.from_envelope(envelope) if budget is None else budget
    if not isinstance(b, TurnBudget):
        raise GuidanceError(f"budget: expected a TurnBudget, got {type(b).__name__}")
    p0, w = _vec3("release_position", release_position), _vec3("wind", wind)
    w = np.array([w[0], w[1], 0.0])
    if not (is_finite(release_heading) and is_finite(time)):
        raise GuidanceError(f"release_heading, time: expected finite numbers in rad and s, "
                            f"got {release_heading!r}, {time!r}")
    w_h, v_max = math.hypot(w[0], w[1]), float(envelope.horizontal_speed.max())
    if w_h >= v_max:
        raise GuidanceError(
            f"wind: expected a horizontal wind below the fastest horizontal airspeed "
            f"{v_max:.2f} m/s, got {w_h:.2f} m/s (the vehicle cannot make headway into it)")
    if isinstance(target, WindowTarget) and float(target.outside_distance(p0)[0]) <= 0.0:
        raise GuidanceError(
            f"release_position: expected it outside the facade (on the side of the normal "
            f"{target.normal_deg:g} deg), got {-float(target.outside_distance(p0)[0]):.1f} m "
            f"inside")
    return s, b, p0, w


def plan(release_position: npt.ArrayLike, release_heading: float, target: Target,
         envelope: GlideEnvelope, wind: npt.ArrayLike = (0.0, 0.0, 0.0),
         settings: PlannerSettings | None = None, *, time: float = 0.0,
         budget: TurnBudget | None = None,
         final_lengths: Sequence[float] | None = None, fallbacks: bool = True) -> Plan:
    """Plan a feasible path from a release point to a target (see the module docstring).

    Parameters
    ----------
    release_position : (3,) array
        ``[N, E, U]`` where the path starts, m.
    release_heading : float
        Heading there, rad clockwise from north: the path starts along it in the air.
    target : GroundTarget or WindowTarget
        Where the path ends.
    envelope : GlideEnvelope
        The vehicle's glide polar (and, without ``budget``, its largest turn rate).
    wind : (3,) array
        Constant wind, north-east-up, m/s; the vertical part is not planned with.
    settings : PlannerSettings, optional
        Defaults of :class:`PlannerSettings` when omitted.
    time : float
        Time stamp stored in the plan, s.
    budget : TurnBudget, optional
        The turn-rate budget (default :meth:`TurnBudget.from_envelope`).
    final_lengths : sequence of float, optional
        Final approach lengths to try in order, m (default ``settings.final_length`` then
        ``settings.min_final_length``; a re-plan from inside the final passes shorter ones).
    fallbacks : bool
        When the regular search, the full rate and the straight-in find nothing: turns at the
        controllers' full rate where the planned rate reaches no final, then the turns' extra
        sink in the altitude profile, then the last turn at a second brake
        (:mod:`~mpc_parafoil.guidance.two_brakes`) (default True; seconds of search, for the
        plan made before the release: the re-planner's 1 Hz re-plans pass False).

    Returns
    -------
    Plan
        Its path passes ``path.validate(envelope, wind, settings.margin)`` unless
        ``plan.last_resort`` (then it passes with no margin).

    Raises
    ------
    GuidanceError
        For malformed arguments, a wind the vehicle cannot make headway in, a release inside
        the building, a target out of reach (with the change that would bring it in reach;
        with ``fallbacks``, also a release too high for the shortest paths and too low for a
        full orbit at the full rate with the turns' sink, with the height that allows the
        orbit), or without ``fallbacks`` such a pattern gap (``plan: ...``).
    """
    s, b, p0, w = _checked(release_position, release_heading, target, envelope, wind,
                           settings, time, budget)
    finals = _final_lengths(final_lengths)
    args = (p0, float(release_heading), target, envelope, w, s)
    found, reached = search(*args, b, float(time), finals)
    if found is None and reached and b.margin > 0.0:
        # last resort: turns at the controller's full rate (no planner margin on it)
        found, _ = search(*args, replace(b, margin=0.0), float(time), finals)
        found = replace(found, last_resort=True) if found is not None else None
    if found is None:
        found = straight_in(*args, b, float(time), finals)
    if found is None and fallbacks:
        found, reached = _with_turn_sink(args, b, float(time), finals, reached)
    if found is None and fallbacks:
        found = _with_two_brakes(args, b, float(time), finals)
    if found is not None:
        return found
    if not reached:
        raise GuidanceError(reach_suggestion(*args, b))
    raise GuidanceError(gap_message(*args, b, searched=fallbacks,
                                    plans=_plans_from(args, b, float(time), finals)
                                    if fallbacks else None))


def _plans_from(args: tuple[Array, float, Target, GlideEnvelope, Array, PlannerSettings],
                b: TurnBudget, time: float, finals: tuple[float, ...] | None
                ) -> Callable[[Array], bool]:
    """Whether the regular search at the controllers' full rate (no planner margin on it: what
    :func:`plan` falls back to when the planned rate finds no pattern) plans from another
    release position, the rest as in ``args``: what a refusal's suggested change is checked
    with (:func:`~mpc_parafoil.guidance.suggest.gap_message`)."""
    _, heading, target, envelope, w, s = args
    full = replace(b, margin=0.0)

    def plans(p: Array) -> bool:
        moved = (np.asarray(p, dtype=float), heading, target, envelope, w, s)
        return search(*moved, full, time, finals)[0] is not None

    return plans


def _with_turn_sink(args: tuple[Array, float, Target, GlideEnvelope, Array, PlannerSettings],
                    b: TurnBudget, time: float, finals: tuple[float, ...] | None,
                    reached: bool) -> tuple[Plan | None, bool]:
    """What :func:`plan` tries when the straight-glide altitude profile finds nothing: turns
    at the controller's full rate where the planned rate reaches no final (a last resort),
    then the turns' extra sink in the profile (regular at the planned rate when the margined
    glide range holds, then at the full rate as a last resort). Returns the plan and whether
    any of these reached a final."""
    if not reached and b.margin > 0.0:
        found, reached = search(*args, replace(b, margin=0.0), time, finals)
        if found is not None:
            return replace(found, last_resort=True), True
    if b.turn_sink is None:
        return None, reached
    for budget, last_resort in _planned_then_full(b):
        found, hit = search(*args, budget, time, finals, turn_sink=True)
        reached = reached or hit
        if found is not None:
            return (replace(found, last_resort=True) if last_resort else found), True
    return None, reached


def _planned_then_full(b: TurnBudget) -> tuple[tuple[TurnBudget, bool], ...]:
    """The fallbacks' budgets in order, each with whether a plan made with it is a last
    resort: the planned rate, then (where the budget has a margin) the controller's full
    rate."""
    if b.margin > 0.0:
        return (b, False), (replace(b, margin=0.0), True)
    return ((b, False),)


def _with_two_brakes(args: tuple[Array, float, Target, GlideEnvelope, Array, PlannerSettings],
                     b: TurnBudget, time: float, finals: tuple[float, ...] | None
                     ) -> Plan | None:
    """What :func:`plan` tries last: the last turn of the pattern at a second brake
    (:func:`~mpc_parafoil.guidance.two_brakes.two_brake_paths`), at the planned rate, then at
    the controller's full rate as a last resort; the preferred final length first, the
    smallest objective of a final length's candidates."""
    p0, heading, target, envelope, w, s = args
    for budget, last_resort in _planned_then_full(b):
        for final_length in finals or dict.fromkeys((s.final_length, s.min_final_length)):
            best = None
            for ap, air in two_brake_paths(*args, budget, final_length):
                q = _build(ap, air, p0, target, envelope, w, s, budget, time, heading)
                if q is not None and (best is None or q.objective < best.objective):
                    best = q
            if best is not None:
                return replace(best, last_resort=True) if last_resort else best
    return None
