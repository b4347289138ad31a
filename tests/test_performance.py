"""Performance: each item computed once per model, equal to the function it memoizes."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.testing import assert_array_equal

from mpc_parafoil.analysis.performance import STALL_FRACTION, performance
from mpc_parafoil.analysis.polar import glide_polar
from mpc_parafoil.analysis.stiffness import rk4_step_limit
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.model import build_model
from mpc_parafoil.simulation.simulate import Simulator


def test_one_performance_per_model_and_each_item_once(rigid6) -> None:
    model = build_model(rigid6.vehicle, "rigid6")
    perf = performance(model)
    assert performance(model) is perf
    assert perf.trim(0.5) is perf.trim(0.5, 0.0)
    assert perf.polar() is perf.polar()
    assert perf.speed_polar is perf.polar(np.linspace(0.0, 1.0, 21))
    # a model made from it by replace is another model: its own, empty memo
    other = dataclasses.replace(model)
    assert other.memo == {} and performance(other) is not perf


def test_items_equal_the_functions_they_memoize(rigid6) -> None:
    model = build_model(rigid6.vehicle, "rigid6")
    perf = performance(model)
    assert_array_equal(perf.trim(0.3, 0.2).x, trim(model, 0.3, 0.2).x)
    assert_array_equal(perf.polar().glide_ratio, glide_polar(model).glide_ratio)
    brakes = ((0.0, 0.0), (1.0, 1.0))
    assert perf.step_limit(brakes).step == rk4_step_limit(model, brakes).step
    # the simulator's default stall threshold is the model's, from the full-brake trim
    assert Simulator(model).stall_airspeed == perf.stall_airspeed
    assert perf.stall_airspeed == STALL_FRACTION * trim(model, 1.0, 0.0).airspeed
