"""FlightEnd and the wind source: the enums and types the closed loop records with."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.flight.flightlog import FlightEnd
from mpc_parafoil.simulation.trajectory import FAILURE_STATUSES
from mpc_parafoil.world.wind import ConstantWind, wind_source


def test_flight_end_failures_are_the_simulators_failures() -> None:
    assert {e.value for e in FlightEnd if e.failed} == set(FAILURE_STATUSES)
    assert FlightEnd("facade") is FlightEnd.FACADE
    assert json.dumps({"end": FlightEnd.GROUND}) == '{"end": "ground"}'


@pytest.mark.parametrize(("wind", "constant"), [
    (None, [0.0, 0.0, 0.0]),
    ((1.0, -2.0, 0.5), [1.0, -2.0, 0.5]),
    (lambda t, pos: np.array([t, 0.0, 0.0]), None),
], ids=["still", "vector", "callable"])
def test_wind_source_normalises_every_form(wind, constant) -> None:
    src = wind_source(wind)
    if constant is None:
        assert src.constant is None
        assert src.at(2.0, np.zeros(3)).tolist() == [2.0, 0.0, 0.0]
    else:
        assert src.constant.tolist() == constant
        assert src.at(5.0, np.ones(3)).tolist() == constant


def test_wind_source_takes_a_field_and_rejects_a_bad_vector() -> None:
    src = wind_source(ConstantWind.from_neu((0.0, 3.0, 0.0)))
    assert src.constant is None  # a field is evaluated, not assumed constant
    field = ConstantWind.from_neu((0.0, 3.0, 0.0))
    assert np.array_equal(src.at(1.0, np.zeros(3)), field.at(1.0, np.zeros(3)))
    with pytest.raises(SimulationError, match=r"wind: expected 3 finite north-east-up"):
        wind_source((1.0, np.nan, 0.0))
