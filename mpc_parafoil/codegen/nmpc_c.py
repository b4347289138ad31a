"""C text of the NMPC library: the API header ``pf_nmpc.h`` and the step ``pf_nmpc.c``.

Used by :func:`mpc_parafoil.codegen.nmpc.generate`; the numbers come from the controller, the
step mirrors :meth:`NonlinearMPC.solve` with ``solver="rti"`` (see that module).
"""

from __future__ import annotations

import textwrap
from string import Template
from typing import Any

import numpy as np

from mpc_parafoil.codegen.common import c_api_block
from mpc_parafoil.control.nmpc import NU, NX, NonlinearMPC
from mpc_parafoil.control.nmpc_settings import INTEGRATORS

__all__ = ["ACCEPT_C", "SOURCE", "SUPPORT_C", "c_array", "header", "integrator_defines",
           "integrator_text", "state_c"]

NAME = "nmpc"

def state_c(funcs: list[Any], work_in: tuple[str, int] | None = None) -> str:
    """C of the step's state shared by the OSQP and the DAQP step: the plan, the fallback
    counters and CasADi's work arrays sized for ``funcs`` (the generated Functions).

    ``work_in = (buffer, length)`` puts CasADi's real work array into that buffer (of that
    many doubles) when it is large enough: one that is not in use while a generated Function
    runs."""
    def most(attr: str) -> int:
        return max(max(getattr(f, attr)() for f in funcs), 1)

    if work_in is not None and most("sz_w") <= work_in[1]:
        work = (f"/* CasADi's work ({most('sz_w')} doubles) in {work_in[0]}, unused while a "
                f"generated Function runs */\nstatic casadi_real *const work_ = {work_in[0]};\n")
    else:
        work = f"static casadi_real work_[{most('sz_w')}];\n"
    return (f"static double plan_[NH * PF_NMPC_NU];\n"
            f"static const casadi_real *arg_[{most('sz_arg')}];\n"
            f"static casadi_real *res_[{most('sz_res')}];\n"
            f"static casadi_int iw_[{most('sz_iw')}];\n"
            f"{work}"
            "static int have_w_ = 0;\nstatic int boost_left_ = 0;\nstatic int plan_start_ = 0;\n"
            "static int plan_len_ = 0;\n"
            "static int fallbacks_ = 0;\n")


SUPPORT_C = """static void fallback(double *u, pf_nmpc_info *info, int status)
{
    fallbacks_++;
    have_w_ = 0;
    if (plan_len_ > 1) {
        plan_start_++;
        plan_len_--;
        u[0] = plan_[PF_NMPC_NU * plan_start_];
        u[1] = plan_[PF_NMPC_NU * plan_start_ + 1];
        info->fallback = PF_NMPC_FALLBACK_SHIFTED_PLAN;
    } else {
        plan_len_ = 0;
        u[0] = PF_NMPC_DESIGN_BRAKE;
        u[1] = 0.0;
        info->fallback = PF_NMPC_FALLBACK_SAFE_COMMAND;
    }
    info->status = status;
    info->cost = NAN;
    info->primal_residual = NAN;
    info->dual_residual = NAN;
    info->fallbacks = fallbacks_;
}

/* the initial guess: the rollout of the (clipped) last input, or the shifted solution (shifted
   in grad_, which the linearization overwrites next) */
static void initial_guess(void)
{
    arg_[0] = p_;
    res_[0] = w_;
    if (!have_w_) {
        pf_nmpc_cold(arg_, res_, iw_, work_, 0);
        return;
    }
    arg_[0] = w_;
    arg_[1] = p_;
    res_[0] = grad_;
    pf_nmpc_shift(arg_, res_, iw_, work_, 0);
    memcpy(w_, grad_, sizeof w_);
}


/* start a step: the info counters, the input check (fallback when non-finite), the parameters
   [x, ref] and the initial guess; *n_it is the number of SQP iterations of the step (real-time
   iteration: one; at most COLD_SQP, fewer when converged, from a cold start and on the
   COLD_STEPS - 1 steps after it). Returns 0 when the input was rejected. */
static int begin_step(const double *x, const double *ref, double *u, pf_nmpc_info *info,
                      int *n_it)
{
    info->iterations = 0;
    info->sqp_iterations = 0;
    if (!finite_all(x, PF_NMPC_NX) || !finite_all(ref, PF_NMPC_NREF)) {
        fallback(u, info, PF_NMPC_STATUS_FAILED);
        return 0;
    }
    memcpy(p_, x, PF_NMPC_NX * sizeof(double));
    memcpy(p_ + PF_NMPC_NX, ref, PF_NMPC_NREF * sizeof(double));
    if (!have_w_) {
        boost_left_ = COLD_STEPS - 1;
        *n_it = COLD_SQP;
    } else if (boost_left_ > 0) {
        boost_left_--;
        *n_it = COLD_SQP;
    } else {
        *n_it = 1;
    }
    initial_guess();
    return 1;
}
"""
"""C of the fallback and the initial guess, shared by the OSQP and the DAQP step."""

ACCEPT_C = """        arg_[0] = w_;
        arg_[1] = p_;
        res_[0] = g_;
        pf_nmpc_defects(arg_, res_, iw_, work_, 0);
        prim = 0.0;
        for (i = 0; i < NG; i++) {
            prim = fmax(prim, fabs(g_[i]));
        }
        if (!isfinite(prim) || !finite_all(g_, NG)) {
            fallback(u, info, PF_NMPC_STATUS_FAILED);
            return 0;
        }
        if (step <= STEP_TOL || (prim <= KKT_TOL && dual <= KKT_TOL)) {
            status = PF_NMPC_STATUS_SOLVED;
            break;
        }
    }
    if (status != PF_NMPC_STATUS_SOLVED) {
        status = PF_NMPC_STATUS_SOLVED_INACCURATE;
    }
    have_w_ = 1;
    memcpy(plan_, w_ + IU, sizeof plan_);
    plan_start_ = 0;
    plan_len_ = NH;
    u[0] = w_[IU];
    u[1] = w_[IU + 1];
    info->status = status;
    info->fallback = PF_NMPC_FALLBACK_NONE;
    info->cost = f_[0];
    info->primal_residual = prim;
    info->dual_residual = dual;
    info->fallbacks = fallbacks_;
    return 0;
}
"""
"""C of the end of an SQP iteration and of the step (defects, convergence, acceptance), shared
by the OSQP and the DAQP step."""


def c_array(name: str, values: Any, ctype: str = "double") -> str:
    """A ``static const`` C array definition of ``values`` (infinities as ``INFINITY``).

    Parameters
    ----------
    name : str
        C identifier.
    values : iterable of float or int
        The entries.
    ctype : str
        ``"double"`` or an integer type.
    """
    vals = list(values)
    if ctype == "double":
        text = ", ".join("INFINITY" if v == np.inf else "-INFINITY" if v == -np.inf
                         else repr(float(v)) for v in vals)
    else:
        text = ", ".join(str(int(v)) for v in vals)
    return f"static const {ctype} {name}[{max(len(vals), 1)}] = {{{text or '0'}}};"


_REF_TEXT = {
    "ref_positions": "reference positions at steps 1..N, NEU, m: (north, east, up) of step 1,\n"
                     " *             then of step 2, ...",
    "ref_headings": "reference headings (or courses, per the settings) at steps 1..N, rad",
    "ref_tracks": "path tracks at steps 1..N, rad (axes of the along/cross-track errors)",
    "wind": "wind over the horizon, NEU, m/s",
    "u_prev": "[delta_s, delta_a] applied over the last step",
    "ds_ref": "centre of the delta_s weight (normalized symmetric brake)",
}


def integrator_defines(mpc: NonlinearMPC) -> dict[str, Any]:
    """The header's ``#define``s of the shooting interval: ``INTEGRATOR`` (the settings'
    name, a C string), ``SUBSTEPS`` (RK4 sub-steps per interval, 0 with collocation),
    ``COLLOCATION_STAGES``, ``COLLOCATION_STEPS`` and ``NEWTON_ITERATIONS`` (0 with RK4)."""
    s = mpc.settings
    rk4 = s.integrator == "rk4"
    return {"INTEGRATOR": f'"{s.integrator}"', "SUBSTEPS": mpc.substeps,
            "COLLOCATION_STAGES": 0 if rk4 else INTEGRATORS[s.integrator],
            "COLLOCATION_STEPS": 0 if rk4 else s.integrator_steps,
            "NEWTON_ITERATIONS": 0 if rk4 else s.newton_iterations}


def integrator_text(mpc: NonlinearMPC) -> str:
    """The shooting interval in words, for the header's comment."""
    s = mpc.settings
    if s.integrator == "rk4":
        return (f"RK4 (integrator = \"rk4\"),\n * {mpc.substeps} sub-steps per interval, "
                f"exact sensitivities")
    steps = "1 step" if s.integrator_steps == 1 else f"{s.integrator_steps} steps"
    return (f"Radau IIA collocation (integrator = \"{s.integrator}\"),\n * "
            f"{INTEGRATORS[s.integrator]} stages, {steps} per interval, {s.newton_iterations} "
            f"Newton iterations from the explicit\n * predictor, sensitivities by the implicit "
            f"function theorem")


def header(mpc: NonlinearMPC, vehicle: str, layout: dict[str, tuple[int, int]]) -> str:
    """The API header ``pf_nmpc.h`` of ``mpc`` (layouts, sizes, codes, prototypes).

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller.
    vehicle : str
        Vehicle name, for the comment.
    layout : dict
        Start and length of each block of ``ref``.
    """
    s = mpc.settings
    N = s.horizon
    defines: dict[str, Any] = {
        "NX": NX, "NREF": mpc.np_ - NX, "NU": NU, "N": N, "NZ": mpc.nw, "NW": mpc.nw,
        "NC": mpc.problem.jacobian_sparsity.shape[0],
        **{f"REF_{k.upper()}": v[0] for k, v in layout.items()},
        "Z_X": 0, "Z_U": NX * (N + 1), "Z_S": NX * (N + 1) + NU * N,
        **integrator_defines(mpc),
    }
    lines = "\n".join(f"#define PF_NMPC_{k} {v}" for k, v in defines.items())
    floats = {"DT": s.dt, "DS_MIN": s.ds_min, "DS_MAX": s.ds_max, "DA_MAX": s.da_max,
              "DESIGN_BRAKE": s.design_brake, "QP_EPS": s.qp_eps}
    flines = "\n".join(f"#define PF_NMPC_{k} {v!r}" for k, v in floats.items())
    names = ", ".join(mpc.model.state_names)
    if s.qp_solver == "daqp":
        qp_text = ("condensed onto the 2N inputs and 2N slacks (states eliminated through\n"
                   f" * the exact interval Jacobians), DAQP (dual active set), iter_limit = "
                   f"{s.qp_max_iter}, from the last\n * working set shifted by one interval.")
        iterations = "DAQP active-set iterations, summed over the SQP iterations"
    else:
        qp_text = (f"sparse, OSQP embedded (matrix updates), eps = {s.qp_eps!r},\n"
                   f" * max_iter = {s.qp_max_iter}, adaptive rho, no polishing.")
        iterations = "OSQP (ADMM) iterations, summed over the SQP iterations"
    weights = "\n * ".join(textwrap.wrap("weights " + ", ".join(
        f"{k} = {getattr(s, k)!r}" for k in (
            "q_along", "q_cross", "q_alt", "q_heading", "r_ds", "r_da", "r_rate_ds", "r_rate_da",
            "terminal_weight", "slack_l1", "slack_l2") if hasattr(s, k)) + ";", 92))
    ref_lines = "\n".join(
        f" *         ref[{a} .. {a + n - 1}]  {_REF_TEXT[k]}" if n > 1 else
        f" *         ref[{a}]  {_REF_TEXT[k]}" for k, (a, n) in layout.items())
    return f"""/*
 * pf_nmpc: the nonlinear MPC of mpc_parafoil (mpc_parafoil.control.nmpc, real-time iteration)
 * for vehicle {vehicle}, as a C99 library that needs only libc and libm and allocates no memory.
 * Generated by `mpc-parafoil codegen nmpc`; regenerate, do not edit.
 *
 * Horizon N = {N} intervals of dt = {s.dt!r} s; {integrator_text(mpc)};
 * {weights}
 * limits delta_s in [{s.ds_min!r}, {s.ds_max!r}], |delta_a| <= {s.da_max!r}, rates
 * {s.rate_ds!r}, {s.rate_da!r} 1/s, |phi| <= {s.phi_max:.6g} rad (soft), airspeed >= {s.v_min!r}
 * m/s (soft). QP: {qp_text}
 *
 * Vector layouts (all double):
 *   x   [PF_NMPC_NX = {NX}]  the model's state now: {names}
 *         position NEU (m), Euler angles roll, pitch, yaw (rad), body velocity (m/s),
 *         body rates (rad/s)
 *   ref [PF_NMPC_NREF = {mpc.np_ - NX}]
{ref_lines}
 *   u   [PF_NMPC_NU = 2]  [delta_s, delta_a] for the next dt (normalized brakes)
 *   solution [PF_NMPC_NZ = {mpc.nw}]  w = [x_0 .. x_N (12 each, as x), u_0 .. u_N-1 (2 each),
 *         s_phi (N), s_V (N)]
 */
#ifndef PF_NMPC_H
#define PF_NMPC_H

#ifdef __cplusplus
extern "C" {{
#endif

{lines}
{flines}

{c_api_block(NAME, iterations)}
#ifdef __cplusplus
}}
#endif

#endif /* PF_NMPC_H */
"""


SOURCE = Template("""/* pf_nmpc.c: the NMPC real-time iteration (pf_nmpc.h). Generated. */
#include <math.h>
#include <string.h>

#include "osqp.h"
#include "pf_nmpc.h"
#include "pf_nmpc_funcs.h"
#include "${prefix}workspace.h"

#define NW PF_NMPC_NW
#define NP (PF_NMPC_NX + PF_NMPC_NREF)
#define NH PF_NMPC_N
#define NG ${ng}
#define NCON ${nc}
#define NA (NG + NCON)
#define NNZP ${nnzp}
#define NNZA ${nnza}
#define IU PF_NMPC_Z_U
#define IS PF_NMPC_Z_S
#define STEP_TOL ${step_tol}
#define KKT_TOL ${kkt_tol}
#define COLD_SQP ${cold_iterations}
#define COLD_STEPS ${cold_steps}

${cl}
${cu}
${a_colind}
${a_row}

static double w_[NW];
static double p_[NP];
static double f_[1];
static double grad_[NW];
static double g_[NG];
static double c_[NCON];
static double px_[NNZP];
static double ax_[NNZA];
static OSQPFloat l_[NA];
static OSQPFloat u_[NA];
${state}
${finite_all}
int pf_nmpc_init(void)
{
    pf_nmpc_reset();
    fallbacks_ = 0;
    return 0;
}

void pf_nmpc_reset(void)
{
    static const OSQPFloat zx[NW];
    static const OSQPFloat zy[NA];
    have_w_ = 0;
    plan_start_ = 0;
    plan_len_ = 0;
    osqp_warm_start(&${prefix}solver, zx, zy);
}

const double *pf_nmpc_solution(void)
{
    return w_;
}

${support}int pf_nmpc_step(const double *x, const double *ref, double *u, pf_nmpc_info *info)
{
    OSQPSolver *solver = &${prefix}solver;
    const OSQPFloat *d;
    const OSQPFloat *y;
    double dual = 0.0;
    double prim = 0.0;
    double step = 0.0;
    int status = PF_NMPC_STATUS_MAX_ITER;
    int n_it;
    int it;
    int i;
    int j;

    if (!begin_step(x, ref, u, info, &n_it)) {
        return 1;
    }
    for (it = 1; it <= n_it; it++) {
        info->sqp_iterations = it;
        arg_[0] = w_;
        arg_[1] = p_;
        res_[0] = f_;
        res_[1] = grad_;
        res_[2] = g_;
        res_[3] = c_;
        res_[4] = px_;
        res_[5] = ax_;
        pf_nmpc_linearize(arg_, res_, iw_, work_, 0);
        if (!isfinite(f_[0]) || !finite_all(grad_, NW) || !finite_all(g_, NG)
            || !finite_all(px_, NNZP) || !finite_all(ax_, NNZA)) {
            fallback(u, info, PF_NMPC_STATUS_FAILED);
            return 0;
        }
        for (i = 0; i < NG; i++) {
            l_[i] = -g_[i];
            u_[i] = -g_[i];
        }
        for (i = 0; i < NCON; i++) {
            double lo = cl_[i] - c_[i];
            double hi = cu_[i] - c_[i];
            l_[NG + i] = lo < -OSQP_INFTY ? -OSQP_INFTY : lo;
            u_[NG + i] = hi > OSQP_INFTY ? OSQP_INFTY : hi;
        }
        osqp_update_data_vec(solver, grad_, l_, u_);
        osqp_update_data_mat(solver, px_, OSQP_NULL, NNZP, ax_, OSQP_NULL, NNZA);
        osqp_solve(solver);
        info->iterations += (int)solver->info->iter;
        d = solver->solution->x;
        y = solver->solution->y;
        if ((solver->info->status_val != OSQP_SOLVED
             && solver->info->status_val != OSQP_SOLVED_INACCURATE) || !finite_all(d, NW)) {
            switch (solver->info->status_val) {
            case OSQP_MAX_ITER_REACHED: status = PF_NMPC_STATUS_MAX_ITER; break;
            case OSQP_TIME_LIMIT_REACHED: status = PF_NMPC_STATUS_TIME_LIMIT; break;
            case OSQP_PRIMAL_INFEASIBLE:
            case OSQP_PRIMAL_INFEASIBLE_INACCURATE:
            case OSQP_DUAL_INFEASIBLE:
            case OSQP_DUAL_INFEASIBLE_INACCURATE: status = PF_NMPC_STATUS_INFEASIBLE; break;
            default: status = PF_NMPC_STATUS_FAILED; break;
            }
            fallback(u, info, status);
            return 0;
        }
        /* stationarity |grad + A' y|_inf at the linearization point */
        dual = 0.0;
        for (j = 0; j < NW; j++) {
            double r = grad_[j];
            for (i = a_colind_[j]; i < a_colind_[j + 1]; i++) {
                r += ax_[i] * y[a_row_[i]];
            }
            dual = fmax(dual, fabs(r));
        }
        step = 0.0;
        for (i = 0; i < NW; i++) {
            w_[i] += d[i];
            step = fmax(step, fabs(d[i]));
        }
${accept}""")
