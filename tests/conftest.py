"""Shared fixtures: vehicles, models, the seed's release state, and the tiny study; the slow
tier (``tests/slow_tests.txt``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.vehicle import Vehicle, load_vehicle
from mpc_parafoil.simulation.simulate import release_state

SLOW_TESTS = Path(__file__).with_name("slow_tests.txt")


def _slow_tests() -> frozenset[str]:
    lines = SLOW_TESTS.read_text(encoding="utf-8").splitlines() if SLOW_TESTS.exists() else []
    return frozenset(ln.split("#")[0].strip() for ln in lines if ln.split("#")[0].strip())


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark ``slow`` every test function listed in ``tests/slow_tests.txt`` (all of its
    parameter cases), beside those marked in their files: ``python -m pytest -q`` deselects
    them (pyproject's addopts), ``-m "slow or not slow"`` runs the full tier."""
    listed = _slow_tests()
    for item in items:
        if item.nodeid.split("[")[0] in listed:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def warg() -> Vehicle:
    return load_vehicle("warg-2006")


@pytest.fixture(scope="session")
def seed_vehicle() -> Vehicle:
    return load_vehicle("seed-2006-verbatim")


@pytest.fixture(scope="session")
def rigid6(warg: Vehicle) -> ParafoilModel:
    return build_model(warg, "rigid6")


@pytest.fixture(scope="session")
def seed6(seed_vehicle: Vehicle) -> ParafoilModel:
    return build_model(seed_vehicle, "seed6")


@pytest.fixture()
def x_release() -> np.ndarray:
    """The seed's release state (U = 7, W = 2 m/s) at 500 m."""
    return release_state(500.0)


@pytest.fixture(scope="session")
def tiny_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny study of ``tests/study_helpers.py`` (two cells, two controllers) as a file."""
    from study_helpers import TINY

    path = tmp_path_factory.mktemp("study") / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def tiny_reference(tiny_file: Path) -> Any:
    """The tiny study flown serially in this process, with figures, into ``serial/`` beside
    its file (a ``StudyResult``). Tests compare against it; they must not write into it."""
    from mpc_parafoil.montecarlo.runner import run_study

    return run_study(tiny_file, tiny_file.parent / "serial", command="test serial")
