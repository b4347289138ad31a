"""Lookahead guidance (seed section 6.1, eqs. 6.2-6.4) with the wind triangle.

Closed loops use the point-mass glider of tests/guidance_helpers.py with the warg-2006 rigid6
straight-glide trim (``V_h = 9.29 m/s``, sink ``3.36 m/s``). Their tolerances are derived in the
test docstrings; the numbers they were set against are in docs/guidance.md.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from guidance_helpers import (
    PointMassGlider,
    circle_points,
    estimate_of,
    fly_lookahead,
    matched_path,
    offset_start,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.guidance.lookahead import (
    LookaheadCommand,
    LookaheadSettings,
    PathGeometry,
    lookahead_command,
    wrap_near,
)
from mpc_parafoil.guidance.path import PathDatabase

V = 9.0  # m/s, horizontal airspeed of the unit tests that need no trim
NORTH = PathDatabase(np.array([[0.0, 0.0, 300.0], [600.0, 0.0, 100.0]]))  # glide ratio 3
DOGLEG = [(0.0, 0.0), (250.0, 0.0), (400.0, 150.0), (400.0, 400.0)]
STRAIGHT = [(0.0, 0.0), (600.0, 0.0)]
CROSSWIND = np.array([0.0, -3.0, 0.0])  # 3 m/s blowing west: across a northbound track


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@pytest.fixture(scope="module")
def warg_trim() -> Any:
    return trim(build_model(load_vehicle("warg-2006"), "rigid6"), 0.0)


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(("kwargs", "match"), [
    ({"lookahead_altitude": 0.0}, r"lookahead_altitude: expected a finite value > 0"),
    ({"lookahead_altitude": -5.0}, r"lookahead_altitude: .*got -5"),
    ({"lookahead_altitude": math.nan}, r"lookahead_altitude: .*got nan"),
    ({"min_lookahead_distance": -1.0}, r"min_lookahead_distance: expected a finite value >= 0"),
    ({"min_lookahead_distance": math.inf}, r"min_lookahead_distance: .*got inf"),
    ({"locate_altitude_window": 0.0}, r"locate_altitude_window: expected a finite value > 0"),
    ({"lookahead_altitude": "10"}, r"lookahead_altitude: .*got '10'"),
    ({"lookahead_altitude": True}, r"lookahead_altitude: .*got True"),
], ids=["ka-zero", "ka-negative", "ka-nan", "min-negative", "min-inf", "window-zero",
        "ka-string", "ka-bool"])
def test_settings_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        LookaheadSettings(**kwargs)


def test_settings_defaults_and_dict() -> None:
    s = LookaheadSettings()
    assert s.to_dict() == {"lookahead_altitude": 10.0, "min_lookahead_distance": 20.0,
                           "locate_altitude_window": 25.0}
    with pytest.raises(AttributeError):
        s.lookahead_altitude = 5.0  # type: ignore[misc]


ON_PATH = np.array([100.0, 0.0, 300.0 - 100.0 / 3.0])
BAD_CALLS = [
    (dict(estimate=ON_PATH, horizontal_airspeed=None), r"horizontal_airspeed: expected .* > 0"),
    (dict(estimate=ON_PATH, horizontal_airspeed=0.0), r"horizontal_airspeed: .*got 0.0"),
    (dict(estimate=ON_PATH, horizontal_airspeed=-3.0), r"horizontal_airspeed: .*got -3.0"),
    (dict(estimate=ON_PATH, horizontal_airspeed=math.nan), r"horizontal_airspeed: .*got nan"),
    (dict(estimate=ON_PATH, horizontal_airspeed=True), r"horizontal_airspeed: .*got True"),
    (dict(estimate=[np.nan, 0.0, 200.0], horizontal_airspeed=V),
     r"estimate: expected finite values, got \[nan\] in pN"),
    (dict(estimate=np.r_[np.zeros(5), np.nan, np.zeros(6)], horizontal_airspeed=V),
     r"estimate: expected finite values, .* in psi"),
    (dict(estimate=np.zeros(4), horizontal_airspeed=V), r"estimate: expected .* got 4 values"),
    (dict(estimate="here", horizontal_airspeed=V), r"estimate: expected an Estimate"),
    (dict(estimate=ON_PATH, wind=[1.0, np.nan], horizontal_airspeed=V),
     r"wind: expected 2 or 3 finite values"),
    (dict(estimate=ON_PATH, wind=[1.0], horizontal_airspeed=V),
     r"wind: expected 2 or 3 finite values"),
    (dict(estimate=ON_PATH, settings={"lookahead_altitude": 5.0}, horizontal_airspeed=V),
     r"settings: expected LookaheadSettings, got dict"),
    (dict(estimate=ON_PATH, wind=[0.0, 9.5, 0.0], horizontal_airspeed=V),
     r"lookahead command: the estimated wind .* is stronger than the horizontal airspeed "
     r"9.00 m/s allows .*cross-track wind"),
    (dict(estimate=ON_PATH, wind=[-9.5, 0.0, 0.0], horizontal_airspeed=V),
     r"lookahead command: the estimated wind .*9.50 m/s.* positive ground speed"),
]


@pytest.mark.parametrize(("kwargs", "match"), BAD_CALLS,
                         ids=["airspeed-none", "airspeed-zero", "airspeed-negative",
                              "airspeed-nan", "airspeed-bool", "position-nan", "state-psi-nan",
                              "bad-size",
                              "not-numeric", "wind-nan", "wind-size", "settings-type",
                              "crosswind-too-strong", "headwind-too-strong"])
def test_lookahead_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        lookahead_command(NORTH, **kwargs)


def test_estimate_time_must_be_finite() -> None:
    est = estimate_of(math.nan, np.r_[ON_PATH, 0.0], np.zeros(3))
    with pytest.raises(GuidanceError, match=r"estimate.t: expected a finite time"):
        lookahead_command(NORTH, est, horizontal_airspeed=V)


# ---------------------------------------------------------------------- the seed's equations
def test_on_schedule_the_aim_point_is_gamma_h_minus_ka() -> None:
    """On the path at its altitude: aim at Gamma(h - k a), k a G ahead; eq. 6.4 gives G."""
    cmd = lookahead_command(NORTH, ON_PATH, None, LookaheadSettings(lookahead_altitude=15.0), V)
    np.testing.assert_allclose(cmd.aim_point, NORTH.point_at(ON_PATH[2] - 15.0), atol=1e-12,
                               err_msg="aim point")
    assert cmd.aim_distance == pytest.approx(15.0 * 3.0, rel=1e-12)
    assert cmd.glide_ratio == pytest.approx(3.0, rel=1e-12)
    assert cmd.track == pytest.approx(0.0, abs=1e-12)
    assert cmd.cross_track == pytest.approx(0.0, abs=1e-12)
    assert cmd.altitude_error == pytest.approx(0.0, abs=1e-12)
    assert cmd.along == pytest.approx(100.0, rel=1e-12)
    assert cmd.ground_speed == pytest.approx(V, rel=1e-12)


@pytest.mark.parametrize(("position", "aim_u"), [
    ((100.0, 30.0, 250.0), 240.0),
    ((100.0, -30.0, 250.0), 240.0),
    ((60.0, 5.0, 280.0), 270.0),
], ids=["right-of-path", "left-of-path", "slightly-low"])
def test_track_and_glide_ratio_are_eqs_6_3_and_6_4(position: tuple[float, float, float],
                                                    aim_u: float) -> None:
    p = np.array(position)
    cmd = lookahead_command(NORTH, p, None, None, V)
    aim = NORTH.point_at(aim_u)
    np.testing.assert_allclose(cmd.aim_point, aim, atol=1e-12)
    d_n, d_e = aim[0] - p[0], aim[1] - p[1]
    assert wrap(cmd.track - math.atan2(d_e, d_n)) == pytest.approx(0.0, abs=1e-12)
    assert cmd.glide_ratio == pytest.approx(math.hypot(d_n, d_e) / (p[2] - aim[2]), rel=1e-12)
    assert math.copysign(1.0, cmd.cross_track) == math.copysign(1.0, p[1])


def test_aim_point_stays_ahead_when_the_vehicle_is_high() -> None:
    """20 m high, Gamma(h - 10 m) lies 30 m behind: the seed would turn round; we aim 20 m on."""
    p = np.array([150.0, 0.0, 300.0 - 150.0 / 3.0 + 20.0])
    cmd = lookahead_command(NORTH, p, None, None, V)
    assert NORTH.point_at(p[2] - 10.0)[0] < p[0]  # the seed's aim point is behind
    assert cmd.aim_along == pytest.approx(150.0 + 20.0, rel=1e-12)
    assert cmd.track == pytest.approx(0.0, abs=1e-12)
    assert cmd.altitude_error == pytest.approx(20.0, rel=1e-12)
    assert cmd.glide_ratio == pytest.approx(20.0 / (20.0 + 20.0 / 3.0), rel=1e-12)


def test_past_the_end_it_aims_back_at_the_end() -> None:
    cmd = lookahead_command(NORTH, np.array([650.0, 10.0, 95.0]), None, None, V)
    np.testing.assert_allclose(cmd.aim_point, NORTH.waypoints[-1], atol=1e-12)
    assert wrap(cmd.track - math.atan2(-10.0, -50.0)) == pytest.approx(0.0, abs=1e-12)
    assert cmd.glide_ratio == math.inf
    assert cmd.to_dict()["glide_ratio"] is None


# ---------------------------------------------------------------------- wind triangle
@pytest.mark.parametrize("wind", [
    (0.0, -3.0), (0.0, 3.0), (-4.0, 0.0), (4.0, 0.0), (-3.0, 5.0), (6.0, -6.0), (0.0, 8.9),
], ids=["from-east", "from-west", "headwind", "tailwind", "quartering-head",
        "quartering-tail", "crosswind-near-airspeed"])
@pytest.mark.parametrize("psi0", [0.0, 40 * math.pi + 0.3, -17 * math.pi],
                         ids=["psi0", "psi20turns", "psi-8.5turns"])
def test_crab_heads_into_the_wind_and_holds_the_track(wind: tuple[float, float],
                                                      psi0: float) -> None:
    w = np.array([*wind, 0.0])
    x = np.zeros(12)
    x[0:3] = ON_PATH
    x[5] = psi0
    cmd = lookahead_command(NORTH, x, w, None, V)
    assert cmd.track == pytest.approx(cmd.heading - cmd.crab_angle, abs=1e-12)
    assert wrap(cmd.track) == pytest.approx(0.0, abs=1e-12)  # the path's track, north
    ground = V * np.array([math.cos(cmd.heading), math.sin(cmd.heading)]) + w[:2]
    np.testing.assert_allclose(ground, cmd.ground_speed * np.array([1.0, 0.0]), atol=1e-12,
                               err_msg="ground velocity along the desired track")
    # into the wind: a wind blowing to the right of the northbound track (east, w_E > 0) needs
    # a heading left of it (negative crab), and the reverse
    assert cmd.crab_angle == pytest.approx(-math.asin(w[1] / V), abs=1e-12)
    if w[1] != 0.0:
        assert cmd.crab_angle * w[1] < 0.0
    assert abs(cmd.heading - psi0) < math.pi


def test_wind_defaults_to_the_estimate() -> None:
    w = np.array([1.0, -2.0, 0.0])
    est = estimate_of(3.5, np.r_[ON_PATH, 0.0], w)
    a = lookahead_command(NORTH, est, None, None, V)
    b = lookahead_command(NORTH, est, w, None, V)
    c = lookahead_command(NORTH, est, np.zeros(3), None, V)
    assert a.to_dict() == b.to_dict()
    assert a.t == 3.5
    assert a.crab_angle != c.crab_angle


# ---------------------------------------------------------------------- continuity
@pytest.mark.parametrize("turns", [-7, -1, 0, 1, 3, 50], ids=lambda k: f"{k}turns")
def test_heading_command_is_unwrapped_near_the_current_heading(turns: int) -> None:
    """Any number of whole turns in psi: the command differs from psi by less than pi and by
    the same angle."""
    x = np.zeros(12)
    x[0:3] = (100.0, 30.0, 250.0)
    ref = lookahead_command(NORTH, x, CROSSWIND, None, V)
    x[5] = 2 * math.pi * turns + 0.1
    cmd = lookahead_command(NORTH, x, CROSSWIND, None, V)
    assert abs(cmd.heading - x[5]) < math.pi
    assert cmd.heading - x[5] == pytest.approx(ref.heading - 0.1, abs=1e-9)


def test_position_only_gives_a_wrapped_heading() -> None:
    cmd = lookahead_command(NORTH, np.array([100.0, 30.0, 250.0]), None, None, V)
    assert -math.pi <= cmd.heading < math.pi
    assert cmd.t == 0.0


def test_no_2pi_jump_round_a_full_circle(warg_trim: Any) -> None:
    """Follow the commands once round a circle (R = 100 m) in a crosswind, starting with psi
    many turns from zero: the commands are continuous (no step over 0.3 rad in 0.1 s; the
    fastest legitimate change, turning 36 deg onto the path from 20 m off, is 0.15 rad) and
    the heading turns through 2 pi."""
    glider = PointMassGlider.from_trim(warg_trim, 0.0)
    path = matched_path(circle_points(100.0), 300.0, glider, CROSSWIND, margin=0.05)
    start = offset_start(path, 20.0, heading=12 * math.pi)
    flight = fly_lookahead(glider, path, start, CROSSWIND)
    geo = PathGeometry(path)
    along = np.array([geo.locate_by_altitude(s[:3], 25.0).along for s in flight.states])
    before_end = along < geo.length - 30.0
    steps = np.abs(np.diff(flight.commands[before_end]))
    assert steps.max() < 0.3, f"largest command step {steps.max():.3f} rad"
    assert abs(flight.commands[0] - 12 * math.pi) < math.pi
    # once converged (t > 30 s) the command turns with the circle's tangent plus the change of
    # the crab angle (the aim point's lead over the tangent is the same at both ends)
    i, j = np.flatnonzero(before_end & (flight.t > 30.0))[[0, -1]]

    def crab(k: int) -> float:
        chi = geo.track_at_along(along[k])
        return wind_triangle(chi, CROSSWIND, glider.horizontal_airspeed)[0] - chi

    expected = 2 * math.pi * (along[j] - along[i]) / geo.length + crab(j) - crab(i)
    turned = flight.commands[j] - flight.commands[i]
    assert turned == pytest.approx(expected, abs=0.1)
    assert turned > 1.2 * math.pi  # most of a turn after 30 s, and no 2 pi step in it


def test_spiral_is_located_on_the_right_turn() -> None:
    """Three turns of a descending helix over one circle: the vehicle on the middle turn is
    located there, not on the first turn right above it."""
    ne = circle_points(80.0, n=36, turns=3.0)
    u = 400.0 - np.arange(ne.shape[0]) * (2 * math.pi * 80.0 / 36) / 2.5
    path = PathDatabase(np.column_stack([ne, u]))
    geo = PathGeometry(path)
    k = 36 + 9  # a quarter into the second turn
    p = path.waypoints[k].copy()
    cmd = lookahead_command(path, p, None, None, V)
    assert cmd.along == pytest.approx(geo.cumulative[k], abs=1e-9)
    assert cmd.altitude_error == pytest.approx(0.0, abs=1e-9)
    assert path.locate(p).along < geo.length / 3.0  # the plain closest point: first turn


# ---------------------------------------------------------------------- geometry helpers
def test_path_geometry_round_trips() -> None:
    path = matched_path(DOGLEG, 300.0, PointMassGlider(V, 3.0), CROSSWIND)
    geo = PathGeometry(path)
    for h in np.linspace(path.bottom, path.top, 17):
        s = geo.along_at_altitude(float(h))
        np.testing.assert_allclose(geo.point_at_along(s), path.point_at(float(h)), atol=1e-9)
    assert geo.point_at_along(-5.0).tolist() == path.waypoints[0].tolist()
    assert geo.point_at_along(1e6).tolist() == path.waypoints[-1].tolist()
    assert geo.track_at_along(geo.cumulative[1]) == pytest.approx(path.segment_tracks()[1])
    with pytest.raises(GuidanceError, match="path: expected a PathDatabase"):
        PathGeometry(path.waypoints)  # type: ignore[arg-type]


def test_vertical_segment_is_passed_over() -> None:
    path = PathDatabase(np.array([[0.0, 0.0, 300.0], [90.0, 0.0, 270.0], [90.0, 0.0, 200.0],
                                  [90.0, 60.0, 180.0]]))
    geo = PathGeometry(path)
    np.testing.assert_allclose(geo.point_at_along(90.0), [90.0, 0.0, 200.0])
    assert geo.track_at_along(90.0) == pytest.approx(math.pi / 2)
    assert geo.lookahead_distance(10.0, LookaheadSettings()) == pytest.approx(30.0)
    assert wrap_near(7.0, None) == pytest.approx(7.0 - 2 * math.pi)


def test_command_to_dict_is_json() -> None:
    cmd = lookahead_command(NORTH, estimate_of(1.0, np.r_[ON_PATH, 0.2], CROSSWIND), None,
                            None, V)
    d = json.loads(json.dumps(cmd.to_dict(), allow_nan=False))
    assert set(d) == set(LookaheadCommand.__dataclass_fields__)
    assert d["segment"] == 0 and len(d["aim_point"]) == 3


# ---------------------------------------------------------------------- closed loop
CASES = [(name, pts, wname, w, off)
         for name, pts in (("straight", STRAIGHT), ("dogleg", DOGLEG))
         for wname, w in (("calm", np.zeros(3)), ("crosswind", CROSSWIND))
         for off in (20.0, -20.0)
         if not (wname == "calm" and off < 0)]  # calm air is symmetric


@pytest.mark.parametrize("lag", [0.0, 1.0], ids=["exact-heading", "lag-1s"])
@pytest.mark.parametrize(("name", "pts", "wname", "wind", "offset"), CASES,
                         ids=[f"{c[0]}-{c[2]}-{c[4]:+.0f}m" for c in CASES])
def test_glider_converges_and_reaches_the_end(warg_trim: Any, lag: float, name: str,
                                             pts: list[tuple[float, float]], wname: str,
                                             wind: np.ndarray, offset: float) -> None:
    """Start 20 m to the side of a path whose glide ratio is 5 % below the glider's (feasible,
    with range to spare for the convergence, which costs up to 11 m of along-track distance
    against a 3 m/s crosswind).

    * Converged: after 30 s and until the last 40 m of path, ``|cross| < 0.05 m`` on the
      straight path; on the dogleg the seed's pursuit cuts its two 45 deg corners by up to
      ``(L / 2) sin(22.5 deg) = 5.3 m`` for ``L = 27.6 m``, allowed 1.5 times that with the lag.
    * The end: the glider passes within 1 m of the last waypoint. Arriving high it turns back
      to it and loiters, so at the last altitude it is within 2 m of it when the heading follows
      exactly (the loiter is a back-and-forth of one 0.1 s step), and within
      ``(V_h + |w|) tau + 1 m`` (10.3 m in calm air, 13.3 m in the crosswind) with the 1 s lag:
      a lagged reversal turns a loop about ``V_h tau`` across, and drifts with the wind.
    """
    glider = PointMassGlider.from_trim(warg_trim, lag)
    path = matched_path(pts, 300.0, glider, wind, margin=0.05)
    flight = fly_lookahead(glider, path, offset_start(path, offset), wind)
    geo = PathGeometry(path)
    along = np.array([geo.locate_by_altitude(s[:3], 25.0).along for s in flight.states])
    window = (flight.t > 30.0) & (along < geo.length - 40.0)
    worst = float(np.abs(flight.cross_track[window]).max())
    bound = 0.05 if name == "straight" else 1.5 * 13.8 * math.sin(math.radians(22.5))
    assert worst < bound, f"cross-track {worst:.2f} m after convergence"
    assert flight.end_pass(path) < 1.0
    tol = 2.0 if lag == 0.0 else (glider.horizontal_airspeed + np.hypot(*wind[:2])) * lag + 1.0
    assert flight.end_miss < tol, f"{flight.end_miss:.2f} m from the end at its altitude"


# ---------------------------------------------------------------------- property
@settings(max_examples=150, deadline=None)
@given(
    start=st.tuples(st.floats(-2000, 2000), st.floats(-2000, 2000)),
    track=st.floats(-math.pi, math.pi),
    length=st.floats(50.0, 3000.0),
    glide=st.floats(0.8, 6.0),
    fraction=st.floats(0.0, 0.9),
    airspeed=st.floats(4.0, 20.0),
    wind_ratio=st.floats(0.0, 0.95),
    wind_dir=st.floats(-math.pi, math.pi),
    psi0=st.floats(-60.0, 60.0),
)
def test_on_a_straight_path_the_commanded_track_is_the_path_track(
        start: tuple[float, float], track: float, length: float, glide: float,
        fraction: float, airspeed: float, wind_ratio: float, wind_dir: float,
        psi0: float) -> None:
    a = np.array([*start, 1000.0])
    b = a + np.array([length * math.cos(track), length * math.sin(track), -length / glide])
    path = PathDatabase(np.array([a, b]))
    wind = wind_ratio * airspeed * np.array([math.cos(wind_dir), math.sin(wind_dir), 0.0])
    x = np.zeros(12)
    x[0:3] = a + fraction * (b - a)
    x[5] = psi0
    cmd = lookahead_command(path, x, wind, None, airspeed)
    assert abs(wrap(cmd.track - track)) < 1e-9
    assert abs(cmd.cross_track) < 1e-6
    assert abs(cmd.heading - psi0) <= math.pi + 1e-12  # unwrapped next to psi0 (pi: either side)
    ground = airspeed * np.array([math.cos(cmd.heading), math.sin(cmd.heading)]) + wind[:2]
    np.testing.assert_allclose(ground, cmd.ground_speed * np.array([math.cos(track),
                                                                    math.sin(track)]),
                               atol=1e-9 * airspeed)
