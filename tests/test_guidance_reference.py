"""Heading and position references over a prediction horizon; pursuit vs Lagrange.

The comparison of the two heading methods runs the scenarios of
``tests/guidance_helpers.py:scenarios`` (printed by ``python tests/guidance_helpers.py``, quoted
in docs/guidance.md) and checks the properties on which the default rests.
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
    compare_methods,
    estimate_of,
    fly_reference,
    matched_path,
    offset_start,
    warg_max_turn_rate,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.guidance.lookahead import LookaheadSettings, PathGeometry
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.reference import (
    METHODS,
    HeadingReference,
    PositionReference,
    heading_reference,
    position_reference,
)

V = 9.0  # m/s
SINK = 3.0  # m/s
NORTH = PathDatabase(np.array([[0.0, 0.0, 300.0], [600.0, 0.0, 100.0]]))  # glide ratio 3
DOGLEG = [(0.0, 0.0), (250.0, 0.0), (400.0, 150.0), (400.0, 400.0)]
STRAIGHT = [(0.0, 0.0), (600.0, 0.0)]
CROSSWIND = np.array([0.0, -3.0, 0.0])
ON_PATH = np.array([100.0, 0.0, 300.0 - 100.0 / 3.0])
RIGHT_15 = np.array([0.0, 15.0, 0.0])  # m east: right of the northbound path
RIGHT_30 = 2.0 * RIGHT_15


def wrap(a: Any) -> Any:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def state(position: Any, psi: float) -> np.ndarray:
    x = np.zeros(12)
    x[0:3] = position
    x[5] = psi
    return x


@pytest.fixture(scope="module")
def warg_trim() -> Any:
    return trim(build_model(load_vehicle("warg-2006"), "rigid6"), 0.0)


# ---------------------------------------------------------------------- validation
HEADING_BAD = [
    (dict(n=0), r"n: expected an integer number of steps >= 1, got 0"),
    (dict(n=-3), r"n: expected .* got -3"),
    (dict(n=2.5), r"n: expected an integer .* got 2.5"),
    (dict(n=True), r"n: expected an integer .* got True"),
    (dict(dt=0.0), r"dt: expected a finite step > 0 s, got 0.0"),
    (dict(dt=-1.0), r"dt: expected .* got -1.0"),
    (dict(dt=math.nan), r"dt: expected .* got nan"),
    (dict(horizontal_airspeed=0.0), r"horizontal_airspeed: expected a finite value > 0 m/s"),
    (dict(horizontal_airspeed=-2.0), r"horizontal_airspeed: .*got -2.0"),
    (dict(estimate=state([np.nan, 0.0, 250.0], 0.0)), r"estimate: expected finite .* in pN"),
    (dict(estimate=state(ON_PATH, math.inf)), r"estimate: expected finite .* in psi"),
    (dict(wind=[np.nan, 0.0, 0.0]), r"wind: expected 2 or 3 finite values"),
    (dict(method="spline"), r"method: expected one of \('pursuit', 'lagrange'\), got 'spline'"),
    (dict(method="lagrange", lagrange_points=0), r"lagrange_points: expected an integer >= 1"),
    (dict(method="lagrange", max_turn_rate=0.3), r"max_turn_rate: expected None with "
                                                 r"method='lagrange'"),
    (dict(max_turn_rate=0.0), r"max_turn_rate: expected a finite value > 0 rad/s"),
    (dict(settings=3), r"settings: expected LookaheadSettings, got int"),
    (dict(wind=[0.0, 9.5, 0.0]), r"heading reference \(pursuit\): the estimated wind .* "
                                 r"stronger than the horizontal airspeed"),
]


@pytest.mark.parametrize(("change", "match"), HEADING_BAD,
                         ids=["n-zero", "n-negative", "n-float", "n-bool", "dt-zero",
                              "dt-negative", "dt-nan", "airspeed-zero", "airspeed-negative",
                              "estimate-nan", "psi-inf", "wind-nan", "unknown-method",
                              "lagrange-points", "rate-with-lagrange", "rate-zero",
                              "settings-type", "wind-too-strong"])
def test_heading_reference_validation(change: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = dict(path=NORTH, estimate=state(ON_PATH, 0.0), wind=None,
                                horizontal_airspeed=V, dt=1.0, n=10)
    args.update(change)
    with pytest.raises(GuidanceError, match=match):
        heading_reference(**args)


POSITION_BAD = [
    (dict(n=0), r"n: expected an integer number of steps >= 1"),
    (dict(dt=0.0), r"dt: expected a finite step > 0 s"),
    (dict(horizontal_airspeed=0.0), r"horizontal_airspeed: expected a finite value > 0"),
    (dict(sink_rate=0.0), r"sink_rate: expected a finite value > 0 m/s \(positive down\), "
                          r"got 0.0"),
    (dict(sink_rate=-3.0), r"sink_rate: .*got -3.0"),
    (dict(sink_rate=math.nan), r"sink_rate: .*got nan"),
    (dict(estimate=[0.0, np.nan, 200.0]), r"estimate: expected finite .* in pE"),
    (dict(wind=[-9.5, 0.0]), r"position reference: the estimated wind .* stronger"),
]


@pytest.mark.parametrize(("change", "match"), POSITION_BAD,
                         ids=["n-zero", "dt-zero", "airspeed-zero", "sink-zero",
                              "sink-negative", "sink-nan", "estimate-nan", "headwind"])
def test_position_reference_validation(change: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = dict(path=NORTH, estimate=ON_PATH, wind=None,
                                horizontal_airspeed=V, sink_rate=SINK, dt=1.0, n=10)
    args.update(change)
    with pytest.raises(GuidanceError, match=match):
        position_reference(**args)


# ---------------------------------------------------------------------- shapes and times
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("dt", "n"), [(1.0, 10), (0.25, 1), (0.5, 37)],
                         ids=["1s-x10", "0.25s-x1", "0.5s-x37"])
def test_shapes_and_times(method: str, dt: float, n: int) -> None:
    est = estimate_of(12.5, np.r_[ON_PATH + RIGHT_15, 0.3], CROSSWIND)
    ref = heading_reference(NORTH, est, None, V, dt, n, method=method)  # type: ignore[arg-type]
    np.testing.assert_allclose(ref.times, 12.5 + dt * np.arange(1, n + 1), rtol=1e-15)
    for name in ("heading", "track", "ground_speed", "along", "cross_track"):
        assert getattr(ref, name).shape == (n,), name
    assert ref.positions.shape == (n, 2)
    assert ref.method == method and ref.t0 == 12.5 and ref.heading0 == 0.3
    pos = position_reference(NORTH, est, None, V, SINK, dt, n)
    np.testing.assert_allclose(pos.times, ref.times, rtol=1e-15)
    assert pos.positions.shape == (n, 3)
    for name in ("along", "altitude", "track", "ground_speed", "predicted_altitude",
                 "altitude_error"):
        assert getattr(pos, name).shape == (n,), name
    with pytest.raises(ValueError, match="read-only"):
        ref.heading[0] = 1.0


def test_results_to_dict_are_json() -> None:
    est = estimate_of(0.0, np.r_[ON_PATH, 0.0], CROSSWIND)
    h = heading_reference(NORTH, est, None, V, 1.0, 4).to_dict()
    p = position_reference(NORTH, est, None, V, SINK, 1.0, 4).to_dict()
    assert set(h) == set(HeadingReference.__dataclass_fields__)
    assert set(p) == set(PositionReference.__dataclass_fields__)
    json.dumps(h, allow_nan=False)
    json.dumps(p, allow_nan=False)
    # no heading known (a position): heading0 is NaN in the object, None in JSON
    assert heading_reference(NORTH, ON_PATH, None, V, 1.0, 2).to_dict()["heading0"] is None


# ---------------------------------------------------------------------- exactness on a line
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("wind", [(0.0, 0.0, 0.0), (0.0, -3.0, 0.0), (2.0, 4.0, 0.0),
                                  (-5.0, 1.0, 0.0)],
                         ids=["calm", "crosswind", "quartering-tail", "headwind"])
def test_both_methods_track_a_straight_line_exactly_when_on_it(method: str,
                                                               wind: tuple[float, ...]) -> None:
    w = np.array(wind)
    psi, vg = wind_triangle(0.0, w, V)
    ref = heading_reference(NORTH, state(ON_PATH, psi + 6 * math.pi), w, V, 1.0, 10,
                            method=method)  # type: ignore[arg-type]
    np.testing.assert_allclose(ref.heading, psi + 6 * math.pi, atol=1e-9, err_msg="heading")
    np.testing.assert_allclose(ref.track, 6 * math.pi, atol=1e-9, err_msg="track")
    np.testing.assert_allclose(ref.cross_track, 0.0, atol=1e-9, err_msg="cross-track")
    np.testing.assert_allclose(ref.positions[:, 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(ref.along, 100.0 + vg * np.arange(1, 11), rtol=1e-9,
                               err_msg="progress at the wind-triangle ground speed")
    np.testing.assert_allclose(ref.ground_speed, vg, rtol=1e-12)


# ---------------------------------------------------------------------- continuity
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("turns", [-9, 0, 4, 100], ids=lambda k: f"{k}turns")
def test_heading_reference_is_continuous_with_the_current_heading(method: str,
                                                                  turns: int) -> None:
    """Round a circle (right turns) the reference starts within pi of psi, whatever its
    number of turns, increases (turning right) and never steps by more than the 36 deg a
    20 m offset asks for plus the circle's own 5.4 deg/s at 1 s."""
    path = matched_path(circle_points(100.0), 300.0, PointMassGlider(V, SINK), CROSSWIND)
    start = offset_start(path, 20.0)
    for frac in (0.0, 0.3, 0.7):
        s = frac * PathGeometry(path).length
        p = PathGeometry(path).point_at_along(s)
        psi0 = 2 * math.pi * turns + PathGeometry(path).track_at_along(s)
        x = state(p if frac else start[:3], psi0)
        ref = heading_reference(path, x, CROSSWIND, V, 1.0, 10,
                                method=method)  # type: ignore[arg-type]
        steps = np.diff(np.r_[psi0, ref.heading])
        assert abs(steps[0]) < math.pi
        assert np.all(np.abs(steps) < math.radians(36.0 + 5.4 + 15.0)), np.degrees(steps)
        if frac:
            assert np.all(steps[1:] > 0.0), f"turning right at {frac}: {np.degrees(steps)}"


def test_rate_limited_pursuit_is_flyable() -> None:
    rate = math.radians(10.0)
    x = state(ON_PATH + RIGHT_30, 0.5)
    ref = heading_reference(NORTH, x, CROSSWIND, V, 1.0, 15, max_turn_rate=rate)
    steps = np.diff(np.r_[0.5, ref.heading])
    assert np.all(np.abs(steps) <= rate + 1e-12)
    free = heading_reference(NORTH, x, CROSSWIND, V, 1.0, 15)
    assert np.abs(np.diff(np.r_[0.5, free.heading])).max() > rate
    # with a position only the limited roll-out starts at the line of sight
    pos_only = heading_reference(NORTH, x[:3], CROSSWIND, V, 1.0, 3, max_turn_rate=rate)
    assert math.isnan(pos_only.heading0)


def test_pursuit_reference_converges_without_overshoot() -> None:
    """From 30 m off, the line-of-sight roll-out decays like exp(-s / L), L = 30 m here
    (k a G = 10 m x 3), never crossing the path."""
    ref = heading_reference(NORTH, state(ON_PATH + RIGHT_30, 0.0), None, V, 1.0, 10)
    assert np.all(np.diff(ref.cross_track) < 0.0) and np.all(ref.cross_track > 0.0)
    travelled = ref.along - 100.0
    np.testing.assert_allclose(ref.cross_track, 30.0 * np.exp(-travelled / 30.0), rtol=0.05)


def test_lagrange_reference_rejoins_the_path_at_its_nodes() -> None:
    """The polynomial passes through path points L, 2L, 3L ahead (L = 30 m): after the last
    one the reference is on the path."""
    ref = heading_reference(NORTH, state(ON_PATH + RIGHT_30, 0.0), None, V, 1.0, 12,
                            method="lagrange")
    on = ref.along > 100.0 + 3 * 30.0 + 1e-6
    assert on.any()
    np.testing.assert_allclose(ref.cross_track[on], 0.0, atol=1e-9)


def test_past_the_end_both_aim_back_at_it() -> None:
    x = state([650.0, 10.0, 95.0], 0.0)
    for method in METHODS:
        ref = heading_reference(NORTH, x, None, V, 0.1, 1, method=method)  # type: ignore[arg-type]
        assert abs(wrap(ref.track[0] - math.atan2(-10.0, -50.0))) < 0.05, method


def test_past_the_end_pursuit_can_fly_on_along_the_final_line() -> None:
    x = state([650.0, 10.0, 95.0], 0.0)
    ref = heading_reference(NORTH, x, None, V, 0.5, 20, beyond_end="extend")
    dist = PathGeometry(NORTH).lookahead_distance(NORTH.length(), LookaheadSettings())
    # the line-of-sight law on the extended final line: 10 m right of it, steer left by
    # atan(10 / L), and keep going north while the cross-track error decays
    assert abs(wrap(ref.track[0] + math.atan2(10.0, dist))) < 0.05
    assert np.all(np.cos(ref.track) > 0.5), "turned back"
    assert np.all(np.diff(np.abs(ref.positions[:, 1])) < 0.0), "cross-track error must decay"
    assert np.all(ref.along > NORTH.length())
    with pytest.raises(GuidanceError, match="extension applies to method='pursuit'"):
        heading_reference(NORTH, x, None, V, 0.5, 2, method="lagrange", beyond_end="extend")
    with pytest.raises(GuidanceError, match="beyond_end: expected 'hold' or 'extend'"):
        heading_reference(NORTH, x, None, V, 0.5, 2, beyond_end="back")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- position reference
def test_position_reference_follows_the_path_at_the_ground_speed() -> None:
    """Across the dogleg's joints the along-track step is V_g of each segment, exactly."""
    glider = PointMassGlider(V, SINK)
    path = matched_path(DOGLEG, 300.0, glider, CROSSWIND)
    geo = PathGeometry(path)
    start = geo.point_at_along(240.0)
    x = state(start + np.array([0.0, 0.0, 4.0]), 0.0)  # 4 m high
    ref = position_reference(path, x, CROSSWIND, V, SINK, 0.5, 12)
    s, expected = 240.0, []
    for _ in range(12):
        remaining = 0.5
        while remaining > 0:
            chi = geo.track_at_along(s)
            vg = wind_triangle(chi, CROSSWIND, V)[1]
            joint = geo.cumulative[np.searchsorted(geo.cumulative, s + 1e-9)]
            step = min(vg * remaining, joint - s)
            s += step
            remaining -= step / vg
        expected.append(s)
    np.testing.assert_allclose(ref.along, expected, rtol=1e-12)
    for k in range(12):
        np.testing.assert_allclose(ref.positions[k], geo.point_at_along(expected[k]),
                                   atol=1e-9)
    np.testing.assert_allclose(ref.altitude, ref.positions[:, 2])
    np.testing.assert_allclose(ref.predicted_altitude, x[2] - SINK * 0.5 * np.arange(1, 13))
    np.testing.assert_allclose(ref.altitude_error, ref.predicted_altitude - ref.altitude)
    # a path matched to the glider: the 4 m surplus is carried along unchanged
    np.testing.assert_allclose(ref.altitude_error, 4.0, atol=1e-9)


def test_position_reference_holds_the_end_and_unwraps_the_track() -> None:
    x = state([590.0, 0.0, 103.5], 20 * math.pi)
    ref = position_reference(NORTH, x, None, V, SINK, 1.0, 5)
    np.testing.assert_allclose(ref.positions[1:], np.tile(NORTH.waypoints[-1], (4, 1)))
    np.testing.assert_allclose(ref.track, 20 * math.pi, atol=1e-12)


def test_position_reference_uses_the_vertical_wind() -> None:
    w = np.array([0.0, 0.0, 1.0])  # rising air
    ref = position_reference(NORTH, ON_PATH, w, V, SINK, 1.0, 3)
    np.testing.assert_allclose(ref.predicted_altitude, ON_PATH[2] - 2.0 * np.arange(1, 4))


# ---------------------------------------------------------------------- closed loop
CASES = [(name, pts, wname, w, off)
         for name, pts in (("straight", STRAIGHT), ("dogleg", DOGLEG))
         for wname, w in (("calm", np.zeros(3)), ("crosswind", CROSSWIND))
         for off in (20.0, -20.0)
         if not (wname == "calm" and off < 0)]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("lag", [0.0, 1.0], ids=["exact-heading", "lag-1s"])
@pytest.mark.parametrize(("name", "pts", "wname", "wind", "offset"), CASES,
                         ids=[f"{c[0]}-{c[2]}-{c[4]:+.0f}m" for c in CASES])
def test_following_the_first_element_converges_and_reaches_the_end(
        warg_trim: Any, method: str, lag: float, name: str, pts: list[tuple[float, float]],
        wname: str, wind: np.ndarray, offset: float) -> None:
    """``psi_d[1]`` of a 10 s horizon, held for each second, from 20 m to the side of a path
    with 5 % range to spare.

    * Converged: after 30 s and until the last 40 m, ``|cross| < 0.05 m`` on the straight
      path, and below 5 m on the dogleg (its 45 deg corners are taken with the 1 s hold and
      lag: measured up to 3.9 m).
    * The end: the glider passes within 1.5 m of the last waypoint with the heading exact; with
      the 1 s lag within 5 m (the 1 s hold anticipates the turn-back at the end by up to
      ``V_g dt``).
    """
    glider = PointMassGlider.from_trim(warg_trim, lag)
    path = matched_path(pts, 300.0, glider, wind, margin=0.05)
    flight = fly_reference(glider, path, offset_start(path, offset), wind, method)
    geo = PathGeometry(path)
    along = np.array([geo.locate_by_altitude(s[:3], 25.0).along for s in flight.states])
    window = (flight.t > 30.0) & (along < geo.length - 40.0)
    worst = float(np.abs(flight.cross_track[window]).max())
    assert worst < (0.05 if name == "straight" else 5.0), f"cross-track {worst:.2f} m"
    assert flight.end_pass(path) < (1.5 if lag == 0.0 else 5.0)


# ---------------------------------------------------------------------- the comparison
@pytest.fixture(scope="module")
def comparison(warg_trim: Any) -> dict[tuple[str, str], dict[str, Any]]:
    rows = compare_methods(PointMassGlider.from_trim(warg_trim, 1.0), warg_max_turn_rate())
    return {(str(r["scenario"]), str(r["method"])): r for r in rows}


def test_comparison_pursuit_reference_is_smoother_and_flyable(
        comparison: dict[tuple[str, str], dict[str, Any]]) -> None:
    """Why pursuit is the default: its reference asks for at most 0.6 of the heading rate and
    heading acceleration of the Lagrange one, and the rate-limited roll-out never exceeds the
    vehicle's largest turn rate (22.5 deg/s, warg-2006 rigid6); the Lagrange reference asks for
    36-51 deg/s."""
    limit = math.degrees(warg_max_turn_rate())
    for scenario in {k[0] for k in comparison}:
        p, lg = comparison[(scenario, "pursuit")], comparison[(scenario, "lagrange")]
        limited = comparison[(scenario, "pursuit, rate-limited")]
        assert p["ref_max_rate_deg_s"] < 0.6 * lg["ref_max_rate_deg_s"], scenario
        assert p["ref_rms_acc_deg_s2"] < 0.6 * lg["ref_rms_acc_deg_s2"], scenario
        assert limited["ref_max_rate_deg_s"] <= limit + 1e-6, scenario
        assert lg["ref_max_rate_deg_s"] > 1.5 * limit, scenario


def test_comparison_pursuit_does_not_overshoot_a_line(
        comparison: dict[tuple[str, str], dict[str, Any]]) -> None:
    """Held ``psi_d[1]`` with the 1 s lag: pursuit crosses a straight path by < 0.2 m, the
    Lagrange reference (twice as stiff: initial slope e / 15 m against e / 27.6 m) by > 1 m."""
    for scenario in ("straight, calm", "straight, 3 m/s cross"):
        assert comparison[(scenario, "pursuit")]["hold_overshoot_m"] < 0.2
        assert comparison[(scenario, "lagrange")]["hold_overshoot_m"] > 1.0


def test_comparison_both_hold_every_path(
        comparison: dict[tuple[str, str], dict[str, Any]]) -> None:
    """After 30 s every variant keeps the straight paths to 1 cm and the circle and dogleg to
    2.5 m RMS. Where Lagrange is ahead: it captures the path in 3.5-4.5 s instead of 6-10 s,
    and with the hold follower it keeps the circle tighter (1.2 against 1.9 m RMS)."""
    for (scenario, _method), row in comparison.items():
        for follower in ("hold", "deadbeat"):
            rms = row[f"{follower}_rms_cross_after_30s_m"]
            assert rms < (0.01 if scenario.startswith("straight") else 2.5), (scenario, rms)
    for scenario in {k[0] for k in comparison}:
        lg, p = comparison[(scenario, "lagrange")], comparison[(scenario, "pursuit")]
        assert lg["hold_capture_1m_s"] < p["hold_capture_1m_s"], scenario


def test_comparison_rate_limited_pursuit_holds_the_circle_best(
        comparison: dict[tuple[str, str], dict[str, Any]]) -> None:
    """With a follower that reaches ``psi_d[1]`` at the next step (deadbeat on the 1 s lag),
    the rate-limited roll-out, which starts from the current heading, holds the circle to
    0.06 m RMS against 0.20 m (Lagrange) and 0.39 m (pursuit without the limit)."""
    circle = {m: comparison[("circle R=100 m, 3 m/s", m)]["deadbeat_rms_cross_after_30s_m"]
              for m in ("pursuit", "lagrange", "pursuit, rate-limited")}
    assert circle["pursuit, rate-limited"] < circle["lagrange"] < circle["pursuit"], circle


# ---------------------------------------------------------------------- property
@settings(max_examples=60, deadline=None)
@given(
    track=st.floats(-math.pi, math.pi),
    glide=st.floats(1.0, 5.0),
    airspeed=st.floats(5.0, 15.0),
    wind_ratio=st.floats(0.0, 0.9),
    wind_dir=st.floats(-math.pi, math.pi),
    psi_turns=st.integers(-20, 20),
    method=st.sampled_from(METHODS),
)
def test_on_a_straight_path_the_reference_is_the_crabbed_track(
        track: float, glide: float, airspeed: float, wind_ratio: float, wind_dir: float,
        psi_turns: int, method: str) -> None:
    length = 2000.0
    a = np.array([0.0, 0.0, 1000.0])
    b = a + np.array([length * math.cos(track), length * math.sin(track), -length / glide])
    path = PathDatabase(np.array([a, b]))
    wind = wind_ratio * airspeed * np.array([math.cos(wind_dir), math.sin(wind_dir), 0.0])
    psi, _vg = wind_triangle(track, wind, airspeed)
    x = state(a + 0.1 * (b - a), psi + 2 * math.pi * psi_turns)
    ref = heading_reference(path, x, wind, airspeed, 1.0, 5,
                            method=method)  # type: ignore[arg-type]
    np.testing.assert_allclose(ref.heading, x[5], atol=1e-8)
    assert np.all(np.abs(wrap(ref.track - track)) < 1e-8)


def test_position_reference_extends_past_the_end_on_the_final_track() -> None:
    x = state([590.0, 0.0, 103.5], 0.0)
    hold = position_reference(NORTH, x, None, V, SINK, 1.0, 5)
    ext = position_reference(NORTH, x, None, V, SINK, 1.0, 5, beyond_end="extend")
    end, prev = NORTH.waypoints[-1], NORTH.waypoints[-2]
    slope = (end[2] - prev[2]) / np.hypot(*(end[:2] - prev[:2]))
    # the same path points up to the end, then straight on at the ground speed, down the slope
    inside = hold.along < NORTH.length() - 1e-9
    np.testing.assert_allclose(ext.positions[inside], hold.positions[inside])
    steps = np.diff(ext.positions[1:], axis=0)
    np.testing.assert_allclose(steps[:, 0], V * 1.0, rtol=1e-9, err_msg="north speed")
    np.testing.assert_allclose(steps[:, 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(steps[:, 2], slope * V * 1.0, rtol=1e-9, err_msg="slope")
    # the step that crosses the end is flown at ground speed too: no gap, no halt
    total = hold.along[0] + V * 1.0 * np.arange(0, 5)
    np.testing.assert_allclose(ext.along, total, rtol=1e-9)


def test_position_reference_rejects_an_unknown_end_rule() -> None:
    with pytest.raises(GuidanceError, match="beyond_end: expected 'hold' or 'extend'"):
        position_reference(NORTH, ON_PATH, None, V, SINK, 1.0, 3, beyond_end="stop")  # type: ignore[arg-type]
