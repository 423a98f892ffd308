"""The peer planners of ``gwac bench``: other libraries' planners on gwac's search space.

One module per peer package, each with ``MODULE`` (the pip package's name), ``missing()``
(one line when the package is not importable, else None; it looks with
:func:`importlib.util.find_spec` and never imports the package) and a planning function
returning a :class:`PeerPlan`:

* :mod:`gwac.bench.peers.extremity` -- ``extremitypathfinder`` (exact visibility graph);
* :mod:`gwac.bench.peers.visgraph` -- ``pyvisgraph`` (exact visibility graph);
* :mod:`gwac.bench.peers.ompl` -- ``ompl``: RRT*, BIT*, PRM* (sampling-based, time-budgeted).

Every peer plans on the same search space as gwac: the scene's static obstacles enlarged by
its ``margin`` in its ``enlarge`` mode (:meth:`gwac.scenario.Problem.from_scenario`, not a
second enlargement), the robot a point, inside the world rectangle. The visibility-graph
peers get the enlarged obstacles merged where they overlap (a shapely union:
:func:`merged_obstacles`), since they treat each polygon as a separate hole.

No peer is trusted: :func:`path_problem` checks each path with gwac's own predicates (the
segments against the enlarged obstacles with :func:`gwac.geometry.segments_free`, the
check gwac's planners use; the world; the ends).

Examples
--------
>>> from gwac.scenario import load_scenario, prepare
>>> problem = prepare(load_scenario("fig5"))
>>> path_problem(problem, [problem.start, [200, 10], problem.goal])
'waypoint 1 (200, 10) is outside the world'
>>> path_problem(problem, [problem.start, [70, 40], problem.goal])
'segment 0 enters an enlarged obstacle'
>>> path_problem(problem, [problem.start, problem.goal]) is None
True
>>> missing_line("surely_not_a_package_of_gwac")
'surely_not_a_package_of_gwac: not installed (pip install gwac[peers]); skipped'
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import import_module
from typing import Any

import numpy as np
import shapely

from ..._optional import installed
from ...geometry.polygons import in_world
from ...planning.visibility import node_usable
from ...scenario.problem import Problem

__all__ = ["PEERS", "PeerPlan", "peer_module", "missing_line", "end_status",
           "merged_obstacles", "path_problem", "path_length", "min_clearance"]

#: planner name -> the module of :mod:`gwac.bench.peers` that runs it.
PEERS = {"extremitypathfinder": "extremity", "pyvisgraph": "visgraph",
         "ompl-rrtstar": "ompl", "ompl-bitstar": "ompl", "ompl-prmstar": "ompl"}


@dataclass(frozen=True)
class PeerPlan:
    """What a peer planner returned.

    Attributes
    ----------
    path : ndarray of shape (k, 2), or None
        The path, start first (None: the peer found none).
    time_s : float
        The planning seconds: the peer's own set-up (graph, roadmap) and query, not gwac's
        preparation of the obstacles nor the check of the path.
    status : str
        ``ok`` (a path), ``no_path`` (none found), or ``invalid_start`` / ``invalid_goal``
        (an end strictly inside an enlarged obstacle or outside the world; the peer was not
        called).
    extra : dict
        Peer-specific numbers (e.g. OMPL's budget), for the row.
    """

    path: np.ndarray | None
    time_s: float
    status: str = "ok"
    extra: dict[str, Any] = field(default_factory=dict)


def peer_module(name: str):
    """The module of :mod:`gwac.bench.peers` that runs planner ``name`` (it does not import
    the peer's package).

    Parameters
    ----------
    name : str
        A key of :data:`PEERS`.

    Returns
    -------
    module
    """
    return import_module(f".{PEERS[name]}", __name__)


def missing_line(package: str) -> str | None:
    """The one line saying that ``package`` is not installed, or None when it can be
    imported (found by :func:`importlib.util.find_spec`, not imported).

    Parameters
    ----------
    package : str
        The importable top-level name, which is also the pip package's here.

    Returns
    -------
    str or None
    """
    if installed(package):
        return None
    return f"{package}: not installed (pip install gwac[peers]); skipped"


def end_status(problem: Problem) -> str | None:
    """``invalid_start`` / ``invalid_goal`` when that end lies outside the world or strictly
    inside an enlarged obstacle, else None.

    Parameters
    ----------
    problem : Problem
        The prepared scene.

    Returns
    -------
    str or None
    """
    ok = node_usable(np.asarray([problem.start, problem.goal], dtype=float), problem.packed,
                     problem.world, problem.tol)   # as gwac's exact planner checks its ends
    return "invalid_start" if not ok[0] else "invalid_goal" if not ok[1] else None


def merged_obstacles(problem: Problem) -> list[shapely.Polygon]:
    """The enlarged obstacles with overlapping ones merged (a shapely union), as polygons
    that may have holes; in a stable order (by their lowest-left vertex).

    Parameters
    ----------
    problem : Problem
        The prepared scene (its ``polygons``: gwac's enlarged obstacles).

    Returns
    -------
    list of shapely.Polygon
    """
    polys = [shapely.Polygon(p) for p in problem.polygons if len(p) >= 3]
    if not polys:
        return []
    merged = shapely.union_all([p if p.is_valid else shapely.make_valid(p) for p in polys])
    parts = [g for g in getattr(merged, "geoms", [merged])
             if isinstance(g, shapely.Polygon) and not g.is_empty and g.area > 0.0]
    return sorted(parts, key=lambda g: tuple(np.asarray(g.exterior.coords).min(axis=0)))


def path_length(path) -> float:
    """The length of a polyline.

    Parameters
    ----------
    path : array_like, shape (k, 2)
        The waypoints.

    Returns
    -------
    float
    """
    P = np.asarray(path, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(P, axis=0).T).sum()) if len(P) > 1 else 0.0


def path_problem(problem: Problem, path) -> str | None:
    """Why a peer's path is not a valid path of the scene (one line), or None when it is.

    A valid path starts at the start and ends at the goal (within the scene's tolerance
    :attr:`Problem.tol`), has finite waypoints inside the world (:func:`gwac.geometry.
    polygons.in_world`), and every segment enters no enlarged obstacle
    (:func:`gwac.geometry.segments_free`, the predicate of gwac's own planners: touching
    an obstacle's boundary or running along an edge is allowed, entering it is not).

    Parameters
    ----------
    problem : Problem
        The prepared scene.
    path : array_like, shape (k, 2)
        The peer's waypoints, start first.

    Returns
    -------
    str or None
    """
    from ...geometry.predicates import segments_free  # compiled: imported when used

    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 2:
        return f"the path is not a polyline of at least 2 points (shape {P.shape})"
    if not np.isfinite(P).all():
        return "the path has a non-finite coordinate"
    tol = problem.tol
    for what, want, got in (("start at the start", problem.start, P[0]),
                            ("end at the goal", problem.goal, P[-1])):
        if math.hypot(*(got - want)) > tol:
            return (f"the path does not {what} ({want[0]:g}, {want[1]:g}) but at "
                    f"({got[0]:g}, {got[1]:g})")
    out = ~in_world(P, problem.world, tol)
    if out.any():
        k = int(np.argmax(out))
        return f"waypoint {k} ({P[k, 0]:g}, {P[k, 1]:g}) is outside the world"
    free = segments_free(P[:-1], P[1:], problem.packed, tol)
    if not free.all():
        k = int(np.argmin(free))
        return f"segment {k} enters an enlarged obstacle"
    return None


def min_clearance(problem: Problem, path) -> float:
    """The smallest distance from the path to the raw (not enlarged) static obstacles
    (shapely; inf in a scene without static obstacles).

    Parameters
    ----------
    problem : Problem
        The prepared scene (its scenario's ``static_obstacles``).
    path : array_like, shape (k, 2)
        The waypoints.

    Returns
    -------
    float
    """
    raw = [shapely.Polygon(p) for p in problem.scenario.static_obstacles if len(p) >= 3]
    P = np.asarray(path, dtype=float).reshape(-1, 2)
    if not raw or len(P) == 0:
        return math.inf
    line = shapely.LineString(P) if len(P) > 1 else shapely.Point(P[0])
    return float(min(shapely.distance(line, raw)))
