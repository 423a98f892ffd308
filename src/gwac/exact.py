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
3. **A* with lazy collision tests.** A* with the Euclidean distance to the goal (a
   consistent heuristic, so the answer is Dijkstra's) generates a settled node's segments on
   the fly and tests one for collisions only when it would improve the other end's tentative
   distance and could still beat the goal's. Rounds with a growing bound on the length
   (the last one unbounded) keep A* inside the ellipse of nodes whose distances from start
   and to goal sum below the bound; a path found below its round's bound is optimal. Most
   of the N^2 / 2 segments are never looked at, and few of those looked at are tested.

Collision tests use the grid kernels of :mod:`gwac.geometry` (walking the cells from one
end, stopping at the first obstacle entered) with the tolerance conventions of
:func:`gwac.geometry.tolerance`: touching is free, entering an interior is not.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .geometry import (
    Grid,
    _bbox_overlap,
    _enters_fast,
    _maxv,
    _use_grid,
    _walk_count,
    pack_polygons,
    tolerance,
)
from .visibility import node_usable

__all__ = ["ExactPath", "exact_plan", "exact_plan_stats"]

#: Bound of the first round above the start-goal distance, as a fraction of it.
FIRST_SLACK = 0.01
#: Growth of that slack after a round that found no path within its bound.
SLACK_GROWTH = 4.0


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


@njit(cache=True, inline="always")
def _tangent(ux, uy, dx, dy, L, nb, i, tol):
    """Segment from node i = (ux, uy) in direction (dx, dy), length L: False only when its
    two polygon neighbours lie strictly (beyond tol) on opposite sides of the line."""
    ca = dx * (nb[i, 1] - uy) - dy * (nb[i, 0] - ux)
    cb = dx * (nb[i, 3] - uy) - dy * (nb[i, 2] - ux)
    t = tol * L
    return not ((ca > t and cb < -t) or (ca < -t and cb > t))


@njit(cache=True)
def _astar(X, Y, ISV, NB, s, g, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
           use_grid, bound):
    """A* from s to g over the tangent segments between the m nodes (X, Y).

    The neighbours of a settled node are generated on the fly: every unsettled node, kept
    when the segment is tangent at both ends, would improve its tentative distance and
    could still beat the goal's and ``bound``; only then is the segment tested for
    collisions (once: a pair is looked at only from the first of its two nodes to be
    settled). The Euclidean heuristic is consistent, so the first time g is settled its
    distance is optimal; paths not shorter than ``bound`` are not looked for (the goal's
    distance is then inf). Returns (dist to g, pred, tests).
    """
    m = X.shape[0]
    h = np.empty(m)
    for i in range(m):
        h[i] = np.hypot(X[i] - X[g], Y[i] - Y[g])
    dist = np.full(m, np.inf)
    pred = np.full(m, -1, dtype=np.int64)
    done = np.zeros(m, dtype=np.bool_)
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    cap = 1024
    hk = np.empty(cap)
    hv = np.empty(cap, dtype=np.int64)
    size = 1
    hk[0] = h[s]
    hv[0] = s
    dist[s] = 0.0
    tests = 0
    while size > 0:
        v = hv[0]
        size -= 1
        if size > 0:  # move the last entry to the root and sift it down
            lk, lv = hk[size], hv[size]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= size:
                    break
                if c + 1 < size and hk[c + 1] < hk[c]:
                    c += 1
                if hk[c] >= lk:
                    break
                hk[i], hv[i] = hk[c], hv[c]
                i = c
            hk[i], hv[i] = lk, lv
        if done[v]:
            continue
        done[v] = True
        if v == g:
            break
        dv = dist[v]
        vx, vy = X[v], Y[v]
        for x in range(m):
            if done[x]:
                continue
            dx = X[x] - vx
            dy = Y[x] - vy
            L = np.sqrt(dx * dx + dy * dy)
            nd = dv + max(L, 1e-300)
            if nd >= dist[x] or nd + h[x] >= min(dist[g], bound):
                continue
            if L > tol:
                if ISV[v] and not _tangent(vx, vy, dx, dy, L, NB, v, tol):
                    continue
                if ISV[x] and not _tangent(X[x], Y[x], -dx, -dy, L, NB, x, tol):
                    continue
            tests += 1
            if use_grid:
                blocked = _walk_count(vx, vy, X[x], Y[x], V, off, bb, tol, gx0, gy0, gh, gnx,
                                      gny, gstart, gitems, stamp, tests, ts, True) > 0
            else:
                blocked = False
                for k in range(K):
                    if _bbox_overlap(vx, vy, X[x], Y[x], bb, k, tol):
                        if _enters_fast(vx, vy, X[x], Y[x], V, off[k], off[k + 1], tol, ts):
                            blocked = True
                            break
            if blocked:
                continue
            dist[x] = nd
            pred[x] = v
            if size == cap:
                cap *= 2
                hk2 = np.empty(cap)
                hv2 = np.empty(cap, dtype=np.int64)
                hk2[:size] = hk[:size]
                hv2[:size] = hv[:size]
                hk, hv = hk2, hv2
            f = nd + h[x]
            i = size  # push and sift up
            size += 1
            while i > 0:
                p = (i - 1) // 2
                if hk[p] <= f:
                    break
                hk[i], hv[i] = hk[p], hv[p]
                i = p
            hk[i], hv[i] = f, x
    return dist[g], pred, tests


@njit(cache=True)
def _neighbours(V, off, tol):
    """Previous and next vertex of every vertex, and whether it is convex (not reflex
    beyond ``tol``), for either orientation of each polygon."""
    M = V.shape[0]
    nb = np.empty((M, 4))
    convex = np.ones(M, dtype=np.bool_)
    for k in range(off.shape[0] - 1):
        s, e = off[k], off[k + 1]
        area2 = 0.0
        for i in range(s, e):
            j = i + 1 if i + 1 < e else s
            area2 += V[i, 0] * V[j, 1] - V[j, 0] * V[i, 1]
        orient = 1.0 if area2 >= 0.0 else -1.0
        for i in range(s, e):
            p = i - 1 if i > s else e - 1
            q = i + 1 if i + 1 < e else s
            nb[i, 0], nb[i, 1] = V[p, 0], V[p, 1]
            nb[i, 2], nb[i, 3] = V[q, 0], V[q, 1]
            e1x, e1y = V[i, 0] - V[p, 0], V[i, 1] - V[p, 1]
            e2x, e2y = V[q, 0] - V[i, 0], V[q, 1] - V[i, 1]
            l1 = np.sqrt(e1x * e1x + e1y * e1y)
            if l1 > 0.0:
                convex[i] = orient * (e1x * e2y - e1y * e2x) / l1 >= -tol
    return nb, convex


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
    (usable convex vertices plus start and goal), ``rounds`` (bounded A* runs) and ``tested``
    (segments tested for collisions, summed over rounds)."""
    nodes, packed, tol, nb, isvert, kept = _prepare(polygons, start, goal, world)
    n = len(nodes)
    s, g = n - 2, n - 1
    stats = {"nodes": n, "kept": int(kept.sum()), "rounds": 0, "tested": 0}
    if not (kept[s] and kept[g]):
        return ExactPath((float("inf"), [])), stats
    idx = np.flatnonzero(kept)
    use_grid = _use_grid(packed)
    gr = packed.grid if use_grid else Grid(0.0, 0.0, 1.0, 1, 1, np.zeros(2, np.int64),
                                           np.zeros(0, np.int64))
    args = (np.ascontiguousarray(nodes[idx, 0]), np.ascontiguousarray(nodes[idx, 1]),
            isvert[idx], np.ascontiguousarray(nb[idx]), len(idx) - 2, len(idx) - 1,
            packed.V, packed.off, packed.bbox, float(tol), *gr.args(), use_grid)
    # Rounds with a growing bound on the length: a bounded A* settles only the nodes of the
    # ellipse "distance from start + distance to goal < bound", and a path it finds is
    # optimal. The last round is unbounded.
    D = float(np.hypot(*(nodes[g] - nodes[s])))
    lo, hi = nodes[idx].min(axis=0), nodes[idx].max(axis=0)
    cap = 3.0 * float(np.hypot(*(hi - lo))) + 10.0 * tol  # longer than any useful path
    slack = max(FIRST_SLACK * D, 10.0 * tol)
    while True:
        bound = D + slack if D + slack < cap else np.inf
        L, pred, tests = _astar(*args, float(bound))
        stats["rounds"] += 1
        stats["tested"] += int(tests)
        if np.isfinite(L) or not np.isfinite(bound):
            break
        slack *= SLACK_GROWTH
    if not np.isfinite(L):
        return ExactPath((float("inf"), [])), stats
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
