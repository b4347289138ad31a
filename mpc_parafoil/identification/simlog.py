"""Simulated flight logs in the identification format: manoeuvres flown through the sensors.

:func:`simulate_log` flies commands open loop through the vehicle's actuator
(:class:`~mpc_parafoil.world.actuator.Actuator`), the plant
(:class:`~mpc_parafoil.simulation.simulate.Simulator`) and a wind field, samples
:class:`~mpc_parafoil.world.sensors.SensorSuite` at every step and writes each reading into the row
of the time it is valid for (as a logger stamps GPS fixes with their own time).
:func:`log_from_states` does the sampling for any recorded state history, e.g. the true states of a
guided drop (:class:`~mpc_parafoil.flight.loop.FlightLog` ``t``, ``x``, ``u_cmd``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.logfile import FlightLogData, write_log
from mpc_parafoil.identification.parametric import CHANNELS
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.simulation.simulate import Simulator, release_state, wind_function
from mpc_parafoil.world.actuator import Actuator
from mpc_parafoil.world.sensors import SensorSuite

__all__ = ["log_from_states", "simulate_log", "write_drop_logs"]

Array = npt.NDArray[np.float64]
_SLOTS = {"gps_position": ("pN", "pE", "pU"), "gps_velocity": ("vN", "vE", "vU"),
          "ahrs_attitude": ("phi", "theta", "psi"), "ahrs_rates": ("p", "q", "r")}


def log_from_states(t: Array, x: Array, commands: Array, sensors: SensorSuite | None = None,
                    airspeed: Array | None = None, airspeed_sigma: float = 0.0,
                    rng: np.random.Generator | None = None, name: str = "log") -> FlightLogData:
    """A log from a state history: sensor readings at their rows, commands as given.

    Parameters
    ----------
    t : (n,) array
        Times, s, strictly increasing.
    x : (n, 12) array
        True states.
    commands : (n, 2) array
        Commands at each row.
    sensors : SensorSuite or None
        Sensors to sample (reset first); ``None`` logs the exact outputs in every row.
    airspeed : (n,) array or None
        True canopy airspeed, m/s, to log (with ``airspeed_sigma`` white noise from ``rng``).
    name : str
        Label of the log.
    """
    from mpc_parafoil.world.measurements import measurement_model

    n = len(t)
    y = np.full((n, len(CHANNELS)), np.nan)
    if sensors is None:
        for k in range(n):
            for kind, cols in _SLOTS.items():
                y[k, [CHANNELS.index(c) for c in cols]] = measurement_model(kind, x[k])
    else:
        sensors.reset()
        for k in range(n):
            for m in sensors.sample(float(t[k]), x[k]):
                if m.kind not in _SLOTS:
                    continue
                row = int(np.clip(np.searchsorted(t, m.t_valid - 1e-9), 0, n - 1))
                y[row, [CHANNELS.index(c) for c in _SLOTS[m.kind]]] = m.value
    if airspeed is not None:
        noise = np.zeros(n) if rng is None else rng.normal(0.0, airspeed_sigma, n)
        y[:, CHANNELS.index("airspeed")] = airspeed + noise
    return FlightLogData(t=np.asarray(t, dtype=float), y=y, commands=np.asarray(commands),
                         name=name)


def simulate_log(vehicle: Vehicle, commands: Callable[[Array], Array], duration: float,
                 *, dt: float = 0.01, wind: Any = None, sensors: SensorSuite | None = None,
                 altitude: float = 250.0, heading_deg: float = 0.0,
                 airspeed_sigma: float | None = None, seed: int = 0,
                 formulation: str = "rigid6", name: str = "log") -> tuple[FlightLogData, Any]:
    """Fly ``commands(t) -> (n, 2)`` open loop and log it through ``sensors``.

    Parameters
    ----------
    vehicle : Vehicle
        The true vehicle.
    commands : callable
        ``commands(t)`` for an array of times, e.g. ``lambda t: maneuver_commands(m, t)``.
    duration : float
        Length, s (stops earlier 5 m above the ground).
    dt : float
        Step and log row spacing, s.
    wind : None, (3,) array or WindField
        Wind, NEU m/s.
    sensors : SensorSuite or None
        Sensors (``None``: exact outputs in every row).
    altitude, heading_deg : float
        Release altitude (m) and heading (deg); the release is the seed's (relative to the air).
    airspeed_sigma : float or None
        Log the canopy airspeed with this noise, m/s; ``None`` logs none.
    seed : int
        Seed of the airspeed noise.

    Returns
    -------
    (FlightLogData, dict)
        The log and the truth (``t``, ``x``, ``u`` the deflections, ``wind``).
    """
    model = build_model(vehicle, formulation)
    if model.nx != 12:
        raise IdentificationError(f"formulation: expected a 12-state plant, got {formulation!r}")
    n = round(duration / dt) + 1
    t: Array = dt * np.arange(n, dtype=np.float64)
    cmd: Array = np.asarray(commands(t), dtype=np.float64)
    w_fn, _ = wind_function(wind)
    x = release_state(altitude, heading_deg=heading_deg, wind=wind)
    sim = Simulator(model, dt)
    act = Actuator(vehicle.actuator, dt, cmd[0])
    X, U, W = np.empty((n, 12)), np.empty((n, 2)), np.empty((n, 3))
    last = n
    for k in range(n):
        X[k] = x
        W[k] = np.asarray(w_fn(float(t[k]), x[:3]), dtype=float).ravel()
        if k == n - 1 or x[2] < 5.0:
            last = k + 1
            U[k] = act.u
            break
        U[k] = act.step(cmd[k]).u
        x = sim.step(x, U[k], W[k])
    t, X, U, W, cmd = t[:last], X[:last], U[:last], W[:last], cmd[:last]
    air = None
    if airspeed_sigma is not None:
        air = np.array([model.air(X[k], W[k])[0] for k in range(last)])
    log = log_from_states(t, X, cmd, sensors, air, airspeed_sigma or 0.0,
                          np.random.default_rng(seed), name)
    return log, {"t": t, "x": X, "u": U, "wind": W}


def write_drop_logs(results: Mapping[str, Any], folder: Path, seed: int) -> list[Path]:
    """Write each guided drop's flight log (``flight_log_<controller>.csv``) in the log format.

    The true plant-rate states of each :class:`~mpc_parafoil.flight.drop.DropResult` are sampled
    through the project's default sensors (``SensorSuite.default(seed)``) and logged with the
    commands the autopilot gave.

    Parameters
    ----------
    results : mapping controller -> DropResult
        The flown drops.
    folder : Path
        Existing output folder.
    seed : int
        Seed of the sensors.

    Returns
    -------
    list of Path
        The files written.
    """
    out = []
    for name, result in results.items():
        fl = result.log
        log = log_from_states(np.asarray(fl.t), np.asarray(fl.x)[:, :12], np.asarray(fl.u_cmd),
                              SensorSuite.default(seed), name=f"flight_log_{name}.csv")
        out.append(write_log(folder / f"flight_log_{name}.csv", log,
                             comment=f"guided drop, controller {name}, sensors seed {seed}"))
    return out
