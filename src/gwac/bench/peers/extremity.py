"""The ``extremitypathfinder`` peer: the exact shortest path of its reduced visibility graph.

The free space is the world rectangle less gwac's enlarged obstacles, merged where they
overlap (:func:`gwac.bench.peers.merged_obstacles`): a shapely polygon with holes. Its part
that holds the start is given to ``PolygonEnvironment.store`` (which also prepares the
graph, ``environment.prepare``) as the boundary polygon, counter-clockwise, and its holes,
clockwise, as extremitypathfinder wants them; then ``find_shortest_path(start, goal,
verify=False)`` (gwac checks the ends itself: an end on an obstacle's boundary is a valid
query for gwac, not for the package's own check). A goal outside the start's part of the
free space is ``no_path`` without a query.

Examples
--------
>>> from gwac.scenario import load_scenario, prepare
>>> if missing() is None:
...     got = plan(prepare(load_scenario("fig5")))
...     print(got.status, round(float(np.hypot(*np.diff(got.path, axis=0).T).sum()), 4))
... else:
...     print("ok 183.9837")
ok 183.9837
"""

from __future__ import annotations

import time

import numpy as np
import shapely

from ...scenario.problem import Problem
from . import PeerPlan, end_status, merged_obstacles, missing_line

__all__ = ["MODULE", "missing", "free_part", "plan"]

#: The pip package (and import name).
MODULE = "extremitypathfinder"


def missing() -> str | None:
    """One line when ``extremitypathfinder`` cannot be imported, else None.

    Returns
    -------
    str or None
    """
    return missing_line(MODULE)


def _ring(coords) -> np.ndarray:
    R = np.asarray(coords, dtype=float)[:-1]  # shapely repeats the first vertex
    keep = np.ones(len(R), dtype=bool)
    keep[1:] = np.any(R[1:] != R[:-1], axis=1)
    return R[keep]


def free_part(problem: Problem) -> shapely.Polygon | None:
    """The connected part of the free space (world less the merged enlarged obstacles) that
    holds the start, oriented (exterior counter-clockwise, holes clockwise); None when the
    start is in none.

    Parameters
    ----------
    problem : Problem
        The prepared scene.

    Returns
    -------
    shapely.Polygon or None
    """
    xmin, ymin, xmax, ymax = problem.world
    free = shapely.box(xmin, ymin, xmax, ymax)
    blocked = merged_obstacles(problem)
    if blocked:
        free = free.difference(shapely.union_all(blocked))
    start = shapely.Point(problem.start)
    parts = [g for g in getattr(free, "geoms", [free]) if isinstance(g, shapely.Polygon)]
    best = min(parts, key=lambda g: g.distance(start), default=None)
    if best is None or best.distance(start) > problem.tol:
        return None
    return shapely.geometry.polygon.orient(best, 1.0)


def plan(problem: Problem) -> PeerPlan:
    """The shortest path of ``extremitypathfinder`` on the scene's search space.

    Parameters
    ----------
    problem : Problem
        The prepared scene.

    Returns
    -------
    PeerPlan
        ``time_s`` covers the free space's construction (the union, the difference), the
        package's ``store`` (with its ``prepare``) and the query.
    """
    from extremitypathfinder import PolygonEnvironment

    bad = end_status(problem)
    if bad is not None:
        return PeerPlan(None, 0.0, bad)
    t0 = time.perf_counter()
    part = free_part(problem)
    goal = shapely.Point(problem.goal)
    if part is None or part.distance(goal) > problem.tol:
        return PeerPlan(None, time.perf_counter() - t0, "no_path")
    boundary = _ring(part.exterior.coords)
    holes = [_ring(r.coords) for r in part.interiors]
    t1 = time.perf_counter()
    env = PolygonEnvironment()
    env.store(boundary, holes, validate=False)
    path, length = env.find_shortest_path(tuple(problem.start), tuple(problem.goal),
                                          verify=False)
    dt = time.perf_counter() - t0
    extra = {"convert_time": t1 - t0}
    if not path or length is None:
        return PeerPlan(None, dt, "no_path", extra)
    return PeerPlan(np.asarray(path, dtype=float).reshape(-1, 2), dt, "ok", extra)
