"""Modal analysis of a linear model: eigenvalues, frequency, damping, participation, names.

Which states take part in a mode is measured by participation factors
``P_ki = |r_ki l_ik|`` (``r_i``, ``l_i`` the right and left eigenvectors, ``l_i r_i = 1``),
normalised to sum to one per mode. Unlike eigenvector magnitudes they do not depend on the units
of the states. A mode is then named from its dominant states and whether it oscillates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpc_parafoil.analysis.linearize import LinearModel
from mpc_parafoil.errors import ModelError

__all__ = ["Mode", "linear_report", "modal_analysis"]

ZERO_TOL = 1e-8

_FAMILY = {
    "theta": "pitch", "q": "pitch", "Q": "pitch",
    "u": "speed", "VT": "speed",
    "w": "plunge", "alpha": "plunge",
    "phi": "roll", "p": "roll", "Ps": "roll",
    "r": "yaw", "Rs": "yaw",
    "v": "sideslip", "beta": "sideslip",
    "psi": "heading",
    "pN": "position", "pE": "position", "pU": "position",
}
_LATERAL = {"roll", "yaw", "sideslip", "heading"}


@dataclass(frozen=True)
class Mode:
    """One mode (one eigenvalue of a complex pair is reported, with positive imaginary part).

    Attributes
    ----------
    name : str
        e.g. ``"heading integrator"``, ``"spiral"``, ``"roll pendulum"``, ``"pitch pendulum"``,
        ``"phugoid"``.
    eigenvalue : complex
        1/s.
    natural_frequency : float
        ``|lambda|``, rad/s.
    frequency_hz : float
        Natural frequency in Hz, ``|lambda| / 2 pi``.
    damping : float
        ``-Re(lambda) / |lambda|`` (1 for a stable real mode; NaN for a zero eigenvalue).
    time_constant : float
        ``-1 / Re(lambda)``, s (inf for a zero eigenvalue, negative when unstable).
    participation : dict
        State name to participation share (sums to one), largest first.
    """

    name: str
    eigenvalue: complex
    natural_frequency: float
    frequency_hz: float
    damping: float
    time_constant: float
    participation: dict[str, float]

    @property
    def oscillatory(self) -> bool:
        """True for a complex pair."""
        return abs(self.eigenvalue.imag) > ZERO_TOL

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (NaN and inf become ``None``)."""

        def clean(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "name": self.name,
            "re": float(self.eigenvalue.real),
            "im": float(self.eigenvalue.imag),
            "frequency_hz": clean(self.frequency_hz),
            "damping": clean(self.damping),
            "time_constant_s": clean(self.time_constant),
            "participation": {k: round(v, 6) for k, v in self.participation.items()},
        }


def _name(lam: complex, part: dict[str, float], lateral_slowest: bool) -> str:
    fam: dict[str, float] = {}
    for state, share in part.items():
        key = _FAMILY.get(state, state)
        fam[key] = fam.get(key, 0.0) + share
    top = max(fam, key=lambda k: fam[k])
    osc = abs(lam.imag) > ZERO_TOL
    if abs(lam) < ZERO_TOL:
        named = {"psi": "heading integrator", "pN": "north position integrator",
                 "pE": "east position integrator", "pU": "altitude integrator"}
        dominant = max(part, key=lambda k: part[k])
        return named.get(dominant, f"{top} integrator")
    lateral = sum(v for k, v in fam.items() if k in _LATERAL)
    if lateral > 0.5:
        if osc:
            return "roll pendulum" if fam.get("roll", 0) >= fam.get("yaw", 0) else "yaw oscillation"
        if lateral_slowest:
            return "spiral"
        return {"roll": "roll subsidence", "yaw": "yaw damping", "sideslip": "sideslip",
                "heading": "spiral"}.get(top, f"{top} mode")
    if osc:
        # airspeed traded against pitch attitude is the phugoid; pitch against plunge the pendulum
        return "phugoid" if fam.get("speed", 0) > 0.25 else "pitch pendulum"
    return {"pitch": "pitch subsidence", "speed": "airspeed", "plunge": "plunge"}.get(
        top, f"{top} mode")


def modal_analysis(lin: LinearModel) -> list[Mode]:
    """Modes of a continuous-time linear model, slowest first.

    Parameters
    ----------
    lin : LinearModel
        Continuous-time model (``dt is None``).
    """
    if lin.dt is not None:
        raise ModelError("modal_analysis: expected a continuous-time model, got a discrete one")
    import scipy.linalg  # deferred: keeps the package import (and the CLI's --help) fast

    lam, left, right = scipy.linalg.eig(lin.A, left=True, right=True)
    # states that only integrators depend on (positions, then heading) are pure integrators:
    # one zero eigenvalue each, named by the state (their eigenspace is degenerate, so
    # participation factors cannot split it)
    integrators: list[int] = []
    changed = True
    while changed:
        changed = False
        for j in range(lin.nx):
            if j in integrators:
                continue
            rows = [k for k in range(lin.nx) if k not in integrators and k != j]
            if not np.any(lin.A[rows, j] != 0.0) and lin.A[j, j] == 0.0:
                integrators.append(j)
                changed = True
    modes_raw: list[tuple[complex, dict[str, float]]] = [
        (0j, {lin.state_names[j]: 1.0}) for j in integrators
    ]
    zeros_left = len(integrators)
    for i, li in enumerate(lam):
        if li.imag < -ZERO_TOL:
            continue  # report each complex pair once
        if abs(li) < ZERO_TOL and zeros_left > 0:
            zeros_left -= 1  # accounted for by an integrator state
            continue
        r = right[:, i]
        l_ = left[:, i].conj()
        scale = l_ @ r
        p = np.abs(r * l_ / scale) if abs(scale) > 1e-14 else np.abs(r) ** 2
        if abs(li) < ZERO_TOL:
            p[integrators] = 0.0  # a neutral mode of the dynamics, not of the integrators
        p = p / p.sum() if p.sum() > 0 else p
        part = {lin.state_names[k]: float(p[k]) for k in np.argsort(-p) if p[k] > 1e-3}
        modes_raw.append((complex(li), part))
    # the slowest non-zero real lateral mode is the spiral
    lateral_real = [
        (abs(lam_), j) for j, (lam_, part) in enumerate(modes_raw)
        if abs(lam_) > ZERO_TOL and abs(lam_.imag) <= ZERO_TOL
        and sum(v for k, v in part.items() if _FAMILY.get(k, k) in _LATERAL) > 0.5
        and part.get("phi", 0) + part.get("psi", 0) > 0.2
    ]
    spiral = min(lateral_real)[1] if lateral_real else -1
    out: list[Mode] = []
    used: dict[str, int] = {}
    order = sorted(range(len(modes_raw)), key=lambda k: abs(modes_raw[k][0]))
    for idx in order:
        li, part = modes_raw[idx]
        name = _name(li, part, idx == spiral)
        used[name] = used.get(name, 0) + 1
        if used[name] > 1:
            name = f"{name} {used[name]}"
        wn = abs(li)
        out.append(Mode(
            name=name,
            eigenvalue=li,
            natural_frequency=float(wn),
            frequency_hz=float(wn / (2 * math.pi)),
            damping=float(-li.real / wn) if wn > ZERO_TOL else float("nan"),
            time_constant=float(-1.0 / li.real) if abs(li.real) > ZERO_TOL else float("inf"),
            participation=part,
        ))
    return out


def linear_report(lin: LinearModel) -> dict[str, Any]:
    """The JSON form printed by ``mpc-parafoil linearize``.

    Keys: ``states``, ``inputs``, ``A``, ``B``, ``eigenvalues`` (list of ``[re, im]``), ``modes``
    (list of objects with ``name``, ``re``, ``im``, ``frequency_hz``, ``damping``, ...), plus the
    operating point.

    Parameters
    ----------
    lin : LinearModel
        Continuous-time model.
    """
    ev = lin.eigenvalues()
    return {
        "states": list(lin.state_names),
        "inputs": list(lin.input_names),
        "A": lin.A.tolist(),
        "B": lin.B.tolist(),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in ev],
        "modes": [m.to_dict() for m in modal_analysis(lin)],
        "axes": lin.axes,
        "formulation": lin.formulation,
        "vehicle": lin.vehicle,
        "x0": lin.x0.tolist(),
        "u0": lin.u0.tolist(),
    }
