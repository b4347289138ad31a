"""Open-loop simulation of a :class:`~mpc_parafoil.model.ParafoilModel`.

The plant is integrated with a fixed-step RK4 built as a CasADi Function (``method="rk4"``), or with
CasADi's adaptive CVODES integrator as a reference (``method="cvodes"``). Inputs and wind are held
constant over each step (zero-order hold).

Controls may be

* a constant ``(delta_s, delta_a)``;
* a :class:`ControlSchedule` (piecewise constant in time);
* a callback ``u(t, x) -> (2,)``.

Wind may be ``None`` (still air), a constant north-east-up vector (m/s), a callable
``w(t, position_neu) -> (3,)`` or any object with a method ``at(t, position) -> (3,)``.

When controls do not depend on the state and the wind is constant, the run goes through
``mapaccum`` in chunks of steps, one native call per chunk; otherwise one call per step.

With ``compile=True`` the compiled step, chunk and air-data functions are called through
:class:`~mpc_parafoil.jit.NativeFunction` directly on preallocated numpy buffers (no conversion
to ``casadi.DM``); the numbers are those of the same compiled library called through CasADi.

Health checks (:meth:`Simulator.health`, :mod:`mpc_parafoil.simulation.health`,
``docs/robustness.md``): every new sample is checked for divergence, the pitch singularity and the
stall (by default below :data:`STALL_FRACTION` times the airspeed of the trimmed straight glide at
full symmetric brake, :func:`default_stall_airspeed`), and the first one that fails ends the run
with its status, the trajectory stopping at the sample before it (the last good state). The initial
state must pass them (else :class:`~mpc_parafoil.errors.SimulationError`).

The module hands on the names of its parts: :class:`ControlSchedule`
(:mod:`mpc_parafoil.simulation.schedule`), :class:`Health` and the limits
(:mod:`mpc_parafoil.simulation.health`), :func:`release_state`
(:mod:`mpc_parafoil.simulation.release`), :func:`simulate_batch`
(:mod:`mpc_parafoil.simulation.batch`, raw rectangular histories that check nothing) and
:func:`wind_function` (:mod:`mpc_parafoil.world.wind`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.performance import STALL_FRACTION, performance
from mpc_parafoil.errors import SimulationError
from mpc_parafoil.jit import CompileError, NativeFunction, compiled_native
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import reference_integrator, rk4_step, rk4_steps
from mpc_parafoil.simulation.batch import MAX_STEPS, simulate_batch
from mpc_parafoil.simulation.health import (
    DIVERGENCE_RATE,
    DIVERGENCE_SPEED,
    PITCH_MARGIN_DEG,
    PITCH_STATES,
    Health,
    HealthChecks,
)
from mpc_parafoil.simulation.release import release_state
from mpc_parafoil.simulation.schedule import ControlSchedule, ControlsLike, control_function
from mpc_parafoil.simulation.trajectory import Trajectory
from mpc_parafoil.world.wind import wind_function

__all__ = [
    "DIVERGENCE_RATE",
    "DIVERGENCE_SPEED",
    "MAX_STEPS",
    "PITCH_MARGIN_DEG",
    "PITCH_STATES",
    "STALL_FRACTION",
    "ControlSchedule",
    "Health",
    "Simulator",
    "default_stall_airspeed",
    "release_state",
    "simulate",
    "simulate_batch",
    "wind_function",
]

Array = npt.NDArray[np.float64]
WindLike = Any  # None | (3,) | Callable[[float, Array], ArrayLike] | object with .at(t, pos)
Method = Literal["rk4", "cvodes"]

MIN_AIRSPEED = 0.1  # m/s: below this the air-data angles are undefined
AIR_BLOCK = 1000  # samples per native call of the compiled air-data map
_F64 = 8  # bytes per float64


def default_stall_airspeed(model: ParafoilModel) -> float:
    """The default stall threshold of a model: :data:`STALL_FRACTION` times the airspeed of its
    trimmed straight glide at full symmetric brake, m/s.

    The trim is computed once per model (:func:`~mpc_parafoil.analysis.performance.performance`).
    When there is no trimmed glide at full brake the one at zero brake is used, and when there
    is none at all (e.g. ``seed6`` with the Munk moment, which diverges in pitch) the threshold
    is 0 (no stall check).

    Parameters
    ----------
    model : ParafoilModel
        The plant.

    Returns
    -------
    float
        Canopy airspeed, m/s.
    """
    return performance(model).stall_airspeed


class Simulator:
    """Fixed-step simulator of one model; builds (and optionally compiles) its Functions once.

    Parameters
    ----------
    model : ParafoilModel
        The plant.
    dt : float
        Step, s.
    method : {"rk4", "cvodes"}
        Fixed-step RK4, or the adaptive reference integrator sampled every ``dt``.
    compile : bool
        Compile the RK4 Functions to native code (needs a C compiler; falls back to CasADi's
        virtual machine with ``compiled_ok = False`` when there is none).
    chunk : int
        Steps per native call on the fast path.
    stall_airspeed : float, optional
        Canopy airspeed below which a run ends as ``stall``, m/s; default
        :func:`default_stall_airspeed`; 0 switches the check off.

    Attributes
    ----------
    stall_airspeed : float
        The stall threshold in use, m/s.
    """

    def __init__(
        self,
        model: ParafoilModel,
        dt: float = 0.01,
        method: Method = "rk4",
        compile: bool = False,
        chunk: int = 500,
        stall_airspeed: float | None = None,
    ) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise SimulationError(f"dt: expected a positive step in s, got {dt}")
        if method not in ("rk4", "cvodes"):
            raise SimulationError(f"method: expected 'rk4' or 'cvodes', got {method!r}")
        if chunk < 1:
            raise SimulationError(f"chunk: expected >= 1 steps, got {chunk}")
        if stall_airspeed is not None and not (
                isinstance(stall_airspeed, int | float) and not isinstance(stall_airspeed, bool)
                and np.isfinite(stall_airspeed) and stall_airspeed >= 0.0):
            raise SimulationError(f"stall_airspeed: expected a finite airspeed >= 0 m/s or None, "
                                  f"got {stall_airspeed!r}")
        self.model = model
        self.dt = float(dt)
        self.method = method
        self.chunk = int(chunk)
        self.compiled_ok = False
        # the position (NEU, m) and the altitude among the states, by name
        self._up = model.state_index("pU")
        self._position = slice(model.state_index("pN"), self._up + 1)
        if stall_airspeed is None:
            self.stall_airspeed, note = performance(model).stall_reference
        else:
            self.stall_airspeed, note = float(stall_airspeed), "as given"
        self._air = model.air_data
        self._checks = HealthChecks(model, self.stall_airspeed, note, self._air,
                                    self._air_history)
        self._air_maps: dict[int, ca.Function] = {}
        self._native_step: NativeFunction | None = None
        self._native_many: NativeFunction | None = None
        self._native_air: NativeFunction | None = None
        if method == "rk4":
            step = rk4_step(model)
            many = rk4_steps(step, self.chunk)
            if compile:
                try:
                    (step, self._native_step), (many, self._native_many) = (
                        compiled_native(step), compiled_native(many)
                    )
                    self.compiled_ok = True
                except CompileError:
                    self.compiled_ok = False
                    self._native_step = self._native_many = None
                if self.compiled_ok:
                    try:
                        self._native_air = compiled_native(model.air_data.map(AIR_BLOCK))[1]
                    except CompileError:
                        self._native_air = None
            self._step: ca.Function = step
            self._many: ca.Function | None = many
        else:
            integ = reference_integrator(model, self.dt)
            self._step = integ
            self._many = None

    def step(self, x: npt.ArrayLike, u: npt.ArrayLike, wind: npt.ArrayLike) -> Array:
        """Advance one step ``dt`` with input and wind held (for closed loops).

        Parameters
        ----------
        x : (nx,) array
            State of the model.
        u : (2,) array
            ``[delta_s, delta_a]``, clipped to the input box.
        wind : (3,) array
            Wind, north-east-up, m/s.
        """
        x_, u_, w_ = self.model.check_vectors(x, u, wind)
        return self._one(x_, np.clip(u_, self.model.input_lower, self.model.input_upper), w_)

    def _one(self, x: Array, u: Array, w: Array) -> Array:
        if self.method == "rk4":
            return np.asarray(self._step(x, u, w, self.dt)).ravel()
        try:
            return np.asarray(self._step(x0=x, p=np.concatenate([u, w]))["xf"]).ravel()
        except RuntimeError as exc:
            raise SimulationError(f"reference integrator: expected success, got {exc}") from exc

    def run(
        self,
        x0: npt.ArrayLike,
        controls: ControlsLike = (0.0, 0.0),
        wind: WindLike = None,
        t_final: float = 60.0,
        stop_altitude: float | None = 0.0,
    ) -> Trajectory:
        """Simulate from ``x0`` (nx,) until ``t_final`` (s) or the stop altitude (m, up)."""
        model = self.model
        x0_, _, _ = model.check_vectors(x0, np.zeros(model.nu), np.zeros(3))
        if not (np.isfinite(t_final) and t_final > 0.0):
            raise SimulationError(f"t_final: expected a positive duration in s, got {t_final}")
        n_steps = int(np.ceil(t_final / self.dt - 1e-9))
        if n_steps > MAX_STEPS:
            raise SimulationError(
                f"t_final / dt: expected at most {MAX_STEPS} steps, got {n_steps}"
            )
        if stop_altitude is not None and x0_[self._up] <= stop_altitude:
            raise SimulationError(f"x0 altitude: expected above the stop altitude "
                                  f"{stop_altitude} m, got {x0_[self._up]} m")
        u_fn, sched = control_function(controls, model)
        w_fn, w_const = wind_function(wind)
        w0 = np.asarray(w_fn(0.0, x0_[self._position]), dtype=float).ravel()
        if w0.size != 3 or not np.all(np.isfinite(w0)):
            raise SimulationError(f"wind at t=0.000 s: expected 3 finite values, got "
                                  f"{w0.tolist()}")
        self.check_initial(x0_, w0)

        rows = n_steps + 1
        if sched is not None and w_const is not None and self._many is not None:
            # room for a whole last chunk, which the native path writes in place
            rows = -(-n_steps // self.chunk) * self.chunk + 1
        X = np.empty((rows, model.nx))
        U = np.empty((rows, model.nu))
        W = np.empty((rows, 3))
        X[0] = x0_
        times: Array = np.asarray(self.dt * np.arange(n_steps + 1), dtype=np.float64)
        if sched is not None and w_const is not None and self._many is not None:
            k_end, status, why = self._run_chunks(
                self._many, X, U, W, times, sched, w_const, n_steps, stop_altitude
            )
        else:
            k_end, status, why = self._run_steps(X, U, W, times, u_fn, w_fn, n_steps,
                                                 stop_altitude)
        U[k_end], W[k_end] = U[k_end - 1], W[k_end - 1]
        if status in ("ground", "altitude"):
            X[k_end], times[k_end] = self._interpolate(X, times, k_end, stop_altitude)
            reason = f"reached the stop altitude {stop_altitude:g} m at t = {times[k_end]:.3f} s"
        elif status == "completed":
            reason = f"reached t_final = {times[k_end]:.3f} s"
        else:  # a failed health check: end at the last good sample
            reason = f"{why} at t = {times[k_end]:.3f} s"
            k_end -= 1
        sl = slice(0, k_end + 1)
        X, U, W, times = X[sl].copy(), U[sl].copy(), W[sl].copy(), times[sl].copy()
        air = self._air_history(X, W)
        meta = {
            "vehicle": model.vehicle.name,
            "formulation": model.formulation,
            "munk_moment": model.options.munk_moment,
            "dt": self.dt,
            "method": self.method,
            "compiled": self.compiled_ok,
            "stall_airspeed": self.stall_airspeed,
            "reason": reason,
        }
        return Trajectory(t=times, x=X, u=U, wind=W, air=air, status=status, meta=meta,
                          state_names=model.state_names)

    def _run_chunks(
        self,
        many: ca.Function,
        X: Array,
        U: Array,
        W: Array,
        times: Array,
        sched: ControlSchedule,
        w_const: Array,
        n_steps: int,
        stop_altitude: float | None,
    ) -> tuple[int, str, str]:
        """Time-only controls and constant wind: one call of the ``chunk``-step function per chunk.

        Fills ``X``, ``U``, ``W`` (``U[j] = sched(t_j)``, ``W[j] = w_const``) and returns
        ``(k_end, status, reason)``: the first sample that fails a health check or is below
        ``stop_altitude``, or ``n_steps``. The compiled path writes each chunk into ``X`` in
        place (rows past the last step, present in ``X`` for that, repeat the last input, as the
        padding of the CasADi path).
        """
        c = self.chunk
        nat = self._native_many
        if nat is not None:
            U[: n_steps + 1] = sched(times)
            U[n_steps + 1 :] = U[n_steps]
            W[:] = w_const
            dts = np.full(c, self.dt)
            x_at, u_at, w_at, dt_at = (int(a.ctypes.data) for a in (X, U, W, dts))
            sx, su, sw = X.shape[1] * _F64, U.shape[1] * _F64, 3 * _F64
        for k in range(0, n_steps, c):
            m = min(c, n_steps - k)
            if nat is not None:
                nat.call_addresses(
                    (x_at + k * sx, u_at + k * su, w_at + k * sw, dt_at), (x_at + (k + 1) * sx,)
                )
            else:
                u_blk = sched(times[k : k + c])
                if u_blk.shape[0] < c:
                    u_blk = np.vstack([u_blk, np.repeat(u_blk[-1:], c - u_blk.shape[0], 0)])
                xs = np.asarray(many(X[k], u_blk.T, w_const, self.dt)).T[:m]
                U[k : k + m] = u_blk[:m]
                W[k : k + m] = w_const
                X[k + 1 : k + 1 + m] = xs
            end = self._first_event(X, w_const, range(k + 1, k + 1 + m), stop_altitude)
            if end is not None:
                return end
        return n_steps, "completed", ""

    def _run_steps(
        self,
        X: Array,
        U: Array,
        W: Array,
        times: Array,
        u_fn: Callable[[float, Array], Array],
        w_fn: Callable[[float, Array], Array],
        n_steps: int,
        stop_altitude: float | None,
    ) -> tuple[int, str, str]:
        """State-dependent controls or varying wind: one step per call; returns
        ``(k_end, status, reason)``. Each new sample is checked in the wind at its own time and
        place (computed once: it is also the wind held over the next step).

        The compiled step is called in place on the rows of ``X``, ``U`` and ``W``.
        """
        model, pos = self.model, self._position
        nat = self._native_step
        if nat is not None:
            dt1 = np.array([self.dt])
            x_at, u_at, w_at, dt_at = (int(a.ctypes.data) for a in (X, U, W, dt1))
            sx, su, sw = model.nx * _F64, model.nu * _F64, 3 * _F64

        def wind_at(j: int) -> Array:
            w_j = np.ravel(w_fn(float(times[j]), X[j, pos]))
            if w_j.size != 3 or not np.all(np.isfinite(w_j)):
                raise SimulationError(f"wind at t={times[j]:.3f} s: expected 3 finite "
                                      f"values, got {w_j.tolist()}")
            return w_j

        W[0] = wind_at(0)
        for k in range(n_steps):
            u_k = u_fn(float(times[k]), X[k])
            if u_k.size != model.nu or not np.all(np.isfinite(u_k)):
                raise SimulationError(f"controls at t={times[k]:.3f} s: expected "
                                      f"{model.nu} finite values, got {u_k.tolist()}")
            u_k = np.clip(u_k, model.input_lower, model.input_upper)
            w_k = W[k].copy()
            U[k] = u_k
            if nat is not None:
                nat.call_addresses(
                    (x_at + k * sx, u_at + k * su, w_at + k * sw, dt_at), (x_at + (k + 1) * sx,)
                )
            else:
                X[k + 1] = self._one(X[k], u_k, w_k)
            # no wind lookup at a non-finite position: the sample is diverged whatever the wind
            W[k + 1] = wind_at(k + 1) if np.all(np.isfinite(X[k + 1, pos])) else w_k
            end = self._first_event(X, W[k + 1], range(k + 1, k + 2), stop_altitude)
            if end is not None:
                return end
        return n_steps, "completed", ""

    def _air_history(self, X: Array, W: Array) -> Array:
        """``(airspeed, alpha, beta)`` at every sample, ``(N, 3)``."""
        nat = self._native_air
        if nat is None:
            n = len(X)
            if n not in self._air_maps:
                if len(self._air_maps) > 8:
                    self._air_maps.clear()
                self._air_maps[n] = self._air.map(n)
            return np.column_stack(
                [np.asarray(v).ravel() for v in self._air_maps[n](X.T, np.asarray(W).T)]
            )
        n = len(X)
        out = np.empty((3, -(-n // AIR_BLOCK) * AIR_BLOCK))
        xb, wb = np.empty((AIR_BLOCK, X.shape[1])), np.empty((AIR_BLOCK, 3))
        for s in range(0, n, AIR_BLOCK):
            e = min(s + AIR_BLOCK, n)
            if e - s == AIR_BLOCK:
                x_blk, w_blk = X[s:e], W[s:e]
            else:  # pad the last block with its last sample
                xb[: e - s], xb[e - s :] = X[s:e], X[e - 1]
                wb[: e - s], wb[e - s :] = W[s:e], W[e - 1]
                x_blk, w_blk = xb, wb
            nat([x_blk, w_blk], [out[0, s : s + AIR_BLOCK], out[1, s : s + AIR_BLOCK],
                                 out[2, s : s + AIR_BLOCK]])
        return np.ascontiguousarray(out[:, :n].T)

    def diverged(self, x: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Divergence flags of states ``x`` (nx,) or (M, nx), one per row
        (:meth:`~mpc_parafoil.simulation.health.HealthChecks.diverged`)."""
        return self._checks.diverged(x)

    def health(self, x: npt.ArrayLike, wind: npt.ArrayLike = (0.0, 0.0, 0.0)) -> Health:
        """The health checks of one state, in order: divergence (:meth:`diverged`), the pitch
        singularity (``|theta| >= 90 deg - PITCH_MARGIN_DEG`` for every pitch angle of
        :data:`PITCH_STATES` among the states), the stall (canopy airspeed below
        :attr:`stall_airspeed`).

        Parameters
        ----------
        x : (nx,) array
            State of the model (SI units, rad); may be non-finite.
        wind : (3,) array
            Wind at the vehicle, north-east-up, m/s.

        Returns
        -------
        Health
            ``ok``, or the first failed check and its reason.
        """
        block = np.asarray(x, dtype=float).reshape(1, -1)
        if block.shape[1] != self.model.nx:
            raise SimulationError(f"x: expected {self.model.nx} elements, got {block.shape[1]}")
        w = np.asarray(wind, dtype=float).ravel()
        if w.size != 3 or not np.all(np.isfinite(w)):
            raise SimulationError(f"wind: expected 3 finite values, m/s, got {w.tolist()}")
        found = self._checks.first_failure(block, w)
        return Health() if found is None else Health(found[1], found[2])

    def check_initial(self, x0: npt.ArrayLike, wind: npt.ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Raise unless ``x0`` can start a run: a canopy airspeed of at least 0.1 m/s and every
        check of :meth:`health` passed.

        Parameters
        ----------
        x0 : (nx,) array
            Initial state (SI units, rad).
        wind : (3,) array
            Wind at the vehicle at release, north-east-up, m/s.

        Raises
        ------
        SimulationError
            Naming the failed check.
        """
        x0_, _, w_ = self.model.check_vectors(x0, np.zeros(self.model.nu), wind)
        airspeed = float(self._air(x0_, w_)[0])
        if airspeed < MIN_AIRSPEED:
            raise SimulationError(f"x0: expected a canopy airspeed above {MIN_AIRSPEED} m/s, "
                                  f"got {airspeed}")
        h = self.health(x0_, w_)
        if not h.ok:
            raise SimulationError(f"x0: expected a state that passes the health checks, got "
                                  f"{h.status}: {h.reason}")

    def _first_event(
        self, X: Array, wind: Array, new: range, stop_altitude: float | None
    ) -> tuple[int, str, str] | None:
        block = X[new.start : new.stop]
        found = self._checks.first_failure(block, wind)
        n_ok = len(block) if found is None else found[0]
        below = (
            np.flatnonzero(block[:n_ok, self._up] <= stop_altitude)
            if stop_altitude is not None
            else np.zeros(0, dtype=int)
        )
        if below.size:
            return new.start + int(below[0]), ("ground" if stop_altitude == 0.0 else "altitude"), ""
        if found is None:
            return None
        return new.start + found[0], found[1], found[2]

    def _interpolate(
        self, X: Array, times: Array, k: int, stop_altitude: float | None
    ) -> tuple[Array, float]:
        h = 0.0 if stop_altitude is None else stop_altitude
        z0, z1 = X[k - 1, self._up], X[k, self._up]
        s = 1.0 if z0 == z1 else (z0 - h) / (z0 - z1)
        return X[k - 1] + s * (X[k] - X[k - 1]), float(times[k - 1] + s * (times[k] - times[k - 1]))


def simulate(
    model: ParafoilModel,
    x0: npt.ArrayLike,
    controls: ControlsLike = (0.0, 0.0),
    wind: WindLike = None,
    t_final: float = 60.0,
    dt: float = 0.01,
    *,
    stop_altitude: float | None = 0.0,
    method: Method = "rk4",
    compile: bool = False,
    stall_airspeed: float | None = None,
) -> Trajectory:
    """Simulate one flight: ``Simulator(model, dt, method, compile, stall_airspeed=...).run(...)``.

    Parameters
    ----------
    model : ParafoilModel
        The plant.
    x0 : (nx,) array
        Initial state of the model (SI, rad), altitude above ``stop_altitude``; for a
        ``ninedof`` model e.g. ``model.from_rigid6(release_state(...))``.
    controls : (2,) array, ControlSchedule or callable
        Constant ``(delta_s, delta_a)``, a schedule in time, or ``u(t, x) -> (2,)``.
    wind : None, (3,) array, callable or object with ``at(t, position)``
        Wind north-east-up, m/s (``None`` = still air).
    t_final : float
        Duration, s.
    dt : float
        Step, s.
    stop_altitude : float or None
        Stop when the altitude ``pU`` (m, up) falls to this value; ``None`` = never. ``pU`` is
        that of the mass centre, or of the confluence point C for ``ninedof``.
    method : {"rk4", "cvodes"}
        Fixed-step RK4 or the adaptive reference integrator.
    compile : bool
        Compile the RK4 Functions to native code (falls back to CasADi's VM without a compiler).
    stall_airspeed : float, optional
        Stall threshold, m/s (default :func:`default_stall_airspeed`; 0: no stall check).

    Returns
    -------
    Trajectory
        Ends at ``t_final``, at the stop altitude, or at the last good sample before a failed
        health check (``status`` and ``meta["reason"]`` say which).

    Examples
    --------
    >>> from mpc_parafoil import load_vehicle, build_model, simulate, release_state
    >>> model = build_model(load_vehicle("warg-2006"), "rigid6")
    >>> traj = simulate(model, release_state(100.0), controls=(0.0, 0.2), t_final=20.0)
    >>> traj.status
    'completed'
    """
    if compile:
        sim = _compiled_simulator(model, dt, method, stall_airspeed)
    else:
        sim = Simulator(model, dt=dt, method=method, stall_airspeed=stall_airspeed)
    return sim.run(x0, controls, wind, t_final, stop_altitude)


_SIMULATORS: dict[tuple[int, float, str, float | None], Simulator] = {}


def _compiled_simulator(model: ParafoilModel, dt: float, method: Method,
                        stall_airspeed: float | None) -> Simulator:
    """The compiled :class:`Simulator` of ``(model, dt, method, stall_airspeed)``, built once per
    process: a new one would regenerate the C of its Functions (about 17 ms) only to find the
    cached library. Its runs share nothing but the read-only compiled Functions."""
    key = (id(model), float(dt), str(method), stall_airspeed)
    sim = _SIMULATORS.get(key)
    if sim is None or sim.model is not model:
        sim = Simulator(model, dt=dt, method=method, compile=True, stall_airspeed=stall_airspeed)
        if len(_SIMULATORS) >= 8:
            _SIMULATORS.pop(next(iter(_SIMULATORS)))
        _SIMULATORS[key] = sim
    return sim
