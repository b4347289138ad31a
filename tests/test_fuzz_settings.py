"""Property-based checks of every settings and scenario constructor.

For each frozen settings dataclass a table gives, field by field, the values it accepts and the
values of the right type that are out of range. Hypothesis then replaces one field at a time:

* by a value of the wrong type (``None``, strings, booleans, lists, tables, complex numbers, NaN,
  +-inf, integers beyond the float range; for integer fields also fractional floats): the
  constructor must raise the package's own exception, and its message must name the class and
  the field;
* by an out-of-range value of the right type: the same;
* by a valid value: the constructor must succeed and keep the value.

``NMPCSettings`` also gets a few fixed wrong types for ``dt`` at the end.

Every run draws the same examples (``derandomize=True``, no example database).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpc_parafoil.control.glide import GlideSlopeSettings
from mpc_parafoil.control.lmpc import LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings
from mpc_parafoil.control.pole_placement import PolePlacementSettings
from mpc_parafoil.errors import (
    GuidanceError,
    ModelError,
    MpcParafoilError,
    SensorError,
    SolverError,
    WindError,
)
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.lookahead import LookaheadSettings
from mpc_parafoil.guidance.planner import PlannerSettings
from mpc_parafoil.guidance.targets import GroundTarget, WindowTarget
from mpc_parafoil.model import ModelOptions
from mpc_parafoil.world.navigation import NavConfig
from mpc_parafoil.world.sensors import AHRSConfig, BaroConfig, GPSConfig
from mpc_parafoil.world.turbulence import LOW_ALTITUDE_LIMIT, DrydenTurbulence
from mpc_parafoil.world.wind import ConstantWind, LogShear, OneMinusCosineGust, PowerLawShear

FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])

HUGE = 10**400  # a TOML integer literal can be this large; it has no float value

# ---------------------------------------------------------------------------- value strategies
_SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, HUGE, -HUGE])
_NOT_A_NUMBER = st.one_of(
    st.none(), st.text(max_size=6), st.booleans(), st.just({}),
    st.lists(st.floats(-10, 10), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(-5, 5), min_size=1, max_size=2),
    st.builds(complex, st.floats(-5, 5), st.floats(0.5, 5)),
)
_NOT_A_FLOAT = st.one_of(_NOT_A_NUMBER, _SPECIAL)
# a huge positive integer is still an integer (a valid seed); only its float has no value
_NOT_AN_INT = st.one_of(_NOT_A_NUMBER, st.sampled_from([math.nan, math.inf, -math.inf, 1.0, 20.0]),
                        st.floats(-1e3, 1e3).filter(lambda v: v != int(v)))
_NOT_A_BOOL = st.one_of(st.none(), st.text(max_size=6), st.integers(-2, 2),
                        st.floats(allow_nan=True), st.lists(st.booleans(), max_size=2))
_NOT_A_VEC3 = st.one_of(
    st.none(), st.text(max_size=6), st.booleans(), st.just({}),
    st.lists(st.floats(-10, 10), max_size=2), st.lists(st.floats(-10, 10), min_size=4,
                                                       max_size=5),
    st.lists(st.one_of(st.floats(-10, 10), _SPECIAL, st.text(max_size=2)), min_size=3,
             max_size=3).filter(lambda v: not all(isinstance(x, float) and math.isfinite(x)
                                                  for x in v)),
    st.just([[1.0, 2.0], [3.0]]),
)


def _floats(lo: float, hi: float, *, open_lo: bool = False, open_hi: bool = False
            ) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, exclude_min=open_lo, exclude_max=open_hi)


def _below(x: float, *, inclusive: bool = False) -> st.SearchStrategy[float]:
    """Finite floats < x (<= x when inclusive)."""
    return st.floats(-1e6, x, exclude_max=not inclusive)


def _above(x: float, *, inclusive: bool = False) -> st.SearchStrategy[float]:
    return st.floats(x, 1e6, exclude_min=not inclusive)


def _text_except(choices: tuple[str, ...]) -> st.SearchStrategy[Any]:
    return st.one_of(st.text(max_size=10).filter(lambda s: s not in choices), st.none(),
                     st.integers(), st.lists(st.sampled_from(choices), min_size=1, max_size=2))


@dataclass(frozen=True)
class Field:
    """One constructor argument: what it accepts and what it must refuse."""

    valid: st.SearchStrategy[Any]
    wrong_type: st.SearchStrategy[Any]
    out_of_range: st.SearchStrategy[Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)  # other arguments it needs
    stored_as_given: bool = True


def num(valid: st.SearchStrategy[Any], out: st.SearchStrategy[Any] | None = None) -> Field:
    return Field(valid, _NOT_A_FLOAT, out)


def pos(hi: float = 1e4) -> Field:
    return num(_floats(0.0, hi, open_lo=True), _below(0.0, inclusive=True))


def nonneg(hi: float = 1e4) -> Field:
    return num(_floats(0.0, hi), _below(0.0))


def unit(*, open_lo: bool = False, open_hi: bool = False) -> Field:
    out = st.one_of(_below(0.0, inclusive=open_lo), _above(1.0, inclusive=open_hi))
    return num(_floats(0.0, 1.0, open_lo=open_lo, open_hi=open_hi), out)


def integer(lo: int, hi: int) -> Field:
    return Field(st.integers(lo, hi), _NOT_AN_INT,
                 st.one_of(st.integers(-10**6, lo - 1), st.integers(hi + 1, 10**9)) if hi < 10**8
                 else st.integers(-10**6, lo - 1))


def flag() -> Field:
    return Field(st.booleans(), _NOT_A_BOOL)


def choice(*options: str) -> Field:
    return Field(st.sampled_from(options), _text_except(options))


def vec3(valid: st.SearchStrategy[Any] | None = None) -> Field:
    if valid is None:
        valid = st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3)
    return Field(valid, _NOT_A_VEC3, stored_as_given=False)


def sensor_vec3() -> Field:
    """A sensor noise: one value or three, >= 0."""
    valid = st.one_of(_floats(0.0, 10.0), st.tuples(*[_floats(0.0, 10.0)] * 3))
    bad = st.one_of(_NOT_A_VEC3.filter(lambda v: not isinstance(v, bool)), _below(0.0),
                    st.tuples(_floats(0, 1), _below(0.0), _floats(0, 1)))
    return Field(valid, bad, stored_as_given=False)


def settings_object(cls: type) -> Field:
    others = st.sampled_from([None, {}, "default", 0, LookaheadSettings(), ModelOptions()])
    return Field(st.builds(cls), others)


# ---------------------------------------------------------------------------- the tables
@dataclass(frozen=True)
class Spec:
    cls: type
    error: type[MpcParafoilError]
    fields: dict[str, Field]
    base: dict[str, Any] = field(default_factory=dict)  # required arguments
    build: Callable[..., Any] | None = None

    def make(self, **changes: Any) -> Any:
        return (self.build or self.cls)(**{**self.base, **changes})


LMPC = Spec(LinearMPCSettings, SolverError, {
    "dt": pos(10.0), "horizon": integer(1, 1000), "q_heading": pos(), "q_roll": nonneg(),
    "r_input": nonneg(), "r_rate": nonneg(), "terminal_weight": nonneg(),
    "da_max": unit(open_lo=True), "rate_max": pos(), "design_brake": unit(),
    "eps_abs": pos(1.0), "eps_rel": nonneg(1.0), "max_iter": integer(1, 10**6),
    "time_limit": nonneg(),
})

POLE = Spec(PolePlacementSettings, SolverError, {
    "dt": num(_floats(0.0, 0.5, open_lo=True), _below(0.0, inclusive=True)),
    "design_brake": unit(), "bandwidth": pos(100.0), "damping": unit(open_lo=True),
    "keep_damping": unit(),
    "poles": Field(st.one_of(st.none(), st.lists(st.one_of(
        _floats(-10, -0.1), st.builds(complex, _floats(-10, -0.1), _floats(-5, 5))),
        min_size=11, max_size=11).map(tuple)),
        st.one_of(st.text(max_size=4), st.lists(_floats(-1, 0), min_size=1, max_size=3),
                  st.tuples(st.sampled_from([math.nan, math.inf, HUGE, "x", None, True])))),
    "structure": choice("decoupled", "coupled"),
    "anti_windup": choice("conditional", "back_calculation", "none"),
    "back_calculation_gain": num(_floats(1e-6, 20.0),
                                 st.one_of(_below(0.0, inclusive=True), _above(20.0))),
    # the box within the model's inputs is checked by the controller, against its model
    "u_lower": Field(st.tuples(_floats(-5.0, 0.99), _floats(-5.0, 0.99)), _NOT_A_VEC3,
                     st.one_of(st.tuples(_floats(1.0, 5.0), _floats(-1, 0)),
                               st.tuples(_floats(0, 0.5), _floats(1.0, 5.0)),
                               st.just((1.0, 1.0))), stored_as_given=False),
    "u_upper": Field(st.tuples(_floats(0.01, 5.0), _floats(-0.99, 5.0)), _NOT_A_VEC3,
                     st.one_of(st.tuples(_floats(-5.0, 0.0), _floats(0, 1)),
                               st.tuples(_floats(0.5, 1), _floats(-5.0, -1.0)),
                               st.just((0.0, 1.0))), stored_as_given=False),
    "wrap_heading": flag(), "rank_tol": unit(open_lo=True, open_hi=True),
})

NMPC = Spec(NMPCSettings, SolverError, {
    "dt": pos(2.0), "horizon": integer(1, 200),
    # any count >= 0 is a valid setting (the controller checks it against the model's RK4
    # stability limit, not the settings)
    "substeps": Field(st.one_of(st.just(0), st.integers(1, 100)), _NOT_AN_INT,
                      st.integers(-100, -1)),
    "integrator": choice("rk4", "radau2", "radau3"),
    "integrator_steps": integer(1, 10**8), "newton_iterations": integer(1, 10**8),
    "q_along": nonneg(), "q_cross": nonneg(), "q_alt": nonneg(), "q_heading": nonneg(),
    "heading_error": choice("course", "heading"),
    "r_ds": pos(), "r_da": nonneg(), "r_rate_ds": nonneg(), "r_rate_da": nonneg(),
    "terminal_weight": nonneg(),
    "ds_min": num(_floats(0.0, 0.5), st.one_of(_below(0.0), _above(1.0, inclusive=True))),
    "ds_max": num(_floats(0.5, 1.0), st.one_of(_below(0.0, inclusive=True), _above(1.0))),
    "da_max": unit(open_lo=True), "rate_ds": pos(), "rate_da": pos(),
    "phi_max": num(_floats(0.0, math.pi / 2, open_lo=True, open_hi=True),
                   st.one_of(_below(0.0, inclusive=True), _above(math.pi / 2, inclusive=True))),
    "v_min": nonneg(), "slack_l1": nonneg(), "slack_l2": pos(),
    "design_brake": unit(), "solver": choice("rti", "sqp", "ipopt"),
    # None (by the solver) or a Hessian
    "hessian": Field(st.sampled_from([None, "gauss-newton", "exact", "euler"]),
                     st.one_of(st.text(max_size=10).filter(
                         lambda s: s not in ("gauss-newton", "exact", "euler")), st.integers(),
                         st.lists(st.just("exact"), min_size=1, max_size=2)),
                     extra={"solver": "sqp"}),
    "max_iter": integer(1, 10**8), "cold_iterations": integer(0, 10**8),
    "cold_steps": integer(1, 10**8),
    "time_limit": nonneg(), "kkt_tol": pos(1.0),
    "step_tol": pos(1.0), "qp_max_iter": integer(1, 10**8), "qp_eps": pos(1.0),
    "qp_solver": choice("daqp", "osqp"),
    "qp_polish": Field(st.one_of(st.none(), st.booleans()),
                       st.one_of(st.text(max_size=3), st.integers(0, 1), st.floats())),
    "compile": flag(),
})

GLIDE = Spec(GlideSlopeSettings, SolverError, {
    "kp": nonneg(10.0), "ki": nonneg(10.0), "trim_brake": unit(),
    "min_brake": num(_floats(0.0, 0.5), _below(0.0)),
    "max_brake": num(_floats(0.5, 1.0), st.one_of(_below(0.0), _above(1.0))),
})

LOOKAHEAD = Spec(LookaheadSettings, GuidanceError, {
    "lookahead_altitude": pos(), "min_lookahead_distance": nonneg(),
    "locate_altitude_window": pos(),
})

PLANNER = Spec(PlannerSettings, GuidanceError, {
    "margin": num(_floats(0.0, 0.5, open_hi=True),
                  st.one_of(_below(0.0), _above(0.5, inclusive=True))),
    "final_length": num(_floats(30.0, 1e3), _below(0.0, inclusive=True)),
    "min_final_length": num(_floats(1e-3, 30.0), _below(0.0, inclusive=True)),
    "max_brake": num(_floats(1e-3, 1.0), st.one_of(_below(0.0, inclusive=True), _above(1.0))),
    "window_overshoot": pos(), "facade_clearance": nonneg(), "release_run": nonneg(),
    "polygon_sides": integer(8, 720), "max_loops": integer(0, 1000), "calm_wind": nonneg(),
    "min_replan_interval": nonneg(), "wind_change": pos(), "max_deviation": pos(),
    "freeze_height": nonneg(),
    "authority_tolerance": num(_floats(1e-3, 1.0),
                               st.one_of(_below(0.0, inclusive=True), _above(1.0))),
    "replan_final_length": pos(), "wind_time_constant": pos(),
    "target_authority": num(_floats(1e-3, 0.999),
                            st.one_of(_below(0.0, inclusive=True), _above(1.0, inclusive=True))),
})

DROP = Spec(DropScenario, GuidanceError, {
    "vehicle": Field(st.text(min_size=1, max_size=20),
                     st.one_of(st.just(""), st.none(), st.integers(), st.lists(st.text()))),
    "target": choice("window", "ground"),
    "window_centre": vec3(st.tuples(*[_floats(-1e4, 1e4)] * 3)),
    "window_normal_deg": num(_floats(-1e4, 1e4)), "release_height": pos(),
    "release_distance": pos(), "release_offset": num(_floats(-1e4, 1e4)),
    "release_heading_deg": Field(st.one_of(st.none(), _floats(-1e4, 1e4)),
                                 _NOT_A_FLOAT.filter(lambda v: v is not None)),
    "wind_speed": nonneg(30.0),
    "wind_from_deg": Field(st.one_of(st.none(), _floats(0.0, 360.0)),
                           _NOT_A_FLOAT.filter(lambda v: v is not None),
                           st.one_of(_below(0.0), _above(360.0))),
    "turbulence": choice("none", "light", "moderate", "severe"),
    "sensors": choice("perfect", "realistic"),
    "seed": integer(0, 10**9), "dispersion": nonneg(100.0),
    "lmpc": settings_object(LinearMPCSettings),
    "pole_placement": settings_object(PolePlacementSettings),
    "nmpc": Field(st.just(NMPCSettings(horizon=5)), settings_object(NMPCSettings).wrong_type),
    "planner": settings_object(PlannerSettings),
    "replan": flag(),
})

NAV = Spec(NavConfig, SensorError, {
    **{name: pos(100.0) for name in (
        "dt", "accel_noise", "angular_accel_noise", "kinematic_noise", "wind_random_walk",
        "bias_random_walk", "sigma0_position", "sigma0_attitude", "sigma0_velocity",
        "sigma0_rates", "sigma0_wind", "sigma0_bias", "max_substep", "buffer_s")},
    "gate_probability": num(_floats(0.5, 1.0, open_lo=True, open_hi=True),
                            st.one_of(_below(0.5, inclusive=True), _above(1.0, inclusive=True))),
})

_DROPOUTS_BAD = st.one_of(
    st.text(min_size=1, max_size=4), st.integers(), st.just([(1.0,)]), st.just([(2.0, 1.0)]),
    st.just([(0.0, math.nan)]), st.just([(0.0, HUGE)]), st.just([(0.0, 2.0), (1.0, 3.0)]),
    st.just([(5.0, 6.0), (1.0, 2.0)]), st.just([("a", "b")]), st.just({}), st.just(""),
    st.just({(0.0, 1.0): 1}),
)
_DROPOUTS_OK = st.lists(_floats(0.0, 100.0), max_size=6, unique=True).map(
    lambda v: tuple((a, b) for a, b in zip(sorted(v)[::2], sorted(v)[1::2], strict=False)))

GPS = Spec(GPSConfig, SensorError, {
    "sigma_position": sensor_vec3(), "sigma_velocity": sensor_vec3(), "rate_hz": pos(100.0),
    "latency": nonneg(5.0),
    "dropouts": Field(_DROPOUTS_OK, _DROPOUTS_BAD, stored_as_given=False),  # {}, "": refused
})
AHRS = Spec(AHRSConfig, SensorError, {
    "sigma_attitude": sensor_vec3(), "sigma_rates": sensor_vec3(), "rate_hz": pos(1000.0),
    "gyro_bias_sigma0": nonneg(1.0), "gyro_bias_random_walk": nonneg(1.0), "latency": nonneg(5.0),
})
BARO = Spec(BaroConfig, SensorError, {
    "sigma": nonneg(10.0), "rate_hz": pos(100.0), "bias": num(_floats(-1e3, 1e3)),
    "latency": nonneg(5.0),
})

_DIRECTION = num(_floats(0.0, 360.0), st.one_of(_below(0.0), _above(360.0)))
CONSTANT_WIND = Spec(ConstantWind, WindError, {
    "speed": nonneg(50.0), "from_deg": _DIRECTION, "up": num(_floats(-20.0, 20.0)),
}, base={"speed": 3.0, "from_deg": 270.0})
LOG_SHEAR = Spec(LogShear, WindError, {
    "speed_ref": nonneg(50.0), "from_deg": _DIRECTION, "h_ref": num(_floats(0.05, 100.0),
                                                                  _below(0.0457, inclusive=True)),
    "z0": num(_floats(1e-4, 6.0), st.one_of(_below(0.0, inclusive=True), _above(6.096))),
}, base={"speed_ref": 3.0, "from_deg": 90.0})
POWER_SHEAR = Spec(PowerLawShear, WindError, {
    "speed_ref": nonneg(50.0), "from_deg": _DIRECTION, "h_ref": pos(100.0),
    "exponent": unit(open_lo=True),
}, base={"speed_ref": 3.0, "from_deg": 90.0})
GUST = Spec(OneMinusCosineGust, WindError, {
    "start": nonneg(100.0), "length_s": pos(100.0), "amplitude": vec3(),
}, base={"start": 1.0, "length_s": 2.0, "amplitude": (0.0, 1.0, 0.0)})
DRYDEN = Spec(DrydenTurbulence, WindError, {
    "seed": integer(0, 2**63), "dt": num(_floats(0.005, 0.2), _below(0.0, inclusive=True)),
    "airspeed": num(_floats(1.0, 30.0), _below(0.0, inclusive=True)),
    "duration": num(_floats(0.1, 10.0), _below(0.0, inclusive=True)),
    "release_altitude": num(_floats(20.0, LOW_ALTITUDE_LIMIT),
                            st.one_of(_below(0.0, inclusive=True), _above(LOW_ALTITUDE_LIMIT))),
    "sink_rate": nonneg(5.0), "from_deg": _DIRECTION,
    "level": Field(st.sampled_from(["light", "moderate", "severe"]),
                   _text_except(("light", "moderate", "severe")).filter(lambda v: v is not None)),
    "w20": Field(_floats(0.0, 30.0), _NOT_A_FLOAT.filter(lambda v: v is not None),
                 _below(0.0), extra={"level": None}),
}, base={"seed": 1, "dt": 0.05, "airspeed": 8.0, "duration": 2.0, "release_altitude": 100.0,
         "sink_rate": 2.0, "level": "light"})

MODEL_OPTIONS = Spec(ModelOptions, ModelError, {"munk_moment": flag()})

GROUND = Spec(GroundTarget, GuidanceError, {
    "position": vec3(),
    "final_track_deg": Field(st.one_of(st.none(), _floats(-720.0, 720.0)),
                             _NOT_A_FLOAT.filter(lambda v: v is not None)),
}, base={"position": (0.0, 0.0, 0.0)})
WINDOW = Spec(WindowTarget, GuidanceError, {
    "centre": vec3(), "normal_deg": num(_floats(-720.0, 720.0)), "width": pos(100.0),
    "height": pos(100.0),
}, base={"centre": (0.0, 0.0, 10.0), "normal_deg": 180.0})

_THREE_POSITIVE = st.lists(_floats(0.1, 50.0), min_size=3, max_size=3)
_THREE_BAD = st.one_of(_NOT_A_VEC3, st.lists(_floats(-5.0, 0.0), min_size=3, max_size=3))
ENVELOPE = Spec(GlideEnvelope, GuidanceError, {
    "delta_s": Field(st.lists(_floats(0.0, 1.0), min_size=3, max_size=3), _NOT_A_VEC3.filter(
        lambda v: not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, float)
                                                                  for x in v))),
        st.lists(_above(1.0), min_size=3, max_size=3), stored_as_given=False),
    "horizontal_speed": Field(_THREE_POSITIVE, _THREE_BAD, stored_as_given=False),
    "sink_rate": Field(_THREE_POSITIVE, _THREE_BAD, stored_as_given=False),
    "min_turn_radius": num(st.one_of(_floats(0.1, 1e3), st.just(math.inf)),
                           _below(0.0, inclusive=True)),
    "max_turn_rate": nonneg(10.0),
}, base={"delta_s": [0.0, 0.5, 1.0], "horizontal_speed": [9.0, 8.0, 7.0],
         "sink_rate": [3.0, 3.2, 3.6]})

SPECS = [LMPC, POLE, NMPC, GLIDE, LOOKAHEAD, PLANNER, DROP, NAV, GPS, AHRS, BARO, CONSTANT_WIND,
         LOG_SHEAR, POWER_SHEAR, GUST, DRYDEN, MODEL_OPTIONS, GROUND, WINDOW, ENVELOPE]
SPEC_IDS = [s.cls.__name__ for s in SPECS]


def _names_field(message: str, spec: Spec, name: str) -> bool:
    return spec.cls.__name__ in message and re.search(rf"(?<!\w){name}(?!\w)", message) is not None


# ---------------------------------------------------------------------------- properties
def test_every_field_has_a_row() -> None:
    """Each table lists every constructor argument."""
    for spec in SPECS:
        names = {f.name for f in dataclasses.fields(spec.cls) if f.init}
        assert set(spec.fields) == names, f"{spec.cls.__name__}: rows {sorted(spec.fields)}"


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
def test_defaults_construct(spec: Spec) -> None:
    spec.make()


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
@FUZZ
@given(data=st.data())
def test_valid_values_construct(spec: Spec, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(spec.fields)), label="field")
    row = spec.fields[name]
    value = data.draw(row.valid, label="value")
    obj = spec.make(**{**row.extra, name: value})
    if row.stored_as_given:
        assert getattr(obj, name) == value


@pytest.mark.parametrize("spec", SPECS, ids=SPEC_IDS)
@FUZZ
@given(data=st.data())
def test_invalid_values_raise_naming_the_field(spec: Spec, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(spec.fields)), label="field")
    row = spec.fields[name]
    bad = row.wrong_type if row.out_of_range is None else st.one_of(row.wrong_type,
                                                                     row.out_of_range)
    value = data.draw(bad, label="value")
    with pytest.raises(spec.error) as info:
        spec.make(**{**row.extra, name: value})
    assert _names_field(str(info.value), spec, name), str(info.value)


# ---------------------------------------------------------------------------- table-driven
_ONE_BAD: list[Any] = ["1.0", None, math.nan, math.inf, HUGE, [1.0], {"a": 1}, {}]


def _rows() -> list[Any]:
    out = []
    for spec in SPECS:
        for name in sorted(spec.fields):
            out.append(pytest.param(spec, name, id=f"{spec.cls.__name__}.{name}"))
    return out


@pytest.mark.parametrize(("spec", "name"), _rows())
def test_each_field_refuses_a_string_nan_none_and_a_table(spec: Spec, name: str) -> None:
    """Every field of every class, with fixed wrong values (the properties draw at random)."""
    row = spec.fields[name]
    for value in _ONE_BAD:
        accepted = {
            "poles": (None,), "qp_polish": (None,), "hessian": (None,),
            "release_heading_deg": (None,),
            "wind_from_deg": (None,), "final_track_deg": (None,), "w20": (None,),
        }.get(name, ())
        if value in accepted or (value is None and name == "level" and spec is DRYDEN):
            continue
        if (value == HUGE and row.wrong_type is _NOT_AN_INT) or (
                name == "vehicle" and isinstance(value, str)):
            continue  # a valid integer / a vehicle name (not loaded by the constructor)
        if name == "min_turn_radius" and value == math.inf:
            continue  # no turn data
        with pytest.raises(spec.error) as info:
            spec.make(**{**row.extra, name: value})
        assert _names_field(str(info.value), spec, name), (value, str(info.value))


@pytest.mark.parametrize("value", ["0.25", None, [0.25], 10**400, 0.25 + 1j],
                         ids=["string", "none", "list", "huge-int", "complex"])
def test_nmpc_settings_wrong_type(value: Any) -> None:
    with pytest.raises(SolverError, match=r"NMPCSettings\.dt"):
        NMPCSettings(dt=value)


def test_dryden_needs_exactly_one_of_level_and_w20() -> None:
    with pytest.raises(WindError, match=r"exactly one of level and w20"):
        DRYDEN.make(w20=3.0)
    with pytest.raises(WindError, match=r"exactly one of level and w20"):
        DRYDEN.make(level=None)


def test_huge_integer_is_named_not_overflowed() -> None:
    """A TOML integer beyond the float range is refused with the field, not OverflowError."""
    with pytest.raises(SolverError, match=r"LinearMPCSettings\.dt: .*got 1000000"):
        LinearMPCSettings(dt=HUGE)
    with pytest.raises(GuidanceError, match=r"PlannerSettings\.final_length"):
        PlannerSettings(final_length=HUGE)


def test_numpy_scalars_are_numbers() -> None:
    s = LinearMPCSettings(dt=np.float64(0.5), horizon=np.int64(4))
    assert (s.dt, s.horizon) == (0.5, 4)
