"""The time-optimal reference: fastest traversal of a given path with perfect knowledge.

The dynamic benchmark compares the W/A C robot's arrival time with the best any robot could do
on the *same geometric path* knowing every moving obstacle's whole future: speed ``0 <= v <=
speed`` (the cruise speed; stopping allowed, no going back), never inside a moving obstacle's
enlarged shape. This is path-velocity decomposition, solved exactly in the arc length x time
plane.

Method
------
Work in the plane ``(s, w)`` with ``s`` the arc length along the path and ``w = speed * t``
(metres, so the speed bound is the slope ``dw/ds >= 1``). For path segment ``i`` (straight,
direction ``u``) and obstacle leg ``j`` (constant velocity ``v``), the robot at ``s`` and time
``t`` is inside the obstacle's enlarged convex shape ``E`` iff ``P_i + u (s - s_i) - c_j(t)``
lies in ``E``: an affine map of ``(s, t)``, so the forbidden set is the preimage of a convex
polygon — an intersection of half-planes, clipped to the segment's ``s`` range and the leg's
time range: a convex polygon (a slanted band when ``v`` is parallel to ``u``; a vertical band
when the obstacle stands still).

A trajectory is a curve from ``(0, 0)`` to the line ``s = L`` whose direction stays in the
convex cone ``ds >= 0, dw >= ds``, and its cost is only its end point's ``w``. Any chord of
such a curve has a direction in the cone (the average of its directions), so pulling a
feasible curve taut keeps it feasible; a taut curve bends only at convex corners of the
forbidden set, which are vertices of the forbidden polygons. Its last piece is either a
full-speed line to ``s = L`` (otherwise it could arrive earlier) or ends at a vertex on
``s = L``. So the optimum is found exactly on the graph whose nodes are the start and the
polygons' vertices, with an edge when the straight segment between two nodes lies in the cone
and enters no polygon's interior. Every edge goes forward in ``w``, and a node's time is fixed,
so the search is a sweep of the nodes in time order (a reachability pass on a DAG: Dijkstra
with the node's own ``w`` as its label), stopped as soon as the next node is later than the
best arrival found. Arrival candidates: a full-speed final leg from any reached node, or a
reached node on ``s = L``.

Details that keep it exact:

* Touching is allowed (segments along an edge, through a vertex): interiors are open; the
  interior test shrinks each half-plane by ``eps`` (1/8 of the scene tolerance).
* Waiting at a path vertex while an obstacle covers it must be forbidden, although it runs
  along the common edge of the forbidden polygons of two consecutive segments. Each polygon is
  extended by ``4 eps`` beyond its segment's ends (along the segment's line), so consecutive
  polygons overlap there; the same at ``s = 0`` (waiting at the start inside an obstacle).
* An obstacle is an obstacle only while it exists, ``appear <= t < disappear``: its pieces
  are clipped to that interval (after ``disappear`` it forbids nothing).
* After the last change of every obstacle ``T_last`` (its last velocity change, or its
  ``disappear`` time when it has one) nothing moves, so a feasible traversal can always
  finish by ``T_last + L / speed``; forbidden polygons of the last, endless leg are clipped
  at ``T_h = T_last + L / speed + 1`` and an arrival after ``T_h`` means *impossible*
  (``inf``).
* A non-convex enlarged shape (``offset`` enlargement of a non-convex obstacle) is replaced by
  its convex hull: conservative (the reference may then be later than the true optimum).

Static obstacles are ignored: the path is taken as given (the global plan avoids them).

Examples
--------
>>> from gwac.scenario import scenario_from_dict
>>> scn = scenario_from_dict({
...     "version": 1, "world": [-20, -20, 40, 20], "margin": 0.5,
...     "robot": {"start": [0, 0], "goal": [20, 0], "speed": 1, "max_speed": 2,
...               "sensor_range": 5},
...     "dynamic_obstacles": [{"shape": [[-1, -1], [1, -1], [1, 1], [-1, 1]],
...                            "start": [10, -10], "legs": [{"velocity": [0, 1],
...                                                          "duration": 30}]}]})
>>> # enlarged half-size 1.5: it covers x in (8.5, 11.5) of the path for t in (8.5, 11.5);
>>> # the robot waits to reach x = 8.5 at t = 11.5, then 11.5 m more at 1 m/s
>>> round(time_optimal_arrival(scn, [[0, 0], [20, 0]]), 9)
23.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely

from .._jit import njit
from ..errors import OptionError
from ..geometry.polygons import enlarge_polygon, tolerance
from ..scenario.motion import track_of

__all__ = ["Traversal", "time_optimal_traversal", "time_optimal_arrival",
           "brute_force_arrival", "forbidden_regions"]


@dataclass(frozen=True)
class Traversal:
    """Result of :func:`time_optimal_traversal`.

    Attributes
    ----------
    arrival : float
        Arrival time at the end of the path, s (``inf`` if no safe traversal exists).
    trajectory : ndarray, shape (k, 3)
        One optimal motion as rows ``[t, x, y]`` (straight lines at constant speed between
        rows, like a run's trajectory), from ``[0, start]`` to the arrival; empty (0, 3) when
        ``arrival`` is ``inf``.
    n_regions : int
        Number of non-empty forbidden polygons in the (s, t) plane.
    n_nodes : int
        Number of graph nodes (start + polygon vertices).
    """

    arrival: float
    trajectory: np.ndarray
    n_regions: int
    n_nodes: int


def _clean_path(path) -> np.ndarray:
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) == 0:
        raise OptionError(f"path must be a non-empty (k, 2) array, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise OptionError("path has non-finite coordinates")
    keep = np.ones(len(P), dtype=bool)
    keep[1:] = np.hypot(*np.diff(P, axis=0).T) > 0
    return P[keep]


def _convex_ccw(coords: np.ndarray) -> np.ndarray:
    hull = shapely.MultiPoint(coords).convex_hull
    hull = shapely.geometry.polygon.orient(hull, 1.0)
    return np.asarray(hull.exterior.coords)[:-1]


def _key(shape) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in shape)


@lru_cache(maxsize=1024)
def _enlarged_hull(shape: tuple, margin: float, mode: str) -> np.ndarray:
    """Convex hull (CCW) of the enlarged shape; cached (the benchmark asks again and again)."""
    E = _convex_ccw(enlarge_polygon(np.array(shape), margin, mode))
    E.setflags(write=False)
    return E


@lru_cache(maxsize=1024)
def _hull_halfplanes(shape, margin, mode):
    """The half-planes of :func:`_enlarged_hull` (cached, read-only)."""
    h = _halfplanes(_enlarged_hull(shape, margin, mode))
    h.setflags(write=False)
    return h


def _halfplanes(E: np.ndarray) -> np.ndarray:
    """Outward unit normals and offsets ``(nx, ny, c)`` of a CCW convex polygon: the open
    interior is ``n . x < c`` for every row."""
    e = np.roll(E, -1, axis=0) - E
    ln = np.hypot(e[:, 0], e[:, 1])
    ok = ln > 0
    n = np.column_stack([e[ok, 1], -e[ok, 0]]) / ln[ok, None]
    return np.column_stack([n, np.einsum("ij,ij->i", n, E[ok])])


@njit(cache=True)
def _clip(H, s0, s1, w0, w1, out):
    """Vertices of the box [s0, s1] x [w0, w1] cut by the half-planes H (a s + b w <= c).

    Writes them to ``out`` and returns their number (0 when empty)."""
    m = out.shape[0] + 4
    buf_a = np.empty((m, 2))
    buf_b = np.empty((m, 2))
    buf_a[0, 0], buf_a[0, 1] = s0, w0
    buf_a[1, 0], buf_a[1, 1] = s1, w0
    buf_a[2, 0], buf_a[2, 1] = s1, w1
    buf_a[3, 0], buf_a[3, 1] = s0, w1
    cnt = 4
    src, dst = buf_a, buf_b
    for k in range(H.shape[0]):
        a, b, c = H[k, 0], H[k, 1], H[k, 2]
        if a == 0.0 and b == 0.0:
            continue
        nc = 0
        for i in range(cnt):
            j = (i + 1) % cnt
            pi = a * src[i, 0] + b * src[i, 1] - c
            pj = a * src[j, 0] + b * src[j, 1] - c
            if pi <= 0.0:
                dst[nc, 0], dst[nc, 1] = src[i, 0], src[i, 1]
                nc += 1
            if (pi < 0.0 < pj) or (pj < 0.0 < pi):
                f = pi / (pi - pj)
                dst[nc, 0] = src[i, 0] + f * (src[j, 0] - src[i, 0])
                dst[nc, 1] = src[i, 1] + f * (src[j, 1] - src[i, 1])
                nc += 1
        cnt = nc
        src, dst = dst, src
        if cnt < 3:
            return 0
    for i in range(cnt):
        out[i, 0], out[i, 1] = src[i, 0], src[i, 1]
    return cnt


@njit(cache=True, inline="always")
def _enters(sa, wa, sb, wb, H, bb, eps):
    """True when the segment (sa, wa)-(sb, wb) enters the open interior of a region:
    region ``r`` is ``H[r, k, 0] s + H[r, k, 1] w < H[r, k, 2] - eps`` for every ``k``."""
    ds = sb - sa
    dw = wb - wa
    lo_s, hi_s = min(sa, sb), max(sa, sb)
    lo_w, hi_w = min(wa, wb), max(wa, wb)
    for r in range(H.shape[0]):
        if hi_s <= bb[r, 0] or lo_s >= bb[r, 2] or hi_w <= bb[r, 1] or lo_w >= bb[r, 3]:
            continue
        lo, hi = 0.0, 1.0
        hit = True
        for k in range(H.shape[1]):
            a, b, c = H[r, k, 0], H[r, k, 1], H[r, k, 2]
            if a == 0.0 and b == 0.0:
                continue
            num = c - eps - (a * sa + b * wa)
            den = a * ds + b * dw
            if den == 0.0:
                if num <= 0.0:
                    hit = False
                    break
            elif den > 0.0:
                hi = min(hi, num / den)
            else:
                lo = max(lo, num / den)
            if lo >= hi:
                hit = False
                break
        if hit:
            return True
    return False


@njit(cache=True)
def _sweep(S, W, H, bb, L, eps, slope_tol, w_cap):
    """Earliest arrival over the node graph; nodes sorted by ``W``, node 0 is the start.

    Returns (best w, the node it is reached from, parent array). The best arrival is that
    node itself when it lies on ``s >= L``, else a full-speed final leg from it.
    """
    n = S.shape[0]
    reach = np.zeros(n, dtype=np.bool_)
    parent = np.full(n, -1, dtype=np.int64)
    reach[0] = True
    best = np.inf
    best_node = -1
    for a in range(n):
        if not reach[a]:
            continue
        sa, wa = S[a], W[a]
        if wa >= best or wa >= w_cap:
            break
        if sa >= L:
            if wa < best:
                best = wa
                best_node = a
            continue
        wf = wa + (L - sa)
        if wf < best and not _enters(sa, wa, L, wf, H, bb, eps):
            best = wf
            best_node = a
        for b in range(a + 1, n):
            if reach[b]:
                continue
            wb = W[b]
            if wb >= best:
                break
            dsb = S[b] - sa
            if dsb < 0.0 or wb - wa < dsb - slope_tol:
                continue
            if not _enters(sa, wa, S[b], wb, H, bb, eps):
                reach[b] = True
                parent[b] = a
    return best, best_node, parent


def forbidden_regions(scn, path):
    """The forbidden convex polygons of ``path`` in the ``(s, w = speed t)`` plane.

    Parameters
    ----------
    scn : Scenario
        Robot cruise ``speed``, ``world`` (for the tolerance), ``margin``, ``enlarge`` mode and
        the moving obstacles' legs (each clipped to ``[appear, disappear)``).
    path : array_like, shape (k, 2)
        The geometric path, from the robot's position at t = 0 (repeated consecutive points
        are dropped).

    Returns
    -------
    H : ndarray, shape (R, K, 3)
        Half-planes ``a s + b w < c`` of each region (padded with ``(0, 0, 1)``), including
        the clipping box.
    verts : list of ndarray
        Each region's vertices (counter-clockwise or clockwise, as clipped).
    info : dict
        ``s`` (cumulative arc length), ``L``, ``V`` (speed), ``T_h`` (horizon, s), ``eps``,
        ``path`` (the path without its repeated points).

    Raises
    ------
    OptionError
        When ``path`` is not a non-empty (k, 2) array of finite coordinates.
    """
    P = _clean_path(path)
    V = float(scn.robot.speed)
    seg = np.diff(P, axis=0)
    ln = np.hypot(seg[:, 0], seg[:, 1])
    s = np.concatenate([[0.0], np.cumsum(ln)])
    L = float(s[-1])
    eps = tolerance(scn.world) / 8.0
    delta = 4.0 * eps
    tracks = [track_of(o) for o in scn.dynamic_obstacles]
    t_last = max([0.0] + [tr.last_change for tr in tracks])
    T_h = t_last + L / V + 1.0
    info = {"s": s, "L": L, "V": V, "T_h": T_h, "eps": eps, "path": P}
    verts: list[np.ndarray] = []
    if L == 0.0 or not tracks:
        return np.zeros((0, 1, 3)), verts, info
    u = seg / ln[:, None]
    O = len(tracks)
    Es = [_enlarged_hull(_key(o.shape), float(scn.margin), scn.enlarge)
          for o in scn.dynamic_obstacles]
    hps = [_hull_halfplanes(_key(o.shape), float(scn.margin), scn.enlarge)
           for o in scn.dynamic_obstacles]
    K = max(len(h) for h in hps)
    J = max(len(tr.t0) for tr in tracks)
    HP = np.zeros((O, K, 3))
    HP[:, :, 2] = 1.0                         # padding: 0 < 1, always true
    EB = np.empty((O, 4))
    T0 = np.full((O, J + 1), np.inf)
    P0 = np.zeros((O, J, 2))
    VV = np.zeros((O, J, 2))
    for k, (h, tr) in enumerate(zip(hps, tracks, strict=True)):
        HP[k, :len(h)] = h
        # pieces that start before disappear; every later start time is the disappear time,
        # so the last kept piece ends there and the rest are empty (inf: never disappears)
        nk = int(np.count_nonzero(tr.t0 < tr.disappear))
        T0[k, :nk] = tr.t0[:nk]
        T0[k, nk:] = tr.disappear
        P0[k, :len(tr.t0)] = tr.p0
        VV[k, :len(tr.t0)] = tr.v
        EB[k, :2], EB[k, 2:] = Es[k].min(axis=0), Es[k].max(axis=0)
    H, Vt, nv = _build(np.ascontiguousarray(P), s, np.ascontiguousarray(u), HP, EB, T0, P0, VV,
                       T_h, V, eps, delta)
    verts = [Vt[r, :nv[r]].copy() for r in range(len(nv))]
    return H, verts, info


@njit(cache=True)
def _build(P, s, u, HP, EB, T0, P0, VV, T_h, V, eps, delta):
    """All forbidden polygons: for each obstacle, leg and path segment, the half-planes (in
    ``(s, w)``, normalised, plus the clipping box) and the clipped polygon's vertices."""
    O, K = HP.shape[0], HP.shape[1]
    J = P0.shape[1]
    nseg = u.shape[0]
    R = O * J * nseg
    H = np.zeros((R, K + 4, 3))
    Vt = np.zeros((R, K + 4, 2))
    nv = np.zeros(R, dtype=np.int64)
    h = np.zeros((K, 3))
    out = np.zeros((K + 4, 2))
    r = 0
    for o in range(O):
        for j in range(J):
            if not np.isfinite(T0[o, j]):
                break
            t_a = max(T0[o, j], 0.0)
            t_b = min(T0[o, j + 1], T_h)
            if t_b <= t_a:
                continue
            vx, vy = VV[o, j, 0], VV[o, j, 1]
            cx, cy, tj = P0[o, j, 0], P0[o, j, 1], T0[o, j]
            for i in range(nseg):
                s0, s1 = s[i] - delta, s[i + 1] + delta
                ux, uy = u[i, 0], u[i, 1]
                qx, qy = P[i, 0] - cx, P[i, 1] - cy
                # bounding box of the relative position over the (s, t) box: quick reject
                xlo, xhi, ylo, yhi = np.inf, -np.inf, np.inf, -np.inf
                for sc in (s0, s1):
                    for tc in (t_a, t_b):
                        x = qx + ux * (sc - s[i]) - vx * (tc - tj)
                        y = qy + uy * (sc - s[i]) - vy * (tc - tj)
                        xlo, xhi = min(xlo, x), max(xhi, x)
                        ylo, yhi = min(ylo, y), max(yhi, y)
                if xlo >= EB[o, 2] or xhi <= EB[o, 0] or ylo >= EB[o, 3] or yhi <= EB[o, 1]:
                    continue
                # n.(Q + u (s - s_i) - v (w / V - t_j)) < c
                empty = False
                for k in range(K):
                    nx, ny, c = HP[o, k, 0], HP[o, k, 1], HP[o, k, 2]
                    if nx == 0.0 and ny == 0.0:
                        h[k, 0], h[k, 1], h[k, 2] = 0.0, 0.0, 1.0
                        continue
                    nu = nx * ux + ny * uy
                    nvel = nx * vx + ny * vy
                    a = nu
                    b = -nvel / V
                    cc = c - (nx * qx + ny * qy) + nu * s[i] - nvel * tj
                    norm = np.hypot(a, b)
                    if norm < 1e-12:
                        if cc <= eps:
                            empty = True
                            break
                        h[k, 0], h[k, 1], h[k, 2] = 0.0, 0.0, 1.0
                    else:
                        h[k, 0], h[k, 1], h[k, 2] = a / norm, b / norm, cc / norm
                if empty:
                    continue
                cnt = _clip(h, s0, s1, V * t_a, V * t_b, out)
                if cnt < 3:
                    continue
                area = 0.0
                for q in range(cnt):
                    q2 = (q + 1) % cnt
                    area += out[q, 0] * out[q2, 1] - out[q2, 0] * out[q, 1]
                if 0.5 * abs(area) <= eps * eps:
                    continue
                H[r, :K] = h
                H[r, K, 0], H[r, K, 1], H[r, K, 2] = -1.0, 0.0, -s0
                H[r, K + 1, 0], H[r, K + 1, 1], H[r, K + 1, 2] = 1.0, 0.0, s1
                H[r, K + 2, 0], H[r, K + 2, 1], H[r, K + 2, 2] = 0.0, -1.0, -V * t_a
                H[r, K + 3, 0], H[r, K + 3, 1], H[r, K + 3, 2] = 0.0, 1.0, V * t_b
                Vt[r, :cnt] = out[:cnt]
                nv[r] = cnt
                r += 1
    return H[:r], Vt[:r], nv[:r]


def time_optimal_traversal(scn, path, *, trajectory: bool = True) -> Traversal:
    """The time-optimal traversal of ``path`` among the moving obstacles, with its motion.

    Parameters
    ----------
    scn : Scenario
        Robot cruise ``speed`` (the speed bound), ``margin``, ``enlarge`` mode and the moving
        obstacles' legs (perfect knowledge of the whole future).
    path : array_like, shape (k, 2)
        The geometric path, from the robot's position at t = 0.
    trajectory : bool, optional
        Build the optimal motion as ``[t, x, y]`` rows (else ``Traversal.trajectory`` is
        empty).

    Returns
    -------
    Traversal
        ``arrival`` (s; ``inf`` when impossible) and one optimal trajectory.
    """
    H, verts, info = forbidden_regions(scn, path)
    L, V, P, s = info["L"], info["V"], info["path"], info["s"]
    if L == 0.0:
        return Traversal(0.0, np.array([[0.0, *P[0]]]), 0, 1)
    if len(verts) == 0:
        traj = np.column_stack([s / V, P])
        return Traversal(L / V, traj, 0, 1)
    nodes = np.vstack([np.zeros((1, 2))] + verts)
    # by time; the start (w = 0, the smallest) stays first in a stable sort
    order = np.argsort(nodes[:, 1], kind="stable")
    S = np.ascontiguousarray(nodes[order, 0])
    W = np.ascontiguousarray(nodes[order, 1])
    bb = np.array([[*v.min(axis=0), *v.max(axis=0)] for v in verts])
    eps = info["eps"]
    w_cap = V * info["T_h"] - eps
    best, last, parent = _sweep(S, W, np.ascontiguousarray(H), bb, L, eps, eps, w_cap)
    if not math.isfinite(best) or best >= w_cap:
        return Traversal(math.inf, np.zeros((0, 3)), len(verts), len(S))
    if not trajectory:
        return Traversal(best / V, np.zeros((0, 3)), len(verts), len(S))
    chain = []
    k = last
    while k >= 0:
        chain.append((S[k], W[k]))
        k = parent[k]
    chain.reverse()
    if chain[-1][0] < L:
        chain.append((L, best))
    sw = np.array(chain)
    sw[:, 0] = np.clip(sw[:, 0], 0.0, L)
    return Traversal(best / V, _to_trajectory(sw, s, P, V), len(verts), len(S))


def _to_trajectory(sw: np.ndarray, s: np.ndarray, P: np.ndarray, V: float) -> np.ndarray:
    """Rows [t, x, y] of an (s, w) polyline, split at the path's vertices."""
    rows = [sw[0]]
    for (s0, w0), (s1, w1) in zip(sw[:-1], sw[1:], strict=True):
        inner = s[(s > s0) & (s < s1)]
        for si in inner:
            rows.append((si, w0 + (w1 - w0) * (si - s0) / (s1 - s0)))
        rows.append((s1, w1))
    rows = np.array(rows)
    xy = np.column_stack([np.interp(rows[:, 0], s, P[:, 0]), np.interp(rows[:, 0], s, P[:, 1])])
    return np.column_stack([rows[:, 1] / V, xy])


def time_optimal_arrival(scn, path) -> float:
    """Arrival time of the time-optimal traversal of ``path`` (``inf`` if impossible).

    See the module docstring for the model: perfect knowledge of the moving obstacles, speed
    in ``[0, scn.robot.speed]``, never inside a moving obstacle's enlarged shape (its convex
    hull if the enlarged shape is not convex); static obstacles are not considered.

    Parameters
    ----------
    scn : Scenario
        As for :func:`time_optimal_traversal`.
    path : array_like, shape (k, 2)
        The geometric path, from the robot's position at t = 0.

    Returns
    -------
    float
        The arrival time at the end of ``path``, s; ``inf`` when no safe traversal exists.
    """
    return time_optimal_traversal(scn, path, trajectory=False).arrival


def brute_force_arrival(scn, path, dt: float, ds: float) -> float:
    """Lattice search for the same problem, to cross-check :func:`time_optimal_arrival`.

    Time steps of ``dt``, arc-length cells of about ``ds``; per step the robot advances
    0..m cells with ``m ds <= speed dt``. During a step the robot's position relative to an
    obstacle moves at most ``h = m ds + vmax dt`` along a curve (``vmax`` that obstacle's top
    speed), so each instant of the step is within ``h / 2`` of the step's start or of its end.
    A lattice point is therefore free when the robot is at least ``h / 2`` from every existing
    obstacle's enlarged shape (convex hull) — ``h`` in full in the step the obstacle appears
    and in the step before it disappears (the obstacle is not there at the step's end to
    cover the later half) — and every lattice path is a truly safe motion: the lattice
    arrival is an upper bound of the exact one, and tends to it as the steps shrink.
    Obstacle positions come from :func:`gwac.scenario.motion.track_of`, point tests from
    shapely. Slow (meant for tests).

    Parameters
    ----------
    scn : Scenario
        As for :func:`time_optimal_arrival`.
    path : array_like, shape (k, 2)
        The geometric path.
    dt : float
        Time step, s.
    ds : float
        Arc-length cell, m (rounded down to divide the path length); ``speed * dt >= ds``.

    Returns
    -------
    float
        The lattice's earliest arrival time (a multiple of ``dt``), ``inf`` if none by the
        horizon ``T_last + L / speed + 1``.
    """
    P = _clean_path(path)
    V = float(scn.robot.speed)
    seg = np.diff(P, axis=0)
    s_path = np.concatenate([[0.0], np.cumsum(np.hypot(*seg.T))])
    L = float(s_path[-1])
    if L == 0.0:
        return 0.0
    n_cells = max(1, math.ceil(L / ds))
    ds = L / n_cells
    m = int(math.floor(V * dt / ds + 1e-12))
    if m < 1:
        raise OptionError("dt too small for ds: the robot cannot advance one cell per step")
    sg = np.linspace(0.0, L, n_cells + 1)
    pts = np.column_stack([np.interp(sg, s_path, P[:, 0]), np.interp(sg, s_path, P[:, 1])])
    tracks = [track_of(o) for o in scn.dynamic_obstacles]
    shapes = [shapely.Polygon(_convex_ccw(enlarge_polygon(o.shape, scn.margin, scn.enlarge)))
              for o in scn.dynamic_obstacles]
    h = [m * ds + float(np.max(np.hypot(*tr.v.T))) * dt for tr in tracks]
    t_last = max([0.0] + [tr.last_change for tr in tracks])
    T_h = t_last + L / V + 1.0

    def free(t):
        ok = np.ones(len(pts), dtype=bool)
        for tr, g, hk in zip(tracks, shapes, h, strict=True):
            if not tr.exists(t):
                continue
            edge = tr.appear > t - dt or tr.disappear <= t + dt * (1.0 + 1e-9)
            need = hk if edge else hk / 2
            rel = shapely.points(pts - tr.position(t))
            ok &= shapely.distance(rel, g) >= need
        return ok

    reach = np.zeros(len(pts), dtype=bool)
    reach[0] = free(0.0)[0]
    k = 0
    while reach.any():
        if reach[-1]:
            return k * dt
        k += 1
        t = k * dt
        if t > T_h:
            break
        c = np.concatenate([[0], np.cumsum(reach)])
        lo = np.maximum(np.arange(len(pts)) - m, 0)
        window = c[np.arange(len(pts)) + 1] - c[lo] > 0
        reach = window & free(t)
    return math.inf
