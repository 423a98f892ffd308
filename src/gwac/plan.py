"""Plan results and the ``plan(scenario, method)`` facade (``ga`` | ``exact``)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any

import numpy as np

from .geometry import enlarge_all
from .search import shortest_path
from .visibility import VisibilityGraph, build_visibility

if TYPE_CHECKING:  # pragma: no cover
    from .scenario import GAConfig, Scenario

__all__ = [
    "PlanStatus",
    "PlanResult",
    "plan",
    "plan_exact",
    "plan_exact_scenario",
    "result_from_nodes",
]

METHODS = ("ga", "exact")


class PlanStatus(StrEnum):
    """How a global plan ended."""

    OK = "ok"  #: a collision-free path was found
    NO_PATH = "no_path"  #: the goal cannot be reached (exact planner)
    INFEASIBLE = "infeasible"  #: the GA found no feasible path (best infeasible one given)

@dataclass(frozen=True)
class PlanResult:
    """A global plan.

    Attributes
    ----------
    method : str
        ``"ga"`` or ``"exact"``.
    status : PlanStatus
    vertices : tuple of int
        Nodes of the path in the paper's 1-based numbering (start N+1 first, goal N+2 last).
    path : ndarray, shape (k, 2)
        Waypoint coordinates.
    length : float
        Path length (``inf`` when there is no path).
    compute_time_s : float
        Planner wall time, graph build excluded.
    extra : dict
        Method-specific fields (the GA's ``history``, ``seed``, ...), written to JSON as-is.
    """

    method: str
    status: PlanStatus
    vertices: tuple[int, ...]
    path: np.ndarray
    length: float
    compute_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the plan is a collision-free path."""
        return self.status is PlanStatus.OK

    @property
    def nodes(self) -> list[int]:
        """The path's nodes as 0-based indices into the graph."""
        return [v - 1 for v in self.vertices]

    def ratio_to(self, optimum: PlanResult) -> float:
        """This path's length over the ``optimum``'s (nan when either has no path)."""
        if self.ok and optimum.ok and optimum.length > 0:
            return self.length / optimum.length
        return math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: method, status, vertices, path, length, compute_time_s, extras."""
        out: dict[str, Any] = {
            "method": self.method,
            "status": self.status.value,
            "vertices": [int(v) for v in self.vertices],
            "path": np.asarray(self.path, dtype=float).tolist(),
            "length": float(self.length) if np.isfinite(self.length) else None,
            "compute_time_s": float(self.compute_time_s),
        }
        out.update(self.extra)
        return out


def result_from_nodes(
    coords: np.ndarray,
    method: str,
    status: PlanStatus,
    nodes: list[int],
    length: float,
    compute_time_s: float,
    **extra: Any,
) -> PlanResult:
    """Make a :class:`PlanResult` from 0-based node indices into ``coords`` (the node
    coordinates in the paper's numbering, e.g. ``graph.nodes``)."""
    return PlanResult(
        method=method,
        status=status,
        vertices=tuple(int(n) + 1 for n in nodes),
        path=np.asarray(coords)[list(nodes)] if nodes else np.zeros((0, 2)),
        length=float(length),
        compute_time_s=float(compute_time_s),
        extra=dict(extra),
    )


def plan_exact(graph: VisibilityGraph) -> PlanResult:
    """The exact shortest collision-free path: Dijkstra over the visibility graph.

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> from gwac.visibility import build_visibility
    >>> r = plan_exact(build_visibility(load_scenario("fig5")))
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    t0 = time.perf_counter()
    length, nodes = shortest_path(graph.A, graph.start, graph.goal)
    dt = time.perf_counter() - t0
    status = PlanStatus.OK if nodes else PlanStatus.NO_PATH
    return result_from_nodes(graph.nodes, "exact", status, nodes, length, dt)


def plan_exact_scenario(scn: Scenario) -> PlanResult:
    """The exact shortest path of a scenario without building the matrices A and B.

    Same answer as ``plan_exact(build_visibility(scn))`` (same length, nodes in the same
    paper numbering), found by :func:`gwac.exact.exact_plan` (pruned graph, lazy collision
    tests). ``compute_time_s`` covers everything after the obstacles' enlargement.

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> r = plan_exact_scenario(load_scenario("fig5"))
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    from .exact import exact_plan

    polygons = enlarge_all(scn)
    t0 = time.perf_counter()
    length, nodes = exact_plan(polygons, scn.robot.start, scn.robot.goal, tuple(scn.world))
    dt = time.perf_counter() - t0
    coords = np.concatenate([*polygons, np.asarray([scn.robot.start, scn.robot.goal], float)])
    status = PlanStatus.OK if nodes else PlanStatus.NO_PATH
    return result_from_nodes(coords, "exact", status, nodes, length, dt)


def plan(
    scn: Scenario,
    method: str | None = None,
    *,
    seed: int | None = None,
    ga: GAConfig | None = None,
    graph: VisibilityGraph | None = None,
    progress: Any = None,
) -> PlanResult:
    """Plan the global (static) path of a scenario.

    Parameters
    ----------
    scn : Scenario
    method : {"ga", "exact"}, optional
        Defaults to ``scn.planner.method``.
    seed : int, optional
        GA seed; defaults to ``scn.planner.seed``.
    ga : GAConfig, optional
        GA settings; default ``scn.planner.ga``.
    graph : VisibilityGraph, optional
        A prebuilt graph of ``scn`` (saves rebuilding it). Without one, the exact method
        builds no matrices (:func:`plan_exact_scenario`); the GA builds the graph.
    progress : callable, optional
        Called by the GA as ``progress(generation, best_fitness)`` after each generation.

    Returns
    -------
    PlanResult
        Its ``status`` says whether a path was found; planning never raises for an
        unreachable goal.
    """
    method = method or scn.planner.method
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
    if method == "exact":
        return plan_exact(graph) if graph is not None else plan_exact_scenario(scn)
    graph = graph if graph is not None else build_visibility(scn)
    from .ga import plan_ga

    return plan_ga(
        graph,
        ga if ga is not None else scn.planner.ga,
        seed=scn.planner.seed if seed is None else seed,
        progress=progress,
    )
