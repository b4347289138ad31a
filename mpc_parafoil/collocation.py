"""Implicit Runge-Kutta collocation of a model's ``dynamics`` as code-generatable CasADi Functions.

An ``s``-stage collocation method with nodes ``c``, matrix ``A`` and weights ``b`` (Radau IIA,
nodes the right Radau points, order ``2 s - 1``, stiffly accurate and L-stable; or Gauss-Legendre,
order ``2 s``, A-stable but not L-stable) advances ``x`` over one step ``h`` by solving the stage
equations for the stage derivatives ``K = [k_1 .. k_s]``

.. math::
    G_i(K) = k_i - f\\big(x + h \\textstyle\\sum_j a_{ij} k_j,\\; u,\\; w\\big) = 0,
    \\qquad x^+ = x + h \\textstyle\\sum_j b_j k_j .

:func:`collocation_interval` builds one shooting interval of length ``dt`` made of ``steps`` such
steps. The stage equations are solved by a **fixed** number of Newton iterations (no tolerance
test, so the arithmetic is the same on every call and in the generated C), each with the exact
stage Jacobian

.. math::
    \\partial G / \\partial K = I - h\\, (A \\otimes \\cdot)\\, \\mathrm{blkdiag}(J_x(X_i)),

warm-started from stages given by the caller (the converged stages of the previous call are an
output, so an SQP iteration can start from those of the previous iteration). The sensitivities of
the end state follow from the implicit function theorem, with the factorization of the last
Newton iteration's stage Jacobian (at the stages that iteration started from, which equal the
returned ones once Newton has converged; no differentiation through the Newton loop):

.. math::
    \\frac{\\partial K}{\\partial (x, u)} = \\Big(\\frac{\\partial G}{\\partial K}\\Big)^{-1}
    \\big[J_x(X_i),\\; J_u(X_i)\\big]_i, \\qquad
    \\frac{\\partial x^+}{\\partial (x, u)} = [I, 0] + h \\textstyle\\sum_j b_j
    \\frac{\\partial k_j}{\\partial (x, u)} ,

chained over the steps of the interval like the RK4 sub-steps of the NMPC.

The linear systems are solved with a dense LU factorization **without pivoting** written out in
SX (:func:`lu_factor`, :func:`lu_solve`): the stage matrix is ``I - h A (x) J``, whose leading
blocks are dominated by the identity along the stiff (negative) directions, and SX drops every
product with a structural zero, so the factorization costs only what the sparsity of the model's
Jacobian leaves (the positions feed nothing back). One Newton iteration is one SX Function (and
the last one, which also solves for the sensitivities, another), which the interval's MX Functions
call ``newton_iterations`` times: the generated C holds each iteration once instead of unrolling
them all (the code of a Radau IIA 2 interval with 5 iterations is then about a fifth), and is
self-contained, with no linear-solver plugin.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_integer, short_repr
from mpc_parafoil.errors import ModelError

__all__ = ["SCHEMES", "CollocationInterval", "CollocationSettings", "Tableau",
           "amplification", "collocation_interval", "lu_factor", "lu_solve", "tableau"]

Scheme = Literal["radau", "gauss"]
SCHEMES: tuple[str, ...] = ("radau", "gauss")
MAX_STAGES = 5
_CASADI_POINTS = {"radau": "radau", "gauss": "legendre"}


@dataclass(frozen=True)
class CollocationSettings:
    """Settings of the implicit Runge-Kutta interval.

    Attributes
    ----------
    scheme : {"radau", "gauss"}
        Radau IIA (L-stable, order ``2 stages - 1``) or Gauss-Legendre (A-stable, order
        ``2 stages``).
    stages : int
        Collocation stages per step, 1 to 5.
    steps : int
        Equal integration steps per interval (``>= 1``).
    newton_iterations : int
        Newton iterations on the stage equations per step (``>= 1``), each with the exact stage
        Jacobian; fixed, no convergence test.
    """

    scheme: Scheme = "radau"
    stages: int = 2
    steps: int = 1
    newton_iterations: int = 2

    def __post_init__(self) -> None:
        if not isinstance(self.scheme, str) or self.scheme not in SCHEMES:
            raise ModelError(f"CollocationSettings.scheme: expected one of {list(SCHEMES)}, "
                             f"got {short_repr(self.scheme)}")
        for name, lo, hi in (("stages", 1, MAX_STAGES), ("steps", 1, None),
                             ("newton_iterations", 1, None)):
            v = getattr(self, name)
            if not is_integer(v) or v < lo or (hi is not None and v > hi):
                span = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
                raise ModelError(f"CollocationSettings.{name}: expected an integer {span}, "
                                 f"got {short_repr(v)}")

    @property
    def order(self) -> int:
        """Classical order of the scheme: ``2 s - 1`` (Radau IIA) or ``2 s`` (Gauss)."""
        return 2 * self.stages - 1 if self.scheme == "radau" else 2 * self.stages

    @property
    def label(self) -> str:
        """Short name, e.g. ``radau2x1`` (scheme, stages, steps)."""
        return f"{self.scheme}{self.stages}x{self.steps}"


@dataclass(frozen=True)
class Tableau:
    """Butcher tableau of a collocation method: nodes ``c`` (s,), matrix ``A`` (s, s), weights
    ``b`` (s,)."""

    c: npt.NDArray[np.float64]
    A: npt.NDArray[np.float64]
    b: npt.NDArray[np.float64]


def tableau(scheme: str, stages: int) -> Tableau:
    """The Butcher tableau of ``scheme`` with ``stages`` stages, from CasADi's collocation points:
    ``a_ij`` the integral of the ``j``-th Lagrange polynomial of the nodes from 0 to ``c_i``,
    ``b_j`` from 0 to 1."""
    CollocationSettings(scheme, stages)  # type: ignore[arg-type]  # validates both
    c = np.array(ca.collocation_points(stages, _CASADI_POINTS[scheme]), dtype=float)
    A = np.zeros((stages, stages))
    b = np.zeros(stages)
    for j in range(stages):
        lj = np.poly1d([1.0])
        for m in range(stages):
            if m != j:
                lj *= np.poly1d([1.0, -c[m]]) / (c[j] - c[m])
        Lj = lj.integ()
        A[:, j] = Lj(c) - Lj(0.0)
        b[j] = Lj(1.0) - Lj(0.0)
    return Tableau(c, A, b)


def amplification(settings: CollocationSettings, z: complex | npt.ArrayLike) -> npt.NDArray:
    """``|R(z)|`` of one step of the scheme on ``x' = lambda x`` with ``z = h lambda``:
    ``R(z) = 1 + z b' (I - z A)^{-1} 1``."""
    tb = tableau(settings.scheme, settings.stages)
    zs = np.asarray(z, dtype=complex)
    one = np.ones(settings.stages)
    out = [1.0 + zi * tb.b @ np.linalg.solve(np.eye(settings.stages) - zi * tb.A, one)
           for zi in zs.ravel()]
    return np.abs(np.array(out)).reshape(zs.shape)


def lu_factor(M: ca.SX) -> tuple[list[list[ca.SX]], list[ca.SX]]:
    """Doolittle LU of the square SX matrix ``M`` without pivoting.

    Returns the rows of ``U`` (row ``k`` as a list of SX scalars from column ``k`` on) and the
    reciprocal pivots; the multipliers of ``L`` are stored in ``U``'s place below the diagonal
    (row ``i``, entry ``k`` of the returned ``rows[i]`` is not used): use :func:`lu_solve`.
    Products with structural zeros are skipped, so the cost follows the sparsity.
    """
    n = M.shape[0]
    rows = [[M[i, j] for j in range(n)] for i in range(n)]
    inv = []
    for k in range(n):
        ipk = 1.0 / rows[k][k]
        inv.append(ipk)
        pivot = rows[k]
        nz = [j for j in range(k + 1, n) if not pivot[j].is_zero()]
        for i in range(k + 1, n):
            if rows[i][k].is_zero():
                continue
            lik = rows[i][k] * ipk
            rows[i][k] = lik  # the multiplier, kept for the forward substitution
            r = rows[i]
            for j in nz:
                r[j] = r[j] - lik * pivot[j]
    return rows, inv


def lu_solve(lu: tuple[list[list[ca.SX]], list[ca.SX]], B: ca.SX) -> ca.SX:
    """Solve ``M X = B`` with the factors of :func:`lu_factor` (``B``: n x m SX)."""
    rows, inv = lu
    n = len(rows)
    y = [B[i, :] for i in range(n)]
    for i in range(n):  # forward: unit lower triangle (the multipliers)
        for k in range(i):
            if not rows[i][k].is_zero():
                y[i] = y[i] - rows[i][k] * y[k]
    for i in reversed(range(n)):  # backward: upper triangle
        for j in range(i + 1, n):
            if not rows[i][j].is_zero():
                y[i] = y[i] - rows[i][j] * y[j]
        y[i] = y[i] * inv[i]
    return ca.vertcat(*y)


@dataclass(frozen=True)
class CollocationInterval:
    """The Functions of one interval (``n`` states, ``m`` inputs, ``s`` stages, ``M`` steps).

    Attributes
    ----------
    settings : CollocationSettings
        Scheme, stages, steps, Newton iterations.
    dt : float
        Interval length, s.
    value : casadi.Function
        ``(x0[n], u[m], wind[.], K0[n x sM]) -> (xf[n], K[n x sM])``: the end state and the
        stages after the Newton iterations (column ``i + s j`` the stage derivative ``k_i`` of
        step ``j``, units of ``xdot``), warm-started from ``K0``.
    jacobian : casadi.Function
        ``(x0, u, wind, K0) -> (xf, A[n x n], B[n x m], K)``: the same with the sensitivities
        ``A = dxf/dx0``, ``B = dxf/du`` by the implicit function theorem.
    cold : casadi.Function
        ``(x0, u, wind) -> xf``: ``value`` started from ``k_i = f(x0, u, wind)`` in every stage
        (the explicit predictor), for callers that keep no stages.
    cold_jacobian : casadi.Function
        ``(x0, u, wind) -> (xf, A, B)``, from the same start.
    initial_stages : casadi.Function
        ``(x0, u, wind) -> K0``: that predictor.
    """

    settings: CollocationSettings
    dt: float
    value: ca.Function
    jacobian: ca.Function
    cold: ca.Function
    cold_jacobian: ca.Function
    initial_stages: ca.Function


def _newton(fj: ca.Function, tb: Tableau, h: float, n: int, m: int, k: int, name: str
            ) -> tuple[ca.Function, ca.Function]:
    """One Newton iteration on the stage equations of one step, as two SX Functions:
    ``(x, u, wind, K) -> K+`` and, for the last iteration, ``(x, u, wind, K) -> (K+, dx+/dx,
    dx+/du)`` with the sensitivities from the same factorization. The interval calls them
    ``newton_iterations`` times, so the generated C holds each iteration once."""
    s = tb.c.size
    x, u, w, K = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("wind", k), ca.SX.sym("K", n, s)
    Xs = [x + h * sum(tb.A[i, j] * K[:, j] for j in range(s) if tb.A[i, j] != 0.0)
          for i in range(s)]
    evals = [fj(Xi, u, w) for Xi in Xs]
    G = ca.vertcat(*[K[:, i] - evals[i][0] for i in range(s)])
    M = ca.SX.eye(n * s) - h * ca.vertcat(*[
        ca.horzcat(*[tb.A[i, j] * evals[i][1] for j in range(s)]) for i in range(s)])
    lu = lu_factor(M)
    plain = ca.Function(f"{name}_newton", [x, u, w, K],
                        [K - ca.reshape(lu_solve(lu, G), n, s)], ["x", "u", "wind", "K"],
                        ["K_next"])
    rhs = ca.horzcat(G, ca.vertcat(*[e[1] for e in evals]), ca.vertcat(*[e[2] for e in evals]))
    sol = lu_solve(lu, rhs)
    dK = sol[:, 1:]
    dKx = sum(tb.b[j] * dK[j * n:(j + 1) * n, :n] for j in range(s))
    dKu = sum(tb.b[j] * dK[j * n:(j + 1) * n, n:n + m] for j in range(s))
    sens = ca.Function(f"{name}_newton_sens", [x, u, w, K],
                       [K - ca.reshape(sol[:, 0], n, s), ca.SX.eye(n) + h * dKx,
                        ca.SX(h * dKu)], ["x", "u", "wind", "K"], ["K_next", "A", "B"])
    return plain, sens


def _step(newton: tuple[ca.Function, ca.Function], tb: Tableau, h: float, x: ca.MX, u: ca.MX,
          w: ca.MX, K: ca.MX, iterations: int, sens: bool
          ) -> tuple[ca.MX, ca.MX, ca.MX | None, ca.MX | None]:
    """One step from stage guess ``K`` (n x s): ``(x+, K, dx+/dx, dx+/du)``."""
    s = tb.c.size
    Ax = Bu = None
    for _ in range(iterations - 1 if sens else iterations):
        K = newton[0](x, u, w, K)
    if sens:
        K, Ax, Bu = newton[1](x, u, w, K)
    xf = x + h * sum(tb.b[j] * K[:, j] for j in range(s))
    return xf, K, Ax, Bu


def collocation_interval(dynamics: ca.Function, dt: float,
                         settings: CollocationSettings | None = None,
                         name: str = "irk") -> CollocationInterval:
    """Build the collocation Functions of one interval of length ``dt`` (s).

    Parameters
    ----------
    dynamics : casadi.Function
        ``(x[n], u[m], wind[k]) -> xdot[n]``, e.g. :attr:`ParafoilModel.dynamics`.
    dt : float
        Interval length, s (> 0); each of the ``steps`` steps is ``dt / steps``.
    settings : CollocationSettings, optional
        Scheme, stages, steps and Newton iterations (default Radau IIA, 2 stages, 1 step, 2
        iterations).
    name : str
        Prefix of the Functions' names.

    Raises
    ------
    ModelError
        If ``dt`` is not a positive finite number or ``dynamics`` has not three inputs and one
        output of matching sizes.
    """
    st = settings or CollocationSettings()
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0.0):
        raise ModelError(f"collocation_interval dt: expected a finite number > 0 s, "
                         f"got {short_repr(dt)}")
    if dynamics.n_in() != 3 or dynamics.n_out() != 1 or \
            dynamics.size1_out(0) != dynamics.size1_in(0):
        raise ModelError(f"collocation_interval dynamics: expected (x, u, wind) -> xdot with "
                         f"xdot of the size of x, got {dynamics}")
    n, m, k = (dynamics.size1_in(i) for i in range(3))
    s, steps = st.stages, st.steps
    tb = tableau(st.scheme, s)
    h = float(dt) / steps
    xs, us, ws = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("wind", k)
    fx = dynamics(xs, us, ws)
    fj = ca.Function(f"{name}_f_jac", [xs, us, ws],
                     [fx, ca.jacobian(fx, xs), ca.jacobian(fx, us)])
    newton = _newton(fj, tb, h, n, m, k, f"{name}_{st.label}")
    x0, u, w = ca.MX.sym("x0", n), ca.MX.sym("u", m), ca.MX.sym("wind", k)
    K0 = ca.MX.sym("K0", n, s * steps)
    outs = {}
    for sens in (False, True):
        x, A, B, Ks = x0, ca.MX.eye(n), ca.MX(n, m), []
        for j in range(steps):
            x, Kj, Aj, Bj = _step(newton, tb, h, x, u, w, K0[:, j * s:(j + 1) * s],
                                  st.newton_iterations, sens)
            Ks.append(Kj)
            if Aj is not None and Bj is not None:
                A, B = ca.mtimes(Aj, A), ca.mtimes(Aj, B) + Bj
        outs[sens] = (x, A, B, ca.horzcat(*Ks))
    value = ca.Function(f"{name}_{st.label}", [x0, u, w, K0], [outs[False][0], outs[False][3]],
                        ["x0", "u", "wind", "K0"], ["xf", "K"])
    jac = ca.Function(f"{name}_{st.label}_jac", [x0, u, w, K0], list(outs[True]),
                      ["x0", "u", "wind", "K0"], ["xf", "A", "B", "K"])
    init = ca.Function(f"{name}_{st.label}_init", [x0, u, w],
                       [ca.repmat(dynamics(x0, u, w), 1, s * steps)], ["x0", "u", "wind"],
                       ["K0"])
    kp = init(x0, u, w)
    cold = ca.Function(f"{name}_{st.label}_cold", [x0, u, w], [value(x0, u, w, kp)[0]],
                       ["x0", "u", "wind"], ["xf"])
    cold_jac = ca.Function(f"{name}_{st.label}_cold_jac", [x0, u, w],
                           list(jac(x0, u, w, kp))[:3], ["x0", "u", "wind"], ["xf", "A", "B"])
    return CollocationInterval(st, float(dt), value, jac, cold, cold_jac, init)
