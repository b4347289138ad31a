"""An independent reachability check: a point-mass trajectory optimisation (CasADi / IPOPT).

It answers "can the vehicle fly from this release to this target at all?" without the planner's
patterns: a point mass in a constant horizontal wind ``w`` with the states ``N, E, U, psi`` and
the controls brake ``b`` and turn rate ``r``,

.. math::

    \\dot N = V(b) \\cos\\psi + w_N, \\quad \\dot E = V(b) \\sin\\psi + w_E, \\quad
    \\dot U = -s(b) \\left(1 + k (r / r_{full})^2\\right), \\quad \\dot\\psi = r,

with ``V(b)``, ``s(b)`` cubic fits of the glide polar's straight-glide horizontal speed and sink,
``|r| <= fraction x`` the steady full-asymmetric-brake turn rate at ``b`` (capped at the
controllers' rate, :class:`~mpc_parafoil.guidance.turn_budget.TurnBudget` with no planner
margin), ``k`` the extra sink of the steady full-aileron turn (a cubic fit over brake of the
budget's ``turn_sink`` trims when it has them, else the turn performance's at its one
brake), ``0 <= b <=
max_brake``. It must reach the entry of a straight final of ``final_length`` on the target's
final track (a window's approach track; for a ground target a free track, flown at a free
brake ``b_f`` from the altitude ``final_length s(b_f) / V_g(b_f, chi)`` above the point) at
an altitude the final can be glided from with some brake, with the heading that holds the
final track, and keep ``facade_clearance`` outside a window's facade at every node.
Free final time, ``nodes`` intervals of RK4, several initial guesses (straight, S-turns, and the
orbits that burn the excess length at mid brake, either way; for a ground target each from the
final on the straight-in track, into the wind and square to the line either way); flyable when
IPOPT converges on any. Only the planner's margins are left out: no glide margin, no
turn-rate margin, brake free along the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.polar import GlidePolar, TurnPerformance
from mpc_parafoil.guidance._common import Array, _t, _vec3
from mpc_parafoil.guidance.targets import Target, WindowTarget
from mpc_parafoil.guidance.turn_budget import TurnBudget

if TYPE_CHECKING:
    from mpc_parafoil.model import ParafoilModel

__all__ = ["ReachabilityCheck", "ReachabilityResult", "default_check"]


@dataclass(frozen=True)
class ReachabilityResult:
    """Outcome of :meth:`ReachabilityCheck.check`.

    Attributes
    ----------
    flyable : bool
        IPOPT found a feasible trajectory.
    time : float
        Its duration to the final entry, s (NaN if none).
    guess : str
        The initial guess that converged (or ``""``).
    states : (4, nodes + 1) array or None
        ``N, E, U, psi`` of the trajectory.
    """

    flyable: bool
    time: float
    guess: str
    states: Array | None = None


class ReachabilityCheck:
    """Point-mass reachability on a vehicle's polar and turn limits (module docstring).

    Parameters
    ----------
    polar : GlidePolar
        Straight glides over symmetric brake.
    turns : TurnPerformance
        Steady turns at one brake (for the extra sink of a turn).
    budget : TurnBudget
        Steady full-aileron turn rates over brake; its ``fraction`` and ``controller_rate``
        bound ``|r|`` (its planner margin is not used).
    max_brake, final_length, facade_clearance : float
        Largest brake (0.75), final length (30 m), facade clearance (10 m).
    nodes : int
        RK4 intervals (40).
    """

    def __init__(self, polar: GlidePolar, turns: TurnPerformance, budget: TurnBudget,
                 max_brake: float = 0.75, final_length: float = 30.0,
                 facade_clearance: float = 10.0, nodes: int = 40) -> None:
        ds = np.asarray(polar.delta_s, dtype=float)
        self.max_brake, self.final_length = float(max_brake), float(final_length)
        self.clearance, self.nodes, self.budget = float(facade_clearance), int(nodes), budget
        self._v = np.polyfit(ds, np.asarray(polar.horizontal_speed, dtype=float), 3)
        self._s = np.polyfit(ds, np.asarray(polar.sink_rate, dtype=float), 3)
        sink = np.asarray(turns.sink_rate, dtype=float)
        self.k_turn = float(sink.max() / sink.min() - 1.0)
        deg = min(3, budget.delta_s.size - 1)
        self._r = np.polyfit(budget.delta_s, budget.steady_rate, deg)
        # the turn's extra sink over brake where the budget trimmed it, else the one brake's
        self._k = (np.polyfit(budget.delta_s, budget.turn_sink, deg)
                   if budget.turn_sink is not None else np.array([self.k_turn]))
        grid = np.linspace(0.0, self.max_brake, 31)
        self.speeds, self.sinks = np.polyval(self._v, grid), np.polyval(self._s, grid)
        self._solvers: dict[bool, tuple[ca.Function, tuple[list[float], list[float]]]] = {}

    # ------------------------------------------------------------------ model pieces
    def _f(self, x: ca.SX, u: ca.SX, w: Any) -> ca.SX:
        b, r = u[0], u[1]
        v, s = ca.polyval(ca.DM(self._v), b), ca.polyval(ca.DM(self._s), b)
        full = ca.polyval(ca.DM(self._r), b)
        k = ca.polyval(ca.DM(self._k), b)
        return ca.vertcat(v * ca.cos(x[3]) + w[0], v * ca.sin(x[3]) + w[1],
                          -s * (1.0 + k * (r / full) ** 2), r)

    def _final(self, target: Target, w: Array) -> tuple[Array, float, float, float] | None:
        """Final entry ``[N, E]``, final track, and the altitude band above the aim point."""
        aim = target.centre if isinstance(target, WindowTarget) else target.position
        chi = target.approach_track if isinstance(target, WindowTarget) else 0.0
        u = _t(chi)
        w_n, w_t = float(w[:2] @ np.array([-u[1], u[0]])), float(w[:2] @ u)
        ok = np.abs(w_n) < self.speeds
        vg = np.sqrt(np.where(ok, self.speeds**2 - w_n**2, 0.0)) + w_t
        ok &= vg > 0
        if not ok.any():
            return None
        g = vg[ok] / self.sinks[ok]
        return (aim[:2] - self.final_length * u, chi, self.final_length / g.max(),
                self.final_length / g.min())

    # ------------------------------------------------------------------ the check
    def check(self, release_position: npt.ArrayLike, release_heading: float, target: Target,
              wind: npt.ArrayLike) -> ReachabilityResult:
        """Is the target reachable from the release in the wind (only its horizontal part)?"""
        p0, w = _vec3("release_position", release_position), _vec3("wind", wind)
        w = np.array([w[0], w[1], 0.0])
        aim = target.centre if isinstance(target, WindowTarget) else target.position
        fin = self._final(target, w) if isinstance(target, WindowTarget) else None
        if isinstance(target, WindowTarget) and fin is None:
            return ReachabilityResult(False, math.nan, "")
        height = float(p0[2] - aim[2])
        if height <= 0:
            return ReachabilityResult(False, math.nan, "")
        # a ground target's final track is free in the NLP; its guesses start from the
        # straight-in track, then into the wind and square to the line either way
        straight = math.atan2(aim[1] - p0[1], aim[0] - p0[0])
        starts = [math.nan] if fin is not None else [straight, straight + 0.5 * math.pi,
                                                     straight - 0.5 * math.pi]
        if fin is None and np.hypot(*w[:2]) > 0.1:
            starts.insert(1, math.atan2(-w[1], -w[0]))
        for chi0 in starts:
            end = fin[0] if fin is not None else aim[:2] - self.final_length * _t(chi0)
            for name, turns in self._guesses(p0, end, height):
                res = self._solve(p0, release_heading, target, w, fin, aim, turns, name, chi0)
                if res.flyable:
                    return res
        return ReachabilityResult(False, math.nan, "")

    def _guesses(self, p0: Array, end: Array, height: float) -> list[tuple[str, float]]:
        """Straight, then the orbits that burn the excess length at mid brake, either way."""
        b = 0.5 * self.max_brake
        v, s = float(np.polyval(self._v, b)), float(np.polyval(self._s, b))
        excess = v * height / s - float(np.hypot(*(end - p0[:2])))
        radius = v / (0.9 * self.budget.controller_rate)
        k = max(0.5, round(2.0 * excess / (2.0 * math.pi * radius)) / 2.0)
        return [("straight", 0.0), ("S-turns", math.nan), (f"{k:g} orbits right", k),
                (f"{k:g} orbits left", -k)]

    def _build(self, window: bool) -> tuple[ca.Function, tuple[list[float], list[float]]]:
        """The NLP solver of one target kind, parametrised by
        ``[N0, E0, U0, psi0, wN, wE, N_f, E_f, U_lo, U_hi, chi, nN, nE, c_N, c_E]``."""
        n = self.nodes
        x, u, t_f = ca.SX.sym("x", 4, n + 1), ca.SX.sym("u", 2, n), ca.SX.sym("t_f")
        par = ca.SX.sym("p", 15)
        w = par[4:6]
        dt = t_f / n
        g, lbg, ubg = [x[:, 0] - par[0:4]], [0.0] * 4, [0.0] * 4
        for k in range(n):
            xk, uk = x[:, k], u[:, k]
            k1 = self._f(xk, uk, w)
            k2 = self._f(xk + dt / 2 * k1, uk, w)
            k3 = self._f(xk + dt / 2 * k2, uk, w)
            k4 = self._f(xk + dt * k3, uk, w)
            g.append(x[:, k + 1] - (xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
            lbg += [0.0] * 4
            ubg += [0.0] * 4
            lim = self.budget.fraction * ca.polyval(ca.DM(self._r), uk[0])
            g += [uk[1] - lim, uk[1] + lim]  # |r| <= fraction x steady, and the cap as a bound
            lbg += [-ca.inf, 0.0]
            ubg += [0.0, ca.inf]
        if window:
            g.append(x[0:2, n] - par[6:8])
            lbg += [0.0, 0.0]
            ubg += [0.0, 0.0]
            g.append(x[2, n] - par[8])
            g.append(x[2, n] - par[9])
            lbg += [0.0, -ca.inf]
            ubg += [ca.inf, 0.0]
            v_n = ca.polyval(ca.DM(self._v), u[0, n - 1])
            w_n = -w[0] * ca.sin(par[10]) + w[1] * ca.cos(par[10])
            crab = par[10] - ca.asin(w_n / v_n)
            g += [ca.sin(x[3, n] - crab), ca.cos(x[3, n] - crab)]
            lbg += [0.0, 0.5]
            ubg += [0.0, ca.inf]
            out = (x[0, :] - par[13]) * par[11] + (x[1, :] - par[14]) * par[12]
            g.append(out.T)
            lbg += [self.clearance] * (n + 1)
            ubg += [ca.inf] * (n + 1)
            z = ca.vertcat(ca.vec(x), ca.vec(u), t_f)
        else:  # a straight final of final_length into the point, on a free track chi_f
            chi_f, b_f = ca.SX.sym("chi_f"), ca.SX.sym("b_f")
            v_f, s_f = ca.polyval(ca.DM(self._v), b_f), ca.polyval(ca.DM(self._s), b_f)
            w_n = -w[0] * ca.sin(chi_f) + w[1] * ca.cos(chi_f)
            w_t = w[0] * ca.cos(chi_f) + w[1] * ca.sin(chi_f)
            cross = v_f**2 - w_n**2
            v_g = ca.sqrt(ca.fmax(cross, 1e-6)) + w_t
            g.append(x[0:2, n] - (par[6:8] - self.final_length
                                  * ca.vertcat(ca.cos(chi_f), ca.sin(chi_f))))
            g.append(x[2, n] - (par[8] + self.final_length * s_f / v_g))
            g += [cross, v_g]
            lbg += [0.0, 0.0, 0.0, 0.01, 0.1]
            ubg += [0.0, 0.0, 0.0, ca.inf, ca.inf]
            crab = chi_f - ca.asin(w_n / v_f)
            g += [ca.sin(x[3, n] - crab), ca.cos(x[3, n] - crab)]
            lbg += [0.0, 0.5]
            ubg += [0.0, ca.inf]
            z = ca.vertcat(ca.vec(x), ca.vec(u), t_f, chi_f, b_f)
        obj = ca.sumsqr(u[1, :]) * 1e-2 + ca.sumsqr(u[0, 1:] - u[0, :-1])
        nlp = {"x": z, "p": par, "f": obj, "g": ca.vertcat(*g)}
        opts = {"print_time": False, "ipopt": {"print_level": 0, "max_iter": 200, "sb": "yes",
                                               "tol": 1e-6, "constr_viol_tol": 1e-5}}
        return ca.nlpsol("reach", "ipopt", nlp, opts), (lbg, ubg)  # type: ignore[arg-type]

    def _solve(self, p0: Array, psi0: float, target: Target, w: Array,
               fin: tuple[Array, float, float, float] | None, aim: Array, turns: float,
               name: str, chi0: float = math.nan) -> ReachabilityResult:
        n, window = self.nodes, fin is not None
        if window not in self._solvers:
            self._solvers[window] = self._build(window)
        solver, (lbg, ubg) = self._solvers[window]
        if fin is not None:
            assert isinstance(target, WindowTarget)
            fe, chi, lo, hi = fin
            par = [*p0, psi0, w[0], w[1], fe[0], fe[1], aim[2] + lo, aim[2] + hi, chi,
                   *target.normal, target.centre[0], target.centre[1]]
        else:
            par = [*p0, psi0, w[0], w[1], aim[0], aim[1], aim[2], aim[2], 0.0, 1.0, 0.0, 0.0,
                   0.0]
        if fin is not None:
            goal, extra = np.array([*fin[0], aim[2] + 0.5 * (fin[2] + fin[3])]), []
        else:  # the final on the track chi0 at mid brake, at the altitude it glides 30 m from
            b_f = 0.5 * self.max_brake
            v, sink = float(np.polyval(self._v, b_f)), float(np.polyval(self._s, b_f))
            w_n, w_t = float(w[:2] @ [-math.sin(chi0), math.cos(chi0)]), float(w[:2] @ _t(chi0))
            v_g = math.sqrt(max(v**2 - w_n**2, 1e-6)) + w_t
            rise = self.final_length * sink / max(v_g, 0.1)
            goal = np.array([*(aim[:2] - self.final_length * _t(chi0)), aim[2] + rise])
            extra = [chi0, b_f]
        xs, us, t0 = self._initial(p0, psi0, w, goal, turns)
        z0 = np.concatenate([xs.T.ravel(), us.T.ravel(), [t0], extra])
        lbx = np.full(z0.size, -np.inf)
        ubx = np.full(z0.size, np.inf)
        nx = 4 * (n + 1)
        lbx[nx:nx + 2 * n:2], ubx[nx:nx + 2 * n:2] = 0.0, self.max_brake
        cap = self.budget.controller_rate
        lbx[nx + 1:nx + 2 * n:2], ubx[nx + 1:nx + 2 * n:2] = -cap, cap
        it = nx + 2 * n  # t_f, then a ground target's final track and brake
        lbx[it], ubx[it] = 1.0, 600.0
        if fin is None:
            lbx[it + 2], ubx[it + 2] = 0.0, self.max_brake
        sol = solver(x0=z0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if not solver.stats()["success"]:
            return ReachabilityResult(False, math.nan, "")
        zs = np.asarray(sol["x"], dtype=float).ravel()
        return ReachabilityResult(True, float(zs[it]), name,
                                  zs[:nx].reshape(n + 1, 4).T.copy())

    def _initial(self, p0: Array, psi0: float, w: Array, aim: Array, turns: float
                 ) -> tuple[Array, Array, float]:
        """Forward-simulate a guess: mid brake, ``turns`` orbits at 0.9 of the rate limit
        first (``NaN``: S-turns of 15 s period all along), then towards the goal ``aim``
        (``[N, E, U]``: the final entry) as it moves in the air frame; the duration from the
        altitude."""
        n, b = self.nodes, 0.5 * self.max_brake
        v, s = float(np.polyval(self._v, b)), float(np.polyval(self._s, b))
        t_total = (p0[2] - aim[2]) / s
        dt = t_total / n
        rate = 0.9 * self.budget.controller_rate
        weave = math.isnan(turns)
        t_turn = 0.0 if weave else abs(turns) * 2 * math.pi / rate
        xs, us = [np.array([p0[0], p0[1], p0[2], psi0])], []
        for k in range(n):
            xk = xs[-1]
            if k * dt < t_turn:
                r = math.copysign(rate, turns)
            else:
                d = aim[:2] - xk[:2] - w[:2] * (t_total - k * dt)
                want = math.atan2(d[1], d[0])
                err = (want - xk[3] + math.pi) % (2 * math.pi) - math.pi
                r = err / dt + (0.7 * rate * math.sin(2 * math.pi * k * dt / 15.0) if weave
                                else 0.0)
                r = float(np.clip(r, -rate, rate))
            us.append([b, r])
            xs.append(xk + dt * np.array([v * math.cos(xk[3]) + w[0],
                                          v * math.sin(xk[3]) + w[1], -s, r]))
        return np.array(xs).T, np.array(us).T, t_total


def default_check(model: ParafoilModel) -> tuple[ReachabilityCheck, TurnBudget]:
    """The check of a ``rigid6`` model with the default settings, and its budget."""
    from mpc_parafoil.analysis.polar import glide_polar, turn_performance

    budget = TurnBudget.from_model(model)
    return ReachabilityCheck(glide_polar(model), turn_performance(model), budget), budget

