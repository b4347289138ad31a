"""Glide polar and steady-turn tables: agreement with single trims, physics, limits, validation.

Sweeps are short (6 brakes, 9 ailerons) to keep the run fast; every row is a full trim, so the
agreement with single :func:`~mpc_parafoil.analysis.trim.trim` calls is checked to 1e-9 (SI units,
rad).
"""

from __future__ import annotations

import inspect
import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from mpc_parafoil.analysis import polar as polar_module
from mpc_parafoil.analysis.polar import GlidePolar, TurnPerformance, glide_polar, turn_performance
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.errors import ModelError, TrimError
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.vehicle import load_vehicle
from mpc_parafoil.plots import POLAR_FIGURE_NAMES, PlotError, plot_polar

TOL = 1e-9  # agreement of a swept row with a single trim, SI units and rad
BRAKES = np.linspace(0.0, 1.0, 6)
AILERONS = np.linspace(-1.0, 1.0, 9)
TURN_BRAKE = 0.3


@pytest.fixture(scope="module")
def polar(rigid6: ParafoilModel) -> GlidePolar:
    return glide_polar(rigid6, BRAKES)


@pytest.fixture(scope="module")
def turns(rigid6: ParafoilModel) -> TurnPerformance:
    return turn_performance(rigid6, TURN_BRAKE, AILERONS)


# ------------------------------------------------------------------------------ glide polar
def test_glide_polar_rows_equal_single_trims(rigid6: ParafoilModel, polar: GlidePolar) -> None:
    np.testing.assert_array_equal(polar.delta_s, BRAKES)
    for k, ds in enumerate(BRAKES):
        single = trim(rigid6, float(ds))
        np.testing.assert_allclose(polar.trims[k].x, single.x, rtol=0, atol=TOL,
                                   err_msg=f"state at delta_s = {ds}")
        got = [polar.airspeed[k], polar.horizontal_speed[k], polar.sink_rate[k],
               polar.glide_ratio[k], polar.theta[k], polar.alpha[k]]
        want = [single.airspeed, single.horizontal_speed, single.sink_rate, single.glide_ratio,
                single.x[4], single.alpha]
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL, err_msg=f"row at delta_s = {ds}")
        assert polar.trims[k].residual < 1e-9


def test_glide_polar_physics(polar: GlidePolar) -> None:
    """warg-2006 in rigid6: more brake is slower, sinks less, pitches up; best glide inside."""
    for name in ("airspeed", "horizontal_speed", "sink_rate"):
        assert np.all(np.diff(getattr(polar, name)) < 0.0), f"{name} must fall with brake"
    for name in ("theta", "alpha"):
        assert np.all(np.diff(getattr(polar, name)) > 0.0), f"{name} must rise with brake"
    best = int(np.argmax(polar.glide_ratio))
    assert 0 < best < len(polar) - 1, "best glide expected at light brake, not at an end"
    np.testing.assert_allclose(polar.glide_ratio, polar.horizontal_speed / polar.sink_rate,
                               rtol=1e-12, err_msg="glide ratio is horizontal over sink")
    np.testing.assert_allclose(np.hypot(polar.horizontal_speed, polar.sink_rate),
                               polar.airspeed, rtol=1e-12,
                               err_msg="a straight glide in still air flies at its airspeed")


def test_glide_polar_limits(polar: GlidePolar) -> None:
    assert polar.glide_ratio_range() == (polar.glide_ratio.min(), polar.glide_ratio.max())
    assert polar.sink_rate_range() == (polar.sink_rate.min(), polar.sink_rate.max())
    assert polar.airspeed_range() == (polar.airspeed.min(), polar.airspeed.max())
    lo, hi = polar.glide_ratio_range()
    assert 2.0 < lo < hi < 3.0


def test_brake_for_glide_ratio_round_trip(rigid6: ParafoilModel, polar: GlidePolar) -> None:
    g, ds = polar.glide_ratio, polar.delta_s
    best, steep = int(np.argmax(g)), int(np.argmin(g))
    for k in range(best, steep + 1):  # exact at the rows of the branch best glide -> steepest
        assert polar.brake_for_glide_ratio(float(g[k])) == pytest.approx(ds[k], abs=1e-12)
    wanted = np.linspace(*polar.glide_ratio_range(), 9)
    brakes = [polar.brake_for_glide_ratio(float(v)) for v in wanted]
    assert np.all(np.diff(brakes) < 0.0), "a steeper glide must need more brake"
    assert ds[best] <= min(brakes) and max(brakes) <= ds[steep]
    achieved = [trim(rigid6, b).glide_ratio for b in brakes]
    # linear interpolation between rows 0.2 apart in delta_s: within 0.01 of the wanted ratio
    np.testing.assert_allclose(achieved, wanted, rtol=0, atol=1e-2,
                               err_msg="trim at the interpolated brake")


def test_flat_and_single_row_polar(rigid6: ParafoilModel) -> None:
    one = glide_polar(rigid6, [0.4])
    lo, hi = one.glide_ratio_range()
    assert lo == hi
    assert one.brake_for_glide_ratio(lo) == 0.4


def test_glide_polar_of_seed6(seed6: ParafoilModel) -> None:
    polar = glide_polar(seed6, [0.0, 0.5, 1.0])
    assert polar.formulation == "seed6" and polar.vehicle == "seed-2006-verbatim"
    assert np.all(polar.sink_rate > 0.0)


# ------------------------------------------------------------------------------ turns
def test_turn_rows_equal_single_trims(rigid6: ParafoilModel, turns: TurnPerformance) -> None:
    np.testing.assert_array_equal(turns.delta_a, AILERONS)
    assert turns.delta_s == TURN_BRAKE
    for k, da in enumerate(AILERONS):
        single = trim(rigid6, TURN_BRAKE, float(da))
        np.testing.assert_allclose(turns.trims[k].x, single.x, rtol=0, atol=TOL,
                                   err_msg=f"state at delta_a = {da}")
        got = [turns.turn_rate[k], turns.bank[k], turns.sideslip[k], turns.sink_rate[k],
               turns.airspeed[k]]
        want = [single.turn_rate, single.x[3], single.beta, single.sink_rate, single.airspeed]
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL, err_msg=f"row at delta_a = {da}")


def test_turns_antisymmetric_and_monotone(turns: TurnPerformance) -> None:
    for name in ("turn_rate", "bank", "sideslip"):
        values = getattr(turns, name)
        np.testing.assert_allclose(values, -values[::-1], rtol=0, atol=TOL,
                                   err_msg=f"{name} must be odd in delta_a")
    for name in ("sink_rate", "airspeed", "turn_radius"):
        values = getattr(turns, name)
        np.testing.assert_allclose(values, values[::-1], rtol=1e-9,
                                   err_msg=f"{name} must be even in delta_a")
    assert np.all(np.diff(turns.turn_rate) > 0.0), "turn rate must rise with delta_a"
    assert np.all(np.diff(turns.bank) > 0.0), "a right turn banks right"
    centre = len(AILERONS) // 2
    assert turns.turn_rate[centre] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(turns.sink_rate[centre:]) > 0.0), "a tighter turn sinks faster"


def test_turn_limits(turns: TurnPerformance) -> None:
    radius = turns.horizontal_speed / np.abs(turns.turn_rate)
    turning = np.abs(turns.turn_rate) > 1e-12
    np.testing.assert_allclose(turns.turn_radius[turning], radius[turning], rtol=1e-12)
    assert np.isinf(turns.turn_radius[~turning]).all()
    assert turns.max_turn_rate() == pytest.approx(abs(turns.turn_rate[-1]), rel=1e-12)
    tightest = int(np.argmax(np.abs(turns.turn_rate)))
    assert turns.min_turn_radius() == pytest.approx(
        turns.horizontal_speed[tightest] / turns.max_turn_rate(), rel=1e-12)
    assert 0.2 < turns.max_turn_rate() < 0.6  # rad/s; 22.3 deg/s at delta_s = 0 (docs/model.md)


def test_turns_without_zero_and_one_sided(rigid6: ParafoilModel) -> None:
    """Zero need not be requested; one big step is bridged by intermediate trims."""
    both = turn_performance(rigid6, 0.0, [-1.0, 1.0])
    assert len(both) == 2
    assert both.turn_rate[1] == pytest.approx(-both.turn_rate[0], abs=TOL)
    single = trim(rigid6, 0.0, 1.0)
    np.testing.assert_allclose(both.trims[1].x, single.x, rtol=0, atol=TOL)
    straight = turn_performance(rigid6, 0.0, [0.0])
    assert straight.max_turn_rate() < 1e-12 and np.isinf(straight.min_turn_radius())


def test_seed6_has_no_steady_turn(seed6: ParafoilModel) -> None:
    with pytest.raises(TrimError, match=r"seed6.*expected a steady turn at delta_a = 0\.5.*"
                                        r"no steady turn exists"):
        turn_performance(seed6, 0.0, [-0.5, 0.0, 0.5])


# ------------------------------------------------------------------------------ JSON
def test_to_dict_is_strict_json(polar: GlidePolar, turns: TurnPerformance) -> None:
    for obj, keys in ((polar, ["vehicle", "formulation", "rows", "limits"]),
                      (turns, ["vehicle", "formulation", "delta_s", "rows", "limits"])):
        data = obj.to_dict()
        assert list(data) == keys
        assert json.loads(json.dumps(data, allow_nan=False)) == data
        assert len(data["rows"]) == len(obj)
    rows = polar.to_dict()["rows"]
    assert list(rows[0]) == ["delta_s", "airspeed_m_s", "horizontal_speed_m_s", "sink_rate_m_s",
                             "glide_ratio", "theta_deg", "alpha_deg", "residual"]
    assert rows[1]["theta_deg"] == pytest.approx(np.rad2deg(polar.theta[1]))
    turn_rows = turns.to_dict()["rows"]
    assert turn_rows[len(AILERONS) // 2]["turn_radius_m"] is None  # the straight glide
    assert turns.to_dict()["limits"]["max_turn_rate_deg_s"] == pytest.approx(
        np.rad2deg(turns.max_turn_rate()))
    assert polar.to_dict()["limits"]["glide_ratio"] == list(polar.glide_ratio_range())


# ------------------------------------------------------------------------------ validation
VALIDATION_CASES = [
    pytest.param(lambda m, p, t: glide_polar(m, []), r"brakes: expected at least one value",
                 id="brakes-empty"),
    pytest.param(lambda m, p, t: glide_polar(m, [0.5, 0.2]),
                 r"brakes: expected strictly increasing values, got \[0\.5, 0\.2\]",
                 id="brakes-decreasing"),
    pytest.param(lambda m, p, t: glide_polar(m, [0.0, 0.0, 1.0]),
                 r"brakes: expected strictly increasing", id="brakes-repeated"),
    pytest.param(lambda m, p, t: glide_polar(m, [-0.1, 0.5]),
                 r"brakes: expected values in \[0, 1\], got \[-0\.1, 0\.5\]", id="brakes-low"),
    pytest.param(lambda m, p, t: glide_polar(m, [0.0, 1.2]),
                 r"brakes: expected values in \[0, 1\]", id="brakes-high"),
    pytest.param(lambda m, p, t: glide_polar(m, [0.0, np.nan]),
                 r"brakes: expected finite values", id="brakes-nan"),
    pytest.param(lambda m, p, t: glide_polar(m, [[0.0, 1.0]]),
                 r"brakes: expected a 1-D sequence, got shape \(1, 2\)", id="brakes-2d"),
    pytest.param(lambda m, p, t: glide_polar(m, ["a", "b"]),
                 r"brakes: expected a sequence of numbers", id="brakes-text"),
    pytest.param(lambda m, p, t: turn_performance(m, 0.0, []),
                 r"ailerons: expected at least one value", id="ailerons-empty"),
    pytest.param(lambda m, p, t: turn_performance(m, 0.0, [0.5, -0.5]),
                 r"ailerons: expected strictly increasing", id="ailerons-decreasing"),
    pytest.param(lambda m, p, t: turn_performance(m, 0.0, [-1.5, 0.0]),
                 r"ailerons: expected values in \[-1, 1\]", id="ailerons-out-of-range"),
    pytest.param(lambda m, p, t: turn_performance(m, 0.0, [np.inf]),
                 r"ailerons: expected finite values", id="ailerons-inf"),
    pytest.param(lambda m, p, t: turn_performance(m, 1.5, [0.0]),
                 r"delta_s: expected a symmetric brake in \[0, 1\], got 1\.5",
                 id="turn-brake-high"),
    pytest.param(lambda m, p, t: turn_performance(m, float("nan"), [0.0]),
                 r"delta_s: expected a symmetric brake", id="turn-brake-nan"),
    pytest.param(lambda m, p, t: p.brake_for_glide_ratio(3.5),
                 r"glide_ratio: expected a value in the feasible range \[2\.11\d*, 2\.83\d*\] "
                 r"of warg-2006 \(rigid6\) over delta_s in \[0, 1\], got 3\.5",
                 id="glide-ratio-too-high"),
    pytest.param(lambda m, p, t: p.brake_for_glide_ratio(1.0),
                 r"expected a value in the feasible range", id="glide-ratio-too-low"),
    pytest.param(lambda m, p, t: p.brake_for_glide_ratio(float("nan")),
                 r"expected a value in the feasible range .* got nan", id="glide-ratio-nan"),
    pytest.param(lambda m, p, t: turn_performance(m, "full", [0.0]),  # type: ignore[arg-type]
                 r"delta_s: expected a symmetric brake in \[0, 1\], got 'full'",
                 id="turn-brake-text"),
    pytest.param(lambda m, p, t: GlidePolar(None),  # type: ignore[arg-type]
                 r"GlidePolar\.trims: expected a sequence of TrimPoint, got NoneType",
                 id="polar-none"),
    pytest.param(lambda m, p, t: GlidePolar(()),
                 r"GlidePolar\.trims: expected at least one TrimPoint, got none",
                 id="polar-empty"),
    pytest.param(lambda m, p, t: GlidePolar(("x",)),  # type: ignore[arg-type]
                 r"GlidePolar\.trims\[0\]: expected a TrimPoint, got str", id="polar-not-trim"),
    pytest.param(lambda m, p, t: GlidePolar(p.trims[::-1]),
                 r"GlidePolar\.trims: expected strictly increasing delta_s",
                 id="polar-decreasing"),
    pytest.param(lambda m, p, t: GlidePolar((p.trims[0], t.trims[-1])),
                 r"GlidePolar\.trims\[1\]: expected a straight glide \(delta_a = 0\), got "
                 r"delta_a = 1", id="polar-with-turn"),
    pytest.param(lambda m, p, t: TurnPerformance((t.trims[0], p.trims[0])),
                 r"TurnPerformance\.trims\[1\]: expected delta_s = 0\.3 as in the first row, "
                 r"got 0", id="turns-mixed-brake"),
]


@pytest.mark.parametrize(("call", "pattern"), VALIDATION_CASES)
def test_validation(call: Callable[..., object], pattern: str, rigid6: ParafoilModel,
                    polar: GlidePolar, turns: TurnPerformance) -> None:
    with pytest.raises(ModelError, match=pattern):
        call(rigid6, polar, turns)


def test_trims_of_two_models_are_rejected(polar: GlidePolar) -> None:
    other = trim(build_model(load_vehicle("snowflake"), "rigid6"), 1.0)
    with pytest.raises(ModelError, match=r"trims\[1\]: expected a trim of rigid6 on warg-2006, "
                                         r"got one of rigid6 on snowflake"):
        GlidePolar((polar.trims[0], other))


# ------------------------------------------------------------------------------ figures
def test_plot_polar_writes_figures(tmp_path: Path, polar: GlidePolar,
                                   turns: TurnPerformance) -> None:
    paths = plot_polar(polar, turns, tmp_path / "figs", prefix="p_")
    assert [p.name for p in paths] == [f"p_{n}.png" for n in POLAR_FIGURE_NAMES]
    for path in paths:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    only_glides = plot_polar(polar, None, tmp_path / "glides")
    assert [p.name for p in only_glides] == [f"{n}.png" for n in POLAR_FIGURE_NAMES[:2]]


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        pytest.param(lambda p, t, d: ("polar", t, d), r"polar: expected a GlidePolar, got str",
                     id="not-a-polar"),
        pytest.param(lambda p, t, d: (p, "turns", d),
                     r"turns: expected a TurnPerformance or None, got str", id="not-turns"),
        pytest.param(lambda p, t, d: (p, t, d / "a_file"), r"out_dir: expected a folder",
                     id="out-dir-is-a-file"),
    ],
)
def test_plot_polar_errors(args: Callable[..., tuple[object, object, Path]], pattern: str,
                           tmp_path: Path, polar: GlidePolar, turns: TurnPerformance) -> None:
    (tmp_path / "a_file").write_text("x", encoding="utf-8")
    with pytest.raises(PlotError, match=pattern):
        plot_polar(*args(polar, turns, tmp_path))  # type: ignore[arg-type]


def test_plot_polar_rejects_turns_of_another_model(tmp_path: Path, polar: GlidePolar) -> None:
    other = turn_performance(build_model(load_vehicle("snowflake"), "rigid6"), 0.0, [0.0])
    with pytest.raises(PlotError, match=r"turns: expected turns of warg-2006 \(rigid6\)"):
        plot_polar(polar, other, tmp_path)
    with pytest.raises(PlotError, match=r"prefix: expected a file-name fragment"):
        plot_polar(polar, None, tmp_path, prefix="a/b")


# ------------------------------------------------------------------------------ docs
PUBLIC = [getattr(polar_module, n) for n in polar_module.__all__
          if callable(getattr(polar_module, n))] + [plot_polar]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_public_arguments_are_documented(obj: object) -> None:
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{obj} has no docstring"
    params = inspect.signature(obj).parameters  # type: ignore[arg-type]
    documented = {part.strip() for line in doc.splitlines()
                  if (m := re.match(r"^\s*([A-Za-z_][\w, ]*?)\s+:", line))
                  for part in m.group(1).split(",")}
    missing = [n for n in params if n != "self" and n not in documented]
    assert not missing, f"{obj}: arguments not in the docstring: {missing}"
