"""Davison pole placement (seed section 6.5.1): placed poles, nonlinear closed loops, anti-windup,
design errors and settings validation.

Tolerances: closed-loop eigenvalues within 1e-6 * max(1, |p|) of the requested poles; the
nonlinear closed loops (rigid6 on warg-2006-seed-inertia, RK4 at 0.01 s, the law held over its
0.05 s) within 1e-3 rad of the references after the transient (t > 25 s of 40 s).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.signal
from numpy.testing import assert_allclose, assert_array_equal

from mpc_parafoil import SolverError, build_model, glide_polar, linearize, load_vehicle, trim
from mpc_parafoil.analysis.linearize import wind_axes_state
from mpc_parafoil.control.base import Fallback, SolveStatus
from mpc_parafoil.control.pole_placement import (
    LAT,
    LON,
    PolePlacement,
    PolePlacementSettings,
    alpha_for_glide_ratio,
    check_controllability,
    davison_gains,
    default_poles,
)
from mpc_parafoil.errors import ModelError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.simulation.simulate import Simulator

POLE_TOL = 1e-6
SS_TOL = 1e-3  # rad
T_END, T_SETTLED = 40.0, 25.0


@pytest.fixture(scope="module")
def rigid6():
    """warg-2006 with the seed's inertia: its separate real yaw and roll poles (-88.8, -18.8 at
    the design brake) are what the placement rules and the design errors below exercise; the
    default vehicle's own poles are checked in ``test_default_vehicle_keeps_its_lateral_pairs``."""
    return build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")


@pytest.fixture(scope="module")
def controller(rigid6) -> PolePlacement:
    return PolePlacement(rigid6)


def test_default_vehicle_keeps_its_lateral_pairs() -> None:
    """docs/controllers.md, default poles: on warg-2006 the roll-yaw and sideslip-spiral pairs
    are fast and damped enough to keep; the pitch pendulum (damping 0.48) and the phugoid get
    damping 0.8 at their own frequency; heading and the two integrators are placed."""
    ctrl = PolePlacement(build_model(load_vehicle("warg-2006"), "rigid6"))
    poles = np.array(ctrl.poles)
    open_loop = np.linalg.eigvals(ctrl.linear.A)
    kept = [lam for lam in open_loop if np.min(np.abs(poles - lam)) < 1e-9]
    assert len(kept) == 4 and all(abs(lam.imag) > 0 for lam in kept), kept
    pitch = open_loop[np.argmin(np.abs(open_loop - (-6.15 + 10.65j)))]
    raised = poles[np.argmin(np.abs(poles - pitch))]
    assert abs(raised) == pytest.approx(abs(pitch), rel=1e-9)
    assert -raised.real / abs(raised) == pytest.approx(0.8, abs=1e-9)


@pytest.fixture(scope="module")
def glide(rigid6):
    return trim(rigid6, 0.5)


@pytest.fixture(scope="module")
def sim(rigid6) -> Simulator:
    return Simulator(rigid6, dt=0.01)


def run_loop(ctrl: PolePlacement, sim: Simulator, x0: np.ndarray, alpha_ref: float,
             psi_ref: float, t_end: float = T_END) -> dict[str, np.ndarray]:
    """Closed loop on the nonlinear model: the law at its dt, the plant at the simulator's."""
    ctrl.reset()
    hold = round(ctrl.settings.dt / sim.dt)
    x = np.array(x0, dtype=float)
    rows, raw, sat, xi = [], [], [], []
    for k in range(round(t_end / ctrl.settings.dt)):
        res = ctrl.solve(x, alpha_ref, psi_ref)
        for _ in range(hold):
            x = sim.step(x, res.u, np.zeros(3))
        z = wind_axes_state(x)
        rows.append(((k + 1) * ctrl.settings.dt, z[2], z[5], *res.u))
        raw.append(res.info["u_unsaturated"])
        sat.append(res.info["saturated"])
        xi.append(res.info["xi"])
    out = np.array(rows)
    return {"t": out[:, 0], "alpha": out[:, 1], "psi": out[:, 2], "u": out[:, 3:],
            "u_raw": np.array(raw), "saturated": np.array(sat), "xi": np.array(xi)}


def assert_poles_equal(got: np.ndarray, want: np.ndarray, what: str) -> None:
    got_s = got[np.lexsort((got.imag, got.real))]
    want_s = np.asarray(want, dtype=complex)
    want_s = want_s[np.lexsort((want_s.imag, want_s.real))]
    err = np.abs(got_s - want_s) / np.maximum(1.0, np.abs(want_s))
    assert np.max(err) <= POLE_TOL, f"{what}: max relative pole error {np.max(err):.3g}"


# ---------------------------------------------------------------------- placement
@pytest.mark.parametrize("settings", [
    PolePlacementSettings(),
    PolePlacementSettings(structure="coupled"),
    PolePlacementSettings(bandwidth=0.8, damping=0.9),
    PolePlacementSettings(design_brake=0.2),
    PolePlacementSettings(structure="coupled", poles=(
        -80.0, -20.0, -12 + 12j, -12 - 12j, -1.5 + 1j, -1.5 - 1j, -1.0 + 0.5j, -1.0 - 0.5j,
        -0.6, -0.4 + 0.3j, -0.4 - 0.3j)),
], ids=["default", "coupled", "faster", "brake-0.2", "coupled-custom"])
def test_closed_loop_poles_are_the_requested_ones(rigid6, settings) -> None:
    ctrl = PolePlacement(rigid6, settings)
    assert_poles_equal(ctrl.closed_loop_poles(), ctrl.poles, "closed_loop_poles()")
    Aa, Ba = ctrl.augmented()
    ev = np.linalg.eigvals(Aa - Ba @ np.hstack([ctrl.K, ctrl.Ki]))
    assert_poles_equal(ev, ctrl.poles, "eig(A_aug - B_aug [K, Ki])")
    assert ctrl.K.shape == (2, 9) and ctrl.Ki.shape == (2, 2)


def test_default_poles_keep_fast_modes_and_damp_the_rest(controller) -> None:
    poles = np.array(default_poles(controller.linear))
    open_loop = np.linalg.eigvals(controller.linear.A)
    assert poles.size == 11
    kept = [lam for lam in open_loop if abs(lam) >= 0.5 and -lam.real / abs(lam) >= 0.6]
    assert len(kept) == 6, f"expected yaw, roll subsidence, pitch and roll pendulums, got {kept}"
    for lam in kept:
        assert np.min(np.abs(poles - lam)) < 1e-9, f"fast mode {lam} was moved"
    moved = [p for p in poles if np.min(np.abs(open_loop - p)) > 1e-6]
    assert len(moved) == 5  # phugoid pair, heading, two integrators
    for p in moved:
        assert -p.real / abs(p) >= 0.7 - 1e-12, f"placed pole {p}: damping below 0.7"
    assert np.all(poles.real < 0)


def test_decoupled_gains_are_block_diagonal(controller) -> None:
    Kfull = np.hstack([controller.K, controller.Ki])
    assert np.all(Kfull[0, list(LAT)] == 0.0) and np.all(Kfull[1, list(LON)] == 0.0)
    assert np.all(Kfull[0, list(LON)] != 0.0) and np.all(Kfull[1, list(LAT)] != 0.0)


def test_sampled_loop_is_stable_and_close_to_the_design(controller) -> None:
    rho = float(np.max(np.abs(controller.discrete_closed_loop_poles())))
    slowest = float(np.max(np.exp(controller.poles.real * controller.settings.dt)))
    assert rho < 1.0
    assert_allclose(rho, slowest, rtol=1e-3, err_msg="sampled spectral radius vs exp(p dt)")


def test_davison_gains_on_a_double_integrator() -> None:
    # x1' = x2, x2' = u, y = x1: char. poly of the loop s^3 + k2 s^2 + k1 s + ki = (s+1)(s+2)(s+3)
    K, Ki = davison_gains([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [-1, -2, -3])
    assert_allclose(K, [[11.0, 6.0]], rtol=1e-10, err_msg="K")
    assert_allclose(Ki, [[6.0]], rtol=1e-10, err_msg="Ki")


# ---------------------------------------------------------------------- nonlinear loops
@pytest.mark.parametrize("d_alpha, psi_ref", [
    (0.0, 0.3), (0.03, 0.0), (-0.03, 0.0), (0.02, -0.3),
], ids=["heading+0.3", "alpha+0.03", "alpha-0.03", "both"])
def test_nonlinear_steps_settle_without_steady_error(controller, sim, glide, d_alpha,
                                                     psi_ref) -> None:
    alpha_ref = float(controller.linear.x0[2]) + d_alpha
    out = run_loop(controller, sim, glide.x, alpha_ref, psi_ref)
    late = out["t"] > T_SETTLED
    e_alpha = np.max(np.abs(out["alpha"][late] - alpha_ref))
    e_psi = np.max(np.abs(out["psi"][late] - psi_ref))
    assert e_alpha < SS_TOL, f"alpha error after {T_SETTLED} s: {e_alpha:.3g} rad"
    assert e_psi < SS_TOL, f"psi error after {T_SETTLED} s: {e_psi:.3g} rad"
    assert not np.any(out["saturated"]), "a small step should not saturate"


def test_alpha_for_glide_ratio_gives_the_polar_glide(rigid6, controller, sim, glide) -> None:
    """Away from the design brake only the integrator removes the error of the linear model."""
    polar = glide_polar(rigid6)
    alpha_ref = alpha_for_glide_ratio(rigid6, 2.4, polar)
    brake = polar.brake_for_glide_ratio(2.4)
    assert_allclose(alpha_ref, wind_axes_state(trim(rigid6, brake).x)[2], rtol=1e-12)
    out = run_loop(controller, sim, glide.x, alpha_ref, 0.0, t_end=60.0)
    late = out["t"] > 45.0
    assert np.max(np.abs(out["alpha"][late] - alpha_ref)) < SS_TOL
    assert_allclose(out["u"][-1, 0], brake, atol=1e-3, err_msg="steady delta_s vs the polar")


def test_alpha_for_glide_ratio_errors(rigid6, seed6) -> None:
    with pytest.raises(ModelError, match="glide_ratio: expected a value in the feasible range"):
        alpha_for_glide_ratio(rigid6, 9.0)
    with pytest.raises(ModelError, match="polar: expected a polar of rigid6"):
        alpha_for_glide_ratio(rigid6, 2.4, glide_polar(seed6, [0.4, 0.5]))


def test_wind_is_removed_before_the_law(controller, glide) -> None:
    wind = np.array([4.0, -2.0, 0.5])  # NEU, m/s
    x = glide.x.copy()
    x[6:9] += np.asarray(dcm_body_from_ned(*x[3:6]), dtype=float) @ (wind * [1.0, 1.0, -1.0])
    controller.reset()
    res = controller.solve(x, controller.linear.x0[2], 0.0, wind=wind)
    assert_allclose(res.u, controller.linear.u0, atol=1e-9, err_msg="u at the trim in wind")
    controller.reset()
    res = controller.solve(x, controller.linear.x0[2], 0.0)
    assert np.max(np.abs(res.u - controller.linear.u0)) > 1e-2


def test_heading_error_is_wrapped(rigid6, controller, glide) -> None:
    e = [controller.solve(glide.x, 0.37, ref).info["error"][1] for ref in (0.3, 0.3 + 2 * np.pi)]
    assert_allclose(e[0], e[1], atol=1e-12, err_msg="wrapped heading error")
    raw = PolePlacement(rigid6, PolePlacementSettings(wrap_heading=False))
    assert_allclose(raw.solve(glide.x, 0.37, 0.3 + 2 * np.pi).info["error"][1], e[0] - 2 * np.pi,
                    atol=1e-12, err_msg="unwrapped heading error")


@pytest.mark.parametrize("heading", [0.0, 1.0, -2.5], ids=["north", "east-ish", "south-west"])
def test_step_result_and_reset(controller, glide, heading) -> None:
    """The first step after reset is bumpless at any heading (the design heading is taken)."""
    x = glide.x.copy()
    x[5] = heading
    controller.reset()
    res = controller.solve(x, controller.linear.x0[2] + 0.05, heading + 0.2)
    assert res.status is SolveStatus.NOT_AN_OPTIMIZER
    assert res.plan.shape == (1, 2) and res.u.shape == (2,)
    assert_allclose(res.u, controller.linear.u0, atol=1e-12, err_msg="bumpless first step")
    assert np.all(controller.xi != 0.0)
    controller.reset()
    assert np.all(controller.xi == 0.0)


# ---------------------------------------------------------------------- anti-windup
@pytest.fixture(scope="module")
def big_heading_step(rigid6, sim, glide):
    out = {}
    for aw in ("none", "conditional", "back_calculation"):
        ctrl = PolePlacement(rigid6, PolePlacementSettings(anti_windup=aw))
        out[aw] = run_loop(ctrl, sim, glide.x, float(ctrl.linear.x0[2]), 2.0)
    return out


@pytest.mark.parametrize("aw", ["conditional", "back_calculation"])
def test_anti_windup_bounds_the_integrator_and_the_overshoot(big_heading_step, aw) -> None:
    ref, none = big_heading_step[aw], big_heading_step["none"]
    assert np.any(ref["saturated"][:, 1]) and np.any(none["saturated"][:, 1]), \
        "the 2 rad step should saturate delta_a"
    excess = np.max(np.abs(ref["u_raw"][:, 1])) - 1.0
    excess_none = np.max(np.abs(none["u_raw"][:, 1])) - 1.0
    assert excess < 0.3 and excess_none > 0.9, (excess, excess_none)
    assert np.max(np.abs(ref["xi"][:, 1])) < np.max(np.abs(none["xi"][:, 1]))
    overshoot = np.max(ref["psi"]) - 2.0
    overshoot_none = np.max(none["psi"]) - 2.0
    assert overshoot < 0.25 * overshoot_none, (overshoot, overshoot_none)
    late = ref["t"] > 30.0
    assert np.max(np.abs(ref["psi"][late] - 2.0)) < SS_TOL


# ---------------------------------------------------------------------- design errors
def _poles(controller: PolePlacement, **changes: complex) -> tuple[complex, ...]:
    p = list(controller.poles)
    for k, v in changes.items():
        p[int(k[1:])] = v
    return tuple(p)


def _coupled_triple(rigid6) -> PolePlacementSettings:
    base = PolePlacement(rigid6, PolePlacementSettings(structure="coupled")).poles
    p = list(base)
    p[0] = p[1] = p[8] = -2.0  # replace -88.8, -18.8 and the real -0.625
    return PolePlacementSettings(structure="coupled", poles=tuple(p))


DESIGN_ERRORS = [
    ("seed6", lambda r, s, c: PolePlacement(s),
     r"uncontrollable mode at lambda = 0.*Davison's condition fails.*expected rank .* = 11, "
     r"got 10.*seed6 has no side force"),
    ("seed6-coupled", lambda r, s, c: PolePlacement(s, PolePlacementSettings(structure="coupled")),
     r"no input moves .*beta.*psi"),
    ("repeated-coupled", lambda r, s, c: PolePlacement(r, _coupled_triple(r)),
     r"expected no pole repeated more than rank B = 2 times .*got -2 3 times"),
    ("repeated-decoupled", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=_poles(c, p2=-0.7, p3=-0.7))),
     r"longitudinal block .*rank B = 1 times.*got -0.7 2 times"),
    ("too-few", lambda r, s, c: PolePlacement(r, PolePlacementSettings(poles=tuple(c.poles[:10]))),
     r"poles: expected 11 closed-loop poles .*got 10"),
    ("too-many", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=(*c.poles, -3.0))), r"poles: expected 11 closed-loop poles .*got 12"),
    ("right-half-plane", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=_poles(c, p4=0.2))), r"expected real parts < 0 .*got \['0.2'\]"),
    ("imaginary-axis", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=_poles(c, p9=2j, p10=-2j))), r"expected real parts < 0"),
    ("not-conjugate", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=_poles(c, p2=-1 + 1j, p3=-1 + 2j))), r"expected complex poles in conjugate pairs"),
    ("pair-split-over-blocks", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        poles=_poles(c, p4=-1 + 1j, p5=-1 - 1j))), r"longitudinal block .*conjugate pairs"),
    ("turn", lambda r, s, c: PolePlacement(r, linear=linearize(r, trim(r, 0.5, 0.3), "wind")),
     r"expected an equilibrium \(a straight glide\), got max \|xdot0\|"),
    ("body-axes", lambda r, s, c: PolePlacement(r, linear=linearize(r, trim(r, 0.5), "body")),
     r"expected a continuous model with states \['VT'"),
    ("box-outside-model", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        u_lower=(-0.5, -1.0))), r"u_lower, u_upper: expected a box within the model's"),
    ("design-input-on-limit", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        u_upper=(0.5, 1.0))), r"expected the design input \[0.5, 0.0\] inside the box"),
    ("sample-too-long", lambda r, s, c: PolePlacement(r, PolePlacementSettings(
        dt=0.5, bandwidth=2.0, back_calculation_gain=1.0)),
     r"expected a stable sampled loop at dt = 0.5 s, got spectral radius"),
    ("coupled-model-decoupled-design", lambda r, s, c: PolePlacement(r, linear=replace(
        c.linear, A=c.linear.A + 0.5 * np.outer(np.eye(9)[2], np.eye(9)[3]))),
     r"structure='decoupled': expected uncoupled .* use structure='coupled'"),
    ("default-poles-structure", lambda r, s, c: default_poles(c.linear, structure="diagonal"),
     r"default_poles: expected structure 'decoupled' or 'coupled'"),
    ("default-poles-axes", lambda r, s, c: default_poles(linearize(r, trim(r, 0.5), "body")),
     r"lin: expected a continuous model with states \['VT'"),
    ("davison-zero-at-origin", lambda r, s, c: davison_gains(
        [[-1, 0], [0, -2]], [[1], [1]], [[1, -2]], [-1, -2, -3]),
     r"Davison's condition fails: expected rank \[\[A, B\], \[C, 0\]\] = n \+ p = 3, got 2"),
    ("plant-uncontrollable", lambda r, s, c: check_controllability(
        [[-1, 0], [0, -2]], [[1], [0]], [[1, 1]]),
     r"the plant \(A, B\) itself is uncontrollable at lambda = -2 \(combination \+1 x1\)"),
    ("shapes", lambda r, s, c: check_controllability(np.eye(2), np.ones((3, 1)), np.ones((1, 2))),
     r"expected A \(n, n\), B \(n, m\), C \(p, n\)"),
]


@pytest.mark.parametrize("build, match", [(b, m) for _, b, m in DESIGN_ERRORS],
                         ids=[i for i, _, _ in DESIGN_ERRORS])
def test_design_errors(rigid6, seed6, controller, build, match) -> None:
    with pytest.raises(SolverError, match=match):
        build(rigid6, seed6, controller)


def test_place_poles_failure_is_wrapped(monkeypatch) -> None:
    def broken(*args, **kwargs):
        raise ValueError("The poles you've chosen can't be placed.")

    monkeypatch.setattr(scipy.signal, "place_poles", broken)
    with pytest.raises(SolverError, match=r"place_poles: expected the poles .* can't be placed"):
        davison_gains([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [-1, -2, -3])


# ---------------------------------------------------------------------- validation
SETTINGS_ERRORS = [
    ("dt-zero", {"dt": 0.0}, r"PolePlacementSettings.dt: expected a valid value"),
    ("dt-nan", {"dt": math.nan}, r"PolePlacementSettings.dt"),
    ("dt-bool", {"dt": True}, r"PolePlacementSettings.dt"),
    ("brake", {"design_brake": 1.5}, r"PolePlacementSettings.design_brake"),
    ("bandwidth", {"bandwidth": 0.0}, r"PolePlacementSettings.bandwidth"),
    ("damping-zero", {"damping": 0.0}, r"PolePlacementSettings.damping"),
    ("damping-above-1", {"damping": 1.2}, r"PolePlacementSettings.damping"),
    ("keep-damping", {"keep_damping": -0.1}, r"PolePlacementSettings.keep_damping"),
    ("gain-times-dt", {"back_calculation_gain": 30.0},
     r"PolePlacementSettings.back_calculation_gain"),
    ("gain-negative", {"back_calculation_gain": -1.0},
     r"PolePlacementSettings.back_calculation_gain"),
    ("rank-tol", {"rank_tol": 0.0}, r"PolePlacementSettings.rank_tol"),
    ("structure", {"structure": "diagonal"},
     r"PolePlacementSettings.structure: expected one of \['decoupled', 'coupled'\]"),
    ("anti-windup", {"anti_windup": "clamp"},
     r"PolePlacementSettings.anti_windup: expected one of \['conditional'"),
    ("wrap", {"wrap_heading": 1}, r"PolePlacementSettings.wrap_heading: expected a bool"),
    ("poles-list", {"poles": [-1.0] * 11}, r"PolePlacementSettings.poles: expected a tuple"),
    ("poles-nan", {"poles": (math.nan,) * 11}, r"PolePlacementSettings.poles"),
    ("poles-str", {"poles": ("-1",) * 11}, r"PolePlacementSettings.poles"),
    ("box-order", {"u_lower": (0.0, 1.0)}, r"u_lower, u_upper: expected two finite pairs"),
    ("box-shape", {"u_upper": (1.0,)}, r"u_lower, u_upper: expected two finite pairs"),
]


@pytest.mark.parametrize("kwargs, match", [(k, m) for _, k, m in SETTINGS_ERRORS],
                         ids=[i for i, _, _ in SETTINGS_ERRORS])
def test_settings_validation(kwargs, match) -> None:
    with pytest.raises(SolverError, match=match):
        PolePlacementSettings(**kwargs)


STEP_ERRORS = [
    ("x-short", {"x": np.zeros(9)}, r"x: expected 12 finite state values, got 9"),
    ("psi-bool", {"psi_ref": True}, r"psi_ref: expected a finite angle in rad"),
    ("alpha-str", {"alpha_ref": "0.3"}, r"alpha_ref: expected a finite angle in rad"),
    ("wind-shape", {"wind": (1.0, 2.0)}, r"wind: expected 3 finite values"),
]


@pytest.mark.parametrize("changes, match", [(c, m) for _, c, m in STEP_ERRORS],
                         ids=[i for i, _, _ in STEP_ERRORS])
def test_step_validation(controller, glide, changes, match) -> None:
    args = {"x": glide.x, "alpha_ref": 0.37, "psi_ref": 0.0, "wind": (0.0, 0.0, 0.0), **changes}
    with pytest.raises(SolverError, match=match):
        controller.solve(**args)


@pytest.mark.parametrize("changes", [{"x": np.full(12, np.nan)}, {"alpha_ref": math.nan},
                                     {"psi_ref": math.inf}, {"wind": (0.0, math.nan, 0.0)}],
                         ids=["x-nan", "alpha-nan", "psi-inf", "wind-nan"])
def test_non_finite_input_gives_the_counted_safe_command(controller, glide, changes) -> None:
    """Like the MPCs: the design trim's brakes, FAILED, SAFE_COMMAND, counted; the
    integrators untouched, and the next finite step is the law's again."""
    controller.reset()
    args = {"x": glide.x, "alpha_ref": 0.37, "psi_ref": 0.0, "wind": (0.0, 0.0, 0.0)}
    controller.solve(**args)
    xi, before = controller.xi.copy(), controller.fallbacks
    r = controller.solve(**{**args, **changes})
    assert r.status is SolveStatus.FAILED and r.fallback is Fallback.SAFE_COMMAND
    assert_allclose(r.u, np.clip(controller.linear.u0, controller.u_lower, controller.u_upper))
    assert controller.fallbacks == before + 1 and r.info["reason"] == "non-finite input"
    assert_array_equal(controller.xi, xi)
    ok = controller.solve(**args)
    assert ok.fallback is Fallback.NONE and ok.status is SolveStatus.NOT_AN_OPTIMIZER
