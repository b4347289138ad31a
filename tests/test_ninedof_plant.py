"""The two-body ``ninedof`` as a plant: simulate, trim, linearize and fly with a rigid6 design."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np
import pytest

from mpc_parafoil import build_model, simulate, trim
from mpc_parafoil.analysis.linearize import linearize, linearize_ninedof
from mpc_parafoil.analysis.trim import trim_ninedof
from mpc_parafoil.errors import ModelError, SimulationError, TrimError
from mpc_parafoil.flight.autopilot import MPCAutopilot
from mpc_parafoil.flight.loop import FlightLog, flight_metrics, fly
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.model import FORMULATIONS, STATE_NAMES, ParafoilModel
from mpc_parafoil.model.dynamics.ninedof import NINEDOF_STATE_NAMES, from_rigid6, to_rigid6
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.simulation.simulate import Simulator, release_state
from mpc_parafoil.simulation.trajectory import Trajectory
from mpc_parafoil.world.navigation import ExtendedKalmanFilter, NavConfig
from mpc_parafoil.world.sensors import SensorSuite

# closed-loop tolerances (warg-2006, straight 100 m drop released 5 m beside the path)
MISS_PERFECT = 0.5  # m, ninedof plant, perfect navigation (measured 0.07 m)
MISS_EKF = 5.0  # m, ninedof plant, EKF on the default sensors, seed 3 (measured 1.3 m)
# a stiff joint, still stable for RK4 at 10 ms (fastest eigenvalue 136 1/s)
# damping light enough that the joint modes of the 3.78 kg payload box stay inside RK4 at 10 ms
STIFF = {"stiffness": (1000.0, 1000.0, 100.0), "damping": (4.0, 4.0, 0.7)}
STIFF_TOL = {"position": 1e-2, "angle": 2e-3, "miss": 5e-3}  # m, rad, m


@dataclass(frozen=True)
class _Ground:
    position: np.ndarray


@pytest.fixture(scope="module")
def warg9(warg: Vehicle) -> ParafoilModel:
    return build_model(warg, "ninedof")


def _straight_drop(model: ParafoilModel, h0: float = 100.0):
    """A rigid6 trim released 5 m beside a straight path that ends on a ground target."""
    tp = trim(model, 0.5)
    path = PathDatabase(np.array([[0.0, 0.0, h0], [h0 * tp.glide_ratio, 0.0, 0.0]]))
    x0 = tp.x.copy()
    x0[2], x0[1] = h0, 5.0
    return path, x0, _Ground(np.array([h0 * tp.glide_ratio, 0.0, 0.0]))


# ------------------------------------------------------------------------ simulate and the log
def test_ninedof_is_a_formulation(warg9: ParafoilModel) -> None:
    assert FORMULATIONS == ("rigid6", "seed6", "ninedof")
    x6 = release_state(80.0)
    np.testing.assert_array_equal(warg9.from_rigid6(x6), from_rigid6(x6, warg9.vehicle))
    x9 = warg9.from_rigid6(x6)
    x9[12:18] += [0.1, -0.05, 0.02, 0.3, -0.2, 0.1]
    for body in ("payload", "canopy"):
        np.testing.assert_array_equal(warg9.to_rigid6(x9, body),
                                      to_rigid6(x9, warg9.vehicle, body), err_msg=body)
    with pytest.raises(ModelError, match=r"x6: expected 12 finite values, got 18"):
        warg9.from_rigid6(x9)
    with pytest.raises(ModelError, match=r"x: expected 18 elements, got 12"):
        warg9.to_rigid6(x6)


def test_rigid_models_map_to_themselves(rigid6: ParafoilModel) -> None:
    x6 = release_state(80.0)
    for out in (rigid6.to_rigid6(x6), rigid6.from_rigid6(x6)):
        np.testing.assert_array_equal(out, x6)
        assert out is not x6


def test_simulate_ninedof_and_round_trip(warg9: ParafoilModel, tmp_path) -> None:
    x0 = warg9.from_rigid6(release_state(100.0))
    traj = simulate(warg9, x0, controls=(0.0, 0.3), t_final=5.0)
    assert traj.status == "completed" and traj.x.shape == (501, 18)
    assert traj.state_names == NINEDOF_STATE_NAMES == warg9.state_names
    assert traj.columns[:19] == ["t", *NINEDOF_STATE_NAMES] and traj.table().shape == (501, 27)
    np.testing.assert_array_equal(traj.state("theta_p"), traj.x[:, 13])
    # the payload starts aligned with the canopy, then hangs along its load
    assert abs(traj.state("theta_p")[-1] - traj.state("theta")[-1]) > 1e-3
    for back in (Trajectory.from_csv(traj.to_csv(tmp_path / "n9.csv")),
                 Trajectory.from_npz(traj.to_npz(tmp_path / "n9.npz"))):
        assert back.state_names == NINEDOF_STATE_NAMES and back.status == traj.status
        for name in ("t", "x", "u", "wind", "air"):
            np.testing.assert_array_equal(getattr(back, name), getattr(traj, name), err_msg=name)
    assert traj.summary()["final_position_m"] == traj.x[-1, :3].round(6).tolist()


def test_ground_stop_on_ninedof(warg9: ParafoilModel, rigid6: ParafoilModel) -> None:
    traj = simulate(warg9, warg9.from_rigid6(release_state(10.0)), t_final=60.0)
    rigid = simulate(rigid6, release_state(10.0), t_final=60.0)
    assert traj.status == rigid.status == "ground"
    assert traj.x[-1, 2] == pytest.approx(0.0, abs=1e-9)  # pU of C, interpolated
    # C rides 0.1 m above the mass centre: the same landing (measured 6 ms, 0.08 m later)
    assert traj.t[-1] == pytest.approx(rigid.t[-1], abs=0.05)
    assert traj.x[-1, 0] == pytest.approx(rigid.x[-1, 0], abs=0.3)


def test_old_rigid6_npz_without_names_loads(rigid6: ParafoilModel, tmp_path) -> None:
    traj = simulate(rigid6, release_state(100.0), t_final=1.0)
    path = tmp_path / "old.npz"
    np.savez_compressed(path, t=traj.t, x=traj.x, u=traj.u, wind=traj.wind, air=traj.air,
                        status=np.array(traj.status), meta=np.array("{}"))
    back = Trajectory.from_npz(path)
    assert back.state_names == STATE_NAMES
    np.testing.assert_array_equal(back.x, traj.x)


@pytest.mark.parametrize(("names", "cols", "match"), [
    (NINEDOF_STATE_NAMES, 12, r"Trajectory.x: expected shape \(3, 18\), got \(3, 12\)"),
    (("a",) * 12, 12, r"Trajectory.state_names: expected distinct names starting with"),
    ((*STATE_NAMES, "pN"), 13, r"Trajectory.state_names: expected distinct names"),
], ids=["wrong-columns", "wrong-names", "repeated-name"])
def test_trajectory_checks_its_names(names, cols, match) -> None:
    z = np.zeros((3, 3))
    with pytest.raises(SimulationError, match=match):
        Trajectory(t=np.zeros(3), x=np.zeros((3, cols)), u=np.zeros((3, 2)), wind=z, air=z,
                   state_names=names)


def test_unknown_state_of_a_trajectory(warg9: ParafoilModel) -> None:
    traj = simulate(warg9, warg9.from_rigid6(release_state(100.0)), t_final=0.1)
    with pytest.raises(SimulationError, match=r"state name: expected one of .*'r_p'\], got 'x'"):
        traj.state("x")


@pytest.mark.parametrize(("column", "value", "diverged"), [
    (8, 301.0, True), (11, 101.0, True), (17, 101.0, True), (14, 101.0, False),
    (2, 1e6, False), (16, np.nan, True),
], ids=["speed", "canopy-rate", "payload-rate", "payload-angle", "altitude", "nan"])
def test_divergence_by_units(warg9: ParafoilModel, column: int, value: float,
                             diverged: bool) -> None:
    x = warg9.from_rigid6(release_state(100.0))
    x[column] = value
    assert bool(Simulator(warg9).diverged(x)[0]) is diverged


# ------------------------------------------------------------------------------ trim, linearize
def test_trim_dispatches_to_trim_ninedof(warg9: ParafoilModel, rigid6: ParafoilModel) -> None:
    tp = trim(warg9, 0.0, 0.3)
    ref = trim_ninedof(warg9, 0.0, 0.3)
    assert tp.formulation == "ninedof" and tp.x.size == 18 and tp.residual < 1e-9
    np.testing.assert_allclose(tp.x, ref.x, atol=1e-12, err_msg="dispatch")
    assert tp.turn_rate == pytest.approx(np.deg2rad(6.583), abs=1e-4)  # docs/ninedof.md, trims
    # a neighbour as the guess (as in a polar sweep), and the same answer
    near = trim(warg9, 0.0, 0.3, guess=trim(warg9, 0.0, 0.25))
    np.testing.assert_allclose(near.x, tp.x, atol=1e-9, err_msg="from a guess")
    with pytest.raises(TrimError, match=r"guess: expected a trim of ninedof \(18 states\), got "
                                         r"one of rigid6 \(12 states\)"):
        trim(warg9, 0.0, guess=trim(rigid6, 0.0))
    with pytest.raises(TrimError, match=r"delta_a: expected a value in \[-1.0, 1.0\], got 2"):
        trim(warg9, 0.0, 2.0)


def test_linearize_ninedof_in_body_axes(warg9: ParafoilModel) -> None:
    tp = trim(warg9, 0.0, 0.3)
    lin = linearize(warg9, tp)
    ref = linearize_ninedof(warg9, tp)
    assert lin.state_names == NINEDOF_STATE_NAMES[3:] and lin.nx == 15
    assert lin.state_units[9:] == ("rad",) * 3 + ("rad/s",) * 3
    np.testing.assert_array_equal(lin.A, ref.A)
    nav = linearize(warg9, tp, keep_navigation=True)
    assert nav.state_names == NINEDOF_STATE_NAMES and nav.A.shape == (18, 18)
    np.testing.assert_allclose(nav.A[3:, 3:], lin.A, atol=1e-12, err_msg="body block")
    # turning the operating point turns canopy and payload; the modes stay
    turned = linearize(warg9, tp, keep_navigation=True, heading=1.0)
    psi, psi_p = turned.index("psi"), turned.index("psi_p")
    assert turned.x0[psi] == pytest.approx(1.0)
    assert turned.x0[psi_p] - turned.x0[psi] == pytest.approx(tp.x[14] - tp.x[5], abs=1e-15)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(turned.A[3:, 3:])),
                               np.sort_complex(np.linalg.eigvals(lin.A)), atol=1e-9)
    # the ground velocity turns with it
    track = [np.arctan2(m.xdot0[1], m.xdot0[0]) for m in (turned, nav)]
    assert track[0] - track[1] == pytest.approx(1.0, abs=1e-12)
    assert np.hypot(*turned.xdot0[:2]) == pytest.approx(tp.horizontal_speed, rel=1e-12)


def test_wind_axes_need_twelve_states(warg9: ParafoilModel) -> None:
    with pytest.raises(ModelError, match=r"axes: expected 'body' for ninedof \(18 states\)"):
        linearize(warg9, trim(warg9, 0.0), "wind")


# ------------------------------------------------------------------------------ command line
def test_command_line_trims_and_linearizes_ninedof(capsys) -> None:
    from mpc_parafoil.cli.parser import EXIT_OK, main

    assert main(["trim", "--formulation", "ninedof", "--aileron", "0.3", "--json"]) == EXIT_OK
    point = json.loads(capsys.readouterr().out)
    assert len(point["x"]) == 18 and point["residual"] < 1e-9
    assert point["turn_rate_deg_s"] == pytest.approx(6.59, abs=0.01)
    assert main(["linearize", "--formulation", "ninedof", "--json"]) == EXIT_OK
    report = json.loads(capsys.readouterr().out)
    assert report["states"] == list(NINEDOF_STATE_NAMES[3:])


@pytest.mark.slow  # about 30 s, most of it drawing the figures
def test_command_line_simulates_ninedof(tmp_path, capsys, warg9: ParafoilModel) -> None:
    from mpc_parafoil.cli.parser import EXIT_OK, main

    out = tmp_path / "sim"
    argv = ["simulate", "--formulation", "ninedof", "--duration", "2", "--compare", "--json",
            "--out", str(out)]
    assert main(argv) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["formulation"] == "ninedof" and summary["status"] == "completed"
    np.testing.assert_array_equal(summary["release_state"],
                                  warg9.from_rigid6(release_state(200.0)))
    assert list(summary["compare"]) == ["ninedof (warg-2006)", "rigid6 (warg-2006)"]
    traj = Trajectory.from_csv(out / "trajectory.csv")
    assert traj.state_names == NINEDOF_STATE_NAMES and len(traj) == 201


# ---------------------------------------------------------------------------------- the loop
@pytest.fixture(scope="module")
def drop(rigid6: ParafoilModel):
    return _straight_drop(rigid6)


@pytest.fixture(scope="module")
def rigid_log(rigid6: ParafoilModel, drop) -> FlightLog:
    path, x0, target = drop
    return fly(rigid6, MPCAutopilot(rigid6, path), x0, target=target)


def test_rigid6_design_flies_the_ninedof_plant(rigid6: ParafoilModel, warg9: ParafoilModel,
                                               drop, rigid_log: FlightLog) -> None:
    path, x0, target = drop
    log = fly(rigid6, MPCAutopilot(rigid6, path), warg9.from_rigid6(x0), target=target,
              plant=warg9)
    m = flight_metrics(log, target)
    assert log.end == "ground" and m["fallback_count"] == 0
    assert m["miss_distance_m"] < MISS_PERFECT, m
    assert log.plant_x is not None and log.plant_x.shape == (len(log.t), 18)
    assert log.x.shape == (len(log.t), 12) and rigid_log.plant_x is None
    for k in (0, len(log.t) // 2, -1):
        np.testing.assert_allclose(log.x[k], warg9.to_rigid6(log.plant_x[k]), atol=1e-12)
    assert abs(log.x[-1, 2]) < 0.05  # the rigid view (mass centre) stops at the ground
    assert log.meta["formulation"] == "rigid6" and log.meta["plant_formulation"] == "ninedof"
    # the free payload swings (> 0.5 deg off the canopy) but the flight is that of rigid6
    swing = np.abs(log.plant_x[:, 13] - log.plant_x[:, 4])
    assert np.rad2deg(swing.max()) > 0.5
    assert m["flight_time_s"] == pytest.approx(flight_metrics(rigid_log)["flight_time_s"],
                                               rel=0.02)


def test_rigid6_design_and_ekf_fly_the_ninedof_plant(rigid6: ParafoilModel,
                                                     warg9: ParafoilModel, drop) -> None:
    path, x0, target = drop
    nav = ExtendedKalmanFilter(rigid6, x0, NavConfig(dt=0.05))
    log = fly(rigid6, MPCAutopilot(rigid6, path), warg9.from_rigid6(x0), navigation=nav,
              sensors=SensorSuite.default(seed=3), target=target, nav_dt=0.05, plant=warg9)
    m = flight_metrics(log, target)
    assert log.end == "ground" and log.meta["navigation"] == "ekf"
    assert m["miss_distance_m"] < MISS_EKF, m
    # the filter tracks the rigid view of the plant it cannot model
    err = np.abs(log.est_x[-1, :2] - log.x[-2, :2])
    assert np.all(err < 5.0), err


def test_stiff_joint_plant_flies_like_rigid6(rigid6: ParafoilModel, warg: Vehicle, drop,
                                             rigid_log: FlightLog) -> None:
    assert warg.joint is not None
    stiff = build_model(warg.replace(joint=dataclasses.replace(warg.joint, **STIFF)), "ninedof")
    path, x0, target = drop
    log = fly(rigid6, MPCAutopilot(rigid6, path), stiff.from_rigid6(x0), target=target,
              plant=stiff)
    n = min(len(log.t), len(rigid_log.t)) - 1  # the same grid up to the ground sample
    d = np.abs(log.x[:n] - rigid_log.x[:n]).max(axis=0)
    np.testing.assert_array_less(d[:3], STIFF_TOL["position"], err_msg="position, m")
    np.testing.assert_array_less(d[3:6], STIFF_TOL["angle"], err_msg="attitude, rad")
    miss = [flight_metrics(lg, target)["miss_distance_m"] for lg in (log, rigid_log)]
    assert miss[0] == pytest.approx(miss[1], abs=STIFF_TOL["miss"])


def test_plant_must_match_the_design(rigid6: ParafoilModel, warg9: ParafoilModel,
                                     drop) -> None:
    path, x0, _ = drop
    ap = MPCAutopilot(rigid6, path)
    with pytest.raises(SimulationError, match=r"plant: expected the design model's states, or "
                                              r"a two-body plant \['ninedof'\] with a 12-state "
                                              r"design model, got the design ninedof \(18"):
        fly(warg9, ap, x0, plant=rigid6)
    with pytest.raises(ModelError, match=r"x: expected 18 elements, got 12"):
        fly(rigid6, ap, x0, plant=warg9)  # x0 is the plant's state


def test_default_window_drop_with_the_ninedof_plant(rigid6: ParafoilModel,
                                                    warg9: ParafoilModel) -> None:
    """The guided drop flown by the rigid6 linear MPC against the two-body plant, perfect
    navigation: through the window, within a few centimetres of the rigid6 plant's crossing."""
    from mpc_parafoil.flight.drop import DropScenario, run_drop

    rigid = run_drop(DropScenario(), "lmpc", model=rigid6).metrics
    two_body = run_drop(DropScenario(), "lmpc", model=rigid6, plant=warg9)
    m = two_body.metrics
    assert m["through_window"] and rigid["through_window"]
    assert m["miss_distance_m"] < 0.1, m["miss_distance_m"]
    assert two_body.log.plant_x is not None and two_body.log.plant_x.shape[1] == 18
    assert two_body.log.meta["plant_formulation"] == "ninedof"
