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

Health checks (:meth:`Simulator.health`, ``docs/robustness.md``): every new sample is checked,
and the first one that fails ends the run with its status, the trajectory stopping at the sample
before it (the last good state):

* ``diverged``: a non-finite state, a body velocity above :data:`DIVERGENCE_SPEED` or a body
  rate above :data:`DIVERGENCE_RATE`;
* ``pitch_singularity``: an Euler pitch angle (:data:`PITCH_STATES`) within
  :data:`PITCH_MARGIN_DEG` of +-90 deg, where the 3-2-1 Euler rates are singular;
* ``stall``: the canopy airspeed (``model.air_data``, in the held wind) below the stall
  threshold, by default :data:`STALL_FRACTION` times the airspeed of the trimmed straight glide
  at full symmetric brake (:func:`default_stall_airspeed`).

The initial state must pass them (else :class:`~mpc_parafoil.errors.SimulationError`).
:func:`simulate_batch` returns raw rectangular histories and checks nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.integrators import reference_integrator, rk4_step, rk4_steps
from mpc_parafoil.jit import CompileError, NativeFunction, library
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.performance import STALL_FRACTION, performance
from mpc_parafoil.trajectory import Trajectory
from mpc_parafoil.wind import wind_source

__all__ = [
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
ControlsLike = Any  # (2,) | ControlSchedule | Callable[[float, Array], ArrayLike]
WindLike = Any  # None | (3,) | Callable[[float, Array], ArrayLike] | object with .at(t, pos)
Method = Literal["rk4", "cvodes"]

MAX_STEPS = 10_000_000
DIVERGENCE_SPEED = 300.0  # m/s, any body velocity component: no parafoil flies this fast
DIVERGENCE_RATE = 100.0  # rad/s, any body rate: a numerical blow-up, not a flight
PITCH_MARGIN_DEG = 1.0
"""deg: a pitch angle with ``|theta| >= 90 - PITCH_MARGIN_DEG`` ends the run
(``pitch_singularity``); there ``1 / cos(theta)`` in the Euler rates exceeds 57."""
PITCH_STATES: tuple[str, ...] = ("theta", "theta_p")
"""The 3-2-1 Euler pitch angles among the formulations' states (``ninedof``: canopy and
payload)."""
MIN_AIRSPEED = 0.1  # m/s: below this the air-data angles are undefined
AIR_BLOCK = 1000  # samples per native call of the compiled air-data map
_F64 = 8  # bytes per float64


def _compile(f: ca.Function) -> tuple[ca.Function, NativeFunction | None]:
    """Compiled ``f`` as a CasADi Function and, when ctypes can call it, as a NativeFunction.

    Raises
    ------
    CompileError
        If there is no compiler or compilation fails.
    """
    lib = library(f)
    try:
        nat = NativeFunction(f, lib)
    except CompileError:
        return ca.external(f.name(), str(lib)), None
    return nat.function, nat


def default_stall_airspeed(model: ParafoilModel) -> float:
    """The default stall threshold of a model: :data:`STALL_FRACTION` times the airspeed of its
    trimmed straight glide at full symmetric brake, m/s.

    The trim is computed once per model (:func:`~mpc_parafoil.performance.performance`).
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


@dataclass(frozen=True)
class Health:
    """The outcome of the health checks of one state (:meth:`Simulator.health`).

    Attributes
    ----------
    status : str
        ``"ok"``, or the run-ending status: ``"diverged"``, ``"pitch_singularity"`` or
        ``"stall"`` (checked in that order).
    reason : str
        What failed, with the numbers (empty when ``ok``).
    """

    status: str = "ok"
    reason: str = ""

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return self.status == "ok"


@dataclass(frozen=True)
class ControlSchedule:
    """Piecewise-constant inputs: ``values[i]`` applies from ``times[i]`` until ``times[i+1]``.

    Attributes
    ----------
    times : (K,) array
        Strictly increasing switch times, s; ``times[0]`` must be 0.
    values : (K, 2) array
        ``[delta_s, delta_a]`` from each switch time on.
    """

    times: Array
    values: Array

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).ravel()
        v = np.asarray(self.values, dtype=float).reshape(-1, 2) if np.size(self.values) else None
        if t.size == 0 or v is None or v.shape[0] != t.size:
            raise SimulationError(
                f"ControlSchedule: expected K times and K x 2 values, got {t.size} times and "
                f"values of shape {np.shape(self.values)}"
            )
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise SimulationError(
                f"ControlSchedule.times: expected strictly increasing from 0 s, got {t.tolist()}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise SimulationError("ControlSchedule: expected finite times and values")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    @classmethod
    def steps(cls, *segments: tuple[float, float, float]) -> ControlSchedule:
        """Build from ``(t_start, delta_s, delta_a)`` triples (zero input before the first)."""
        times = [0.0]
        values = [[0.0, 0.0]]
        for t0, ds, da in sorted(segments):
            if t0 == 0.0:
                values[0] = [ds, da]
            else:
                times.append(float(t0))
                values.append([ds, da])
        return cls(np.array(times), np.array(values))

    def __call__(self, t: float | Array) -> Array:
        idx = np.searchsorted(self.times, np.asarray(t, dtype=float) + 1e-12, side="right") - 1
        return self.values[np.clip(idx, 0, len(self.times) - 1)]


def release_state(
    altitude: float = 200.0,
    u: float = 7.0,
    w: float = 2.0,
    heading_deg: float = 0.0,
    wind: WindLike = None,
) -> Array:
    """The seed's release state (App. A: ``U = 7, W = 2`` m/s, level, no rates) at an altitude.

    The release velocity is relative to the air: an aircraft drops the vehicle moving with the
    air mass, so in a wind the inertial body velocity is ``[u, 0, w] + C_bi wind``.

    Parameters
    ----------
    altitude : float
        Release altitude, m (up).
    u, w : float
        Body x and z velocity relative to the air, m/s.
    heading_deg : float
        Yaw angle, deg (0 = north, positive clockwise from above).
    wind : optional
        The wind at release: a NEU vector (m/s), a callable ``w(t, position)`` or an object
        with ``at(t, position)`` (evaluated at t = 0); ``None`` for still air.

    Returns
    -------
    (12,) array
        The ``rigid6`` state in the order of :data:`~mpc_parafoil.model.STATE_NAMES`. The
        release state of a ``ninedof`` model (both bodies aligned, C at its place) is
        ``model.from_rigid6(release_state(...))``, i.e.
        :func:`~mpc_parafoil.dynamics.ninedof.from_rigid6`; for 12-state models that is the
        state itself.
    """
    x = np.array([0.0, 0.0, altitude, 0.0, 0.0, np.deg2rad(heading_deg), u, 0.0, w, 0, 0, 0])
    if wind is not None:
        w_fn, _ = wind_function(wind)
        w0 = np.asarray(w_fn(0.0, x[:3]), dtype=float).ravel()
        c_bi = np.asarray(ca.DM(dcm_body_from_ned(0.0, 0.0, x[5])))
        x[6:9] += c_bi @ np.array([w0[0], w0[1], -w0[2]])
    return x


def wind_function(wind: WindLike) -> tuple[Callable[[float, Array], Array], Array | None]:
    """Any accepted wind form as ``w(t, position) -> (3,)``, plus the vector when constant
    (:func:`~mpc_parafoil.wind.wind_source`, as a pair).

    Parameters
    ----------
    wind : None, (3,) array, callable or object with ``at(t, position)``
        North-east-up wind, m/s.
    """
    source = wind_source(wind)
    return source.at, source.constant


def _control_function(
    controls: ControlsLike, model: ParafoilModel
) -> tuple[Callable[[float, Array], Array], ControlSchedule | None]:
    """Return (callable u(t, x), schedule-or-None for time-only controls)."""
    if isinstance(controls, ControlSchedule):
        sched = controls
    elif callable(controls):
        return (lambda t, x: np.asarray(controls(t, x), dtype=float).ravel()), None
    else:
        u = np.asarray(controls, dtype=float).ravel()
        if u.size != model.nu:
            raise SimulationError(f"controls: expected {model.nu} values (delta_s, delta_a), "
                                  f"got {u.size}")
        sched = ControlSchedule(np.array([0.0]), u.reshape(1, -1))
    lo, hi = model.input_lower, model.input_upper
    if np.any(sched.values < lo - 1e-12) or np.any(sched.values > hi + 1e-12):
        raise SimulationError(
            f"controls: expected delta_s in [{lo[0]}, {hi[0]}] and delta_a in [{lo[1]}, {hi[1]}], "
            f"got {sched.values.tolist()}"
        )
    return (lambda t, x: sched(t)), sched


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
        # divergence is judged on the velocity and rate columns, found by their units
        self._speed_cols = [i for i, s in enumerate(model.state_units) if s == "m/s"]
        self._rate_cols = [i for i, s in enumerate(model.state_units) if s == "rad/s"]
        self._pitch_cols = [model.state_names.index(n) for n in PITCH_STATES
                            if n in model.state_names]
        self._pitch_limit = float(np.deg2rad(90.0 - PITCH_MARGIN_DEG))
        self._limits = [(np.array(cols), limit) for cols, limit in (
            (self._speed_cols, DIVERGENCE_SPEED), (self._rate_cols, DIVERGENCE_RATE)) if cols]
        if stall_airspeed is None:
            self.stall_airspeed, self._stall_note = performance(model).stall_reference
        else:
            self.stall_airspeed = float(stall_airspeed)
            self._stall_note = "as given"
        self._air = model.air_data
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
                        _compile(step), _compile(many)
                    )
                    self.compiled_ok = True
                except CompileError:
                    self.compiled_ok = False
                    self._native_step = self._native_many = None
                if self.compiled_ok:
                    try:
                        self._native_air = _compile(model.air_data.map(AIR_BLOCK))[1]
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
        if stop_altitude is not None and x0_[2] <= stop_altitude:
            raise SimulationError(f"x0 altitude: expected above the stop altitude "
                                  f"{stop_altitude} m, got {x0_[2]} m")
        u_fn, sched = _control_function(controls, model)
        w_fn, w_const = wind_function(wind)
        w0 = np.asarray(w_fn(0.0, x0_[:3]), dtype=float).ravel()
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
        model = self.model
        nat = self._native_step
        if nat is not None:
            dt1 = np.array([self.dt])
            x_at, u_at, w_at, dt_at = (int(a.ctypes.data) for a in (X, U, W, dt1))
            sx, su, sw = model.nx * _F64, model.nu * _F64, 3 * _F64

        def wind_at(j: int) -> Array:
            w_j = np.ravel(w_fn(float(times[j]), X[j, 0:3]))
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
            W[k + 1] = wind_at(k + 1) if np.all(np.isfinite(X[k + 1, 0:3])) else w_k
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
        """Divergence flags, one per row: a non-finite state, a velocity state above
        ``DIVERGENCE_SPEED`` (m/s) or a rate above ``DIVERGENCE_RATE`` (rad/s).

        Parameters
        ----------
        x : (nx,) or (M, nx) array
            States of the model; velocity and rate columns are those in m/s and rad/s.
        """
        block = np.atleast_2d(np.asarray(x, dtype=float))
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.all(np.isfinite(block), axis=1)
            for cols, limit in ((self._speed_cols, DIVERGENCE_SPEED),
                                (self._rate_cols, DIVERGENCE_RATE)):
                if cols:
                    bad |= np.abs(block[:, cols]).max(axis=1) > limit
        return np.asarray(bad, dtype=bool)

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
        found = self._unhealthy(block, w)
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

    def _unhealthy(self, block: Array, wind: Array) -> tuple[int, str, str] | None:
        """The first row of ``block`` (M, nx) failing a health check, in the held wind (3,):
        ``(row, status, reason)``, or None."""
        if len(block) == 1 and self._row_ok(block[0], wind):
            return None
        with np.errstate(invalid="ignore", over="ignore"):
            bad = self.diverged(block)
            pitch = np.zeros(len(block), dtype=bool)
            if self._pitch_cols:
                pitch = np.abs(block[:, self._pitch_cols]).max(axis=1) >= self._pitch_limit
            stall = np.zeros(len(block), dtype=bool)
            if self.stall_airspeed > 0.0:
                if len(block) == 1:  # one call of the Function, not of a map
                    airspeed = np.array([float(self._air(block[0], wind)[0])])
                else:
                    winds = np.broadcast_to(wind, (len(block), 3))
                    airspeed = self._air_history(block, winds)[:, 0]
                stall = airspeed < self.stall_airspeed
            hits = np.flatnonzero(bad | pitch | stall)
            if hits.size == 0:
                return None
            i = int(hits[0])
            x = block[i]
            names = self.model.state_names
            if bad[i]:
                if not np.all(np.isfinite(x)):
                    cols = [names[j] for j in np.flatnonzero(~np.isfinite(x))]
                    return i, "diverged", f"non-finite state ({', '.join(cols)})"
                over = [(abs(x[c]) / limit, c, limit, unit) for cols, limit, unit in (
                    (self._speed_cols, DIVERGENCE_SPEED, "m/s"),
                    (self._rate_cols, DIVERGENCE_RATE, "rad/s")) for c in cols]
                _, j, limit, unit = max(over)  # the column furthest beyond its limit
                return i, "diverged", (f"|{names[j]}| = {abs(x[j]):.4g} {unit} above "
                                       f"{limit:g} {unit}")
            if pitch[i]:
                j = max(self._pitch_cols, key=lambda c: abs(x[c]))
                return i, "pitch_singularity", (
                    f"|{names[j]}| = {np.rad2deg(abs(x[j])):.3f} deg, within "
                    f"{PITCH_MARGIN_DEG:g} deg of the Euler-angle singularity at 90 deg")
            return i, "stall", (f"canopy airspeed {airspeed[i]:.3f} m/s below the stall "
                                f"threshold {self.stall_airspeed:.3f} m/s ({self._stall_note})")

    def _row_ok(self, x: Array, wind: Array) -> bool:
        """The checks of :meth:`_unhealthy` for one finite-or-not state, fast when it passes."""
        a = np.abs(x)
        if not np.isfinite(a).all():
            return False
        for idx, limit in self._limits:
            if a[idx].max() > limit:
                return False
        if self._pitch_cols and a[self._pitch_cols].max() >= self._pitch_limit:
            return False
        return self.stall_airspeed <= 0.0 or float(self._air(x, wind)[0]) >= self.stall_airspeed

    def _first_event(
        self, X: Array, wind: Array, new: range, stop_altitude: float | None
    ) -> tuple[int, str, str] | None:
        block = X[new.start : new.stop]
        found = self._unhealthy(block, wind)
        n_ok = len(block) if found is None else found[0]
        below = (
            np.flatnonzero(block[:n_ok, 2] <= stop_altitude)
            if stop_altitude is not None
            else np.zeros(0, dtype=int)
        )
        if below.size:
            return new.start + int(below[0]), ("ground" if stop_altitude == 0.0 else "altitude"), ""
        if found is None:
            return None
        return new.start + found[0], found[1], found[2]

    @staticmethod
    def _interpolate(
        X: Array, times: Array, k: int, stop_altitude: float | None
    ) -> tuple[Array, float]:
        h = 0.0 if stop_altitude is None else stop_altitude
        z0, z1 = X[k - 1, 2], X[k, 2]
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


def simulate_batch(
    model: ParafoilModel,
    x0: npt.ArrayLike,
    controls: npt.ArrayLike = (0.0, 0.0),
    wind: npt.ArrayLike = (0.0, 0.0, 0.0),
    t_final: float = 60.0,
    dt: float = 0.01,
    *,
    compile: bool = False,
    threads: int = 1,
) -> Array:
    """Simulate a batch of flights with constant inputs through ``Function.map``.

    With ``compile=True`` the compiled ``N``-step function is called once per flight, in place
    on the output array, with the flights split over ``threads`` worker threads (the native call
    releases the GIL); the numbers are those of the mapped Function.

    Parameters
    ----------
    model : ParafoilModel
        The plant.
    x0 : (B, nx) or (nx,) array
        Initial states.
    controls : (B, 2) or (2,) array
        Constant inputs per flight.
    wind : (B, 3) or (3,) array
        Constant wind per flight, north-east-up, m/s.
    t_final : float
        Duration, s (``N = ceil(t_final / dt)`` steps).
    dt : float
        Step, s.
    compile : bool
        Compile to native code (falls back to CasADi's VM without a compiler).
    threads : int
        Worker threads (``1`` = serial).

    Returns
    -------
    (B, N + 1, nx) array
        State histories on the common grid ``dt * arange(N + 1)``; no ground stop (the batch is
        rectangular; truncate with the altitude column).
    """
    X0 = np.atleast_2d(np.asarray(x0, dtype=float))
    if X0.ndim != 2 or X0.shape[1] != model.nx:
        raise SimulationError(f"x0: expected shape (B, {model.nx}), got {X0.shape}")
    B = X0.shape[0]
    per_flight = []
    for name, arr, k in (("controls", controls, model.nu), ("wind", wind, 3)):
        a = np.atleast_2d(np.asarray(arr, dtype=float))
        if a.ndim != 2 or a.shape[1] != k or a.shape[0] not in (1, B):
            raise SimulationError(f"{name}: expected shape ({k},) or ({B}, {k}), got {a.shape}")
        per_flight.append(np.broadcast_to(a, (B, k)))
    Uc, Wc = per_flight
    for name, arr in (("x0", X0), ("controls", Uc), ("wind", Wc)):
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"{name}: expected finite values")
    n = int(np.ceil(t_final / dt - 1e-9))
    if n < 1 or n > MAX_STEPS:
        raise SimulationError(f"t_final / dt: expected 1 to {MAX_STEPS} steps, got {n}")
    many = rk4_steps(rk4_step(model), n)
    if compile:
        try:
            many_c, nat = _compile(many)
        except CompileError:
            nat = None
        else:
            if nat is not None:
                return _batch_native(nat, X0, Uc, Wc, n, dt, threads)
            many = many_c
    batch = many.map(B, "thread", threads) if threads > 1 else many.map(B)
    xs = np.asarray(batch(X0.T, np.repeat(Uc.T, n, axis=1), np.repeat(Wc.T, n, axis=1), dt))
    out = np.empty((B, n + 1, model.nx))
    out[:, 0] = X0
    out[:, 1:] = xs.reshape(model.nx, B, n).transpose(1, 2, 0)
    return out


def _batch_native(
    nat: NativeFunction, X0: Array, Uc: Array, Wc: Array, n: int, dt: float, threads: int
) -> Array:
    """:func:`simulate_batch` on the compiled ``n``-step chunk: one in-place call per flight.

    Flights are split into ``threads`` contiguous groups run on worker threads; the native call
    releases the GIL, so they run in parallel.
    """
    B, nx = X0.shape
    out = np.empty((B, n + 1, nx))
    out[:, 0] = X0
    x0s = np.ascontiguousarray(X0, dtype=float)
    dts = np.full(n, float(dt))

    def flights(idx: range) -> None:
        ub, wb = np.empty((n, Uc.shape[1])), np.empty((n, 3))
        for b in idx:
            ub[:] = Uc[b]
            wb[:] = Wc[b]
            nat([x0s[b], ub, wb, dts], [out[b, 1:]])

    t = max(int(threads), 1)
    groups = [g for g in (range(B * i // t, B * (i + 1) // t) for i in range(t)) if len(g)]
    if len(groups) <= 1:
        for g in groups:
            flights(g)
        return out
    with ThreadPoolExecutor(max_workers=len(groups)) as pool:
        for fut in [pool.submit(flights, g) for g in groups]:
            fut.result()
    return out
