"""The path planner and the re-planner (mpc_parafoil.guidance.planner).

All tests use the warg-2006 ``rigid6`` envelope (glide polar over 11 brakes and the steady turns
at ``delta_s = 0``), built once for the module. The closed loops use a small point-mass glider
defined here: it picks the brake whose ground glide ratio on the track to ``Gamma(h - k_a)`` is
nearest the one needed to reach that point (the seed's eq. 6.4), holds the wind-triangle heading
to it through a 1 s first-order lag limited to the vehicle's largest turn rate, and flies the
polar's horizontal speed and sink at that brake (interpolated linearly in brake). It knows the
wind exactly, so its miss measures the planner and the geometry, not the estimator.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import (
    GroundTarget,
    Plan,
    PlannerSettings,
    Replanner,
    WindowTarget,
    glide_limits,
    plan,
    turn_radius,
)
from mpc_parafoil.polar import glide_polar, turn_performance

Array = npt.NDArray[np.float64]
MARGIN = PlannerSettings().margin
GROUND_MISS_TOL = 1.0  # m: the glider lands within this of a ground target (seen: < 0.01 m)
WINDOW_TOL = 0.1  # m: and crosses the window plane within this of its centre (seen: < 0.02 m)
PLAN_ERRORS = (r"^target: expected it within reach", r"^plan: expected a pattern",
               r"^release_position: expected an altitude above the final-entry altitude")


@pytest.fixture(scope="module")
def envelope() -> GlideEnvelope:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    return GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))


def _wind(speed: float, from_deg: float) -> Array:
    a = math.radians(from_deg)
    return np.array([-speed * math.cos(a), -speed * math.sin(a), 0.0])


# ---------------------------------------------------------------------------- a point-mass glider
def fly(p: Plan, envelope: GlideEnvelope, wind: Array, ka: float = 8.0, tau: float = 1.0,
        dt: float = 0.05) -> tuple[float, float | None]:
    """Fly the glider from the plan's first waypoint; return the landing miss (ground, m) or
    the lateral and vertical offsets at the facade plane (window, m)."""
    brakes = np.linspace(0.0, 1.0, 101)
    vh_b = np.interp(brakes, envelope.delta_s, envelope.horizontal_speed)
    sink_b = np.interp(brakes, envelope.delta_s, envelope.sink_rate)
    path, window = p.path, p.target if isinstance(p.target, WindowTarget) else None
    end = path.waypoints[-1]
    x, psi = np.array(path.waypoints[0]), p.release_heading
    for _ in range(200_000):
        aim = path.point_at(x[2] - ka)
        d = aim[:2] - x[:2]
        chi = math.atan2(d[1], d[0])
        need = float(np.hypot(*d)) / max(x[2] - aim[2], 1e-3)
        w_t = wind[0] * math.cos(chi) + wind[1] * math.sin(chi)
        w_n = -wind[0] * math.sin(chi) + wind[1] * math.cos(chi)
        ok = np.abs(w_n) < vh_b
        vg = np.sqrt(np.where(ok, vh_b**2 - w_n**2, 0.0)) + w_t
        g = np.where(ok & (vg > 0.0), vg / (sink_b - wind[2]), np.nan)
        k = int(np.nanargmin(np.abs(g - need)))
        cmd = chi - math.asin(max(-1.0, min(1.0, w_n / vh_b[k])))
        err = (cmd - psi + math.pi) % (2.0 * math.pi) - math.pi
        step = err * (1.0 - math.exp(-dt / tau))
        psi += max(-envelope.max_turn_rate * dt, min(envelope.max_turn_rate * dt, step))
        new = x + dt * np.array([vh_b[k] * math.cos(psi) + wind[0],
                                 vh_b[k] * math.sin(psi) + wind[1], -sink_b[k] + wind[2]])
        if window is not None and window.outside_distance(new)[0] <= 0.0:
            hit = window.crossing(np.vstack([x, new]))
            assert hit is not None
            return hit.lateral, hit.vertical
        if new[2] <= end[2]:
            at = x + (x[2] - end[2]) / (x[2] - new[2]) * (new - x)
            return float(np.hypot(*(at[:2] - end[:2]))), None
        x = new
    raise AssertionError("the glider did not reach the end of the path")


def plane_crossings(window: WindowTarget, wp: Array) -> list[tuple[int, Array]]:
    """Every crossing of the facade plane by the polyline, computed here from the geometry:
    (segment, point)."""
    n = np.array([math.cos(math.radians(window.normal_deg)),
                  math.sin(math.radians(window.normal_deg))])
    d = (wp[:, :2] - window.centre[:2]) @ n
    out = []
    for i in range(len(wp) - 1):
        if (d[i] > 0.0) != (d[i + 1] > 0.0):
            out.append((i, wp[i] + d[i] / (d[i] - d[i + 1]) * (wp[i + 1] - wp[i])))
    return out


def check_plan(p: Plan, envelope: GlideEnvelope, release: Array, wind: Array) -> None:
    """Everything a returned plan promises."""
    wp = p.path.waypoints
    p.path.validate(envelope, wind, MARGIN)
    np.testing.assert_array_equal(wp[0], release, err_msg="the path starts at the release")
    end_alt = (p.target.centre[2] - p.settings.window_overshoot / p.final_glide_ratio
               if isinstance(p.target, WindowTarget) else p.target.position[2])
    np.testing.assert_allclose(wp[0, 2] - wp[-1, 2], release[2] - end_alt, rtol=0, atol=1e-9,
                               err_msg="the path descends the release altitude minus the end")
    assert [leg.first_segment for leg in p.legs] == list(np.cumsum(
        [0] + [leg.n_segments for leg in p.legs[:-1]]))
    assert sum(leg.n_segments for leg in p.legs) == p.path.n_segments
    assert {leg.kind for leg in p.legs} <= {"approach", "energy", "final"}
    assert p.legs[-1].kind == "final"
    finals = [i for i in range(p.path.n_segments) if p.leg_of_segment(i).kind == "final"]
    np.testing.assert_allclose(np.cos(p.path.segment_tracks()[finals] - p.final_track), 1.0,
                               atol=1e-12, err_msg="the final is straight on its track")
    lo, hi = glide_limits(envelope, [p.final_track], wind, MARGIN)[0]
    if p.pattern == "direct":  # straight-in fallback: the final may leave mid-range
        assert np.all((p.path.required_glide_ratios()[finals] >= lo * (1 - 1e-9))
                      & (p.path.required_glide_ratios()[finals] <= hi * (1 + 1e-9)))
    else:
        np.testing.assert_allclose(p.path.required_glide_ratios()[finals], 0.5 * (lo + hi),
                                   rtol=1e-9, err_msg="the final flies the mid-range glide ratio")
    assert p.path.segment_lengths()[finals].sum() >= p.settings.final_length - 1e-9
    if isinstance(p.target, GroundTarget):
        np.testing.assert_allclose(wp[-1], p.target.position, atol=1e-9)
    assert 0.0 <= p.authority <= 1.0


# ---------------------------------------------------------------------------- validation
BAD_TARGETS = [
    pytest.param(lambda: GroundTarget([0.0, 0.0]), r"GroundTarget.position: expected 3 finite",
                 id="ground-two-values"),
    pytest.param(lambda: GroundTarget([0.0, math.nan, 0.0]), r"expected 3 finite values",
                 id="ground-nan"),
    pytest.param(lambda: GroundTarget([0.0, 0.0, 0.0], math.inf),
                 r"final_track_deg: expected a finite angle", id="ground-track-inf"),
    pytest.param(lambda: GroundTarget("abc"), r"expected 3 numbers N, E, U",  # type: ignore[arg-type]
                 id="ground-string"),
    pytest.param(lambda: WindowTarget([0.0, 0.0, 10.0], math.nan),
                 r"normal_deg: expected a finite angle in deg, got nan", id="window-normal-nan"),
    pytest.param(lambda: WindowTarget([0.0, 0.0, 10.0], 0.0, width=0.0),
                 r"WindowTarget.width: expected a positive size in m, got 0", id="window-width"),
    pytest.param(lambda: WindowTarget([0.0, 0.0, 10.0], 0.0, height=-1.0),
                 r"WindowTarget.height: expected a positive size", id="window-height"),
    pytest.param(lambda: WindowTarget([0.0, 0.0, math.inf], 0.0),
                 r"WindowTarget.centre: expected 3 finite", id="window-centre-inf"),
]


@pytest.mark.parametrize(("call", "match"), BAD_TARGETS)
def test_target_validation(call: Any, match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        call()


@pytest.mark.parametrize(("field", "value"), [
    ("margin", -0.1), ("margin", 0.5), ("margin", math.nan), ("turn_safety", 0.9),
    ("final_length", 0.0), ("window_overshoot", -1.0), ("facade_clearance", -1.0),
    ("release_run", math.inf), ("polygon_sides", 4), ("polygon_sides", 24.0),
    ("max_loops", -1), ("max_loops", True), ("calm_wind", -0.1), ("min_replan_interval", -1.0),
    ("wind_change", 0.0), ("max_deviation", 0.0), ("rejoin_drop", 0.0),
    ("freeze_height", -1.0), ("margin", "0.1"),
], ids=lambda v: str(v))
def test_settings_validation(field: str, value: Any) -> None:
    with pytest.raises(GuidanceError, match=rf"PlannerSettings\.{field}: expected .*, got "):
        PlannerSettings(**{field: value})


def test_plan_argument_errors(envelope: GlideEnvelope) -> None:
    ground = GroundTarget([0.0, 0.0, 0.0])
    cases = [
        (lambda: plan([0, 0], 0.0, ground, envelope), r"release_position: expected 3"),
        (lambda: plan([100, 0, 200], math.nan, ground, envelope), r"release_heading, time"),
        (lambda: plan([100, 0, 200], 0.0, "here", envelope),  # type: ignore[arg-type]
         r"target: expected a GroundTarget or WindowTarget, got str"),
        (lambda: plan([100, 0, 200], 0.0, ground, None),  # type: ignore[arg-type]
         r"envelope: expected a GlideEnvelope, got NoneType"),
        (lambda: plan([100, 0, 200], 0.0, ground, envelope, [0, 0]), r"wind: expected 3"),
        (lambda: plan([100, 0, 200], 0.0, ground, envelope, settings=1),  # type: ignore[arg-type]
         r"settings: expected PlannerSettings, got int"),
    ]
    for call, match in cases:
        with pytest.raises(GuidanceError, match=match):
            call()


# ---------------------------------------------------------------------------- helpers
def test_glide_limits_match_the_envelope(envelope: GlideEnvelope) -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        wind = np.array([*rng.uniform(-6.0, 6.0, 2), rng.uniform(-0.5, 0.5)])
        tracks = rng.uniform(-4.0, 8.0, 5)
        got = glide_limits(envelope, tracks, wind, 0.05)
        for chi, (lo, hi) in zip(tracks, got, strict=True):
            try:
                a, b = envelope.ground_glide_range(float(chi), wind)
            except GuidanceError:
                assert np.isnan(lo) and np.isnan(hi)
                continue
            np.testing.assert_allclose([lo, hi], [1.05 * a, 0.95 * b], rtol=1e-13)


def test_turn_radius(envelope: GlideEnvelope) -> None:
    assert turn_radius(envelope, np.zeros(3), 1.5) == pytest.approx(
        1.5 * envelope.min_turn_radius)
    v, w = float(envelope.horizontal_speed.max()), 3.0
    assert turn_radius(envelope, [0.0, w, 0.0], 1.0) == pytest.approx(
        (v + w) ** 2 / (v * envelope.max_turn_rate))
    straight = GlideEnvelope(envelope.delta_s, envelope.horizontal_speed, envelope.sink_rate)
    with pytest.raises(GuidanceError, match=r"envelope: expected turn performance"):
        turn_radius(straight, np.zeros(3))
    with pytest.raises(GuidanceError, match=r"expected turn performance"):
        plan([200.0, 0.0, 150.0], 0.0, GroundTarget([0.0, 0.0, 0.0]), straight)


# ---------------------------------------------------------------------------- random releases
def _random_case(rng: np.random.Generator, kind: str, alt: tuple[float, float],
                 dist: tuple[float, float]) -> tuple[Array, float, Any, Array]:
    h, d, heading = rng.uniform(*alt), rng.uniform(*dist), rng.uniform(0.0, 2.0 * math.pi)
    wind = _wind(rng.uniform(0.0, 3.66), rng.uniform(0.0, 360.0))
    if kind == "ground":
        b = rng.uniform(0.0, 2.0 * math.pi)
        return np.array([d * math.cos(b), d * math.sin(b), h]), heading, GroundTarget(
            [0.0, 0.0, 0.0]), wind
    normal = rng.uniform(0.0, 360.0)
    b = math.radians(normal) + rng.uniform(-1.2, 1.2)  # outside: within 69 deg of the normal
    return (np.array([d * math.cos(b), d * math.sin(b), h]), heading,
            WindowTarget([0.0, 0.0, 20.0], normal), wind)


@pytest.mark.parametrize(("kind", "seed", "alt", "dist", "min_ok"), [
    pytest.param("ground", 11, (100.0, 300.0), (100.0, 600.0), 8, id="ground-wide"),
    pytest.param("window", 12, (100.0, 300.0), (100.0, 600.0), 6, id="window-wide"),
    pytest.param("ground", 13, (150.0, 300.0), (100.0, 250.0), 20, id="ground-near"),
    pytest.param("window", 14, (150.0, 300.0), (100.0, 250.0), 15, id="window-near"),
])
def test_random_releases_validate_or_refuse(envelope: GlideEnvelope, kind: str, seed: int,
                                            alt: tuple[float, float], dist: tuple[float, float],
                                            min_ok: int) -> None:
    """Twenty seeded releases per case at 100-300 m (150-300 m for "near"), 100-600 m away
    (100-250 m), any heading, winds up to 3.66 m/s from any direction: every returned plan
    keeps all its promises (:func:`check_plan`); every refusal is one of the documented
    GuidanceErrors, and a "too far" refusal is checked against the straight-line reach at the
    best margined ground glide, computed here. Plans found at these seeds: ground 10 / 20
    (wide; 6 too far in a straight line, 4 too far once the turns are counted) and 20 / 20
    (near); window 8 / 20 and 17 / 20: a window has one final track, and turns of 37-69 m
    radius rule out releases close beside it or pointing away from it. ``min_ok`` leaves two
    cases of slack for round-off on other platforms."""
    rng = np.random.default_rng(seed)
    ok = 0
    for _ in range(20):
        release, heading, target, wind = _random_case(rng, kind, alt, dist)
        try:
            p = plan(release, heading, target, envelope, wind)
        except GuidanceError as exc:
            msg = str(exc)
            assert any(re.match(pattern, msg) for pattern in PLAN_ERRORS), msg
            if msg.startswith("target:"):
                aim = target.centre if kind == "window" else target.position
                d = aim[:2] - release[:2]
                _, hi = glide_limits(envelope, [math.atan2(d[1], d[0])], wind, MARGIN)[0]
                assert not np.hypot(*d) <= hi * (release[2] - aim[2]), msg
            continue
        ok += 1
        check_plan(p, envelope, release, wind)
    assert ok >= min_ok, f"only {ok} of 20 plans"


# ---------------------------------------------------------------------------- refusals
def test_target_beyond_best_glide_names_the_numbers(envelope: GlideEnvelope) -> None:
    with pytest.raises(GuidanceError, match=r"target: expected it within reach, got 1000\.0 m "
                       r"away with 200\.0 m of altitude; the best ground glide ratio on the "
                       r"track 180\.0 deg in the wind \[0\.0, 0\.0, 0\.0\] m/s is 2\.692 "
                       r"\(margin 0\.05\), reaching 538\.4 m"):
        plan([1000.0, 0.0, 200.0], 0.0, GroundTarget([0.0, 0.0, 0.0]), envelope)


def test_headwind_brings_the_target_out_of_reach(envelope: GlideEnvelope) -> None:
    release = [400.0, 0.0, 200.0]  # 400 m north: reachable in calm air ...
    p = plan(release, math.pi, GroundTarget([0.0, 0.0, 0.0]), envelope)
    check_plan(p, envelope, np.array(release), np.zeros(3))
    with pytest.raises(GuidanceError, match=r"within reach.*best ground glide ratio on the "
                                            r"track 180\.0 deg"):  # ... not into 5 m/s
        plan(release, math.pi, GroundTarget([0.0, 0.0, 0.0]), envelope, _wind(5.0, 180.0))


@pytest.mark.parametrize(("release", "target", "wind", "match"), [
    pytest.param([200, 0, 200], GroundTarget([0, 0, 0]), [0, 9.5, 0],
                 r"wind: expected a horizontal wind below the fastest horizontal airspeed "
                 r"9\.29 m/s, got 9\.50 m/s", id="wind-above-airspeed"),
    pytest.param([-100, 0, 200], WindowTarget([0, 0, 20], 0.0), [0, 0, 0],
                 r"release_position: expected it outside the facade .*got 100\.0 m inside",
                 id="release-inside-building"),
    pytest.param([10, 0, 20], GroundTarget([0, 0, 0]), [0, 0, 0],
                 r"release_position: expected an altitude above the final-entry altitude",
                 id="release-below-final-entry"),
    pytest.param([100, 0, 100], WindowTarget([0, 0, 120], 0.0), [0, 0, 0],
                 r"target: expected it within reach, got 100\.0 m away with -20\.0 m",
                 id="window-above-release"),
    pytest.param([180, 5, 140], GroundTarget([0, 0, 0], final_track_deg=0.0), [0, 0, 0],
                 r"plan: expected a pattern with turns of radius >= 37\.3 m that burns", id="gap"),
])
def test_refusals(envelope: GlideEnvelope, release: list[float], target: Any,
                  wind: list[float], match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        plan(release, 0.0, target, envelope, wind)


# ---------------------------------------------------------------------------- the window
@pytest.mark.parametrize(("normal", "release", "heading_deg", "wind"), [
    pytest.param(0.0, [250.0, 40.0, 150.0], 180.0, (0.0, 0.0), id="north-facing-calm"),
    pytest.param(90.0, [30.0, 300.0, 200.0], 0.0, (3.0, 90.0), id="east-facing-headwind"),
    pytest.param(200.0, [-300.0, -80.0, 200.0], 20.0, (3.66, 300.0), id="crosswind"),
    pytest.param(315.0, [150.0, -200.0, 220.0], 45.0, (2.0, 135.0), id="tailwind-on-final"),
])
def test_window_is_crossed_from_outside_within_the_rectangle(
        envelope: GlideEnvelope, normal: float, release: list[float], heading_deg: float,
        wind: tuple[float, float]) -> None:
    target = WindowTarget([0.0, 0.0, 20.0], normal)
    w = _wind(*wind)
    p = plan(release, math.radians(heading_deg), target, envelope, w)
    check_plan(p, envelope, np.array(release), w)
    crossings = plane_crossings(target, p.path.waypoints)
    assert len(crossings) == 1, crossings
    seg, point = crossings[0]
    along = np.array([-math.sin(math.radians(normal)), math.cos(math.radians(normal))])
    assert abs(float((point[:2] - target.centre[:2]) @ along)) <= 0.5 * target.width
    assert abs(point[2] - target.centre[2]) <= 0.5 * target.height
    track = float(p.path.segment_tracks()[seg])
    assert math.cos(track - math.radians(normal + 180.0)) == pytest.approx(1.0, abs=1e-12)
    before = p.path.waypoints[:p.legs[-1].first_segment + 1]
    assert np.all(target.outside_distance(before) >= p.settings.facade_clearance - 1e-9)
    hit = target.crossing(p.path.waypoints)
    assert hit is not None and hit.inside and hit.segment == seg


# ---------------------------------------------------------------------------- closed loop
@pytest.mark.parametrize(("release", "heading_deg", "target", "wind"), [
    pytest.param([300, 200, 250], 60.0, GroundTarget([0, 0, 0]), (0.0, 0.0), id="ground-calm"),
    pytest.param([300, 200, 250], 60.0, GroundTarget([0, 0, 0]), (2.5, 127.0),
                 id="ground-wind"),
    pytest.param([150, -100, 280], 115.0, GroundTarget([0, 0, 5]), (0.0, 0.0),
                 id="ground-loiter"),
    pytest.param([250, 150, 180], 170.0, WindowTarget([0, 0, 20], 20.0), (0.0, 0.0),
                 id="window-calm"),
    pytest.param([250, 150, 180], 170.0, WindowTarget([0, 0, 20], 20.0), (2.24, 333.0),
                 id="window-wind"),
    pytest.param([120, 60, 260], 30.0, WindowTarget([0, 0, 15], 45.0), (3.0, 90.0),
                 id="window-crosswind"),
])
def test_point_mass_glider_follows_the_plan_to_the_target(
        envelope: GlideEnvelope, release: list[float], heading_deg: float, target: Any,
        wind: tuple[float, float]) -> None:
    w = _wind(*wind)
    p = plan(release, math.radians(heading_deg), target, envelope, w)
    first, second = fly(p, envelope, w)
    if second is None:
        assert first <= GROUND_MISS_TOL
    else:
        assert abs(first) <= WINDOW_TOL and abs(second) <= WINDOW_TOL, (first, second)


def test_excess_altitude_is_burnt_in_loiter_loops(envelope: GlideEnvelope) -> None:
    p = plan([150.0, -100.0, 280.0], 2.0, GroundTarget([0.0, 0.0, 0.0]), envelope)
    assert p.loops >= 1
    loiter = [leg for leg in p.legs if leg.name == "loiter"]
    assert loiter and loiter[0].kind == "energy"
    assert loiter[0].n_segments == p.loops * p.settings.polygon_sides
    assert p.authority == pytest.approx(0.5, abs=0.01)
    # every vertex of the loops lies on a circle of at least the planned turn radius
    i, n = loiter[0].first_segment, loiter[0].n_segments
    pts = p.path.waypoints[i:i + n + 1, :2]
    centre = pts[: p.settings.polygon_sides].mean(axis=0)
    assert np.all(np.hypot(*(pts - centre).T) >= p.turn_radius - 1e-9)


def test_ground_final_is_flown_into_the_wind(envelope: GlideEnvelope) -> None:
    p = plan([-125.0, 217.0, 200.0], math.radians(300.0), GroundTarget([0.0, 0.0, 0.0]),
             envelope, _wind(3.0, 300.0))  # released 250 m downwind, heading upwind
    assert math.degrees(p.final_track) == pytest.approx(300.0)
    assert 0.25 <= p.authority <= 0.75


# ---------------------------------------------------------------------------- JSON
def test_to_dict_is_json_and_consistent(envelope: GlideEnvelope) -> None:
    p = plan([250.0, 150.0, 180.0], 3.0, WindowTarget([0.0, 0.0, 20.0], 20.0), envelope,
             _wind(2.0, 250.0))
    doc = json.loads(json.dumps(p.to_dict(), allow_nan=False))
    assert list(doc) == ["target", "wind_m_s", "release", "waypoints", "legs",
                         "required_glide_ratios", "segments", "totals", "time_s"]
    np.testing.assert_array_equal(doc["waypoints"], p.path.waypoints)
    np.testing.assert_array_equal(doc["required_glide_ratios"], p.path.required_glide_ratios())
    assert doc["totals"]["length_m"] == pytest.approx(sum(s["length_m"] for s in doc["segments"]))
    assert doc["totals"]["drop_m"] == pytest.approx(sum(leg["drop_m"] for leg in doc["legs"]))
    assert [s["kind"] for s in doc["segments"]][-2:] == ["final", "final"]
    for seg in doc["segments"]:
        assert seg["glide_min"] <= seg["glide_ratio"] <= seg["glide_max"]
    assert doc["target"] == {"kind": "window", "centre": [0.0, 0.0, 20.0], "normal_deg": 20.0,
                             "width": 1.0, "height": 1.0}


# ---------------------------------------------------------------------------- re-planning
def _descend(p: Plan, t: float, sink: float = 3.0) -> Array:
    """Where a vehicle flying the plan perfectly is after ``t`` s: ``Gamma(h)``."""
    return p.path.point_at(p.path.top - sink * t)


@pytest.fixture(scope="module")
def start(envelope: GlideEnvelope) -> Plan:
    return plan([300.0, 200.0, 250.0], 1.0, GroundTarget([0.0, 0.0, 0.0]), envelope)


def test_no_replan_when_on_the_plan(envelope: GlideEnvelope, start: Plan) -> None:
    rp = Replanner(start.settings, envelope, start.target)
    for t in np.arange(0.0, 40.0, 0.5):
        assert rp.update(t, _descend(start, t), 1.0, np.zeros(3), start) is start
    assert rp.count == 0 and rp.events == []


def test_rate_limit_is_honoured(envelope: GlideEnvelope) -> None:
    """A wind estimate that flips between 1.5 m/s from the south and from the north at every
    0.5 s update wants a re-plan at every other update; they come no closer than
    ``min_replan_interval`` (the first no sooner than that after the initial plan)."""
    south, north = _wind(1.5, 180.0), _wind(1.5, 0.0)
    current = plan([300.0, 200.0, 250.0], 1.0, GroundTarget([0.0, 0.0, 0.0]), envelope, south)
    rp = Replanner(PlannerSettings(min_replan_interval=5.0), envelope, current.target)
    wanted = 0
    for k, t in enumerate(np.arange(0.0, 30.01, 0.5)):
        wind = north if k % 2 else south
        here = _descend(current, t - current.time, 3.0)
        wanted += rp.reason(here, wind, current) is not None
        current = rp.update(float(t), here, current.path.track_at(here[2]), wind, current)
    times = [e.time for e in rp.events]
    assert rp.count == len(times) >= 4, rp.events
    assert wanted >= 25 > len(times)
    assert times[0] >= 5.0
    assert np.all(np.diff(times) >= 5.0 - 1e-9), times
    assert all(e.reason == "wind changed by 3.00 m/s" and e.success for e in rp.events)
    assert current.time == times[-1]


def test_replan_on_deviation_and_on_rejoin(envelope: GlideEnvelope, start: Plan) -> None:
    rp = Replanner(PlannerSettings(), envelope, start.target)
    off = _descend(start, 10.0) + np.array([0.0, 40.0, 0.0])
    new = rp.update(10.0, off, 1.0, np.zeros(3), start)
    assert new is not start and rp.count == 1
    assert re.match(r"4\d\.\d m from the path at this altitude", rp.events[0].reason)
    np.testing.assert_allclose(new.path.waypoints[0], off)
    check_plan(new, envelope, off, np.zeros(3))
    # 20 m beside the path (inside max_deviation) with a 2 m rejoin drop: glide ratio ~10
    tight = Replanner(PlannerSettings(rejoin_drop=2.0), envelope, start.target)
    beside = _descend(start, 10.0) + np.array([20.0, 0.0, 0.0])
    assert tight.reason(beside, np.zeros(3), start).startswith("rejoin glide ratio")
    assert tight.update(10.0, beside, 1.0, np.zeros(3), start) is not start


def test_no_replan_on_final_below_freeze_height(envelope: GlideEnvelope, start: Plan) -> None:
    rp = Replanner(PlannerSettings(), envelope, start.target)
    on_final = start.path.point_at(start.final_entry[2] - 5.0)  # 5 m below the final entry
    assert on_final[2] - start.path.bottom < rp.settings.freeze_height
    assert rp.update(100.0, on_final, 1.0, _wind(3.0, 0.0), start) is start
    assert rp.events == []
    high = Replanner(PlannerSettings(freeze_height=0.0), envelope, start.target)
    high.update(100.0, on_final, 1.0, _wind(3.0, 0.0), start)
    assert len(high.events) == 1  # the same state re-plans once the freeze is lifted


def test_failed_replan_keeps_the_plan(envelope: GlideEnvelope, start: Plan) -> None:
    rp = Replanner(PlannerSettings(), envelope, start.target)
    far = np.array([2000.0, 0.0, 100.0])
    assert rp.update(10.0, far, 1.0, np.zeros(3), start) is start
    assert rp.count == 0 and len(rp.events) == 1 and not rp.events[0].success
    assert rp.events[0].message.startswith("target: expected it within reach")
    assert rp.update(12.0, far, 1.0, np.zeros(3), start) is start  # rate-limited attempt
    assert len(rp.events) == 1


def test_replanner_argument_errors(envelope: GlideEnvelope, start: Plan) -> None:
    with pytest.raises(GuidanceError, match=r"settings: expected PlannerSettings"):
        Replanner(None, envelope, start.target)  # type: ignore[arg-type]
    rp = Replanner(PlannerSettings(), envelope, start.target)
    with pytest.raises(GuidanceError, match=r"current_plan: expected a Plan, got PathDatabase"):
        rp.update(0.0, [0, 0, 100], 0.0, np.zeros(3), start.path)  # type: ignore[arg-type]
    with pytest.raises(GuidanceError, match=r"t: expected a finite time"):
        rp.update(math.nan, [0, 0, 100], 0.0, np.zeros(3), start)
    with pytest.raises(GuidanceError, match=r"estimate_position: expected 3 finite"):
        rp.update(10.0, [0, math.nan, 100], 0.0, np.zeros(3), start)
    assert isinstance(start.path, PathDatabase)


# ---------------------------------------------------------------------------- statistics
def campaign(envelope: GlideEnvelope, n: int = 200) -> list[dict[str, Any]]:
    """Plan ``n`` seeded releases of each kind of :func:`test_random_releases_validate_or_refuse`
    (seeds 21-24) and count the outcomes; quoted in docs/guidance.md."""
    import time

    rows = []
    for kind, seed, alt, dist in (("ground", 21, (100.0, 300.0), (100.0, 600.0)),
                                  ("window", 22, (100.0, 300.0), (100.0, 600.0)),
                                  ("ground", 23, (150.0, 300.0), (100.0, 250.0)),
                                  ("window", 24, (150.0, 300.0), (100.0, 250.0))):
        rng = np.random.default_rng(seed)
        refused: dict[str, int] = {"target": 0, "plan": 0, "release_position": 0}
        times, authority = [], []
        for _ in range(n):
            release, heading, target, wind = _random_case(rng, kind, alt, dist)
            t0 = time.perf_counter()
            try:
                p = plan(release, heading, target, envelope, wind)
                check_plan(p, envelope, release, wind)
                authority.append(p.authority)
            except GuidanceError as exc:
                refused[str(exc).split(":")[0]] += 1
            times.append(time.perf_counter() - t0)
        a = np.array(authority)
        rows.append({"target": kind, "altitude_m": f"{alt[0]:g}-{alt[1]:g}",
                     "distance_m": f"{dist[0]:g}-{dist[1]:g}", "planned": len(a),
                     "too_far_straight": refused["target"], "no_pattern": refused["plan"],
                     "authority_0.4_0.6": float(np.mean(np.abs(a - 0.5) <= 0.1)),
                     "mean_time_s": float(np.mean(times)), "max_time_s": float(np.max(times))})
    return rows


if __name__ == "__main__":  # python tests/test_guidance_planner.py: the campaign table
    _model = build_model(load_vehicle("warg-2006"), "rigid6")
    _env = GlideEnvelope.from_polar(glide_polar(_model), turn_performance(_model))
    _rows = campaign(_env)
    print("| " + " | ".join(_rows[0]) + " |")
    print("|" + "---|" * len(_rows[0]))
    for _r in _rows:
        print("| " + " | ".join(f"{v:.2f}" if isinstance(v, float) else str(v)
                                for v in _r.values()) + " |")
