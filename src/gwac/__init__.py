"""gwac: mobile-robot path planning for complex dynamic environments.

The GWAC planner: a genetic algorithm with Dijkstra repair plans the global path among
enlarged static polygon obstacles (off-line); on-line, the robot waits, accelerates or
maneuvers around moving obstacles it senses.

Main entry points: :func:`gwac.scenario.load_scenario`, :func:`gwac.visibility.build_visibility`,
:func:`gwac.plan.plan`.
"""

__version__ = "0.1.0"

from .errors import GwacError, NoPathError, ScenarioError  # noqa: E402
from .plan import PlanResult, PlanStatus, plan, plan_exact  # noqa: E402
from .scenario import Scenario, load_scenario, save_scenario  # noqa: E402
from .visibility import VisibilityGraph, build_visibility  # noqa: E402

__all__ = [
    "__version__",
    "GwacError",
    "NoPathError",
    "ScenarioError",
    "PlanResult",
    "PlanStatus",
    "plan",
    "plan_exact",
    "Scenario",
    "load_scenario",
    "save_scenario",
    "VisibilityGraph",
    "build_visibility",
]
