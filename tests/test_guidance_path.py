"""The path database ``Gamma(h)`` (mpc_parafoil.guidance.path): every GuidanceError branch, the
geometry, and property tests that validation accepts exactly the feasible paths.

Feasibility is computed here from the envelope's numbers alone (horizontal speed and sink rate
per brake setting) with the wind triangle written out again: a segment of horizontal length
``L``, drop ``dU`` and track ``chi`` is feasible when ``L / dU`` lies in
``[lo (1 + m), hi (1 - m)]``, ``lo`` and ``hi`` the smallest and largest ground glide ratio
``(sqrt(V_h^2 - w_n^2) + w_t) / (sink - w_U)`` over the brakes that hold the track
(``|w_n| < V_h``, positive ground speed, positive effective sink).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.polar import glide_polar, turn_performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.path import PathDatabase

Array = npt.NDArray[np.float64]
PROPERTY = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
TIE = 1e-9  # relative distance to a range end below which a case is too close to call


@pytest.fixture(scope="module")
def envelope() -> GlideEnvelope:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    return GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))


def ground_range(env: GlideEnvelope, track: float, wind: Array) -> tuple[float, float] | None:
    """Ground glide range on ``track`` in ``wind``, from the envelope's arrays (None: no brake
    holds the track)."""
    t = (math.cos(track), math.sin(track))
    n = (-math.sin(track), math.cos(track))
    w_t, w_n = wind[0] * t[0] + wind[1] * t[1], wind[0] * n[0] + wind[1] * n[1]
    ratios = []
    for vh, sink in zip(env.horizontal_speed.tolist(), env.sink_rate.tolist(), strict=True):
        if abs(w_n) >= vh or sink - wind[2] <= 0.0:
            continue
        ground = math.sqrt(vh * vh - w_n * w_n) + w_t
        if ground > 0.0:
            ratios.append(ground / (sink - wind[2]))
    return (min(ratios), max(ratios)) if ratios else None


def first_infeasible(env: GlideEnvelope, wp: Array, wind: Array, margin: float
                     ) -> int | None:
    """Index of the first segment that cannot be flown, or None; skips (``assume``) cases within
    ``TIE`` of a range end."""
    for i in range(len(wp) - 1):
        dn, de, du = wp[i + 1] - wp[i]
        length = math.hypot(dn, de)
        track = math.atan2(de, dn)
        rng = ground_range(env, track, wind)
        if rng is None:
            return i
        lo, hi = rng[0] * (1.0 + margin), rng[1] * (1.0 - margin)
        need = length / -du
        assume(abs(need - lo) > TIE * lo and abs(need - hi) > TIE * hi)
        if not lo <= need <= hi:
            return i
    return None


# ---------------------------------------------------------------------------- strategies
winds = st.builds(lambda s, a, up: np.array([s * math.cos(a), s * math.sin(a), up]),
                  st.floats(0.0, 12.0), st.floats(0.0, 2.0 * math.pi), st.floats(-0.5, 0.5))
segments = st.tuples(st.floats(0.0, 300.0), st.floats(0.0, 2.0 * math.pi),
                     st.floats(0.5, 6.0), st.floats(0.1, 50.0))


def build(top: float, segs: list[tuple[float, float, float, float]]) -> Array:
    """Waypoints from (length, track, glide ratio, drop if the length is 0) per segment."""
    pts = [np.array([0.0, 0.0, top])]
    for length, track, glide, drop in segs:
        du = length / glide if length > 0.0 else drop
        pts.append(pts[-1] + np.array([length * math.cos(track), length * math.sin(track),
                                       -max(du, 1e-3)]))
    return np.array(pts)


# ---------------------------------------------------------------------------- properties
@PROPERTY
@given(top=st.floats(50.0, 500.0), segs=st.lists(segments, min_size=1, max_size=5),
       wind=st.one_of(st.none(), winds), margin=st.floats(0.0, 0.2))
def test_validate_accepts_exactly_the_feasible_paths(envelope: GlideEnvelope, top: float,
                                                     segs: list[Any], wind: Array | None,
                                                     margin: float) -> None:
    wp = build(top, segs)
    path = PathDatabase(wp)
    bad = first_infeasible(envelope, wp, np.zeros(3) if wind is None else wind, margin)
    event("feasible" if bad is None else "infeasible")
    assert path.is_feasible(envelope, wind, margin) is (bad is None)
    if bad is not None:
        with pytest.raises(GuidanceError, match=rf"^segment {bad}[ :]"):
            path.validate(envelope, wind, margin)


@PROPERTY
@given(top=st.floats(100.0, 500.0),
       segs=st.lists(st.tuples(st.floats(1.0, 300.0), st.floats(0.0, 2.0 * math.pi),
                               st.floats(-0.3, 1.3)), min_size=1, max_size=4),
       wind=winds, margin=st.floats(0.0, 0.1))
def test_validate_accepts_exactly_the_feasible_paths_near_the_range(
        envelope: GlideEnvelope, top: float, segs: list[tuple[float, float, float]],
        wind: Array, margin: float) -> None:
    """As above, with each segment's glide ratio drawn at ``lo + u (hi - lo)`` of its
    unmargined range, ``u`` in [-0.3, 1.3], so that both outcomes are common."""
    built = []
    for length, track, u in segs:
        rng = ground_range(envelope, track, wind)
        glide = 2.5 if rng is None else rng[0] + u * (rng[1] - rng[0])
        built.append((length, track, max(glide, 0.05), 0.0))
    wp = build(top, built)
    path = PathDatabase(wp)
    bad = first_infeasible(envelope, wp, wind, margin)
    event("feasible" if bad is None else "infeasible")
    assert path.is_feasible(envelope, wind, margin) is (bad is None)
    if bad is not None:
        with pytest.raises(GuidanceError, match=rf"^segment {bad}[ :]"):
            path.validate(envelope, wind, margin)


@PROPERTY
@given(top=st.floats(100.0, 500.0),
       segs=st.lists(st.tuples(st.floats(1.0, 300.0), st.floats(0.0, 2.0 * math.pi),
                               st.floats(0.01, 0.99)), min_size=1, max_size=6),
       speed=st.floats(0.0, 5.0), wind_dir=st.floats(0.0, 2.0 * math.pi),
       margin=st.floats(0.0, 0.05), out=st.data())
def test_paths_inside_the_range_validate_and_one_segment_outside_is_named(
        envelope: GlideEnvelope, top: float, segs: list[tuple[float, float, float]],
        speed: float, wind_dir: float, margin: float, out: Any) -> None:
    """Every segment at a fraction ``u`` in (0, 1) of its margined range: accepted. Then one
    segment pushed beyond either end: rejected, naming that segment, its required ratio and
    its range."""
    wind = np.array([speed * math.cos(wind_dir), speed * math.sin(wind_dir), 0.0])
    glides = []
    for _, track, u in segs:
        rng = ground_range(envelope, track, wind)
        assert rng is not None  # 5 m/s is below every horizontal airspeed (>= 5.44 m/s)
        lo, hi = rng[0] * (1.0 + margin), rng[1] * (1.0 - margin)
        assume(hi > lo * (1.0 + 1e-6))
        glides.append((lo, hi, lo + u * (hi - lo)))
    wp = build(top, [(L, c, g, 0.0) for (L, c, _), (_, _, g) in zip(segs, glides, strict=True)])
    PathDatabase(wp).validate(envelope, wind, margin)
    k = out.draw(st.integers(0, len(segs) - 1), label="segment pushed out")
    factor = out.draw(st.one_of(st.floats(0.3, 0.99), st.floats(1.01, 3.0)), label="factor")
    lo, hi, _ = glides[k]
    new_g = lo * factor if factor < 1.0 else hi * factor
    changed = [(L, c, g, 0.0) for (L, c, _), (_, _, g) in zip(segs, glides, strict=True)]
    changed[k] = (changed[k][0], changed[k][1], new_g, 0.0)
    with pytest.raises(GuidanceError, match=rf"^segment {k} \(track [0-9.]+ deg\): expected a "
                                            rf"required glide ratio in \[[0-9.]+, [0-9.]+\] in "
                                            rf"wind .* m/s, got [0-9.]+$"):
        PathDatabase(build(top, changed)).validate(envelope, wind, margin)


@PROPERTY
@given(top=st.floats(50.0, 500.0), segs=st.lists(segments, min_size=1, max_size=5),
       frac=st.floats(0.0, 1.0))
def test_gamma_is_the_path_point_at_each_altitude(top: float, segs: list[Any],
                                                  frac: float) -> None:
    wp = build(top, segs)
    path = PathDatabase(wp)
    for point in wp:  # the waypoints themselves
        np.testing.assert_allclose(path.point_at(point[2]), point, atol=1e-9 * top)
    h = path.bottom + frac * (path.top - path.bottom)
    p = path.point_at(h)
    assert p[2] == pytest.approx(h, abs=1e-9 * top)
    i = path.segment_at(h)
    a, b = wp[i], wp[i + 1]
    s = (a[2] - h) / (a[2] - b[2])
    np.testing.assert_allclose(p, a + s * (b - a), atol=1e-9 * top)
    np.testing.assert_allclose(path.point_at(path.top + 10.0), wp[0])  # clipped above
    np.testing.assert_allclose(path.point_at(path.bottom - 10.0), wp[-1])  # and below


@PROPERTY
@given(top=st.floats(50.0, 500.0), segs=st.lists(segments, min_size=1, max_size=5),
       q=st.tuples(st.floats(-500.0, 500.0), st.floats(-500.0, 500.0)))
def test_locate_finds_the_closest_point(top: float, segs: list[Any],
                                        q: tuple[float, float]) -> None:
    path = PathDatabase(build(top, segs))
    here = path.locate([q[0], q[1], 0.0])
    dense = path.sample(0.5)
    best = float(np.hypot(*(dense[:, :2] - np.array(q)).T).min())
    dist = float(np.hypot(*(here.point[:2] - np.array(q))))
    assert dist <= best + 1e-9
    assert abs(here.cross) <= dist + 1e-9
    assert 0.0 <= here.along <= path.length() + 1e-9


# ---------------------------------------------------------------------------- error branches
WP = np.array([[0.0, 0.0, 100.0], [100.0, 0.0, 60.0], [100.0, 100.0, 20.0]])

ERRORS = [
    pytest.param(lambda: PathDatabase(np.zeros(3)), r"waypoints: expected a \(K >= 2, 3\) array "
                 r"of N, E, U in m, got shape \(3,\)", id="one-dimensional"),
    pytest.param(lambda: PathDatabase(np.zeros((1, 3))), r"got shape \(1, 3\)", id="one-point"),
    pytest.param(lambda: PathDatabase(np.zeros((3, 2))), r"got shape \(3, 2\)", id="two-columns"),
    pytest.param(lambda: PathDatabase(np.array([[0, 0, 10.0], [1, 0, math.nan]])),
                 r"waypoints: expected finite values", id="nan"),
    pytest.param(lambda: PathDatabase(np.array([[0, 0, 10.0], [1, 0, 10.0]])),
                 r"segment 0: expected the altitude to decrease strictly \(one point per "
                 r"altitude\), got 10\.000 m -> 10\.000 m", id="level-segment"),
    pytest.param(lambda: PathDatabase(np.array([[0, 0, 10.0], [1, 0, 5.0], [2, 0, 6.0]])),
                 r"segment 1: expected the altitude to decrease strictly.*5\.000 m -> 6\.000 m",
                 id="climbing-segment"),
    pytest.param(lambda: PathDatabase.from_segments([]),
                 r"segments: expected at least one \(start, end\) pair, got none",
                 id="no-segments"),
    pytest.param(lambda: PathDatabase.from_segments([([0, 0, 10], [1, 0])]),
                 r"segment 0: expected two \[N, E, U\] points, got shapes \(3,\) and \(2,\)",
                 id="segment-shape"),
    pytest.param(lambda: PathDatabase.from_segments([([0, 0, 10], [10, 0, 5]),
                                                     ([10, 2, 5], [20, 0, 1])]),
                 r"segment 1: expected it to start where segment 0 ends \[10\.0, 0\.0, 5\.0\], "
                 r"got \[10\.0, 2\.0, 5\.0\] \(a 2\.000 m discontinuity\)", id="gap"),
    pytest.param(lambda: PathDatabase(WP).point_at(math.nan),
                 r"altitude: expected a finite value in m, got nan", id="point-at-nan"),
    pytest.param(lambda: PathDatabase(WP).sample(0.0), r"spacing: expected > 0 m, got 0",
                 id="sample-spacing"),
    pytest.param(lambda: PathDatabase(WP).locate([0.0, 1.0]),
                 r"position: expected 3 finite values N, E, U in m", id="locate-two-values"),
    pytest.param(lambda: PathDatabase(WP).locate([0.0, math.inf, 1.0]),
                 r"position: expected 3 finite values", id="locate-inf"),
]


@pytest.mark.parametrize(("call", "match"), ERRORS)
def test_errors(call: Any, match: str) -> None:
    with pytest.raises(GuidanceError, match=match):
        call()


VALIDATE = [
    pytest.param(np.array([[0, 0, 100.0], [100, 0, 60.0], [200, 0, 59.0]]), None, 0.0,
                 r"^segment 1 \(track 0\.0 deg\): expected a required glide ratio in "
                 r"\[2\.112, 2\.834\] in still air, got 100\.000$", id="too-shallow"),
    pytest.param(np.array([[0, 0, 100.0], [10, 0, 60.0]]), None, 0.0,
                 r"^segment 0 .*got 0\.250$", id="too-steep"),
    pytest.param(np.array([[0, 0, 100.0], [0, 100, 60.0]]), [0.0, 0.0, 0.0], 0.1, None,
                 id="inside-with-margin"),  # 2.5 in [2.324, 2.550]
    pytest.param(np.array([[0, 0, 100.0], [0, 100, 60.0]]), [0.0, 0.0, 0.0], 0.12,
                 r"^segment 0 .*\[2\.366, 2\.494\] in wind \[0\.0, 0\.0, 0\.0\] m/s, "
                 r"got 2\.500$", id="outside-with-margin"),
    pytest.param(np.array([[0, 0, 100.0], [100, 0, 60.0]]), [-9.5, 0.0, 0.0], 0.0,
                 r"^segment 0: track 0\.0 deg: expected a brake setting that holds it in the "
                 r"wind \[-9\.5, 0\.0, 0\.0\] m/s, got none", id="headwind-above-airspeed"),
    pytest.param(np.array([[0, 0, 100.0], [0, 0, 60.0]]), None, 0.0,
                 r"^segment 0 .*got 0\.000$", id="vertical-segment"),
]


@pytest.mark.parametrize(("wp", "wind", "margin", "match"), VALIDATE)
def test_validate_branches(envelope: GlideEnvelope, wp: Array, wind: list[float] | None,
                           margin: float, match: str | None) -> None:
    path = PathDatabase(wp)
    if match is None:  # feasible
        path.validate(envelope, wind, margin)
        assert path.is_feasible(envelope, wind, margin)
        return
    with pytest.raises(GuidanceError, match=match):
        path.validate(envelope, wind, margin)
    assert not path.is_feasible(envelope, wind, margin)


# ---------------------------------------------------------------------------- geometry
GEOMETRY = [
    pytest.param(WP, [100.0, 100.0], [0.0, 90.0], [2.5, 2.5], id="dogleg"),
    pytest.param(np.array([[0, 0, 30.0], [-30, -40, 10.0]]), [50.0], [233.1301], [2.5],
                 id="south-west"),
    pytest.param(np.array([[5, 5, 30.0], [5, 5, 10.0]]), [0.0], [0.0], [0.0], id="vertical"),
]


@pytest.mark.parametrize(("wp", "lengths", "tracks_deg", "glides"), GEOMETRY)
def test_segment_numbers(wp: Array, lengths: list[float], tracks_deg: list[float],
                         glides: list[float]) -> None:
    path = PathDatabase(wp)
    np.testing.assert_allclose(path.segment_lengths(), lengths, err_msg="lengths")
    np.testing.assert_allclose(np.degrees(path.segment_tracks()) % 360.0, tracks_deg,
                               atol=1e-4, err_msg="tracks")
    np.testing.assert_allclose(path.required_glide_ratios(), glides, err_msg="glide ratios")
    assert path.length() == pytest.approx(sum(lengths))
    d = path.to_dict()
    assert d["waypoints"] == np.asarray(wp, dtype=float).tolist()
    assert [s["index"] for s in d["segments"]] == list(range(len(lengths)))


def test_locate_reports_the_errors() -> None:
    path = PathDatabase(WP)
    here = path.locate([50.0, -10.0, 90.0])  # 10 m left of the northbound first segment
    assert here.segment == 0 and here.along == pytest.approx(50.0)
    assert here.cross == pytest.approx(-10.0)
    assert here.altitude_error == pytest.approx(90.0 - 80.0)
    assert math.degrees(here.track) == pytest.approx(0.0)
    right = path.locate([90.0, 50.0, 0.0])  # 10 m right (south) of the eastbound second one
    assert right.segment == 1 and right.along == pytest.approx(150.0)
    assert right.cross == pytest.approx(10.0)


def test_waypoints_are_read_only() -> None:
    path = PathDatabase(WP.copy())
    with pytest.raises(ValueError, match="read-only"):
        path.waypoints[0, 0] = 1.0


def test_lengths_ahead_of_a_path_point() -> None:
    p = PathDatabase(np.array([[0.0, 0.0, 30.0], [10.0, 0.0, 25.0], [10.0, 20.0, 15.0],
                               [-20.0, 20.0, 0.0]]))  # segments of 10, 20 and 30 m
    np.testing.assert_allclose(p.lengths_ahead(15.0), [0.0, 15.0, 30.0], atol=1e-12)
    np.testing.assert_allclose(p.lengths_ahead(-1.0), [10.0, 20.0, 30.0], atol=1e-12)
    np.testing.assert_allclose(p.lengths_ahead(60.0), [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p.lengths_ahead(100.0), [0.0, 0.0, 0.0], atol=1e-12)


def test_ground_speeds_are_the_wind_triangle_of_each_track_and_airspeed() -> None:
    from mpc_parafoil.errors import GuidanceError
    from mpc_parafoil.guidance.envelope import ground_speeds, wind_triangle

    tracks, speeds, wind = np.linspace(-3.0, 3.0, 13), np.array([3.0, 6.0, 9.0]), [4.0, -2.0]
    vg, holds = ground_speeds(tracks, np.array(wind), speeds)
    for i, chi in enumerate(tracks):
        for k, v in enumerate(speeds):
            try:
                expected = wind_triangle(float(chi), wind, float(v))[1]
            except GuidanceError:
                assert not holds[i, k]
                continue
            assert holds[i, k]
            assert vg[i, k] == pytest.approx(expected, rel=1e-12)
