"""Physics checks of the corrected rigid-body formulation."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import build_model, simulate
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.apparent_mass import lissaman_brown
from mpc_parafoil.model.dynamics.rigid6 import apparent_mass_matrix, mass_matrix
from mpc_parafoil.model.vehicle import load_vehicle

VEHICLES = ["warg-2006", "snowflake"]  # the seed vehicle is too stiff for RK4 at 0.01 s


@pytest.fixture(scope="module", params=VEHICLES)
def model(request: pytest.FixtureRequest) -> ParafoilModel:
    return build_model(load_vehicle(request.param), "rigid6")


def test_symmetric_start_stays_symmetric(model: ParafoilModel, x_release: np.ndarray) -> None:
    traj = simulate(model, x_release, (0.3, 0.0), t_final=60.0)
    lateral = traj.x[:, [1, 3, 5, 7, 9, 11]]  # pE, phi, psi, v, p, r
    np.testing.assert_allclose(lateral, 0.0, atol=1e-12, err_msg="lateral states left zero")
    assert traj.air[:, 2].max() == 0.0 and traj.air[:, 2].min() == 0.0


def test_dynamics_do_not_depend_on_heading(model: ParafoilModel) -> None:
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = np.array([3.0, -2.0, 80.0, 0.2, -0.1, 0.0, 8.0, 0.5, 2.5, 0.1, -0.05, 0.2])
        x[3:5] += rng.normal(0, 0.05, 2)
        u = np.array([rng.uniform(0, 1), rng.uniform(-1, 1)])
        psi = rng.uniform(-np.pi, np.pi)
        xr = x.copy()
        xr[5] = psi
        a, b = model.xdot(x, u), model.xdot(xr, u)
        np.testing.assert_allclose(b[3:], a[3:], rtol=1e-12, atol=1e-12)
        rot = np.array([[np.cos(psi), -np.sin(psi)], [np.sin(psi), np.cos(psi)]])
        np.testing.assert_allclose(b[:2], rot @ a[:2], rtol=1e-12, atol=1e-12)
        assert b[2] == pytest.approx(a[2], rel=1e-12)


def test_uniform_wind_shifts_the_track_by_wind_times_time(model: ParafoilModel) -> None:
    x0 = np.array([0.0, 0.0, 500.0, 0.05, 0.0, 0.7, 7.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    wind = np.array([2.0, -1.5, 0.4])  # north, east, up, m/s
    c_bi = np.array(dcm_body_from_ned(*x0[3:6]))
    x0w = x0.copy()
    x0w[6:9] += c_bi @ np.array([wind[0], wind[1], -wind[2]])  # same air-relative start
    controls = lambda t, x: (0.2, 0.4 if t > 5.0 else 0.0)  # noqa: E731
    calm = simulate(model, x0, controls, t_final=40.0, stop_altitude=None)
    windy = simulate(model, x0w, controls, wind=wind, t_final=40.0, stop_altitude=None)
    drift = windy.x[:, :3] - calm.x[:, :3]
    np.testing.assert_allclose(drift, np.outer(calm.t, wind), atol=1e-5,
                               err_msg="ground track differs by more than wind * time")
    np.testing.assert_allclose(windy.x[:, 3:6], calm.x[:, 3:6], atol=1e-6)
    np.testing.assert_allclose(windy.x[:, 9:], calm.x[:, 9:], atol=1e-5)
    np.testing.assert_allclose(windy.air, calm.air, atol=1e-5)


@pytest.mark.parametrize("delta_s", [0.0, 0.5, 1.0], ids=lambda v: f"ds={v}")
@pytest.mark.parametrize("delta_a", [-1.0, -0.5, 0.0, 0.5, 1.0], ids=lambda v: f"da={v}")
def test_stable_at_10ms_over_the_input_box(delta_s: float, delta_a: float,
                                           x_release: np.ndarray) -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    traj = simulate(model, x_release, (delta_s, delta_a), t_final=90.0, dt=0.01)
    assert traj.status in ("completed", "ground")
    assert np.all(np.isfinite(traj.x))
    tail = traj.x[traj.t > traj.t[-1] - 10.0]
    # settled: body velocities and rates constant over the last 10 s
    steady = np.broadcast_to(tail[-1, 6:], tail[:, 6:].shape)
    np.testing.assert_allclose(tail[:, 6:], steady, atol=1e-3,
                               err_msg="did not settle to a steady glide or turn")
    assert np.max(np.abs(np.rad2deg(traj.x[:, 3]))) < 60.0


def test_positive_delta_a_turns_right_and_curves_the_ground_track(
    rigid6: ParafoilModel, x_release: np.ndarray
) -> None:
    traj = simulate(rigid6, x_release, (0.0, 0.5), t_final=60.0)
    psi = traj.state("psi")
    assert psi[-1] - psi[0] > np.deg2rad(90.0), "heading did not increase (turn right)"
    vn = np.gradient(traj.state("pN"), traj.t)
    ve = np.gradient(traj.state("pE"), traj.t)
    track = np.unwrap(np.arctan2(ve, vn))
    # the ground track follows the heading (a side force stops the skid)
    assert track[-1] - track[0] > np.deg2rad(90.0)
    settled = traj.t > 20.0
    assert np.max(np.abs(np.rad2deg(traj.air[settled, 2]))) < 5.0
    # curvature of a right turn: z of (v_k x v_k+1) in north-east axes is positive (clockwise)
    cross = vn[:-1] * ve[1:] - ve[:-1] * vn[1:]
    assert np.all(cross[settled[:-1]] > 0.0)
    mirror = simulate(rigid6, x_release, (0.0, -0.5), t_final=60.0)
    np.testing.assert_allclose(mirror.state("psi"), -psi, atol=1e-9)


def test_apparent_mass_transfer_conserves_fluid_kinetic_energy(rigid6: ParafoilModel) -> None:
    """0.5 nu_G' M_G nu_G equals 0.5 nu_P' M_P nu_P with v_P = v_G + omega x r_P."""
    veh = rigid6.vehicle
    m_p = np.diag(lissaman_brown(veh))
    m_g = apparent_mass_matrix(veh)
    r_p = np.array(veh.canopy.position)
    rng = np.random.default_rng(3)
    for _ in range(10):
        v, w = rng.normal(size=3), rng.normal(size=3)
        nu_p = np.concatenate([v + np.cross(w, r_p), w])
        nu_g = np.concatenate([v, w])
        assert nu_g @ m_g @ nu_g == pytest.approx(nu_p @ m_p @ nu_p, rel=1e-12)
    total = mass_matrix(veh)
    np.testing.assert_allclose(total, total.T, atol=1e-14)
    assert np.linalg.eigvalsh(total).min() > 0.0


def test_apparent_mass_includes_air_density(warg, seed_vehicle) -> None:
    """Seed defect 3: the corrected vehicle multiplies the Lissaman-Brown volumes by rho."""
    rho = warg.environment.air_density
    a_seed = lissaman_brown(seed_vehicle, alpha=0.0)
    a_warg = lissaman_brown(warg)
    for k in (0, 2, 3, 4, 5):  # B differs by its arc-height term
        assert a_warg[k] == pytest.approx(rho * a_seed[k], rel=1e-12)
