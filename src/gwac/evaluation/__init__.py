"""Independent yardsticks of the planner: the continuous-time safety audit of a trajectory
(:mod:`gwac.evaluation.audit`, shapely only) and the time-optimal traversal of a path with
perfect knowledge (:mod:`gwac.evaluation.reference`). They import only the scenario and pure
geometry, never the planners."""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .audit import AuditReport, audit, audit_run, goal_tolerance, is_unavoidable

_REFERENCE = ("Traversal", "time_optimal_traversal", "time_optimal_arrival",
              "forbidden_regions", "brute_force_arrival")

__all__ = ["AuditReport", "audit", "audit_run", "goal_tolerance", "is_unavoidable",
           *_REFERENCE]


def __getattr__(name: str) -> Any:
    if name in _REFERENCE:  # compiled (numba): loaded on first use
        value = getattr(import_module(".reference", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
