"""Study definitions shared by the study tests (the fixtures built on them are in conftest.py)."""

from __future__ import annotations

# Two cells: 65 m out is flown, 200 m out from 30 m up is beyond reach (the planner refuses).
# Drops in index order: 0 "mpc" and 1 "pp" flown (about 11 s of flight each), 2 and 3 refused.
TINY = """
[study]
name = "tiny"
description = "Two controllers, one flown cell, one refused cell."
seed = 7
n = 1

[scenario]
release_height = 30.0
dispersion = 2.0

[[controllers]]
label = "mpc"
kind = "lmpc"
settings = { dt = 0.5, horizon = 6 }

[[controllers]]
label = "pp"
kind = "pp"

[grid]
release_distance = [65.0, 200.0]

[sample]
wind_from_rel_deg = [-90.0, 90.0]
"""
