"""The vehicle's progress along its path (mpc_parafoil.guidance.progress) and the ``along_range``
of the locating functions.

The case every test builds on: a trombone, a path that runs 200 m north, turns and comes back
south 20 m to the east of its outbound leg, all within 8 m of altitude (so the altitude window
does not tell the legs apart). A vehicle 2 m east of the outbound leg at ``N = 50`` is 18 m
from the return leg and 2 m from the outbound leg: the closest point is on the outbound leg.
Moved to 12 m east it is closer to the return leg (8 m against 12 m), and the stateless search
jumps there; with the progress window it stays on the outbound leg, whose along-path distance
is ``N`` itself (independent of the code: the leg starts at the origin and runs north).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.heading import heading_reference
from mpc_parafoil.guidance.lookahead import lookahead_command
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.position import position_reference
from mpc_parafoil.guidance.progress import PathProgress

OUT_AND_BACK = np.array([[0.0, 0.0, 58.0], [200.0, 0.0, 54.0], [200.0, 20.0, 53.6],
                         [0.0, 20.0, 50.0]])
V = 9.0


def _state(n: float, e: float, u: float = 55.0, psi: float = 0.0) -> np.ndarray:
    x = np.zeros(12)
    x[0:3] = (n, e, u)
    x[5] = psi
    return x


def test_without_a_range_the_closest_point_is_on_the_return_leg() -> None:
    path = PathDatabase(OUT_AND_BACK)
    cmd = lookahead_command(path, _state(50.0, 12.0), [0.0, 0.0], horizontal_airspeed=V)
    # return leg: along = 200 + 20 + (200 - 50)
    assert cmd.along == pytest.approx(370.0, abs=1e-6)


def test_the_progress_window_keeps_the_vehicle_on_the_leg_it_flies() -> None:
    path = PathDatabase(OUT_AND_BACK)
    progress = PathProgress()
    x0 = _state(50.0, 2.0)
    cmd0 = lookahead_command(path, x0, [0.0, 0.0], horizontal_airspeed=V,
                             along_range=progress.window(path, x0))
    assert cmd0.along == pytest.approx(50.0, abs=1e-6)
    progress.update(path, cmd0.along, x0)
    x1 = _state(52.0, 12.0)  # drifted 10 m east, 2 m on: 10.2 m moved
    rng = progress.window(path, x1)
    assert rng is not None
    assert rng[0] == pytest.approx(40.0) and rng[1] == pytest.approx(51.0 + 1.5 * math.hypot(2, 10))
    cmd1 = lookahead_command(path, x1, [0.0, 0.0], horizontal_airspeed=V, along_range=rng)
    assert cmd1.along == pytest.approx(52.0, abs=1e-6)
    assert cmd1.cross_track == pytest.approx(12.0, abs=1e-6)  # right of a northbound leg
    ref = heading_reference(path, x1, [0.0, 0.0], V, 0.25, 4, along_range=rng)
    assert float(ref.along[0]) < 100.0  # predicted on the outbound leg, not the return
    pos = position_reference(path, x1, [0.0, 0.0], V, 3.0, 0.25, 4, along_range=rng)
    assert float(pos.positions[0, 1]) == pytest.approx(0.0, abs=1e-9)


def test_a_new_path_or_a_reset_searches_everywhere() -> None:
    path = PathDatabase(OUT_AND_BACK)
    progress = PathProgress()
    progress.update(path, 50.0, [50.0, 2.0, 55.0])
    assert progress.window(path, [51.0, 2.0]) is not None
    assert progress.window(PathDatabase(OUT_AND_BACK.copy()), [51.0, 2.0]) is None
    progress.reset()
    assert progress.window(path, [51.0, 2.0]) is None


@pytest.mark.parametrize("kwargs, match", [
    ({"back": -1.0}, "back: expected a finite number >= 0"),
    ({"slack": math.nan}, "slack: expected a finite number >= 0"),
    ({"factor": 0.5}, "factor: expected a finite number >= 1"),
])
def test_progress_settings_are_checked(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        PathProgress(**kwargs)


@pytest.mark.parametrize("bad, match", [
    ((5.0, 1.0), "expected finite lo <= hi"),
    ((0.0, math.inf), "expected finite lo <= hi"),
    ("ab", r"expected \(lo, hi\)"),
])
def test_along_range_is_checked(bad: object, match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        lookahead_command(PathDatabase(OUT_AND_BACK), _state(50.0, 2.0), [0.0, 0.0],
                          horizontal_airspeed=V, along_range=bad)  # type: ignore[arg-type]
