"""Settings of the nonlinear MPC: :class:`NMPCSettings`, the automatic sub-steps within the
model's RK4 stability limit (:func:`stable_substeps`), and the layout of the parameter vector
(:func:`parameter_layout`). The controller is :class:`~mpc_parafoil.control.nmpc.NonlinearMPC`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mpc_parafoil._checks import is_finite, is_integer, short_repr
from mpc_parafoil.analysis.stiffness import StepLimit
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import INPUT_NAMES, STATE_NAMES

__all__ = ["HESSIANS", "INTEGRATORS", "PARAMETERS", "NMPCSettings", "parameter_layout",
           "stable_substeps"]

NX, NU = len(STATE_NAMES), len(INPUT_NAMES)
MAX_HORIZON = 200  # intervals (50 s at 0.25 s): the condensing is O(N^2), the codegen larger
AUTO_SUBSTEP = 0.0625  # s: sub-step when substeps = 0 (automatic), unless the model needs less
# (4 at 0.25 s: 4 mm median, 26 mm max position error over the 5 s horizon on warg-2006, the C
# step half of 13 sub-steps' with the same flights; bench/codegen_integrators.py, docs/codegen.md)
AUTO_MARGIN = 0.85  # automatic sub-steps: at most this fraction of the model's RK4 stability limit
Solver = Literal["rti", "sqp", "ipopt"]
INTEGRATORS: dict[str, int] = {"rk4": 0, "radau2": 2, "radau3": 3}  # name: collocation stages
HESSIANS = ("gauss-newton", "exact", "euler")  # the QP Hessians of SQP and RTI

PARAMETERS = ("x0", "ref_positions", "ref_headings", "ref_tracks", "wind", "u_prev", "ds_ref")
"""Blocks of the parameter vector ``p``, in order."""


def parameter_layout(horizon: int) -> dict[str, tuple[int, int]]:
    """``name -> (start, length)`` of the blocks of ``p`` (:data:`PARAMETERS`).

    Parameters
    ----------
    horizon : int
        Number of intervals ``N``.
    """
    sizes = (NX, 3 * horizon, horizon, horizon, 3, NU, 1)
    starts = np.cumsum((0, *sizes[:-1]))
    return {name: (int(i), n) for name, i, n in zip(PARAMETERS, starts, sizes, strict=True)}


@dataclass(frozen=True)
class NMPCSettings:
    """Settings of the nonlinear MPC.

    Attributes
    ----------
    dt : float
        Sample (shooting interval) time, s.
    horizon : int
        Number of intervals N.
    substeps : int
        RK4 sub-steps per interval; 0 (default) picks ``ceil(dt / 0.0625 s)`` (4 at 0.25 s),
        or more where the model is stiffer: at most 85 % of its RK4 stability limit. The
        controller computes that limit from the modes of the model's trims in the brake box
        (:func:`~mpc_parafoil.analysis.stiffness.rk4_step_limit`; for warg-2006 the roll-yaw mode,
        16.7 1/s in the tightest turn without symmetric brake, limits the step to 0.168 s, for
        ``warg-2006-seed-inertia`` its 119 1/s yaw damping to 23.3 ms, which asks for 13) and
        rejects a set value beyond it. Used by ``integrator="rk4"`` only.
    integrator : {"rk4", "radau2", "radau3"}
        The shooting interval: ``rk4`` (default) the RK4 sub-steps above with exact
        sensitivities; ``radau2`` / ``radau3`` Radau IIA collocation with 2 / 3 stages
        (:mod:`mpc_parafoil.collocation`: L-stable, so the interval needs no stability
        sub-steps), stage equations solved by ``newton_iterations`` Newton iterations from the
        explicit predictor, sensitivities by the implicit function theorem.
    integrator_steps : int
        Collocation steps per interval (``radau*`` only; ``>= 1``).
    newton_iterations : int
        Newton iterations per collocation step (``radau*`` only; ``>= 1``). Default 5: from the
        explicit predictor, fewer let more of the 5 s rollouts of ``bench/implicit.py``
        diverge (``newton_sweep``: 17, 3, 2 of 30 at 3, 4, 5 iterations with one 0.25 s step
        on warg-2006-seed-inertia; none at 4 or 5 with ``integrator_steps = 2``).
    q_along, q_cross, q_alt : float
        Weights on the along-track, cross-track and altitude position errors, 1/m^2.
    q_heading : float
        Weight on the wrapped heading (or course) error, 1/rad^2.
    heading_error : {"course", "heading"}
        ``course``: the reference angles are courses over ground, compared with the direction
        of each interval's displacement (what the vehicle makes good, with no dependence on
        the crab angle the guidance assumed); ``heading``: they are headings, compared with
        ``psi``.
    r_ds, r_da : float
        Weights on ``delta_s`` minus its centre (``ds_ref`` of the step, the guidance's
        energy feedforward brake in the closed loop; ``design_brake`` without one) and on
        ``delta_a``. ``r_ds = 1`` holds the brake near the energy balance's: with 0.1 the
        NMPC let the brake go to 0 in turns for the faster turn of the faster glide and
        arrived high (docs/controllers.md, "Defaults").
    r_rate_ds, r_rate_da : float
        Weights on the change of each input per step.
    terminal_weight : float
        Multiplier of the state weights at step N.
    ds_min, ds_max : float
        Box on ``delta_s`` (within [0, 1]).
    da_max : float
        Bound on ``|delta_a|`` (within (0, 1]).
    rate_ds, rate_da : float
        Rate limits, 1/s (converted to ``rate dt`` per step).
    phi_max : float
        Soft bound on ``|phi|``, rad.
    v_min : float
        Soft lower bound on the canopy airspeed, m/s.
    slack_l1, slack_l2 : float
        L1 and L2 penalties on the slacks (L1 > 0 makes the soft bounds exact when feasible).
    design_brake : float
        ``delta_s`` of the input weight's centre and of the safe command.
    solver : {"rti", "sqp", "ipopt"}
        Real-time iteration, SQP to convergence, or IPOPT on the same NLP.
    hessian : {"gauss-newton", "exact", "euler"} or None
        The QP Hessian of SQP and RTI: ``gauss-newton`` ``2 J_r' J_r`` (what the generated C
        uses); ``exact``, the Hessian of the Lagrangian with the previous QP's multipliers
        (:mod:`~mpc_parafoil.control.nmpc_exact`): quadratic instead of linear local
        convergence; ``euler``, Gauss-Newton plus the dynamics' curvature by one Euler step
        per interval, weighted by the multipliers (cheaper, a local rate of 0.16-0.18 on
        ``bench/nmpc.py``'s problems where Gauss-Newton's is 0.90-1.11). The last two with
        ``qp_solver="daqp"`` only, not for the generated C. ``None`` (default): ``exact`` for
        ``"sqp"`` on DAQP, else ``gauss-newton`` (IPOPT has its own exact Hessian).
    max_iter : int
        SQP (or IPOPT) iteration budget per call.
    cold_iterations : int
        ``"rti"`` only: the iteration budget of a cold start (the first call, after ``reset``
        or a fallback), at most ``max_iter``, which stops earlier when converged; 0 gives it
        ``max_iter`` (to convergence, the earlier default). The real-time iterations of the
        following steps carry on contracting toward the optimum. Default 3: to convergence
        the cold start at release took 13-182 ms on seeds 0-31 at load 4-6 (up to the 50
        iterations: where the Gauss-Newton rate exceeds 1 it does not converge), 3
        iterations 5-14 ms (docs/controllers.md, "Cold start").
    cold_steps : int
        ``"rti"`` only: the number of steps, from a cold start on, that iterate up to
        :attr:`cold_budget` (each stops earlier when converged); after them one iteration per
        step. 1: the cold start alone. Default 4: with the cold start alone bounded to 3
        iterations the median lateral error at the facade of light-turbulence drops (seeds
        8-31, with the earlier ``r_ds = 0.1``) rose from 1.36 m (to convergence) to 1.57 m;
        with 4 steps of up to 3 (12 iterations over the first second) it is 0.98 m, no step
        slower.
    time_limit : float
        Wall-time budget per call, s (0: none). SQP stops with ``TIME_LIMIT``; IPOPT gets it as
        ``max_wall_time``.
    kkt_tol : float
        Tolerance of both residuals for ``SOLVED``.
    step_tol : float
        SQP stops when ``|d|_inf`` falls below this.
    qp_max_iter : int
        Iteration budget per QP (DAQP active-set or OSQP ADMM iterations).
    qp_eps : float
        OSQP ``eps_abs = eps_rel`` (``qp_solver="osqp"``).
    qp_polish : bool or None
        OSQP solution polishing (one more factorization per QP, active-set accuracy); ``None``
        (default): on for ``"sqp"``, off for ``"rti"`` (one inexact iteration per sample does
        not need it, and the embedded OSQP of the generated C has none).
    qp_solver : {"daqp", "osqp"}
        ``daqp`` (default): the QP condensed onto inputs and slacks and solved by the dual
        active-set solver DAQP (:mod:`mpc_parafoil.control.nmpc_qp`), exact to its
        tolerances; ``osqp``: the sparse QP in all of ``w`` on OSQP, set up once and updated
        in place (what the generated C embeds).
    compile : bool
        Compile the linearization with the system C compiler (falls back to CasADi's VM).
    """

    dt: float = 0.25
    horizon: int = 20
    substeps: int = 0
    integrator: Literal["rk4", "radau2", "radau3"] = "rk4"
    integrator_steps: int = 1
    newton_iterations: int = 5
    q_along: float = 0.01
    q_cross: float = 0.2
    q_alt: float = 0.05
    q_heading: float = 1.0
    heading_error: Literal["course", "heading"] = "course"
    r_ds: float = 1.0
    r_da: float = 0.05
    r_rate_ds: float = 1.0
    r_rate_da: float = 1.0
    terminal_weight: float = 3.0
    ds_min: float = 0.0
    ds_max: float = 1.0
    da_max: float = 1.0
    rate_ds: float = 1.0
    rate_da: float = 1.0
    phi_max: float = math.radians(35.0)
    v_min: float = 5.0
    slack_l1: float = 10.0
    slack_l2: float = 100.0
    design_brake: float = 0.5
    solver: Solver = "rti"
    hessian: Literal["gauss-newton", "exact", "euler"] | None = None
    max_iter: int = 50
    cold_iterations: int = 3
    cold_steps: int = 4
    time_limit: float = 0.0
    kkt_tol: float = 1e-6
    step_tol: float = 1e-9
    qp_max_iter: int = 4000
    qp_eps: float = 1e-8
    qp_polish: bool | None = None
    qp_solver: Literal["daqp", "osqp"] = "daqp"
    compile: bool = True

    def __post_init__(self) -> None:
        ints = ("horizon", "substeps", "integrator_steps", "newton_iterations", "max_iter",
                "cold_iterations", "cold_steps", "qp_max_iter")
        checks: dict[str, tuple[str, Callable[[Any], bool]]] = {
            "dt": ("> 0 s", lambda v: v > 0.0), "horizon": (f"an integer in [1, {MAX_HORIZON}]",
                                                     lambda v: 1 <= v <= MAX_HORIZON),
            "substeps": ("an integer >= 0", lambda v: v >= 0),
            "integrator_steps": ("an integer >= 1", lambda v: v >= 1),
            "newton_iterations": ("an integer >= 1", lambda v: v >= 1),
            "q_along": (">= 0", lambda v: v >= 0), "q_cross": (">= 0", lambda v: v >= 0),
            "q_alt": (">= 0", lambda v: v >= 0), "q_heading": (">= 0", lambda v: v >= 0),
            "r_ds": ("> 0", lambda v: v > 0), "r_da": (">= 0", lambda v: v >= 0),
            "r_rate_ds": (">= 0", lambda v: v >= 0), "r_rate_da": (">= 0", lambda v: v >= 0),
            "terminal_weight": (">= 0", lambda v: v >= 0),
            "ds_min": ("in [0, 1)", lambda v: 0.0 <= v < 1.0),
            "ds_max": ("in (ds_min, 1]", lambda v: self.ds_min < v <= 1.0),
            "da_max": ("in (0, 1]", lambda v: 0.0 < v <= 1.0),
            "rate_ds": ("> 0 1/s", lambda v: v > 0), "rate_da": ("> 0 1/s", lambda v: v > 0),
            "phi_max": ("in (0, pi/2) rad", lambda v: 0.0 < v < math.pi / 2),
            "v_min": (">= 0 m/s", lambda v: v >= 0), "slack_l1": (">= 0", lambda v: v >= 0),
            "slack_l2": ("> 0", lambda v: v > 0),
            "design_brake": ("in [ds_min, ds_max]",
                             lambda v: self.ds_min <= v <= self.ds_max),
            "max_iter": ("an integer >= 1", lambda v: v >= 1),
            "cold_iterations": ("an integer >= 0", lambda v: v >= 0),
            "cold_steps": ("an integer >= 1", lambda v: v >= 1),
            "time_limit": (">= 0 s", lambda v: v >= 0), "kkt_tol": ("> 0", lambda v: v > 0),
            "step_tol": ("> 0", lambda v: v > 0),
            "qp_max_iter": ("an integer >= 1", lambda v: v >= 1),
            "qp_eps": ("> 0", lambda v: v > 0),
        }
        for name, (expected, ok) in checks.items():
            value = getattr(self, name)
            good_type = is_integer(value) if name in ints else is_finite(value)
            # the type first: a comparison of a string or an oversized integer would raise
            if not good_type or not ok(value):
                raise SolverError(f"NMPCSettings.{name}: expected a valid value "
                                  f"({expected}; see the docstring), got {short_repr(value)}")
        if self.r_da == 0.0 and self.r_rate_da == 0.0:
            raise SolverError("NMPCSettings: expected r_da or r_rate_da > 0 (a positive definite "
                              "Gauss-Newton Hessian in delta_a), got both 0")
        if not isinstance(self.heading_error, str) or \
                self.heading_error not in ("course", "heading"):
            raise SolverError(f"NMPCSettings.heading_error: expected 'course' or 'heading', "
                              f"got {short_repr(self.heading_error)}")
        if not isinstance(self.integrator, str) or self.integrator not in INTEGRATORS:
            raise SolverError(f"NMPCSettings.integrator: expected one of {list(INTEGRATORS)}, "
                              f"got {short_repr(self.integrator)}")
        if not isinstance(self.solver, str) or self.solver not in ("rti", "sqp", "ipopt"):
            raise SolverError(f"NMPCSettings.solver: expected 'rti', 'sqp' or 'ipopt', "
                              f"got {short_repr(self.solver)}")
        if not isinstance(self.qp_solver, str) or self.qp_solver not in ("daqp", "osqp"):
            raise SolverError(f"NMPCSettings.qp_solver: expected 'daqp' or 'osqp', "
                              f"got {short_repr(self.qp_solver)}")
        if self.hessian is not None and (not isinstance(self.hessian, str) or
                                         self.hessian not in HESSIANS):
            raise SolverError(f"NMPCSettings.hessian: expected one of {list(HESSIANS)} or "
                              f"None, got {short_repr(self.hessian)}")
        if self.hessian in HESSIANS[1:] and (self.solver == "ipopt" or self.qp_solver != "daqp"):
            raise SolverError(f"NMPCSettings.hessian: expected {self.hessian!r} only with "
                              f"solver='sqp' or 'rti' and qp_solver='daqp', got "
                              f"solver={self.solver!r}, qp_solver={self.qp_solver!r}")
        if self.qp_polish is not None and not isinstance(self.qp_polish, bool):
            raise SolverError(f"NMPCSettings.qp_polish: expected a bool or None, "
                              f"got {self.qp_polish!r}")
        if not isinstance(self.compile, bool):
            raise SolverError(f"NMPCSettings.compile: expected a bool, got {self.compile!r}")

    @property
    def polish(self) -> bool:
        """Whether OSQP polishes (``qp_polish``, or by the solver when ``None``)."""
        return self.solver != "rti" if self.qp_polish is None else self.qp_polish

    @property
    def cold_budget(self) -> int:
        """Iteration budget of a cold start: ``cold_iterations`` for ``"rti"`` (at most
        ``max_iter``; ``max_iter`` when 0), ``max_iter`` for ``"sqp"``."""
        if self.solver == "rti" and self.cold_iterations > 0:
            return min(self.cold_iterations, self.max_iter)
        return self.max_iter

    @property
    def resolved_hessian(self) -> str:
        """The QP Hessian in use: ``hessian``, or by the solver when ``None``."""
        if self.hessian is None:
            return "exact" if self.solver == "sqp" and self.qp_solver == "daqp" else HESSIANS[0]
        return self.hessian

    @property
    def exact_hessian(self) -> bool:
        """Whether the SQP uses the Lagrangian's exact Hessian (:attr:`resolved_hessian`)."""
        return self.resolved_hessian == "exact"

    @property
    def n_substeps(self) -> int:
        """RK4 sub-steps per interval as set, or by the automatic rule ``ceil(dt / 0.0625 s)``
        (the controller takes more where the model's stability limit asks for them:
        :attr:`NonlinearMPC.substeps`)."""
        return self.substeps or max(1, math.ceil(self.dt / AUTO_SUBSTEP - 1e-9))

    def trim_brakes(self) -> tuple[tuple[float, float], ...]:
        """``(delta_s, delta_a)`` of the trims whose modes bound the RK4 sub-step: straight
        glides at the lowest, middle and highest symmetric brake of the box, and the tightest
        turns at the lowest and highest."""
        lo, hi = self.ds_min, self.ds_max
        return ((lo, 0.0), (lo, self.da_max), (0.5 * (lo + hi), 0.0), (hi, 0.0),
                (hi, self.da_max))


def stable_substeps(settings: NMPCSettings, limit: StepLimit, vehicle: str = "the model"
                    ) -> int:
    """RK4 sub-steps per interval for ``settings`` on a model with the stability ``limit``.

    Automatic (``substeps = 0``): the finer of ``ceil(dt / 0.0625 s)`` and
    ``ceil(dt / (0.85 limit.step))``. Set: checked against the limit.

    Raises
    ------
    SolverError
        If the set sub-step exceeds the limit: RK4 would amplify the fastest mode.
    """
    dt = settings.dt
    if settings.substeps == 0:
        return max(settings.n_substeps, math.ceil(dt / (AUTO_MARGIN * limit.step) - 1e-9))
    h = dt / settings.substeps
    if h > limit.step:
        raise SolverError(
            f"NMPCSettings.substeps: expected dt / substeps <= {limit.step:.4g} s (RK4 "
            f"stability of the fastest mode of {vehicle}, {limit.rate:.4g} 1/s at delta_s = "
            f"{limit.delta_s:g}, delta_a = {limit.delta_a:g}), got {h:.4g} s; use substeps >= "
            f"{math.ceil(dt / limit.step - 1e-9)}")
    return settings.substeps
