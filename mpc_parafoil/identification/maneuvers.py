"""Excitation manoeuvres for identification flights: brake command histories.

Three families, each starting after ``lead_s`` seconds of straight glide at ``delta_s = base_s``:

* ``doublets``: alternating asymmetric (``delta_a = +-amp_a``) and symmetric
  (``delta_s = base_s +- amp_s``) doublets, each half ``pulse_s`` long, with ``pulse_s`` of rest
  between them: excites the yaw-rate response (``Cn_r``, ``Cn_da``, ``Cl_da``) and the
  speed/sink response to brakes (``CL_ds``, ``CD_ds``, ``Cm_ds``), one axis at a time.
* ``3211``: the 3-2-1-1 multistep (steps of 3, 2, 1 and 1 ``unit_s``, alternating sign) on
  ``delta_a``, then on ``delta_s``: a broad band of frequencies from one short input.
* ``sweep``: a logarithmic frequency sweep (chirp) from ``f_start`` to ``f_end`` in ``delta_a``
  with a slower sweep in ``delta_s``, both at once.

The commands stay inside the input box; the actuator's rate limit shapes them on the vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite
from mpc_parafoil.errors import IdentificationError

__all__ = ["MANEUVERS", "Maneuver", "maneuver_commands"]

Array = npt.NDArray[np.float64]
MANEUVERS: tuple[str, ...] = ("doublets", "3211", "sweep")


@dataclass(frozen=True)
class Maneuver:
    """A manoeuvre and its shape.

    Attributes
    ----------
    kind : {"doublets", "3211", "sweep"}
        The family (see the module).
    base_s : float
        Symmetric brake of the glide the manoeuvre is flown about, in [0, 1].
    amp_s, amp_a : float
        Amplitudes of the symmetric and asymmetric inputs (``base_s +- amp_s`` within [0, 1];
        ``amp_a`` within (0, 1]).
    pulse_s : float
        Half-length of a doublet, s.
    unit_s : float
        Time unit of the 3-2-1-1, s.
    f_start, f_end : float
        Frequency range of the sweep, Hz.
    lead_s : float
        Straight glide before the manoeuvre, s.
    """

    kind: Literal["doublets", "3211", "sweep"] = "doublets"
    base_s: float = 0.3
    amp_s: float = 0.25
    amp_a: float = 0.4
    pulse_s: float = 2.0
    unit_s: float = 1.0
    f_start: float = 0.05
    f_end: float = 0.8
    lead_s: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in MANEUVERS:
            raise IdentificationError(f"maneuver: expected one of {', '.join(MANEUVERS)}, got "
                                      f"{self.kind!r}")
        for name in ("base_s", "amp_s", "amp_a", "pulse_s", "unit_s", "f_start", "f_end",
                     "lead_s"):
            if not is_finite(getattr(self, name)):
                raise IdentificationError(f"maneuver.{name}: expected a finite number, got "
                                          f"{getattr(self, name)!r}")
        if not (0.0 <= self.base_s - self.amp_s and self.base_s + self.amp_s <= 1.0
                and self.amp_s >= 0.0):
            raise IdentificationError(f"maneuver: expected 0 <= base_s - amp_s and base_s + "
                                      f"amp_s <= 1, got base_s {self.base_s}, amp_s {self.amp_s}")
        if not 0.0 < self.amp_a <= 1.0:
            raise IdentificationError(f"maneuver.amp_a: expected a value in (0, 1], got "
                                      f"{self.amp_a}")
        if min(self.pulse_s, self.unit_s, self.f_start) <= 0.0 or self.lead_s < 0.0:
            raise IdentificationError("maneuver: expected pulse_s, unit_s, f_start > 0 and "
                                      "lead_s >= 0")
        if not self.f_end > self.f_start:
            raise IdentificationError(f"maneuver: expected f_end > f_start, got {self.f_end} "
                                      f"and {self.f_start} Hz")


def _pulses(t: Array, start: float, lengths: list[float], signs: list[float]) -> Array:
    out = np.zeros_like(t)
    t0 = start
    for length, sign in zip(lengths, signs, strict=True):
        out[(t >= t0) & (t < t0 + length)] = sign
        t0 += length
    return out


def maneuver_commands(m: Maneuver, t: npt.ArrayLike) -> Array:
    """Brake commands ``(n, 2)`` = ``[delta_s, delta_a]`` of manoeuvre ``m`` at times ``t`` (s).

    The pattern repeats until the end of ``t``.
    """
    tt = np.asarray(t, dtype=float).ravel()
    tau = tt - m.lead_s
    ds = np.full_like(tt, m.base_s)
    da = np.zeros_like(tt)
    on = tau >= 0.0
    if m.kind == "sweep":
        dur = max(float(tau.max()), 1.0)
        k = math.log(m.f_end / m.f_start) / dur
        phase_a = 2 * math.pi * m.f_start * (np.expm1(k * np.maximum(tau, 0.0)) / k)
        phase_s = 2 * math.pi * 0.5 * m.f_start * (np.expm1(0.7 * k * np.maximum(tau, 0.0))
                                                   / (0.7 * k))
        da[on] = m.amp_a * np.sin(phase_a[on])
        ds[on] = m.base_s + m.amp_s * np.sin(phase_s[on])
        return np.column_stack([ds, da])
    if m.kind == "doublets":
        p = m.pulse_s
        lengths, signs = [p, p, p], [1.0, -1.0, 0.0]
    else:
        u = m.unit_s
        lengths, signs = [3 * u, 2 * u, u, u, 2 * u], [1.0, -1.0, 1.0, -1.0, 0.0]
    block = sum(lengths)
    cycle = 2.0 * block  # one block on delta_a, then one on delta_s
    phase = np.mod(np.maximum(tau, 0.0), cycle)
    shape = _pulses(np.mod(phase, block), 0.0, lengths, signs)
    lateral = on & (phase < block)
    longitudinal = on & (phase >= block)
    da[lateral] = m.amp_a * shape[lateral]
    ds[longitudinal] = m.base_s + m.amp_s * shape[longitudinal]
    return np.column_stack([ds, da])
