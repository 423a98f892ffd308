"""The exact shortest path among enlarged polygons, without the full N x N matrices.

The answer is the one Dijkstra gives on the paper's full matrix A (same length, a valid
path in the same node numbering), found with much less work by exact reductions:

1. **Usable, convex vertices only.** A vertex inside another enlarged obstacle or outside the
   world is not a waypoint, and a shortest path bends only at convex corners of the obstacles
   (where it bends at a point, some polygon has a convex vertex there whose wedge lies inside
   the bend), so reflex (concave) vertices are dropped. Start and goal are always kept.
2. **Tangent segments only.** At a bend vertex both neighbouring polygon vertices lie on one
   side of each of the two path segments, so a segment is used only when it is tangent at
   both ends (neighbours on one side of its line, within the tolerance, or along an edge).
3. **Lazy A*.** A* with the Euclidean distance to the goal (a consistent heuristic, so
   the answer is Dijkstra's) generates a settled node's tangent segments on the fly, as
   untested tentative parents; a segment is tested for collisions only when its far end
   comes out of the queue. A node whose segment is blocked tests its other settled parents
   cheapest first (only those it has not looked at yet, and only while cheaper than its
   best verified one), so every pair is tested at most once. Nodes whose distance plus
   heuristic exceeds the optimum are never settled, and usually only a few segments per
   settled node are tested, instead of all N^2 / 2.
4. **Closed pockets.** Short searches from the goal and from the start (at most
   :data:`ENCLOSED_CHECK` settled nodes) first detect an end walled into a small pocket,
   which would otherwise settle every node reachable from the other end.

The numba kernels (``_astar`` and helpers) live in :mod:`gwac.geometry`, next to the
segment kernels they call, so that numba's on-disk cache (invalidated per source file) is
refreshed whenever those change. Collision tests use the grid kernels (walking the cells
from one end, stopping at the first obstacle entered) with the tolerance conventions of
:func:`gwac.geometry.tolerance`: touching is free, entering an interior is not.
"""

from __future__ import annotations

import numpy as np

from .geometry import (
    Grid,
    _astar,
    _neighbours,
    _use_grid,
    pack_polygons,
    tolerance,
)
from .visibility import node_usable

__all__ = ["ExactPath", "exact_plan", "exact_plan_stats"]

#: Above this many kept nodes, short searches from the goal and from the start (settling at
#: most this many nodes) first look for a small closed pocket around either.
ENCLOSED_CHECK = 64
#: How many recent blocking obstacles each node remembers (tried before a grid walk).
BLOCKER_CACHE = 4


def _no_path() -> ExactPath:
    return ExactPath((float("inf"), []))


class ExactPath(tuple):
    """``(length, nodes)``: the optimum (``inf`` when unreachable) and its 0-based nodes in
    the paper's numbering of the full node list (vertices, then start, then goal)."""

    __slots__ = ()

    @property
    def length(self) -> float:
        """Path length."""
        return self[0]

    @property
    def nodes(self) -> list[int]:
        """0-based node indices, start first (empty when unreachable)."""
        return self[1]


def _prepare(polygons, start, goal, world):
    """Nodes, packed polygons, neighbours, and the usable convex vertices (plus start, goal)."""
    polygons = [np.asarray(p, dtype=float) for p in polygons]
    tol = tolerance(world)
    packed = pack_polygons(polygons)
    nodes = np.ascontiguousarray(np.concatenate([packed.V, np.asarray([start, goal], float)]))
    n = len(nodes)
    usable = node_usable(nodes, packed, world, tol)
    nbv, convex = _neighbours(packed.V, packed.off, float(tol))
    nb = np.zeros((n, 4))
    nb[: n - 2] = nbv
    isvert = np.zeros(n, dtype=np.bool_)
    isvert[: n - 2] = True
    kept = usable.copy()
    kept[: n - 2] &= convex
    return nodes, packed, tol, nb, isvert, kept


def exact_plan_stats(polygons, start, goal, world) -> tuple[ExactPath, dict]:
    """:func:`exact_plan` plus counts of the work done, for benchmarks: ``nodes``, ``kept``
    (usable convex vertices plus start and goal) and ``tested`` (segments tested for
    collisions)."""
    nodes, packed, tol, nb, isvert, kept = _prepare(polygons, start, goal, world)
    n = len(nodes)
    s, g = n - 2, n - 1
    stats = {"nodes": n, "kept": int(kept.sum()), "tested": 0}
    if not (kept[s] and kept[g]):
        return _no_path(), stats
    idx = np.flatnonzero(kept)
    use_grid = _use_grid(packed)
    gr = packed.grid if use_grid else Grid.empty()
    args = (np.ascontiguousarray(nodes[idx, 0]), np.ascontiguousarray(nodes[idx, 1]),
            isvert[idx], np.ascontiguousarray(nb[idx]), len(idx) - 2, len(idx) - 1,
            packed.V, packed.off, packed.bbox, float(tol), *gr.args(), use_grid)
    m = len(idx)
    if m > ENCLOSED_CHECK:
        # a goal walled into a small pocket: found by a short search from it, instead of
        # settling every node reachable from the start (a start walled in is found as fast
        # by the search from the start itself)
        rev = args[:4] + (m - 1, m - 2) + args[6:]
        _, _, tests, exhausted = _astar(*rev, ENCLOSED_CHECK, BLOCKER_CACHE)
        stats["tested"] += int(tests)
        if exhausted:
            return _no_path(), stats
    L, pred, tests, _ = _astar(*args, m + 1, BLOCKER_CACHE)
    stats["tested"] += int(tests)
    if not np.isfinite(L):
        return _no_path(), stats
    path = [len(idx) - 1]
    while path[-1] != len(idx) - 2:
        path.append(int(pred[path[-1]]))
    path = [int(idx[i]) for i in path[::-1]]
    pts = nodes[path]
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    return ExactPath((length, path)), stats


def exact_plan(polygons, start, goal, world) -> ExactPath:
    """The exact shortest collision-free path from ``start`` to ``goal``.

    Parameters
    ----------
    polygons : list of array_like, shape (k, 2)
        The enlarged obstacles (as from :func:`gwac.geometry.enlarge_all`).
    start, goal : array_like, shape (2,)
    world : (xmin, ymin, xmax, ymax)

    Returns
    -------
    ExactPath
        ``(length, nodes)``: ``length`` is ``inf`` and ``nodes`` empty when the goal cannot
        be reached; ``nodes`` are 0-based in the paper's numbering (vertices obstacle by
        obstacle, then start ``N``, goal ``N + 1``).

    Examples
    --------
    >>> from gwac.geometry import enlarge_all
    >>> from gwac.scenario import load_scenario
    >>> scn = load_scenario("fig5")
    >>> length, nodes = exact_plan(enlarge_all(scn), scn.robot.start, scn.robot.goal,
    ...                            scn.world)
    >>> round(length, 4), [v + 1 for v in nodes]
    (183.9837, [9, 10])
    """
    return exact_plan_stats(polygons, start, goal, world)[0]
