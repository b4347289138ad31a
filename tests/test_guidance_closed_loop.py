"""Closed-loop regressions of the guidance: whole drops whose outcome an earlier guidance got
badly wrong, each with the number it got.

* A calm-air release 150 m above and 200 m out of the window in a 5 m/s wind from 135 deg (a
  quartering tailwind on the final). Its plan turns away and comes back, so the path passes
  near itself. Located by the closest point alone (the guidance before
  :class:`~mpc_parafoil.guidance.progress.PathProgress`), the vehicle was found on the later
  leg, the references skipped the turn that burns the height, and the linear MPC crossed the
  facade 40.8 m beside the window and 54.5 m above it (measured with the progress window
  switched off, ``PathProgress.window`` returning ``None``). With the progress window it
  flies the turn: 0.26 m lateral, 2.1 m low.
* Two seeded light-turbulence default drops (perfect navigation, linear MPC) whose vertical
  error at the facade the guidance as it was when the issue was filed exceeded (commit
  ``b1ca717`` as it shipped, with the default vehicle's inertia of then: one plan at release,
  re-plans every 5 s at most, the instantaneous wind; measured today), and so did
  the brake planned with the gust of the moment: seed 6 arrived 6.0 m low (``b1ca717``) and
  9.2 m low (the gust of the moment), seed 13 2.7 m low with both; the brake planned with the
  vertical gust's mean over the time to go (``expected_updraft``) brings them to 5.0 m and
  1.3 m low. (Over 16 seeds the median |vertical| went from 5.2 m at ``b1ca717`` to 4.4 m and
  4.0 m; 7 of the 16 are worse than at ``b1ca717``, so no median is asserted here.)
"""

from __future__ import annotations

import pytest

from mpc_parafoil.flight.drop import DropScenario, run_drop

pytestmark = pytest.mark.slow


def test_a_path_that_passes_near_itself_is_flown_turn_by_turn() -> None:
    scenario = DropScenario(release_height=150.0, release_distance=200.0, wind_speed=5.0,
                            wind_from_deg=135.0, dispersion=0.0, seed=259027724)
    result = run_drop(scenario, "lmpc")
    m = result.metrics
    assert abs(m["window_lateral_error_m"]) < 1.0  # stateless locating: 40.8 m
    assert abs(m["window_vertical_error_m"]) < 5.0  # stateless locating: 54.5 m
    along = result.log.references["along"]
    steps = along[1:] - along[:-1]
    same_plan = result.log.references["replans"][1:] == result.log.references["replans"][:-1]
    # between re-plans the located point never runs ahead of the vehicle by more than the
    # window allows: 1 m + 1.5 x the ground distance moved in a 0.25 s step at <= 15 m/s
    assert float(steps[same_plan].max()) < 1.0 + 1.5 * 15.0 * 0.25


@pytest.mark.parametrize("seed, bound, old", [(6, 5.5, 6.0), (13, 2.0, 2.7)])
def test_light_turbulence_vertical_error_below_what_the_old_guidance_reached(
        seed: int, bound: float, old: float) -> None:
    result = run_drop(DropScenario(seed=seed, turbulence="light"), "lmpc")
    vertical = result.metrics["window_vertical_error_m"]
    assert abs(vertical) < bound < old
