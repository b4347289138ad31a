"""The seed's hand linearization (section 6.3) against the exact Jacobian of seed6.

Exact values always come from CasADi (``linearize``), never from the closed form under test, so
that a documented mismatch that stops being one fails here (docs/linearization.md).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil import ModelError, ModelOptions, build_model, load_vehicle, trim
from mpc_parafoil.analysis.linearize import WIND_STATES, linearize
from mpc_parafoil.analysis.seed_linear import (
    AGREE_RTOL,
    CLOSE_RTOL,
    CORRECTIONS,
    LATERAL_BLOCK,
    LONGITUDINAL_BLOCK,
    SEED_A_PATTERN,
    SEED_B_PATTERN,
    ZERO_ATOL,
    seed6_closed_form,
    seed_analytic_linearization,
    seed_characteristic_polynomials,
    subblock_polynomials,
    trace_seed_elements,
)
from mpc_parafoil.model.apparent_mass import lissaman_brown

ROOT = Path(__file__).resolve().parents[1]
# closed form against CasADi: relative to max(1, |entry|); entries go up to ~3e3
CLOSED_FORM_RTOL = 1e-9
# identities that hold to rounding (kinematics, polynomial algebra)
ROUNDING_RTOL = 1e-12

# docs/linearization.md, table "elements": the verdict of every element (seed-2006-verbatim,
# seed6, delta_s = 0) and the corrections that explain it, in order
DOCUMENTED: dict[str, tuple[str, tuple[str, ...]]] = {
    "A11": ("close", ("D-coef", "M-drag", "M-am")),
    "A13": ("wrong", ("M-drag", "M-am")),
    "A15": ("close", ("M-am",)),
    "A18": ("wrong", ("M-am",)),
    "A21": ("wrong", ("D-drag",)),
    "A22": ("wrong", ("M-body",)),
    "A24": ("wrong", ("D-sign",)),
    "A27": ("wrong", ("M-am",)),
    "A29": ("wrong", ("D-sign", "M-am")),
    "A31": ("wrong", ("D-coef", "M-drag", "M-am")),
    "A33": ("wrong", ("M-drag", "M-am")),
    "A35": ("close", ("M-am",)),
    "A38": ("wrong", ("D-Q", "M-am")),
    "A47": ("close", ("P-rates",)),
    "A49": ("wrong", ("P-rates",)),
    "A58": ("agrees", ()),
    "A67": ("wrong", ("P-rates",)),
    "A69": ("close", ("P-rates",)),
    "A72": ("wrong", ("M-jxz", "D-proj", "P-munk", "M-munk")),
    "A74": ("wrong", ("D-pend",)),
    "A77": ("wrong", ("P-rates",)),
    "A79": ("wrong", ("D-S", "D-rate", "M-jxz", "D-proj", "P-rates")),
    "A81": ("wrong", ("D-S", "D-coef", "D-Jy")),
    "A83": ("wrong", ("D-S", "D-Jy")),
    "A85": ("wrong", ("D-pend",)),
    "A92": ("wrong", ("M-jxz", "D-proj", "P-munk", "M-munk")),
    "A94": ("wrong", ("D-pend",)),
    "A97": ("wrong", ("P-rates",)),
    "A99": ("wrong", ("D-S", "D-rate", "M-jxz", "D-proj", "P-rates")),
    "B11": ("wrong", ("M-drag", "M-am")),
    "B31": ("wrong", ("D-VT", "M-drag", "M-am")),
    "B72": ("wrong", ("D-S", "M-jxz", "D-proj")),
    "B81": ("wrong", ("D-S", "D-Jy")),
    "B92": ("wrong", ("D-S", "M-jxz", "D-proj")),
}


def _entry(A: np.ndarray, B: np.ndarray, name: str) -> float:
    mat = A if name[0] == "A" else B
    return float(mat[int(name[1]) - 1, int(name[2]) - 1])


def _rel(seed: float, exact: float) -> float:
    if abs(exact) <= ZERO_ATOL:
        return 0.0 if abs(seed) <= ZERO_ATOL else math.inf
    return abs(seed - exact) / abs(exact)


@pytest.fixture(scope="module")
def glide(seed6):
    return trim(seed6, 0.0)


@pytest.fixture(scope="module")
def exact(seed6, glide):
    return linearize(seed6, glide, axes="wind")


@pytest.fixture(scope="module")
def seed_lin(seed_vehicle, glide):
    return {u: seed_analytic_linearization(seed_vehicle, glide, u)
            for u in ("as_written", "consistent")}


# --- the seed's model as written ---------------------------------------------------------------

@pytest.mark.parametrize("units", ["as_written", "consistent"])
def test_sparsity_is_that_of_eqs_6_43_and_6_44(seed_lin, units) -> None:
    lin = seed_lin[units]
    np.testing.assert_array_equal(lin.A != 0.0, SEED_A_PATTERN, err_msg=f"A pattern ({units})")
    np.testing.assert_array_equal(lin.B != 0.0, SEED_B_PATTERN, err_msg=f"B pattern ({units})")


def test_linear_model_fields(seed_lin, exact) -> None:
    lin = seed_lin["consistent"]
    assert lin.axes == "wind" and lin.state_names == WIND_STATES
    assert lin.input_names == ("delta_s", "delta_a")
    assert lin.meta["units"] == "consistent"
    assert_allclose(lin.E, np.zeros((9, 3)), err_msg="E")
    assert_allclose(lin.x0, exact.x0, rtol=0, atol=1e-12, err_msg="wind-axes operating point")


def test_some_formulas_by_hand(seed_vehicle, glide, seed_lin) -> None:
    """Three elements recomputed from the vehicle's raw numbers, as the seed would have."""
    v = seed_vehicle
    VT, th = seed_lin["as_written"].x0[[0, 4]]
    A, B, _, IA, _, IC = (float(x) for x in lissaman_brown(v, glide.alpha))
    m, g, rho, S, c = v.mass.mass, v.environment.gravity, v.environment.air_density, \
        v.canopy.area, v.canopy.chord
    z = -v.canopy.position[2]
    J = v.mass.inertia_matrix
    det = (J[0, 0] + IA + m * z**2) * (J[2, 2] + IC) - J[0, 2] ** 2
    lin = seed_lin["as_written"]
    assert_allclose(lin.A[0, 0], -rho * VT * S * v.aero.CD0 / (m + A), rtol=1e-14, err_msg="A11")
    assert_allclose(lin.A[1, 3], -m * g * math.cos(th) / ((m + B) * VT), rtol=1e-14,
                    err_msg="A24")
    assert_allclose(lin.A[7, 2], (J[1, 1] + m * z**2) / det * 0.5 * rho * VT**2 * c
                    * v.aero.Cm_alpha, rtol=1e-14, err_msg="A83 (per degree, as written)")
    ratio = seed_lin["consistent"].A[7, 2] / lin.A[7, 2]
    assert_allclose(ratio, 180.0 / math.pi, rtol=1e-14, err_msg="A83: degree to radian")


def test_units_identical_for_a_per_radian_vehicle(warg) -> None:
    tp = trim(build_model(warg, "seed6"), 0.0)
    a = seed_analytic_linearization(warg, tp, "as_written")
    b = seed_analytic_linearization(warg, tp, "consistent")
    assert_allclose(a.A, b.A, rtol=0, atol=0, err_msg="A")
    assert_allclose(a.B, b.B, rtol=0, atol=0, err_msg="B")


# --- what the seed gets right ------------------------------------------------------------------

def test_A58_agrees_with_the_exact_jacobian(seed_lin, exact) -> None:
    assert_allclose(seed_lin["consistent"].A[4, 7], exact.A[4, 7], rtol=ROUNDING_RTOL,
                    err_msg="A58 = d(theta_dot)/dQ")


def test_kinematic_rows_are_right_in_body_rates(seed_lin, seed6, glide) -> None:
    """Eqs. 6.33-6.35 are the exact Euler kinematics for body rates p, q, r; their only error is
    putting Ps, Rs in place of p, r (P-rates)."""
    body = linearize(seed6, glide, axes="body")
    i = {n: k for k, n in enumerate(body.state_names)}
    seed = seed_lin["consistent"].A
    for name, s, b in (("A47", seed[3, 6], body.A[i["phi"], i["p"]]),
                       ("A49", seed[3, 8], body.A[i["phi"], i["r"]]),
                       ("A58", seed[4, 7], body.A[i["theta"], i["q"]]),
                       ("A69", seed[5, 8], body.A[i["psi"], i["r"]])):
        assert_allclose(s, b, rtol=ROUNDING_RTOL, atol=1e-15, err_msg=name)


@pytest.mark.parametrize("name", ["A11", "A15", "A35", "A47", "A69"])
def test_close_entries_are_close_but_not_equal(seed_lin, exact, name) -> None:
    s = _entry(seed_lin["consistent"].A, seed_lin["consistent"].B, name)
    e = _entry(exact.A, exact.B, name)
    assert AGREE_RTOL < _rel(s, e) <= CLOSE_RTOL, f"{name}: seed {s:.6g}, exact {e:.6g}"


# --- documented mismatches stay mismatches -----------------------------------------------------

@pytest.mark.parametrize("name", [n for n, (v, _) in DOCUMENTED.items() if v == "wrong"])
def test_documented_wrong_entries_are_wrong(seed_lin, exact, name) -> None:
    s = _entry(seed_lin["consistent"].A, seed_lin["consistent"].B, name)
    e = _entry(exact.A, exact.B, name)
    assert _rel(s, e) > CLOSE_RTOL, f"{name}: seed {s:.6g}, exact {e:.6g} now agree within 10 %"


def test_documented_verdicts_and_corrections(seed_vehicle, glide) -> None:
    traces = {t.name: t for t in trace_seed_elements(seed_vehicle, glide)}
    assert set(traces) == set(DOCUMENTED), "elements listed in the doc"
    for name, (verdict, codes) in DOCUMENTED.items():
        t = traces[name]
        assert t.verdict == verdict, f"{name}: verdict {t.verdict}, documented {verdict}"
        assert tuple(c.code for c in t.corrections) == codes, f"{name}: corrections"


def test_every_nonzero_entry_is_explained(seed_vehicle, glide, seed_lin, exact) -> None:
    names = {t.name for t in trace_seed_elements(seed_vehicle, glide)}
    for mat, seed, ex in (("A", seed_lin["consistent"].A, exact.A),
                          ("B", seed_lin["consistent"].B, exact.B)):
        for i, j in zip(*np.nonzero((np.abs(ex) > ZERO_ATOL) | (seed != 0.0)), strict=True):
            assert f"{mat}{i + 1}{j + 1}" in names, f"{mat}{i + 1}{j + 1} has no explanation"


def test_chains_add_up(seed_vehicle, glide) -> None:
    for t in trace_seed_elements(seed_vehicle, glide):
        total = sum(c.delta for c in t.corrections)
        assert_allclose(t.consistent + total, t.exact, rtol=1e-12, atol=1e-12, err_msg=t.name)
        for c in t.corrections:
            assert CORRECTIONS[c.code] == (c.category, c.text), f"{t.name}: {c.code}"


CLOSED_CASES = [
    ("seed-2006-verbatim", 0.0, False),
    ("seed-2006-verbatim", 0.0, True),
    ("seed-2006-verbatim", 1.0, False),
    ("warg-2006", 0.0, False),
    ("warg-2006", 0.6, True),
]


@pytest.mark.parametrize(("vehicle", "ds", "munk"), CLOSED_CASES,
                         ids=[f"{v}-ds{d}-munk{m}" for v, d, m in CLOSED_CASES])
def test_closed_form_is_the_casadi_jacobian(vehicle, ds, munk) -> None:
    """The explanations are right: the last link of every chain is the exact Jacobian."""
    v = load_vehicle(vehicle)
    tp = trim(build_model(v, "seed6"), ds)
    # with the Munk moment seed6 has no glide (it diverges in pitch); linearize at the same point
    ex = linearize(build_model(v, "seed6", ModelOptions(munk_moment=munk)), tp, axes="wind")
    cf = seed6_closed_form(v, tp, munk_moment=munk)
    for name, a, b in (("A", cf.A, ex.A), ("B", cf.B, ex.B)):
        err = np.abs(a - b) / np.maximum(np.abs(b), 1.0)
        assert np.max(err) < CLOSED_FORM_RTOL, f"{name}: worst {np.max(err):.2e} at " \
            f"{np.unravel_index(np.argmax(err), err.shape)}"


# --- characteristic polynomials and eigenvalues ------------------------------------------------

@pytest.mark.parametrize("units", ["as_written", "consistent"])
def test_polynomials_6_46_6_47_are_those_of_the_seed_blocks(seed_lin, units) -> None:
    A = seed_lin[units].A
    for name, p, q in zip(("lateral 6.46", "longitudinal 6.47"),
                          seed_characteristic_polynomials(A), subblock_polynomials(A),
                          strict=True):
        assert_allclose(p, q, rtol=1e-10, atol=1e-12 * np.max(np.abs(q)), err_msg=name)


def test_polynomial_algebra_on_random_matrices_with_the_seed_pattern() -> None:
    rng = np.random.default_rng(20060401)
    for _ in range(20):
        A = np.where(SEED_A_PATTERN, rng.normal(size=(9, 9)), 0.0)
        for p, q in zip(seed_characteristic_polynomials(A), subblock_polynomials(A),
                        strict=True):
            assert_allclose(p, q, rtol=1e-10, atol=1e-12, err_msg="6.46/6.47 vs np.poly")


def test_polynomials_of_the_exact_A_need_the_entries_6_43_leaves_out(exact) -> None:
    """On the exact A, 6.46/6.47 are the polynomials of the blocks masked to the seed's pattern,
    not of the blocks themselves (A18, A38, A85, A27, A74, A77, A94, A97 are outside it)."""
    formula = seed_characteristic_polynomials(exact.A)
    masked = subblock_polynomials(np.where(SEED_A_PATTERN, exact.A, 0.0))
    true = subblock_polynomials(exact.A)
    for k, name in enumerate(("lateral", "longitudinal")):
        assert_allclose(formula[k], masked[k], rtol=1e-10, atol=1e-9, err_msg=name)
        assert np.max(np.abs(formula[k] - true[k]) / np.maximum(np.abs(true[k]), 1.0)) > 0.1, \
            f"{name}: 6.46/6.47 on the exact A now match np.poly"


def test_full_polynomial_is_heading_times_the_blocks(seed_lin) -> None:
    A = seed_lin["consistent"].A
    lat, lon = seed_characteristic_polynomials(A)
    assert_allclose(np.poly(A), np.polymul(np.polymul([1.0, 0.0], lat), lon), rtol=1e-9,
                    atol=1e-9 * np.max(np.abs(np.poly(A))), err_msg="6.45 x 6.46 x 6.47")


@pytest.mark.parametrize("units", ["as_written", "consistent"])
def test_seed_lateral_block_is_singular_and_uncontrollable(seed_lin, units) -> None:
    """Rows 7 and 9 are one bracket times two factors, so A99 A72 - A92 A79 = 0: a second zero
    pole (eq. 6.45 claims one) whose mode A92 Ps - A72 Rs no input moves."""
    lin = seed_lin[units]
    lat, _ = seed_characteristic_polynomials(lin.A)
    assert lat[4] == 0.0, "constant term of 6.46"
    w = np.zeros(9)
    w[6], w[8] = lin.A[8, 1], -lin.A[6, 1]
    assert_allclose(w @ lin.A, 0.0, atol=1e-9 * np.max(np.abs(lin.A)), err_msg="w A")
    assert_allclose(w @ lin.B, 0.0, atol=1e-9 * np.max(np.abs(lin.B)), err_msg="w B")
    assert int(np.sum(np.abs(lin.eigenvalues()) < 1e-9)) == 2, "two zero eigenvalues"


def _pbh_ratio_at_zero(A: np.ndarray, B: np.ndarray) -> float:
    sv = np.linalg.svd(np.hstack([-A, B]), compute_uv=False)
    return float(sv[-1] / sv[0])


def test_seed6_cannot_steer_its_course_but_rigid6_can(exact, warg) -> None:
    A = np.where(np.abs(exact.A) < ZERO_ATOL, 0.0, exact.A)
    assert _pbh_ratio_at_zero(A, exact.B) < 1e-10, "seed6: an uncontrollable zero mode"
    r6 = build_model(warg, "rigid6")
    lin = linearize(r6, trim(r6, 0.0), axes="wind")
    assert _pbh_ratio_at_zero(lin.A, lin.B) > 1e-6, "rigid6: controllable at zero"


def test_seed_model_is_unstable_where_seed6_is_not(seed_lin, exact) -> None:
    for units in ("as_written", "consistent"):
        assert np.max(seed_lin[units].eigenvalues().real) > 0.05, units
    assert np.max(exact.eigenvalues().real) < 1e-9, "seed6 straight glide"


def test_blocks_are_decoupled_one_way_in_the_seed_and_fully_in_seed6(seed_lin, exact) -> None:
    lat = [WIND_STATES.index(s) for s in (*LATERAL_BLOCK, "psi")]
    lon = [WIND_STATES.index(s) for s in LONGITUDINAL_BLOCK]
    seed = seed_lin["consistent"].A
    assert np.all(seed[np.ix_(lon, lat)] == 0.0), "longitudinal rows see no lateral state"
    assert seed[1, 0] != 0.0, "A21 couples beta to VT (one way)"
    assert np.max(np.abs(exact.A[np.ix_(lon, lat)])) < ZERO_ATOL
    assert np.max(np.abs(exact.A[np.ix_(lat, lon)])) < ZERO_ATOL


# --- validation --------------------------------------------------------------------------------

def test_rejects_unknown_units(seed_vehicle, glide) -> None:
    with pytest.raises(ModelError, match="units: expected 'as_written' or 'consistent'"):
        seed_analytic_linearization(seed_vehicle, glide, "degrees")  # type: ignore[arg-type]


def test_rejects_a_trim_of_another_vehicle(warg, glide) -> None:
    with pytest.raises(ModelError, match="expected a trim of vehicle 'warg-2006'"):
        seed_analytic_linearization(warg, glide)


def test_rejects_a_turn(warg) -> None:
    tp = trim(build_model(warg, "rigid6"), 0.0, 0.5)
    with pytest.raises(ModelError, match="expected a straight glide"):
        seed_analytic_linearization(warg, tp)


def test_traces_need_a_seed6_trim(warg) -> None:
    tp = trim(build_model(warg, "rigid6"), 0.0)
    with pytest.raises(ModelError, match="expected a trim of formulation 'seed6'"):
        trace_seed_elements(warg, tp)


@pytest.mark.parametrize("fn", [seed_characteristic_polynomials, subblock_polynomials],
                         ids=["seed", "np.poly"])
def test_polynomials_reject_a_wrong_shape(fn) -> None:
    with pytest.raises(ModelError, match=r"expected a \(9, 9\) wind-axes state matrix"):
        fn(np.zeros((4, 4)))


# --- the doc is the script's output ------------------------------------------------------------

def test_doc_tables_are_current() -> None:
    spec = importlib.util.spec_from_file_location("seed_linear_table",
                                                  ROOT / "docs" / "seed_linear_table.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    doc = (ROOT / "docs" / "linearization.md").read_text(encoding="utf-8")
    for name, table in module.tables().items():
        assert f"<!-- table: {name} -->\n{table}\n" in doc, \
            f"docs/linearization.md: table {name!r} differs from python docs/seed_linear_table.py"
    assert "## Reduced models" in doc
