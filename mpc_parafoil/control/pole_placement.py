"""Pole placement with integral action (Davison), the seed's section 6.5.1.

Plant: the exact wind-axes linearization (:func:`~mpc_parafoil.analysis.linearize.linearize`,
``axes="wind"``, navigation states dropped) about the straight glide at the design brake,
``z = [VT, beta, alpha, phi, theta, psi, Ps, Q, Rs]``, inputs ``u = [delta_s, delta_a]`` (the
seed's ``[delta_f, delta_a]``). Outputs (seed eq. 6.53) ``y = C z = [alpha, psi]``: ``alpha`` is
the wind-axes angle of attack ``atan2(w, u)`` of the mass-centre air velocity (the body angle,
about 10 deg above the canopy angle from the chord that
:class:`~mpc_parafoil.analysis.trim.TrimPoint` reports), ``psi`` the heading. The seed calls the
second output the track; its ``C`` picks the heading, which differs from the track by the crab angle
in wind.

Davison's servo adds ``xi`` with ``d xi/dt = y - r`` (seed eqs. 6.54-6.59):

.. math::
    \\dot{\\bar z} = \\begin{bmatrix} A & 0 \\\\ C & 0 \\end{bmatrix} \\bar z
        + \\begin{bmatrix} B \\\\ 0 \\end{bmatrix} u
        + \\begin{bmatrix} 0 \\\\ -I \\end{bmatrix} r, \\qquad
    u = u_0 - K (z - z_0) - K_i \\xi

and ``[K, K_i]`` from :func:`scipy.signal.place_poles` on the augmented pair. The reference
enters only through the integrators, as in the seed. Before placing, the augmented pair is
checked: the PBH rank test at every eigenvalue, the controllability of ``(A, B)`` and Davison's
condition ``rank [[A, B], [C, 0]] = n + p``; a failure raises :class:`SolverError` naming the
mode no input moves (``seed6``, whose course is uncontrollable, fails here).

The law is designed in continuous time and run at the sample time ``dt`` (input held, the
integrators advanced by forward Euler); the constructor checks that the sampled loop is stable.
The design mathematics live in :mod:`mpc_parafoil.control.davison`, the settings in
:mod:`mpc_parafoil.control.pole_placement_settings`; this module hands their names on.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.linearize import (
    WIND_STATES,
    LinearModel,
    discretize,
    linearize,
    wind_axes_state,
)
from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.analysis.polar import GlidePolar
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.base import AttitudeReference, Fallback, SolveStatus, StepResult
from mpc_parafoil.control.davison import (
    AUGMENTED_STATES,
    INPUTS,
    LAT,
    LON,
    OUTPUTS,
    augment,
    check_controllability,
    check_poles,
    davison_gains,
    default_poles,
    sorted_poles,
)
from mpc_parafoil.control.pole_placement_settings import PolePlacementSettings
from mpc_parafoil.errors import ModelError, SolverError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model import STATE_NAMES, ParafoilModel

if TYPE_CHECKING:
    from mpc_parafoil.world.navigation import Estimate

__all__ = [
    "AUGMENTED_STATES",
    "LAT",
    "LON",
    "OUTPUTS",
    "PolePlacement",
    "PolePlacementSettings",
    "alpha_for_glide_ratio",
    "check_controllability",
    "davison_gains",
    "default_poles",
]

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]

_NZ = len(WIND_STATES)  # wind-axes states z of the design model
_ALPHA, _PSI = WIND_STATES.index("alpha"), WIND_STATES.index("psi")
_ATTITUDE = [STATE_NAMES.index(n) for n in ("phi", "theta", "psi")]
_VELOCITY = [STATE_NAMES.index(n) for n in ("u", "v", "w")]


def alpha_for_glide_ratio(model: ParafoilModel, glide_ratio: float,
                          polar: GlidePolar | None = None) -> float:
    """Wind-axes angle of attack reference for a glide ratio commanded by the guidance.

    The brake is read from the glide polar (:meth:`GlidePolar.brake_for_glide_ratio`, the
    branch from best glide to the steepest glide), the straight glide at that brake is trimmed,
    and its wind-axes ``alpha = atan2(w, u)`` returned.

    Parameters
    ----------
    model : ParafoilModel
        The formulation the controller is designed on.
    glide_ratio : float
        Wanted still-air glide ratio (horizontal over vertical speed).
    polar : GlidePolar, optional
        A polar of ``model`` (default: :func:`~mpc_parafoil.analysis.polar.glide_polar` of it, 11
        trims).

    Returns
    -------
    float
        ``alpha`` reference, rad.

    Raises
    ------
    ModelError
        If ``polar`` is of another model or ``glide_ratio`` is outside its range.
    """
    polar = polar if polar is not None else performance(model).polar()
    if (polar.formulation, polar.vehicle) != (model.formulation, model.vehicle.name):
        raise ModelError(f"polar: expected a polar of {model.formulation} on "
                         f"{model.vehicle.name}, got one of {polar.formulation} on "
                         f"{polar.vehicle}")
    tp = trim(model, polar.brake_for_glide_ratio(float(glide_ratio)))
    return float(wind_axes_state(tp.x)[2])


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


class PolePlacement:
    """Davison's pole placement with integral action on ``alpha`` and ``psi`` (module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The formulation it is designed on (normally ``rigid6``).
    settings : PolePlacementSettings, optional
        Sample time, poles, anti-windup, limits.
    linear : LinearModel, optional
        A continuous wind-axes model at an equilibrium to design on instead of the straight glide
        at ``settings.design_brake``.

    Attributes
    ----------
    K : (2, 9) array
        State feedback on the wind-axes deviation ``z - z0``.
    Ki : (2, 2) array
        Integral gain on ``xi = int (y - r) dt``.
    linear : LinearModel
        The design model; ``linear.x0``, ``linear.u0`` are ``z0``, ``u0``.
    poles : (11,) complex array
        The requested poles, 1/s.
    fallbacks : int
        Steps given non-finite numbers (state, wind or references), which returned the safe
        command (the design trim's brakes, saturated) instead of the law's.
    """

    def __init__(self, model: ParafoilModel, settings: PolePlacementSettings | None = None,
                 linear: LinearModel | None = None) -> None:
        self.model = model
        self.settings = s = settings or PolePlacementSettings()
        self.fallbacks = 0
        lo, hi = np.asarray(s.u_lower, dtype=float), np.asarray(s.u_upper, dtype=float)
        if np.any(lo < model.input_lower) or np.any(hi > model.input_upper):
            raise SolverError(f"u_lower, u_upper: expected a box within the model's "
                              f"{model.input_lower.tolist()} .. {model.input_upper.tolist()}, "
                              f"got {lo.tolist()} .. {hi.tolist()}")
        self.u_lower, self.u_upper = lo, hi
        if linear is None:
            linear = linearize(model, performance(model).trim(s.design_brake, 0.0), "wind")
        where = f"PolePlacement on {linear.vehicle} ({linear.formulation})"
        if linear.state_names != WIND_STATES or linear.input_names != INPUTS or \
                linear.dt is not None:
            raise SolverError(f"{where}: expected a continuous model with states "
                              f"{list(WIND_STATES)} and inputs {list(INPUTS)}, got "
                              f"{list(linear.state_names)}, {list(linear.input_names)}, "
                              f"dt = {linear.dt}")
        if float(np.max(np.abs(linear.xdot0))) > 1e-8:
            raise SolverError(f"{where}: expected an equilibrium (a straight glide), got "
                              f"max |xdot0| = {np.max(np.abs(linear.xdot0)):.3g}")
        if np.any(linear.u0 <= lo) or np.any(linear.u0 >= hi):
            raise SolverError(f"{where}: expected the design input {linear.u0.tolist()} "
                              f"inside the box {lo.tolist()} .. {hi.tolist()}")
        self.linear = linear
        A, B = linear.A, linear.B
        C = np.zeros((len(OUTPUTS), _NZ))
        C[0, WIND_STATES.index(OUTPUTS[0])] = C[1, WIND_STATES.index(OUTPUTS[1])] = 1.0
        self.C = C
        try:
            check_controllability(A, B, C, s.rank_tol, WIND_STATES)
        except SolverError as exc:
            hint = (" (seed6 has no side force: the asymmetric brake turns the nose but not the "
                    "track; see docs/linearization.md and use rigid6)"
                    if linear.formulation == "seed6" else "")
            raise SolverError(f"{where} at delta_s = {linear.u0[0]:g}: {exc}{hint}") from exc
        poles = s.poles if s.poles is not None else default_poles(
            linear, s.bandwidth, s.damping, s.keep_damping, s.structure)
        self.poles = np.asarray(poles, dtype=complex)
        self.K, self.Ki = self._design(A, B, C, s)
        self._Ki_inv: Array = np.zeros((2, 2))
        if s.anti_windup == "back_calculation":
            if np.linalg.cond(self.Ki) > 1e10:
                raise SolverError(f"back_calculation: expected an invertible Ki, got condition "
                                  f"number {np.linalg.cond(self.Ki):.3g}")
            self._Ki_inv = np.asarray(np.linalg.inv(self.Ki), dtype=np.float64)
        rho = float(np.max(np.abs(self.discrete_closed_loop_poles())))
        if rho >= 1.0:
            raise SolverError(f"{where}: expected a stable sampled loop at dt = {s.dt:g} s, got "
                              f"spectral radius {rho:.4g}; shorten dt or slow the poles")
        self.reset()

    def _design(self, A: Array, B: Array, C: Array, s: PolePlacementSettings
                ) -> tuple[Array, Array]:
        n_aug = len(AUGMENTED_STATES)
        check_poles(self.poles, n_aug, 2)
        if s.structure == "coupled":
            return davison_gains(A, B, C, self.poles, s.rank_tol)
        Aa, Ba = augment(A, B, C)
        norm = max(float(np.max(np.abs(Aa))), float(np.max(np.abs(Ba))))
        cross = max(float(np.max(np.abs(Aa[np.ix_(LON, LAT)]))),
                    float(np.max(np.abs(Aa[np.ix_(LAT, LON)]))),
                    float(np.max(np.abs(Ba[list(LON), 1]))),
                    float(np.max(np.abs(Ba[list(LAT), 0]))))
        if cross > 1e-9 * norm:
            raise SolverError(f"structure='decoupled': expected uncoupled longitudinal and "
                              f"lateral blocks (a straight glide), got a coupling of "
                              f"{cross / norm:.3g} relative; use structure='coupled'")
        Kfull = np.zeros((2, n_aug))
        for j, (idx, poles) in enumerate(((LON, self.poles[:5]), (LAT, self.poles[5:]))):
            st = list(idx[:-1])
            try:
                K, Ki = davison_gains(A[np.ix_(st, st)], B[st, j:j + 1], C[j:j + 1, st], poles,
                                      s.rank_tol)
            except SolverError as exc:
                block = ("longitudinal", "lateral")[j]
                raise SolverError(f"{block} block {[AUGMENTED_STATES[i] for i in idx]}: "
                                  f"{exc}") from exc
            Kfull[j, st] = K[0]
            Kfull[j, idx[-1]] = Ki[0, 0]
        return Kfull[:, :_NZ], Kfull[:, _NZ:]

    # ------------------------------------------------------------------ analysis
    def augmented(self) -> tuple[Array, Array]:
        """The augmented pair ``([[A, 0], [C, 0]], [[B], [0]])`` of the design."""
        return augment(self.linear.A, self.linear.B, self.C)

    def closed_loop_poles(self) -> CArray:
        """Eigenvalues of the continuous closed loop ``A_aug - B_aug [K, Ki]``, 1/s, sorted."""
        Aa, Ba = self.augmented()
        return sorted_poles(np.linalg.eigvals(Aa - Ba @ np.hstack([self.K, self.Ki])))

    def discrete_closed_loop_poles(self) -> CArray:
        """Eigenvalues of the loop as run: ZOH plant at ``dt``, forward-Euler integrators."""
        dt = self.settings.dt
        d = discretize(self.linear, dt)
        M = np.block([[d.A - d.B @ self.K, -d.B @ self.Ki], [dt * self.C, np.eye(2)]])
        ev = np.linalg.eigvals(M)
        return ev[np.argsort(-np.abs(ev))]

    # ------------------------------------------------------------------ running
    def reset(self) -> None:
        """Zero the integrators and forget the engagement heading."""
        self.xi = np.zeros(2)
        self._psi0: float | None = None

    def step(self, t: float, estimate: Estimate, reference: AttitudeReference) -> StepResult:
        """One step of the :class:`~mpc_parafoil.control.base.Controller` contract:
        :meth:`solve` on the estimate's state and wind.

        Parameters
        ----------
        t : float
            Time, s (the law does not depend on it).
        estimate : Estimate
            Navigation output.
        reference : AttitudeReference
            Angle of attack and heading to hold, rad.
        """
        return self.solve(estimate.x, reference.alpha, reference.heading, wind=estimate.wind)

    def solve(self, x: npt.ArrayLike, alpha_ref: float, psi_ref: float,
              wind: npt.ArrayLike = (0.0, 0.0, 0.0)) -> StepResult:
        """One sample of the law; advances the integrators by ``dt``.

        The heading of the operating point is the measured ``psi`` at the first step after
        construction or :meth:`reset` (the dynamics do not depend on heading, so this is the
        same linear model and the engagement is bumpless).

        Parameters
        ----------
        x : (12,) array
            Model state (SI units, rad).
        alpha_ref : float
            Wind-axes angle of attack reference, rad (:func:`alpha_for_glide_ratio`).
        psi_ref : float
            Heading reference, rad.
        wind : (3,) array
            Wind at the vehicle, north-east-up, m/s (``alpha`` and ``VT`` are air-relative).

        Returns
        -------
        StepResult
            ``u = [delta_s, delta_a]`` (absolute, saturated); ``info`` holds ``u_unsaturated``,
            ``saturated``, ``error`` ``[alpha - alpha_ref, psi - psi_ref]`` (rad), ``xi`` (after
            the update) and ``integrating``. Non-finite numbers in ``x``, ``wind`` or the
            references give the safe command instead, the design trim's brakes (status
            ``FAILED``, ``Fallback.SAFE_COMMAND``, counted in :attr:`fallbacks`; the
            integrators are left as they are), like the MPCs' fallback.

        Raises
        ------
        SolverError
            If ``x`` or ``wind`` has the wrong size, or a reference is not a number.
        """
        t0 = time.perf_counter()
        x_ = np.asarray(x, dtype=float).ravel()
        w_ = np.asarray(wind, dtype=float).ravel()
        if x_.size != len(STATE_NAMES):
            raise SolverError(f"x: expected {len(STATE_NAMES)} finite state values, got "
                              f"{x_.size}: {x_}")
        if w_.size != 3:
            raise SolverError(f"wind: expected 3 finite values, m/s, got {w_}")
        for name, val in (("alpha_ref", alpha_ref), ("psi_ref", psi_ref)):
            if isinstance(val, bool) or not isinstance(val, int | float | np.floating):
                raise SolverError(f"{name}: expected a finite angle in rad, got {val!r}")
        if not (np.all(np.isfinite(x_)) and np.all(np.isfinite(w_))
                and math.isfinite(alpha_ref) and math.isfinite(psi_ref)):
            self.fallbacks += 1
            u_safe = np.clip(self.linear.u0, self.u_lower, self.u_upper)
            return StepResult(u=u_safe, status=SolveStatus.FAILED,
                              fallback=Fallback.SAFE_COMMAND,
                              solve_time=time.perf_counter() - t0, plan=u_safe[None, :],
                              info={"reason": "non-finite input"})
        info = self._law(x_, w_, alpha_ref, psi_ref)
        u = info.pop("u")
        return StepResult(u=u, status=SolveStatus.NOT_AN_OPTIMIZER,
                          solve_time=time.perf_counter() - t0, plan=u[None, :], info=info)

    def _law(self, x: Array, wind: Array, alpha_ref: float, psi_ref: float) -> dict[str, Any]:
        """The law on finite numbers: the saturated command ``u`` and what :meth:`solve` reports
        in ``info``; advances the integrators."""
        s = self.settings
        xa = x.copy()
        if np.any(wind != 0.0):  # the air-relative velocity
            C_bi = np.asarray(dcm_body_from_ned(*x[_ATTITUDE]), dtype=float)
            xa[_VELOCITY] -= C_bi @ np.array([wind[0], wind[1], -wind[2]])
        z = wind_axes_state(xa)
        if self._psi0 is None:
            self._psi0 = float(z[_PSI])
        dz = z - self.linear.x0
        dz[_PSI] = z[_PSI] - self._psi0
        e_psi = z[_PSI] - psi_ref
        e = np.array([z[_ALPHA] - alpha_ref, _wrap(e_psi) if s.wrap_heading else e_psi])
        u_raw = self.linear.u0 - self.K @ dz - self.Ki @ self.xi
        u = np.clip(u_raw, self.u_lower, self.u_upper)
        high, low = u_raw > self.u_upper, u_raw < self.u_lower
        integrating = np.ones(2, dtype=bool)
        if s.anti_windup == "conditional":
            du = -self.Ki * e[None, :]  # du[j, i]: push of integrator i on input j
            worse = (high[:, None] & (du > 0.0)) | (low[:, None] & (du < 0.0))
            integrating = ~np.any(worse, axis=0)
            self.xi = self.xi + s.dt * e * integrating
        elif s.anti_windup == "back_calculation":
            self.xi = self.xi + s.dt * (e - s.back_calculation_gain * self._Ki_inv @ (u - u_raw))
        else:
            self.xi = self.xi + s.dt * e
        return {"u": u, "u_unsaturated": u_raw, "saturated": high | low, "error": e,
                "xi": self.xi.copy(), "integrating": integrating}
