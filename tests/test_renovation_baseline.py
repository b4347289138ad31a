"""The restructured package flies, solves and generates exactly what it did before.

``tests/data/renovation_baseline.json`` was recorded by ``python tests/renovation_fingerprints.py``
on the commit before the restructuring (controller contract, model layer, flight loop, plots).
The independent reason for every expected value: a change of structure alone must not move a
single bit, so the reference is the code as it was, not as it is.
"""

from __future__ import annotations

import json

import pytest
from renovation_fingerprints import (
    BASELINE,
    DROPS,
    drop_fingerprint,
    library_fingerprints,
)

RECORDED = json.loads(BASELINE.read_text())


def _differences(got: object, want: object, path: str = "") -> list[str]:
    if isinstance(want, dict) and isinstance(got, dict):
        out = [f"{path}/{k}: missing" for k in want if k not in got]
        out += [f"{path}/{k}: unexpected" for k in got if k not in want]
        for k in want:
            if k in got:
                out += _differences(got[k], want[k], f"{path}/{k}")
        return out
    return [] if got == want else [f"{path}: expected {want!r}, got {got!r}"]


@pytest.mark.parametrize("name", list(DROPS), ids=list(DROPS))
def test_drop_is_bit_identical(name: str) -> None:
    diff = _differences(drop_fingerprint(name), RECORDED["drops"][name])
    assert not diff, "\n".join(diff)


def test_libraries_and_steps_are_bit_identical() -> None:
    diff = _differences(library_fingerprints(), RECORDED["libraries"])
    assert not diff, "\n".join(diff)
