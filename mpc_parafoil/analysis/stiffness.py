"""The largest stable step of classical RK4 on a model, from the eigenvalues of its trims.

An explicit integrator is stable on a linear mode ``lambda`` only while ``h lambda`` lies in its
stability region; for classical RK4 that is ``|R(h lambda)| <= 1`` with
``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``, which meets the negative real axis at
``z = -2.785``. :func:`rk4_step_limit` linearizes the model at the steady glides and turns of a
set of brake settings (:func:`~mpc_parafoil.analysis.linearize.linearize`, the exact CasADi
Jacobian), and returns the smallest such step over their decaying modes, with the mode and trim that
set it. Growing or neutral modes (the positions, the heading, a spiral divergence) do not limit the
step: RK4 follows them at any step with its usual accuracy.

For warg-2006 in ``rigid6`` the limit is set by the roll-yaw oscillation at the highest airspeed
(no symmetric brake, full asymmetric brake: 16.7 1/s, a step of 0.168 s); with the seed's own
inertia (``warg-2006-seed-inertia``) by the yaw damping there (119 1/s, 23.3 ms); for the seed's
verbatim model it is below 1 ms (seed defect 4); for snowflake it is 0.28 s.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from mpc_parafoil.analysis.linearize import linearize
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.errors import TrimError, VehicleWarning
from mpc_parafoil.model import ParafoilModel

__all__ = ["FAST_MODE_LIMIT", "RK4_REAL_LIMIT", "StepLimit", "fast_mode_warnings", "rk4_growth",
           "rk4_step_limit", "warn_fast_modes"]

FAST_MODE_LIMIT = 50.0
"""1/s: a decaying mode faster than this (a time constant under 20 ms) is reported as implausible
for a parafoil; it usually means an inertia too small for the canopy (docs/model.md)."""

RK4_REAL_LIMIT = 2.785293563405282
"""``|z|`` where RK4's stability region meets the negative real axis."""

_RAY = np.linspace(0.0, 3.0, 30001)  # |z| along a ray of the complex plane (RK4's region ends < 3)


def rk4_growth(z: complex | np.ndarray) -> np.ndarray:
    """``|R(z)|``: the factor by which one RK4 step scales the linear mode with ``z = h lambda``."""
    z = np.asarray(z, dtype=complex)
    return np.abs(1.0 + z * (1.0 + z / 2.0 * (1.0 + z / 3.0 * (1.0 + z / 4.0))))


def _radius(direction: complex) -> float:
    """Largest ``|z|`` along the ray ``z = t direction`` (``|direction| = 1``, left half plane)
    with ``|R| <= 1`` from the origin out."""
    grows = np.flatnonzero(rk4_growth(_RAY * direction) > 1.0 + 1e-12)
    grows = grows[grows > 0]
    return float(_RAY[grows[0] - 1]) if grows.size else float(_RAY[-1])


@dataclass(frozen=True)
class StepLimit:
    """The largest stable RK4 step of a model and what sets it.

    Attributes
    ----------
    step : float
        Largest RK4 step for which every decaying mode at every trim examined stays in the
        stability region, s (``inf`` when no mode decays).
    rate : float
        ``|lambda|`` of the mode that sets it, 1/s.
    eigenvalue : complex
        That mode's eigenvalue, 1/s.
    delta_s, delta_a : float
        Brakes of the trim it belongs to.
    trims : int
        Number of trims examined (those that converged).
    """

    step: float
    rate: float
    eigenvalue: complex
    delta_s: float
    delta_a: float
    trims: int


def rk4_step_limit(model: ParafoilModel,
                   brakes: Iterable[tuple[float, float]] = ((0.0, 0.0), (0.0, 1.0), (0.5, 0.0),
                                                            (1.0, 0.0), (1.0, 1.0))
                   ) -> StepLimit:
    """Largest stable RK4 step of ``model`` over its trims at ``brakes``.

    Parameters
    ----------
    model : ParafoilModel
        Any formulation with a trim (:func:`~mpc_parafoil.analysis.trim.trim`).
    brakes : iterable of (delta_s, delta_a)
        Symmetric and asymmetric brake of each trim: ``delta_a = 0`` a straight glide, else a
        steady turn. Trims that do not converge are skipped.

    Raises
    ------
    TrimError
        If none of the trims converges.
    """
    brakes = tuple(brakes)
    best: StepLimit | None = None
    examined = 0
    for ds, da in brakes:
        try:
            tp = trim(model, ds, da)
        except TrimError:
            continue
        examined += 1
        # body axes without the positions, which feed nothing back (their modes are zeros)
        eig = np.linalg.eigvals(np.asarray(linearize(model, tp).A, dtype=float))
        for lam in eig[eig.real < 0.0]:
            rate = abs(lam)
            step = _radius(lam / rate) / rate
            if best is None or step < best.step:
                best = StepLimit(float(step), float(rate), complex(lam), float(ds), float(da), 0)
    if examined == 0:
        raise TrimError(f"rk4_step_limit: expected at least one trim of {model.vehicle.name} to "
                        f"converge at brakes {brakes!r}, got none")
    if best is None:
        return StepLimit(math.inf, 0.0, 0j, math.nan, math.nan, examined)
    return StepLimit(best.step, best.rate, best.eigenvalue, best.delta_s, best.delta_a,
                     examined)


def fast_mode_warnings(model: ParafoilModel, limit: float = FAST_MODE_LIMIT) -> list[str]:
    """What is implausibly fast among the modes of the straight glide without brake.

    Returns one message naming the vehicle, the mode's eigenvalue and the limit when a decaying
    mode has ``|lambda| > limit`` (1/s), else an empty list (also when the glide does not trim).
    """
    try:
        tp = trim(model, 0.0, 0.0)
    except TrimError:
        return []
    eig = np.linalg.eigvals(np.asarray(linearize(model, tp).A, dtype=float))
    fast = [lam for lam in eig if lam.real < 0.0 and abs(lam) > limit]
    if not fast:
        return []
    lam = max(fast, key=abs)
    return [f"vehicle {model.vehicle.name}: a mode at {lam.real:.4g}{lam.imag:+.3g}j 1/s in the "
            f"straight glide ({1e3 / abs(lam):.3g} ms), faster than {limit:g} 1/s; check the "
            "inertia (docs/model.md, \"Inertia from components\")"]


def warn_fast_modes(model: ParafoilModel, limit: float = FAST_MODE_LIMIT) -> None:
    """Issue :func:`fast_mode_warnings` as :class:`~mpc_parafoil.errors.VehicleWarning`."""
    for message in fast_mode_warnings(model, limit):
        warnings.warn(message, VehicleWarning, stacklevel=2)
