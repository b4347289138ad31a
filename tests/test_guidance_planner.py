"""The path planner (mpc_parafoil.guidance.planning), its turn budget and the re-planner.

The plans are made for the default vehicle's ``rigid6`` polar and steady turns; the tests assert
properties that follow from the planner's definition (air-relative turns at the budget's rate,
the whole path at one brake, exact arrival) and compare it with the independent point-mass
check, not numbers of the vehicle.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.analysis.polar import glide_polar, turn_performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.air_path import AirPath
from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
from mpc_parafoil.guidance.planner import (
    GroundTarget,
    Plan,
    PlannerSettings,
    Replanner,
    TurnBudget,
    WindowTarget,
    plan,
)
from mpc_parafoil.guidance.reachability import ReachabilityCheck
from mpc_parafoil.guidance.suggest import within_reach

Array = npt.NDArray[np.float64]
WINDOW = WindowTarget(centre=[0.0, 0.0, 10.0], normal_deg=180.0)  # the default drop's window
GROUND = GroundTarget(position=[0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def vehicle() -> dict[str, Any]:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    polar, turns = glide_polar(model), turn_performance(model)
    budget = TurnBudget.from_model(model)
    return {"model": model, "envelope": GlideEnvelope.from_polar(polar, turns),
            "budget": budget, "check": ReachabilityCheck(polar, turns, budget),
            "v": trim(model, 0.5).horizontal_speed}


def _wind(speed: float, from_deg: float) -> Array:
    a = math.radians(from_deg)
    return np.array([-speed * math.cos(a), -speed * math.sin(a), 0.0])


def _release(target: Any, height: float, distance: float, wind: Array, v: float
             ) -> tuple[Array, float]:
    """As the default drop: out along the normal (south), heading that flies north."""
    base = target.centre[2] if isinstance(target, WindowTarget) else 0.0
    heading, _ = wind_triangle(0.0, wind, v)
    return np.array([-distance, 0.0, base + height]), heading


CASES = [  # (target, height, distance, wind speed, from)
    ("window", 100.0, 200.0, 3.66, 270.0),  # the default drop's crosswind, higher and farther
    ("window", 150.0, 120.0, 0.0, 0.0),  # calm, much to burn
    ("window", 150.0, 120.0, 3.66, 0.0),  # headwind on final
    ("ground", 100.0, 200.0, 2.0, 90.0),
]


@pytest.fixture(scope="module")
def plans(vehicle: dict[str, Any]) -> list[tuple[Plan, Array, Array]]:
    out = []
    for kind, h, d, s, f in CASES:
        target = WINDOW if kind == "window" else GROUND
        w = _wind(s, f)
        p0, heading = _release(target, h, d, w, vehicle["v"])
        out.append((plan(p0, heading, target, vehicle["envelope"], w,
                         budget=vehicle["budget"]), p0, w))
    return out


def _air_segments(p: Plan) -> tuple[Array, Array, Array]:
    """Air velocity heading, air speed and duration of each segment."""
    wp = p.path.waypoints
    dt = -np.diff(wp[:, 2]) / p.sink_rate
    air = np.diff(wp[:, :2], axis=0) / dt[:, None] - p.wind[None, :2]
    return np.unwrap(np.arctan2(air[:, 1], air[:, 0])), np.hypot(*air.T), dt


# ---------------------------------------------------------------------------- the budget
def test_turn_budget(vehicle: dict[str, Any]) -> None:
    b: TurnBudget = vehicle["budget"]
    assert b.controller_rate == pytest.approx(b.fraction * b.steady(b.control_brake))
    for brake in np.linspace(0.0, 1.0, 11):
        assert b.plan_rate(brake) <= b.controller_rate / (1.0 + b.margin) + 1e-15
        assert b.plan_rate(brake) <= b.fraction * b.steady(brake) / (1.0 + b.margin) + 1e-15
        assert b.air_radius(7.0, brake) == pytest.approx(7.0 / b.plan_rate(brake))
    with pytest.raises(GuidanceError, match=r"TurnBudget.fraction: expected in \(0, 1\]"):
        TurnBudget(np.array([0.0]), np.array([0.3]), fraction=1.5)
    with pytest.raises(GuidanceError, match="increasing brakes"):
        TurnBudget(np.array([0.5, 0.0]), np.array([0.3, 0.3]))


# ---------------------------------------------------------------------------- plans
def test_plans_validate_and_arrive(vehicle: dict[str, Any], plans: list[Any]) -> None:
    for p, p0, w in plans:
        margin = 0.0 if p.last_resort else p.settings.margin
        p.path.validate(vehicle["envelope"], w, margin)
        np.testing.assert_allclose(p.path.waypoints[0], p0)
        aim = p.target.centre if isinstance(p.target, WindowTarget) else p.target.position
        assert np.min(np.linalg.norm(p.path.waypoints - aim, axis=1)) < 1e-9
        assert sum(leg.n_segments for leg in p.legs) == p.path.n_segments
        assert 0.0 <= p.brake <= p.settings.max_brake


def test_turns_are_circles_in_the_air_at_the_budget_rate(plans: list[Any]) -> None:
    """Every segment is flown at the planned airspeed (a chord of a 10 deg arc is
    ``sin(5 deg) / (5 deg)`` of the arc), and between consecutive segments the air heading
    turns by at most the planned rate over their mean duration: the heading is continuous and
    the turn rate is within the budget, whatever the wind does to the ground track."""
    chord = math.sin(math.radians(5.0)) / math.radians(5.0)
    for p, _, _ in plans:
        psi, speed, dt = _air_segments(p)
        assert np.all(speed <= p.airspeed * (1 + 1e-6))
        assert np.all(speed >= p.airspeed * chord * (1 - 1e-6))
        rate = np.abs(np.diff(psi)) / (0.5 * (dt[:-1] + dt[1:]))
        assert np.max(rate) <= p.turn_rate * (1 + 1e-6), p.pattern
        assert p.turn_rate <= p.budget.controller_rate
        assert np.max(rate) > 0.5 * p.turn_rate  # it does turn


def test_facade_clearance_and_window_crossing(plans: list[Any]) -> None:
    for p, _, _ in plans:
        if not isinstance(p.target, WindowTarget):
            continue
        before = p.path.waypoints[: p.legs[-1].first_segment + 1]
        assert np.min(p.target.outside_distance(before)) >= p.settings.facade_clearance
        cross = p.target.crossing(p.path.waypoints)
        assert cross is not None and cross.inside
        assert abs(cross.lateral) < 1e-6 and abs(cross.vertical) < 1e-6


def test_authority_along_the_path_and_json(plans: list[Any]) -> None:
    for p, _, _ in plans:
        doc = json.loads(json.dumps(p.to_dict()))
        auth = np.array(doc["brake_authority"], dtype=float)
        assert auth.shape == (p.path.n_segments,)
        assert np.all((auth >= -1e-9) & (auth <= 1 + 1e-9))
        lo, hi = doc["turns"]["ground_radius_min_m"], doc["turns"]["ground_radius_max_m"]
        assert lo <= doc["turns"]["air_radius_m"] <= hi
        assert doc["turns"]["turn_rate_deg_s"] <= doc["turns"]["budget"]["controller_rate_deg_s"]
        assert [seg["brake"] for seg in doc["segments"]] == [p.brake] * p.path.n_segments
        assert doc["totals"]["brakes"] == [p.brake]


# ---------------------------------------------------------------------------- coverage
COVERAGE = [  # (height, distance, wind, from) of the window target
    (100.0, 200.0, 3.66, 270.0), (150.0, 120.0, 0.0, 0.0),  # reachable
    (60.0, 200.0, 5.0, 0.0), (30.0, 200.0, 0.0, 0.0),  # out of reach (headwind, too low)
    (100.0, 120.0, 2.0, 150.0),  # reachable only with turns at the controllers' full rate
]


@pytest.mark.parametrize(("height", "distance", "speed", "frm"), COVERAGE)
def test_coverage_against_the_independent_check(vehicle: dict[str, Any], height: float,
                                                distance: float, speed: float,
                                                frm: float) -> None:
    """Planned exactly when the point-mass optimisation finds a trajectory; a refusal names
    a height change, which is the threshold of the planner's reach to 2 m."""
    w = _wind(speed, frm)
    p0, heading = _release(WINDOW, height, distance, w, vehicle["v"])
    flyable = vehicle["check"].check(p0, heading, WINDOW, w).flyable
    try:
        plan(p0, heading, WINDOW, vehicle["envelope"], w, budget=vehicle["budget"])
        planned = True
    except GuidanceError as exc:
        planned, msg = False, str(exc)
    assert planned == flyable
    if planned:
        return
    assert msg.startswith("target: expected it within reach") and "m higher" in msg
    up = float(msg.split("at least ")[1].split(" m higher")[0])
    s = PlannerSettings()

    def reach(dh: float) -> bool:
        return within_reach(p0 + np.array([0.0, 0.0, dh]), heading, WINDOW, vehicle["envelope"],
                            w, s, vehicle["budget"])

    assert reach(up) and not reach(up - 2.0)


def test_check_lands_a_ground_target_on_a_straight_final(vehicle: dict[str, Any]) -> None:
    """The check's trajectory to a ground point ends on the entry of a straight final of
    30 m on some track, at a height the polar glides 30 m from on that track (the steepest
    and flattest ground glide there, computed here from the polar's fits), with the heading
    that holds that track in the wind."""
    chk = vehicle["check"]
    for height, distance, speed, frm in ((60.0, 120.0, 0.0, 0.0), (100.0, 200.0, 3.66, 90.0)):
        w = _wind(speed, frm)
        p0, heading = _release(GROUND, height, distance, w, vehicle["v"])
        res = chk.check(p0, heading, GROUND, w)
        assert res.flyable
        n_f, e_f, u_f, psi_f = res.states[:, -1]
        assert math.hypot(n_f, e_f) == pytest.approx(chk.final_length, abs=1e-4)
        chi = math.atan2(-e_f, -n_f)  # the final's track, from its entry to the point
        b = np.linspace(0.0, chk.max_brake, 301)
        v, sink = np.polyval(chk._v, b), np.polyval(chk._s, b)
        w_n = -w[0] * math.sin(chi) + w[1] * math.cos(chi)
        w_t = w[0] * math.cos(chi) + w[1] * math.sin(chi)
        glide = (np.sqrt(v**2 - w_n**2) + w_t) / sink
        assert chk.final_length / glide.max() - 1e-4 <= u_f
        assert u_f <= chk.final_length / glide.min() + 1e-4
        i = int(np.argmin(np.abs(chk.final_length / glide - u_f)))
        crab = chi - math.asin(w_n / v[i])
        assert math.remainder(psi_f - crab, 2 * math.pi) == pytest.approx(0.0, abs=2e-2)


def _air_rates(p: Plan) -> tuple[Array, Array]:
    """Air heading of each segment and the heading rate between segments, from the waypoints
    alone: a segment flown at the planned airspeed ``V`` over the ground displacement ``d``
    in the wind ``w`` takes the ``dt`` with ``|d - w dt| = V dt`` (the altitudes, which carry
    the planner's sink model, are not used)."""
    d = np.diff(p.path.waypoints[:, :2], axis=0)
    w, v = p.wind[:2], p.airspeed
    a, b, c = v * v - w @ w, 2.0 * d @ w, -np.sum(d * d, axis=1)
    dt = (-b + np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    air = d / dt[:, None] - w
    psi = np.unwrap(np.arctan2(air[:, 1], air[:, 0]))
    return psi, np.abs(np.diff(psi)) / (0.5 * (dt[:-1] + dt[1:]))


def test_full_rate_fallback_plans_a_release_the_planned_rate_cannot_reach(
        vehicle: dict[str, Any]) -> None:
    """100 m up, 120 m out, 2 m/s tailwind-quartering from 150 deg: at the planned rate the
    turn back through the wind needs more path than the altitude gives at every brake (it was
    refused as out of reach, the point-mass check flies it); at the controllers' full rate
    it is planned, a flagged last resort whose air heading is continuous and turns no faster
    than that rate."""
    w = _wind(2.0, 150.0)
    p0, heading = _release(WINDOW, 100.0, 120.0, w, vehicle["v"])
    b: TurnBudget = vehicle["budget"]
    assert not within_reach(p0, heading, WINDOW, vehicle["envelope"], w, PlannerSettings(), b)
    p = plan(p0, heading, WINDOW, vehicle["envelope"], w, budget=b)
    assert p.last_resort
    p.path.validate(vehicle["envelope"], w, 0.0)
    psi, rate = _air_rates(p)
    assert np.max(np.abs(np.diff(psi))) <= math.radians(10.0) + 1e-6  # 10 deg per waypoint
    assert np.max(rate) <= b.controller_rate * (1 + 1e-6)
    assert np.max(rate) > b.plan_rate(p.brake)  # faster than the planned rate: the fallback
    assert np.all(np.diff(p.path.waypoints[:, 2]) < 0.0)


def _segment_kinematics(p: Plan, envelope: GlideEnvelope, brakes: Array
                        ) -> tuple[Array, Array, Array]:
    """From the waypoints and the polar alone: each segment flown at its stated brake takes
    ``dt = drop / s(b)``; its air velocity is ``d / dt - w``. Returns the air speed over
    ``V(b)``, the air heading and ``dt`` of each segment."""
    wp = p.path.waypoints
    v = np.interp(brakes, envelope.delta_s, envelope.horizontal_speed)
    sink = np.interp(brakes, envelope.delta_s, envelope.sink_rate)
    dt = -np.diff(wp[:, 2]) / sink
    air = np.diff(wp[:, :2], axis=0) / dt[:, None] - p.wind[None, :2]
    return np.hypot(*air.T) / v, np.unwrap(np.arctan2(air[:, 1], air[:, 0])), dt


@pytest.mark.parametrize("frm", [150.0, 210.0], ids=["from-150", "from-210"])
def test_two_brake_fallback_plans_what_one_brake_cannot(vehicle: dict[str, Any],
                                                        frm: float) -> None:
    """100 m up, 120 m out, 3.66 m/s quartering tailwind on final (from 150 and 210 deg): at
    every brake, even at the controllers' full rate, the shortest path is longer than the air
    path the altitude gives (refused before; the point-mass check flies it with the brake
    varying along the path). With the last turn at a second brake it is planned, a last resort.
    Checked from the waypoints and the polar alone: the altitude falls; every segment's glide
    ratio is one some brake in [0, max_brake] flies on its track; every segment flown at the
    brake the JSON states for it has that brake's airspeed (a 10 deg chord: at least
    sin(5 deg) / 5 deg of it), and the air heading turns no faster than the budget allows at
    the brakes on either side."""
    env, b = vehicle["envelope"], vehicle["budget"]
    s, w = PlannerSettings(), _wind(3.66, frm)
    p0, heading = _release(WINDOW, 100.0, 120.0, w, vehicle["v"])
    assert not within_reach(p0, heading, WINDOW, env, w, s, replace(b, margin=0.0))
    p = plan(p0, heading, WINDOW, env, w, budget=b)
    assert p.last_resort
    p.path.validate(env, w, 0.0)
    wp = p.path.waypoints
    assert np.all(np.diff(wp[:, 2]) < 0.0)
    doc = json.loads(json.dumps(p.to_dict()))
    brakes = np.array([seg["brake"] for seg in doc["segments"]])
    assert len(set(brakes.tolist())) == 2 and np.all((brakes >= 0) & (brakes <= s.max_brake))
    assert [leg["brake"] for leg in doc["legs"]] == [
        brakes[leg["first_segment"]] for leg in doc["legs"]]
    grid = np.linspace(0.0, s.max_brake, 151)
    v = np.interp(grid, env.delta_s, env.horizontal_speed)
    sink = np.interp(grid, env.delta_s, env.sink_rate)
    for g, chi in zip(p.path.required_glide_ratios(), p.path.segment_tracks(), strict=True):
        w_t = w[0] * math.cos(chi) + w[1] * math.sin(chi)
        w_n = -w[0] * math.sin(chi) + w[1] * math.cos(chi)
        ground = (np.sqrt(v * v - w_n * w_n) + w_t) / sink
        assert ground.min() * (1 - 1e-3) <= g <= ground.max() * (1 + 1e-3)
    speed, psi, dt = _segment_kinematics(p, env, brakes)
    chord = math.sin(math.radians(5.0)) / math.radians(5.0)
    np.testing.assert_array_less(speed, 1 + 1e-6)
    np.testing.assert_array_less(chord * (1 - 1e-6), speed)
    rate = np.abs(np.diff(psi)) / (0.5 * (dt[:-1] + dt[1:]))
    allowed = np.minimum(b.controller_rate, b.fraction * np.minimum(
        [b.steady(x) for x in brakes[:-1]], [b.steady(x) for x in brakes[1:]]))
    np.testing.assert_array_less(rate, allowed * (1 + 1e-6))
    assert np.max(rate) > b.plan_rate(max(brakes))  # turns at the full rate: the last resort


def test_gap_refused_as_out_of_reach_with_the_height_of_an_orbit(
        vehicle: dict[str, Any]) -> None:
    """60 m up, 120 m out, 2 m/s tailwind on final: the shortest path to the final is some
    50 m and the altitude needs about 120 m of air path at the steepest brake; a path of
    bounded curvature between poses this close cannot be stretched that far without a full
    circle (177 m at the full rate). The refusal says so, the check finds no trajectory
    either, and at the height it names the planner makes a regular plan; so it does at the
    distance farther out it names (where the shortest path is long enough at full brake)."""
    w = _wind(2.0, 180.0)
    p0, heading = _release(WINDOW, 60.0, 120.0, w, vehicle["v"])
    with pytest.raises(GuidanceError) as info:
        plan(p0, heading, WINDOW, vehicle["envelope"], w, budget=vehicle["budget"])
    msg = str(info.value)
    assert msg.startswith("target: expected it within reach") and "full orbit" in msg
    assert not vehicle["check"].check(p0, heading, WINDOW, w).flyable
    up = float(re.search(r"at least (\d+) m higher \(room for a full orbit\)", msg)[1])
    high = plan(p0 + np.array([0.0, 0.0, up]), heading, WINDOW, vehicle["envelope"], w,
                budget=vehicle["budget"])
    assert not high.last_resort
    out = float(re.search(r"release at least (\d+) m farther out", msg)[1])
    u = (WINDOW.centre[:2] - p0[:2]) / np.hypot(*(WINDOW.centre[:2] - p0[:2]))
    far = plan(np.array([*(p0[:2] - out * u), p0[2]]), heading, WINDOW, vehicle["envelope"],
               w, budget=vehicle["budget"])
    far.path.validate(vehicle["envelope"], w, 0.0)


def test_ground_gap_names_a_distance_the_planner_plans_from(vehicle: dict[str, Any]) -> None:
    """A ground target 120 m out, 60 m up, 2 m/s from the south: every final but the
    downwind one is too long a path for the altitude, and the downwind one needs 67-88 m more
    than its shortest path (a pattern gap). The shortest path at the steepest brake is long
    enough 1 m farther out, but no pattern fits there (measured: refused up to 140 m, planned
    from 145 m); the distance the refusal names is one the planner plans from."""
    w = _wind(2.0, 180.0)
    p0, heading = _release(GROUND, 60.0, 120.0, w, vehicle["v"])
    with pytest.raises(GuidanceError) as info:
        plan(p0, heading, GROUND, vehicle["envelope"], w, budget=vehicle["budget"])
    out = float(re.search(r"release at least (\d+) m farther out", str(info.value))[1])
    assert out > 10.0
    far = plan(np.array([p0[0] - out, p0[1], p0[2]]), heading, GROUND, vehicle["envelope"], w,
               budget=vehicle["budget"])
    far.path.validate(vehicle["envelope"], w, 0.0)


def test_refusal_names_a_headwind_change(vehicle: dict[str, Any]) -> None:
    w = _wind(5.0, 0.0)
    p0, heading = _release(WINDOW, 85.0, 200.0, w, vehicle["v"])  # reachable in calm air
    with pytest.raises(GuidanceError, match=r"or with a headwind component below \d+\.\d m/s"):
        plan(p0, heading, WINDOW, vehicle["envelope"], w, budget=vehicle["budget"])


def test_argument_errors(vehicle: dict[str, Any]) -> None:
    env = vehicle["envelope"]
    with pytest.raises(GuidanceError, match="release_position: expected it outside the facade"):
        plan([10.0, 0.0, 80.0], 0.0, WINDOW, env)
    with pytest.raises(GuidanceError, match="wind: expected a horizontal wind below"):
        plan([-100.0, 0.0, 80.0], 0.0, WINDOW, env, [20.0, 0.0, 0.0])
    with pytest.raises(GuidanceError, match="budget: expected a TurnBudget"):
        plan([-100.0, 0.0, 80.0], 0.0, WINDOW, env, budget=1.0)  # type: ignore[arg-type]
    with pytest.raises(GuidanceError, match=r"PlannerSettings.min_final_length: expected at "):
        PlannerSettings(final_length=20.0, min_final_length=30.0)


def test_brake_profile_errors(plans: list[Any]) -> None:
    p = plans[0][0]
    with pytest.raises(GuidanceError, match=r"Plan.segment_brakes: expected none or \d+ finite"):
        replace(p, segment_brakes=np.zeros(2))
    line = (("approach", "release run"), ("line", np.zeros(2), np.ones(2)))
    with pytest.raises(GuidanceError, match=r"AirPath.profile: expected one \(brake, airspeed, "
                                            r"sink\) per primitive \(1\), got 2"):
        AirPath((line,), "x", 0, 0.0, profile=((0.0, 8.0, 3.0), (0.5, 7.0, 2.7)))


# ---------------------------------------------------------------------------- re-planning
def test_replanner_keeps_the_plan_on_it_and_after_a_failed_attempt(
        vehicle: dict[str, Any], plans: list[Any]) -> None:
    p, _, w = plans[0]
    rp = Replanner(p.settings, vehicle["envelope"], p.target)
    for t in np.arange(0.0, 10.0, 1.0):
        here = p.path.point_at(p.path.top - p.sink_rate * t)
        assert rp.update(float(t), here, 0.0, w, p) is p
    far = np.array([-2000.0, 0.0, 60.0])
    assert rp.update(20.0, far, 0.0, w, p) is p
    assert len(rp.events) == 1 and not rp.events[0].success
    assert rp.events[0].message.startswith("target: expected it within reach")
