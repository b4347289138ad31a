"""Autopilots: guidance and control together, from an estimate to a brake command.

* :class:`MPCAutopilot` - the Slegers-Costello heading MPC on ``delta_a`` (heading reference
  over the horizon from :func:`~mpc_parafoil.guidance.reference.heading_reference`) and the
  glide-slope PI loop on ``delta_s`` (altitude error to the path). The symmetric brake is a PI
  loop, not a second MPC: the longitudinal modes are fast and well damped (-12 +- 15j 1/s, phugoid
  damping 0.34), a brake step reaches its steady glide in a few seconds, and the loop only needs
  to trade a small altitude error along a path that is already feasible.
* :class:`PolePlacementAutopilot` - the seed's design: the seed's lookahead guidance (heading
  command through the wind triangle, glide-ratio command) and the Davison pole-placement law on
  ``[alpha, psi]`` driving both brakes.
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.linearize import wind_axes_state
from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.control.base import (
    AttitudeReference,
    Fallback,
    LateralReference,
    PathReference,
    SolveStatus,
    StepResult,
)
from mpc_parafoil.control.glide import GlideSlopeHold, GlideSlopeSettings
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.control.pole_placement import PolePlacement, PolePlacementSettings
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.flight.glide_energy import SpeedTable
from mpc_parafoil.flight.loop import AutopilotOutput
from mpc_parafoil.guidance.energy import energy_state
from mpc_parafoil.guidance.lookahead import LookaheadCommand, LookaheadSettings, lookahead_command
from mpc_parafoil.guidance.mean_wind import MeanWindEstimator, MeanWindSettings
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import Plan, Replanner
from mpc_parafoil.guidance.progress import PathProgress
from mpc_parafoil.guidance.reference import (
    HeadingReference,
    heading_reference,
    position_reference,
)
from mpc_parafoil.guidance.turn_budget import TurnBudget
from mpc_parafoil.model import STATE_NAMES, ParafoilModel
from mpc_parafoil.world.navigation import Estimate

__all__ = ["MPCAutopilot", "NMPCAutopilot", "PolePlacementAutopilot", "ReplanningAutopilot"]

Array = npt.NDArray[np.float64]
T = TypeVar("T")
PSI = STATE_NAMES.index("psi")  # the heading's place in the model state


def _references(heading_ref: float, estimate: Estimate, cmd: LookaheadCommand,
                **extra: float) -> dict[str, float]:
    """What every autopilot logs: heading and its reference, and the path errors."""
    return {"heading_ref": heading_ref, "heading": float(estimate.x[PSI]),
            "cross_track": cmd.cross_track, "altitude_error": cmd.altitude_error,
            "along": cmd.along, **extra}


def _turn_cap(model: ParafoilModel, budget: TurnBudget | None, design_brake: float) -> float:
    """The most a heading reference may ask, rad/s: the shared budget's ``controller_rate``,
    or without one that of a :class:`~mpc_parafoil.guidance.turn_budget.TurnBudget` with its
    default fraction on the steady full-aileron turn at the design brake."""
    if budget is None:
        rate = abs(performance(model).trim(design_brake, 1.0).turn_rate)
        budget = TurnBudget(np.array([design_brake]), np.array([rate]),
                            control_brake=design_brake)
    if not isinstance(budget, TurnBudget):
        raise GuidanceError(f"budget: expected a TurnBudget, got {type(budget).__name__}")
    return budget.controller_rate


def _check_feedforward(feedforward: str) -> str:
    if feedforward not in ("track", "path"):
        raise GuidanceError(f"feedforward: expected 'track' or 'path', got {feedforward!r}")
    return feedforward


def _hold(u: Array, reason: str) -> AutopilotOutput:
    """Documented fallback when guidance cannot give a command: hold the last command."""
    res = StepResult(u=np.asarray(u, float).copy(), status=SolveStatus.FAILED,
                     fallback=Fallback.SAFE_COMMAND, info={"reason": reason})
    return AutopilotOutput(command=np.asarray(u, float).copy(), lateral=res, longitudinal=res,
                           references={})


class MPCAutopilot:
    """Heading MPC plus glide-slope hold (see the module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The design model (normally ``rigid6``).
    path : PathDatabase
        The planned path.
    settings : LinearMPCSettings, optional
        MPC settings (its ``dt`` is the autopilot's rate).
    glide : GlideSlopeSettings, optional
        Glide-slope loop; by default ``kp = 0.02 1/m``, no integral, in ``energy`` mode, the
        loop's defaults in ``path`` mode, trim brake at the MPC's design brake.
    lookahead : LookaheadSettings, optional
        Lookahead used for the heading reference and the path errors.
    reference_method : {"pursuit", "lagrange"}
        How the heading reference is built.
    glide_mode : {"energy", "path"}
        ``energy``: the symmetric brake is set for the ground glide ratio that ends the remaining
        path at its end altitude (from the glide polar and the wind triangle on the current
        track), trimmed by the PI loop; ``path``: the PI loop on the altitude error alone.
    budget : TurnBudget, optional
        The turn-rate budget the plan was made with: the heading reference never asks more
        than its ``controller_rate`` (default: the same rule at the MPC's design brake).
    feedforward : {"track", "path"}
        How the energy feedforward brake counts the rest of the path
        (:meth:`SpeedTable.energy_brake`); ``"track"`` by measurement (docs/controllers.md,
        "Glide-slope hold": ``"path"`` put 9 of 16 seeded calm default drops through against
        15 of 16).
    """

    name = "lmpc"

    def __init__(
        self,
        model: ParafoilModel,
        path: PathDatabase,
        settings: LinearMPCSettings | None = None,
        glide: GlideSlopeSettings | None = None,
        lookahead: LookaheadSettings | None = None,
        reference_method: str = "pursuit",
        glide_mode: str = "energy",
        budget: TurnBudget | None = None,
        feedforward: str = "track",
    ) -> None:
        if glide_mode not in ("energy", "path"):
            raise GuidanceError(f"glide_mode: expected 'energy' or 'path', got {glide_mode!r}")
        self.glide_mode = glide_mode
        self.feedforward = _check_feedforward(feedforward)
        self.path = path
        self.mpc = LinearMPC(model, settings)
        s = self.mpc.settings
        self.dt = s.dt
        self.speed = SpeedTable(model)
        self.horizontal_airspeed = self.speed(s.design_brake)
        if glide is None:
            # with the energy feedforward the loop only trims: a high gain fights the
            # feedforward (measured on the default drop: kp = 0.15 1/m puts 11 of 20 seeded
            # drops through, kp = 0.02 1/m and no integral 20 of 20)
            glide = (GlideSlopeSettings(kp=0.02, ki=0.0, trim_brake=s.design_brake)
                     if glide_mode == "energy" else GlideSlopeSettings(trim_brake=s.design_brake))
        self.glide = GlideSlopeHold(glide)
        self.lookahead = lookahead or LookaheadSettings()
        self.reference_method = reference_method
        self.max_turn_rate = _turn_cap(model, budget, s.design_brake)
        self.progress = PathProgress()
        self._u_prev = np.array([s.design_brake, 0.0])

    def _guidance(self, estimate: Estimate, airspeed: float, along: tuple[float, float] | None
                  ) -> tuple[HeadingReference, LookaheadCommand]:
        s = self.mpc.settings
        ref = heading_reference(self.path, estimate, estimate.wind, airspeed, s.dt, s.horizon,
                                method=self.reference_method,  # type: ignore[arg-type]
                                settings=self.lookahead, max_turn_rate=self.max_turn_rate,
                                along_range=along)
        cmd = lookahead_command(self.path, estimate, estimate.wind, self.lookahead, airspeed,
                                along_range=along)
        return ref, cmd

    def _energy_brake(self, cmd: LookaheadCommand, estimate: Estimate) -> StepResult:
        """Brake for the ground glide ratio that ends the remaining path at its end altitude,
        plus the PI loop on what is left (the altitude error to the path, at a low gain)."""
        trim_brake = self.speed.energy_brake(self.path, cmd, estimate,
                                             self.glide.settings.trim_brake,
                                             feedforward=self.feedforward)
        pi = self.glide.step(cmd.altitude_error, self.dt)
        u = float(np.clip(trim_brake + (pi.u[0] - self.glide.settings.trim_brake), 0.0, 1.0))
        return StepResult(u=np.array([u]), status=pi.status, plan=np.array([[u]]),
                          info={"feedforward_brake": trim_brake})

    def reset(self) -> None:
        """Forget the previous flight."""
        self.mpc.reset()
        self.glide.reset()
        self.progress.reset()
        self._u_prev = np.array([self.mpc.settings.design_brake, 0.0])

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        """The command for the next ``dt`` seconds.

        Parameters
        ----------
        t : float
            Time, s.
        estimate : Estimate
            Navigation output.
        """
        self.horizontal_airspeed = self.speed(float(self._u_prev[0]))
        along = self.progress.window(self.path, estimate.x)
        try:
            ref, cmd = self.speed.guide(lambda v: self._guidance(estimate, v, along),
                                        self.horizontal_airspeed)
        except GuidanceError as exc:
            return _hold(self._u_prev, str(exc))
        self.progress.update(self.path, cmd.along, estimate.x)
        lat = self.mpc.step(t, estimate, LateralReference(ref.heading, float(self._u_prev[1])))
        if self.glide_mode == "energy":
            lon = self._energy_brake(cmd, estimate)
        else:
            lon = self.glide.step(cmd.altitude_error, self.dt)
        u = np.array([lon.u[0], lat.u[0]])
        self._u_prev = u
        return AutopilotOutput(
            command=u, lateral=lat, longitudinal=lon,
            references=_references(float(ref.heading[0]), estimate, cmd),
        )


class PolePlacementAutopilot:
    """The seed's lookahead guidance with the Davison pole-placement law (module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The design model.
    path : PathDatabase
        The planned path.
    settings : PolePlacementSettings, optional
        Controller settings (its ``dt`` is the autopilot's rate).
    lookahead : LookaheadSettings, optional
        The seed's lookahead.
    """

    name = "pp"

    def __init__(
        self,
        model: ParafoilModel,
        path: PathDatabase,
        settings: PolePlacementSettings | None = None,
        lookahead: LookaheadSettings | None = None,
    ) -> None:
        self.path = path
        self.pp = PolePlacement(model, settings)
        self.dt = self.pp.settings.dt
        self.lookahead = lookahead or LookaheadSettings()
        self.speed = SpeedTable(model)
        self.horizontal_airspeed = self.speed(self.pp.settings.design_brake)
        self._last_brake = self.pp.settings.design_brake
        self.progress = PathProgress()
        # glide ratio -> wind-axes alpha, on the branch from best glide to full brake
        polar = performance(model).speed_polar
        g = np.asarray(polar.glide_ratio)
        best = int(np.argmax(g))
        alphas = np.array([wind_axes_state(tr.x)[2] for tr in polar.trims])
        self._g_table = g[best:][::-1]
        self._alpha_table = alphas[best:][::-1]
        self._hs_table = np.asarray(polar.horizontal_speed)[best:][::-1]

    def reset(self) -> None:
        """Forget the previous flight."""
        self.pp.reset()
        self.progress.reset()
        self._last_brake = self.pp.settings.design_brake

    def alpha_reference(self, air_glide_ratio: float) -> float:
        """Wind-axes angle of attack of the straight glide with this still-air glide ratio, rad
        (clipped to the polar's range above best glide).

        Parameters
        ----------
        air_glide_ratio : float
            Glide ratio through the air.
        """
        g = float(np.clip(air_glide_ratio, self._g_table[0], self._g_table[-1]))
        return float(np.interp(g, self._g_table, self._alpha_table))

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        """The command for the next ``dt`` seconds.

        Parameters
        ----------
        t : float
            Time, s.
        estimate : Estimate
            Navigation output.
        """
        self.horizontal_airspeed = self.speed(self._last_brake)
        along = self.progress.window(self.path, estimate.x)
        try:
            cmd = self.speed.guide(lambda v: lookahead_command(
                self.path, estimate, estimate.wind, self.lookahead, v, along_range=along),
                self.horizontal_airspeed)
        except GuidanceError as exc:
            return _hold(np.array([self._last_brake, 0.0]), str(exc))
        self.progress.update(self.path, cmd.along, estimate.x)
        # the commanded ground glide ratio, through the air: scale by airspeed over groundspeed
        # (an aim point not below the vehicle asks for an infinite glide ratio: the flattest
        # glide of the polar, by the clipping in alpha_reference; so does a ground speed of
        # 0.1 m/s or less along the track, the limit of the ratio: a gust as strong as the
        # airspeed on the nose, where no glide makes headway)
        if not math.isfinite(cmd.ground_speed):
            return _hold(np.array([self._last_brake, 0.0]),
                         f"lookahead: expected a finite ground speed, got {cmd.ground_speed}")
        g_air = (cmd.glide_ratio * self.horizontal_airspeed / cmd.ground_speed
                 if cmd.ground_speed > 0.1 else math.inf)
        alpha_ref = self.alpha_reference(g_air)
        res = self.pp.step(t, estimate, AttitudeReference(alpha_ref, cmd.heading))
        self._last_brake = float(res.u[0])
        return AutopilotOutput(
            command=np.asarray(res.u, float), lateral=res, longitudinal=res,
            references=_references(cmd.heading, estimate, cmd, alpha_ref=alpha_ref),
        )


class NMPCAutopilot:
    """The nonlinear MPC on the full model, tracking the path's position and heading references.

    Each step takes the energy feedforward brake (the symmetric brake whose ground glide ratio
    ends the remaining path at its end altitude, as in :class:`MPCAutopilot`) as the centre of
    the ``delta_s`` weight and as the speed the references advance at, the position reference
    (where the vehicle should be along the path at each step of the horizon, advanced at the
    wind-triangle ground speed) and the course (or heading) reference of the pursuit law of
    :func:`~mpc_parafoil.guidance.reference.heading_reference`, both extended past the path's
    end along its last segment (``beyond_end="extend"``: a window is flown through), and
    commands both brakes.

    Parameters
    ----------
    model : ParafoilModel
        The design model (normally ``rigid6``).
    path : PathDatabase
        The planned path.
    settings : NMPCSettings, optional
        NMPC settings (its ``dt`` is the autopilot's rate).
    lookahead : LookaheadSettings, optional
        Lookahead used for the references and the path errors.
    budget : TurnBudget, optional
        The plan's turn-rate budget: the heading reference never asks more than its
        ``controller_rate`` (default: the same rule at ``delta_s = 0.5``).
    feedforward : {"path", "track"}
        How the energy feedforward brake counts the rest of the path
        (:meth:`SpeedTable.energy_brake`); ``"path"`` by measurement (docs/controllers.md,
        "Glide-slope hold": 16 of 16 seeded calm default drops through against 14 of 16 with
        ``"track"``).
    """

    name = "nmpc"

    def __init__(self, model: ParafoilModel, path: PathDatabase,
                 settings: NMPCSettings | None = None,
                 lookahead: LookaheadSettings | None = None,
                 budget: TurnBudget | None = None, feedforward: str = "path") -> None:
        self.feedforward = _check_feedforward(feedforward)
        self.path = path
        self.nmpc = NonlinearMPC(model, settings)
        self.dt = self.nmpc.settings.dt
        self.lookahead = lookahead or LookaheadSettings()
        self.speed = SpeedTable(model)
        self.horizontal_airspeed = self.speed(0.5)
        self.max_turn_rate = _turn_cap(model, budget, 0.5)
        self.progress = PathProgress()
        self._u_prev = np.array([0.5, 0.0])

    def reset(self) -> None:
        """Forget the previous flight."""
        self.nmpc.reset()
        self.progress.reset()
        self._u_prev = np.array([0.5, 0.0])

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        """The command for the next ``dt`` seconds.

        Parameters
        ----------
        t : float
            Time, s.
        estimate : Estimate
            Navigation output.
        """
        s = self.nmpc.settings
        # the brake the energy balance asks for sets the speed the references advance at (the
        # brake applied last would lock the loop at its own speed: a reference that advances at
        # the current speed penalizes any brake change in the along-track error)
        along = self.progress.window(self.path, estimate.x)
        try:
            cmd = self.speed.guide(lambda v: lookahead_command(
                self.path, estimate, estimate.wind, self.lookahead, v, along_range=along),
                self.speed(float(self._u_prev[0])))
        except GuidanceError as exc:
            return _hold(self._u_prev, str(exc))
        self.progress.update(self.path, cmd.along, estimate.x)
        # the vertical wind as estimated, not expected_updraft's mean over the time to go:
        # measured on seeded light-turbulence default drops, that mean raises the NMPC's
        # median |vertical| (seeds 8-23, r_ds = 1: 4.53 against 3.78 m, its |lateral| 0.53
        # against 0.77 m; with r_ds = 0.1 on 8 seeds 5.64 against 5.65 m and 1.07 against
        # 0.45 m), while it helps the linear MPC (module function's docstring)
        ds_ref = float(np.clip(self.speed.energy_brake(self.path, cmd, estimate, s.design_brake,
                                                       expected_gust=False,
                                                       feedforward=self.feedforward),
                               s.ds_min, s.ds_max))
        self.horizontal_airspeed = self.speed(ds_ref)
        sink = float(np.interp(ds_ref, self.speed.brakes, self.speed.sinks))

        def guidance(v: float) -> tuple[Any, Any]:
            pos = position_reference(self.path, estimate, estimate.wind, v, sink, s.dt,
                                     s.horizon, settings=self.lookahead, beyond_end="extend",
                                     along_range=along)
            head = heading_reference(self.path, estimate, estimate.wind, v, s.dt, s.horizon,
                                     settings=self.lookahead, max_turn_rate=self.max_turn_rate,
                                     beyond_end="extend", along_range=along)
            return pos, head

        try:
            pos, head = self.speed.guide(guidance, self.horizontal_airspeed)
        except GuidanceError as exc:
            return _hold(self._u_prev, str(exc))
        angles = head.track if s.heading_error == "course" else head.heading
        res = self.nmpc.step(t, estimate, PathReference(pos.positions, angles, pos.track,
                                                        self._u_prev, ds_ref))
        res.info["feedforward_brake"] = ds_ref
        u = np.asarray(res.u, dtype=float).ravel()
        self._u_prev = u
        return AutopilotOutput(
            command=u, lateral=res, longitudinal=res,
            references=_references(float(head.heading[0]), estimate, cmd),
        )


class ReplanningAutopilot:
    """Any autopilot with in-flight re-planning: every ``every`` seconds the
    :class:`~mpc_parafoil.guidance.planner.Replanner` checks the estimate against the plan
    (mean-wind change, deviation, the brake authority left; rate-limited, frozen at the very
    end) and, when it makes a new plan, the inner autopilot flies the new
    path from then on. The re-planner is given the horizontal mean wind
    (:class:`~mpc_parafoil.guidance.mean_wind.MeanWindEstimator` of the navigation's wind,
    which with perfect navigation is the true air data), never the gust.

    Parameters
    ----------
    inner : Autopilot
        An autopilot with a ``path`` attribute (all of this module's).
    plan : Plan
        The plan flown at release.
    replanner : Replanner
        Re-planning rules and the envelope.
    every : float
        Seconds between checks.
    mean_wind : MeanWindSettings, optional
        The mean-wind filter (default: the re-planner's ``wind_time_constant``); it starts at
        the plan's wind.
    """

    def __init__(self, inner: Any, plan: Plan, replanner: Replanner, every: float = 1.0,
                 mean_wind: MeanWindSettings | None = None) -> None:
        if not (math.isfinite(every) and every > 0.0):
            raise GuidanceError(f"every: expected a positive interval in s, got {every}")
        self.inner, self.replanner, self.every = inner, replanner, float(every)
        self.name, self.dt = inner.name, inner.dt
        self._first = plan
        self._wind_settings = (MeanWindSettings(replanner.settings.wind_time_constant)
                               if mean_wind is None else mean_wind)
        self._restart()

    def _restart(self) -> None:
        self.plan = self._first
        self._next = 0.0
        self._along: float | None = None
        self.mean_wind = MeanWindEstimator(self._wind_settings, initial=self._first.wind)

    def reset(self) -> None:
        """Back to the release plan."""
        self.inner.reset()
        self._restart()
        self.inner.path = self._first.path

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        """Check the plan when due, then the inner autopilot's command.

        Parameters
        ----------
        t : float
            Time, s.
        estimate : Estimate
            Navigation output.
        """
        wind = self.mean_wind.update(t, estimate.wind)
        if t >= self._next - 1e-9:
            self._next = t + self.every
            new = self.replanner.update(t, estimate.x[:3], float(estimate.x[PSI]),
                                        wind, self.plan, self._along)
            if new is not self.plan:
                self.plan = new
                self.inner.path = new.path
        out = self.inner.step(t, estimate)
        self._along = float(out.references["along"]) if "along" in out.references else None
        out.references["replans"] = float(self.replanner.count)
        if self._along is not None:
            out.references["authority"] = energy_state(
                self.plan.path, self._along, float(estimate.x[2]), self.replanner.envelope,
                wind).authority
        return out
