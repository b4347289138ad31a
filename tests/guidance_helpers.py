"""A point-mass glider and closed loops around the guidance, shared by the guidance tests.

The glider
    State ``[N, E, U, psi]`` (m NEU, rad). Horizontal airspeed ``V_h`` and still-air sink rate
    are constants, taken from a trim of the model (warg-2006 ``rigid6`` at ``delta_s = 0``:
    9.29 m/s and 3.36 m/s). The heading follows the command exactly (``heading_lag = 0``) or
    through a first-order lag ``tau psi' = psi_cmd - psi`` (``heading_lag = tau`` s, exact
    exponential per step). Position integrates ``V_h [cos psi, sin psi] + [w_N, w_E]`` and
    altitude ``-sink + w_U`` (midpoint rule in ``psi``; exact when the heading is held).

It has no turn-rate limit and no brake: what it tests is the geometry of the guidance (does the
command lead onto the path and along it to the end, is the wind triangle right), not the
vehicle's ability to turn.

``python tests/guidance_helpers.py`` prints the comparison of the heading-reference methods
quoted in docs/guidance.md.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.guidance.lookahead import LookaheadSettings, PathGeometry, lookahead_command
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.reference import heading_reference
from mpc_parafoil.world.navigation import Estimate

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PointMassGlider:
    """Constant-airspeed, constant-sink glider whose heading follows a command.

    Attributes
    ----------
    horizontal_airspeed : float
        m/s.
    sink_rate : float
        Still-air sink rate, m/s, positive down.
    heading_lag : float
        Time constant of the heading response, s (0: the heading equals the command).
    """

    horizontal_airspeed: float
    sink_rate: float
    heading_lag: float = 0.0

    @classmethod
    def from_trim(cls, trim_point: object, heading_lag: float = 0.0) -> PointMassGlider:
        """From a :class:`~mpc_parafoil.analysis.trim.TrimPoint` (its horizontal speed and sink)."""
        return cls(float(trim_point.horizontal_speed),  # type: ignore[attr-defined]
                   float(trim_point.sink_rate), heading_lag)  # type: ignore[attr-defined]

    def step(self, state: Array, heading_command: float, wind: Array, dt: float) -> Array:
        """State after ``dt`` s with the command held."""
        n, e, u, psi = state
        if self.heading_lag > 0.0:
            psi_new = heading_command + (psi - heading_command) * math.exp(-dt / self.heading_lag)
            psi_mid = heading_command + (psi - heading_command) * math.exp(
                -0.5 * dt / self.heading_lag)
        else:
            psi_new = psi_mid = heading_command
        v = self.horizontal_airspeed
        return np.array([n + dt * (v * math.cos(psi_mid) + wind[0]),
                         e + dt * (v * math.sin(psi_mid) + wind[1]),
                         u + dt * (-self.sink_rate + wind[2]), psi_new])

    def ground_glide_ratio(self, track: float, wind: Array) -> float:
        """Ground glide ratio along ``track`` (rad) in ``wind`` (NEU m/s)."""
        _, vg = wind_triangle(track, wind, self.horizontal_airspeed)
        return vg / (self.sink_rate - wind[2])


def estimate_of(t: float, state: Array, wind: Array) -> Estimate:
    """The :class:`Estimate` a perfect navigation would give for the glider's state."""
    x = np.zeros(12)
    x[0:3] = state[0:3]
    x[5] = state[3]
    return Estimate(t=t, x=x, wind=np.asarray(wind, dtype=float), gyro_bias=np.zeros(3),
                    covariance=np.eye(17))


def matched_path(ne_points: npt.ArrayLike, top: float, glider: PointMassGlider,
                 wind: Array, margin: float = 0.0) -> PathDatabase:
    """Path through horizontal points whose every segment has the glider's ground glide ratio
    in ``wind`` divided by ``1 + margin`` (``margin > 0``: the glider has range to spare)."""
    pts = np.asarray(ne_points, dtype=float)
    u = [top]
    for a, b in itertools.pairwise(pts):
        d = b - a
        g = glider.ground_glide_ratio(math.atan2(d[1], d[0]), wind) / (1.0 + margin)
        u.append(u[-1] - float(np.hypot(*d)) / g)
    return PathDatabase(np.column_stack([pts, u]))


def circle_points(radius: float, n: int = 72, turns: float = 1.0,
                  centre: tuple[float, float] = (0.0, 0.0)) -> Array:
    """``n * turns + 1`` points clockwise (right turns) round a circle, starting north of it."""
    a = np.linspace(0.0, 2.0 * math.pi * turns, round(n * turns) + 1)
    # start at the west side heading north: N = c + R sin(a), E = c - R cos(a)
    return np.column_stack([centre[0] + radius * np.sin(a), centre[1] - radius * np.cos(a)])


def offset_start(path: PathDatabase, offset: float, heading: float | None = None) -> Array:
    """Glider state at the path's start, ``offset`` m to the right of it, at its altitude,
    heading along its first segment unless given."""
    wp = path.waypoints
    chi = float(path.segment_tracks()[0])
    n_hat = np.array([-math.sin(chi), math.cos(chi)])
    ne = wp[0, :2] + offset * n_hat
    return np.array([ne[0], ne[1], wp[0, 2], chi if heading is None else heading])


@dataclass(frozen=True)
class Flight:
    """A closed-loop flight of the glider.

    Attributes
    ----------
    t : (M,) array
        s.
    states : (M, 4) array
        ``[N, E, U, psi]``.
    commands : (M,) array
        Heading command in force from each time, rad.
    cross_track : (M,) array
        m, positive right.
    end_miss : float
        Horizontal distance from the path's last waypoint when the glider passes its altitude,
        m.
    """

    t: Array
    states: Array
    commands: Array
    cross_track: Array
    end_miss: float

    def along(self, path: PathDatabase) -> Array:
        """Distance along the path of the closest point at each time, m."""
        geo = PathGeometry(path)
        return np.array([geo.locate_by_altitude(p[:3], 25.0).along for p in self.states])

    def end_pass(self, path: PathDatabase) -> float:
        """Closest horizontal approach to the path's last waypoint, m."""
        return float(np.hypot(*(self.states[:, :2] - path.waypoints[-1, :2]).T).min())

    def capture_time(self, tol: float) -> float:
        """First time with ``|cross_track| <= tol`` (``inf`` if never), s."""
        ok = np.flatnonzero(np.abs(self.cross_track) <= tol)
        return float(self.t[ok[0]]) if ok.size else math.inf

    def overshoot(self, path: PathDatabase) -> float:
        """Largest cross-track error on the other side of the path from the start, m, until
        the glider is within 40 m of the end of the path."""
        before = self.along(path) < PathGeometry(path).length - 40.0
        side = 1.0 if self.cross_track[0] >= 0.0 else -1.0
        return float(max(0.0, float(np.max(-side * self.cross_track[before]))))


def fly(glider: PointMassGlider, path: PathDatabase, start: Array, wind: Array,
        command: Callable[[float, Array], float], dt: float = 0.1, update: float = 0.1
        ) -> Flight:
    """Fly until the glider passes the path's last altitude, the command re-evaluated every
    ``update`` s (a multiple of ``dt``) and held in between."""
    w = np.asarray(wind, dtype=float)
    every = max(1, round(update / dt))
    state = np.asarray(start, dtype=float).copy()
    ts, states, cmds, cross = [], [], [], []
    t, k, cmd = 0.0, 0, float(state[3])
    s_prev = 0.0
    window = 25.0 * max(float(path.required_glide_ratios().max()), 1.0)
    end = path.waypoints[-1]
    geo = PathGeometry(path)
    miss = math.nan
    while True:
        if k % every == 0:
            cmd = command(t, state)
        here = geo.locate_near(state[:3], s_prev - window, s_prev + window)
        s_prev = here.along
        ts.append(t)
        states.append(state.copy())
        cmds.append(cmd)
        cross.append(here.cross)
        new = glider.step(state, cmd, w, dt)
        if new[2] <= end[2]:
            f = (state[2] - end[2]) / (state[2] - new[2])
            at = state[:2] + f * (new[:2] - state[:2])
            miss = float(np.hypot(*(at - end[:2])))
            break
        state, t, k = new, t + dt, k + 1
        if t > 3600.0:  # pragma: no cover - a bug in the guidance, not a result
            raise RuntimeError("flight did not reach the path's last altitude in an hour")
    return Flight(np.array(ts), np.array(states), np.array(cmds), np.array(cross), miss)


def fly_lookahead(glider: PointMassGlider, path: PathDatabase, start: Array, wind: Array,
                  settings: LookaheadSettings | None = None, dt: float = 0.1) -> Flight:
    """The glider following :func:`lookahead_command` every ``dt`` (perfect navigation)."""
    def command(t: float, state: Array) -> float:
        return lookahead_command(path, estimate_of(t, state, wind), wind, settings,
                                 glider.horizontal_airspeed).heading
    return fly(glider, path, start, wind, command, dt=dt, update=dt)


def fly_reference(glider: PointMassGlider, path: PathDatabase, start: Array, wind: Array,
                  method: str, dt_ref: float = 1.0, n: int = 10, dt: float = 0.1,
                  max_turn_rate: float | None = None, follower: str = "hold") -> Flight:
    """The glider following the first element ``psi_d[1]`` of :func:`heading_reference`,
    re-computed each ``dt_ref`` s.

    ``follower="hold"`` commands ``psi_d[1]`` and holds it; ``"deadbeat"`` commands the
    heading that brings the lagged heading to ``psi_d[1]`` at the next update,
    ``(psi_d[1] - a psi) / (1 - a)`` with ``a = exp(-dt_ref / tau)``: what an unconstrained
    heading MPC with no input weight does on a first-order-lag model.
    """
    a = math.exp(-dt_ref / glider.heading_lag) if glider.heading_lag > 0.0 else 0.0

    def command(t: float, state: Array) -> float:
        ref = heading_reference(path, estimate_of(t, state, wind), wind,
                                glider.horizontal_airspeed, dt_ref, n,
                                method=method,  # type: ignore[arg-type]
                                max_turn_rate=max_turn_rate)
        if follower == "deadbeat":
            return float((ref.heading[0] - a * state[3]) / (1.0 - a))
        return float(ref.heading[0])
    return fly(glider, path, start, wind, command, dt=dt, update=dt_ref)


def smoothness(headings: Array, dt: float) -> dict[str, float]:
    """Max heading rate and RMS heading acceleration of a sequence ``dt`` apart (deg/s, deg/s^2)."""
    h = np.asarray(headings, dtype=float)
    rate = np.diff(h) / dt
    acc = np.diff(h, 2) / dt**2 if h.size > 2 else np.zeros(1)
    return {"max_rate_deg_s": float(np.degrees(np.abs(rate).max())),
            "rms_acc_deg_s2": float(np.degrees(np.sqrt(np.mean(acc**2))))}


# ---------------------------------------------------------------------- the method comparison
def scenarios(glider: PointMassGlider) -> dict[str, tuple[PathDatabase, Array]]:
    """Paths and winds of the comparison (each started 20 m right of the path); every path has
    5 % less glide ratio than the glider in that wind (range to spare)."""
    calm = np.zeros(3)
    cross = np.array([0.0, -3.0, 0.0])  # 3 m/s from the east: a crosswind on a northbound track
    dogleg = [(0.0, 0.0), (250.0, 0.0), (400.0, 150.0), (400.0, 400.0)]
    straight = [(0.0, 0.0), (600.0, 0.0)]
    m = 0.05
    return {
        "straight, calm": (matched_path(straight, 300.0, glider, calm, m), calm),
        "straight, 3 m/s cross": (matched_path(straight, 300.0, glider, cross, m), cross),
        "dogleg, 3 m/s cross": (matched_path(dogleg, 300.0, glider, cross, m), cross),
        "circle R=100 m, 3 m/s": (matched_path(circle_points(100.0), 300.0, glider, cross, m),
                                  cross),
    }


VARIANTS: tuple[tuple[str, str, bool], ...] = (
    ("pursuit", "pursuit", False),
    ("lagrange", "lagrange", False),
    ("pursuit, rate-limited", "pursuit", True),
)


def compare_methods(glider: PointMassGlider, max_turn_rate: float, offset: float = 20.0
                    ) -> list[dict[str, object]]:
    """Both heading-reference methods (and pursuit limited to ``max_turn_rate`` rad/s) on
    every scenario: the first horizon (1 s x 10) from ``offset`` m right of the path, and the
    closed loop of the glider following ``psi_d[1]`` held for each second."""
    rows: list[dict[str, object]] = []
    for name, (path, wind) in scenarios(glider).items():
        start = offset_start(path, offset)
        for label, method, limited in VARIANTS:
            rate = max_turn_rate if limited else None
            ref = heading_reference(path, estimate_of(0.0, start, wind), wind,
                                    glider.horizontal_airspeed, 1.0, 10,
                                    method=method,  # type: ignore[arg-type]
                                    max_turn_rate=rate)
            seq = np.concatenate([[start[3]], ref.heading])
            row: dict[str, object] = {
                "scenario": name, "method": label,
                **{f"ref_{k}": v for k, v in smoothness(seq, 1.0).items()},
                "ref_cross_at_10s_m": float(ref.cross_track[-1]),
            }
            for follower in ("hold", "deadbeat"):
                flight = fly_reference(glider, path, start, wind, method, max_turn_rate=rate,
                                       follower=follower)
                along = flight.along(path)
                late = (flight.t > 30.0) & (along < PathGeometry(path).length - 40.0)
                row.update({
                    f"{follower}_capture_1m_s": flight.capture_time(1.0),
                    f"{follower}_overshoot_m": flight.overshoot(path),
                    f"{follower}_rms_cross_after_30s_m": float(np.sqrt(np.mean(
                        flight.cross_track[late]**2))),
                    f"{follower}_end_pass_m": flight.end_pass(path),
                })
            rows.append(row)
    return rows


def lookahead_rows(glider: PointMassGlider, offset: float = 20.0) -> list[dict[str, object]]:
    """The glider following :func:`lookahead_command` at 10 Hz from ``offset`` m to either side
    of the straight and dogleg paths (5 % range to spare), calm and in a 3 m/s crosswind."""
    cross = np.array([0.0, -3.0, 0.0])
    rows: list[dict[str, object]] = []
    for pname, pts in (("straight", [(0.0, 0.0), (600.0, 0.0)]),
                       ("dogleg", [(0.0, 0.0), (250.0, 0.0), (400.0, 150.0), (400.0, 400.0)])):
        for wname, w in (("calm", np.zeros(3)), ("3 m/s cross", cross)):
            for side in (1.0, -1.0):
                if wname == "calm" and side < 0:
                    continue  # symmetric
                path = matched_path(pts, 300.0, glider, w, 0.05)
                flight = fly_lookahead(glider, path, offset_start(path, side * offset), w)
                along = flight.along(path)
                late = (flight.t > 30.0) & (along < PathGeometry(path).length - 40.0)
                rows.append({
                    "path": pname, "wind": wname, "offset_m": side * offset,
                    "capture_1m_s": flight.capture_time(1.0),
                    "max_cross_after_30s_m": float(np.abs(flight.cross_track[late]).max()),
                    "end_pass_m": flight.end_pass(path),
                    "end_miss_m": flight.end_miss,
                })
    return rows


def warg_glider(heading_lag: float = 1.0) -> PointMassGlider:
    """The glider of the warg-2006 rigid6 straight-glide trim at zero brake."""
    from mpc_parafoil import build_model, load_vehicle, trim

    tp = trim(build_model(load_vehicle("warg-2006"), "rigid6"), 0.0)
    return PointMassGlider.from_trim(tp, heading_lag)


def warg_max_turn_rate() -> float:
    """Largest still-air turn rate of warg-2006 rigid6 at zero symmetric brake, rad/s."""
    from mpc_parafoil import build_model, load_vehicle
    from mpc_parafoil.analysis.polar import turn_performance

    return turn_performance(build_model(load_vehicle("warg-2006"), "rigid6")).max_turn_rate()


def main(argv: Sequence[str] = ()) -> int:
    """Print the method comparison as a markdown table (``--lag0`` for a glider whose heading
    follows exactly, ``--lookahead`` for the lookahead-command flights instead, ``--json`` for
    JSON)."""
    glider = warg_glider(0.0 if "--lag0" in argv else 1.0)
    rate = warg_max_turn_rate()
    rows = lookahead_rows(glider) if "--lookahead" in argv else compare_methods(glider, rate)
    if "--json" in argv:
        print(json.dumps(rows, indent=1))
        return 0
    cols = list(rows[0])
    print(f"glider: V_h = {glider.horizontal_airspeed:.3f} m/s, sink = {glider.sink_rate:.3f} "
          f"m/s, heading lag {glider.heading_lag} s, rate limit {math.degrees(rate):.1f} deg/s; "
          f"python tests/{Path(__file__).name} {' '.join(argv)}")
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(f"{v:.2f}" if isinstance(v, float) else str(v)
                                for v in r.values()) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
