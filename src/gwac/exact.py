"""The exact shortest path among enlarged polygons, without the full N x N matrices.

The answer is the one Dijkstra gives on the paper's full matrix A (same length, a valid
path), found with much less work by three exact reductions:

1. **Usable, convex vertices only.** A vertex inside another enlarged obstacle or outside the
   world is not a waypoint, and a shortest path bends only at convex corners of the obstacles
   (where it bends at a point, some polygon has a convex vertex there whose wedge lies inside
   the bend), so reflex (concave) vertices are dropped. Start and goal are always kept.
2. **Tangent segments only.** At a bend vertex both neighbouring polygon vertices lie on one
   side of each of the two path segments, so a segment is kept only when it is tangent at
   both ends (neighbours on one side of its line, within the tolerance, or along an edge).
3. **Ellipse bound.** A path of length at most ``bound`` only uses segments ``uv`` with
   ``|su| + |uv| + |vg| <= bound`` (either direction). Rounds run Dijkstra on the segments
   within a growing bound; a path no longer than the bound of its round is optimal, and a
   path found above it sets the bound of the next (and last) round.

Only the surviving segments are tested for collisions, with the grid kernels of
:mod:`gwac.geometry` (walking the cells from one end, stopping at the first obstacle
entered), and Dijkstra runs on the sparse edge list (``scipy.sparse.csgraph``). The
tolerance conventions are those of :func:`gwac.geometry.tolerance`: touching is free,
entering an interior is not.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .geometry import (
    PARALLEL_MIN_WORK,
    Grid,
    _enters_fast,
    _maxv,
    _nchunks,
    _use_grid,
    _walk_count,
    pack_polygons,
    tolerance,
)
from .visibility import node_usable

__all__ = ["ExactPath", "exact_plan", "exact_plan_stats"]

#: Slack of the first round, as a fraction of the start-goal distance.
FIRST_SLACK = 0.06
#: Growth of the slack after a round that found no path.
SLACK_GROWTH = 3.0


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
def _side_ok(ux, uy, wx, wy, ax, ay, bx, by, tol):
    """False only when a and b lie strictly on opposite sides of the line u-w."""
    dx = wx - ux
    dy = wy - uy
    L = np.sqrt(dx * dx + dy * dy)
    if L <= tol:
        return True
    oa = (dx * (ay - uy) - dy * (ax - ux)) / L
    ob = (dx * (by - uy) - dy * (bx - ux)) / L
    return not ((oa > tol and ob < -tol) or (oa < -tol and ob > tol))


@njit(cache=True)
def _row(a, idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0, gh, gnx, gny,
         gstart, gitems, use_grid, stamp, ts, out_v, out_ok, pos):
    """Candidates (idx[a], idx[b]), b > a: within the bound and tangent at both ends.

    ``X, Y, DS, DG, ISV, NB`` are gathered in ``idx`` order. With ``pos < 0`` only count
    the candidates; else write them from ``pos`` on, with their freedom.
    """
    ux, uy = X[a], Y[a]
    dsu, dgu = DS[a], DG[a]
    K = off.shape[0] - 1
    cnt = 0
    for b in range(a + 1, X.shape[0]):
        r = bound - min(dsu + DG[b], DS[b] + dgu)
        if r < 0.0:
            continue
        vx, vy = X[b], Y[b]
        dx = vx - ux
        dy = vy - uy
        if dx * dx + dy * dy > r * r:
            continue
        if ISV[a] and not _side_ok(ux, uy, vx, vy, NB[a, 0], NB[a, 1], NB[a, 2], NB[a, 3],
                                   tol):
            continue
        if ISV[b] and not _side_ok(vx, vy, ux, uy, NB[b, 0], NB[b, 1], NB[b, 2], NB[b, 3],
                                   tol):
            continue
        if pos >= 0:
            out_v[pos + cnt] = idx[b]
            if use_grid:
                c = _walk_count(ux, uy, vx, vy, V, off, bb, tol, gx0, gy0, gh, gnx, gny,
                                gstart, gitems, stamp, idx[a] * n + idx[b], ts, True)
            else:
                c = 0
                for k in range(K):
                    if not (max(ux, vx) < bb[k, 0] - tol or min(ux, vx) > bb[k, 2] + tol
                            or max(uy, vy) < bb[k, 1] - tol or min(uy, vy) > bb[k, 3] + tol):
                        if _enters_fast(ux, uy, vx, vy, V, off[k], off[k + 1], tol, ts):
                            c = 1
                            break
            out_ok[pos + cnt] = c == 0
        cnt += 1
    return cnt


@njit(cache=True)
def _rows_chunk(c0, step, idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0,
                gh, gnx, gny, gstart, gitems, use_grid, counts, starts, out_v, out_ok, fill):
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    for a in range(c0, idx.shape[0], step):
        pos = starts[a] if fill else -1
        c = _row(a, idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0, gh,
                 gnx, gny, gstart, gitems, use_grid, stamp, ts, out_v, out_ok, pos)
        if not fill:
            counts[a] = c


@njit(cache=True)
def _rows_ser(idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0, gh, gnx,
              gny, gstart, gitems, use_grid, counts, starts, out_v, out_ok, fill):
    _rows_chunk(0, 1, idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0, gh,
                gnx, gny, gstart, gitems, use_grid, counts, starts, out_v, out_ok, fill)


@njit(cache=True, parallel=True)
def _rows_par(idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0, gy0, gh, gnx,
              gny, gstart, gitems, use_grid, counts, starts, out_v, out_ok, fill, nchunks):
    for c in prange(nchunks):
        _rows_chunk(c, nchunks, idx, X, Y, DS, DG, ISV, NB, bound, tol, n, V, off, bb, gx0,
                    gy0, gh, gnx, gny, gstart, gitems, use_grid, counts, starts, out_v,
                    out_ok, fill)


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


def _candidates(idx, nodes, isvert, nb, ds, dg, bound, tol, packed):
    use_grid = _use_grid(packed)
    g = packed.grid if use_grid else Grid(0.0, 0.0, 1.0, 1, 1, np.zeros(2, np.int64),
                                          np.zeros(0, np.int64))
    m = len(idx)
    counts = np.zeros(m, dtype=np.int64)
    starts = np.zeros(m, dtype=np.int64)
    dummy_v = np.zeros(0, dtype=np.int64)
    dummy_ok = np.zeros(0, dtype=np.bool_)
    X = np.ascontiguousarray(nodes[idx, 0])
    Y = np.ascontiguousarray(nodes[idx, 1])
    common = (idx, X, Y, ds[idx], dg[idx], isvert[idx], np.ascontiguousarray(nb[idx]),
              float(bound), float(tol), len(nodes), packed.V, packed.off, packed.bbox,
              *g.args(), use_grid)
    parallel = m * m // 2 >= PARALLEL_MIN_WORK
    nch = _nchunks()
    if parallel:
        _rows_par(*common, counts, starts, dummy_v, dummy_ok, False, nch)
    else:
        _rows_ser(*common, counts, starts, dummy_v, dummy_ok, False)
    starts[1:] = np.cumsum(counts)[:-1]
    total = int(counts.sum())
    out_v = np.zeros(total, dtype=np.int64)
    out_ok = np.zeros(total, dtype=np.bool_)
    if parallel:
        _rows_par(*common, counts, starts, out_v, out_ok, True, nch)
    else:
        _rows_ser(*common, counts, starts, out_v, out_ok, True)
    out_u = np.repeat(idx, counts)
    return out_u[out_ok], out_v[out_ok], total


def exact_plan_stats(polygons, start, goal, world) -> tuple[ExactPath, dict]:
    """:func:`exact_plan` plus counts of the work done (rounds, candidate segments tested,
    free segments, kept nodes), for benchmarks."""
    nodes, packed, tol, nb, isvert, kept = _prepare(polygons, start, goal, world)
    n = len(nodes)
    s, g = n - 2, n - 1
    stats = {"nodes": n, "kept": int(kept.sum()), "rounds": 0, "tested": 0, "free": 0}
    if not (kept[s] and kept[g]):
        return ExactPath((float("inf"), [])), stats
    ds = np.hypot(*(nodes - nodes[s]).T)
    dg = np.hypot(*(nodes - nodes[g]).T)
    D = float(ds[g])
    lo, hi = nodes[kept].min(axis=0), nodes[kept].max(axis=0)
    cap = 3.0 * float(np.hypot(*(hi - lo))) + 3.0 * tol  # every pair fits below this bound
    slack = max(FIRST_SLACK * D, 10.0 * tol)
    bound = D + slack
    while True:
        stats["rounds"] += 1
        complete = bound >= cap
        eps = 1e-12 * max(bound, 1.0)
        idx = np.flatnonzero(kept & (ds + dg <= bound + eps)).astype(np.int64)
        eu, ev, tested = _candidates(idx, nodes, isvert, nb, ds, dg, bound + eps, tol, packed)
        stats["tested"] += tested
        stats["free"] = len(eu)
        w = np.hypot(*(nodes[eu] - nodes[ev]).T)
        w = np.maximum(w, 1e-300)  # coincident nodes stay joined
        G = csr_matrix((w, (eu, ev)), shape=(n, n))
        dist, pred = dijkstra(G, directed=False, indices=s, return_predecessors=True,
                              limit=np.inf)
        L = float(dist[g])
        if np.isfinite(L) and L <= bound + eps:
            break
        if complete:
            break
        if np.isfinite(L):
            bound = min(L, cap)
        else:
            slack *= SLACK_GROWTH
            bound = min(D + slack, cap)
    if not np.isfinite(L):
        return ExactPath((float("inf"), [])), stats
    path = [g]
    while path[-1] != s:
        path.append(int(pred[path[-1]]))
    path = path[::-1]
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
