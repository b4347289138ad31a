"""Integrators built as CasADi Functions from a model's ``dynamics``.

* :func:`rk4_step` - one classical fourth-order Runge-Kutta step (the seed's Appendix A with the
  step size inside every stage, which the seed's listing omits);
* :func:`rk4_steps` - ``n`` steps in one call through ``mapaccum`` (inputs may change per step);
* :func:`reference_integrator` - CasADi's adaptive CVODES integrator, for reference solutions.
"""

from __future__ import annotations

import casadi as ca

from mpc_parafoil.model.base import ParafoilModel

__all__ = ["reference_integrator", "rk4_step", "rk4_steps"]


def rk4_step(model: ParafoilModel, substeps: int = 1) -> ca.Function:
    """One RK4 step ``rk4(x0, u, wind, dt) -> xf`` with zero-order-hold input and wind.

    Parameters
    ----------
    model : ParafoilModel
        The model whose ``dynamics`` is integrated.
    substeps : int
        Number of equal RK4 sub-steps taken inside the interval ``dt``.
    """
    if substeps < 1:
        raise ValueError(f"substeps: expected an integer >= 1, got {substeps}")
    f = model.dynamics
    x0 = ca.SX.sym("x0", model.nx)
    u = ca.SX.sym("u", model.nu)
    w = ca.SX.sym("wind", 3)
    dt = ca.SX.sym("dt")
    h = dt / substeps
    x = x0
    for _ in range(substeps):
        k1 = f(x, u, w)
        k2 = f(x + 0.5 * h * k1, u, w)
        k3 = f(x + 0.5 * h * k2, u, w)
        k4 = f(x + h * k3, u, w)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return ca.Function(
        f"{model.formulation}_rk4", [x0, u, w, dt], [x], ["x0", "u", "wind", "dt"], ["xf"]
    )


def rk4_steps(step: ca.Function, n: int) -> ca.Function:
    """``n`` chained steps: ``(x0[nx], u[nu x n], wind[3 x n], dt) -> xs[nx x n]``.

    Column ``k`` of ``xs`` is the state after step ``k + 1``. ``u`` and ``wind`` may also be given
    as a single column, which is repeated.
    """
    if n < 1:
        raise ValueError(f"n: expected an integer >= 1, got {n}")
    return step.mapaccum(f"{step.name()}_x{n}", n, ["x0"], ["xf"])


def reference_integrator(
    model: ParafoilModel, dt: float, rtol: float = 1e-10, atol: float = 1e-10
) -> ca.Function:
    """Adaptive CVODES integrator over one interval of length ``dt`` (s).

    Returns a Function ``(x0, p) -> xf`` with ``p = [u; wind]`` held constant over the interval.
    """
    x = ca.SX.sym("x", model.nx)
    p = ca.SX.sym("p", model.nu + 3)
    ode = {"x": x, "p": p, "ode": model.dynamics(x, p[: model.nu], p[model.nu :])}
    return ca.integrator(
        f"{model.formulation}_cvodes", "cvodes", ode, 0.0, dt,
        {"abstol": atol, "reltol": rtol, "max_num_steps": 100000},
    )
