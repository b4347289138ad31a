"""A study's data: the frozen :class:`Study` and its parts, and the keys a study file may set.

:mod:`mpc_parafoil.montecarlo.schema` loads a TOML file into these classes;
:mod:`mpc_parafoil.montecarlo.cells` turns a study's cells into scenarios and
:mod:`mpc_parafoil.montecarlo.tasks` into drops. ``docs/studies.md`` is the reference of the file
format.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, replace
from typing import Any, Literal, get_args

from mpc_parafoil.errors import StudyError
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.world.faults import Fault

__all__ = [
    "DERIVED_KEYS",
    "MAX_N",
    "NO_FAULT",
    "PLANTS",
    "Axis",
    "ControllerSpec",
    "FaultSpec",
    "Plant",
    "SimulateCase",
    "SimulateModel",
    "Study",
    "StudyKind",
    "settings_field",
]

StudyKind = Literal["drops", "simulate"]

DERIVED_KEYS: dict[str, str] = {
    "wind_from_rel_deg": "direction the wind blows from relative to the approach track, deg "
                         "(0 headwind, 90 from the right, -90 from the left, 180 tailwind)",
    "lmpc.horizon_s": "MPC horizon length, s (steps = horizon_s / dt, an integer)",
    "lmpc.heading_effort_ratio": "q_heading / r_input of the MPC (sets q_heading)",
}
"""Keys of ``[scenario]``, ``[grid]`` and ``[sample]`` that are not fields themselves."""

Plant = Literal["rigid6", "ninedof"]
PLANTS: tuple[str, ...] = get_args(Plant)
"""Values of the ``plant`` key: the model flown as the truth against the ``rigid6``-designed
autopilot (``[scenario]`` or ``[grid]``, default ``"rigid6"``)."""

NO_FAULT = "none"
"""The value of the ``fault`` key that flies no fault (the baseline); not a ``[[faults]]`` label."""

MAX_N = 1_000_000
"""Most drops per cell: bounds a study that a typo could make endless."""


def settings_field(kind: str) -> tuple[str, type] | None:
    """The :class:`DropScenario` field and settings class of a controller kind.

    Parameters
    ----------
    kind : str
        An entry of :data:`mpc_parafoil.flight.drop.CONTROLLERS`.

    Returns
    -------
    tuple of (str, type) or None
        ``("lmpc", LinearMPCSettings)``, ``("pole_placement", PolePlacementSettings)``,
        ``("nmpc", NMPCSettings)`` (when the scenario has that field), else ``None``.
    """
    names = {f.name for f in dataclasses.fields(DropScenario)}
    field_name = {"lmpc": "lmpc", "pp": "pole_placement", "nmpc": "nmpc"}.get(kind)
    if field_name is None or field_name not in names:
        return None
    return field_name, type(getattr(DropScenario(), field_name))


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a study.

    Attributes
    ----------
    label : str
        Name in tables and figures (unique in the study).
    kind : str
        An entry of :data:`mpc_parafoil.flight.drop.CONTROLLERS` (``lmpc``, ``pp``, ...).
    settings : tuple of (str, value) pairs
        Overrides of the kind's settings dataclass, applied to the scenario's default.
    """

    label: str
    kind: str
    settings: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True)
class FaultSpec:
    """One labelled fault of a study (a ``[[faults]]`` entry).

    Attributes
    ----------
    label : str
        The value of the ``fault`` key that flies it (unique, not ``"none"``).
    faults : tuple of Fault
        What is injected (one fault per entry, from its ``kind`` and fields).
    """

    label: str
    faults: tuple[Fault, ...]


@dataclass(frozen=True)
class Axis:
    """A scenario or settings key that a study varies.

    Attributes
    ----------
    key : str
        A :class:`DropScenario` field, ``planner.<field>``, ``<kind>.<field>`` of a controller
        settings class, one of :data:`DERIVED_KEYS`, or ``plant`` (``[grid]`` only, one of
        :data:`PLANTS`).
    values : tuple
        The values of a ``[grid]`` axis, or the choices of a ``[sample]`` axis.
    uniform : (2,) tuple of float or None
        For a ``[sample]`` axis drawn uniformly from ``[low, high)`` instead of from ``values``.
    """

    key: str
    values: tuple[Any, ...] = ()
    uniform: tuple[float, float] | None = None


@dataclass(frozen=True)
class SimulateModel:
    """A vehicle in one formulation, flown open loop by a ``simulate`` study."""

    label: str
    vehicle: str
    formulation: str


@dataclass(frozen=True)
class SimulateCase:
    """Scheduled inputs of a ``simulate`` study.

    Attributes
    ----------
    name : str
        Case name (file prefix of its figures).
    duration : float
        Flight time, s.
    inputs : tuple of (t_start s, delta_s, delta_a)
        Piecewise-constant inputs from each start time on (zero before the first).
    figures : tuple of str
        The seed's figure numbers these flights reproduce, for the report.
    """

    name: str
    duration: float
    inputs: tuple[tuple[float, float, float], ...] = ()
    figures: tuple[str, ...] = ()


@dataclass(frozen=True)
class Study:
    """A validated study definition (see ``docs/studies.md``).

    Attributes
    ----------
    name, description : str
        Identification.
    path : str
        The TOML file it was loaded from.
    kind : {"drops", "simulate"}
        Guided drops, or open-loop simulations.
    seed : int
        Master seed; every drop's seed is derived from it and the drop's position.
    n : int
        Drops per controller and cell (``simulate``: unused, the flights are deterministic).
    scenario : tuple of (str, value) pairs
        Fixed :class:`DropScenario` fields (and derived keys and ``plant``), as read.
    controllers : tuple of ControllerSpec
        ``drops``: the controllers, in file order.
    grid, sample : tuple of Axis
        Factorial axes (cells) and axes drawn per drop, in file order.
    choose_metric : str
        Summary metric minimised to choose a tuning point (with ``choose_max_solve_ms``).
    choose_max_solve_ms : float
        Largest mean solve time of the chosen point, ms (``inf``: no limit).
    models : tuple of SimulateModel
        ``simulate``: the flights of each case.
    cases : tuple of SimulateCase
        ``simulate``: the input schedules.
    simulate : tuple of (str, float) pairs
        ``simulate``: ``altitude`` m, ``dt`` s, ``u0`` and ``w0`` m/s of the release.
    faults : tuple of FaultSpec
        ``drops``: the labelled faults of ``[[faults]]``, in file order (flown through the
        ``fault`` key).
    """

    name: str
    description: str
    path: str
    kind: StudyKind
    seed: int
    n: int
    scenario: tuple[tuple[str, Any], ...] = ()
    controllers: tuple[ControllerSpec, ...] = ()
    grid: tuple[Axis, ...] = ()
    sample: tuple[Axis, ...] = ()
    choose_metric: str = ""
    choose_max_solve_ms: float = math.inf
    models: tuple[SimulateModel, ...] = ()
    cases: tuple[SimulateCase, ...] = ()
    simulate: tuple[tuple[str, float], ...] = ()
    faults: tuple[FaultSpec, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not 1 <= self.n <= MAX_N:
            raise StudyError(f"Study.n: expected an integer in [1, {MAX_N}] (drops per cell), "
                             f"got {self.n!r}")

    @property
    def n_cells(self) -> int:
        """Number of grid cells (``simulate``: cases)."""
        if self.kind == "simulate":
            return len(self.cases)
        return math.prod(len(a.values) for a in self.grid)

    @property
    def labels(self) -> tuple[str, ...]:
        """Controller labels (``simulate``: model labels), in file order."""
        if self.kind == "simulate":
            return tuple(m.label for m in self.models)
        return tuple(c.label for c in self.controllers)

    @property
    def n_drops(self) -> int:
        """Total number of drops (flights); a ``simulate`` study flies each case once."""
        return self.n_cells * len(self.labels) * (self.n if self.kind == "drops" else 1)

    def with_n(self, n: int) -> Study:
        """The same study with ``n`` drops per controller and cell."""
        return replace(self, n=n)

    def with_controllers(self, labels: list[str]) -> Study:
        """The same study restricted to some controllers (``simulate``: models)."""
        for label in labels:
            if label not in self.labels:
                raise StudyError(f"{self.path}: controller {label!r}: expected one of "
                                 f"{list(self.labels)}")
        if self.kind == "simulate":
            return replace(self, models=tuple(m for m in self.models if m.label in labels))
        return replace(self, controllers=tuple(c for c in self.controllers
                                               if c.label in labels))

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able description (without the file path)."""
        out = dataclasses.asdict(self)
        out.pop("path")
        if not math.isfinite(self.choose_max_solve_ms):
            out["choose_max_solve_ms"] = None
        if not self.faults:
            out.pop("faults")  # studies without faults keep their fingerprint
        else:
            out["faults"] = [{"label": f.label, "faults": [
                {"kind": x.kind, **dataclasses.asdict(x)} for x in f.faults]} for f in self.faults]
        return out

    def fault_of(self, label: str) -> tuple[Fault, ...]:
        """The faults a ``fault`` label flies (``()`` for ``"none"``).

        Parameters
        ----------
        label : str
            ``"none"`` or a ``[[faults]]`` label.

        Returns
        -------
        tuple of Fault
        """
        if label == NO_FAULT:
            return ()
        for spec in self.faults:
            if spec.label == label:
                return spec.faults
        raise StudyError(f"{self.path}: fault {label!r}: expected one of "
                         f"{[NO_FAULT, *(f.label for f in self.faults)]}")

    def fingerprint(self) -> str:
        """SHA-256 of :meth:`to_dict`: two studies with the same fingerprint fly the same drops."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()
