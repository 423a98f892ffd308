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

Collision tests use the grid kernels of :mod:`gwac.geometry._kernels` (walking the cells
from one end, stopping at the first obstacle entered) with the tolerance conventions of
:func:`gwac.geometry.tolerance`: touching is free, entering an interior is not.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from .._jit import njit
from ..geometry._kernels import _bbox_overlap, _enters, _maxv, _walk
from ..geometry.packed import Packed
from ..geometry.polygons import tolerance
from ..geometry.predicates import Grid, _use_grid, pack_polygons
from ..scenario.models import Scenario
from ..scenario.problem import Problem, prepare
from .result import PlanResult, PlanStatus, result_from_nodes
from .search import shortest_path
from .visibility import VisibilityGraph, node_usable

__all__ = ["ExactPath", "exact_plan", "exact_plan_stats", "plan_exact", "plan_exact_scenario"]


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


class _Static(NamedTuple):
    """What the exact search needs that does not depend on start and goal (built once by
    :func:`_prepare_static`, shared by every query of :mod:`gwac.planning.queries`)."""

    packed: Packed
    world: tuple
    tol: float
    nbv: np.ndarray  # (M, 4): previous and next vertex of each vertex
    convex: np.ndarray  # (M,) bool: not reflex
    vusable: np.ndarray  # (M,) bool: in the world and not strictly inside an obstacle
    vidx: np.ndarray  # the usable convex vertices, increasing
    VX: np.ndarray  # their coordinates and neighbours
    VY: np.ndarray
    VNB: np.ndarray
    use_grid: bool
    grid_args: tuple


def _prepare_static(polygons, world, packed: Packed | None = None) -> _Static:
    """What the exact search needs that does not depend on start and goal: packed polygons,
    grid, neighbours, convexity and the usable convex vertices. ``packed`` (of the same
    polygons, e.g. a :class:`~gwac.scenario.Problem`'s) saves packing them again."""
    if packed is None:
        packed = pack_polygons([np.asarray(p, dtype=float) for p in polygons])
    tol = tolerance(world)
    vusable = node_usable(packed.V, packed, world, tol)
    nbv, convex = _neighbours(packed.V, packed.off, float(tol))
    vidx = np.flatnonzero(vusable & convex)
    use_grid = _use_grid(packed)
    gr = packed.grid if use_grid else Grid.empty()
    return _Static(packed, tuple(world), tol, nbv, convex, vusable, vidx,
                   np.ascontiguousarray(packed.V[vidx, 0]),
                   np.ascontiguousarray(packed.V[vidx, 1]),
                   np.ascontiguousarray(nbv[vidx]), use_grid, gr.args())


def _ends_usable(st: _Static, start, goal) -> np.ndarray:
    """(2,) bool: start and goal in the world and not strictly inside an obstacle."""
    return node_usable(np.asarray([start, goal], float), st.packed, st.world, st.tol)


def _search(st: _Static, start, goal, ends_ok=None, max_settle=None,
            ) -> tuple[ExactPath | None, dict]:
    """The body of :func:`exact_plan_stats` on a prepared static part. ``ends_ok`` is
    :func:`_ends_usable` of start and goal when the caller has it already. With
    ``max_settle`` the search gives up (and returns None for the path) after settling that
    many nodes without reaching the goal."""
    packed = st.packed
    n = len(packed.V) + 2
    ok = _ends_usable(st, start, goal) if ends_ok is None else ends_ok
    stats = {"nodes": n, "kept": len(st.vidx) + int(ok.sum()), "tested": 0}
    if not (ok[0] and ok[1]):
        return _no_path(), stats
    m = len(st.vidx) + 2
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    X = np.concatenate([st.VX, [start[0], goal[0]]])
    Y = np.concatenate([st.VY, [start[1], goal[1]]])
    isv = np.zeros(m, dtype=np.bool_)
    isv[: m - 2] = True
    nb = np.zeros((m, 4))
    nb[: m - 2] = st.VNB
    args = (X, Y, isv, nb, m - 2, m - 1,
            packed.V, packed.off, packed.bbox, float(st.tol), *st.grid_args, st.use_grid)
    if m > ENCLOSED_CHECK:
        # a goal walled into a small pocket: found by a short search from it, instead of
        # settling every node reachable from the start (a start walled in is found as fast
        # by the search from the start itself)
        rev = args[:4] + (m - 1, m - 2) + args[6:]
        _, _, tests, exhausted = _astar(*rev, ENCLOSED_CHECK, BLOCKER_CACHE)
        stats["tested"] += int(tests)
        if exhausted:
            return _no_path(), stats
    budget = m + 1 if max_settle is None else min(m + 1, int(max_settle))
    L, pred, tests, exhausted = _astar(*args, budget, BLOCKER_CACHE)
    stats["tested"] += int(tests)
    if not np.isfinite(L):
        if budget <= m and not exhausted:
            return None, stats  # gave up
        return _no_path(), stats
    path = [m - 1]
    while path[-1] != m - 2:
        path.append(int(pred[path[-1]]))
    path = path[::-1]
    pts = np.column_stack([X[path], Y[path]])
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    M = n - 2
    return ExactPath((length, [int(st.vidx[i]) if i < m - 2 else M + (i - (m - 2))
                                for i in path])), stats


def exact_plan_stats(polygons, start, goal, world) -> tuple[ExactPath, dict]:
    """:func:`exact_plan` plus counts of the work done, for benchmarks: ``nodes``, ``kept``
    (usable convex vertices plus start and goal) and ``tested`` (segments tested for
    collisions).

    Parameters
    ----------
    polygons : list of array_like, shape (k, 2)
        The enlarged obstacles (as from :func:`gwac.geometry.enlarge_all`).
    start, goal : array_like, shape (2,)
    world : (xmin, ymin, xmax, ymax)

    Returns
    -------
    path : ExactPath
        As :func:`exact_plan` returns it.
    stats : dict
        ``nodes`` (all vertices plus start and goal), ``kept`` and ``tested`` (including
        the tests of the closed-pocket search), as ints.
    """
    return _search(_prepare_static(polygons, world), start, goal)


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
    >>> from gwac.scenario import load_scenario
    >>> scn = load_scenario("fig5")
    >>> length, nodes = exact_plan(scn.enlarged_obstacles(), scn.robot.start, scn.robot.goal,
    ...                            scn.world)
    >>> round(length, 4), [v + 1 for v in nodes]
    (183.9837, [9, 10])
    """
    return exact_plan_stats(polygons, start, goal, world)[0]


def plan_exact(graph: VisibilityGraph) -> PlanResult:
    """The exact shortest collision-free path: Dijkstra over the visibility graph.

    Parameters
    ----------
    graph : VisibilityGraph
        The graph and its matrix A (e.g. from :func:`gwac.planning.build_visibility`).

    Returns
    -------
    PlanResult
        Method ``exact``, status ``ok`` or ``no_path`` (then no vertices, length ``inf``);
        ``compute_time_s`` is the search's alone (graph build excluded); its ``problem`` is
        the graph's.

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> from gwac.planning import build_visibility
    >>> r = plan_exact(build_visibility(load_scenario("fig5")))
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    t0 = time.perf_counter()
    length, nodes = shortest_path(graph.A, graph.start, graph.goal)
    dt = time.perf_counter() - t0
    status = PlanStatus.OK if nodes else PlanStatus.NO_PATH
    return result_from_nodes(graph.nodes, "exact", status, nodes, length, dt,
                             problem=graph.problem)


def plan_exact_scenario(scenario: Scenario | Problem) -> PlanResult:
    """The exact shortest path of a scenario without building the matrices A and B.

    Same answer as ``plan_exact(build_visibility(scenario))`` (same length, nodes in the same
    paper numbering), found by :func:`exact_plan` (pruned graph, lazy collision
    tests). ``compute_time_s`` covers everything after the obstacles' enlargement.

    Parameters
    ----------
    scenario : Scenario or Problem

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> r = plan_exact_scenario(load_scenario("fig5"))
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    problem = prepare(scenario)
    polygons = problem.polygons
    t0 = time.perf_counter()
    # the problem's packed arrays (and grid), not a second packing of its polygons
    st = _prepare_static(polygons, problem.world, packed=problem.packed)
    length, nodes = _search(st, problem.start, problem.goal)[0]
    dt = time.perf_counter() - t0
    coords = np.concatenate([*polygons, np.asarray([problem.start, problem.goal], float)])
    status = PlanStatus.OK if nodes else PlanStatus.NO_PATH
    return result_from_nodes(coords, "exact", status, nodes, length, dt, problem=problem)


# --------------------------------------------------------------------------------------
# Compiled kernels of the lazy A*


@njit(cache=True, inline="always")
def _tangent(ux, uy, dx, dy, L, nb, i, tol):
    """Segment from node i = (ux, uy) in direction (dx, dy), length L: False only when its
    two polygon neighbours lie strictly (beyond tol) on opposite sides of the line."""
    ca = dx * (nb[i, 1] - uy) - dy * (nb[i, 0] - ux)
    cb = dx * (nb[i, 3] - uy) - dy * (nb[i, 2] - ux)
    t = tol * L
    return not ((ca > t and cb < -t) or (ca < -t and cb > t))


@njit(cache=True, inline="always")
def _sift_up(heap, pos, key, i):
    x = heap[i]
    k = key[x]
    while i > 0:
        p = (i - 1) // 2
        y = heap[p]
        if key[y] <= k:
            break
        heap[i] = y
        pos[y] = i
        i = p
    heap[i] = x
    pos[x] = i


@njit(cache=True, inline="always")
def _pop(heap, pos, key, size):
    """Remove and return the heap's minimum (``size`` is the size before the pop)."""
    top = heap[0]
    pos[top] = -1
    size -= 1
    if size > 0:
        x = heap[size]
        k = key[x]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and key[heap[c + 1]] < key[heap[c]]:
                c += 1
            if key[heap[c]] >= k:
                break
            heap[i] = heap[c]
            pos[heap[i]] = i
            i = c
        heap[i] = x
        pos[x] = i
    return top


@njit(cache=True, inline="always")
def _cached_block(ux, uy, vx, vy, x, blk, V, off, bb, tol, ts):
    """True when segment uv enters one of the polygons that last blocked segments at x."""
    for j in range(blk.shape[1]):
        k = blk[x, j]
        if k < 0:
            return False
        if _bbox_overlap(ux, uy, vx, vy, bb, k, tol):
            if _enters(ux, uy, vx, vy, V, off[k], off[k + 1], tol, ts):
                return True
    return False


@njit(cache=True)
def _seg_hits(ux, uy, vx, vy, x, blk, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
              gitems, use_grid, stamp, sid, ts):
    """True when segment uv enters some polygon. The polygons that last blocked segments
    at node ``x`` (``blk[x]``) are tried first; a newly found blocker joins them."""
    nb = blk.shape[1]
    if _cached_block(ux, uy, vx, vy, x, blk, V, off, bb, tol, ts):
        return True
    if use_grid:
        k = _walk(ux, uy, vx, vy, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                  stamp, sid, ts, True)[1]
    else:
        k = -1
        for i in range(off.shape[0] - 1):
            if _bbox_overlap(ux, uy, vx, vy, bb, i, tol):
                if _enters(ux, uy, vx, vy, V, off[i], off[i + 1], tol, ts):
                    k = i
                    break
    if k < 0:
        return False
    for j in range(nb - 1, 0, -1):
        blk[x, j] = blk[x, j - 1]
    blk[x, 0] = k
    return True


@njit(cache=True)
def _astar(X, Y, ISV, NB, s, g, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
           use_grid, max_settle, ncache):
    """Lazy A* from s to g over the tangent segments between the m nodes (X, Y).

    When a node is settled, every unsettled node whose segment to it is tangent at both
    ends gets it as tentative parent if that shortens its tentative distance - untested.
    A segment is tested for collisions only when its far end is popped from the queue; if
    it is blocked, the node's other settled parents (only those settled since it last
    looked, cheaper than its best verified one) are tested cheapest first, the first free
    one is verified, and the node goes back into the queue. Each pair is thus tested at
    most once. With the consistent Euclidean heuristic the first time g is settled its
    distance is optimal. The search gives up after ``max_settle`` settled
    nodes. Returns (dist to g, pred, tests, exhausted): ``exhausted`` is True when the
    queue ran empty, i.e. every node reachable from s was settled and g is not among them.
    """
    m = X.shape[0]
    h = np.empty(m)
    for i in range(m):
        h[i] = np.hypot(X[i] - X[g], Y[i] - Y[g])
    tent = np.full(m, np.inf)
    key = np.full(m, np.inf)
    par = np.full(m, -1, dtype=np.int64)
    done = np.zeros(m, dtype=np.bool_)
    settled = np.empty(m, dtype=np.int64)
    nset = 0
    heap = np.empty(m, dtype=np.int64)
    pos = np.full(m, -1, dtype=np.int64)
    vbest = np.full(m, np.inf)  # cost through the best parent known to be free
    vpar = np.full(m, -1, dtype=np.int64)
    verified = np.zeros(m, dtype=np.bool_)  # par[x] is vpar[x]
    scan_upto = np.zeros(m, dtype=np.int64)  # settled[:scan_upto[x]] all looked at for x
    blk = np.full((m, ncache), -1, dtype=np.int64)  # recent blockers at each node
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    tests = 0
    tent[s] = 0.0
    key[s] = h[s]
    heap[0] = s
    pos[s] = 0
    size = 1
    while size > 0:
        x = _pop(heap, pos, key, size)
        size -= 1
        v = par[x]
        if v >= 0 and not verified[x]:
            tests += 1
            hit = _seg_hits(X[v], Y[v], X[x], Y[x], x, blk, V, off, bb, tol, gx0, gy0, gh,
                            gnx, gny, gstart, gitems, use_grid, stamp, tests, ts)
            if hit:
                # the best settled parent with a free segment: only the nodes settled since
                # x's last scan can beat its verified parent (if any); test them cheapest first
                lo = scan_upto[x]
                cost = np.empty(nset - lo)
                cand = np.empty(nset - lo, dtype=np.int64)
                nc = 0
                xx, xy = X[x], Y[x]
                for a in range(lo, nset):
                    u = settled[a]
                    if u == v:
                        continue
                    dx = xx - X[u]
                    dy = xy - Y[u]
                    L = np.sqrt(dx * dx + dy * dy)
                    c = tent[u] + max(L, 1e-300)
                    if c >= vbest[x]:
                        continue
                    if L > tol:
                        if ISV[u] and not _tangent(X[u], Y[u], dx, dy, L, NB, u, tol):
                            continue
                        if ISV[x] and not _tangent(xx, xy, -dx, -dy, L, NB, x, tol):
                            continue
                    cost[nc] = c
                    cand[nc] = u
                    nc += 1
                scan_upto[x] = nset
                order = np.argsort(cost[:nc])
                for a in range(nc):
                    u = cand[order[a]]
                    tests += 1
                    if not _seg_hits(X[u], Y[u], xx, xy, x, blk, V, off, bb, tol, gx0, gy0,
                                     gh, gnx, gny, gstart, gitems, use_grid, stamp, tests,
                                     ts):
                        vbest[x] = cost[order[a]]
                        vpar[x] = u
                        break
                tent[x] = vbest[x]
                par[x] = vpar[x]
                key[x] = vbest[x] + h[x]
                verified[x] = True
                if vpar[x] >= 0:
                    heap[size] = x
                    size += 1
                    _sift_up(heap, pos, key, size - 1)
                continue
        done[x] = True
        settled[nset] = x
        nset += 1
        if x == g or nset >= max_settle:
            break
        dv = tent[x]
        vx, vy = X[x], Y[x]
        for y in range(m):
            if done[y]:
                continue
            dx = X[y] - vx
            dy = Y[y] - vy
            L = np.sqrt(dx * dx + dy * dy)
            c = dv + max(L, 1e-300)
            if c >= tent[y]:
                continue
            if L > tol:
                if ISV[x] and not _tangent(vx, vy, dx, dy, L, NB, x, tol):
                    continue
                if ISV[y] and not _tangent(X[y], Y[y], -dx, -dy, L, NB, y, tol):
                    continue
            if _cached_block(vx, vy, X[y], Y[y], y, blk, V, off, bb, tol, ts):
                continue  # blocked by an obstacle that already blocked segments at y
            tent[y] = c
            par[y] = x
            verified[y] = False
            key[y] = c + h[y]
            if pos[y] < 0:
                heap[size] = y
                size += 1
                _sift_up(heap, pos, key, size - 1)
            else:
                _sift_up(heap, pos, key, pos[y])
    if not done[g]:
        return np.inf, par, tests, size == 0 and not (nset >= max_settle)
    return tent[g], par, tests, False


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
