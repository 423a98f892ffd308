"""gwac: mobile-robot path planning for complex dynamic environments.

The GWAC planner: a genetic algorithm with Dijkstra repair plans the global path among
enlarged static polygon obstacles (off-line); on-line, the robot waits, accelerates or
maneuvers around moving obstacles it senses.

Main entry points: :func:`gwac.scenario.load_scenario`, :func:`gwac.visibility.build_visibility`,
:func:`gwac.plan.plan`, :func:`gwac.simulate.simulate`, :func:`gwac.audit.audit` (``gwac.plan``,
``gwac.simulate`` and ``gwac.audit`` are the modules). The names below are imported on first
use, so that ``gwac --version`` or ``gwac schema`` start without loading the numeric stack.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from ._version import __version__

_LAZY = {
    "GwacError": "errors",
    "NoPathError": "errors",
    "ScenarioError": "errors",
    "PlanResult": "plan",
    "PlanStatus": "plan",
    "plan_exact": "plan",
    "Scenario": "scenario",
    "load_scenario": "scenario",
    "save_scenario": "scenario",
    "VisibilityGraph": "visibility",
    "build_visibility": "visibility",
    "Run": "simulate",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'gwac' has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
