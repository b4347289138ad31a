"""Print the tables of docs/linearization.md (run: python docs/seed_linear_table.py).

``python docs/seed_linear_table.py --update docs/linearization.md`` rewrites them in place.

The seed's hand-derived wind-axes linear model (its section 6.3, eqs. 6.33-6.50) against the exact
wind-axes Jacobian of ``seed6`` on ``seed-2006-verbatim`` at the seed's straight glide
(``delta_s = 0``), then ``rigid6`` on ``warg-2006`` next to it. Every number of the seed-linear
part of docs/linearization.md comes from this script; ``tests/test_seed_linear.py`` checks that
the tables in the doc are the ones printed here. Each table is preceded by an HTML comment naming
it, the form in which it appears in the doc.
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.analysis.linearize import WIND_STATES, LinearModel, linearize
from mpc_parafoil.analysis.modes import modal_analysis
from mpc_parafoil.analysis.seed_linear import (
    AGREE_RTOL,
    CLOSE_RTOL,
    CORRECTIONS,
    LATERAL_BLOCK,
    LONGITUDINAL_BLOCK,
    ZERO_ATOL,
    seed6_closed_form,
    seed_analytic_linearization,
    seed_characteristic_polynomials,
    subblock_polynomials,
    trace_seed_elements,
)
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model.apparent_mass import lissaman_brown

COMMAND = "python docs/seed_linear_table.py"


def num(x: float) -> str:
    """Four significant digits; exact zeros and entries below ZERO_ATOL print as 0."""
    if not math.isfinite(x):
        return "inf"
    return "0" if abs(x) < ZERO_ATOL else f"{x:.4g}"


def cplx(z: complex) -> str:
    """An eigenvalue, one of a complex pair as ``re ± im j``."""
    if abs(z.imag) < 1e-9:
        return num(z.real)
    return f"{num(z.real)} ± {abs(z.imag):.4g}j"


def pairs(ev: np.ndarray) -> str:
    """Eigenvalues sorted by real part, each complex pair once."""
    ev = ev[np.lexsort((ev.imag, ev.real))]
    return ", ".join(cplx(complex(z)) for z in ev if z.imag >= -1e-9)


def cleaned(lin: LinearModel) -> LinearModel:
    """Entries below ZERO_ATOL (trim-residual noise, ~1e-12) set to zero."""
    return replace(lin, A=np.where(np.abs(lin.A) < ZERO_ATOL, 0.0, lin.A),
                   B=np.where(np.abs(lin.B) < ZERO_ATOL, 0.0, lin.B))


def below(x: float, threshold: float) -> str:
    """A rounding-level number as ``< threshold`` (so the doc does not depend on the platform)."""
    return f"< {threshold:g}" if x < threshold else f"{x:.1e}"


def context() -> dict[str, Any]:
    """Build every model of the tables once."""
    vehicle = load_vehicle("seed-2006-verbatim")
    model = build_model(vehicle, "seed6")
    tp = trim(model, 0.0)
    warg = load_vehicle("warg-2006")
    w_seed6 = build_model(warg, "seed6")
    w_rigid6 = build_model(warg, "rigid6")
    return {
        "vehicle": vehicle, "trim": tp,
        "written": seed_analytic_linearization(vehicle, tp, "as_written"),
        "consistent": seed_analytic_linearization(vehicle, tp, "consistent"),
        "exact": cleaned(linearize(model, tp, axes="wind")),
        "closed": seed6_closed_form(vehicle, tp),
        "traces": trace_seed_elements(vehicle, tp),
        "warg_seed6": cleaned(linearize(w_seed6, trim(w_seed6, 0.0), axes="wind")),
        "warg_rigid6": cleaned(linearize(w_rigid6, trim(w_rigid6, 0.0), axes="wind")),
    }


def operating_point_table(ctx: dict[str, Any]) -> str:
    """The trim and the numbers the seed's formulas are evaluated with."""
    v, tp, ex, closed = ctx["vehicle"], ctx["trim"], ctx["exact"], ctx["closed"]
    A, B, C, IA, IB, IC = (float(x) for x in lissaman_brown(v, tp.alpha))
    ae = v.aero
    a_c = math.degrees(tp.alpha)
    m, z = v.mass.mass, -v.canopy.position[2]
    J = v.mass.inertia_matrix
    scale = np.maximum(np.abs(np.hstack([ex.A, ex.B])), 1.0)
    gap = float(np.max(np.abs(np.hstack([closed.A - ex.A, closed.B - ex.B])) / scale))
    rows = [
        ("VT0 (airspeed)", num(ex.x0[0]), "m/s"),
        ("alpha0, body angle atan2(w, u)", num(math.degrees(ex.x0[2])), "deg"),
        ("canopy angle of attack alpha0 - rigging", num(a_c), "deg"),
        ("theta0", num(math.degrees(ex.x0[4])), "deg"),
        ("CL, CD, Cm at trim", ", ".join(num(c) for c in (
            ae.CL0 + ae.CL_alpha * a_c, ae.CD0 + ae.CD_alpha * a_c,
            ae.Cm0 + ae.Cm_alpha * a_c)), "-"),
        ("A, B, C (Lissaman-Brown, no air density, B at the canopy alpha)",
         ", ".join(num(x) for x in (A, B, C)), "m^3 (used as kg)"),
        ("IA, IB, IC", ", ".join(num(x) for x in (IA, IB, IC)), "m^5 (used as kg m^2)"),
        ("Jxx + m zcg^2 + IA, Jyy + m zcg^2 + IB, Jzz + IC",
         ", ".join(num(x) for x in (J[0, 0] + m * z**2 + IA, J[1, 1] + m * z**2 + IB,
                                     J[2, 2] + IC)), "kg m^2"),
        ("Jxz (Table 4.1, as put into the seed's formulas)", num(J[0, 2]), "kg m^2"),
        ("closed form vs CasADi Jacobian, max abs(diff) / max(1, abs(entry))",
         below(gap, 1e-10), "-"),
    ]
    out = ["| quantity | value | unit |", "|---|---|---|"]
    out += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(out)


def element_table(ctx: dict[str, Any]) -> str:
    """Entry by entry: the seed's value, with consistent units, the exact one, and why."""
    ex = ctx["exact"]
    out = ["| element | row <- column | seed eq. | seed as written | seed, consistent units "
           "| exact seed6 | rel. diff | verdict | corrections (code: change) |",
           "|---|---|---|---|---|---|---|---|---|"]
    for t in ctx["traces"]:
        mat = ex.A if t.name[0] == "A" else ex.B
        exact = float(mat[int(t.name[1]) - 1, int(t.name[2]) - 1])
        rel = t.relative_difference
        rel_s = "inf" if math.isinf(rel) else f"{rel:.3g}"
        why = "; ".join(f"{c.code}: {c.delta:+.4g}" for c in t.corrections) or "-"
        out.append(f"| {t.name} | {t.row} <- {t.column} | {t.equation} | {num(t.as_written)} | "
                   f"{num(t.consistent)} | {num(exact)} | {rel_s} | {t.verdict} | {why} |")
    return "\n".join(out)


def legend_table(ctx: dict[str, Any]) -> str:
    """The corrections used, with the elements each one touches."""
    used: dict[str, list[str]] = {}
    for t in ctx["traces"]:
        for c in t.corrections:
            used.setdefault(c.code, []).append(t.name)
    out = ["| code | category | correction | elements |", "|---|---|---|---|"]
    for code, (cat, text) in CORRECTIONS.items():
        if code in used:
            out.append(f"| {code} | {cat} | {text} | {', '.join(used[code])} |")
    return "\n".join(out)


def verdict_table(ctx: dict[str, Any]) -> str:
    """How many elements agree, are close, are wrong."""
    out = ["| verdict | rule | elements |", "|---|---|---|"]
    rules = {"agrees": f"rel. diff <= {AGREE_RTOL:g}",
             "close": f"rel. diff <= {CLOSE_RTOL:g}",
             "wrong": f"rel. diff > {CLOSE_RTOL:g} (inf: exact element is 0)"}
    for verdict, rule in rules.items():
        names = [t.name for t in ctx["traces"] if t.verdict == verdict]
        out.append(f"| {verdict} ({len(names)}) | {rule} | {', '.join(names)} |")
    return "\n".join(out)


def _block_eigenvalues(lin: LinearModel, block: tuple[str, ...]) -> np.ndarray:
    idx = [WIND_STATES.index(s) for s in block]
    return np.linalg.eigvals(lin.A[np.ix_(idx, idx)])


def eigenvalue_table(ctx: dict[str, Any]) -> str:
    """Eigenvalues of the lateral and longitudinal blocks (the heading adds one at 0)."""
    cols = ("written", "consistent", "exact")
    out = ["| block | seed as written | seed, consistent units | exact seed6 |",
           "|---|---|---|---|"]
    for label, block in (("lateral (beta, phi, Ps, Rs)", LATERAL_BLOCK),
                         ("longitudinal (VT, alpha, theta, Q)", LONGITUDINAL_BLOCK)):
        cells = [pairs(_block_eigenvalues(ctx[c], block)) for c in cols]
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    lat = [WIND_STATES.index(s) for s in (*LATERAL_BLOCK, "psi")]
    lon = [WIND_STATES.index(s) for s in LONGITUDINAL_BLOCK]
    for label, rows, cols_ in (("largest entry, lateral rows <- longitudinal states", lat, lon),
                               ("largest entry, longitudinal rows <- lateral states", lon, lat)):
        big = [float(np.max(np.abs(ctx[c].A[np.ix_(rows, cols_)]))) for c in cols]
        out.append(f"| {label} | " + " | ".join(num(b) for b in big) + " |")
    return "\n".join(out)


def polynomial_table(ctx: dict[str, Any]) -> str:
    """Eqs. 6.46-6.47 as written against np.poly of the sub-blocks, for the seed's A and exact A."""
    out = ["| block | A | polynomial | lambda^4 | lambda^3 | lambda^2 | lambda^1 | lambda^0 |",
           "|---|---|---|---|---|---|---|---|"]
    for k, (label, eq) in enumerate((("lateral", "eq. 6.46"), ("longitudinal", "eq. 6.47"))):
        for key, name in (("written", "seed as written"), ("consistent", "seed, consistent"),
                          ("exact", "exact seed6")):
            A = ctx[key].A
            for poly, what in ((seed_characteristic_polynomials(A)[k], eq),
                               (subblock_polynomials(A)[k], "np.poly of the block")):
                cells = " | ".join(num(float(c)) for c in poly)
                out.append(f"| {label} | {name} | {what} | {cells} |")
    return "\n".join(out)


def _modes_rows(title: str, lin: LinearModel) -> list[str]:
    rows = []
    for md in modal_analysis(lin):
        main = ", ".join(f"{s} {p:.2f}" for s, p in list(md.participation.items())[:3])
        damping = "-" if math.isnan(md.damping) else f"{md.damping:.3g}"
        tau = "-" if math.isinf(md.time_constant) else f"{md.time_constant:.3g}"
        rows.append(f"| {title} | {md.name} | {cplx(md.eigenvalue)} | {damping} | {tau} | "
                    f"{main} |")
    return rows


MODES_HEADER = ["| model | mode | eigenvalue 1/s | damping | time constant s | "
                "main states (participation) |", "|---|---|---|---|---|---|"]


def seed_modes_table(ctx: dict[str, Any]) -> str:
    """modal_analysis of the seed's model (consistent units) and of the exact seed6 Jacobian."""
    out = list(MODES_HEADER)
    out += _modes_rows("seed eqs. 6.43-6.50, consistent units", ctx["consistent"])
    out += _modes_rows("seed6 exact (seed-2006-verbatim)", ctx["exact"])
    return "\n".join(out)


def rigid6_modes_table(ctx: dict[str, Any]) -> str:
    """seed6 and rigid6 on the corrected vehicle, straight glide, delta_s = 0."""
    out = list(MODES_HEADER)
    out += _modes_rows("seed6 on warg-2006", ctx["warg_seed6"])
    out += _modes_rows("rigid6 on warg-2006", ctx["warg_rigid6"])
    return "\n".join(out)


def rigid6_point_table(ctx: dict[str, Any]) -> str:
    """The three straight glides side by side."""
    out = ["| model | VT0 m/s | alpha0 (body) deg | theta0 deg |", "|---|---|---|---|"]
    for key, label in (("exact", "seed6 on seed-2006-verbatim"),
                       ("warg_seed6", "seed6 on warg-2006"),
                       ("warg_rigid6", "rigid6 on warg-2006")):
        x0 = ctx[key].x0
        out.append(f"| {label} | {num(x0[0])} | {num(math.degrees(x0[2]))} | "
                   f"{num(math.degrees(x0[4]))} |")
    return "\n".join(out)


UNCONTROLLABLE = 1e-10


def _combination(w: np.ndarray, names: tuple[str, ...]) -> str:
    w = w / w[np.argmax(np.abs(w))]
    return " ".join(f"{c:+.3g} {n}" for c, n in zip(w, names, strict=True) if abs(c) > 1e-3)


def controllability_table(ctx: dict[str, Any]) -> str:
    """PBH test per eigenvalue: sigma_min([lambda I - A, B]) / sigma_max([A, B])."""
    out = ["| model | smallest PBH ratio | at eigenvalue | combination that no input moves |",
           "|---|---|---|---|"]
    for key, label in (("written", "seed as written"), ("consistent", "seed, consistent units"),
                       ("exact", "exact seed6"), ("warg_rigid6", "rigid6 on warg-2006")):
        lin = ctx[key]
        scale = float(np.linalg.svd(np.hstack([lin.A, lin.B]), compute_uv=False)[0])
        ev = np.linalg.eigvals(lin.A)
        ev = np.where(np.abs(ev) < 1e-9, 0.0, ev)
        best = (math.inf, 0j, "")
        for lam in np.unique(np.round(ev, 12)):
            M = np.hstack([lam * np.eye(lin.nx) - lin.A, lin.B.astype(complex)])
            U, sv, _ = np.linalg.svd(M)
            ratio = float(sv[-1] / scale)
            if ratio < best[0]:
                best = (ratio, complex(lam), _combination(np.real(U[:, -1]), lin.state_names)
                        if ratio < UNCONTROLLABLE else "none (controllable)")
        out.append(f"| {label} | {below(best[0], UNCONTROLLABLE)} | {cplx(best[1])} | "
                   f"{best[2]} |")
    # the linearized course angle atan2(vE, vN) of seed6, for comparison
    ex = ctx["exact"]
    z = ca.SX.sym("z", 9)  # [VT, beta, alpha, phi, theta, psi, ...] -> body velocity
    v_body = z[0] * ca.vertcat(ca.cos(z[2]) * ca.cos(z[1]), ca.sin(z[1]),
                               ca.sin(z[2]) * ca.cos(z[1]))
    v_ned = dcm_body_from_ned(z[3], z[4], z[5]).T @ v_body
    grad = np.asarray(ca.Function("course_gradient", [z], [ca.jacobian(
        ca.atan2(v_ned[1], v_ned[0]), z)])(ex.x0)).ravel()
    course = _combination(grad, ex.state_names)
    out.append(f"| (course angle of seed6, linearized) | | | {course} |")
    return "\n".join(out)


def tables() -> dict[str, str]:
    """Every table of the doc, by name, in the order it appears there."""
    ctx = context()
    return {
        "operating-point": operating_point_table(ctx),
        "elements": element_table(ctx),
        "corrections": legend_table(ctx),
        "verdicts": verdict_table(ctx),
        "eigenvalues": eigenvalue_table(ctx),
        "polynomials": polynomial_table(ctx),
        "controllability": controllability_table(ctx),
        "seed-modes": seed_modes_table(ctx),
        "rigid6-point": rigid6_point_table(ctx),
        "rigid6-modes": rigid6_modes_table(ctx),
    }


def update(path: Path) -> None:
    """Replace, in a markdown file, the table after each ``<!-- table: NAME -->`` marker."""
    lines = path.read_text(encoding="utf-8").splitlines()
    new = tables()
    out: list[str] = []
    i = 0
    while i < len(lines):
        out.append(lines[i])
        m = re.fullmatch(r"<!-- table: (\S+) -->", lines[i].strip())
        i += 1
        if m and m.group(1) in new:
            while i < len(lines) and lines[i].startswith("|"):
                i += 1  # drop the old table
            out.extend(new.pop(m.group(1)).splitlines())
    if new:
        raise SystemExit(f"{path}: no marker for tables {sorted(new)}")
    path.write_text("\n".join(out) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", type=Path, metavar="MD",
                        help="rewrite the tables of this file in place (docs/linearization.md)")
    args = parser.parse_args()
    if args.update is not None:
        update(args.update)
        return
    print(f"<!-- generated by: {COMMAND} -->")
    for name, text in tables().items():
        print(f"\n<!-- table: {name} -->")
        print(text)


if __name__ == "__main__":
    main()
