"""Compiled kernels of :mod:`gwac.planning.queries`: the graph of free tangent segments
between the usable convex vertices, the segments of a start or goal to them, and A* on
that graph.

The tests are the exact planner's (:mod:`gwac.planning.exact`): a segment is a candidate
when it is tangent at each vertex end (``_tangent``) or shorter than the tolerance, and it
is free when it enters no enlarged polygon (``_seg_hits``: the polygons that last blocked
segments at a vertex are tried first, then the grid walk).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..geometry._kernels import _maxv
from .exact import _cached_block, _pop, _seg_hits, _sift_up, _tangent


@njit(cache=True)
def _grow(a, n):
    b = np.empty(2 * a.shape[0], dtype=a.dtype)
    b[:n] = a[:n]
    return b


@njit(cache=True)
def _segment_graph(X, Y, NB, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                   use_grid, ncache):
    """Every free tangent segment between the vertices (X, Y) with neighbours NB:
    (I, J, W) with I < J and W the length (at least 1e-300). Each pair is tested once,
    from I to J; the blockers of both ends are tried first."""
    m = X.shape[0]
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    blk = np.full((max(m, 1), ncache), -1, dtype=np.int64)
    cap = 4 * m + 16
    I = np.empty(cap, dtype=np.int64)
    J = np.empty(cap, dtype=np.int64)
    W = np.empty(cap)
    n = 0
    sid = 0
    for i in range(m - 1):
        ux, uy = X[i], Y[i]
        for j in range(i + 1, m):
            vx, vy = X[j], Y[j]
            dx = vx - ux
            dy = vy - uy
            L = np.sqrt(dx * dx + dy * dy)
            if L > tol:
                if not _tangent(ux, uy, dx, dy, L, NB, i, tol):
                    continue
                if not _tangent(vx, vy, -dx, -dy, L, NB, j, tol):
                    continue
            if _cached_block(ux, uy, vx, vy, j, blk, V, off, bb, tol, ts):
                continue
            sid += 1
            if _seg_hits(ux, uy, vx, vy, i, blk, V, off, bb, tol, gx0, gy0, gh, gnx, gny,
                         gstart, gitems, use_grid, stamp, sid, ts):
                continue
            if n == cap:
                I, J, W = _grow(I, n), _grow(J, n), _grow(W, n)
                cap *= 2
            I[n] = i
            J[n] = j
            W[n] = max(L, 1e-300)
            n += 1
    return I[:n].copy(), J[:n].copy(), W[:n].copy()


@njit(cache=True)
def _point_edges(px, py, X, Y, NB, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
                 gitems, use_grid, ncache):
    """The free segments from the point (px, py) to the vertices (X, Y) that are tangent
    at the vertex (or shorter than tol), tested from the point: (J, W), W >= 1e-300."""
    m = X.shape[0]
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    blk = np.full((1, ncache), -1, dtype=np.int64)
    J = np.empty(m, dtype=np.int64)
    W = np.empty(m)
    n = 0
    for j in range(m):
        vx, vy = X[j], Y[j]
        dx = vx - px
        dy = vy - py
        L = np.sqrt(dx * dx + dy * dy)
        if L > tol and not _tangent(vx, vy, -dx, -dy, L, NB, j, tol):
            continue
        if _seg_hits(px, py, vx, vy, 0, blk, V, off, bb, tol, gx0, gy0, gh, gnx, gny,
                     gstart, gitems, use_grid, stamp, j, ts):
            continue
        J[n] = j
        W[n] = max(L, 1e-300)
        n += 1
    return J[:n].copy(), W[:n].copy()


@njit(cache=True)
def _graph_astar(indptr, indices, weights, X, Y, sj, sw, gw, direct):
    """A* on the graph of the m vertices (CSR ``indptr, indices, weights``) plus the
    start s = m (edges to ``sj`` of lengths ``sw``) and the goal g = m + 1 (``gw[k]``: the
    length from vertex k to the goal, inf for none; ``direct``: from s to g, inf for
    none). ``X, Y`` hold the m + 2 coordinates. The Euclidean heuristic is consistent
    (every edge weighs its length), so g's distance is optimal when it is first settled.
    Returns (distance to g, inf when unreachable; predecessors)."""
    m = indptr.shape[0] - 1
    s = m
    g = m + 1
    n = m + 2
    gx, gy = X[g], Y[g]
    tent = np.full(n, np.inf)
    key = np.full(n, np.inf)
    par = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    heap = np.empty(n, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)
    tent[s] = 0.0
    key[s] = np.hypot(X[s] - gx, Y[s] - gy)
    heap[0] = s
    pos[s] = 0
    size = 1
    while size > 0:
        x = _pop(heap, pos, key, size)
        size -= 1
        done[x] = True
        if x == g:
            break
        dv = tent[x]
        if x == s:
            lo, hi = 0, sj.shape[0]
        else:
            lo, hi = indptr[x], indptr[x + 1]
        for a in range(lo, hi + 1):
            if a < hi:
                y = sj[a] if x == s else indices[a]
                w = sw[a] if x == s else weights[a]
            else:  # the goal last
                y = g
                w = direct if x == s else gw[x]
                if not np.isfinite(w):
                    continue
            if done[y]:
                continue
            c = dv + w
            if c >= tent[y]:
                continue
            tent[y] = c
            par[y] = x
            key[y] = c + np.hypot(X[y] - gx, Y[y] - gy)
            if pos[y] < 0:
                heap[size] = y
                size += 1
                _sift_up(heap, pos, key, size - 1)
            else:
                _sift_up(heap, pos, key, pos[y])
    return tent[g], par
