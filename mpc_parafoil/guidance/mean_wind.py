"""The mean wind for guidance: a slowly varying horizontal wind, separate from the gust.

The navigation's wind estimate (or, with perfect navigation, the true air data) carries the gust;
a plan made with it treats a gust as a permanent wind, and a vertical gust would be planned as a
permanent updraft. :class:`MeanWindEstimator` low-passes the horizontal components only,

.. math::

    \\bar w_{k+1} = \\bar w_k + (1 - e^{-\\Delta t / \\tau}) (w_k - \\bar w_k),

the exact discretisation of ``tau dw/dt = w - w_bar`` for a sample held over ``Delta t`` (any,
also irregular, sample spacing), and returns a wind with a zero vertical component: the
vertical gust is never planned with. ``tau = 5 s`` (default, as the re-planner's
``PlannerSettings.wind_time_constant``): the longitudinal gust of the MIL-F-8785C / Dryden model
at 60 m above ground has a length scale of about 220 m, 30 s at the 7 m/s approach speed, longer
than a final; over a 15-25 s drop it is the wind the rest of the flight sees, so the estimate
follows it within a few seconds, while a 2 s gust of 3 m/s moves it by
``3 (1 - e^{-2/5}) = 1.0 m/s`` at most.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import Array, _vec3

__all__ = ["MeanWindEstimator", "MeanWindSettings"]


@dataclass(frozen=True)
class MeanWindSettings:
    """Settings of :class:`MeanWindEstimator`.

    Attributes
    ----------
    time_constant : float
        Low-pass time constant ``tau``, s (default 5, module docstring).
    """

    time_constant: float = 5.0

    def __post_init__(self) -> None:
        if not (is_finite(self.time_constant) and self.time_constant > 0.0):
            raise GuidanceError(f"MeanWindSettings.time_constant: expected a positive time in "
                                f"s, got {short_repr(self.time_constant)}")


@dataclass
class MeanWindEstimator:
    """Horizontal mean wind from a stream of wind samples (module docstring).

    Parameters
    ----------
    settings : MeanWindSettings
        The time constant.
    initial : (3,) array, optional
        Starting estimate, north-east-up m/s (its vertical part is dropped); default: the first
        sample.
    """

    settings: MeanWindSettings = field(default_factory=MeanWindSettings)
    initial: npt.ArrayLike | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.settings, MeanWindSettings):
            raise GuidanceError(f"settings: expected MeanWindSettings, "
                                f"got {type(self.settings).__name__}")
        self._w: Array | None = None
        self._t = -math.inf
        if self.initial is not None:
            w0 = _vec3("initial", self.initial)
            self._w = np.array([w0[0], w0[1], 0.0])

    @property
    def wind(self) -> Array:
        """The mean wind, north-east-up m/s, vertical 0 (zeros before any sample)."""
        return np.zeros(3) if self._w is None else self._w.copy()

    def update(self, t: float, wind_sample: npt.ArrayLike) -> Array:
        """Fold in one sample at time ``t`` (s, increasing) and return the mean wind.

        Parameters
        ----------
        t : float
            Sample time, s; the first sample only starts the clock.
        wind_sample : (3,) array
            Wind estimate (gust included), north-east-up m/s; its vertical part is ignored.
        """
        if not is_finite(t) or t < self._t:
            raise GuidanceError(f"t: expected a finite time >= the last one "
                                f"({self._t:g} s), got {short_repr(t)}")
        w = _vec3("wind_sample", wind_sample)
        sample = np.array([w[0], w[1], 0.0])
        if self._w is None:
            self._w = sample
        elif math.isfinite(self._t):
            a = 1.0 - math.exp(-(float(t) - self._t) / self.settings.time_constant)
            self._w = self._w + a * (sample - self._w)
        self._t = float(t)
        return self.wind
