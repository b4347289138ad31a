"""The energy feedforward brake of the autopilots
(``mpc_parafoil.flight.glide_energy.SpeedTable.brake_for_path_drop``): one symmetric brake for
the rest of the path, each segment on its own track through the wind triangle, with the turn
budget's extra sink where the track turns.

References computed independently here: the scalar wind triangle
(:func:`mpc_parafoil.guidance.envelope.wind_triangle`) per segment and the polar's speeds and
sinks interpolated at the returned brake, and the budget's :meth:`TurnBudget.sink_factor`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.flight.glide_energy import SpeedTable
from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.turn_budget import TurnBudget


@pytest.fixture(scope="module")
def table(rigid6):
    return SpeedTable(rigid6)


@pytest.fixture(scope="module")
def budget(rigid6):
    return TurnBudget.from_model(rigid6)


def _drop(table: SpeedTable, waypoints: np.ndarray, brake: float, wind: np.ndarray,
          budget: TurnBudget | None = None) -> float:
    """Drop over the polyline at one brake: scalar wind triangle per segment, the turn's sink
    at the rate the track changes (half of each end's turn)."""
    vh = float(np.interp(brake, table.brakes, table.speeds))
    sink = float(np.interp(brake, table.brakes, table.sinks))
    d = np.diff(waypoints[:, :2], axis=0)
    tracks = [math.atan2(e, n) for n, e in d]
    total = 0.0
    for k, (n, e) in enumerate(d):
        length = math.hypot(n, e)
        _, vg = wind_triangle(tracks[k], wind, vh)
        factor = 1.0
        if budget is not None:
            ends = [abs(math.remainder(tracks[j + 1] - tracks[j], 2 * math.pi))
                    for j in (k - 1, k) if 0 <= j < len(tracks) - 1]
            factor = budget.sink_factor(0.5 * sum(ends) * vg / length, brake)
        total += length * sink * factor / vg
    return total


def _orbit(radius: float, n: int, height: float) -> np.ndarray:
    """A closed ground circle from the origin, first track east (turning left), then 40 m
    north."""
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    ring = np.column_stack([radius * (1.0 - np.cos(a)), radius * np.sin(a)])
    ring = np.vstack([ring, [[40.0, 0.0]]])
    u = np.linspace(height, 0.0, ring.shape[0])
    return np.column_stack([ring, u])


def test_straight_path_is_the_brake_of_its_ground_glide(table: SpeedTable) -> None:
    wind = np.array([-2.0, 1.0, 0.0])
    wp = np.array([[0.0, 0.0, 40.0], [60.0, 0.0, 20.0], [120.0, 0.0, 0.0]])
    path = PathDatabase(wp)
    lo, hi = (_drop(table, wp, float(table.brakes[i]), wind) for i in (table.best, -1))
    for drop in np.linspace(lo, hi, 5)[1:-1]:
        b = table.brake_for_path_drop(path, 0.0, drop, wind)
        # the table interpolates the drop linearly between its brakes: 1 % of the drop
        assert _drop(table, wp, b, wind) == pytest.approx(drop, rel=1e-2)
        assert float(table.brakes[table.best]) < b < 1.0
        assert b == pytest.approx(table.brake_for_ground_glide(120.0 / drop, 0.0, wind),
                                  abs=2e-2)


def test_an_orbit_in_wind_is_not_flown_at_its_tailwind_brake(table: SpeedTable) -> None:
    """From the orbit's start (a 2 m/s tailwind on its first track) the brake is the one that
    takes the drop over the whole circle, not the steep one the tailwind track alone asks."""
    wind = np.array([0.0, 2.0, 0.0])
    wp = _orbit(31.0, 48, 70.0)
    path = PathDatabase(wp)
    no_turn = SpeedTable.__new__(SpeedTable)
    no_turn.__dict__.update(table.__dict__, turn_k=np.zeros_like(table.turn_k))
    length = path.length()
    drop = 0.5 * (_drop(table, wp, 0.45, wind) + _drop(table, wp, 0.75, wind))
    b = no_turn.brake_for_path_drop(path, 0.0, drop, wind)
    assert _drop(table, wp, b, wind) == pytest.approx(drop, rel=1e-2)
    b_tail = table.brake_for_ground_glide(length / drop, float(path.segment_tracks()[0]), wind)
    assert b_tail > b + 0.1


def test_turns_sink_more_so_the_brake_flattens(table: SpeedTable, budget: TurnBudget) -> None:
    wind = np.array([0.0, 1.5, 0.0])
    wp = _orbit(28.0, 40, 70.0)
    path = PathDatabase(wp)
    drop = _drop(table, wp, 0.6, wind, budget)
    b = table.brake_for_path_drop(path, 0.0, drop, wind)
    assert b == pytest.approx(0.6, abs=2e-2)
    assert _drop(table, wp, b, wind, budget) == pytest.approx(drop, rel=1e-2)
    no_turn = SpeedTable.__new__(SpeedTable)
    no_turn.__dict__.update(table.__dict__, turn_k=np.zeros_like(table.turn_k))
    assert no_turn.brake_for_path_drop(path, 0.0, drop, wind) > b + 0.01


def test_from_along_counts_only_the_rest(table: SpeedTable) -> None:
    wind = np.array([1.0, -1.0, 0.0])
    wp = np.array([[0.0, 0.0, 40.0], [50.0, 0.0, 20.0], [50.0, 60.0, 0.0]])
    path = PathDatabase(wp)
    rest = np.array([[50.0, 0.0, 20.0], [50.0, 60.0, 0.0]])
    b = table.brake_for_path_drop(path, 50.0, 22.0, wind)
    assert b == pytest.approx(table.brake_for_path_drop(PathDatabase(rest), 0.0, 22.0, wind),
                              abs=1e-12)


def test_feedforward_choice_is_validated() -> None:
    from mpc_parafoil.errors import GuidanceError
    from mpc_parafoil.flight.autopilot import _check_feedforward

    assert _check_feedforward("path") == "path"
    with pytest.raises(GuidanceError, match="feedforward: expected 'track' or 'path', got 'x'"):
        _check_feedforward("x")
