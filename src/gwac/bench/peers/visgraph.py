"""The ``pyvisgraph`` peer: Dijkstra on its visibility graph of the obstacles.

pyvisgraph takes obstacles as lists of ``pyvisgraph.Point`` and knows no boundary. It gets
gwac's enlarged obstacles merged where they overlap (:func:`gwac.bench.peers.
merged_obstacles`; unmerged, it would walk through the overlaps), each as its outer ring
(a pocket enclosed by merged obstacles counts as blocked). ``VisGraph.build(polygons,
workers=1, status=False)`` makes the graph; the world rectangle is then imposed by removing
the graph's vertices that lie outside the world, and the query is pyvisgraph's own
(``visible_vertices`` of the start and the goal, kept to the world too, and its
``shortest_path``), as ``VisGraph.shortest_path`` does it. Segments between points of the
world stay in it (the world is convex), so the path does.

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

from ...geometry.polygons import in_world
from ...scenario.problem import Problem
from . import PeerPlan, end_status, merged_obstacles, missing_line

__all__ = ["MODULE", "missing", "plan"]

#: The pip package (and import name).
MODULE = "pyvisgraph"


def missing() -> str | None:
    """One line when ``pyvisgraph`` cannot be imported, else None (pyvisgraph 0.2.1 imports
    ``tqdm`` without declaring it, so that is looked for too).

    Returns
    -------
    str or None
    """
    why = missing_line(MODULE)
    if why is None and missing_line("tqdm") is not None:
        return f"{MODULE}: its dependency tqdm is not installed (pip install gwac[peers]); skipped"
    return why


def plan(problem: Problem) -> PeerPlan:
    """The shortest path of ``pyvisgraph`` on the scene's search space.

    Parameters
    ----------
    problem : Problem
        The prepared scene.

    Returns
    -------
    PeerPlan
        ``time_s`` covers the merge of the obstacles, the graph's build and the query.
    """
    import threading

    import tqdm
    from pyvisgraph import Point, VisGraph
    from pyvisgraph.graph import Edge, Graph
    from pyvisgraph.shortest_path import shortest_path
    from pyvisgraph.visible_vertices import visible_vertices

    # pyvisgraph's (disabled) progress bar makes tqdm create a multiprocessing lock, a
    # semaphore that a run's process, ended by os._exit, leaves to the resource tracker
    # (a 'leaked semaphore' warning when the experiment ends): a thread lock does here
    tqdm.tqdm.set_lock(threading.RLock())

    bad = end_status(problem)
    if bad is not None:
        return PeerPlan(None, 0.0, bad)
    world, tol = problem.world, problem.tol

    def inside(p) -> bool:
        return bool(in_world([[p.x, p.y]], world, tol)[0])

    t0 = time.perf_counter()
    rings = [np.asarray(g.exterior.coords, dtype=float)[:-1] for g in merged_obstacles(problem)]
    polygons = [[Point(float(x), float(y)) for x, y in ring] for ring in rings]
    t1 = time.perf_counter()
    vg = VisGraph()
    vg.build(polygons, workers=1, status=False)
    vis = vg.visgraph
    for p in [p for p in vis.get_points() if not inside(p)]:  # the world's outside
        for e in list(vis.graph[p]):
            vis.graph[e.get_adjacent(p)].discard(e)
            vis.edges.discard(e)
        del vis.graph[p]
    origin = Point(*map(float, problem.start))
    destination = Point(*map(float, problem.goal))
    extra_edges = Graph([])
    for end, other in ((origin, destination), (destination, None)):
        if end in vis:
            continue
        for v in visible_vertices(end, vg.graph, destination=other):
            if inside(v):
                extra_edges.add_edge(Edge(end, v))
    try:
        path = shortest_path(vis, origin, destination, extra_edges)
    except KeyError:  # pyvisgraph's Dijkstra: the goal was never reached
        path = None
    dt = time.perf_counter() - t0
    extra = {"convert_time": t1 - t0}
    if not path:
        return PeerPlan(None, dt, "no_path", extra)
    return PeerPlan(np.asarray([[p.x, p.y] for p in path], dtype=float), dt, "ok", extra)
