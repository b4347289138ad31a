"""Guidance: from "release here, go through that window" to the references the controllers track.

* :mod:`.envelope` - what the vehicle can fly (from its glide polar), the wind triangle;
* :mod:`.path` - the path database ``Gamma(h)`` of the seed's section 6.1;
* :mod:`.lookahead` - the seed's lookahead commands, flown through the wind triangle;
* :mod:`.reference` - heading and position references over a prediction horizon;
* :mod:`.planner` - feasible paths to a ground point or through a window, and re-planning.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpc_parafoil._lazy import exports

if TYPE_CHECKING:
    from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
    from mpc_parafoil.guidance.lookahead import (
        LookaheadCommand,
        LookaheadSettings,
        lookahead_command,
    )
    from mpc_parafoil.guidance.path import PathDatabase, PathPoint
    from mpc_parafoil.guidance.planner import (
        GroundTarget,
        Plan,
        PlannerSettings,
        Replanner,
        WindowTarget,
        plan,
    )
    from mpc_parafoil.guidance.reference import (
        HeadingReference,
        PositionReference,
        heading_reference,
        position_reference,
    )

__all__ = [
    "GlideEnvelope",
    "GroundTarget",
    "HeadingReference",
    "LookaheadCommand",
    "LookaheadSettings",
    "PathDatabase",
    "PathPoint",
    "Plan",
    "PlannerSettings",
    "PositionReference",
    "Replanner",
    "WindowTarget",
    "heading_reference",
    "lookahead_command",
    "plan",
    "position_reference",
    "wind_triangle",
]

__getattr__ = exports(__name__, {
    "GlideEnvelope": "mpc_parafoil.guidance.envelope",
    "wind_triangle": "mpc_parafoil.guidance.envelope",
    "LookaheadCommand": "mpc_parafoil.guidance.lookahead",
    "LookaheadSettings": "mpc_parafoil.guidance.lookahead",
    "lookahead_command": "mpc_parafoil.guidance.lookahead",
    "PathDatabase": "mpc_parafoil.guidance.path",
    "PathPoint": "mpc_parafoil.guidance.path",
    "GroundTarget": "mpc_parafoil.guidance.planner",
    "Plan": "mpc_parafoil.guidance.planner",
    "PlannerSettings": "mpc_parafoil.guidance.planner",
    "Replanner": "mpc_parafoil.guidance.planner",
    "WindowTarget": "mpc_parafoil.guidance.planner",
    "plan": "mpc_parafoil.guidance.planner",
    "HeadingReference": "mpc_parafoil.guidance.reference",
    "PositionReference": "mpc_parafoil.guidance.reference",
    "heading_reference": "mpc_parafoil.guidance.reference",
    "position_reference": "mpc_parafoil.guidance.reference",
})
