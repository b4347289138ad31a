"""Physics checks of the 9-DOF two-body formulation ``ninedof``."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from mpc_parafoil import ModelOptions, build_model, load_vehicle
from mpc_parafoil.analysis.linearize import linearize, linearize_ninedof
from mpc_parafoil.analysis.trim import trim, trim_ninedof
from mpc_parafoil.errors import ModelError, SimulationError, TrimError, VehicleError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.dynamics.joint import two_body
from mpc_parafoil.model.dynamics.ninedof import (
    NINEDOF_STATE_NAMES,
    auxiliary_function,
    from_rigid6,
    to_rigid6,
)
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.simulation.simulate import ControlSchedule, Simulator, release_state
from mpc_parafoil.simulation.trajectory import Trajectory


def simulate_ninedof(model: ParafoilModel, x0: np.ndarray,
                     segments: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),),
                     t_final: float = 60.0, dt: float = 0.01) -> Trajectory:
    """An open-loop run of any model on the one Simulator: piecewise-constant inputs, still
    air, no stall or ground stop."""
    return Simulator(model, dt=dt, stall_airspeed=0.0).run(
        x0, ControlSchedule.steps(*segments), None, t_final=t_final, stop_altitude=None)

VEHICLES = ["warg-2006", "snowflake"]
# trim of ninedof (free ball joint, yaw spring) against rigid6 of the same vehicle: the payload
# hangs along its own load instead of being held at the rigid attitude
TRIM_TOL = {"airspeed_rel": 0.01, "alpha_deg": 0.25, "glide_rel": 0.02, "sink_rel": 0.02}
# a stiff joint: 3000 N m/rad in roll and pitch, 300 in yaw (the payload's yaw inertia of
# warg-2006 is 0.007 kg m^2; stiffer needs a smaller RK4 step)
# damping light enough that the joint modes of the 3.78 kg payload box stay inside RK4 at 5 ms
STIFF = {"stiffness": (3000.0, 3000.0, 300.0), "damping": (10.0, 10.0, 2.0)}
STIFF_TOL = {"position": 1e-3, "angle": 1e-3, "velocity": 1e-2, "rate": 3e-2}


def _ninedof(name: str, **joint: tuple[float, float, float]) -> ParafoilModel:
    veh = load_vehicle(name)
    if joint:
        assert veh.joint is not None
        veh = veh.replace(joint=dataclasses.replace(veh.joint, **joint))
    return build_model(veh, "ninedof")


@pytest.fixture(scope="module")
def warg9() -> ParafoilModel:
    return _ninedof("warg-2006")


def _aux(model: ParafoilModel, x: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
    f = auxiliary_function(model)
    out = f.map(len(x))(x.T, u.T, np.zeros((3, len(x))))
    return {name: np.asarray(v).T for name, v in zip(f.name_out(), out, strict=True)}


def _no_aero(veh: Vehicle, apparent_mass: bool) -> Vehicle:
    """Aerodynamics off: zero coefficients and payload drag (optionally no apparent mass)."""
    zero = {f.name: 0.0 for f in dataclasses.fields(veh.aero) if f.name != "convention"}
    changes = {"aero": dataclasses.replace(veh.aero, **zero),
               "payload": dataclasses.replace(veh.payload, drag_area=0.0)}
    if not apparent_mass:
        changes["apparent_mass"] = dataclasses.replace(
            veh.apparent_mass, k_a=0.0, k_b=0.0, k_c=0.0, k_ia=0.0, k_ib=0.0, k_ic=0.0)
    return veh.replace(**changes)


def _tumbling_state(veh: Vehicle, altitude: float = 0.0) -> np.ndarray:
    x = from_rigid6([0.0, 0.0, altitude, 0.1, -0.05, 0.3, 8.0, 0.5, 2.0, 0.05, -0.1, 0.1], veh)
    x[12:15] += [0.2, -0.15, 0.3]
    x[15:18] += [-0.3, 0.3, 0.4]
    return x


# ---------------------------------------------------------------------------------- interface
def test_model_has_the_shared_interface(warg9: ParafoilModel) -> None:
    assert warg9.formulation == "ninedof" and warg9.nx == 18 and warg9.nu == 2
    assert warg9.state_names == NINEDOF_STATE_NAMES
    assert warg9.state_names[:12] == build_model(warg9.vehicle, "rigid6").state_names
    assert warg9.dynamics.name_in() == ["x", "u", "wind"]
    assert warg9.dynamics.name_out() == ["xdot"]
    assert warg9.air_data.name_out() == ["airspeed", "alpha", "beta"]
    assert warg9.state_lower.shape == warg9.state_upper.shape == (18,)
    assert warg9.state_upper[warg9.state_index("theta_p")] == pytest.approx(np.deg2rad(85.0))
    with pytest.raises(ModelError, match=r"x: expected 18 elements, got 12"):
        warg9.xdot(np.zeros(12))
    with pytest.raises(ModelError, match=r"expected one of \['rigid6', 'seed6'\] or the two-body"):
        build_model(warg9.vehicle, "tendof")


def test_rigid6_state_maps_there_and_back(warg9: ParafoilModel) -> None:
    veh = warg9.vehicle
    x6 = np.array([3.0, -2.0, 80.0, 0.2, -0.1, 0.7, 8.0, 0.5, 2.5, 0.1, -0.05, 0.2])
    for body in ("payload", "canopy"):
        np.testing.assert_allclose(to_rigid6(from_rigid6(x6, veh), veh, body), x6, atol=1e-12,
                                   err_msg=f"round trip through {body}")
    x9 = from_rigid6(x6, veh)
    tb = two_body(veh)
    # the joint sits at r_J from the mass centre, in the rotated body axes
    c_bi = np.asarray(ca.DM(dcm_body_from_ned(*x6[3:6])))
    offset = c_bi.T @ tb.joint
    np.testing.assert_allclose(x9[:3] - x6[:3], offset * [1, 1, -1], atol=1e-12)
    with pytest.raises(ModelError, match=r"x9: expected 18 finite values, got 12"):
        to_rigid6(x6, veh)
    with pytest.raises(ModelError, match=r"body: expected 'payload' or 'canopy'"):
        to_rigid6(x9, veh, "riser")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match=r"x6: expected 12 finite values"):
        from_rigid6(x9, veh)


def test_mass_split_adds_up_to_the_vehicle() -> None:
    for name in VEHICLES:
        veh = load_vehicle(name)
        tb = two_body(veh)
        m = tb.canopy_mass + tb.payload_mass
        assert m == pytest.approx(veh.mass.mass, rel=1e-14)
        np.testing.assert_allclose(tb.canopy_mass * tb.canopy_cg + tb.payload_mass * tb.payload_cg,
                                   0.0, atol=1e-14, err_msg="mass centre moved")
        J = tb.canopy_inertia + tb.payload_inertia
        for mass, r in ((tb.canopy_mass, tb.canopy_cg), (tb.payload_mass, tb.payload_cg)):
            J = J + mass * (r @ r * np.eye(3) - np.outer(r, r))
        np.testing.assert_allclose(J, veh.mass.inertia_matrix, atol=1e-14)
    snow = two_body(load_vehicle("snowflake"))
    np.testing.assert_allclose(snow.payload_cg, [0.0, 0.0, 0.1], atol=1e-15,
                               err_msg="snowflake's payload mass centre is its published point")


# ------------------------------------------------------------------------------- trim, modes
@pytest.mark.parametrize("name", VEHICLES)
def test_trim_matches_rigid6(name: str) -> None:
    model = _ninedof(name)
    t9 = trim_ninedof(model, 0.0)
    t6 = trim(build_model(model.vehicle, "rigid6"), 0.0)
    assert t9.residual < 1e-9
    assert t9.airspeed == pytest.approx(t6.airspeed, rel=TRIM_TOL["airspeed_rel"])
    assert np.rad2deg(abs(t9.alpha - t6.alpha)) < TRIM_TOL["alpha_deg"]
    assert t9.glide_ratio == pytest.approx(t6.glide_ratio, rel=TRIM_TOL["glide_rel"])
    assert t9.sink_rate == pytest.approx(t6.sink_rate, rel=TRIM_TOL["sink_rel"])
    # free ball joint: the payload load (weight and drag at its mass centre) passes through C,
    # so the joint force is a pure pull along the payload's z axis, equal to that load
    aux = _aux(model, t9.x[None, :], t9.u[None, :])
    force = aux["joint_force"][0]
    assert abs(force[0]) < 1e-9 * abs(force[2]) and abs(force[1]) < 1e-9 * abs(force[2])
    tb = two_body(model.vehicle)
    if model.vehicle.payload.drag_area == 0.0:
        assert force[2] == pytest.approx(-tb.payload_mass * model.vehicle.environment.gravity,
                                         rel=1e-12)
        np.testing.assert_allclose(t9.x[12:14], 0.0, atol=1e-12, err_msg="payload not plumb")
    else:  # the drag of the sinking payload carries part of its weight
        assert -tb.payload_mass * model.vehicle.environment.gravity < force[2] < 0.0


def test_steady_turn_matches_rigid6(warg9: ParafoilModel) -> None:
    t9 = trim_ninedof(warg9, 0.2, 0.3)
    t6 = trim(build_model(warg9.vehicle, "rigid6"), 0.2, 0.3)
    assert t9.turn_rate > 0.0
    assert t9.turn_rate == pytest.approx(t6.turn_rate, rel=0.01)
    assert t9.airspeed == pytest.approx(t6.airspeed, rel=0.01)
    with pytest.raises(TrimError, match=r"delta_s: expected a value in \[0.0, 1.0\], got 1.5"):
        trim_ninedof(warg9, 1.5)


def test_settles_from_release_to_the_trim(warg9: ParafoilModel) -> None:
    """Released rigid (relative attitude zero), the payload swings and settles to the trim."""
    run = simulate_ninedof(warg9, from_rigid6(release_state(500.0), warg9.vehicle),
                           t_final=90.0)
    rel = _aux(warg9, run.x, run.u)["relative_angles"]
    assert np.max(np.abs(rel[run.t < 20.0, 1])) > np.deg2rad(1.0), "no swing to settle"
    tail = run.t > 80.0
    assert np.max(np.ptp(rel[tail], axis=0)) < 1e-3, "relative attitude still moving"
    t9 = trim_ninedof(warg9, 0.0)
    np.testing.assert_allclose(run.x[-1, 3:], t9.x[3:], atol=2e-3,
                               err_msg="settled glide is not the trim")


def test_linear_modes_are_stable_and_stiff_joint_recovers_rigid6() -> None:
    free = _ninedof("warg-2006")
    lam = np.linalg.eigvals(linearize_ninedof(free, trim_ninedof(free, 0.0)).A)
    assert lam.real.max() < 1e-9
    stiff = _ninedof("warg-2006", **STIFF)
    t9 = trim_ninedof(stiff, 0.0)
    lam9 = np.linalg.eigvals(linearize_ninedof(stiff, t9).A)
    rigid = build_model(stiff.vehicle, "rigid6")
    t6 = trim(rigid, 0.0)
    np.testing.assert_allclose(to_rigid6(t9.x, stiff.vehicle)[3:], t6.x[3:], atol=1e-3)
    assert t9.alpha == pytest.approx(t6.alpha, abs=1e-5)
    for lam6 in np.linalg.eigvals(linearize(rigid, t6).A):
        if abs(lam6) > 50.0:
            continue  # the fast yaw subsidence moves with the finite yaw spring
        nearest = lam9[np.argmin(np.abs(lam9 - lam6))]
        assert abs(nearest - lam6) < 0.01 * max(1.0, abs(lam6)), (lam6, nearest)


# ------------------------------------------------------------------------------ trajectories
def test_stiff_joint_transients_match_rigid6() -> None:
    stiff = _ninedof("warg-2006", **STIFF)
    rigid = build_model(stiff.vehicle, "rigid6")
    x6 = trim(rigid, 0.0).x
    segments = ((0.0, 0.0, 0.0), (2.0, 0.5, 0.0), (6.0, 0.5, 0.4))
    r6 = simulate_ninedof(rigid, x6, segments, t_final=20.0, dt=0.005)
    r9 = simulate_ninedof(stiff, from_rigid6(x6, stiff.vehicle), segments, t_final=20.0, dt=0.005)
    every = 4  # samples compared (20 ms apart)
    mapped = np.array([to_rigid6(x, stiff.vehicle) for x in r9.x[::every]])
    err = np.abs(mapped - r6.x[::every]).max(axis=0)
    for key, sl in (("position", slice(0, 3)), ("angle", slice(3, 6)),
                    ("velocity", slice(6, 9)), ("rate", slice(9, 12))):
        assert err[sl].max() < STIFF_TOL[key], f"{key}: {err[sl]}"
    assert np.ptp(r6.x[:, 5]) > 1.0, "the run did not turn"


def test_joint_constraint_holds_along_a_trajectory(warg9: ParafoilModel) -> None:
    """Each body's mass centre, moved by its own velocity, keeps its link end on the other's."""
    segments = ((0.0, 0.0, 0.0), (5.0, 0.3, 0.5), (15.0, 0.0, -0.5))
    run = simulate_ninedof(warg9, from_rigid6(release_state(500.0), warg9.vehicle), segments,
                           t_final=30.0)
    aux = _aux(warg9, run.x, run.u)
    tb = two_body(warg9.vehicle)
    ends = []
    for body, eul, rho in (("canopy", slice(3, 6), tb.canopy_cg - tb.joint),
                           ("payload", slice(12, 15), tb.payload_cg - tb.joint)):
        cg = aux[f"{body}_cg"][0] + cumulative_simpson(aux[f"{body}_cg_velocity"], x=run.t,
                                                       axis=0, initial=0.0)
        c_bi = [np.asarray(ca.DM(dcm_body_from_ned(*e))) for e in run.x[:, eul]]
        ends.append(cg - np.array([c.T @ rho for c in c_bi]) * [1, 1, -1])
    gap = np.linalg.norm(ends[0] - ends[1], axis=1)
    travel = np.linalg.norm(run.x[-1, :3] - run.x[0, :3])
    assert travel > 100.0
    assert gap.max() < 5e-5, f"link ends drift apart by {gap.max():.2e} m over {travel:.0f} m"
    np.testing.assert_allclose(ends[1], run.x[:, :3], atol=5e-5)


# ------------------------------------------------------------------------------------ energy
def test_energy_is_conserved_without_aerodynamics() -> None:
    veh = _no_aero(load_vehicle("warg-2006"), apparent_mass=False)
    assert veh.joint is not None
    veh = veh.replace(joint=dataclasses.replace(veh.joint, stiffness=(2.0, 3.0, 0.47),
                                                damping=(0.0, 0.0, 0.0)))
    model = build_model(veh, "ninedof")
    x0 = _tumbling_state(veh)
    drift = []
    for dt in (0.01, 0.005):
        run = simulate_ninedof(model, x0, t_final=4.0, dt=dt)
        energy = _aux(model, run.x, run.u)["energy"].ravel()
        drift.append(np.max(np.abs(energy - energy[0])))
    kinetic_scale = 0.5 * veh.mass.mass * (9.81 * 4.0) ** 2
    assert drift[0] < 1e-7 * kinetic_scale, drift
    assert drift[0] / drift[1] > 8.0, f"RK4 energy error does not converge: {drift}"


@pytest.mark.parametrize("name", VEHICLES)
def test_power_balance_with_apparent_mass(name: str) -> None:
    """dE/dt of kinetic (bodies + apparent mass) + potential + spring energy, along the flow."""
    base = _no_aero(load_vehicle(name), apparent_mass=True)
    assert base.joint is not None
    rng = np.random.default_rng(11)
    x = ca.SX.sym("x", 18)
    for damping, munk in (((0.0, 0.0, 0.0), True), ((0.2, 0.3, 0.05), True)):
        veh = base.replace(joint=dataclasses.replace(base.joint, stiffness=(2.0, 3.0, 0.47),
                                                     damping=damping))
        model = build_model(veh, "ninedof", ModelOptions(munk_moment=munk))
        energy = auxiliary_function(model)(x, ca.DM.zeros(2), ca.DM.zeros(3))[1]
        power = ca.Function("p", [x], [ca.jacobian(energy, x) @ model.dynamics(x, 0, 0)])
        rel_rates = ca.Function("a", [x], [ca.jacobian(
            auxiliary_function(model)(x, 0, 0)[2], x) @ model.dynamics(x, 0, 0)])
        for _ in range(5):
            x0 = _tumbling_state(veh, 100.0)
            x0[[3, 4, 12, 13]] += rng.normal(0, 0.1, 4)
            x0[[9, 10, 11, 15, 16, 17]] += rng.normal(0, 0.3, 6)
            a_dot = np.asarray(rel_rates(x0)).ravel()
            expected = -float(a_dot @ (np.array(damping) * a_dot))
            assert float(power(x0)) == pytest.approx(expected, abs=1e-9 * 1e3)
        if any(damping):
            assert expected < 0.0


# ------------------------------------------------------------------------- derivatives, wind
def test_jacobians_match_central_differences(warg9: ParafoilModel) -> None:
    x, u, w = ca.SX.sym("x", 18), ca.SX.sym("u", 2), ca.SX.sym("w", 3)
    f = warg9.dynamics(x, u, w)
    jac = ca.Function("J", [x, u, w], [ca.jacobian(f, x), ca.jacobian(f, u), ca.jacobian(f, w)])
    x0 = trim_ninedof(warg9, 0.3, 0.2).x.copy()
    x0[[12, 13, 14]] += [0.04, -0.03, 0.06]
    x0[[15, 16, 17]] += [0.1, -0.1, 0.2]
    u0, w0 = np.array([0.3, 0.2]), np.array([1.5, -2.0, 0.3])
    exact = [np.asarray(m) for m in jac(x0, u0, w0)]
    for k, (arg, exact_k) in enumerate(zip((x0, u0, w0), exact, strict=True)):
        fd = np.zeros_like(exact_k)
        for j in range(arg.size):
            h = 1e-6 * max(1.0, abs(arg[j]))
            args_p = [x0.copy(), u0.copy(), w0.copy()]
            args_m = [x0.copy(), u0.copy(), w0.copy()]
            args_p[k][j] += h
            args_m[k][j] -= h
            fd[:, j] = (warg9.xdot(*args_p) - warg9.xdot(*args_m)) / (2 * h)
        scale = np.abs(exact_k).max()
        np.testing.assert_allclose(fd, exact_k, atol=1e-6 * scale, rtol=0,
                                   err_msg=f"Jacobian block {k}")


def test_uniform_wind_is_galilean(warg9: ParafoilModel) -> None:
    x = trim_ninedof(warg9, 0.2, 0.3).x.copy()
    x[12:18] += [0.05, -0.04, 0.1, 0.1, -0.2, 0.3]
    wind = np.array([2.0, -1.5, 0.4])
    w_c = np.asarray(ca.DM(dcm_body_from_ned(*x[3:6]))) @ (wind * [1, 1, -1])
    xw = x.copy()
    xw[6:9] += w_c  # same air-relative motion
    calm, windy = warg9.xdot(x, (0.3, 0.2)), warg9.xdot(xw, (0.3, 0.2), wind)
    expected = calm.copy()
    expected[:3] += wind
    expected[6:9] -= np.cross(x[9:12], w_c)  # body-axes derivative of the carried wind
    np.testing.assert_allclose(windy, expected, atol=1e-11)
    assert warg9.air(xw, wind) == pytest.approx(warg9.air(x))


# -------------------------------------------------------------------------------- validation
def test_default_joint_when_the_section_is_absent() -> None:
    snow = load_vehicle("snowflake").replace(joint=None)
    tb = two_body(snow)
    assert tb.canopy_mass == pytest.approx(2.2 * 0.1 / 1.3, rel=1e-14)
    np.testing.assert_allclose(tb.joint, snow.payload.position)
    model = build_model(snow, "ninedof")
    t6 = trim(build_model(snow, "rigid6"), 0.0)
    # the payload hangs at the joint: the rigid trim is already a ninedof equilibrium
    xd = model.xdot(from_rigid6(t6.x, snow))
    np.testing.assert_allclose(xd[3:], 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"canopy_mass": -0.1}, r"^joint\.canopy_mass: expected a non-negative value in kg"),
        ({"canopy_mass": 5.0}, r"^joint\.canopy_mass: expected less than mass\.mass = 4\.0 kg"),
        ({"canopy_mass": 1.0}, r"^joint: expected the payload inertia .* positive definite"),
        ({"canopy_inertia": ((1.0, 0.1, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))},
         r"^joint\.canopy_inertia: expected a symmetric"),
        ({"canopy_inertia": ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))},
         r"^joint\.canopy_inertia: expected a positive semi-definite"),
        ({"stiffness": (0.0, -1.0, 0.47)}, r"^joint\.stiffness\[1\]: expected a non-negative"),
        ({"damping": (0.0, 0.0, float("nan"))}, r"^joint\.damping\[2\]: expected a finite"),
    ],
    ids=["mass-negative", "mass-all", "payload-inertia", "asymmetric", "indefinite",
         "stiffness-negative", "damping-nan"],
)
def test_bad_joint_raises(changes: dict, pattern: str) -> None:
    veh = load_vehicle("warg-2006")
    assert veh.joint is not None
    with pytest.raises(VehicleError, match=pattern):
        build_model(veh.replace(joint=dataclasses.replace(veh.joint, **changes)), "ninedof")


def test_helpers_reject_other_models_and_bad_runs(warg9: ParafoilModel) -> None:
    rigid = build_model(warg9.vehicle, "rigid6")
    with pytest.raises(ModelError, match=r"model: expected formulation 'ninedof', got 'rigid6'"):
        auxiliary_function(rigid)
    with pytest.raises(ModelError, match=r"trim: expected a trim of ninedof"):
        linearize_ninedof(warg9, trim(rigid, 0.0))
    x9 = from_rigid6(release_state(100.0), warg9.vehicle)
    with pytest.raises(SimulationError, match=r"dt: expected a positive step in s, got 0.0"):
        simulate_ninedof(warg9, x9, dt=0.0)
