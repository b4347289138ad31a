"""``Trajectory``: the time history of one simulated flight, with CSV and npz round trips."""

from __future__ import annotations

import csv
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, short_repr
from mpc_parafoil.errors import SimulationError
from mpc_parafoil.model import INPUT_NAMES, STATE_NAMES

__all__ = ["AIR_NAMES", "FAILURE_STATUSES", "STATUSES", "Trajectory"]

AIR_NAMES: tuple[str, ...] = ("airspeed", "alpha", "beta")
WIND_NAMES: tuple[str, ...] = ("wind_N", "wind_E", "wind_U")
FAILURE_STATUSES: tuple[str, ...] = ("diverged", "pitch_singularity", "stall")
"""Ends of a run that are not a flight: the health checks of
:meth:`mpc_parafoil.simulation.simulate.Simulator.health` (``docs/robustness.md``)."""
STATUSES: tuple[str, ...] = ("completed", "ground", "altitude", *FAILURE_STATUSES)

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Trajectory:
    """A sampled flight.

    Attributes
    ----------
    t : (N,) array
        Time, s, from release.
    x : (N, nx) array
        States in the order of ``state_names`` (SI, rad).
    u : (N, 2) array
        Inputs ``[delta_s, delta_a]`` held from ``t[k]`` to ``t[k+1]`` (the last row repeats).
    wind : (N, 3) array
        Wind at the vehicle, inertial north-east-up, m/s.
    air : (N, 3) array
        Canopy airspeed (m/s), angle of attack from the chord (rad) and sideslip (rad).
    status : str
        Why the run ended: ``completed`` (reached ``t_final``), ``ground`` / ``altitude``
        (crossed the stop altitude; the last sample is interpolated onto it), or one of
        :data:`FAILURE_STATUSES`, a failed health check: ``diverged`` (a non-finite state, a
        body velocity above 300 m/s or a body rate above 100 rad/s), ``pitch_singularity``
        (an Euler pitch angle within 1 deg of +-90 deg) or ``stall`` (canopy airspeed below
        the simulator's stall threshold); the trajectory then ends at the last sample that
        passed the checks (finite, never the failing one).
    meta : dict
        Vehicle, formulation, step and method, for the record; ``reason`` says in words why
        the run ended (see :attr:`reason`).
    state_names : tuple of str
        Names of the columns of ``x``: the model's (default the ``rigid6``
        :data:`~mpc_parafoil.model.STATE_NAMES`; ``ninedof`` has 18). The first twelve of every
        formulation are ``pN, pE, pU, phi, theta, psi, u, v, w, p, q, r``, which
        :meth:`summary` reads.
    """

    t: Array
    x: Array
    u: Array
    wind: Array
    air: Array
    status: str = "completed"
    meta: dict[str, Any] = field(default_factory=dict)
    state_names: tuple[str, ...] = STATE_NAMES

    def __post_init__(self) -> None:
        for name in ("t", "x", "u", "wind", "air"):
            arr = float_array(getattr(self, name))
            if arr is None or arr.ndim != (1 if name == "t" else 2):
                raise SimulationError(f"Trajectory.{name}: expected a "
                                      f"{'1' if name == 't' else '2'}-D array of numbers, got "
                                      f"{short_repr(getattr(self, name))}")
            object.__setattr__(self, name, arr)
        if not isinstance(self.meta, dict):
            raise SimulationError(f"Trajectory.meta: expected a dict, got "
                                  f"{short_repr(self.meta)}")
        names = tuple(str(s) for s in self.state_names)
        if names[:12] != STATE_NAMES or len(set(names)) != len(names):
            raise SimulationError(f"Trajectory.state_names: expected distinct names starting "
                                  f"with {list(STATE_NAMES)}, got {list(names)}")
        object.__setattr__(self, "state_names", names)
        n = self.t.shape[0]
        for name, arr, cols in (("x", self.x, len(names)), ("u", self.u, 2),
                                ("wind", self.wind, 3), ("air", self.air, 3)):
            if arr.shape != (n, cols):
                raise SimulationError(f"Trajectory.{name}: expected shape ({n}, {cols}), "
                                      f"got {arr.shape}")
        if self.status not in STATUSES:
            raise SimulationError(f"Trajectory.status: expected one of {STATUSES}, "
                                  f"got {self.status!r}")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def reason(self) -> str:
        """Why the run ended, in words (``meta["reason"]``; empty for older files)."""
        return str(self.meta.get("reason", ""))

    @property
    def failed(self) -> bool:
        """Whether the run ended on a failed health check (:data:`FAILURE_STATUSES`)."""
        return self.status in FAILURE_STATUSES

    def state(self, name: str) -> Array:
        """One state's time history by name."""
        if name not in self.state_names:
            raise SimulationError(f"state name: expected one of {list(self.state_names)}, "
                                  f"got {name!r}")
        return self.x[:, self.state_names.index(name)]

    @property
    def columns(self) -> list[str]:
        """Column names of the CSV form."""
        return ["t", *self.state_names, *INPUT_NAMES, *WIND_NAMES, *AIR_NAMES]

    def table(self) -> Array:
        """All columns side by side, shape (N, nx + 9)."""
        return np.column_stack([self.t, self.x, self.u, self.wind, self.air])

    def summary(self) -> dict[str, Any]:
        """Headline numbers of the flight (SI units, angles in degrees where named ``_deg``)."""
        x_end = self.x[-1]
        horiz = float(np.hypot(self.x[-1, 0] - self.x[0, 0], self.x[-1, 1] - self.x[0, 1]))
        drop = float(self.x[0, 2] - self.x[-1, 2])
        tail = self.t >= self.t[-1] - min(5.0, 0.5 * (self.t[-1] - self.t[0]))
        dt_tail = float(self.t[tail][-1] - self.t[tail][0])
        if dt_tail > 0:
            dN = self.x[tail][-1, 0] - self.x[tail][0, 0]
            dE = self.x[tail][-1, 1] - self.x[tail][0, 1]
            dU = self.x[tail][-1, 2] - self.x[tail][0, 2]
            ground_speed = float(np.hypot(dN, dE) / dt_tail)
            sink = float(-dU / dt_tail)
        else:
            ground_speed, sink = float("nan"), float("nan")
        return {
            "status": self.status,
            "duration_s": float(self.t[-1] - self.t[0]),
            "samples": len(self),
            "distance_m": horiz,
            "altitude_lost_m": drop,
            "mean_glide_ratio": horiz / drop if drop > 0 else float("nan"),
            "final_ground_speed_m_s": ground_speed,
            "final_sink_rate_m_s": sink,
            "final_glide_ratio": ground_speed / sink if sink > 0 else float("nan"),
            "final_airspeed_m_s": float(self.air[-1, 0]),
            "final_alpha_deg": float(np.rad2deg(self.air[-1, 1])),
            "final_beta_deg": float(np.rad2deg(self.air[-1, 2])),
            "final_euler_deg": np.rad2deg(x_end[3:6]).round(6).tolist(),
            "final_body_velocity_m_s": x_end[6:9].round(6).tolist(),
            "final_position_m": x_end[0:3].round(6).tolist(),
        }

    # ------------------------------------------------------------------ persistence
    def to_npz(self, path: str | Path) -> Path:
        """Save to a compressed ``.npz`` (no pickle); returns the path written."""
        path = Path(path)
        np.savez_compressed(
            path, t=self.t, x=self.x, u=self.u, wind=self.wind, air=self.air,
            status=np.array(self.status), meta=np.array(json.dumps(self.meta)),
            state_names=np.array(self.state_names),
        )
        return path

    @classmethod
    def from_npz(cls, path: str | Path) -> Trajectory:
        """Load a trajectory written by :meth:`to_npz` (files without names are ``rigid6``)."""
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                names = (tuple(str(s) for s in data["state_names"])
                         if "state_names" in data.files else STATE_NAMES)
                fields = {"t": data["t"], "x": data["x"], "u": data["u"],
                          "wind": data["wind"], "air": data["air"],
                          "status": str(data["status"]), "meta": json.loads(str(data["meta"]))}
        except (OSError, ValueError, KeyError, EOFError, AttributeError,
                zipfile.BadZipFile) as exc:  # not a file of to_npz (ValueError: also JSON)
            raise SimulationError(f"{path}: expected a trajectory .npz written by to_npz, got "
                                  f"{type(exc).__name__}: {exc}") from exc
        return cls(**fields, state_names=names)

    def to_csv(self, path: str | Path) -> Path:
        """Save as CSV with a header row of column names; metadata in a leading ``#`` line."""
        path = Path(path)
        with path.open("w", newline="", encoding="utf-8") as fh:
            fh.write("# " + json.dumps({"status": self.status, **self.meta}) + "\n")
            writer = csv.writer(fh)
            writer.writerow(self.columns)
            for row in self.table():
                writer.writerow([repr(float(v)) for v in row])
        return path

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Load a trajectory written by :meth:`to_csv` (values round-trip exactly)."""
        path = Path(path)
        try:
            with path.open(encoding="utf-8") as fh:
                first = fh.readline()
                if not first.startswith("# "):
                    raise SimulationError(
                        f"{path}: expected a '# {{...}}' metadata line, got {first!r}"
                    )
                meta = json.loads(first[2:])
                header = next(csv.reader([fh.readline()]))
                data = np.loadtxt(fh, delimiter=",", ndmin=2)
        except (OSError, ValueError) as exc:  # also not UTF-8, bad JSON, a non-number cell
            raise SimulationError(f"{path}: expected a trajectory CSV written by to_csv, got "
                                  f"{type(exc).__name__}: {exc}") from exc
        if not isinstance(meta, dict):
            raise SimulationError(f"{path}: expected a '# {{...}}' metadata object, got "
                                  f"{short_repr(meta)}")
        tail = [*INPUT_NAMES, *WIND_NAMES, *AIR_NAMES]
        names = tuple(header[1:len(header) - len(tail)])
        expected = ["t", *(names if names[:12] == STATE_NAMES else STATE_NAMES), *tail]
        if header != expected:
            raise SimulationError(f"{path}: expected columns {expected}, got {header}")
        status = meta.pop("status", "completed")
        n = 1 + len(names)
        return cls(t=data[:, 0], x=data[:, 1:n], u=data[:, n:n + 2], wind=data[:, n + 2:n + 5],
                   air=data[:, n + 5:n + 8], status=status, meta=meta, state_names=names)
