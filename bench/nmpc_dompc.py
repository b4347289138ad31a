"""do-mpc on the NMPC's optimal control problem, for ``bench/nmpc.py``'s side-by-side timing.

Optional: do-mpc is no dependency of the toolkit (``pip install -e '.[compare]'`` installs the
pinned 5.1.2); :func:`available` says whether it imports, and the bench skips it with a note
when it does not.

The same OCP as :class:`~mpc_parafoil.control.nmpc.NonlinearMPC` as closely as do-mpc allows:
the project's CasADi model (``rigid6`` ``dynamics`` and ``air_data``), the same horizon, ``dt``,
weights, input box and rate limits, but do-mpc's own discretization, orthogonal collocation
(Radau, ``DEGREE`` points, one element per interval) solved by IPOPT (MUMPS), where the project
shoots with RK4. The cost is added to do-mpc's NLP after ``prepare_nlp`` (do-mpc's stage
terms see one state, the course term the displacement over an interval): per step ``k = 1..N``
the along-, cross-track and altitude errors and the course made good over the interval, all
as in ``NonlinearMPC._terms``; do-mpc's own ``rterm`` weighs the input changes (from the
applied input), and the rate limits are rows added to its constraints. The soft bounds on
``|phi|`` and the airspeed are do-mpc soft constraints (a linear penalty of ``slack_l1`` on
one slack per bound, where the project adds ``slack_l2`` times its square: the same solution
while they are inactive, as on the bench's problems). do-mpc warm-starts each solve from its
previous solution, unshifted (its own behaviour).
"""

from __future__ import annotations

import math
import time
from typing import Any

import casadi as ca
import numpy as np

from mpc_parafoil.control.nmpc import NMPCSettings
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step

DEGREE = 3  # Radau collocation points per interval
NT = 10  # time-varying parameters per step: P_ref (3), course, track, slope, wind (3), ds_ref


def available() -> str | None:
    """do-mpc's version when it imports, else ``None``."""
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # its optional features announce themselves
            import do_mpc
    except ImportError:
        return None
    return str(do_mpc.__version__)


def _residuals(s: NMPCSettings, xk: Any, xprev: Any, tv: Any, tw: float) -> Any:
    """The position and course residuals of ``NonlinearMPC._terms`` at one step."""
    e = xk[0:3] - tv[0:3]
    c, sn = ca.cos(tv[4]), ca.sin(tv[4])
    cr, sr = ca.cos(tv[3]), ca.sin(tv[3])
    dxy = xk[0:2] - xprev[0:2]
    e_psi = ca.atan2(-sr * dxy[0] + cr * dxy[1], cr * dxy[0] + sr * dxy[1])
    e_along = c * e[0] + sn * e[1]
    return ca.vertcat(math.sqrt(tw * s.q_along) * e_along,
                      math.sqrt(tw * s.q_cross) * (-sn * e[0] + c * e[1]),
                      math.sqrt(tw * s.q_alt) * (e[2] - tv[5] * e_along),
                      math.sqrt(tw * s.q_heading) * e_psi)


class DoMPCController:
    """do-mpc's MPC of the NMPC's OCP (module docstring); :meth:`solve` takes the arguments of
    :meth:`NonlinearMPC.solve` (references as ``bench/nmpc.py`` passes them: the courses are
    also the tracks)."""

    def __init__(self, model: ParafoilModel, settings: NMPCSettings) -> None:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc
        s, N = settings, settings.horizon
        self.settings = s
        m = do_mpc.model.Model("continuous", "SX")
        x = m.set_variable("_x", "x", (12, 1))
        u = m.set_variable("_u", "u", (2, 1))
        tvp = m.set_variable("_tvp", "ref", (NT, 1))
        m.set_rhs("x", model.dynamics(x, u, tvp[6:9]))
        m.setup()
        mpc = do_mpc.controller.MPC(m)
        mpc.settings.n_horizon = N
        mpc.settings.t_step = s.dt
        mpc.settings.collocation_type = "radau"
        mpc.settings.collocation_deg = DEGREE
        mpc.settings.collocation_ni = 1
        mpc.settings.store_full_solution = False
        mpc.settings.supress_ipopt_output()
        mpc.set_objective(mterm=ca.SX(0.0), lterm=ca.SX(0.0))
        mpc.set_rterm(u=np.array([s.r_rate_ds, s.r_rate_da]))
        mpc.bounds["lower", "_u", "u"] = np.array([s.ds_min, -s.da_max])
        mpc.bounds["upper", "_u", "u"] = np.array([s.ds_max, s.da_max])
        airspeed = model.air_data(x, tvp[6:9])[0]
        for name, expr, ub in (("phi_hi", x[3], s.phi_max), ("phi_lo", -x[3], s.phi_max),
                               ("v_lo", -airspeed, -s.v_min)):
            mpc.set_nl_cons(name, expr, ub=ub, soft_constraint=True,
                            penalty_term_cons=s.slack_l1)
        self._tvp = mpc.get_tvp_template()
        mpc.set_tvp_fun(lambda _t: self._tvp)
        mpc.prepare_nlp()
        self._add_cost_and_rates(mpc, s)
        mpc.create_nlp()
        self.mpc = mpc
        self._plant = rk4_step(model, 13)
        self._cold = True

    @staticmethod
    def _add_cost_and_rates(mpc: Any, s: NMPCSettings) -> None:
        N = s.horizon
        X = [mpc.opt_x["_x", k, 0, -1] for k in range(N + 1)]
        U = [mpc.opt_x["_u", k, 0] for k in range(N)]
        obj = 0
        for k in range(1, N + 1):
            tv = mpc.opt_p["_tvp", k]
            r = _residuals(s, X[k], X[k - 1], tv, s.terminal_weight if k == N else 1.0)
            obj += ca.sumsqr(r)
        ds_ref = mpc.opt_p["_tvp", 1][9]
        for k in range(N):
            obj += s.r_ds * (U[k][0] - ds_ref) ** 2 + s.r_da * U[k][1] ** 2
        mpc.nlp_obj += obj
        rate = np.array([s.rate_ds, s.rate_da]) * s.dt
        prev = mpc.opt_p["_u_prev"]
        for k in range(N):
            mpc.nlp_cons.append(U[k] - prev)
            mpc.nlp_cons_lb.append(-rate)
            mpc.nlp_cons_ub.append(rate)
            prev = U[k]

    def reset(self) -> None:
        """The next solve starts from the constant guess at its state and input."""
        self._cold = True

    def solve(self, x0: np.ndarray, ref_positions: np.ndarray, ref_courses: np.ndarray,
              wind: np.ndarray, u_prev: np.ndarray) -> tuple[np.ndarray, bool]:
        """``(first input, IPOPT succeeded)`` of one do-mpc step."""
        s, N = self.settings, self.settings.horizon
        P = np.asarray(ref_positions, dtype=float)
        for k in range(1, N + 1):
            j0, j1 = (k - 1, k) if k < N else (k - 2, k - 1)
            d = P[:, j1] - P[:, j0] if N > 1 else np.zeros(3)
            slope = d[2] / math.sqrt(d[0] ** 2 + d[1] ** 2 + 1e-6)
            self._tvp["_tvp", k, "ref"] = np.concatenate(
                [P[:, k - 1], [ref_courses[k - 1], ref_courses[k - 1], slope], wind,
                 [s.design_brake]])
        self._tvp["_tvp", 0, "ref"] = self._tvp["_tvp", 1, "ref"]
        mpc = self.mpc
        mpc.u0 = np.asarray(u_prev, dtype=float)
        if self._cold:  # the rollout of the last input (a constant guess has no course)
            mpc.x0 = np.asarray(x0, dtype=float)
            mpc.set_initial_guess()
            xk = np.asarray(x0, dtype=float)
            for k in range(N + 1):
                for i in range(len(mpc.opt_x_num["_x", k, 0])):
                    mpc.opt_x_num["_x", k, 0, i] = xk
                xk = np.asarray(self._plant(xk, u_prev, wind, s.dt), dtype=float).ravel()
            self._cold = False
        u = np.asarray(mpc.make_step(np.asarray(x0, dtype=float).reshape(-1, 1))).ravel()
        return u, bool(mpc.solver_stats["success"])


def timed_steps(ctrl: DoMPCController, problems: list[tuple[Any, ...]]
                ) -> list[tuple[float, np.ndarray, bool]]:
    """``(wall time, first input, success)`` of each problem in order, warm-started."""
    ctrl.reset()
    out = []
    for p in problems:
        t0 = time.perf_counter()
        u, ok = ctrl.solve(*p)
        out.append((time.perf_counter() - t0, u, ok))
    return out
