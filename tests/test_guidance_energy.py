"""Energy management in flight: the brake's band (mpc_parafoil.guidance.energy) and the
re-planner that acts on it (mpc_parafoil.guidance.replan).

The band is checked against the wind triangle written out by hand on
straight paths; the re-planner against what its rules promise (a new plan from where the
vehicle is, a shorter final from inside the final, the mean wind of the new plan, the
authority brought back toward the middle).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.polar import glide_polar, turn_performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.energy import EnergyState, energy_state
from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import PlannerSettings, Replanner, TurnBudget, WindowTarget, plan

WINDOW = WindowTarget(centre=[0.0, 0.0, 10.0], normal_deg=180.0)
CROSS = np.array([0.0, 3.66, 0.0])  # the default drop's crosswind (from the west)


@pytest.fixture(scope="module")
def vehicle() -> dict[str, Any]:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    env = GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))
    return {"envelope": env, "budget": TurnBudget.from_model(model)}


def _straight(length: float, track: float, drop: float) -> PathDatabase:
    u = np.array([math.cos(track), math.sin(track)])
    return PathDatabase(np.array([[0.0, 0.0, 50.0], [*(length * u), 50.0 - drop]]))


def test_band_and_authority_on_a_straight(vehicle: dict[str, Any]) -> None:
    env = vehicle["envelope"]
    path = _straight(80.0, 0.0, 30.0)
    g = env.horizontal_speed / env.sink_rate  # still-air glide ratios, straight north
    e = energy_state(path, 20.0, 38.0, env, [0.0, 0.0, 0.0])
    assert e.remaining == pytest.approx(60.0)
    assert e.height == pytest.approx(38.0 - 20.0)
    assert e.drop_flat == pytest.approx(60.0 / g.max(), rel=1e-12)
    assert e.drop_steep == pytest.approx(60.0 / g.min(), rel=1e-12)
    mid = 0.5 * (e.drop_flat + e.drop_steep)
    assert EnergyState(mid, 60.0, e.drop_flat, e.drop_steep).authority == pytest.approx(0.5)
    assert EnergyState(e.drop_steep + 1.0, 60.0, e.drop_flat, e.drop_steep).authority > 1.0
    assert EnergyState(e.drop_flat - 1.0, 60.0, e.drop_flat, e.drop_steep).authority < 0.0
    assert e.excess == pytest.approx(e.height - mid)


def test_band_ignores_the_vertical_gust(vehicle: dict[str, Any]) -> None:
    env, path = vehicle["envelope"], _straight(80.0, 0.5, 30.0)
    calm = energy_state(path, 0.0, 50.0, env, CROSS)
    gust = energy_state(path, 0.0, 50.0, env, CROSS + np.array([0.0, 0.0, 2.0]))
    assert (gust.drop_flat, gust.drop_steep) == (calm.drop_flat, calm.drop_steep)


def test_energy_errors(vehicle: dict[str, Any]) -> None:
    env = vehicle["envelope"]
    with pytest.raises(GuidanceError, match="path: expected a PathDatabase"):
        energy_state("path", 0.0, 10.0, env, CROSS)  # type: ignore[arg-type]
    with pytest.raises(GuidanceError, match="along, altitude: expected finite"):
        energy_state(_straight(10.0, 0.0, 4.0), math.nan, 10.0, env, CROSS)
    with pytest.raises(GuidanceError, match="authority_tolerance: expected in"):
        PlannerSettings(authority_tolerance=0.0)
    for bad in (0.0, 1.0, math.nan):
        with pytest.raises(GuidanceError, match=r"target_authority: expected in \(0, 1\)"):
            PlannerSettings(target_authority=bad)


# ---------------------------------------------------------------------------- re-planning
@pytest.fixture(scope="module")
def default_plan(vehicle: dict[str, Any]) -> Any:
    heading, _ = wind_triangle(0.0, CROSS, 7.0)
    return plan([-120.0, 0.0, 70.0], heading, WINDOW, vehicle["envelope"], CROSS,
                budget=vehicle["budget"])


def _on_path(p: Any, along: float, dh: float) -> tuple[np.ndarray, float]:
    lengths = p.path.segment_lengths()
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    xyz = np.array([np.interp(along, cum, p.path.waypoints[:, k]) for k in range(3)])
    xyz[2] += dh
    return xyz, along


def test_no_replan_while_on_the_plans_energy(vehicle: dict[str, Any], default_plan: Any) -> None:
    rp = Replanner(default_plan.settings, vehicle["envelope"], WINDOW)
    for t, along in zip(np.arange(1.0, 9.0), np.linspace(5.0, 60.0, 8), strict=True):
        pos, s = _on_path(default_plan, float(along), 0.0)
        assert rp.update(float(t), pos, 0.0, CROSS, default_plan, s) is default_plan
    assert rp.events == []


def test_replans_from_inside_the_final_with_a_shorter_final(
        vehicle: dict[str, Any], default_plan: Any) -> None:
    """High on a 100 m final, beyond what the brake can take: the new plan starts where the
    vehicle is, has a final shorter than the distance left, and needs less than the full
    brake. (Near the facade no pattern of the vehicle's turn radius burns metres: there the
    re-planner can only fail and leave the brake at its limit.)"""
    env = vehicle["envelope"]
    heading, _ = wind_triangle(0.0, CROSS, 7.0)
    p = plan([-250.0, 0.0, 130.0], heading, WINDOW, env, CROSS,
             PlannerSettings(final_length=100.0), budget=vehicle["budget"])
    assert p.legs[-1].length == pytest.approx(p.settings.final_length + 3.0)
    along = float(np.sum(p.path.segment_lengths()[:p.legs[-1].first_segment]))
    pos, s = _on_path(p, along + 10.0, 0.0)
    high = energy_state(p.path, s, pos[2], env, CROSS)
    pos[2] += high.drop_steep - high.height + 4.0  # 4 m above what the full brake can take
    assert energy_state(p.path, s, pos[2], env, CROSS).authority > 1.0
    rp = Replanner(p.settings, env, WINDOW)
    new = rp.update(10.0, pos, 0.0, CROSS, p, s)
    assert new is not p, rp.events
    assert rp.events[-1].success and rp.events[-1].reason.startswith("brake authority")
    np.testing.assert_allclose(new.path.waypoints[0], pos, atol=1e-9)
    distance_left = float(-pos[0])  # the window is straight north at N = 0
    assert new.legs[-1].length < distance_left
    got = energy_state(new.path, 0.0, pos[2], env, CROSS).authority
    assert 0.0 <= got <= 1.0


def test_replans_after_a_wind_change_with_the_new_wind(
        vehicle: dict[str, Any], default_plan: Any) -> None:
    rp = Replanner(default_plan.settings, vehicle["envelope"], WINDOW)
    pos, s = _on_path(default_plan, 10.0, 0.0)
    wind = np.array([-1.5, 3.66, 0.7])  # 1.5 m/s more headwind, and an updraft
    new = rp.update(3.0, pos, 0.0, wind, default_plan, s)
    assert new is not default_plan
    assert rp.events[-1].reason.startswith("wind changed by 1.50")
    np.testing.assert_allclose(new.wind, [-1.5, 3.66, 0.0])  # never the vertical gust
    assert new.time == 3.0


def test_replan_starts_on_the_paths_heading(vehicle: dict[str, Any], default_plan: Any) -> None:
    """Continuity at the switch: the new path leaves the vehicle along the old path's track
    (the re-plan starts with the air heading of that track, whatever the gusty estimate says)."""
    env = vehicle["envelope"]
    pos, s = _on_path(default_plan, 8.0, 0.0)
    rp = Replanner(default_plan.settings, env, WINDOW)
    gusty = CROSS + np.array([1.2, 0.0, 0.0])
    new = rp.update(2.0, pos, math.radians(25.0), gusty, default_plan, s)
    assert new is not default_plan
    old_track = float(default_plan.path.segment_tracks()[0])
    d0 = np.diff(new.path.waypoints[:2, :2], axis=0)[0]
    new_track = math.atan2(d0[1], d0[0])
    psi_old, _ = wind_triangle(old_track, gusty, default_plan.airspeed)
    assert abs(new.release_heading - psi_old) < 1e-9
    assert abs((new_track - old_track + math.pi) % (2 * math.pi) - math.pi) < math.radians(15.0)


def test_rate_limit_and_freeze(vehicle: dict[str, Any], default_plan: Any) -> None:
    rp = Replanner(PlannerSettings(min_replan_interval=3.0), vehicle["envelope"], WINDOW)
    pos, s = _on_path(default_plan, 10.0, 0.0)
    wind = np.array([-2.0, 3.66, 0.0])
    assert rp.update(2.0, pos, 0.0, wind, default_plan, s) is default_plan  # < 3 s after t=0
    end, s_end = _on_path(default_plan, default_plan.path.length() - 8.0, 0.0)
    assert end[2] - default_plan.path.bottom < rp.settings.freeze_height
    assert rp.update(30.0, end, 0.0, wind, default_plan, s_end) is default_plan
    assert rp.events == []


def test_autopilots_cap_their_references_at_the_plans_budget(
        vehicle: dict[str, Any], default_plan: Any) -> None:
    """One turn-rate budget: the heading references of the MPCs ask at most the plan's
    ``controller_rate``, and without a budget the same rule at the design brake."""
    from dataclasses import replace

    from mpc_parafoil.flight.autopilot import MPCAutopilot, NMPCAutopilot

    model = build_model(load_vehicle("warg-2006"), "rigid6")
    tight = replace(default_plan.budget, fraction=0.5)
    for cls in (MPCAutopilot, NMPCAutopilot):
        assert cls(model, default_plan.path, budget=tight).max_turn_rate == pytest.approx(
            tight.controller_rate, rel=1e-15)
        assert cls(model, default_plan.path).max_turn_rate == pytest.approx(
            default_plan.budget.controller_rate, rel=1e-12)
        with pytest.raises(GuidanceError, match="budget: expected a TurnBudget"):
            cls(model, default_plan.path, budget=1.0)  # type: ignore[arg-type]



def test_target_authority_moves_the_plan(vehicle: dict[str, Any]) -> None:
    """A release high enough to choose its brake: a plan aimed below the middle flies a flatter
    glide (a lower mean authority, nearer its aim) than the default plan."""
    heading, _ = wind_triangle(0.0, CROSS, 7.0)
    p0 = [-200.0, 0.0, 170.0]
    mid = plan(p0, heading, WINDOW, vehicle["envelope"], CROSS, budget=vehicle["budget"])
    low = plan(p0, heading, WINDOW, vehicle["envelope"], CROSS,
               PlannerSettings(target_authority=0.3), budget=vehicle["budget"])
    assert low.authority < mid.authority - 0.1
    assert abs(low.authority - 0.3) < abs(mid.authority - 0.3)
    assert low.brake < mid.brake
