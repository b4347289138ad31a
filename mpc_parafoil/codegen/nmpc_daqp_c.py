"""C text of the NMPC library on the condensed QP: the step ``pf_nmpc.c`` and DAQP's static arena.

Used by :func:`mpc_parafoil.codegen.nmpc.generate` when the controller's ``qp_solver`` is
``"daqp"`` (the default). The step mirrors :meth:`NonlinearMPC.solve` with ``solver="rti"`` and
:class:`~mpc_parafoil.control.nmpc_qp.CondensedQP`: the linearization and the condensing
(:mod:`~mpc_parafoil.codegen.nmpc_condense_c`, interval by interval, without the stored ``T``)
give the dense QP in the inputs and slacks, one DAQP workspace set up at init is updated with
it and solved from the previous solve's working set shifted by one interval, and the step is
expanded through the forward recursion ``dX = T z + t``.

Static RAM is shared between the step's phases: ``P_c`` is written into DAQP's own ``M``
buffer (DAQP reads ``H`` only while it factorizes it, before it forms ``M`` from ``A``; a
solve with proximal terms, which would read ``H`` again, is refused), CasADi's work array is
DAQP's ``A`` (unused while a generated Function runs), and the dual residual is formed from
the stage data instead of ``P_c`` and ``A_c``.

DAQP allocates its workspace with ``malloc`` and ``calloc`` while it is set up (in
``pf_nmpc_init``) and never after. Its translation units are compiled through wrappers that
include ``pf_nmpc_daqp_alloc.h`` first, which maps those calls onto a static arena sized here
from DAQP's allocation sizes: the library then has no heap calls at all (``nm -u``), and the
arena is part of ``static_ram_bytes``.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from string import Template

from mpc_parafoil.codegen.daqp_sources import DAQP_C_FILES, daqp_sources
from mpc_parafoil.control.base import QP_STATUS

__all__ = ["ALLOC_HEADER", "ALLOC_SOURCE", "SOURCE", "alloc_files", "arena_bytes",
           "daqp_status_c", "embed", "wrapper"]

ALIGN = 16


def arena_bytes(n: int, m: int, ms: int) -> int:
    """Bytes of DAQP's workspace for ``n`` variables, ``m`` constraints (``ms`` simple bounds),
    no soft constraints: the allocations of ``allocate_daqp_workspace``,
    ``allocate_daqp_ldp`` (with ``R^-1`` and ``v``) and the settings (512 bytes: more than
    ``sizeof(DAQPSettings)``), each rounded up to :data:`ALIGN`, plus a 64th and 1 KiB of
    margin, in whole 256-byte blocks. The list is that of the vendored DAQP
    (:mod:`~mpc_parafoil.codegen.daqp_sources`; measured with ``pf_nmpc_daqp_arena_used``:
    128,336 bytes used of 128,704 counted at ``N = 20``); a version that allocates more makes
    ``pf_nmpc_init`` fail (its allocation returns ``NULL``), not overrun the arena.

    Parameters
    ----------
    n, m, ms : int
        Variables, constraints (bounds included) and simple bounds.
    """
    d, i = 8, 4
    sizes = [(n + 1) * d] * 5 + [(n + 1) * i, (n + 1) * (n + 2) // 2 * d, n * d, n * d, n * i]
    sizes += [m * d, n * (m - ms) * d, max(m - ms, 1) * d, m * d, m * d, m * i,
              (n + 1) * n // 2 * d, n * d, 512]
    total = sum((s + ALIGN - 1) // ALIGN * ALIGN for s in sizes)
    return (total + total // 64 + 1024 + 255) // 256 * 256


ALLOC_HEADER = """/* pf_nmpc_daqp_alloc.h: DAQP's heap calls mapped onto a static arena. Generated.
   Included first by the wrappers of DAQP's sources (daqp/pf_daqp_*.c) only. */
#ifndef PF_NMPC_DAQP_ALLOC_H
#define PF_NMPC_DAQP_ALLOC_H

#include <stddef.h>
#include <stdlib.h>

void *pf_nmpc_daqp_malloc(size_t size);
void *pf_nmpc_daqp_calloc(size_t count, size_t size);
void pf_nmpc_daqp_free(void *ptr);

#define malloc(size) pf_nmpc_daqp_malloc(size)
#define calloc(count, size) pf_nmpc_daqp_calloc(count, size)
#define free(ptr) pf_nmpc_daqp_free(ptr)

#endif /* PF_NMPC_DAQP_ALLOC_H */
"""

ALLOC_SOURCE = Template("""/* pf_nmpc_daqp_alloc.c: the static arena of DAQP's workspace. Generated.
   DAQP allocates only while pf_nmpc_init sets its workspace up; nothing is ever released
   (the workspace lives as long as the program), so free does nothing. */
#include <string.h>

#include "pf_nmpc_daqp_alloc.h"

#define ARENA_BYTES ${bytes}
#define ALIGN ${align}

static double arena_[ARENA_BYTES / sizeof(double)];
static size_t used_ = 0;

void *pf_nmpc_daqp_malloc(size_t size)
{
    size_t take = (size + ALIGN - 1) / ALIGN * ALIGN;
    void *ptr;
    if (take == 0 || take > ARENA_BYTES - used_) {
        return NULL;
    }
    ptr = (char *)arena_ + used_;
    used_ += take;
    return ptr;
}

void *pf_nmpc_daqp_calloc(size_t count, size_t size)
{
    void *ptr;
    if (size != 0 && count > (size_t)-1 / size) {
        return NULL;
    }
    ptr = pf_nmpc_daqp_malloc(count * size);
    if (ptr != NULL) {
        memset(ptr, 0, count * size);
    }
    return ptr;
}

void pf_nmpc_daqp_free(void *ptr)
{
    (void)ptr;
}

size_t pf_nmpc_daqp_arena_used(void)
{
    return used_;
}
""")


def wrapper(name: str, library: str = "nmpc") -> str:
    """The wrapper translation unit of DAQP's ``src/<name>`` for library ``pf_<library>``."""
    return (f"/* DAQP's {name} with its heap calls on the static arena. Generated. */\n"
            f"#include \"pf_{library}_daqp_alloc.h\"\n#include \"src/{name}\"\n")


def alloc_files(library: str, n: int, m: int, ms: int) -> dict[str, str]:
    """``pf_<library>_daqp_alloc.h`` and ``.c``: :data:`ALLOC_HEADER` and :data:`ALLOC_SOURCE`
    (written for ``pf_nmpc``) for library ``pf_<library>``, the arena sized by
    :func:`arena_bytes` for ``n`` variables, ``m`` constraints and ``ms`` simple bounds."""
    def named(text: str) -> str:
        return text.replace("pf_nmpc", f"pf_{library}").replace("PF_NMPC", f"PF_{library.upper()}")

    return {f"pf_{library}_daqp_alloc.h": named(ALLOC_HEADER),
            f"pf_{library}_daqp_alloc.c": named(ALLOC_SOURCE.substitute(
                bytes=arena_bytes(n, m, ms), align=ALIGN))}


def embed(folder: Path, library: str, n: int, m: int, ms: int) -> list[str]:
    """Copy DAQP's sources (:func:`~mpc_parafoil.codegen.daqp_sources.daqp_sources`, with its
    licence) to ``folder/daqp`` and write the wrappers and the arena of ``pf_<library>``;
    returns the translation units to compile (the arena's first)."""
    src = daqp_sources()
    daqp_dir = folder / "daqp"
    if daqp_dir.exists():
        shutil.rmtree(daqp_dir)
    for sub in ("src", "include"):
        shutil.copytree(src / sub, daqp_dir / sub,
                        ignore=shutil.ignore_patterns("CMakeLists.txt", "*.txt"))
    if (src / "LICENSE").is_file():
        shutil.copyfile(src / "LICENSE", daqp_dir / "LICENSE")
    units = []
    for name, text in alloc_files(library, n, m, ms).items():
        (folder / name).write_text(text)
        if name.endswith(".c"):
            units.append(name)
    for name in DAQP_C_FILES:
        wrap = f"daqp/pf_daqp_{name}"
        (folder / wrap).write_text(wrapper(name, library))
        units.append(wrap)
    return units


def daqp_status_c(name: str) -> str:
    """C of ``qp_status``: DAQP's exit flag to the ``PF_<NAME>_STATUS_*`` code of the library,
    from the one map of :data:`~mpc_parafoil.control.base.QP_STATUS` (flags in its order; a
    flag not in it is ``FAILED``), so the generated step and the Python twins agree.

    Parameters
    ----------
    name : str
        The library's name (``lmpc``, ``nmpc``).
    """
    flags = [(f, st) for (backend, f), st in QP_STATUS.items() if backend == "daqp"]
    code = f"PF_{name.upper()}_STATUS_"
    lines = []
    for k, (flag, st) in enumerate(flags):
        same_next = k + 1 < len(flags) and flags[k + 1][1] is st
        lines.append(f"    case {flag}:" + ("" if same_next
                                              else f" return {code}{st.value.upper()};"))
    return ("static int qp_status(int exitflag)\n{\n    switch (exitflag) {\n"
            + "\n".join(lines) + f"\n    default: return {code}FAILED;\n    }}\n}}\n")


SOURCE = Template("""/* pf_nmpc.c: the NMPC RTI step, condensed QP on DAQP. Generated. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "api.h"
#include "pf_nmpc.h"
#include "pf_nmpc_funcs.h"
#include "utils.h"

#define NW PF_NMPC_NW
#define NP (PF_NMPC_NX + PF_NMPC_NREF)
#define NH PF_NMPC_N
#define NG ${ng}
#define NCON ${nc}
#define NZC ${nzc}
#define NGEN ${ngen}
#define NMS ${nms}
#define NUN (PF_NMPC_NU * NH)
#define NNZP ${nnzp}
#define NNZJ ${nnzj}
#define IU PF_NMPC_Z_U
#define IWIND ${iwind}
#define STEP_TOL ${step_tol}
#define KKT_TOL ${kkt_tol}
#define COLD_SQP ${cold_iterations}
#define COLD_STEPS ${cold_steps}
#define PC_IN_M ${pc_in_m}
#define QP_ITER_LIMIT ${iter_limit}

${rows}
${gen_of}
${box_nz}
${p_colind}
${p_row}
${jc_colind}
${jc_row}
${c_lo}
${c_hi}
/* the DAQP row (same order) whose working-set mark each row takes when the set is shifted by
   one interval: the same constraint one stage later, the last stage its own */
${shift}

static double w_[NW];
static double p_[NP];
/* the linearization: f, grad, g, c and the nonzeros of P and J_c (the rest in condense.c) */
static double f_[1];
static double grad_[NW];
static double g_[NG];
static double c_[NCON];
static double px_[NNZP];
static double jc_[NNZJ > 0 ? NNZJ : 1];
/* DAQP's problem: H = P_c, f = q_c, A (the general rows of A_c) row-major, the simple bounds
   first */
${pc_decl}
static double qc_[NZC];
static double a_[NGEN * NZC > 0 ? NGEN * NZC : 1];
static double bu_[NCON];
static double bl_[NCON];
static int sense_[NCON];
static double z_[NZC];
static double lam_[NCON];
static double d_[NW];
static double pd_[NW];
static double yc_[NCON];
static DAQPWorkspace daqp_;
static DAQPProblem qp_;
static int daqp_ready_ = 0;
${state}
${finite_all}
${condense}
/* DAQP's workspace, set up once on placeholder data (H = I, zero rows, no bounds) as
   mpc_parafoil.control.nmpc_qp.CondensedQP does; every step updates it in place */
static int setup_qp(void)
{
    double *h = PC_IN_M ? a_ : pc_;  /* the placeholder H = I (in a_ until M exists) */
    int i;
    memset(a_, 0, sizeof a_);
    memset(h, 0, sizeof(double) * NZC * NZC);
    for (i = 0; i < NZC; i++) {
        h[i * NZC + i] = 1.0;
    }
    memset(qc_, 0, sizeof qc_);
    memset(sense_, 0, sizeof sense_);
    for (i = 0; i < NCON; i++) {
        bu_[i] = DAQP_INF;
        bl_[i] = -DAQP_INF;
    }
    memset(&daqp_, 0, sizeof daqp_);
    memset(&qp_, 0, sizeof qp_);
    qp_.n = NZC;
    qp_.m = NCON;
    qp_.ms = NMS;
    qp_.H = h;
    qp_.f = qc_;
    qp_.A = a_;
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
    daqp_.settings->iter_limit = QP_ITER_LIMIT;
    daqp_.settings->eq_reduction = DAQP_EQ_REDUCTION_OFF;
    if (setup_daqp(&qp_, &daqp_, NULL) < 0) {
        return 1;
    }
#if PC_IN_M
    pc_ = daqp_.M;
    qp_.H = pc_;
#endif
    return 0;
}

int pf_nmpc_init(void)
{
    if (!daqp_ready_) {
        if (setup_qp() != 0) {
            return 1;
        }
        daqp_ready_ = 1;
    }
    pf_nmpc_reset();
    fallbacks_ = 0;
    return 0;
}

void pf_nmpc_reset(void)
{
    have_w_ = 0;
    plan_start_ = 0;
    plan_len_ = 0;
}

const double *pf_nmpc_solution(void)
{
    return w_;
}

${support}
${qp_status}
/* DAQP's starting working set before a step (CondensedQP.warm_start): none after a cold
   start, else the last solve's shifted by one interval */
static void warm_start(void)
{
    int last[NCON];
    int i;
    if (!have_w_) {
        memset(sense_, 0, sizeof sense_);
        return;
    }
    memcpy(last, sense_, sizeof last);
    for (i = 0; i < NCON; i++) {
        sense_[i] = last[shift_[i]];
    }
}

/* the condensed QP (DAQP's data filled by condense): update DAQP, solve from the working set
   in sense_, expand the step into d_ and the multipliers into yc_, and keep the solve's
   working set (a nonzero multiplier: active at the bound of its sign) in sense_ for the next;
   returns PF_NMPC_STATUS_SOLVED or why not */
static int solve_qp(int *iterations)
{
    DAQPResult res;
    int flag;
    int i;
    flag = daqp_update_ldp(DAQP_UPDATE_Rinv | DAQP_UPDATE_M | DAQP_UPDATE_v | DAQP_UPDATE_d
                           | DAQP_UPDATE_sense, &daqp_, &qp_);
    memset(sense_, 0, sizeof sense_);
    if (flag < 0) {
        return qp_status(flag);
    }
    if (PC_IN_M && daqp_.n_prox > 0) {  /* a proximal solve would read P_c, now M */
        return PF_NMPC_STATUS_FAILED;
    }
    memset(&res, 0, sizeof res);
    res.x = z_;
    res.lam = lam_;
    daqp_solve(&res, &daqp_);
    *iterations = res.iter;
    if (qp_status(res.exitflag) != PF_NMPC_STATUS_SOLVED || !finite_all(z_, NZC)) {
        return res.exitflag == 1 ? PF_NMPC_STATUS_FAILED : qp_status(res.exitflag);
    }
    for (i = 0; i < NCON; i++) {
        yc_[rows_[i]] = lam_[i];
        sense_[i] = lam_[i] > 0.0 ? DAQP_ACTIVE : lam_[i] < 0.0 ? DAQP_ACTIVE | DAQP_LOWER : 0;
    }
    forward(z_, d_);
    memcpy(d_ + NG, z_, sizeof z_);
    return PF_NMPC_STATUS_SOLVED;
}

/* the NLP's stationarity residual with the QP's multipliers (CondensedQP's dual residual:
   P d on the state rows, P d - r on z's). The condensed QP's own stationarity residual
   r = P_c z + q_c + A_c^T y is T_z^T v_x + v_z with v = P d + grad + J_c^T y (d = [T z + t; z]),
   which needs neither P_c nor A_c: v in grad_ and r in qc_, both free after the solve */
static double dual_residual(void)
{
    double dual = 0.0;
    int i;
    int j;
    int k;
    sym_times(d_, pd_);
    for (j = 0; j < NW; j++) {
        double v = grad_[j] + pd_[j];
        for (k = jc_colind_[j]; k < jc_colind_[j + 1]; k++) {
            v += jc_[k] * yc_[jc_row_[k]];
        }
        grad_[j] = v;
    }
    adjoint(grad_, 0, qc_);
    for (j = 0; j < NZC; j++) {
        pd_[NG + j] -= j < NUN ? qc_[j] : grad_[NG + j];
    }
    for (i = 0; i < NW; i++) {
        dual = fmax(dual, fabs(pd_[i]));
    }
    return dual;
}

int pf_nmpc_step(const double *x, const double *ref, double *u, pf_nmpc_info *info)
{
    double dual = 0.0;
    double prim = 0.0;
    double step = 0.0;
    int status = PF_NMPC_STATUS_MAX_ITER;
    int n_it;
    int it;
    int i;

    if (!begin_step(x, ref, u, info, &n_it)) {
        return 1;
    }
    if (!daqp_ready_) {  /* stepped before pf_nmpc_init */
        fallback(u, info, PF_NMPC_STATUS_FAILED);
        return 1;
    }
    warm_start();
    for (it = 1; it <= n_it; it++) {
        int qp_its = 0;
        int qp;
        info->sqp_iterations = it;
        if (!linearize()) {
            fallback(u, info, PF_NMPC_STATUS_FAILED);
            return 0;
        }
        qp = condense();
        if (qp != 1) {
            fallback(u, info, PF_NMPC_STATUS_FAILED);
            return 0;
        }
        qp = solve_qp(&qp_its);
        info->iterations += qp_its;
        if (qp != PF_NMPC_STATUS_SOLVED) {
            fallback(u, info, qp);
            return 0;
        }
        dual = dual_residual();
        step = 0.0;
        for (i = 0; i < NW; i++) {
            w_[i] += d_[i];
            step = fmax(step, fabs(d_[i]));
        }
${accept}""")
