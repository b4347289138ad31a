"""C text of the NMPC library's linearization and condensing, interval by interval.

The condensed QP of :mod:`~mpc_parafoil.control.nmpc_qp` (``P_c``, ``q_c``, ``A_c``, the shifted
bounds and the expansion ``dX = T z + t``) is what the Python controller builds in one CasADi
Function that stores ``T`` (``nx (N + 1)`` by ``nu N``) and every intermediate product. The C
gets the same numbers (to rounding) from the stage data alone, without ``T``:

* ``pf_nmpc_terms(w, p)`` gives the cost, gradient, Hessian nonzeros, ``c`` and ``J_c``, and
  ``pf_nmpc_interval_jac`` (one generated Function, called once per interval) the defects'
  ``A_k``, ``B_k``;
* a column ``T e_j`` of the input ``j`` (stage ``k_j``) comes from the forward recursion
  ``X_{k_j+1} = B_{k_j} e``, ``X_{k+1} = A_k X_k``; ``y = P [T e_j; e_j]``, and ``T^T y_x``
  from the adjoint recursion ``lambda_N = y_N``, ``lambda_k = y_k + A_k^T lambda_{k+1}``,
  ``(T^T y)_{u_k} = B_k^T lambda_{k+1}``, run down to stage ``k_j`` only: that gives column
  ``j`` of ``P_c = T_z^T P_xx T_z + P_zx T_z + T_z^T P_xz + P_zz`` on and below the diagonal
  (the rest by symmetry), and ``J_c [T e_j; e_j]`` the column of ``A_c``;
* ``q_c`` and the bounds' shift ``J_c [t; 0]`` are one more forward (``t``) and adjoint pass;
  the step's states are the forward recursion with ``z`` (``T z + t``).

So the work memory is a few vectors of the horizon's length on top of the QP itself.
"""

from __future__ import annotations

__all__ = ["CONDENSE_C", "PC_IN_M_DECL", "PC_OWN_DECL"]

PC_IN_M_DECL = """/* P_c (NZC x NZC, symmetric) lives in DAQP's M (NZC x NGEN doubles, NGEN >= NZC):
   DAQP reads H only while it factorizes it in daqp_update_ldp, before it forms M there from
   A, and never in a solve without proximal terms (which the step refuses); so P_c needs no
   memory of its own. The dual residual does without it. Set by setup_qp. */
static double *pc_ = NULL;"""
"""Declaration of ``pc_`` when P_c can share DAQP's ``M`` (at least as many general rows as
variables: the default problem's 100 and 80)."""

PC_OWN_DECL = """static double pc_own_[NZC * NZC];
static double *const pc_ = pc_own_;"""
"""Declaration of ``pc_`` in a buffer of its own (fewer general rows than variables)."""

CONDENSE_C = """/* the interval Jacobians at the linearization point: A_k, B_k column-major,
   k = 0..N-1 */
static double ajac_[NH * PF_NMPC_NX * PF_NMPC_NX];
static double bjac_[NH * PF_NMPC_NX * PF_NMPC_NU];
static double xf_[PF_NMPC_NX];

/* the linearization at (w_, p_): the terms, then interval by interval the defects g and the
   Jacobians A_k, B_k; returns 0 if a number is not finite */
static int linearize(void)
{
    int i;
    int k;
    arg_[0] = w_;
    arg_[1] = p_;
    res_[0] = f_;
    res_[1] = grad_;
    res_[2] = px_;
    res_[3] = c_;
    res_[4] = jc_;
    pf_nmpc_terms(arg_, res_, iw_, work_, 0);
    for (i = 0; i < PF_NMPC_NX; i++) {
        g_[i] = w_[i] - p_[i];
    }
    for (k = 0; k < NH; k++) {
        arg_[0] = w_ + PF_NMPC_NX * k;
        arg_[1] = w_ + IU + PF_NMPC_NU * k;
        arg_[2] = p_ + IWIND;
        res_[0] = xf_;
        res_[1] = ajac_ + PF_NMPC_NX * PF_NMPC_NX * k;
        res_[2] = bjac_ + PF_NMPC_NX * PF_NMPC_NU * k;
        pf_nmpc_interval_jac(arg_, res_, iw_, work_, 0);
        for (i = 0; i < PF_NMPC_NX; i++) {
            g_[PF_NMPC_NX * (k + 1) + i] = xf_[i] - w_[PF_NMPC_NX * (k + 1) + i];
        }
    }
    return finite_all(f_, 1) && finite_all(grad_, NW) && finite_all(g_, NG)
        && finite_all(c_, NCON) && finite_all(px_, NNZP) && finite_all(jc_, NNZJ)
        && finite_all(ajac_, NH * PF_NMPC_NX * PF_NMPC_NX)
        && finite_all(bjac_, NH * PF_NMPC_NX * PF_NMPC_NU);
}

/* y = x + A_k v (x == NULL: 0) for the state vectors of one stage */
static void stage_times(int k, const double *v, const double *x, double *y)
{
    const double *a = ajac_ + PF_NMPC_NX * PF_NMPC_NX * k;
    int r;
    int s;
    for (r = 0; r < PF_NMPC_NX; r++) {
        y[r] = x == NULL ? 0.0 : x[r];
    }
    for (s = 0; s < PF_NMPC_NX; s++) {
        const double vs = v[s];
        for (r = 0; r < PF_NMPC_NX; r++) {
            y[r] += a[r + PF_NMPC_NX * s] * vs;
        }
    }
}

/* dX = T z + t into out[0..NG) by the forward recursion dX_0 = -g_0,
   dX_{k+1} = A_k dX_k + B_k dU_k + g_{k+1} (z == NULL: t) */
static void forward(const double *z, double *out)
{
    int k;
    int r;
    int c;
    for (r = 0; r < PF_NMPC_NX; r++) {
        out[r] = -g_[r];
    }
    for (k = 0; k < NH; k++) {
        double *y = out + PF_NMPC_NX * (k + 1);
        stage_times(k, out + PF_NMPC_NX * k, g_ + PF_NMPC_NX * (k + 1), y);
        if (z != NULL) {
            const double *b = bjac_ + PF_NMPC_NX * PF_NMPC_NU * k;
            for (c = 0; c < PF_NMPC_NU; c++) {
                const double uc = z[PF_NMPC_NU * k + c];
                for (r = 0; r < PF_NMPC_NX; r++) {
                    y[r] += b[r + PF_NMPC_NX * c] * uc;
                }
            }
        }
    }
}

/* column j < NUN of T (the states' response to input j, of stage kj = j / NU) into
   out[0..NG); returns kj */
static int t_column(int j, double *out)
{
    const int kj = j / PF_NMPC_NU;
    const double *b = bjac_ + PF_NMPC_NX * (PF_NMPC_NU * kj + j % PF_NMPC_NU);
    int k;
    memset(out, 0, sizeof(double) * PF_NMPC_NX * (kj + 1));
    memcpy(out + PF_NMPC_NX * (kj + 1), b, sizeof(double) * PF_NMPC_NX);
    for (k = kj + 1; k < NH; k++) {
        stage_times(k, out + PF_NMPC_NX * k, NULL, out + PF_NMPC_NX * (k + 1));
    }
    return kj;
}

/* y = P e with P symmetric, from the nonzeros of its upper triangle; the columns before the
   first nonzero of e add only zeros (their rows of the upper triangle are before it too) */
static void sym_times(const double *e, double *y)
{
    int i;
    int j = 0;
    int k;
    memset(y, 0, sizeof(double) * NW);
    while (j < NW && e[j] == 0.0) {
        j++;
    }
    for (; j < NW; j++) {
        for (k = p_colind_[j]; k < p_colind_[j + 1]; k++) {
            i = p_row_[k];
            y[i] += px_[k] * e[j];
            if (i != j) {
                y[j] += px_[k] * e[i];
            }
        }
    }
}

/* out[i] = (T^T y_x)_i + y_z_i for the inputs i of stages k0..N-1, by the adjoint recursion
   lambda_N = y_N, lambda_k = y_k + A_k^T lambda_{k+1}, (T^T y)_{u_k} = B_k^T lambda_{k+1} */
static void adjoint(const double *y, int k0, double *out)
{
    double lam[PF_NMPC_NX];
    double nxt[PF_NMPC_NX];
    int k;
    int r;
    int c;
    memcpy(lam, y + PF_NMPC_NX * NH, sizeof lam);
    for (k = NH - 1; k >= k0; k--) {
        const double *a = ajac_ + PF_NMPC_NX * PF_NMPC_NX * k;
        const double *b = bjac_ + PF_NMPC_NX * PF_NMPC_NU * k;
        for (c = 0; c < PF_NMPC_NU; c++) {
            double v = y[NG + PF_NMPC_NU * k + c];
            for (r = 0; r < PF_NMPC_NX; r++) {
                v += b[r + PF_NMPC_NX * c] * lam[r];
            }
            out[PF_NMPC_NU * k + c] = v;
        }
        if (k > k0) {
            for (c = 0; c < PF_NMPC_NX; c++) {
                double v = y[PF_NMPC_NX * k + c];
                for (r = 0; r < PF_NMPC_NX; r++) {
                    v += a[r + PF_NMPC_NX * c] * lam[r];
                }
                nxt[c] = v;
            }
            memcpy(lam, nxt, sizeof lam);
        }
    }
}

/* column j of A_c's general rows, J_c e, into DAQP's row-major a_ */
static void a_column(int j, const double *e)
{
    int col;
    int k;
    for (k = 0; k < NGEN; k++) {
        a_[(size_t)k * NZC + j] = 0.0;
    }
    for (col = 0; col < NW; col++) {
        if (e[col] == 0.0) {
            continue;
        }
        for (k = jc_colind_[col]; k < jc_colind_[col + 1]; k++) {
            const int gi = gen_of_[jc_row_[k]];
            if (gi >= 0) {
                a_[(size_t)gi * NZC + j] += jc_[k] * e[col];
            }
        }
    }
}

/* column j of P_c on and below the diagonal (from y = P [T e_j; e_j]) and its mirror */
static void pc_column(int j, int kj, const double *y)
{
    int i;
    if (j < NUN) {
        adjoint(y, kj, qc_);  /* qc_ is scratch until q_c itself */
        for (i = j; i < NUN; i++) {
            pc_[i + (size_t)NZC * j] = qc_[i];
            pc_[j + (size_t)NZC * i] = qc_[i];
        }
    }
    for (i = j > NUN ? j : NUN; i < NZC; i++) {
        pc_[i + (size_t)NZC * j] = y[NG + i];
        pc_[j + (size_t)NZC * i] = y[NG + i];
    }
}

/* the condensed QP into DAQP's data: P_c (pc_), q_c (qc_), the general rows of A_c (a_) and
   the bounds in DAQP's row order (bu_, bl_); d_, pd_ and yc_ are scratch. Returns 0 when the
   coefficient of a simple bound is not 1 (as CondensedQP, the solve then fails) */
static int condense(void)
{
    int i;
    int j;
    int k;
    for (j = 0; j < NMS; j++) {
        if (jc_[box_nz_[j]] != 1.0) {
            return 0;
        }
    }
    for (j = 0; j < NZC; j++) {
        int kj = NH;
        if (j < NUN) {
            kj = t_column(j, d_);
        } else {
            memset(d_, 0, sizeof(double) * NG);
        }
        memset(d_ + NG, 0, sizeof(double) * NZC);
        d_[NG + j] = 1.0;
        sym_times(d_, pd_);
        pc_column(j, kj, pd_);
        a_column(j, d_);
    }
    forward(NULL, d_);
    memset(d_ + NG, 0, sizeof(double) * NZC);
    sym_times(d_, pd_);
    for (i = 0; i < NW; i++) {
        pd_[i] += grad_[i];
    }
    adjoint(pd_, 0, qc_);
    for (i = NUN; i < NZC; i++) {
        qc_[i] = pd_[NG + i];
    }
    memset(yc_, 0, sizeof yc_);  /* J_c [t; 0] */
    for (j = 0; j < NG; j++) {
        for (k = jc_colind_[j]; k < jc_colind_[j + 1]; k++) {
            yc_[jc_row_[k]] += jc_[k] * d_[j];
        }
    }
    for (i = 0; i < NCON; i++) {
        const int r = rows_[i];
        bu_[i] = (c_hi_[r] - c_[r]) - yc_[r];
        bl_[i] = (c_lo_[r] - c_[r]) - yc_[r];
    }
    return finite_all(pc_, NZC * NZC) && finite_all(qc_, NZC) && finite_all(a_, NGEN * NZC)
        && finite_all(bu_, NCON) && finite_all(bl_, NCON) ? 1 : -1;
}
"""
"""The linearization and the condensing in C (module docstring); the step's source
(:data:`~mpc_parafoil.codegen.nmpc_daqp_c.SOURCE`) defines the sizes and buffers it uses."""
