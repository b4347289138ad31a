"""The heading MPC's condensed QP on DAQP: its Python twin and its C library.

:class:`~mpc_parafoil.codegen.condensed.CondensedQP` has ``N`` variables (``delta_a`` at steps
0..N-1), a constant Hessian and constant rows; only ``q``, ``l`` and ``u`` change with the state
and the reference. The dual active-set solver DAQP (already embedded for the NMPC) therefore
factorizes the Hessian and forms ``M = A R^-1`` once, at init; every step updates the linear
term and the bounds (``DAQP_UPDATE_v | DAQP_UPDATE_d | DAQP_UPDATE_sense``) and solves exactly
from a cold working set. Rows of ``A`` with a single coefficient 1 on one variable (the
amplitude box) are DAQP's simple bounds, the others (the rate rows) its general rows.

:class:`DaqpLinearMPC` steps it in Python through ``daqp.Model`` with the same calls, so the
generated library ``pf_lmpc`` (:func:`generate`, the same API and header as the OSQP library of
:mod:`~mpc_parafoil.codegen.lmpc`) equals it to rounding. The choice between the two libraries
is measured in ``docs/codegen.md`` (``bench/codegen_lmpc_qp.py``).
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path
from string import Template
from typing import Any

import casadi as ca
import daqp
import numpy as np
import numpy.typing as npt

from mpc_parafoil.codegen import nmpc_daqp_c as daqp_c
from mpc_parafoil.codegen.common import (
    FINITE_ALL_C,
    CodegenError,
    GeneratedLibrary,
    casadi_sources,
    lmpc_fallback_c,
    measure_c,
    write_project,
)
from mpc_parafoil.codegen.condensed import CondensedQP
from mpc_parafoil.codegen.lmpc import (
    NAME,
    _header,
    _maps,
    python_steps,
    sample_rows,
    settings_dict,
)
from mpc_parafoil.codegen.nmpc_c import c_array
from mpc_parafoil.control.base import SolveStatus, StepResult, qp_status, shift_plan
from mpc_parafoil.control.lmpc import NX, LateralStep, LinearMPC
from mpc_parafoil.control.nmpc_qp import DAQP_EQ_REDUCTION_OFF, DAQP_INF, box_rows
from mpc_parafoil.errors import SolverError

__all__ = ["DaqpLinearMPC", "check", "generate", "twin_steps"]

Array = npt.NDArray[np.float64]


class DaqpLinearMPC(LateralStep):
    """The DAQP library's step in Python: the condensed QP on DAQP, set up once.

    Same interface as :class:`LinearMPC` (``step``, ``solve``, ``reset``, ``settings``,
    ``fallbacks``); its commands equal the C library's to rounding.

    Parameters
    ----------
    mpc : LinearMPC
        The controller whose QP is condensed.

    Attributes
    ----------
    qp : CondensedQP
        The condensed QP.
    H : (N, N) array
        Its full Hessian.
    box, gen : int arrays
        Rows of the simple bounds (of ``z_0..z_N-1``) and the general rows.
    """

    def __init__(self, mpc: LinearMPC) -> None:
        self.mpc = mpc
        self.settings = mpc.settings
        self.qp = qp = CondensedQP(mpc)
        U = qp.P.toarray()
        self.H = U + U.T - np.diag(np.diag(U))
        A = qp.A.toarray()
        self.box, self.gen = box_rows(ca.DM(qp.A).sparsity(), 0)
        if self.box.size and not np.all(A[self.box, np.arange(qp.n)] == 1.0):
            raise CodegenError("condensed LinearMPC QP: expected coefficient 1 in the simple "
                               "bounds' rows, got others")
        self.rows = np.concatenate([self.box, self.gen])
        self.A = np.ascontiguousarray(A[self.gen])
        self._sense = np.zeros(qp.m, dtype=np.intc)
        self._model = daqp.Model()
        self._model.settings = {"iter_limit": mpc.settings.max_iter,
                                "eq_reduction": DAQP_EQ_REDUCTION_OFF}
        flag, _ = self._model.setup(self.H, np.zeros(qp.n), self.A, np.full(qp.m, DAQP_INF),
                                    np.full(qp.m, -DAQP_INF), self._sense)
        if flag < 0:
            raise SolverError(f"DAQP setup: expected a non-negative exit flag, got {flag}")
        self.fallbacks = 0
        self._plan: Array | None = None

    def solve(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0
              ) -> StepResult:
        """One MPC step (as :meth:`LinearMPC.solve`).

        Parameters
        ----------
        x0 : (4,) array
            ``[phi, psi, p, r]`` now (rad, rad/s).
        psi_ref : (N,) array
            Desired heading at steps 1..N, rad.
        u_prev : float
            ``delta_a`` applied over the last step.
        """
        s, qp = self.settings, self.qp
        v = np.concatenate([np.asarray(x0, dtype=float).ravel(),
                            np.asarray(psi_ref, dtype=float).ravel(),
                            np.asarray(u_prev, dtype=float).ravel()])
        t0 = time.perf_counter()
        if v.size == qp.nv and not np.all(np.isfinite(v)):  # as the C: fall back, count it
            return self._fallback(SolveStatus.FAILED, t0, 0)
        self.mpc.qp_vectors(x0, psi_ref, u_prev)  # the controller's own argument checks
        q, l, u = qp.qp_vectors(v)
        self._sense[:] = 0
        flag = self._model.update(f=q, bupper=u[self.rows], blower=l[self.rows],
                                  sense=self._sense)
        if flag < 0:
            return self._fallback(qp_status("daqp", int(flag)), t0, 0)
        z, fval, flag, info = self._model.solve()
        elapsed = time.perf_counter() - t0
        its = int(info.get("iterations", 0))
        status = qp_status("daqp", int(flag))
        if status is SolveStatus.SOLVED and np.all(np.isfinite(z)):
            full = qp.full(v, np.asarray(z, dtype=float))
            plan = full[-s.horizon:].copy()
            self._plan = plan
            return StepResult(u=np.array([plan[0]]), status=status, solve_time=elapsed,
                              iterations=its, cost=float(fval), primal_residual=0.0,
                              dual_residual=0.0, plan=plan[:, None],
                              predicted=full[:-s.horizon].reshape(s.horizon, NX))
        bad = status if status is not SolveStatus.SOLVED else SolveStatus.FAILED
        return self._fallback(bad, t0, its)

    def _fallback(self, status: SolveStatus, t0: float, iterations: int) -> StepResult:
        """The C library's fallback: shift the plan (then the safe command), count it."""
        self.fallbacks += 1
        self._plan, u_arr, kind = shift_plan(self._plan, 0.0)
        u_fb = float(u_arr)
        return StepResult(u=np.array([u_fb]), status=status, fallback=kind,
                          solve_time=time.perf_counter() - t0, iterations=iterations,
                          plan=np.array([[u_fb]]), info={})

    def reset(self) -> None:
        """Forget the stored plan (every QP starts from a cold working set anyway)."""
        self._plan = None


_SOURCE = Template("""/* pf_lmpc.c: the heading MPC step (pf_lmpc.h), the condensed QP on DAQP.
   Generated. */
#include <math.h>
#include <string.h>

#include "api.h"
#include "pf_lmpc.h"
#include "pf_lmpc_maps.h"
#include "utils.h"

#define NZ PF_LMPC_NZ
#define NC PF_LMPC_NC
#define NH PF_LMPC_N
#define IU PF_LMPC_Z_U
#define NMS ${nms}
#define NGEN ${ngen}

${rows}
/* the condensed QP's constant data: H (full, row-major = column-major) and DAQP's general
   rows (row-major) */
${h}
${a}
static double q_[NH];
static double l_[NC];
static double u_[NC];
static double bu_[NC];
static double bl_[NC];
static int sense_[NC];
static double x_[NH];
static double lam_[NC];
static double z_[NZ];
static double plan_[NH];
static casadi_int iw_[${sz_iw}];
static casadi_real w_[${sz_w}];
static DAQPWorkspace daqp_;
static DAQPProblem qp_;
static int daqp_ready_ = 0;
static int plan_start_ = 0;
static int plan_len_ = 0;
static int fallbacks_ = 0;

${finite_all}
/* DAQP's workspace with the constant H and A, set up once as DaqpLinearMPC does */
static int setup_qp(void)
{
    int i;
    memset(q_, 0, sizeof q_);
    memset(sense_, 0, sizeof sense_);
    for (i = 0; i < NC; i++) {
        bu_[i] = DAQP_INF;
        bl_[i] = -DAQP_INF;
    }
    memset(&daqp_, 0, sizeof daqp_);
    memset(&qp_, 0, sizeof qp_);
    qp_.n = NH;
    qp_.m = NC;
    qp_.ms = NMS;
    qp_.H = (double *)h_;
    qp_.f = q_;
    qp_.A = (double *)a_;
    qp_.bupper = bu_;
    qp_.blower = bl_;
    qp_.sense = sense_;
    qp_.break_points = NULL;
    qp_.nh = 0;
    qp_.problem_type = 0;
    allocate_daqp_settings(&daqp_);
    if (daqp_.settings == NULL) {
        return 1;
    }
    daqp_.settings->iter_limit = ${iter_limit};
    daqp_.settings->eq_reduction = DAQP_EQ_REDUCTION_OFF;
    return setup_daqp(&qp_, &daqp_, NULL) < 0 ? 1 : 0;
}

int pf_lmpc_init(void)
{
    if (!daqp_ready_) {
        if (setup_qp() != 0) {
            return 1;
        }
        daqp_ready_ = 1;
    }
    pf_lmpc_reset();
    fallbacks_ = 0;
    return 0;
}

void pf_lmpc_reset(void)
{
    plan_start_ = 0;
    plan_len_ = 0;
}

const double *pf_lmpc_solution(void)
{
    return z_;
}

${fallback}
${qp_status}
int pf_lmpc_step(const double *x, const double *ref, double *u, pf_lmpc_info *info)
{
    const casadi_real *arg[3];
    casadi_real *res[3];
    DAQPResult out;
    int status;
    int i;

    info->iterations = 0;
    info->sqp_iterations = 1;
    if (!finite_all(x, PF_LMPC_NX) || !finite_all(ref, PF_LMPC_NREF) || !daqp_ready_) {
        fallback(u, info, PF_LMPC_STATUS_FAILED);
        return 1;
    }
    arg[0] = x;
    arg[1] = ref;
    res[0] = q_;
    res[1] = l_;
    res[2] = u_;
    pf_lmpc_qpdata(arg, res, iw_, w_, 0);
    for (i = 0; i < NC; i++) {
        bu_[i] = u_[rows_[i]];
        bl_[i] = l_[rows_[i]];
        sense_[i] = 0;
    }
    status = daqp_update_ldp(DAQP_UPDATE_v | DAQP_UPDATE_d | DAQP_UPDATE_sense, &daqp_, &qp_);
    if (status < 0) {
        fallback(u, info, qp_status(status));
        return 0;
    }
    memset(&out, 0, sizeof out);
    out.x = x_;
    out.lam = lam_;
    daqp_solve(&out, &daqp_);
    info->iterations = out.iter;
    status = qp_status(out.exitflag);
    if (status == PF_LMPC_STATUS_SOLVED && finite_all(x_, NH)) {
        arg[0] = x;
        arg[1] = ref;
        arg[2] = x_;
        res[0] = z_;
        pf_lmpc_expand(arg, res, iw_, w_, 0);
        memcpy(plan_, z_ + IU, sizeof plan_);
        plan_start_ = 0;
        plan_len_ = NH;
        u[0] = z_[IU];
        info->status = status;
        info->fallback = PF_LMPC_FALLBACK_NONE;
        info->cost = out.fval;
        info->primal_residual = 0.0;
        info->dual_residual = 0.0;
        info->fallbacks = fallbacks_;
        return 0;
    }
    fallback(u, info, status == PF_LMPC_STATUS_SOLVED ? PF_LMPC_STATUS_FAILED : status);
    return 0;
}
""")


def generate(mpc: LinearMPC, folder: Path, vehicle: str = "") -> GeneratedLibrary:
    """Write the DAQP library of ``mpc`` into ``folder`` (the API of
    :func:`mpc_parafoil.codegen.lmpc.generate`).

    Parameters
    ----------
    mpc : LinearMPC
        The controller; its QP is condensed (:class:`CondensedQP`).
    folder : Path
        Output folder (outside the package).
    vehicle : str
        Vehicle name, for the header's comment.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(folder / "osqp", ignore_errors=True)  # an OSQP library generated here before
    twin = DaqpLinearMPC(mpc)
    qp = twin.qp
    units = daqp_c.embed(folder, NAME, qp.n, qp.m, len(twin.box))
    maps = _maps(qp)[:2]  # qpdata and expand: no warm start
    casadi_sources(maps, folder, f"pf_{NAME}_maps")
    header = re.sub(r"OSQP eps_abs = .*?fixed rho\.", "DAQP (dual active set), exact, from a "
                    "cold working set\n * every step.", _header(qp, vehicle), flags=re.S)
    header = header.replace("OSQP (ADMM) iterations of the step",
                            "DAQP active-set iterations of the step")
    (folder / f"pf_{NAME}.h").write_text(header)
    (folder / f"pf_{NAME}.c").write_text(_SOURCE.substitute(
        finite_all=FINITE_ALL_C, fallback=lmpc_fallback_c(), qp_status=daqp_c.daqp_status_c(NAME),
        nms=len(twin.box), ngen=len(twin.gen),
        rows=c_array("rows_", twin.rows, "int"), h=c_array("h_", twin.H.ravel()),
        a=c_array("a_", twin.A.ravel()), iter_limit=mpc.settings.max_iter,
        sz_iw=max(max(f.sz_iw() for f in maps), 1), sz_w=max(max(f.sz_w() for f in maps), 1)))
    s = mpc.settings
    lib = GeneratedLibrary(name=NAME, folder=folder, nx=NX, nref=s.horizon + 1, nu=1,
                           nz=qp.nz, settings={**settings_dict(s), "qp_solver": "daqp"})
    write_project(lib, [f"pf_{NAME}.c", f"pf_{NAME}_maps.c", *units], [".", "daqp/include"])
    lib.write_manifest()
    return lib


def twin_steps(mpc: LinearMPC, rows: Array) -> tuple[Array, Array, Array]:
    """A fresh :class:`DaqpLinearMPC` of ``mpc`` on ``rows``: commands, step times (s) and
    DAQP iterations, as :func:`mpc_parafoil.codegen.lmpc.python_steps`."""
    return python_steps(DaqpLinearMPC(mpc), rows)  # type: ignore[arg-type]


def check(lib: GeneratedLibrary, mpc: LinearMPC, n: int = 200, seed: int = 0,
          repeats: int = 10, valgrind: bool = True) -> dict[str, Any]:
    """:func:`mpc_parafoil.codegen.lmpc.check` for the DAQP library: the same seeded rows
    (:func:`~mpc_parafoil.codegen.lmpc.sample_rows`) through the C, its twin
    :class:`DaqpLinearMPC` and :class:`LinearMPC`.

    Parameters
    ----------
    lib : GeneratedLibrary
        The built library of ``mpc`` (:func:`generate`).
    mpc : LinearMPC
        The controller it was generated from (reset here).
    n, seed : int
        Number of rows and their seed.
    repeats : int
        Timing runs of the sequence.
    valgrind : bool
        Also run valgrind memcheck on the test driver.

    Returns
    -------
    dict
        The keys of :func:`mpc_parafoil.codegen.lmpc.check` (``max_abs_diff`` against the
        DAQP twin, ``iterations_match`` of DAQP's iterations).
    """
    rows = sample_rows(mpc, n, seed)
    u_twin, t_twin, its = twin_steps(mpc, rows)
    out, report = measure_c(lib, rows, repeats, valgrind)
    mpc.reset()
    u_py, t_py, _ = python_steps(mpc, rows)
    return {
        "controller": NAME, "qp_solver": "daqp", "steps": n, "seed": seed,
        "max_abs_diff": float(np.max(np.abs(out[:, 0] - u_twin))),
        "max_abs_diff_controller": float(np.max(np.abs(out[:, 0] - u_py))),
        "iterations_match": float(np.mean(out[:, 3] == its)),
        "c_iterations_mean": float(np.mean(out[:, 3])),
        **report,
        "python_step_us_median": float(np.median(t_py) * 1e6),
        "python_twin_step_us_median": float(np.median(t_twin) * 1e6),
    }
