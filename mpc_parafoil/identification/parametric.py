"""The project's model with chosen vehicle parameters as symbols, for identification.

:func:`~mpc_parafoil.model.build_model` bakes a vehicle's numbers into its ``dynamics``. The
estimator needs the same dynamics as a function of the parameters it estimates. It gets it from
``build_model`` itself, without a second copy of the equations, through the structure of the
``rigid6`` formulation:

* the state derivative is affine in every ``[aero]`` coefficient (the coefficients are linear in
  them, forces and moments linear in the coefficients, the mass matrix independent of them), so

  .. math:: \\dot x(\\theta) = f_0 + \\sum_i \\frac{\\theta_i - \\theta_{i,0}}{\\delta_i}
            (f_i - f_0)

  with ``f_0`` the dynamics of the base vehicle and ``f_i`` that of the vehicle with coefficient
  ``i`` moved by ``delta_i``, both from ``build_model``;
* the total mass enters as ``M(m) nudot = r(m)`` with ``M(m) = M_0 + (m - m_0) diag(1,1,1,0,0,0)``
  and a right-hand side ``r`` affine in ``m`` (gravity, ``m omega x v``), recovered from two
  models as ``r_k = M_k nudot_k``.

The constructor checks both claims numerically at a test point against ``build_model`` of the
moved vehicle and refuses (``ModelError``) when they do not hold to 1e-9. The brake actuator of
:mod:`mpc_parafoil.world.actuator` (exact first-order lag, then the rate limit) is written here as a
CasADi step so that ``actuator.time_constant`` can be estimated; the plant sees the deflection
after the actuator step, as in :func:`~mpc_parafoil.flight.loop.fly`. The RK4 step is
:func:`~mpc_parafoil.model.integrators.rk4_step` of the model with the parameters appended to the
state (with zero derivative).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import ModelError
from mpc_parafoil.identification.params import Parameter, apply_parameters
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.integrators import rk4_step
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.world.measurements import measurement_model

__all__ = ["CHANNELS", "CHANNEL_UNITS", "NZ", "ParametricModel", "theta_symbol"]


Array = npt.NDArray[np.float64]
#: Measured channels, in the order of the output Function (the log's columns).
CHANNELS: tuple[str, ...] = ("pN", "pE", "pU", "vN", "vE", "vU", "phi", "theta", "psi",
                             "p", "q", "r", "airspeed")
CHANNEL_UNITS: tuple[str, ...] = ("m", "m", "m", "m/s", "m/s", "m/s", "rad", "rad", "rad",
                                  "rad/s", "rad/s", "rad/s", "m/s")
NZ = 14  # the 12 rigid-body states and the two brake deflections
_CHECK_TOL = 1e-9


def theta_symbol(n: int) -> ca.SX:
    """The parameter symbol (an empty column when nothing is estimated)."""
    return ca.SX.sym("theta", n) if n else ca.SX(0, 1)


def _move(p: Parameter, value: float) -> float:
    """A step away from ``value`` that stays inside the schema's bounds."""
    step = max(abs(value), 0.1)
    return step if p.inside(value + step) else -step


class ParametricModel:
    """The dynamics, actuator and outputs with the chosen parameters as inputs.

    Parameters
    ----------
    vehicle : Vehicle
        Base vehicle (its values are the initial guess and every parameter not estimated).
    params : sequence of Parameter
        What is estimated (:func:`~mpc_parafoil.identification.params.resolve_parameters`).
    formulation : str
        Model formulation; only ``rigid6`` is accepted with ``mass.mass``.

    Attributes
    ----------
    theta0 : (np,) array
        The base vehicle's values of the parameters.
    step : casadi.Function
        ``step(z[14], cmd[2], theta[np], wind[3], dt) -> z_next``: actuator step towards the
        command, then one RK4 step of the dynamics with the new deflection. ``z = [x; delta_s;
        delta_a]``, wind north-east-up in m/s, ``dt`` in s.
    output : casadi.Function
        ``output(z, wind, bias[3]) -> y[13]``: the channels :data:`CHANNELS` (GPS position and
        ground velocity NEU, attitude, body rates plus the gyro bias, canopy airspeed).
    """

    def __init__(self, vehicle: Vehicle, params: Sequence[Parameter],
                 formulation: str = "rigid6") -> None:
        self.vehicle = vehicle
        self.params = tuple(params)
        self.formulation = formulation
        self.theta0 = np.array([p.value(vehicle) for p in self.params])
        self.base = build_model(vehicle, formulation)
        if self.base.nx != 12:
            raise ModelError(f"identification: expected a 12-state formulation, got "
                             f"{formulation!r} with {self.base.nx} states")
        aero = [(i, p) for i, p in enumerate(self.params) if p.section == "aero"]
        self._mass = next((i for i, p in enumerate(self.params) if p.name == "mass.mass"), None)
        self._tau = next((i for i, p in enumerate(self.params)
                          if p.name == "actuator.time_constant"), None)
        if self._mass is not None and formulation != "rigid6":
            raise ModelError(f"mass.mass: expected formulation 'rigid6', got {formulation!r}")
        self._basis: list[tuple[int, float, ParafoilModel]] = []
        for i, p in aero:
            delta = _move(p, self.theta0[i])
            moved = apply_parameters(vehicle, [p], [self.theta0[i] + delta])
            self._basis.append((i, delta, build_model(moved, formulation)))
        if self._mass is not None:
            p = self.params[self._mass]
            delta = 0.5 * self.theta0[self._mass]
            moved = apply_parameters(vehicle, [p], [self.theta0[self._mass] + delta])
            self._mass_model = (delta, build_model(moved, formulation))
        self.dynamics = self._dynamics_function()
        self.augmented = self._augmented_model()
        self._rk4 = rk4_step(self.augmented)
        self.step = self._step_function()
        self.output = self._output_function()
        self._check()

    @property
    def n_params(self) -> int:
        """Number of estimated parameters."""
        return len(self.params)

    # ------------------------------------------------------------------ construction
    def _dynamics_function(self) -> ca.Function:
        from mpc_parafoil.model.dynamics.rigid6 import mass_matrix

        x, u, w = ca.SX.sym("x", 12), ca.SX.sym("u", 2), ca.SX.sym("wind", 3)
        th = theta_symbol(self.n_params)
        f0 = self.base.dynamics(x, u, w)
        xdot = f0
        for i, delta, model in self._basis:
            xdot = xdot + (th[i] - self.theta0[i]) / delta * (model.dynamics(x, u, w) - f0)
        if self._mass is not None:
            delta, model = self._mass_model
            m0 = self.theta0[self._mass]
            M0 = ca.DM(mass_matrix(self.vehicle))
            Mm = ca.DM(mass_matrix(model.vehicle))
            r = M0 @ xdot[6:12]
            r = r + (th[self._mass] - m0) / delta * (Mm @ model.dynamics(x, u, w)[6:12]
                                                     - M0 @ f0[6:12])
            E = ca.DM(np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]))
            nudot = ca.solve(M0 + (th[self._mass] - m0) * E, r)
            xdot = ca.vertcat(xdot[0:6], nudot)
        return ca.Function("ident_dynamics", [x, u, w, th], [xdot],
                           ["x", "u", "wind", "theta"], ["xdot"])

    def _augmented_model(self) -> ParafoilModel:
        n = self.n_params
        xa, u, w = ca.SX.sym("x", 12 + n), ca.SX.sym("u", 2), ca.SX.sym("wind", 3)
        xdot = ca.vertcat(self.dynamics(xa[:12], u, w, xa[12:]), ca.DM.zeros(n))
        dyn = ca.Function(f"{self.formulation}_ident", [xa, u, w], [xdot],
                          ["x", "u", "wind"], ["xdot"])
        names = tuple(p.name for p in self.params)
        units = tuple(p.unit for p in self.params)
        b = self.base
        return dataclasses.replace(
            b, dynamics=dyn, state_names=b.state_names + names, state_units=b.state_units + units,
            state_lower=np.concatenate([b.state_lower, np.full(n, -np.inf)]),
            state_upper=np.concatenate([b.state_upper, np.full(n, np.inf)]))

    def _actuator(self, ua: ca.SX, cmd: ca.SX, th: ca.SX, dt: ca.SX) -> ca.SX:
        spec = self.vehicle.actuator
        target = ca.fmin(ca.fmax(cmd, ca.DM(self.base.input_lower)),
                         ca.DM(self.base.input_upper))
        alpha: ca.SX | float
        if self._tau is not None:
            tau = th[self._tau]
            alpha = ca.if_else(tau > 0.0, 1.0 - ca.exp(-dt / ca.fmax(tau, 1e-12)), 1.0)
        else:
            alpha = 1.0 if spec.time_constant == 0.0 else 1.0 - ca.exp(-dt / spec.time_constant)
        want = (target - ua) * alpha
        limit = ca.DM([spec.rate_limit_ds, spec.rate_limit_da]) * dt
        return ua + ca.fmin(ca.fmax(want, -limit), limit)

    def _step_function(self) -> ca.Function:
        n = self.n_params
        z, cmd = ca.SX.sym("z", NZ), ca.SX.sym("cmd", 2)
        th, w, dt = theta_symbol(n), ca.SX.sym("wind", 3), ca.SX.sym("dt")
        ua = self._actuator(z[12:14], cmd, th, dt)
        xa = self._rk4(ca.vertcat(z[:12], th), ua, w, dt)
        return ca.Function("ident_step", [z, cmd, th, w, dt], [ca.vertcat(xa[:12], ua)],
                           ["z", "cmd", "theta", "wind", "dt"], ["z_next"])

    def _output_function(self) -> ca.Function:
        z, w, bias = ca.SX.sym("z", NZ), ca.SX.sym("wind", 3), ca.SX.sym("bias", 3)
        x = z[:12]
        airspeed = self.base.air_data(x, w)[0]
        y = ca.vertcat(measurement_model("gps_position", x), measurement_model("gps_velocity", x),
                       measurement_model("ahrs_attitude", x),
                       measurement_model("ahrs_rates", x) + bias, airspeed)
        return ca.Function("ident_output", [z, w, bias], [y], ["z", "wind", "bias"], ["y"])

    def _check(self) -> None:
        """Compare with ``build_model`` of a moved vehicle at a test point (see the module)."""
        if self.n_params == 0:
            return
        theta = np.array([v + 0.3 * _move(p, v) for p, v in zip(self.params, self.theta0,
                                                                  strict=True)])
        truth = build_model(apply_parameters(self.vehicle, self.params, theta), self.formulation)
        x = np.array([3.0, -2.0, 150.0, 0.12, 0.05, 0.4, 6.8, 0.4, 2.1, 0.15, -0.05, 0.3])
        u, w = np.array([0.35, 0.25]), np.array([1.5, -2.0, 0.3])
        got = np.asarray(self.dynamics(x, u, w, theta)).ravel()
        want = truth.xdot(x, u, w)
        err = float(np.max(np.abs(got - want)) / max(1.0, float(np.max(np.abs(want)))))
        if not (err <= _CHECK_TOL) or not math.isfinite(err):
            raise ModelError(f"identification model of {self.formulation!r}: expected the "
                             f"dynamics affine in {[p.name for p in self.params]} "
                             f"(error <= {_CHECK_TOL:g}), got a relative error {err:.3g}")

    # ------------------------------------------------------------------ numeric helpers
    def vehicle_at(self, theta: npt.ArrayLike) -> Vehicle:
        """The base vehicle with the parameters set to ``theta``."""
        return apply_parameters(self.vehicle, self.params, np.asarray(theta, dtype=float))
