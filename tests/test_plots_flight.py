"""Drop figures: files written, every target kind, one and several logs, validation branches.

The logs are synthetic (a straight glide north into a south-facing facade, built here in a few
lines), so that the tests need no model build and run in seconds; their geometry is exact, so
the window offsets drawn can be checked against :meth:`WindowTarget.crossing`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from PIL import Image

from mpc_parafoil.flight.loop import FlightLog
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import GroundTarget, WindowTarget
from mpc_parafoil.plots import PlotError
from mpc_parafoil.plots.drop_scene import Frame
from mpc_parafoil.plots.flight import DROP_FIGURE_NAMES, plot_drop

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
WINDOW = WindowTarget(centre=np.array([0.0, 0.0, 10.0]), normal_deg=180.0)
GROUND = GroundTarget(position=np.array([40.0, 0.0, 0.0]))
PATH = PathDatabase(np.array([[-120.0, 0.0, 70.0], [0.0, 0.0, 10.0], [40.0, 0.0, -10.0]]))


def synthetic_log(lateral: float = 0.0, vertical: float = 0.0, *, seed: int = 0,
                  estimated: bool = False, troubled: bool = False, t_end: float = 22.0,
                  dt: float = 0.05) -> FlightLog:
    """A glide north at 5.5 m/s, sinking 2.75 m/s, weaving east and west, that crosses the
    facade plane ``north = 0`` of :data:`WINDOW` at ``t = 120 / 5.5`` s, ``lateral`` m east of
    the window centre (to the right, looking in from the south) and ``vertical`` m above it."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    t_cross = 120.0 / 5.5
    weave = 2.0 * np.sin(0.4 * t) * np.exp(-0.1 * t)
    x = np.zeros((t.size, 12))
    x[:, 0] = -120.0 + 5.5 * t
    x[:, 1] = lateral + weave - weave[np.argmin(np.abs(t - t_cross))]
    x[:, 2] = 10.0 + vertical + 2.75 * (t_cross - t)
    x[:, 5] = 0.15 * np.cos(0.4 * t) + 0.05 * rng.standard_normal(t.size)
    x[:, 6] = 5.4
    u_cmd = np.column_stack([0.5 + 0.1 * np.sin(0.2 * t), 0.2 * np.sin(0.4 * t)])
    u_cmd = np.round(u_cmd * 20.0) / 20.0  # held steps
    u = u_cmd + 0.01 * rng.standard_normal(u_cmd.shape)
    saturated = np.zeros((t.size, 2), dtype=bool)
    saturated[:10, 0] = True
    wind = np.tile([0.0, 3.66, 0.0], (t.size, 1)) + 0.2 * rng.standard_normal((t.size, 3))
    ctrl_t = t[::5]
    n = ctrl_t.size
    status, fallback = ["solved"] * n, ["none"] * n
    if troubled:
        status[7], fallback[7], status[12] = "max_iter", "shifted_plan", "solved_inaccurate"
    psi_c = np.interp(ctrl_t, t, x[:, 5])
    est_t = t[1::2] if estimated else np.zeros(0)
    return FlightLog(
        t=t, x=x, u_cmd=u_cmd, u=u, wind=wind, saturated=saturated,
        est_t=est_t, est_x=np.zeros((est_t.size, 12)),
        est_wind=np.tile([0.3, 3.0, 0.0], (est_t.size, 1)),
        ctrl_t=ctrl_t, solve_time=1e-4 * (2.0 + rng.random(n)),
        iterations=rng.integers(5, 40, n).astype(float), status=status, fallback=fallback,
        references={"heading_ref": psi_c + 0.05, "heading": psi_c,
                    "cross_track": np.interp(ctrl_t, t, x[:, 1]),
                    "altitude_error": 0.1 * np.sin(ctrl_t), "along": 5.5 * ctrl_t},
        end="facade",
        meta={"autopilot": "synthetic", "vehicle": "test", "formulation": "none",
              "navigation": "ekf" if estimated else "perfect"},
    )


def _check_pngs(files: list[Path], folder: Path, prefix: str = "") -> list[dict]:
    """Every figure written, in order, a PNG that decodes; their Description fields."""
    assert [f.name for f in files] == [f"{prefix}{s}.png" for s in DROP_FIGURE_NAMES]
    described = []
    for f in files:
        assert f.parent == folder and f.is_file(), f
        assert f.read_bytes()[:8] == PNG_MAGIC, f"{f.name} is not a PNG"
        with Image.open(f) as image:
            image.load()
            assert min(image.size) > 400, f"{f.name}: {image.size} pixels"
            assert np.ptp(np.asarray(image.convert("L"))) > 100, f"{f.name} looks blank"
            described.append(json.loads(image.text["Description"]))
    return described


@pytest.mark.parametrize(("logs", "target", "path"), [
    ({"lmpc": synthetic_log(0.3, -0.2)}, WINDOW, PATH),
    ({"lmpc": synthetic_log(0.3, -0.2, troubled=True),
      "pp": synthetic_log(-1.4, 0.6, seed=1, estimated=True)}, WINDOW, PATH),
    ({"lmpc": synthetic_log(), "pp": synthetic_log(seed=2, t_end=40.0)}, GROUND, None),
    ({"only": synthetic_log(estimated=True)}, None, PATH),
], ids=["window-one", "window-two", "ground-two", "no-target"])
def test_plot_drop_writes_six_pngs(tmp_path: Path, logs, target, path) -> None:
    files = plot_drop(logs, tmp_path / "out", target=target, path=path, prefix="d_")
    described = _check_pngs(files, tmp_path / "out", "d_")
    kind = None if target is None else target.to_dict()["kind"]
    for meta in described:
        assert sorted(meta["logs"]) == sorted(logs)
        assert (meta["target"] or {}).get("kind") == kind


def test_plot_drop_facade_not_reached(tmp_path: Path) -> None:
    """A drop that lands short of the facade is drawn with its nearest point, not a crossing."""
    short = synthetic_log(t_end=15.0)
    short.end = "ground"
    files = plot_drop({"short": short, "ok": synthetic_log(seed=3)}, tmp_path, target=WINDOW)
    _check_pngs(files, tmp_path)


@pytest.mark.parametrize(("lateral", "vertical"), [(0.0, 0.0), (0.3, -0.2), (-1.4, 0.6)],
                         ids=["centre", "inside", "outside"])
@pytest.mark.parametrize("normal_deg", [180.0, 90.0, 305.0], ids=["S", "E", "NW"])
def test_window_offsets_match_the_planner(lateral: float, vertical: float,
                                          normal_deg: float) -> None:
    """The offsets drawn on the facade plane are those of WindowTarget.crossing, whatever the
    facade's orientation (the synthetic glide rotated with it)."""
    log = synthetic_log(lateral, vertical)
    target = WindowTarget(centre=np.array([5.0, -3.0, 10.0]), normal_deg=normal_deg)
    rot = np.radians(normal_deg - 180.0)  # turn the log's south-facing frame onto the target
    c, s = np.cos(rot), np.sin(rot)
    ne = log.x[:, :2] @ np.array([[c, s], [-s, c]]) + target.centre[:2]
    points = np.column_stack([ne, log.x[:, 2]])
    expected = target.crossing(points)
    assert expected is not None
    offsets, crossed, _ = Frame(target).crossing(points)
    assert crossed
    assert_allclose(offsets[1:], [expected.lateral, expected.vertical], atol=1e-9,
                    err_msg="window offsets differ from WindowTarget.crossing")
    assert_allclose([expected.lateral, expected.vertical], [lateral, vertical], atol=0.02,
                    err_msg="synthetic log misses its intended crossing")


def _bad_log() -> FlightLog:
    log = synthetic_log()
    log.t, log.x = log.t[:1], log.x[:1]
    return log


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"logs": {}}, r"logs: expected at least one FlightLog, got none"),
    ({"logs": [synthetic_log()]}, r"logs: expected a dict of label -> FlightLog, got list"),
    ({"logs": {"a": "not a log"}}, r"log 'a': expected a FlightLog, got str"),
    ({"logs": {1: synthetic_log()}}, r"logs: expected str labels, got int"),
    ({"logs": {"a": _bad_log()}}, r"log 'a': expected at least 2 plant samples"),
    ({"target": (0.0, 0.0, 10.0)},
     r"target: expected a WindowTarget, a GroundTarget or None, got tuple"),
    ({"path": np.zeros((2, 3))}, r"path: expected a PathDatabase or None, got ndarray"),
    ({"out_dir": 42}, r"out_dir: expected a folder path \(str or Path\), got int"),
    ({"prefix": "a/b"}, r"prefix: expected a file-name fragment without path separators"),
], ids=["empty", "not-mapping", "not-log", "label", "short-log", "target", "path", "out-dir-type",
        "prefix"])
def test_plot_drop_rejects(tmp_path: Path, kwargs: dict, match: str) -> None:
    args = {"logs": {"a": synthetic_log()}, "out_dir": tmp_path, **kwargs}
    logs, out_dir = args.pop("logs"), args.pop("out_dir")
    with pytest.raises(PlotError, match=match):
        plot_drop(logs, out_dir, **args)
    assert not list(tmp_path.glob("*.png"))


def test_plot_drop_rejects_file_as_folder(tmp_path: Path) -> None:
    existing = tmp_path / "a_file"
    existing.write_text("x")
    with pytest.raises(PlotError, match=r"out_dir: expected a folder, got the existing file"):
        plot_drop({"a": synthetic_log()}, existing)
    with pytest.raises(PlotError, match=r"out_dir: expected a folder that can be created"):
        plot_drop({"a": synthetic_log()}, existing / "below")


def test_solver_figure_marks_failures_not_inexact_rti_steps() -> None:
    """``drop_solver``: a ``max_iter`` step is marked, a ``solved_inaccurate`` one (the rule of
    a real-time iteration) is not; the legend counts the steps per status."""
    from mpc_parafoil.plots.drop_histories import drop_solver
    from mpc_parafoil.plots.drop_scene import Scene

    log = synthetic_log(troubled=True)  # step 7 max_iter (with a fallback), 12 inaccurate
    fig = drop_solver(Scene({"nmpc": log}, WINDOW, PATH))
    tax = fig.axes[0]
    diamonds = [ln for ln in tax.get_lines() if ln.get_marker() == "D"]
    assert len(diamonds) == 1
    assert_allclose(diamonds[0].get_xdata(), [log.ctrl_t[7]])
    legend = fig.legends[0]
    texts = [t.get_text() for t in legend.get_texts()]
    n = log.ctrl_t.size
    assert f"{n - 2} solved, 1 max_iter, 1 solved_inaccurate (real-time iteration)" in texts[0]
    assert any(t.startswith("solver failure") for t in texts)


def test_facade_view_keeps_coinciding_crossings_visible() -> None:
    """Three crossings a centimetre apart: concentric markers of decreasing size, and their
    values in one legend instead of labels printed over each other."""
    from mpc_parafoil.plots.drop_maps import drop_top
    from mpc_parafoil.plots.drop_scene import Scene

    logs = {name: synthetic_log(0.01 * k, -0.01 * k, seed=k)
            for k, name in enumerate(("lmpc", "pp", "nmpc"))}
    fig = drop_top(Scene(logs, WINDOW, PATH))
    front = next(ax for ax in fig.axes if ax.get_title().startswith("facade plane"))
    sizes = [ln.get_markersize() for ln in front.get_lines()
             if ln.get_marker() == "o" and len(ln.get_xdata()) == 1]
    assert len(sizes) == 3 and sizes == sorted(sizes, reverse=True) and len(set(sizes)) == 3
    assert not front.texts  # no annotation beside the markers
    entries = [t.get_text() for t in front.get_legend().get_texts()]
    assert [e.split(":")[0] for e in entries] == ["lmpc", "pp", "nmpc"]
    assert entries[1] == "pp: +0.01, -0.01"
