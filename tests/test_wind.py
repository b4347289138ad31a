"""Wind fields: conventions, composition, Dryden statistics, determinism, validation, simulator.

Statistical tolerances are derived, not tuned: for ``N`` samples ``dt`` apart of a Gaussian
process with autocorrelation ``rho``, the standard error of the sample standard deviation is
``sigma sqrt(S_aa / (2 N))`` and that of the correlation coefficient of two independent
processes ``sqrt(S_ab / N)``, with ``S_ab = sum_k rho_a(k dt) rho_b(k dt)`` over all lags and the
Dryden autocorrelations (checked below to be the cosine transforms of the PSDs). Every such check
allows ``Z = 5`` standard errors. The PSD band tolerances are 5 times the seed-to-seed spread of
the band averages measured over 30 seeds (see docs/wind.md).
"""

from __future__ import annotations

import inspect
import math
import re
from typing import Any

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm
from scipy.signal import welch

from mpc_parafoil import simulate
from mpc_parafoil.errors import WindError
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.simulation.simulate import release_state
from mpc_parafoil.world import wind
from mpc_parafoil.world.turbulence import _first_order, _second_order
from mpc_parafoil.world.wind import (
    FT,
    KNOT,
    LEVELS,
    CompositeWind,
    ConstantWind,
    DrydenTurbulence,
    LogShear,
    OneMinusCosineGust,
    PowerLawShear,
    WindField,
    dryden_parameters,
    gusts,
    wind_from_spec,
)

Z = 5.0  # standard errors allowed in every statistical check
V = 10.0  # filter airspeed of the statistical tests, m/s
POS = np.array([0.0, 0.0, 50.0])


def mil_parameters(h_m: float, w20: float) -> tuple[np.ndarray, np.ndarray]:
    """MIL-F-8785C low altitude, written again from REFERENCES.md section 5 (h in ft)."""
    h = max(h_m / 0.3048, 10.0)
    sw = 0.1 * w20
    su = sw / (0.177 + 0.000823 * h) ** 0.4
    lu = h / (0.177 + 0.000823 * h) ** 1.2
    return np.array([su, su, sw]), 0.3048 * np.array([lu, lu, h])


def phi(omega: np.ndarray | float, sigma: float, length: float, kind: str) -> Any:
    """Dryden PSD, one-sided in angular frequency (rad/s), m^2/s^2 per rad/s."""
    x = length * np.asarray(omega) / V
    if kind == "u":
        return sigma**2 * 2.0 * length / (math.pi * V) / (1.0 + x**2)
    return sigma**2 * length / (math.pi * V) * (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2


def rho(tau: np.ndarray, length: float, kind: str) -> np.ndarray:
    """Dryden autocorrelation: exp(-x) (u) and exp(-x) (1 - x / 2) (v, w), x = V |tau| / L."""
    x = V * np.abs(tau) / length
    return np.exp(-x) * (1.0 if kind == "u" else 1.0 - 0.5 * x)


def lag_sum(dt: float, la: float, ka: str, lb: float, kb: str) -> float:
    """``sum_k rho_a(k dt) rho_b(k dt)`` over all lags (the sampled ``int rho_a rho_b / dt``)."""
    k = int(60.0 * max(la, lb) / (V * dt)) + 1  # 60 scale lengths: rho < 1e-24 beyond
    lags = dt * np.arange(-k, k + 1)
    return float(np.sum(rho(lags, la, ka) * rho(lags, lb, kb)))


def turbulence(**kw: Any) -> DrydenTurbulence:
    base: dict[str, Any] = dict(seed=7, dt=0.1, airspeed=V, duration=20.0, release_altitude=60.0,
                                sink_rate=2.0, level="light")
    base.update(kw)
    return DrydenTurbulence(**base)


# ------------------------------------------------------------------------ MIL-F-8785C numbers
@pytest.mark.parametrize("h", [1.0, 3.048, 30.0, 100.0, 200.0, 304.8],
                         ids=["below-10ft", "10ft", "30m", "100m", "200m", "1000ft"])
@pytest.mark.parametrize("level", sorted(LEVELS))
def test_dryden_parameters_match_the_standard(h: float, level: str) -> None:
    sigma, length = dryden_parameters(h, LEVELS[level])
    s_ref, l_ref = mil_parameters(h, LEVELS[level])
    np.testing.assert_allclose(sigma, s_ref, rtol=1e-13, err_msg=f"sigma at {h} m")
    np.testing.assert_allclose(length, l_ref, rtol=1e-13, err_msg=f"L at {h} m")


def test_levels_and_the_1000_ft_limit() -> None:
    assert LEVELS["light"] == pytest.approx(15 * 0.514444, rel=1e-5)
    assert LEVELS["severe"] == pytest.approx(3 * LEVELS["light"], rel=1e-15)
    sigma, length = dryden_parameters(1000 * FT, 10.0)  # at 1000 ft the three coincide
    np.testing.assert_allclose(sigma, 1.0, rtol=1e-12)
    np.testing.assert_allclose(length, 1000 * FT, rtol=1e-12)


@pytest.mark.parametrize("kind", ["u", "v"])
@pytest.mark.parametrize("tau", [0.0, 3.0, 15.0, 40.0])
def test_psd_convention_and_autocorrelation(kind: str, tau: float) -> None:
    """One-sided in omega: R(tau) = int_0^inf Phi cos(omega tau) domega; R(0) = sigma^2."""
    sigma, length = 1.3, 150.0
    if tau == 0.0:
        val, _ = quad(lambda w: phi(w, sigma, length, kind), 0.0, np.inf, limit=200)
    else:
        val, _ = quad(lambda w: phi(w, sigma, length, kind), 0.0, np.inf, weight="cos",
                      wvar=tau)
    expect = sigma**2 * rho(np.array(tau), length, kind)
    assert val == pytest.approx(expect, rel=1e-7, abs=1e-12)


# ------------------------------------------------------------------------------ discretization
def _van_loan(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discrete (Ad, Qd) of x' = A x + B n, n unit white noise, by Van Loan's method."""
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:], m[n:, n:] = -a, b @ b.T, a.T
    e = expm(m * dt)
    ad = e[n:, n:].T
    return ad, ad @ e[:n, n:]


@pytest.mark.parametrize("delta", [1e-7, 1e-4, 0.03, 1.0, math.pi], ids=lambda d: f"{d:g}")
def test_closed_form_discretization_equals_van_loan(delta: float) -> None:
    d = np.array([delta])
    a1, s1 = _first_order(d)
    ad, qd = _van_loan(np.array([[-1.0]]), np.array([[math.sqrt(2.0)]]), delta)
    np.testing.assert_allclose([a1[0], s1[0] ** 2], [ad[0, 0], qd[0, 0]], rtol=1e-9)
    a, l11, l21, l22 = (x[0] for x in _second_order(d))
    ad, qd = _van_loan(np.array([[-1.0, 0.0], [1.0, -1.0]]), np.array([[1.0], [0.0]]), delta)
    chol = np.array([[l11, 0.0], [l21, l22]])
    np.testing.assert_allclose(a * np.array([[1.0, 0.0], [delta, 1.0]]), ad, rtol=1e-12)
    np.testing.assert_allclose(chol @ chol.T, qd, rtol=1e-8, atol=1e-300,
                               err_msg="Qd from the incomplete gamma closed form")
    p = np.array([[0.5, 0.25], [0.25, 0.25]])  # stationary covariance: kept exactly
    np.testing.assert_allclose(ad @ p @ ad.T + chol @ chol.T, p, rtol=1e-12)
    c = np.array([math.sqrt(3.0), 1.0 - math.sqrt(3.0)])
    assert c @ p @ c == pytest.approx(1.0, rel=1e-14)


# ------------------------------------------------------------------- statistics (constant h)
@pytest.mark.parametrize("h", [3.048, 30.0, 150.0], ids=["10ft", "30m", "150m"])
def test_standard_deviation_and_independence(h: float) -> None:
    """4000 u-correlation times at a coarse step: the variance is exact at any dt."""
    sigma, length = mil_parameters(h, LEVELS["moderate"])
    dt = 0.5
    turb = DrydenTurbulence(seed=11, dt=dt, airspeed=V, duration=4000.0 * length[0] / V,
                            release_altitude=h, sink_rate=0.0, level="moderate")
    x = turb.uvw
    n = x.shape[0]
    kinds = "uvv"  # u first order; v and w second order (Phi_w has the form of Phi_v)
    for j, name in enumerate("uvw"):
        se = math.sqrt(lag_sum(dt, length[j], kinds[j], length[j], kinds[j]) / (2.0 * n))
        ratio = x[:, j].std() / sigma[j]
        assert abs(ratio - 1.0) < Z * se, f"sigma_{name}: ratio {ratio:.4f}, se {se:.4f}"
    r = np.corrcoef(x.T)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        se = math.sqrt(lag_sum(dt, length[i], kinds[i], length[j], kinds[j]) / n)
        assert abs(r[i, j]) < Z * se, f"corr {'uvw'[i]}{'uvw'[j]} = {r[i, j]:.4f}, se {se:.4f}"


# Band-average tolerances: 5 x the spread over 30 seeds of a 2000 T_u record (docs/wind.md).
PSD_BANDS = {"whole": 0.05, "low": 0.25, "mid": 0.11, "high": 0.055}


def test_psd_matches_dryden() -> None:
    """Welch PSD at 30 m, dt 0.1 s, 2000 u-correlation times, 8192-sample Hann segments.

    Well-resolved band: 4 frequency bins up to fs / 20 (aliasing < 1 %); split in three
    log-equal bands for the shape.
    """
    h, dt = 30.0, 0.1
    sigma, length = mil_parameters(h, LEVELS["light"])
    turb = DrydenTurbulence(seed=3, dt=dt, airspeed=V, duration=2000.0 * length[0] / V,
                            release_altitude=h, sink_rate=0.0, level="light")
    f, p = welch(turb.uvw.T, fs=1.0 / dt, nperseg=8192)
    f_lo, f_hi = 4.0 * f[1], 0.05 / dt
    edges = np.geomspace(f_lo, f_hi, 4)
    bands = {"whole": (f_lo, f_hi), "low": (edges[0], edges[1]), "mid": (edges[1], edges[2]),
             "high": (edges[2], edges[3])}
    for j, (name, kind) in enumerate(zip("uvw", "uvv", strict=True)):
        ratio = p[j] / (2.0 * math.pi * phi(2.0 * math.pi * f, sigma[j], length[j], kind))
        for band, (a, b) in bands.items():
            mean = ratio[(f >= a) & (f <= b)].mean()
            assert abs(mean - 1.0) < PSD_BANDS[band], f"PSD_{name} {band} band: ratio {mean:.3f}"


def test_variance_follows_the_descent() -> None:
    """Ensemble of 2000 seeds along 150 m -> 12 m: std / sigma(h(t_k)) = 1 at every sample."""
    n_seeds = 2000
    runs = [DrydenTurbulence(seed=s, dt=0.5, airspeed=V, duration=46.0, release_altitude=150.0,
                             sink_rate=3.0, level="severe").uvw for s in range(n_seeds)]
    x = np.stack(runs)  # (seeds, samples, 3)
    t = 0.5 * np.arange(x.shape[1])
    sigma = np.array([mil_parameters(150.0 - 3.0 * tk, LEVELS["severe"])[0] for tk in t])
    ratio = x.std(axis=0) / sigma
    se = 1.0 / math.sqrt(2.0 * n_seeds)
    worst = np.abs(ratio - 1.0).max()
    assert worst < Z * se, f"worst std ratio deviation {worst:.4f} (se {se:.4f})"
    assert sigma[-1, 0] / sigma[0, 0] > 1.4  # the check above does resolve the change of sigma_u


# ---------------------------------------------------------------------------- determinism
def test_same_seed_bit_identical_different_seed_different() -> None:
    a, b, c = turbulence(seed=5), turbulence(seed=5), turbulence(seed=6)
    assert np.array_equal(a.neu, b.neu) and a == b
    assert not np.any(a.uvw == c.uvw)
    assert np.array_equal(a.at(3.3, POS), b.at(3.3, POS))


def test_longer_duration_extends_the_same_realisation() -> None:
    short, long = turbulence(duration=10.0), turbulence(duration=30.0)
    assert np.array_equal(short.uvw, long.uvw[: short.uvw.shape[0]])


def test_samples_are_read_only() -> None:
    turb = turbulence()
    with pytest.raises(ValueError, match="read-only"):
        turb.neu[0, 0] = 1.0
    out = turb.at(0.0, POS)
    out[0] = 99.0
    assert turb.neu[0, 0] != 99.0


def test_at_returns_the_sample_of_the_containing_step() -> None:
    turb = turbulence(dt=0.1, duration=5.0)
    grid = 0.1 * np.arange(51)  # as the simulator makes its times
    for k in (0, 1, 7, 29, 50):
        np.testing.assert_array_equal(turb.at(float(grid[k]), POS), turb.neu[k])
    np.testing.assert_array_equal(turb.at(0.75, POS), turb.neu[7])
    np.testing.assert_array_equal(turb.at(0.3 - 1e-13, POS), turb.neu[3])  # on the grid point
    np.testing.assert_array_equal(turb.at(2.0, np.array([5e3, 0.0, 1.0])), turb.neu[20])


@pytest.mark.parametrize(("from_deg", "u_axis", "v_axis"), [
    (270.0, (0, 1, 0), (-1, 0, 0)),
    (0.0, (-1, 0, 0), (0, -1, 0)),
    (90.0, (0, -1, 0), (1, 0, 0)),
], ids=["from-west", "from-north", "from-east"])
def test_turbulence_axes(from_deg: float, u_axis: tuple, v_axis: tuple) -> None:
    turb = turbulence(from_deg=from_deg)
    expect = (np.outer(turb.uvw[:, 0], u_axis) + np.outer(turb.uvw[:, 1], v_axis)
              + np.outer(turb.uvw[:, 2], (0, 0, 1)))
    np.testing.assert_allclose(turb.neu, expect, atol=1e-12)


def test_profile_and_w20() -> None:
    turb = turbulence(release_altitude=20.0, sink_rate=4.0, duration=10.0, w20=3.0, level=None)
    assert turb.w20_value == 3.0 and turbulence().w20_value == LEVELS["light"]
    np.testing.assert_allclose(turb.altitudes, np.maximum(20.0 - 4.0 * turb.times, 10 * FT))
    assert turb.altitudes[-1] == 10 * FT


def test_nyquist_limit_is_inclusive() -> None:
    limit = math.pi * 30.0 / V
    DrydenTurbulence(seed=0, dt=limit, airspeed=V, duration=100.0, release_altitude=30.0,
                     sink_rate=0.0, level="light")
    with pytest.raises(WindError, match=r"dt: expected <= pi L_min / V = 9\.425 s"):
        DrydenTurbulence(seed=0, dt=limit * 1.001, airspeed=V, duration=100.0,
                         release_altitude=30.0, sink_rate=0.0, level="light")


# ------------------------------------------------------------------------- deterministic fields
@pytest.mark.parametrize(("from_deg", "expect"), [
    (270.0, (0.0, 4.0, 0.0)), (0.0, (-4.0, 0.0, 0.0)), (90.0, (0.0, -4.0, 0.0)),
    (180.0, (4.0, 0.0, 0.0)), (360.0, (-4.0, 0.0, 0.0)),
    (225.0, (4.0 / math.sqrt(2), 4.0 / math.sqrt(2), 0.0)),
], ids=["from-west", "from-north", "from-east", "from-south", "360", "from-southwest"])
def test_constant_wind_direction(from_deg: float, expect: tuple) -> None:
    w = ConstantWind(4.0, from_deg)
    np.testing.assert_allclose(w.at(0.0, POS), expect, atol=1e-14)
    back = ConstantWind.from_neu(w.at(0.0, POS))
    assert back.speed == pytest.approx(4.0, rel=1e-15)
    assert math.cos(math.radians(back.from_deg - from_deg)) == pytest.approx(1.0, abs=1e-14)


def test_constant_wind_from_neu() -> None:
    w = ConstantWind.from_neu([1.0, -2.0, 0.5])
    np.testing.assert_allclose(w.at(3.0, POS), [1.0, -2.0, 0.5], atol=1e-15)
    calm = ConstantWind.from_neu([0.0, 0.0, 0.0])
    assert (calm.speed, calm.from_deg) == (0.0, 0.0)


def test_log_shear() -> None:
    w = LogShear(5.0, 270.0)
    np.testing.assert_allclose(w.at(0.0, [0.0, 0.0, 6.096]), [0.0, 5.0, 0.0], atol=1e-14)
    for h in (0.0457, 0.01, -3.0):
        np.testing.assert_array_equal(w.at(0.0, [0.0, 0.0, h]), np.zeros(3), err_msg=f"h={h}")
    expect = 5.0 * math.log(100.0 / 0.0457) / math.log(6.096 / 0.0457)
    np.testing.assert_allclose(w.at(0.0, [1.0, 2.0, 100.0]), [0.0, expect, 0.0], atol=1e-13)


def test_power_law_shear() -> None:
    w = PowerLawShear(5.0, 0.0, h_ref=10.0, exponent=0.2)
    np.testing.assert_allclose(w.at(0.0, [0.0, 0.0, 10.0]), [-5.0, 0.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(w.at(0.0, [0.0, 0.0, 320.0]), [-10.0, 0.0, 0.0], atol=1e-13)
    np.testing.assert_array_equal(w.at(0.0, [0.0, 0.0, 0.0]), np.zeros(3))


def test_one_minus_cosine_gust_shape() -> None:
    g = OneMinusCosineGust(start=2.0, length_s=4.0, amplitude=[0.0, 3.0, -1.0])
    np.testing.assert_allclose(g.at(4.0, POS), [0.0, 3.0, -1.0], atol=1e-15)
    for t in (0.0, 1.99, 2.0, 6.0, 6.01, 100.0):
        np.testing.assert_allclose(g.at(t, POS), np.zeros(3), atol=1e-15, err_msg=f"t={t}")
    np.testing.assert_allclose(g.at(3.0, POS), 0.5 * np.array([0.0, 3.0, -1.0]), atol=1e-15)
    np.testing.assert_allclose(g.at(2.5, POS), g.at(5.5, POS), atol=1e-15)


def test_composition_sums_parts() -> None:
    parts: list[WindField] = [ConstantWind(3.0, 270.0), LogShear(2.0, 0.0),
                              OneMinusCosineGust(1.0, 2.0, (0.0, 0.0, 1.0)), turbulence()]
    total = parts[0] + parts[1] + parts[2] + parts[3]
    assert isinstance(total, CompositeWind) and len(total.parts) == 4  # flattened
    for t in (0.0, 1.5, 2.0, 7.3):
        p = np.array([1.0, 2.0, 40.0])
        np.testing.assert_allclose(total.at(t, p), sum(w.at(t, p) for w in parts), atol=1e-14)
        np.testing.assert_allclose(sum(parts).at(t, p), total.at(t, p), atol=1e-14)
    many = gusts((1.0, 2.0, (1.0, 0.0, 0.0)), (5.0, 2.0, (0.0, 2.0, 0.0)))
    np.testing.assert_allclose(many.at(2.0, POS) + many.at(6.0, POS), [1.0, 2.0, 0.0])
    with pytest.raises(TypeError):
        _ = ConstantWind(1.0, 0.0) + 3.0


def test_wind_from_spec() -> None:
    plain = wind_from_spec(4.0, 270.0)
    assert [type(p) for p in plain.parts] == [ConstantWind]
    spec = wind_from_spec(4.0, 270.0, "log", "moderate", seed=2, dt=0.05, airspeed=9.0,
                          duration=30.0, release_altitude=120.0, sink_rate=3.0)
    log, turb = spec.parts
    assert isinstance(log, LogShear) and isinstance(turb, DrydenTurbulence)
    assert (turb.level, turb.from_deg, turb.seed, turb.dt) == ("moderate", 270.0, 2, 0.05)
    assert isinstance(wind_from_spec(1.0, 0.0, "power").parts[0], PowerLawShear)


def test_simulator_accepts_a_composite(rigid6: ParafoilModel) -> None:
    dt = 0.01
    wind = (ConstantWind(3.0, 270.0) + OneMinusCosineGust(1.0, 2.0, (0.0, 0.0, 1.5))
            + DrydenTurbulence(seed=1, dt=dt, airspeed=9.0, duration=5.0, release_altitude=100.0,
                               sink_rate=3.0, level="moderate"))
    traj = simulate(rigid6, release_state(100.0), (0.0, 0.1), wind=wind, t_final=5.0, dt=dt)
    assert traj.status == "completed"
    for k in (0, 1, 150, 250, 499):
        np.testing.assert_allclose(traj.wind[k], wind.at(traj.t[k], traj.x[k, :3]), atol=1e-14,
                                   err_msg=f"wind held at step {k}")
    assert np.ptp(traj.wind[:, 0]) > 0.1 and np.ptp(traj.wind[:, 2]) > 1.0  # gust + turbulence


# ---------------------------------------------------------------------------- validation
def _dryden(**kw: Any) -> DrydenTurbulence:
    return turbulence(**kw)


BAD: list[tuple[Any, tuple, dict, str]] = [
    (ConstantWind, (-1.0, 0.0), {}, r"ConstantWind\.speed: expected a finite number >= 0 m/s, "
                                    r"got -1\.0"),
    (ConstantWind, (math.nan, 0.0), {}, r"ConstantWind\.speed: .*got nan"),
    (ConstantWind, (math.inf, 0.0), {}, r"ConstantWind\.speed: .*got inf"),
    (ConstantWind, ("3", 0.0), {}, r"ConstantWind\.speed: expected a finite number.*got '3'"),
    (ConstantWind, (True, 0.0), {}, r"ConstantWind\.speed: .*got True"),
    (ConstantWind, (1.0, -10.0), {}, r"ConstantWind\.from_deg: expected a finite number in "
                                     r"\[0, 360\] deg.*got -10\.0"),
    (ConstantWind, (1.0, 361.0), {}, r"ConstantWind\.from_deg: .*got 361\.0"),
    (ConstantWind, (1.0, math.nan), {}, r"ConstantWind\.from_deg: .*got nan"),
    (ConstantWind, (1.0, 0.0, math.inf), {}, r"ConstantWind\.up: .*got inf"),
    (ConstantWind.from_neu, ([1.0, 2.0],), {}, r"from_neu: expected 3 finite .*got \[1\.0, 2\.0\]"),
    (ConstantWind.from_neu, ([1.0, math.nan, 0.0],), {}, r"from_neu: expected 3 finite"),
    (LogShear, (-1.0, 0.0), {}, r"LogShear\.speed_ref: expected a finite number >= 0 m/s"),
    (LogShear, (1.0, 400.0), {}, r"LogShear\.from_deg: .*got 400\.0"),
    (LogShear, (1.0, 0.0), {"z0": 0.0}, r"LogShear\.z0: expected a finite number > 0 m, got 0\.0"),
    (LogShear, (1.0, 0.0), {"h_ref": 0.01}, r"LogShear\.h_ref: expected a finite number > "
                                            r"z0 = 0\.0457 m, got 0\.01"),
    (PowerLawShear, (math.nan, 0.0), {}, r"PowerLawShear\.speed_ref: .*got nan"),
    (PowerLawShear, (1.0, 0.0), {"h_ref": 0.0}, r"PowerLawShear\.h_ref: .*> 0 m, got 0\.0"),
    (PowerLawShear, (1.0, 0.0), {"exponent": 0.0}, r"PowerLawShear\.exponent: .*in \(0, 1\]"),
    (PowerLawShear, (1.0, 0.0), {"exponent": 2.0}, r"PowerLawShear\.exponent: .*got 2\.0"),
    (OneMinusCosineGust, (-1.0, 1.0, (0, 0, 1)), {}, r"OneMinusCosineGust\.start: .*>= 0 s"),
    (OneMinusCosineGust, (0.0, 0.0, (0, 0, 1)), {}, r"OneMinusCosineGust\.length_s: .*> 0 s"),
    (OneMinusCosineGust, (0.0, 1.0, (0, 1)), {}, r"amplitude: expected 3 finite .*got \[0, 1\]"),
    (OneMinusCosineGust, (0.0, 1.0, (0, math.inf, 1)), {}, r"amplitude: expected 3 finite"),
    (OneMinusCosineGust, (0.0, 1.0, "abc"), {}, r"amplitude: expected 3 finite"),
    (gusts, (), {}, r"gusts: expected at least one"),
    (gusts, ((1.0, 2.0),), {}, r"gusts: expected \(start, length_s, amplitude\) triples"),
    (CompositeWind, ((),), {}, r"CompositeWind\.parts: expected a non-empty tuple"),
    (CompositeWind, ((ConstantWind(1.0, 0.0), 3.0),), {}, r"parts\[1\]: expected a wind field"),
    (_dryden, (), {"seed": -1}, r"DrydenTurbulence\.seed: expected an integer >= 0, got -1"),
    (_dryden, (), {"seed": 1.5}, r"DrydenTurbulence\.seed: .*got 1\.5"),
    (_dryden, (), {"seed": True}, r"DrydenTurbulence\.seed: .*got True"),
    (_dryden, (), {"dt": 0.0}, r"DrydenTurbulence\.dt: expected a finite number > 0 s, got 0\.0"),
    (_dryden, (), {"dt": -0.1}, r"DrydenTurbulence\.dt: .*got -0\.1"),
    (_dryden, (), {"dt": math.nan}, r"DrydenTurbulence\.dt: .*got nan"),
    (_dryden, (), {"dt": 2.0, "release_altitude": 2.0},
     r"DrydenTurbulence\.dt: expected <= pi L_min / V = 0\.9576 s \(L_min = 3\.048 m, "
     r"V = 10\.0 m/s\), got 2\.0"),
    (_dryden, (), {"airspeed": 0.0}, r"DrydenTurbulence\.airspeed: .*> 0 m/s, got 0\.0"),
    (_dryden, (), {"duration": 0.0}, r"DrydenTurbulence\.duration: .*> 0 s, got 0\.0"),
    (_dryden, (), {"duration": math.inf}, r"DrydenTurbulence\.duration: .*got inf"),
    (_dryden, (), {"duration": 1e6, "dt": 0.01}, r"expected duration / dt <= 5000000 samples"),
    (_dryden, (), {"release_altitude": 0.0}, r"release_altitude: expected a finite number in "
                                             r"\(0, 304\.8\] m"),
    (_dryden, (), {"release_altitude": 400.0}, r"release_altitude: .*1000 ft.*got 400\.0"),
    (_dryden, (), {"sink_rate": -1.0}, r"DrydenTurbulence\.sink_rate: .*>= 0 m/s, got -1\.0"),
    (_dryden, (), {"from_deg": -1.0}, r"DrydenTurbulence\.from_deg: .*got -1\.0"),
    (_dryden, (), {"level": "extreme"}, r"DrydenTurbulence\.level: expected one of "
                                        r"\['light', 'moderate', 'severe'\], got 'extreme'"),
    (_dryden, (), {"level": None}, r"expected exactly one of level and w20, got level=None, "
                                   r"w20=None"),
    (_dryden, (), {"w20": 5.0}, r"expected exactly one of level and w20"),
    (_dryden, (), {"level": None, "w20": -2.0}, r"DrydenTurbulence\.w20: .*>= 0 m/s, got -2\.0"),
    (wind_from_spec, (1.0, 0.0, "cubic"), {}, r"shear: expected one of .*got 'cubic'"),
    (wind_from_spec, (1.0, 0.0, "log", "extreme"), {}, r"turbulence: expected one of "
                                                       r".*got 'extreme'"),
    (wind_from_spec, (1.0, 0.0, "log", "light"), {}, r"seed: expected a value with "
                                                     r"turbulence='light', got None"),
    (wind_from_spec, (1.0, 0.0, "none", "light"), {"seed": 1}, r"airspeed: expected a value"),
    (wind_from_spec, (-1.0, 0.0), {}, r"ConstantWind\.speed: expected a finite number >= 0"),
]


@pytest.mark.parametrize(("fn", "args", "kwargs", "match"), BAD,
                         ids=[f"{getattr(b[0], '__name__', b[0])}-{i}" for i, b in enumerate(BAD)])
def test_construction_errors(fn: Any, args: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(WindError, match=match):
        fn(*args, **kwargs)


AT_BAD: list[tuple[WindField, Any, Any, str]] = [
    (turbulence(duration=5.0), 5.2, POS, r"t: expected 0 <= t <= duration = 5\.0 s, got 5\.2"),
    (turbulence(duration=5.0), -0.1, POS, r"t: expected 0 <= t <= duration"),
    (turbulence(duration=5.0), math.nan, POS, r"t: expected a finite time in s, got nan"),
    (LogShear(1.0, 0.0), 0.0, [0.0, 1.0], r"position: expected 3 finite north-east-up"),
    (PowerLawShear(1.0, 0.0), 0.0, [0.0, 0.0, math.nan], r"position: expected 3 finite"),
    (OneMinusCosineGust(0.0, 1.0, (0, 0, 1)), "1", POS, r"t: expected a finite time"),
]


@pytest.mark.parametrize(("wind", "t", "pos", "match"), AT_BAD,
                         ids=["beyond-duration", "negative-t", "nan-t", "short-position",
                              "nan-position", "string-t"])
def test_query_errors(wind: WindField, t: Any, pos: Any, match: str) -> None:
    with pytest.raises(WindError, match=match):
        wind.at(t, pos)


def test_exactly_at_duration_is_allowed() -> None:
    turb = turbulence(duration=5.0)
    np.testing.assert_array_equal(turb.at(5.0, POS), turb.neu[-1])
    assert KNOT == pytest.approx(0.514444, rel=1e-6)


PUBLIC = [getattr(wind, name) for name in wind.__all__ if callable(getattr(wind, name))]


@pytest.mark.parametrize("obj", PUBLIC, ids=lambda o: o.__name__)
def test_public_arguments_are_documented(obj: Any) -> None:
    """As tests/test_docstrings.py, for this module (not re-exported by the package)."""
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{obj.__name__} has no docstring"
    targets = [obj]
    if inspect.isclass(obj):
        targets = [] if obj.__init__ is object.__init__ else [obj.__init__]
        targets += [getattr(obj, m) for m in ("at", "speed", "from_neu") if hasattr(obj, m)]
    for target in targets:
        text = doc if target in (obj, obj.__init__) else inspect.getdoc(target) or ""
        assert text.strip(), f"{obj.__name__}.{target.__name__} has no docstring"
        documented = {part.strip() for line in text.splitlines()
                      if (m := re.match(r"^\s*([A-Za-z_][\w, ]*?)\s+:", line))
                      for part in m.group(1).split(",")}
        missing = [p for p in inspect.signature(target).parameters
                   if p not in ("self", "cls") and p not in documented]
        assert not missing, f"{obj.__name__}.{target.__name__}: not documented: {missing}"
