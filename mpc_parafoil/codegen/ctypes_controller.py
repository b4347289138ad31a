"""The generated C controllers in the Python loop, through :mod:`ctypes`.

:class:`CLinearMPC` and :class:`CNonlinearMPC` load a built library (``libpf_<name>.so``) and
offer the ``solve(...) -> StepResult``, ``reset()``, ``settings`` and ``fallbacks`` of
:class:`~mpc_parafoil.control.lmpc.LinearMPC` and :class:`~mpc_parafoil.control.nmpc.
NonlinearMPC`, so the autopilots fly the generated code itself: :func:`use_c_controller` puts one
into an :class:`~mpc_parafoil.flight.autopilot.MPCAutopilot` or
:class:`~mpc_parafoil.flight.autopilot.NMPCAutopilot`.

Each instance loads its own copy of the shared library (the library's workspace is static, one
per loaded copy), so several instances do not share state.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import threading
import time
from dataclasses import asdict, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.codegen.common import (
    FALLBACK_CODES,
    STATUS_CODES,
    CodegenError,
    GeneratedLibrary,
)
from mpc_parafoil.control.base import Fallback, SolveStatus, StepResult
from mpc_parafoil.control.lmpc import LateralStep, LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings, PathStep
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import ParafoilModel

__all__ = ["CLinearMPC", "CNonlinearMPC", "CStepInfo", "run_drop_with", "use_c_controller"]

Array = npt.NDArray[np.float64]
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


class CStepInfo(ctypes.Structure):
    """``pf_<name>_info`` of the generated header."""

    _fields_ = [("status", ctypes.c_int), ("fallback", ctypes.c_int),
                ("iterations", ctypes.c_int), ("sqp_iterations", ctypes.c_int),
                ("fallbacks", ctypes.c_int),
                ("cost", ctypes.c_double), ("primal_residual", ctypes.c_double),
                ("dual_residual", ctypes.c_double)]


class _Library:
    """A private copy of ``libpf_<name>.so`` with its entry points typed."""

    def __init__(self, lib: GeneratedLibrary, name: str) -> None:
        if lib.name != name:
            raise CodegenError(f"library: expected a pf_{name} library, got pf_{lib.name}")
        if not lib.shared_library.is_file():
            raise CodegenError(f"{lib.shared_library}: expected a built shared library, got no "
                               f"file (build it with 'make' in {lib.folder})")
        self._tmp = tempfile.TemporaryDirectory(prefix=f"pf_{name}_")
        path = Path(self._tmp.name) / lib.shared_library.name
        shutil.copyfile(lib.shared_library, path)
        try:
            self.dll = ctypes.CDLL(str(path))
        except OSError as exc:
            raise CodegenError(f"{lib.shared_library}: expected a loadable library, got {exc}"
                               ) from exc
        self.lib = lib
        self.init = getattr(self.dll, f"pf_{name}_init")
        self.init.restype = ctypes.c_int
        self.step = getattr(self.dll, f"pf_{name}_step")
        self.step.restype = ctypes.c_int
        self.step.argtypes = [_DOUBLE_P, _DOUBLE_P, _DOUBLE_P, ctypes.POINTER(CStepInfo)]
        self.reset = getattr(self.dll, f"pf_{name}_reset")
        self.reset.restype = None
        self.solution = getattr(self.dll, f"pf_{name}_solution")
        self.solution.restype = _DOUBLE_P
        if self.init() != 0:
            raise CodegenError(f"pf_{name}_init: expected 0, got a failure")
        self.x = np.zeros(lib.nx)
        self.ref = np.zeros(lib.nref)
        self.u = np.zeros(lib.nu)
        self.info = CStepInfo()

    def call(self) -> float:
        """Run one step on ``self.x``, ``self.ref`` into ``self.u``; the wall time, s."""
        t0 = time.perf_counter()
        self.step(self.x.ctypes.data_as(_DOUBLE_P), self.ref.ctypes.data_as(_DOUBLE_P),
                  self.u.ctypes.data_as(_DOUBLE_P), ctypes.byref(self.info))
        return time.perf_counter() - t0

    def z(self) -> Array:
        """A copy of the last successful step's primal solution."""
        return np.ctypeslib.as_array(self.solution(), shape=(self.lib.nz,)).copy()

    def result(self, elapsed: float, plan: Array, predicted: Array) -> StepResult:
        info = self.info
        fallback = Fallback(FALLBACK_CODES[info.fallback])
        u = self.u.copy()
        if fallback is not Fallback.NONE:
            plan, predicted = u[None, :].copy(), np.zeros((0, 0))
        return StepResult(u=u, status=SolveStatus(STATUS_CODES[info.status]), fallback=fallback,
                          solve_time=elapsed, iterations=int(info.iterations),
                          cost=float(info.cost), primal_residual=float(info.primal_residual),
                          dual_residual=float(info.dual_residual), plan=plan,
                          predicted=predicted, info={"c_library": str(self.lib.folder)})


def _settings(cls: Any, lib: GeneratedLibrary) -> Any:
    names = {f.name for f in fields(cls)}
    return cls(**{k: v for k, v in lib.settings.items() if k in names})


class CLinearMPC(LateralStep):
    """The generated heading MPC ``pf_lmpc`` with the interface of :class:`LinearMPC`.

    Parameters
    ----------
    library : GeneratedLibrary or Path
        A built ``pf_lmpc`` library (or its folder).

    Attributes
    ----------
    settings : LinearMPCSettings
        The settings the library was generated for.
    """

    def __init__(self, library: GeneratedLibrary | Path) -> None:
        lib = library if isinstance(library, GeneratedLibrary) else GeneratedLibrary.load(library)
        self._c = _Library(lib, "lmpc")
        self.settings: LinearMPCSettings = _settings(LinearMPCSettings, lib)

    @property
    def fallbacks(self) -> int:
        """Steps that applied a fallback since the library was loaded."""
        return int(self._c.info.fallbacks)

    def solve(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0
              ) -> StepResult:
        """One step of the C controller.

        Parameters
        ----------
        x0 : (4,) array
            ``[phi, psi, p, r]`` now (rad, rad/s).
        psi_ref : (N,) array
            Desired heading at steps 1..N, rad.
        u_prev : float
            ``delta_a`` applied over the last step.

        Returns
        -------
        StepResult
            As :meth:`LinearMPC.solve`: a non-finite value gives the library's fallback
            (status ``failed``, the shifted plan, then the safe command), not an exception.

        Raises
        ------
        SolverError
            If an argument has the wrong size.
        """
        N = self.settings.horizon
        x = np.asarray(x0, dtype=float).ravel()
        ref = np.asarray(psi_ref, dtype=float).ravel()
        if x.size != 4:
            raise SolverError(f"x0: expected 4 values [phi, psi, p, r], got {x.size}")
        if ref.size != N:
            raise SolverError(f"psi_ref: expected {N} headings in rad, got {ref.size}")
        u_prev = float(np.asarray(u_prev, dtype=float).reshape(-1)[0])
        c = self._c
        c.x[:] = x
        c.ref[:N] = ref
        c.ref[N] = u_prev
        elapsed = c.call()
        z = c.z()
        return c.result(elapsed, z[4 * N:, None], z[:4 * N].reshape(N, 4))

    def reset(self) -> None:
        """Forget the warm start and the stored plan (``pf_lmpc_reset``)."""
        self._c.reset()


class CNonlinearMPC(PathStep):
    """The generated real-time-iteration NMPC ``pf_nmpc`` with the interface of
    :class:`NonlinearMPC` (its ``"rti"`` solver).

    Parameters
    ----------
    library : GeneratedLibrary or Path
        A built ``pf_nmpc`` library (or its folder).

    Attributes
    ----------
    settings : NMPCSettings
        The settings the library was generated for.
    """

    def __init__(self, library: GeneratedLibrary | Path) -> None:
        lib = library if isinstance(library, GeneratedLibrary) else GeneratedLibrary.load(library)
        self._c = _Library(lib, "nmpc")
        self.settings: NMPCSettings = _settings(NMPCSettings, lib)

    @property
    def fallbacks(self) -> int:
        """Steps that applied a fallback since the library was loaded."""
        return int(self._c.info.fallbacks)

    def solve(self, x0: npt.ArrayLike, ref_positions: npt.ArrayLike,
              ref_headings: npt.ArrayLike, wind: npt.ArrayLike = (0.0, 0.0, 0.0),
              u_prev: npt.ArrayLike = (0.5, 0.0), *, shift: bool = True,
              ref_tracks: npt.ArrayLike | None = None, ds_ref: float | None = None
              ) -> StepResult:
        """One real-time iteration of the C controller (arguments as
        :meth:`NonlinearMPC.solve`).

        Parameters
        ----------
        x0 : (12,) array
            State now (the model's states and units).
        ref_positions : (3, N) or (N, 3) array
            Reference positions at steps 1..N, NEU, m.
        ref_headings : (N,) array
            Reference headings (or courses) at steps 1..N, rad.
        wind : (3,) array
            Wind over the horizon, NEU, m/s.
        u_prev : (2,) array
            ``[delta_s, delta_a]`` applied over the last step.
        shift : bool
            Must be ``True``: the library always shifts its previous solution.
        ref_tracks : (N,) array, optional
            Path track at steps 1..N, rad (default: the reference headings).
        ds_ref : float, optional
            Centre of the ``delta_s`` weight (default ``settings.design_brake``), when the
            library's reference has it.

        Returns
        -------
        StepResult
            ``u = [delta_s, delta_a]``; ``iterations`` counts the SQP iterations (1, more from
            a cold start), the QPs' iterations (DAQP's active-set or OSQP's ADMM iterations, per
            the library) are in ``info["qp_iterations"]``.

        Raises
        ------
        SolverError
            If an argument has the wrong shape, or ``shift`` is ``False``.
        """
        if not shift:
            raise SolverError("shift: expected True (the C library always shifts), got False")
        N = self.settings.horizon
        values = {"ref_positions": ref_positions, "ref_headings": ref_headings,
                  "ref_tracks": ref_headings if ref_tracks is None else ref_tracks,
                  "wind": wind, "u_prev": u_prev,
                  "ds_ref": [self.settings.design_brake if ds_ref is None else ds_ref]}
        x = np.asarray(x0, dtype=float)
        if x.shape != (12,):
            raise SolverError(f"x0: expected shape (12,) (the model's state), got {x.shape}")
        c = self._c
        c.x[:] = x
        for name, (start, size) in self._c.lib.layout.items():
            a = np.asarray(values[name], dtype=float)
            if name == "ref_positions" and a.shape == (N, 3):
                a = a.T
            if a.size != size:
                raise SolverError(f"{name}: expected {size} values, got shape {a.shape}")
            c.ref[start:start + size] = a.ravel(order="F")
        elapsed = c.call()
        z = c.z()
        iu = 12 * (N + 1)
        res = c.result(elapsed, z[iu:iu + 2 * N].reshape(N, 2), z[:iu].reshape(N + 1, 12))
        res.info["qp_iterations"] = res.iterations
        return replace(res, iterations=int(c.info.sqp_iterations))

    def reset(self) -> None:
        """Forget the previous solution, multipliers and plan (``pf_nmpc_reset``)."""
        self._c.reset()


def use_c_controller(autopilot: Any, controller: CLinearMPC | CNonlinearMPC) -> Any:
    """Make ``autopilot`` fly ``controller`` instead of its Python MPC; returns the autopilot.

    Parameters
    ----------
    autopilot : MPCAutopilot or NMPCAutopilot
        An autopilot built with the same settings the library was generated for.
    controller : CLinearMPC or CNonlinearMPC
        The C controller of the matching kind.

    Raises
    ------
    CodegenError
        If the kinds or the settings do not match.
    """
    attr = "mpc" if isinstance(controller, CLinearMPC) else "nmpc"
    current = getattr(autopilot, attr, None)
    if current is None:
        raise CodegenError(f"autopilot: expected one with a '{attr}' controller for "
                           f"{type(controller).__name__}, got {type(autopilot).__name__}")
    if current.settings != controller.settings:
        raise CodegenError(f"autopilot: expected settings {controller.settings}, got "
                           f"{current.settings}")
    setattr(autopilot, attr, controller)
    return autopilot


_DROP_LOCK = threading.Lock()


def _design(settings: Any) -> dict[str, Any]:
    """Settings that define the controller (the QP solver choice left out: the condensed QP on
    DAQP and the sparse one on OSQP have the same minimiser, so either library may stand in
    for a drop's NMPC)."""
    return {k: v for k, v in asdict(settings).items() if k != "qp_solver"}


def run_drop_with(scenario: Any, controller: Any, model: ParafoilModel | None = None) -> Any:
    """:func:`~mpc_parafoil.flight.drop.run_drop` of ``scenario`` with ``controller`` in the loop.

    The drop's autopilot (``lmpc`` for a heading-MPC-like controller, ``nmpc`` for an NMPC-like
    one) is built as usual and its MPC replaced by ``controller`` (:func:`use_c_controller`'s
    checks included) before the flight; ``controller`` is reset first. Any object with the
    controller interface works: a :class:`CLinearMPC`, a :class:`CNonlinearMPC` or a Python
    twin.

    Parameters
    ----------
    scenario : DropScenario
        The drop; its ``lmpc`` (or ``nmpc``) settings must be the controller's.
    controller : CLinearMPC, CNonlinearMPC or a controller with their interface
        What flies.
    model : ParafoilModel, optional
        Plant and design model (default: ``rigid6`` of the scenario's vehicle).

    Returns
    -------
    DropResult
        As :func:`~mpc_parafoil.flight.drop.run_drop`.
    """
    from mpc_parafoil.flight import drop

    lateral = isinstance(controller, CLinearMPC) or isinstance(
        getattr(controller, "settings", None), LinearMPCSettings)
    kind, cls_name, attr = (("lmpc", "MPCAutopilot", "mpc") if lateral
                            else ("nmpc", "NMPCAutopilot", "nmpc"))
    original = getattr(drop, cls_name)

    def factory(*args: Any, **kwargs: Any) -> Any:
        autopilot = original(*args, **kwargs)
        current = getattr(autopilot, attr)
        if _design(current.settings) != _design(controller.settings):
            raise CodegenError(f"scenario.{kind}: expected the controller's settings "
                               f"{controller.settings}, got {current.settings}")
        setattr(autopilot, attr, controller)
        return autopilot

    controller.reset()
    with _DROP_LOCK:
        setattr(drop, cls_name, factory)
        try:
            return drop.run_drop(scenario, kind, model=model)  # type: ignore[arg-type]
        finally:
            setattr(drop, cls_name, original)
