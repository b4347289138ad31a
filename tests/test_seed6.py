"""The seed formulation reproduces the seed report's results and its known defects."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import ModelOptions, build_model, simulate
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import Vehicle


def _glide(model: ParafoilModel, x_release: np.ndarray, t_final: float = 40.0):
    return simulate(model, x_release, (0.0, 0.0), t_final=t_final, dt=0.01)


def test_settles_to_seed_reported_glide(seed6: ParafoilModel, x_release: np.ndarray) -> None:
    """Seed section 4.7: U, V, W near 10, 0, 3 m/s, pitch about -3 deg, glide 2.5:1, V_T ~ 11."""
    traj = _glide(seed6, x_release)
    s = traj.summary()
    u, v, w = traj.x[-1, 6:9]
    theta = np.rad2deg(traj.x[-1, 4])
    assert traj.status == "completed"
    assert 9.5 <= u <= 11.0, f"U = {u:.3f} m/s, seed reports ~10"
    assert abs(v) < 1e-9, f"V = {v:.3g} m/s, seed reports 0"
    assert 2.7 <= w <= 3.7, f"W = {w:.3f} m/s, seed reports ~3"
    assert -4.0 <= theta <= -2.0, f"pitch = {theta:.2f} deg, seed reports ~-3"
    assert 2.25 <= s["final_glide_ratio"] <= 2.75, f"glide {s['final_glide_ratio']:.3f}, seed 2.5"
    assert 10.5 <= s["final_airspeed_m_s"] <= 11.5, "seed reports ~11 m/s"


def test_munk_moment_makes_pitch_diverge(seed_vehicle: Vehicle, x_release: np.ndarray) -> None:
    """Seed section 4.7: keeping v x (K v) gives an unstable pitching moment."""
    model = build_model(seed_vehicle, "seed6", ModelOptions(munk_moment=True))
    traj = simulate(model, x_release, (0.0, 0.0), t_final=20.0, dt=0.01)
    theta = np.rad2deg(traj.x[:, 4])
    assert traj.status in ("diverged", "pitch_singularity") or np.max(np.abs(theta)) > 90.0, (
        f"expected the pitch to diverge, max |theta| = {np.max(np.abs(theta)):.1f} deg"
    )
    baseline = _glide(build_model(seed_vehicle, "seed6"), x_release, 20.0)
    assert np.max(np.abs(np.rad2deg(baseline.x[200:, 4]))) < 10.0


def test_seed_yaw_is_too_stiff_for_rk4_at_10ms(seed6: ParafoilModel, x_release: np.ndarray) -> None:
    """Seed defect 4: per-degree yaw damping with the tiny Jzz diverges at dt = 0.01 s."""
    traj = simulate(seed6, x_release, (0.0, 0.2), t_final=5.0, dt=0.01)
    assert traj.status == "diverged" or np.max(np.abs(traj.x[:, 11])) > 1e3
    fine = simulate(seed6, x_release, (0.0, 0.2), t_final=5.0, dt=0.0005)
    assert fine.status == "completed"
    assert np.all(np.isfinite(fine.x))


def test_seed6_has_no_side_force(seed6: ParafoilModel) -> None:
    """Seed defect 5: sideslip produces no lateral force, the vehicle skids freely."""
    x = np.array([0, 0, 100, 0, 0, 0, 10.0, 2.0, 3.0, 0, 0, 0])
    xd = seed6.xdot(x)
    # with no rates and wings level, vdot is gravity alone (zero): nothing opposes v
    assert abs(xd[7]) < 1e-12


def test_seed6_wind_axes_alpha_is_body_angle_minus_rigging(seed6: ParafoilModel) -> None:
    x = np.array([0, 0, 100, 0, 0, 0, 10.0, 0.0, 3.0, 0, 0, 0])
    V, alpha, beta = seed6.air(x)
    assert V == pytest.approx(np.hypot(10.0, 3.0))
    assert alpha == pytest.approx(np.arctan2(3.0, 10.0) - np.deg2rad(10.0))
    assert beta == 0.0
