"""Path planning and re-planning, the public entry point of the planner.

Re-exports :func:`~mpc_parafoil.guidance.planning.plan` (how a path is planned, in the frame
moving with the air, with free-length patterns), its settings
(:class:`~mpc_parafoil.guidance.planner_settings.PlannerSettings`), the turn-rate budget
(:class:`~mpc_parafoil.guidance.turn_budget.TurnBudget`), what it returns
(:class:`~mpc_parafoil.guidance.plan.Plan`, :class:`~mpc_parafoil.guidance.plan.Leg`), the
targets (:mod:`mpc_parafoil.guidance.targets`) and the in-flight re-planner
(:class:`~mpc_parafoil.guidance.replan.Replanner`). The modules import in one direction:
``planner -> replan -> planning -> suggest -> approach -> air_path -> dubins``; none imports
this one.
"""

from __future__ import annotations

from mpc_parafoil.guidance.envelope import glide_limits
from mpc_parafoil.guidance.plan import Leg, Plan
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.planning import plan
from mpc_parafoil.guidance.replan import ReplanEvent, Replanner
from mpc_parafoil.guidance.targets import GroundTarget, Target, WindowCrossing, WindowTarget
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = [
    "GroundTarget",
    "Leg",
    "Plan",
    "PlannerSettings",
    "ReplanEvent",
    "Replanner",
    "Target",
    "TurnBudget",
    "WindowCrossing",
    "WindowTarget",
    "glide_limits",
    "plan",
]
