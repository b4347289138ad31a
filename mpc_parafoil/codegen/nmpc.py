"""C library of the nonlinear MPC's real-time iteration: CasADi C for the QP data, DAQP or OSQP.

The library ``pf_nmpc`` does, every step, what :meth:`NonlinearMPC.solve` does with
``solver="rti"``: build the initial guess (cold: the rollout of the last input; warm: the
previous solution shifted by one step), linearize, solve the QP, take the full step (one SQP
iteration; from a cold start, and on the ``cold_steps - 1`` steps after it, SQP iterations
until converged, at most :attr:`NMPCSettings.cold_budget`), and accept it
or fall back. The C for

* with ``qp_solver="daqp"`` (the default), ``pf_nmpc_terms(w, p)`` (cost, gradient,
  Gauss-Newton Hessian, constraints and their Jacobian: the controller's ``terms``) and
  ``pf_nmpc_interval_jac(x, u, wind)`` (its interval with the exact Jacobians, called once
  per interval), from which the C condenses the QP onto the inputs and slacks stage by stage
  (:mod:`~mpc_parafoil.codegen.nmpc_condense_c`: the numbers of the controller's condensed
  linearization, :data:`~mpc_parafoil.control.nmpc_qp.CONDENSED_OUTPUTS`, to rounding, without
  its stored ``T``); with ``qp_solver="osqp"``, ``pf_nmpc_linearize(w, p)``: the sparse QP's
  data ``f, grad, g, c, Px, Ax``;
* ``pf_nmpc_defects(w, p) -> g``: its ``nmpc_defects`` (the primal residual after the step);
* ``pf_nmpc_cold(p) -> w`` and ``pf_nmpc_shift(w, p) -> w``: the initial guesses, built from
  its ``rollout`` and ``interval`` Functions and checked against its ``initial_guess``

is generated from those very Functions of its public problem description
(:class:`~mpc_parafoil.control.base.NMPCProblem`), so a change of the NMPC's cost or model
flows into the C. The QP solver follows the controller's ``qp_solver``:

* ``"daqp"``: DAQP's C sources of the installed version (:mod:`~mpc_parafoil.codegen.daqp_sources`)
  with its workspace on a static arena, set up at init and updated in place every step,
  solved from the previous solve's working set shifted by one interval, as
  :class:`~mpc_parafoil.control.nmpc_qp.CondensedQP` does in Python: the Python twin
  (:func:`python_twin`) is the controller itself (its QP data equal the C's to rounding);
* ``"osqp"``: OSQP's embedded code in mode 2 (``parameters="matrices"``: the values of ``P``
  and ``A`` are updated and the KKT matrix refactorized every step, ``rho`` adapts as in
  Python). Embedded OSQP does not polish: the twin is the controller set up without polishing.

Either way the C equals its twin to rounding; the choice between the solvers (and against
CasADi's ``qrqp``) is measured in ``docs/codegen.md``.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt
import osqp
import scipy.sparse as sp

from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.codegen import nmpc_daqp_c as daqp_c
from mpc_parafoil.codegen.common import (
    FINITE_ALL_C,
    CodegenError,
    GeneratedLibrary,
    casadi_sources,
    measure_c,
    write_project,
)
from mpc_parafoil.codegen.nmpc_c import ACCEPT_C, SOURCE, SUPPORT_C, c_array, header, state_c
from mpc_parafoil.codegen.nmpc_condense_c import CONDENSE_C, PC_IN_M_DECL, PC_OWN_DECL
from mpc_parafoil.control.nmpc import NU, NX, NMPCSettings, NonlinearMPC
from mpc_parafoil.control.nmpc_qp import DAQP_INF, box_rows
from mpc_parafoil.model import ParafoilModel

__all__ = [
    "check", "closed_loop_rows", "embedded_solver", "generate", "python_steps", "python_twin",
    "ref_layout", "sample_rows",
]

Array = npt.NDArray[np.float64]
NAME = "nmpc"
PREFIX = "pfnmpc_"


def embedded_solver(mpc: NonlinearMPC) -> osqp.OSQP:
    """A fresh OSQP solver of ``mpc``'s QP pattern with the settings embedded OSQP runs.

    As :class:`NonlinearMPC` sets it up (same pattern and initial values, tolerances, iteration
    budget, adaptive ``rho``), with ``polishing`` off (embedded OSQP has none) and no time limit.

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller (``solver="rti"``).
    """
    s = mpc.settings
    nP, nA = mpc.problem.hessian_sparsity, mpc.problem.jacobian_sparsity
    rows, cols = np.array(nP.row()), np.array(nP.colind())
    diag = rows == np.repeat(np.arange(nP.shape[1]), np.diff(cols))
    P = sp.csc_matrix((diag.astype(float), rows, cols), shape=nP.shape)
    A = sp.csc_matrix((np.ones(nA.nnz()), np.array(nA.row()), np.array(nA.colind())),
                      shape=nA.shape)
    solver = osqp.OSQP()
    m = A.shape[0]
    try:
        solver.setup(P, np.zeros(mpc.nw), A, -np.ones(m), np.ones(m), verbose=False,
                     eps_abs=s.qp_eps, eps_rel=s.qp_eps, max_iter=s.qp_max_iter,
                     polishing=False, warm_starting=True, adaptive_rho=True)
    except Exception as exc:  # OSQP raises its own exception types
        raise CodegenError(f"OSQP setup: expected success, got {exc!r}") from exc
    return solver


def _check_settings(settings: NMPCSettings) -> None:
    if settings.solver != "rti":
        raise CodegenError(f"NMPCSettings.solver: expected 'rti' for code generation, got "
                           f"{settings.solver!r}")
    if settings.resolved_hessian != "gauss-newton":
        raise CodegenError(f"NMPCSettings.hessian: expected 'gauss-newton' (or None) for code "
                           f"generation, got {settings.resolved_hessian!r}")


def python_twin(model: ParafoilModel, settings: NMPCSettings | None = None) -> NonlinearMPC:
    """The :class:`NonlinearMPC` whose steps are those of the generated library to rounding.

    With ``qp_solver="daqp"`` (the default) the controller itself: the C makes the same DAQP
    calls on the same data (to rounding: the C condenses interval by interval). With
    ``qp_solver="osqp"`` its OSQP runs with the embedded settings (no polishing).

    Parameters
    ----------
    model : ParafoilModel
        Design model.
    settings : NMPCSettings, optional
        Controller settings (``solver="rti"``).
    """
    s = settings or NMPCSettings()
    mpc = NonlinearMPC(model, s)
    _check_settings(mpc.settings)
    if s.qp_solver == "osqp":  # the sparse QP on embedded OSQP's settings (no polishing)
        mpc.use_osqp(embedded_solver(mpc))
    return mpc


REF_NAMES = ("ref_positions", "ref_headings", "ref_tracks", "wind", "u_prev", "ds_ref")
"""Blocks of the NMPC's parameter vector after ``x0``, in order (``ds_ref`` when present)."""


def ref_layout(mpc: NonlinearMPC) -> dict[str, tuple[int, int]]:
    """Start and length of each block of the ``ref`` vector (the parameters after ``x0``).

    Read off the controller's problem description (``problem.parameters``), so the layout
    follows :class:`NonlinearMPC`.

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller.

    Raises
    ------
    CodegenError
        If the parameters are not ``x0`` followed by contiguous blocks named in
        :data:`REF_NAMES`.
    """
    blocks = dict(mpc.problem.parameters)
    if blocks.pop("x0", None) != (0, NX):
        raise CodegenError(f"NonlinearMPC parameters: expected x0 first ({NX} entries), got "
                           f"{dict(mpc.problem.parameters)}")
    names = tuple(blocks)
    if names not in (REF_NAMES[:-1], REF_NAMES):
        raise CodegenError(f"NonlinearMPC parameters: expected the blocks {list(REF_NAMES)}, "
                           f"got {list(names)}")
    layout: dict[str, tuple[int, int]] = {}
    nxt = NX
    for name, (start, size) in blocks.items():
        if start != nxt or size < 1:
            raise CodegenError(f"NonlinearMPC parameters: expected block {name} contiguous "
                               f"from {nxt}, got start {start}, length {size}")
        layout[name] = (nxt - NX, int(size))
        nxt += size
    if nxt != mpc.np_:
        raise CodegenError(f"NonlinearMPC parameters: expected {mpc.np_} entries, got {nxt}")
    return layout


def _guess_functions(mpc: NonlinearMPC) -> list[ca.Function]:
    """``pf_nmpc_cold(p) -> w`` and ``pf_nmpc_shift(w, p) -> w``, matched against the
    controller's own ``initial_guess`` (its shifted last state: duplicated or extended by one
    interval of ``F``)."""
    s, N, iu = mpc.settings, mpc.settings.horizon, mpc.problem.input_offset
    fn = mpc.problem.functions
    lay = ref_layout(mpc)
    w, p = ca.MX.sym("w", mpc.nw), ca.MX.sym("p", mpc.np_)
    i_u = NX + lay["u_prev"][0]
    i_w = NX + lay["wind"][0]
    u0 = ca.fmin(ca.fmax(p[i_u:i_u + NU], ca.DM([s.ds_min, -s.da_max])),
                 ca.DM([s.ds_max, s.da_max]))
    X = fn["rollout"](p, u0)
    cold = ca.Function(f"pf_{NAME}_cold", [p],
                       [ca.vertcat(p[:NX], ca.vec(X), ca.repmat(u0, N, 1), ca.DM.zeros(2 * N))],
                       ["p"], ["w"])
    Xw = ca.reshape(w[:iu], NX, N + 1)
    Uw = ca.reshape(w[iu:iu + NU * N], NU, N)
    Sw = ca.reshape(w[iu + NU * N:], N, 2)
    S_s = ca.vertcat(Sw[1:, :], Sw[N - 1, :])
    U_s = ca.horzcat(Uw[:, 1:], Uw[:, N - 1])
    ends = {"extend": fn["interval"](Xw[:, N], Uw[:, N - 1], p[i_w:i_w + 3]), "duplicate": Xw[:, N]}
    rng = np.random.default_rng(1)
    tp = trim(mpc.model, s.design_brake, 0.0)
    pv = np.zeros(mpc.np_)
    pv[:NX] = tp.x
    pv[i_u:i_u + NU] = [s.design_brake, 0.0]
    w_cold = np.asarray(mpc.initial_guess(pv, None), dtype=float)
    if np.max(np.abs(w_cold - np.asarray(cold(pv)).ravel())) > 1e-9:
        raise CodegenError("NonlinearMPC.initial_guess: expected the rollout of the clipped "
                           "last input as the cold guess, got another guess")
    w_old = w_cold + rng.normal(0.0, 1e-3, w_cold.size)
    w_py = np.asarray(mpc.initial_guess(pv, w_old.copy()), dtype=float)
    for end in ends.values():
        shift = ca.Function(f"pf_{NAME}_shift", [w, p],
                            [ca.vertcat(ca.vec(ca.horzcat(Xw[:, 1:], end)), ca.vec(U_s),
                                        ca.vec(S_s))], ["w", "p"], ["w_shifted"])
        if np.max(np.abs(w_py - np.asarray(shift(w_old, pv)).ravel())) <= 1e-9:
            return [cold, shift]
    raise CodegenError("NonlinearMPC.initial_guess: expected the previous solution shifted by "
                       "one step (last state duplicated or extended by F), got another guess")


def _stage_functions(mpc: NonlinearMPC) -> list[ca.Function]:
    """The condensed step's linearization in two parts, which the C condenses stage by stage
    (:mod:`~mpc_parafoil.codegen.nmpc_condense_c`): ``pf_nmpc_terms(w, p) -> (f, grad, Px, c,
    Jc)`` (cost, gradient, nonzeros of the upper-triangular Hessian and of ``J_c``: the
    controller's own ``terms`` on SX symbols) and ``pf_nmpc_interval_jac(x, u, wind) -> (xf,
    A, B)`` (its ``interval_jacobian``, called once per interval, dense Jacobians)."""
    fn = mpc.problem.functions
    ws, ps = ca.SX.sym("w", mpc.nw), ca.SX.sym("p", mpc.np_)
    f, grad, H, c, Jc = fn["terms"](ws, ps)
    terms = ca.Function(f"pf_{NAME}_terms", [ws, ps], [f, ca.densify(grad), H, ca.densify(c), Jc],
                        ["w", "p"], ["f", "grad", "Px", "c", "Jc"])
    x, u, wd = ca.MX.sym("x", NX), ca.MX.sym("u", NU), ca.MX.sym("wind", 3)
    jac = ca.Function(f"pf_{NAME}_interval_jac", [x, u, wd],
                      [ca.densify(o) for o in fn["interval_jacobian"](x, u, wd)],
                      ["x", "u", "wind"], ["xf", "A", "B"])
    return [terms, jac]


def _functions(mpc: NonlinearMPC) -> list[ca.Function]:
    w, p = ca.MX.sym("w", mpc.nw), ca.MX.sym("p", mpc.np_)
    fn = mpc.problem.functions
    if mpc.settings.qp_solver == "daqp":  # the condensed QP's data, condensed in the C
        lin = _stage_functions(mpc)
    else:
        lin = [ca.Function(f"pf_{NAME}_linearize", [w, p], list(fn["linearize"](w, p)),
                           ["w", "p"], ["f", "grad", "g", "c", "Px", "Ax"])]
    defects = ca.Function(f"pf_{NAME}_defects", [w, p], [fn["defects"](w, p)], ["w", "p"],
                          ["g"])
    return [*lin, defects, *_guess_functions(mpc)]


def generate(mpc: NonlinearMPC, folder: Path, vehicle: str = "") -> GeneratedLibrary:
    """Write the C library of ``mpc`` (``solver="rti"``) into ``folder``.

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller; its QP is emitted with :func:`embedded_solver`'s settings.
    folder : Path
        Output folder (outside the package; old generated files are replaced).
    vehicle : str
        Vehicle name, for the header's comment.

    Returns
    -------
    GeneratedLibrary
        The folder and the vector lengths.

    Raises
    ------
    CodegenError
        If the controller is not a real-time iteration, or OSQP's code generation fails.
    """
    _check_settings(mpc.settings)
    if mpc.settings.qp_solver == "daqp":
        return _generate_daqp(mpc, Path(folder), vehicle)
    folder = Path(folder)
    osqp_dir = folder / "osqp"
    if osqp_dir.exists():
        shutil.rmtree(osqp_dir)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        embedded_solver(mpc).codegen(str(osqp_dir), parameters="matrices", extension_name=None,
                                     prefix=PREFIX, force_rewrite=True)
    except Exception as exc:  # OSQP asserts and raises its own types
        raise CodegenError(f"OSQP codegen into {osqp_dir}: expected success, got {exc!r}"
                           ) from exc
    for extra in ("emosqp.c", "Makefile"):
        (osqp_dir / extra).unlink(missing_ok=True)
    funcs = _functions(mpc)
    casadi_sources(funcs, folder, f"pf_{NAME}_funcs")
    s, pb = mpc.settings, mpc.problem
    A = pb.jacobian_sparsity
    source = SOURCE.substitute(
        finite_all=FINITE_ALL_C, support=SUPPORT_C, accept=ACCEPT_C,
        prefix=PREFIX, ng=pb.n_defects, nc=pb.n_constraints,
        nnzp=pb.hessian_sparsity.nnz(), nnza=A.nnz(),
        step_tol=repr(s.step_tol), kkt_tol=repr(s.kkt_tol),
        cold_iterations=s.cold_budget, cold_steps=s.cold_steps,
        cl=c_array("cl_", pb.c_lower), cu=c_array("cu_", pb.c_upper),
        a_colind=c_array("a_colind_", A.colind(), "int"),
        a_row=c_array("a_row_", A.row(), "int"),
        state=state_c(funcs))
    osqp_src = sorted(p.relative_to(folder).as_posix() for p in (osqp_dir / "src").glob("*.c"))
    return _finish(mpc, folder, vehicle, source, replace(s, qp_solver="osqp"),
                   [f"osqp/{PREFIX}workspace.c", *osqp_src],
                   ["osqp", "osqp/inc/public", "osqp/inc/private"])


def _finish(mpc: NonlinearMPC, folder: Path, vehicle: str, source: str,
            settings: NMPCSettings, sources: list[str], includes: list[str]
            ) -> GeneratedLibrary:
    """Write the header and the step's source, the Makefile and the manifest; the step, the
    generated Functions and ``sources`` make the library, compiled with ``includes``."""
    (folder / f"pf_{NAME}.h").write_text(header(mpc, vehicle, ref_layout(mpc)))
    (folder / f"pf_{NAME}.c").write_text(source)
    lib = GeneratedLibrary(name=NAME, folder=folder, nx=NX, nref=mpc.np_ - NX, nu=NU,
                           nz=mpc.nw, settings=settings_dict(settings), layout=ref_layout(mpc))
    write_project(lib, [f"pf_{NAME}.c", f"pf_{NAME}_funcs.c", *sources], [".", *includes])
    lib.write_manifest()
    return lib


def _generate_daqp(mpc: NonlinearMPC, folder: Path, vehicle: str) -> GeneratedLibrary:
    """:func:`generate` for the condensed QP on DAQP (:mod:`~mpc_parafoil.codegen.nmpc_daqp_c`)."""
    pb = mpc.problem
    if not pb.condensed:
        raise CodegenError("NonlinearMPC: expected the condensed QP (qp_solver='daqp'), got the "
                           "sparse one")
    box, gen = box_rows(pb.constraint_sparsity, pb.n_defects)
    nzc = mpc.nw - pb.n_defects
    units = daqp_c.embed(folder, NAME, nzc, pb.n_constraints, len(box))
    funcs = _functions(mpc)
    casadi_sources(funcs, folder, f"pf_{NAME}_funcs")
    s = mpc.settings
    nms = len(box)
    P, J = pb.hessian_sparsity, pb.constraint_sparsity
    if P is None or J is None:
        raise CodegenError("NonlinearMPC problem: expected the Hessian's and J_c's sparsity, "
                           "got None")
    gen_of = np.full(pb.n_constraints, -1)
    gen_of[gen] = np.arange(len(gen))
    # the nonzero of each simple bound's row (its only one: box_rows), in J_c's CSC order
    jrow, jcol = np.array(J.row()), np.repeat(np.arange(J.shape[1]), np.diff(J.colind()))
    box_nz = [int(np.flatnonzero((jrow == r) & (jcol == pb.n_defects + j))[0])
              for j, r in enumerate(box)]
    inf = DAQP_INF
    rows = np.concatenate([box, gen])
    pos = np.empty(len(rows), dtype=int)
    pos[rows] = np.arange(len(rows))
    shift = pos[np.asarray(pb.constraint_shift, dtype=int)[rows]]
    # P_c in DAQP's M (nzc x len(gen)), which DAQP forms after its last read of H
    pc_in_m = len(gen) >= nzc
    source = daqp_c.SOURCE.substitute(
        finite_all=FINITE_ALL_C, qp_status=daqp_c.daqp_status_c(NAME), support=SUPPORT_C,
        accept=ACCEPT_C, condense=CONDENSE_C,
        ng=pb.n_defects, nc=pb.n_constraints, nzc=nzc, ngen=len(gen), nms=nms, nnzp=P.nnz(),
        nnzj=J.nnz(), iwind=NX + ref_layout(mpc)["wind"][0],
        step_tol=repr(s.step_tol), kkt_tol=repr(s.kkt_tol),
        cold_iterations=s.cold_budget, cold_steps=s.cold_steps,
        iter_limit=s.qp_max_iter, rows=c_array("rows_", rows, "int"),
        shift=c_array("shift_", shift, "int"),
        gen_of=c_array("gen_of_", gen_of, "int"), box_nz=c_array("box_nz_", box_nz, "int"),
        p_colind=c_array("p_colind_", P.colind(), "int"), p_row=c_array("p_row_", P.row(), "int"),
        jc_colind=c_array("jc_colind_", J.colind(), "int"),
        jc_row=c_array("jc_row_", J.row(), "int"),
        c_lo=c_array("c_lo_", np.where(np.isfinite(pb.c_lower), pb.c_lower, -inf)),
        c_hi=c_array("c_hi_", np.where(np.isfinite(pb.c_upper), pb.c_upper, inf)),
        pc_in_m=int(pc_in_m), pc_decl=PC_IN_M_DECL if pc_in_m else PC_OWN_DECL,
        state=state_c(funcs, ("a_", len(gen) * nzc)))
    return _finish(mpc, folder, vehicle, source, s, units, ["daqp/include"])


def settings_dict(settings: NMPCSettings) -> dict[str, Any]:
    """The settings as a plain dict (for the manifest and the JSON report).

    Parameters
    ----------
    settings : NMPCSettings
        Controller settings.
    """
    # the generated C is Gauss-Newton only (_check_settings): the manifest omits ``hessian``
    return {k: getattr(settings, k) for k in settings.__dataclass_fields__ if k != "hessian"}


def sample_rows(mpc: NonlinearMPC, n: int = 200, seed: int = 0) -> Array:
    """``n`` seeded ``[x, ref]`` rows of a closed loop (see :func:`closed_loop_rows`).

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller (for the model, the horizon and ``dt``).
    n : int
        Number of rows.
    seed : int
        Random seed.
    """
    return closed_loop_rows(mpc, n, seed)[0]


def closed_loop_rows(mpc: NonlinearMPC, n: int = 200, seed: int = 0
                     ) -> tuple[Array, tuple[Array, Array, Array]]:
    """``n`` seeded ``[x, ref]`` rows of a closed loop on the controller's own interval model.

    From the trimmed glide at the design brake, 300 m up, the state follows the NMPC's interval
    function ``F`` under the Python twin plus ``N(0, 0.01)`` noise on every state; the path is
    a straight line from the current position along a track that jumps by ``U(-0.8, 0.8) rad``
    every 25 steps; reference positions advance along it at the trim's horizontal speed and
    sink rate, headings and tracks are the track; a constant seeded wind up to 3 m/s.

    Parameters
    ----------
    mpc : NonlinearMPC
        The controller (for the model, the horizon and ``dt``).
    n : int
        Number of rows.
    seed : int
        Random seed.

    Returns
    -------
    rows : (n, 12 + NREF) array
        The rows.
    twin_steps : tuple of arrays
        What :func:`python_steps` of a fresh :func:`python_twin` returns on the rows (the twin
        flew them): commands, step times (s), OSQP iterations.
    """
    s = mpc.settings
    N = s.horizon
    rng = np.random.default_rng(seed)
    tp = trim(mpc.model, s.design_brake, 0.0)
    twin = python_twin(mpc.model, s)
    speed = rng.uniform(0.0, 3.0)
    angle = rng.uniform(-np.pi, np.pi)
    wind = np.array([speed * np.cos(angle), speed * np.sin(angle), 0.0])
    x = tp.x.copy()
    x[2] = 300.0
    u_prev = np.array([s.design_brake, 0.0])
    track = float(x[5])
    t = s.dt * np.arange(1, N + 1)
    rows = np.zeros((n, mpc.np_))
    us, times, its = np.zeros((n, NU)), np.zeros(n), np.zeros(n)
    layout = ref_layout(mpc)
    for k in range(n):
        if k % 25 == 0 and k > 0:
            track += rng.uniform(-0.8, 0.8)
        d = np.array([np.cos(track), np.sin(track)])
        pos = np.vstack([x[0] + tp.horizontal_speed * t * d[0] + wind[0] * t,
                         x[1] + tp.horizontal_speed * t * d[1] + wind[1] * t,
                         x[2] - tp.sink_rate * t])
        heads = np.full(N, track)
        blocks = {"ref_positions": pos.ravel(order="F"), "ref_headings": heads,
                  "ref_tracks": heads, "wind": wind, "u_prev": u_prev,
                  "ds_ref": np.array([s.design_brake])}
        ref = np.concatenate([blocks[name] for name in layout])
        rows[k] = np.concatenate([x, ref])
        t0 = time.perf_counter()
        res = twin.solve(x, pos, heads, wind, u_prev, **_keywords(ref, layout))
        times[k] = time.perf_counter() - t0
        u_prev = np.asarray(res.u, dtype=float)
        us[k], its[k] = u_prev, res.info.get("qp_iterations", 0)
        x = np.asarray(mpc.problem.functions["interval"](x, u_prev, wind), dtype=float).ravel()
        x = x + rng.normal(0.0, 0.01, NX)
    return rows, (us, times, its)


def python_steps(mpc: NonlinearMPC, rows: Array) -> tuple[Array, Array, Array]:
    """Run ``rows`` through ``mpc.solve`` in order.

    Parameters
    ----------
    mpc : NonlinearMPC
        A controller (its previous solution carries from row to row, as in the C driver).
    rows : (K, 12 + NREF) array
        ``[x, ref]`` rows in the layout of ``pf_nmpc.h``.

    Returns
    -------
    u : (K, 2) array
        Commands ``[delta_s, delta_a]``.
    times : (K,) array
        Wall time of each ``solve`` call, s.
    iterations : (K,) array
        OSQP iterations of each step.
    """
    layout = ref_layout(mpc)
    u, t, its = np.zeros((len(rows), NU)), np.zeros(len(rows)), np.zeros(len(rows))
    for k, row in enumerate(rows):
        ref = row[NX:]
        args = _blocks(ref, layout)
        t0 = time.perf_counter()
        res = mpc.solve(row[:NX], args["ref_positions"], args["ref_headings"], args["wind"],
                        args["u_prev"], **_keywords(ref, layout))
        t[k] = time.perf_counter() - t0
        u[k] = res.u
        its[k] = res.info.get("qp_iterations", 0)
    return u, t, its


def _blocks(ref: Array, layout: dict[str, tuple[int, int]]) -> dict[str, Any]:
    """The blocks of a ``ref`` vector as :meth:`NonlinearMPC.solve` takes them."""
    out: dict[str, Any] = {name: ref[a:a + n] for name, (a, n) in layout.items()}
    out["ref_positions"] = out["ref_positions"].reshape(3, -1, order="F")
    if "ds_ref" in out:
        out["ds_ref"] = float(out["ds_ref"][0])
    return out


def _keywords(ref: Array, layout: dict[str, tuple[int, int]]) -> dict[str, Any]:
    """The keyword arguments of :meth:`NonlinearMPC.solve` held in ``ref``."""
    blocks = _blocks(ref, layout)
    return {k: blocks[k] for k in ("ref_tracks", "ds_ref") if k in blocks}


VALGRIND_STEPS = 10
"""Rows run under valgrind by :func:`check` (memcheck runs the step about 50 times slower)."""


def check(lib: GeneratedLibrary, mpc: NonlinearMPC, n: int = 200, seed: int = 0,
          repeats: int = 3, valgrind: bool = True) -> dict[str, Any]:
    """Run the same ``n`` seeded rows (:func:`sample_rows`) through the C library and Python.

    Parameters
    ----------
    lib : GeneratedLibrary
        The built library of ``mpc``.
    mpc : NonlinearMPC
        The controller it was generated from (reset here).
    n, seed : int
        Number of rows and their seed.
    repeats : int
        Timing runs of the sequence.
    valgrind : bool
        Also run valgrind memcheck on the test driver (first :data:`VALGRIND_STEPS` rows).

    Returns
    -------
    dict
        ``max_abs_diff`` (C against the Python twin: same QPs, same OSQP settings),
        ``max_abs_diff_controller`` (C against :class:`NonlinearMPC` as it flies in Python,
        with polishing), ``iterations_match``, the Python step times (us) and the C-side report
        of :func:`~mpc_parafoil.codegen.common.measure_c`.
    """
    rows, (u_twin, t_twin, its) = closed_loop_rows(mpc, n, seed)
    out, report = measure_c(lib, rows, repeats, valgrind, VALGRIND_STEPS)
    mpc.reset()
    u_py, t_py, _ = python_steps(mpc, rows)
    return {
        "controller": NAME, "steps": n, "seed": seed,
        "max_abs_diff": float(np.max(np.abs(out[:, :NU] - u_twin))),
        "max_abs_diff_controller": float(np.max(np.abs(out[:, :NU] - u_py))),
        "iterations_match": float(np.mean(out[:, NU + 2] == its)),
        "c_iterations_mean": float(np.mean(out[:, NU + 2])),
        **report,
        "python_step_us_median": float(np.median(t_py) * 1e6),
        "python_twin_step_us_median": float(np.median(t_twin) * 1e6),
    }
