"""The on-line phase (W/A C): predict, accelerate, wait, maneuver around moving obstacles.

Everything is decided in the plane of *arc length along the remaining route* x *time*
(the (s, t) plane). A sensed obstacle is predicted to keep its current velocity. On one straight
route segment, the set of (s, t) where the robot would be strictly inside the obstacle's
enlarged shape is the pre-image of a convex polygon under an affine map, hence a convex polygon
(the *forbidden region* of that segment and obstacle). A robot schedule is a polyline in
(s, t); it is safe iff none of its pieces enters the interior of a forbidden region. This is
the exact test of ``shared/design/dynamic-phase.md`` (a point on a straight segment against the
enlarged polygon in the obstacle's frame), written once for every segment and obstacle.

From there (paper Section III.B, steps 1-5):

1. the first conflict of the cruise schedule names the obstacle and its conflict *stretch*
   ``[s_in, s_out]`` (the s-extent of the connected forbidden region hit) and its *safety
   interval* (the time extent of that region);
2. accelerate: the lowest speed ``speed + k * speed_step <= max_speed`` that carries the robot
   over the stretch with no conflict with *any* sensed obstacle;
3. else wait at ``s_in`` backed off by a tiny distance (or where the robot stands): the waiting
   time is the earliest start time, at or after arrival, that is outside every forbidden
   start-time window of the cruise crossing of ``[s_w, s_out]`` (windows are the projections
   of the forbidden polygons along the cruise line: exact), and standing there must be safe;
4. trapped (an obstacle stopped on the path and still there ``trap_wait`` after the first
   sensing that saw it standing -- the robot waits for what is left of that time, or turns off
   on its way if it runs out before the robot gets to its waiting place --, no safe
   waiting place, or an obstacle that covers the path for good): maneuver around with a local
   Dijkstra over the surrounding static vertices and the obstacle's enlarged vertices, checked
   against static obstacles (:func:`gwac.geometry.segments_free`) and against the predicted
   motion of all sensed obstacles; a detour may be combined with an acceleration or a wait;
5. no conflict: cruise.

The enlarged shape of a moving obstacle is the scenario's enlargement (``margin``, ``bbox`` or
``offset``) plus a slack of one sensing period of unseen velocity change
(``period * (|v| + v_ref)``, ``v_ref`` the fastest sensed obstacle), convexified (the convex
hull, conservative for non-convex shapes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .geometry import (
    enlarge_polygon,
    obstacles_containing,
    pack_polygons,
    points_strictly_inside,
    segments_free,
)

__all__ = [
    "Sensed",
    "Route",
    "DynamicContext",
    "ForbiddenMap",
    "Decision",
    "convex_hull",
    "contact_interval",
    "forbidden_map",
    "decide",
]

#: tolerance of the (s, t) predicates (metres / seconds): touching is not entering.
ST_TOL = 1e-9
#: a route segment's forbidden region is computed on the segment extended by this (m) at both
#: ends, so that standing at a route vertex is tested strictly
SEG_EXT = 1e-6
#: the time horizon beyond which a forbidden region is treated as lasting forever (s)
FOREVER = 1e6


# --------------------------------------------------------------------------------------
# Small geometry helpers


def convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull of a point set (monotone chain), shape (k, 2)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1])


def _halfplanes(hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals and offsets (``n . x <= c`` inside) of a CCW convex polygon."""
    e = np.roll(hull, -1, axis=0) - hull
    ln = np.hypot(e[:, 0], e[:, 1])
    keep = ln > 0
    n = np.column_stack([e[:, 1], -e[:, 0]])[keep] / ln[keep, None]
    c = np.einsum("ij,ij->i", n, hull[keep])
    return np.ascontiguousarray(n), np.ascontiguousarray(c)


def _offset_vertices(n: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Vertices of the convex polygon of half-planes ``n . x <= c`` given in CCW edge order
    (vertex i is where edge i-1 meets edge i)."""
    n0 = np.roll(n, 1, axis=0)
    c0 = np.roll(c, 1)
    det = n0[:, 0] * n[:, 1] - n0[:, 1] * n[:, 0]
    x = (c0 * n[:, 1] - n0[:, 1] * c) / det
    y = (n0[:, 0] * c - c0 * n[:, 0]) / det
    return np.column_stack([x, y])


def contact_interval(p0, p1, t0: float, t1: float, q0, v, hull, tol: float = ST_TOL):
    """Times when a robot moving p0 -> p1 during [t0, t1] is strictly inside a moving polygon.

    The obstacle's reference point is ``q0`` at ``t0`` and moves at constant velocity ``v``;
    ``hull`` is its (convex, counter-clockwise) enlarged shape around the reference point. In the
    obstacle's frame the robot moves on a straight segment: the contact times are that segment
    clipped to the polygon (Cyrus-Beck).

    Returns
    -------
    tuple of float or None
        ``(ta, tb)`` with ``t0 <= ta < tb <= t1``, or None when the robot never enters.

    Examples
    --------
    >>> sq = [[-1, -1], [1, -1], [1, 1], [-1, 1]]
    >>> contact_interval([-10, 0], [10, 0], 0.0, 20.0, [0, -10], [0, 1], sq)
    (9.0, 11.0)
    """
    hull = np.asarray(hull, dtype=float)
    n, c = _halfplanes(hull)
    r0 = np.asarray(p0, float) - np.asarray(q0, float)
    dr = (np.asarray(p1, float) - np.asarray(p0, float)) - np.asarray(v, float) * (t1 - t0)
    lo, hi = 0.0, 1.0
    for k in range(len(c)):
        num = c[k] - tol - n[k] @ r0
        den = n[k] @ dr
        if den == 0.0:
            if num < 0:
                return None
            continue
        lam = num / den
        if den > 0:
            hi = min(hi, lam)
        else:
            lo = max(lo, lam)
        if lo >= hi:
            return None
    return (t0 + lo * (t1 - t0), t0 + hi * (t1 - t0))


# --------------------------------------------------------------------------------------
# Compiled kernels over the (s, t) plane


@njit(cache=True)
def _clip(P, n, a, b, g, out):
    """Sutherland-Hodgman: keep the part of polygon P[:n] where a*x + b*y <= g."""
    m = 0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        xi, yi = P[i, 0], P[i, 1]
        xj, yj = P[j, 0], P[j, 1]
        di = a * xi + b * yi - g
        dj = a * xj + b * yj - g
        if di <= 0.0:
            out[m, 0] = xi
            out[m, 1] = yi
            m += 1
        if (di < 0.0 and dj > 0.0) or (di > 0.0 and dj < 0.0):
            f = di / (di - dj)
            out[m, 0] = xi + f * (xj - xi)
            out[m, 1] = yi + f * (yj - yi)
            m += 1
    return m


@njit(cache=True)
def _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, t_lo, t_hi, maxv, ext):
    """Forbidden (s, t) polygons of every route segment x obstacle.

    Segment i starts at A[i] with unit direction U[i], arc offset S[i], length L[i]; obstacle k
    is at Q[k] at time TS[k] with velocity V[k]; its hull half-planes are HN/HC[HOFF[k]:...].
    """
    nseg = A.shape[0]
    nobs = Q.shape[0]
    npoly = nseg * nobs
    polys = np.zeros((npoly, maxv, 2))
    cnt = np.zeros(npoly, dtype=np.int64)
    bb = np.zeros((npoly, 4))
    b1 = np.empty((maxv, 2))
    b2 = np.empty((maxv, 2))
    for i in range(nseg):
        for k in range(nobs):
            idx = i * nobs + k
            # the segment, extended by EXT at both ends so that a robot standing at a route
            # vertex (or at the route's start) is strictly inside, not on a clipping edge
            b1[0, 0] = S[i] - ext
            b1[0, 1] = t_lo
            b1[1, 0] = S[i] + L[i] + ext
            b1[1, 1] = t_lo
            b1[2, 0] = S[i] + L[i] + ext
            b1[2, 1] = t_hi
            b1[3, 0] = S[i] - ext
            b1[3, 1] = t_hi
            n = 4
            src = b1
            dst = b2
            for e in range(HOFF[k], HOFF[k + 1]):
                nx = HN[e, 0]
                ny = HN[e, 1]
                a = nx * U[i, 0] + ny * U[i, 1]
                b = -(nx * V[k, 0] + ny * V[k, 1])
                g = HC[e] - (nx * (A[i, 0] - Q[k, 0]) + ny * (A[i, 1] - Q[k, 1])) + a * S[i] \
                    + b * TS[k]
                n = _clip(src, n, a, b, g, dst)
                tmp = src
                src = dst
                dst = tmp
                if n == 0:
                    break
            # store, dropping near-duplicate vertices
            m = 0
            for v in range(n):
                x, y = src[v, 0], src[v, 1]
                if m > 0 and abs(x - polys[idx, m - 1, 0]) < 1e-12 and \
                        abs(y - polys[idx, m - 1, 1]) < 1e-12:
                    continue
                polys[idx, m, 0] = x
                polys[idx, m, 1] = y
                m += 1
            if m > 1 and abs(polys[idx, 0, 0] - polys[idx, m - 1, 0]) < 1e-12 and \
                    abs(polys[idx, 0, 1] - polys[idx, m - 1, 1]) < 1e-12:
                m -= 1
            cnt[idx] = m if m >= 3 else 0
            if m >= 3:
                bb[idx, 0] = polys[idx, 0, 0]
                bb[idx, 1] = polys[idx, 0, 1]
                bb[idx, 2] = polys[idx, 0, 0]
                bb[idx, 3] = polys[idx, 0, 1]
                for v in range(1, m):
                    bb[idx, 0] = min(bb[idx, 0], polys[idx, v, 0])
                    bb[idx, 1] = min(bb[idx, 1], polys[idx, v, 1])
                    bb[idx, 2] = max(bb[idx, 2], polys[idx, v, 0])
                    bb[idx, 3] = max(bb[idx, 3], polys[idx, v, 1])
    return polys, cnt, bb


@njit(cache=True)
def _seg_poly(s0, t0, s1, t1, poly, n, tol):
    """Cyrus-Beck: parameters (lo, hi) of the part of a segment strictly inside a CCW polygon
    (shrunk by ``tol``); lo >= hi when the segment does not enter it."""
    lo = 0.0
    hi = 1.0
    ds = s1 - s0
    dt = t1 - t0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ex = poly[j, 0] - poly[i, 0]
        ey = poly[j, 1] - poly[i, 1]
        el = math.sqrt(ex * ex + ey * ey)
        if el <= 1e-12:
            continue
        nx = ey / el
        ny = -ex / el
        c = nx * poly[i, 0] + ny * poly[i, 1] - tol
        num = c - (nx * s0 + ny * t0)
        den = nx * ds + ny * dt
        if den == 0.0:
            if num < 0.0:
                return 1.0, 0.0
            continue
        lam = num / den
        if den > 0.0:
            if lam < hi:
                hi = lam
        else:
            if lam > lo:
                lo = lam
        if lo >= hi:
            return 1.0, 0.0
    return lo, hi


@njit(cache=True)
def _first_hit(ks, kt, polys, cnt, bb, obs_of, tol):
    """Earliest entry of the schedule polyline (ks, kt) into a forbidden polygon.

    Returns (t, s, obstacle) with obstacle -1 when the schedule is safe.
    """
    best_t = np.inf
    best_s = np.nan
    best_o = -1
    npoly = cnt.shape[0]
    for p in range(ks.shape[0] - 1):
        s0 = ks[p]
        t0 = kt[p]
        s1 = ks[p + 1]
        t1 = kt[p + 1]
        smin = min(s0, s1)
        smax = max(s0, s1)
        for q in range(npoly):
            if cnt[q] < 3:
                continue
            if smax < bb[q, 0] or smin > bb[q, 2] or t1 < bb[q, 1] or t0 > bb[q, 3]:
                continue
            lo, hi = _seg_poly(s0, t0, s1, t1, polys[q], cnt[q], tol)
            if hi > lo + 1e-12:
                th = t0 + lo * (t1 - t0)
                if th < best_t:
                    best_t = th
                    best_s = s0 + lo * (s1 - s0)
                    best_o = obs_of[q]
        if best_o >= 0:
            break
    return best_t, best_s, best_o


@njit(cache=True)
def _first_speed(speeds, s_out, Lr, t0, vc, polys, cnt, bb, obs_of, tol):
    """Index of the lowest speed that carries the robot over [0, s_out] (then cruise) with no
    conflict before it leaves the stretch; -1 when none does."""
    ks = np.empty(3)
    kt = np.empty(3)
    for i in range(speeds.shape[0]):
        v = speeds[i]
        t_end = t0 + s_out / v
        ks[0] = 0.0
        kt[0] = t0
        ks[1] = s_out
        kt[1] = t_end
        ks[2] = max(Lr, s_out)
        kt[2] = t_end + (ks[2] - s_out) / vc
        t, s, o = _first_hit(ks, kt, polys, cnt, bb, obs_of, tol)
        if o < 0 or t > t_end + 1e-9:
            return i
    return -1


@njit(cache=True)
def _start_windows(polys, cnt, bb, s_lo, s_hi, s_w, inv_v, maxv):
    """For every polygon, the open window of start times t_w for which the line
    t = t_w + (s - s_w) * inv_v, s in [s_lo, s_hi], enters it (nan when never), and the
    latest time of the polygon's part over [s_lo, s_hi] (third column)."""
    npoly = cnt.shape[0]
    out = np.full((npoly, 3), np.nan)
    b1 = np.empty((maxv + 4, 2))
    b2 = np.empty((maxv + 4, 2))
    for q in range(npoly):
        n = cnt[q]
        if n < 3 or bb[q, 2] <= s_lo or bb[q, 0] >= s_hi:
            continue
        for v in range(n):
            b1[v, 0] = polys[q, v, 0]
            b1[v, 1] = polys[q, v, 1]
        n = _clip(b1, n, -1.0, 0.0, -s_lo, b2)
        if n < 3:
            continue
        n = _clip(b2, n, 1.0, 0.0, s_hi, b1)
        if n < 3:
            continue
        lo = np.inf
        hi = -np.inf
        top = -np.inf
        for v in range(n):
            tau = b1[v, 1] - (b1[v, 0] - s_w) * inv_v
            lo = min(lo, tau)
            hi = max(hi, tau)
            top = max(top, b1[v, 1])
        if hi - lo > 1e-9:
            out[q, 0] = lo
            out[q, 1] = hi
            out[q, 2] = top
    return out


# --------------------------------------------------------------------------------------
# Knowledge, routes, context


@dataclass
class Sensed:
    """What the robot knows of one moving obstacle (from its last sensing).

    Attributes
    ----------
    index : int
        Index in ``scenario.dynamic_obstacles``.
    t : float
        Time of the sensing the prediction starts from.
    q : ndarray (2,)
        Reference point at ``t``.
    v : ndarray (2,)
        Velocity at ``t`` (predicted to last).
    shape : ndarray (m, 2)
        Raw shape around the reference point.
    stopped_since : float or None
        Time since which it has been seen standing still.
    """

    index: int
    t: float
    q: np.ndarray
    v: np.ndarray
    shape: np.ndarray
    stopped_since: float | None = None

    def __post_init__(self):
        self.speed = float(math.hypot(self.v[0], self.v[1]))

    @property
    def stopped(self) -> bool:
        """True when its sensed velocity is zero."""
        return self.speed == 0.0

    def position(self, t: float) -> np.ndarray:
        """Predicted reference point at time ``t``."""
        return self.q + self.v * (t - self.t)


class Route:
    """A polyline the robot follows, with arc lengths.

    Parameters
    ----------
    points : array_like (k, 2)
        Waypoints; consecutive duplicates are dropped.
    rejoin : array_like (2,), optional
        After a maneuver, the global-path vertex where the detour rejoins.
    """

    def __init__(self, points, rejoin=None):
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) > 1:
            keep = np.ones(len(pts), dtype=bool)
            keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-12
            pts = pts[keep]
        self.points = pts
        seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        self.S = np.concatenate([[0.0], np.cumsum(seg)])
        self.seg_len = seg
        self.length = float(self.S[-1])
        self.rejoin = None if rejoin is None else np.asarray(rejoin, dtype=float)

    def point_at(self, s) -> np.ndarray:
        """Point(s) at arc length ``s`` (clamped to the route)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        if len(self.points) == 1:
            return np.broadcast_to(self.points[0], np.shape(s) + (2,)).copy()
        x = np.interp(s, self.S, self.points[:, 0])
        y = np.interp(s, self.S, self.points[:, 1])
        return np.stack([x, y], axis=-1)

    def cut(self, s: float) -> Route:
        """The rest of the route from arc length ``s`` on."""
        p = self.point_at(s)
        rest = self.points[self.S > s + 1e-9]
        rejoin = self.rejoin
        if rejoin is not None and not any(np.allclose(rejoin, r) for r in rest):
            rejoin = None
        return Route(np.vstack([p[None, :], rest]), rejoin=rejoin)

    def segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Start points, unit directions, arc offsets and lengths of the segments."""
        A = self.points[:-1]
        L = self.seg_len
        U = np.diff(self.points, axis=0) / np.where(L > 0, L, 1.0)[:, None]
        return (np.ascontiguousarray(A), np.ascontiguousarray(U),
                np.ascontiguousarray(self.S[:-1]), np.ascontiguousarray(L))


@dataclass
class DynamicContext:
    """The fixed part of every decision: scene, robot and W/A C settings.

    Built once per run by :meth:`from_scenario`.
    """

    world: tuple[float, float, float, float]
    tol: float
    margin: float
    mode: str
    speed: float
    max_speed: float
    speed_step: float
    trap_wait: float
    period: float
    static_packed: Any
    static_nodes: np.ndarray
    horizon: float = FOREVER
    backoff: float = 1e-3
    hulls: dict = field(default_factory=dict)
    _speeds: np.ndarray | None = None
    _obs_cache: tuple | None = None

    @classmethod
    def from_scenario(cls, scn, graph) -> DynamicContext:
        """Context of a scenario and its :class:`~gwac.visibility.VisibilityGraph`."""
        dyn = scn.planner.dynamic
        nodes = graph.nodes[: graph.n_vertices][graph.usable[: graph.n_vertices]]
        size = max(graph.world[2] - graph.world[0], graph.world[3] - graph.world[1])
        ctx = cls(
            world=graph.world, tol=graph.tol, margin=float(scn.margin), mode=scn.enlarge,
            speed=float(scn.robot.speed), max_speed=float(scn.robot.max_speed),
            speed_step=float(dyn.speed_step), trap_wait=float(dyn.trap_wait),
            period=float(dyn.sensing_period), static_packed=graph.packed,
            static_nodes=np.ascontiguousarray(nodes), backoff=max(1e-6, 1e-5 * size),
        )
        # warm the hull cache (pure geometry of each shape; used once the shape is sensed)
        for k, ob in enumerate(scn.dynamic_obstacles):
            ctx.hull_hp(Sensed(k, 0.0, np.zeros(2), np.zeros(2), np.asarray(ob.shape, float)),
                        0.0)
        return ctx

    def hull_hp(self, ob: Sensed, slack: float) -> tuple[np.ndarray, np.ndarray]:
        """Half-planes ``n . x <= c`` (outward unit normals, offsets) of the convex enlarged
        shape of a sensed obstacle around its reference point: the convex hull of its
        enlargement by ``margin``, every edge pushed out by ``slack``."""
        h = self.hulls.get(ob.index)
        if h is None:
            hull = convex_hull(enlarge_polygon(ob.shape, self.margin, self.mode))
            h = _halfplanes(hull)
            self.hulls[ob.index] = h
        return h[0], h[1] + slack

    def speeds(self) -> np.ndarray:
        """Candidate accelerated speeds, lowest first, up to ``max_speed``."""
        if self._speeds is None:
            self._speeds = np.asarray(self._speed_list(), dtype=float)
        return self._speeds

    def _speed_list(self) -> list[float]:
        out = []
        k = 1
        while True:
            v = self.speed + k * self.speed_step
            if v > self.max_speed + 1e-9:
                break
            out.append(round(v, 9))
            k += 1
        if self.max_speed > self.speed and (not out or out[-1] < self.max_speed - 1e-9):
            out.append(self.max_speed)
        return out


# --------------------------------------------------------------------------------------
# Forbidden map of a route


@dataclass
class ForbiddenMap:
    """The forbidden (s, t) polygons of a route against the sensed obstacles."""

    route: Route
    obstacles: list[int]
    hp: list[tuple[np.ndarray, np.ndarray]]
    polys: np.ndarray
    cnt: np.ndarray
    bb: np.ndarray
    obs_of: np.ndarray
    t0: float
    t_hi: float
    maxv: int

    def hull(self, k: int) -> np.ndarray:
        """Vertices of the shape used for obstacle position ``k``, around its reference."""
        return _offset_vertices(*self.hp[k])

    def first_hit(self, knots: np.ndarray) -> tuple[float, float, int]:
        """Earliest conflict ``(t, s, k)`` of a schedule; ``k`` is a position in
        :attr:`obstacles` (-1 when safe)."""
        if len(self.cnt) == 0 or len(knots) < 2:
            return math.inf, math.nan, -1
        k = np.ascontiguousarray(knots, dtype=float)
        t, s, o = _first_hit(k[:, 0], k[:, 1], self.polys, self.cnt, self.bb, self.obs_of,
                             ST_TOL)
        return float(t), float(s), int(o)

    def stretch(self, k: int, s_hit: float) -> tuple[float, float, float, float]:
        """``(s_in, s_out, t_a, t_b)``: the connected forbidden region of obstacle position
        ``k`` containing arc length ``s_hit``; its s-extent and time extent."""
        sel = np.flatnonzero((self.obs_of == k) & (self.cnt >= 3))
        if len(sel) == 0:
            return s_hit, s_hit, self.t0, self.t0
        boxes = self.bb[sel]
        order = np.argsort(boxes[:, 0])
        comps: list[list[float]] = []
        for b in boxes[order]:
            if comps and b[0] <= comps[-1][1] + 1e-9:
                c = comps[-1]
                c[1] = max(c[1], b[2])
                c[2] = min(c[2], b[1])
                c[3] = max(c[3], b[3])
            else:
                comps.append([b[0], b[2], b[1], b[3]])
        for c in comps:
            if c[0] - 1e-9 <= s_hit <= c[1] + 1e-9:
                return c[0], c[1], c[2], c[3]
        c = min(comps, key=lambda c: abs(c[0] - s_hit))
        return c[0], c[1], c[2], c[3]

    def meets(self, t_until: float) -> list[int]:
        """Obstacle indices whose predicted motion meets the route before ``t_until``."""
        hit = (self.cnt >= 3) & (self.bb[:, 1] < t_until)
        return sorted({self.obstacles[int(k)] for k in self.obs_of[hit]})

    def earliest_start(self, s_w: float, s_out: float, t_arr: float,
                       v: float) -> tuple[float, list[int]]:
        """Earliest start time >= ``t_arr`` of a crossing of ``[s_w, s_out]`` at speed ``v``
        outside every forbidden start window.

        Returns ``(t, ks)``: ``t`` is ``inf`` when it would be never, and then ``ks`` lists
        the positions in :attr:`obstacles` of the obstacles that cover the stretch for good
        (their forbidden region over the stretch lasts to the horizon), in the order they
        get there; else ``ks`` is empty."""
        if len(self.cnt) == 0 or s_out <= s_w:
            return t_arr, []
        win = _start_windows(self.polys, self.cnt, self.bb, float(s_w), float(s_out),
                             float(s_w), 1.0 / v, self.maxv)
        ok = np.flatnonzero(~np.isnan(win[:, 0]))
        ok = ok[np.argsort(win[ok, 0], kind="stable")]
        lasting = win[ok, 2] >= self.t_hi - 1.0  # regions lasting to the horizon
        t = t_arr
        for q, last in zip(ok, lasting, strict=True):
            lo, hi = win[q, 0], win[q, 1]
            if lo >= t:
                break
            if hi > t:
                if last:
                    ks = dict.fromkeys(int(self.obs_of[r]) for r in ok[lasting])
                    return math.inf, list(ks)
                t = hi
        return float(t), []


def _slack(ctx: DynamicContext, ob: Sensed, vref: float) -> float:
    return ctx.period * (ob.speed + vref)


def _in_slack_ring(ctx: DynamicContext, pos, known: list[Sensed], t0: float) -> set[int]:
    """Obstacles whose slack ring already holds the robot at ``pos``: they are taken without
    slack, so the robot may move out of the ring."""
    plain = set()
    vref = max((o.speed for o in known), default=0.0)
    for o in known:
        n, c = ctx.hull_hp(o, _slack(ctx, o, vref))
        if np.all(n @ (pos - o.position(t0)) < c - ctx.tol):
            plain.add(o.index)
    return plain


def forbidden_map(ctx: DynamicContext, route: Route, known: list[Sensed], t0: float,
                  plain: set[int] | None = None) -> ForbiddenMap:
    """Forbidden (s, t) polygons of ``route`` (starting at time ``t0``) against ``known``.

    ``plain`` names obstacles for which the sensing slack is not added (the robot is already
    inside the slack ring and must be allowed to move out of it).
    """
    plain = plain or set()
    key = tuple((o.index, o.t, *np.asarray(o.q).tolist(), *np.asarray(o.v).tolist(),
                 o.index in plain) for o in known)
    cached = ctx._obs_cache
    if cached is None or cached[0] != key:
        vref = max((o.speed for o in known), default=0.0)
        hp = [ctx.hull_hp(o, 0.0 if o.index in plain else _slack(ctx, o, vref)) for o in known]
        if known:
            HN = np.ascontiguousarray(np.concatenate([n for n, _ in hp]))
            HC = np.ascontiguousarray(np.concatenate([c for _, c in hp]))
            HOFF = np.zeros(len(known) + 1, dtype=np.int64)
            HOFF[1:] = np.cumsum([len(c) for _, c in hp])
            Q = np.ascontiguousarray([o.q for o in known], dtype=float)
            V = np.ascontiguousarray([o.v for o in known], dtype=float)
            TS = np.ascontiguousarray([o.t for o in known], dtype=float)
            maxv = 4 + int(max(len(c) for _, c in hp)) + 4
            arrays = (HN, HC, HOFF, Q, V, TS, maxv)
        else:
            arrays = None
        cached = (key, hp, arrays)
        ctx._obs_cache = cached
    _, hp, arrays = cached
    A, U, S, L = route.segments()
    nobs = len(known)
    t_hi = t0 + ctx.horizon
    if nobs == 0 or len(L) == 0:
        z = np.zeros((0, 4, 2))
        return ForbiddenMap(route, [o.index for o in known], hp, z,
                            np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros(0, np.int64),
                            t0, t_hi, 4)
    HN, HC, HOFF, Q, V, TS, maxv = arrays
    polys, cnt, bb = _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, float(t0), float(t_hi),
                                maxv, SEG_EXT)
    obs_of = np.tile(np.arange(nobs, dtype=np.int64), len(L))
    return ForbiddenMap(route, [o.index for o in known], hp, polys, cnt, bb, obs_of,
                        t0, t_hi, maxv)


# --------------------------------------------------------------------------------------
# Decisions


@dataclass
class Decision:
    """The outcome of one W/A C decision.

    Attributes
    ----------
    kind : str
        ``cruise``, ``accelerate``, ``wait``, ``maneuver`` or ``blocked``.
    route : Route
        The route to follow (a detour plus the rest of the global path after a maneuver).
    knots : ndarray (p, 2)
        The schedule as (s, t) knots along ``route`` (straight, constant speed between knots).
    obstacle : int or None
        The obstacle (index in ``dynamic_obstacles``) the decision is about.
    speed : float
        The top speed of the schedule's first stretch (the accelerated speed, or cruise).
    until : float
        Time of the next planned decision point (end of a wait, of an acceleration, of the trap
        wait); ``inf`` when none.
    events : list of dict
        Events to log when this decision is new (without their ``t``).
    meets : list of int
        Obstacles whose predicted motion meets the remaining route.
    reason : str
        Why, when ``blocked``.
    standing : bool
        True when the schedule starts with a wait at the current place.
    """

    kind: str
    route: Route
    knots: np.ndarray
    obstacle: int | None = None
    speed: float = 0.0
    until: float = math.inf
    events: list[dict] = field(default_factory=list)
    meets: list[int] = field(default_factory=list)
    reason: str = ""
    standing: bool = False
    wait_at: np.ndarray | None = None

    def signature(self) -> tuple:
        """What identifies the decision for the event log (a repeat is not logged again)."""
        w = None if self.wait_at is None else tuple(np.round(self.wait_at, 6))
        return (self.kind, self.obstacle, round(self.speed, 6), w,
                tuple(np.round(self.route.points[-min(3, len(self.route.points)):], 6).ravel()))


def _pt(p) -> list[float]:
    return [float(p[0]), float(p[1])]


def _cruise_tail(knots: list[tuple[float, float]], L: float, v: float) -> np.ndarray:
    s, t = knots[-1]
    if L > s + 1e-12:
        knots.append((L, t + (L - s) / v))
    return np.asarray(knots, dtype=float)


def decide(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
           allow_maneuver: bool = True) -> Decision:
    """One W/A C decision at time ``t0`` for a robot at ``route.points[0]``.

    Parameters
    ----------
    ctx : DynamicContext
    t0 : float
        Current time.
    route : Route
        Remaining route (first point = robot position).
    known : list of Sensed
        The sensed obstacles (their predictions).
    allow_maneuver : bool
        False inside a maneuver (its detour is planned with wait/accelerate only).

    Returns
    -------
    Decision
    """
    vc = ctx.speed
    Lr = route.length
    pos = route.points[0]
    plain = _in_slack_ring(ctx, pos, known, t0)
    fm = forbidden_map(ctx, route, known, t0, plain)
    meets = fm.meets(t0 + 2.0 * Lr / vc + 60.0)
    cruise = _cruise_tail([(0.0, t0)], Lr, vc)
    th, sh, kh = fm.first_hit(cruise)
    if kh < 0:
        return Decision("cruise", route, cruise, speed=vc, meets=meets)
    j = fm.obstacles[kh]
    s_in, s_out, t_a, t_b = fm.stretch(kh, sh)
    conflict = {"kind": "collision_predicted", "obstacle": j, "at": _pt(route.point_at(sh)),
                "interval": [float(t_a), float(t_b) if t_b < fm.t_hi - 1 else math.inf]}
    # 4. accelerate
    speeds = ctx.speeds()
    i_ok = _first_speed(speeds, float(s_out), float(Lr), float(t0), vc, fm.polys, fm.cnt,
                        fm.bb, fm.obs_of, ST_TOL) if len(speeds) and len(fm.cnt) else -1
    if i_ok >= 0:
        v = float(speeds[i_ok])
        t_end = t0 + s_out / v
        knots = _cruise_tail([(0.0, t0), (s_out, t_end)], Lr, vc)
        ev = {"kind": "accelerate", "obstacle": j, "speed": v,
              "from": _pt(pos), "to": _pt(route.point_at(s_out))}
        return Decision("accelerate", route, knots, obstacle=j, speed=v,
                        until=t_end, events=[conflict, ev], meets=meets)
    # 4'. wait (before the band, or here)
    trapped_reason = ""
    stopped_trap = False
    threats: list[int] = []
    found: list[bool] = []  # whether some detour exists geometrically
    tried: set[int] = set()  # obstacles a detour round which was sought (and failed)
    around = kh  # the obstacle to go round when trapped

    def trap_time(k: int) -> float:
        """When obstacle position ``k`` has stood ``trap_wait``, counted from the first
        sensing that saw it standing."""
        b = known[k]
        return (b.t if b.stopped_since is None else b.stopped_since) + ctx.trap_wait

    candidates = []
    if s_in - ctx.backoff > 0.5 * ctx.backoff:  # else the robot is already there
        candidates.append(s_in - ctx.backoff)
    candidates.append(0.0)
    for s_w in candidates:
        t_arr = t0 + s_w / vc
        if s_w > 0:
            t1, _, k1 = fm.first_hit(np.array([[0.0, t0], [s_w, t_arr]]))
            if k1 >= 0:
                continue
        t_w, ks = fm.earliest_start(s_w, s_out, t_arr, vc)
        here = s_w == 0.0
        if math.isinf(t_w):
            # the obstacles that cover the stretch for good (not only the first met)
            moving = [k for k in ks if not known[k].stopped]
            if moving:
                around = moving[0]
                trapped_reason = f"obstacle {fm.obstacles[around]} covers the path for good"
                continue
            # the one whose trap clock runs out first is the trap (on a tie, the one met first)
            around = min(ks, key=lambda k: (trap_time(k), k != kh))
            t_trap = trap_time(around)
            jb = fm.obstacles[around]
            if t0 >= t_trap - 1e-9:
                trapped_reason = (f"obstacle {jb} stopped on the path, still there after "
                                  f"{ctx.trap_wait:g} s")
                if here:
                    stopped_trap = True
                    break
                if allow_maneuver and around not in tried:
                    # trapped before the waiting place: go round it from here
                    tried.add(around)
                    d = _maneuver(ctx, t0, route, known, around, fm, found)
                    if d is not None:
                        return _with_conflict(d, conflict, meets)
                # no detour from here yet: go to the waiting place and try again there
                t_stop, until = t_arr + ctx.trap_wait, t_arr
            else:
                # wait there until the clock runs out (decide again then, on the way if the
                # clock runs out first)
                t_stop, until = max(t_arr, t_trap), t_trap
            knots = np.array([[0.0, t0], [s_w, t_arr], [s_w, t_stop]]) if s_w > 0 else \
                np.array([[0.0, t0], [0.0, t_stop]])
            # the place must stay safe a while after the trap wait too, or there will be no
            # time left to get away when the wait is over
            check = knots.copy()
            check[-1, 1] += max(3.0, 10 * ctx.period)
            t1, _, k1 = fm.first_hit(check)
            if k1 >= 0:
                trapped_reason = f"obstacle {fm.obstacles[k1]} threatens the waiting place"
                threats.append(k1)
                continue
            at = route.point_at(s_w)
            evs = [conflict]
            if t_stop > t_arr + 1e-9:
                evs.append({"kind": "wait", "obstacle": jb, "duration": float(t_stop - t_arr),
                            "at": _pt(at)})
            return Decision("wait", route, knots, obstacle=jb, speed=vc, until=until,
                            events=evs, meets=meets, standing=here, wait_at=at)
        t_w, k1 = _settle(fm, s_w, s_out, t0, t_arr, t_w, vc)
        if t_w is None:
            trapped_reason = f"no safe waiting place before obstacle {j}"
            if k1 >= 0:
                trapped_reason = f"obstacle {fm.obstacles[k1]} threatens the waiting place"
                threats.append(k1)
            continue
        pre = [(0.0, t0)] if s_w == 0 else [(0.0, t0), (s_w, t_arr)]
        knots = _cruise_tail(pre + [(s_w, t_w)], Lr, vc)
        at = route.point_at(s_w)
        ev = {"kind": "wait", "obstacle": j, "duration": float(t_w - t_arr), "at": _pt(at)}
        return Decision("wait", route, knots, obstacle=j, speed=vc, until=t_w,
                        events=[conflict, ev], meets=meets, standing=here, wait_at=at)
    # 5. trapped: maneuver
    if allow_maneuver:
        for k in dict.fromkeys([around, kh, *threats]):
            d = None if k in tried else _maneuver(ctx, t0, route, known, k, fm, found)
            if d is not None:
                return _with_conflict(d, conflict, meets)
        if stopped_trap and not found:
            # Stepping aside does not help against an obstacle that stays on the path.
            stand = np.array([[0.0, t0], [0.0, t0 + ctx.trap_wait]])
            if fm.first_hit(stand)[2] < 0:
                reason = trapped_reason + " and no detour around it exists"
                return Decision("blocked", route, np.array([[0.0, t0]]), obstacle=j,
                                meets=meets, reason=reason,
                                events=[conflict, {"kind": "blocked", "reason": reason}])
        # Against an obstacle that stays on the path, keep standing (and try the detour again
        # at the next decision) while that is safe; step aside only when it is not.
        look = max(3.0, 10 * ctx.period)
        hold_safe = fm.first_hit(np.array([[0.0, t0], [0.0, t0 + look]]))[2] < 0
        d = None if (stopped_trap and hold_safe) else _evade(ctx, t0, route, known, j)
        if d is not None:
            return _with_conflict(d, conflict, meets)
    reason = trapped_reason or f"no safe way past obstacle {j}"
    # Last resort: stand here for one sensing period if that is safe, and decide again.
    hold = np.array([[0.0, t0], [0.0, t0 + ctx.period]])
    t1, _, k1 = fm.first_hit(hold)
    if k1 < 0:
        ev = {"kind": "wait", "obstacle": j, "duration": float(ctx.period), "at": _pt(pos)}
        return Decision("wait", route, hold, obstacle=j, speed=vc, until=t0 + ctx.period,
                        events=[conflict, ev], meets=meets, standing=True, wait_at=pos,
                        reason=reason)
    return Decision("blocked", route, np.array([[0.0, t0]]), obstacle=j, meets=meets,
                    reason=reason + "; no safe place to stand",
                    events=[conflict, {"kind": "blocked", "reason": reason}])


def _with_conflict(d: Decision, conflict: dict, meets: list[int]) -> Decision:
    """A maneuver decision with the conflict that led to it logged first, and the obstacles
    met by the route it leaves counted too."""
    d.events.insert(0, conflict)
    d.meets = sorted(set(d.meets) | set(meets))
    return d


def _settle(fm: ForbiddenMap, s_w, s_out, t0, t_arr, t_w, vc) -> tuple[float | None, int]:
    """Check the wait-then-cross schedule exactly; nudge ``t_w`` over rounding.

    Returns ``(t_w, -1)``, or ``(None, k)`` when unsafe (``k`` the obstacle position that
    threatens the waiting place, -1 if none does)."""
    for _ in range(4):
        pre = [(0.0, t0)] if s_w == 0 else [(0.0, t0), (s_w, t_arr)]
        knots = np.asarray(pre + [(s_w, t_w), (s_out, t_w + (s_out - s_w) / vc)])
        t1, s1, k1 = fm.first_hit(knots)
        if k1 < 0:
            return t_w, -1
        if t1 < t_w - 1e-9:  # standing there (or getting there) is not safe
            return None, (k1 if t1 >= t_arr - 1e-9 else -1)
        nxt, _ = fm.earliest_start(s_w, s_out, t_w + 1e-6, vc)
        if math.isinf(nxt):
            return None, -1
        t_w = nxt + 1e-7
    return None, -1


def _inside(p, poly, tol) -> bool:
    return bool(obstacles_containing(p, [poly], tol))


def _push_out(poly: np.ndarray, eps: float) -> np.ndarray:
    """Vertices of a convex polygon pushed radially outward by ``eps`` (really outside)."""
    c = poly.mean(axis=0)
    d = poly - c
    n = np.hypot(d[:, 0], d[:, 1])[:, None]
    return poly + eps * d / np.where(n > 0, n, 1.0)


def _maneuver(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed], kh: int,
              fm: ForbiddenMap, found: list[bool]) -> Decision | None:
    """Detour around obstacle ``known[kh]``: local Dijkstra, then wait/accelerate on it.

    Appends True to ``found`` when a detour exists geometrically (even if its timing against
    the moving obstacles fails now)."""
    ob = known[kh]
    pos = route.points[0]
    hull = fm.hull(kh)
    here = ob.position(t0)
    shapes = [hull + here]
    if not ob.stopped:
        for h in (2.0, 5.0, 10.0):
            shapes.append(convex_hull(np.vstack([hull + here, hull + ob.position(t0 + h)])))
    xmin, ymin, xmax, ymax = ctx.world
    radius = 2.0 * max(np.ptp(hull[:, 0]), np.ptp(hull[:, 1])) + 4.0 * ctx.margin + 20.0
    # other obstacles standing still nearby are obstacles of the local graph too (two of them
    # side by side make one wall), unless the robot is already in one's enlarged shape
    others = []
    for k, b in enumerate(known):
        if k == kh or not b.stopped:
            continue
        poly = fm.hull(k) + b.position(t0)
        c = poly.mean(axis=0)
        reach = radius + float(np.max(np.hypot(*(poly - c).T)))
        if (math.dist(c, pos) <= reach or math.dist(c, here) <= reach) and \
                not _inside(pos, poly, ctx.tol):
            others.append(poly)
    for shape in shapes:
        if _inside(pos, shape, ctx.tol):
            continue
        detour = _local_dijkstra(ctx, pos, route, [shape, *others], radius, xmin, ymin, xmax,
                                 ymax)
        if detour is None:
            continue
        path, rejoin = detour
        found.append(True)
        new = Route(path, rejoin=rejoin)
        d = decide(ctx, t0, new, known, allow_maneuver=False)
        if d.kind in ("blocked",) or (d.kind == "wait" and math.isinf(d.until)):
            continue
        if d.kind == "wait" and d.reason:
            continue
        n_detour = int(np.flatnonzero(np.all(np.isclose(new.points, rejoin), axis=1))[0]) + 1
        ev = {"kind": "maneuver", "obstacle": ob.index,
              "path": [_pt(p) for p in new.points[:n_detour]]}
        d.events = [ev] + [e for e in d.events if e["kind"] != "collision_predicted"]
        kind = "maneuver"
        return Decision(kind, new, d.knots, obstacle=ob.index, speed=d.speed, until=d.until,
                        events=d.events, meets=d.meets, standing=d.standing, wait_at=d.wait_at)
    return None


def _local_dijkstra(ctx, pos, route: Route, shapes, radius, xmin, ymin, xmax, ymax):
    """Shortest detour from ``pos`` around the convex ``shapes`` (the first one the obstacle
    to go round) to a later route vertex, or None."""
    tol = ctx.tol
    ring = np.vstack([_push_out(p, ctx.backoff) for p in shapes])
    sn = ctx.static_nodes
    centre = shapes[0].mean(axis=0)
    if len(sn):
        close = (np.hypot(*(sn - pos).T) <= radius) | (np.hypot(*(sn - centre).T) <= radius)
        near = sn[close]
    else:
        near = np.zeros((0, 2))
    cand = np.vstack([ring, near]) if len(near) else ring
    inw = (cand[:, 0] >= xmin) & (cand[:, 0] <= xmax) & (cand[:, 1] >= ymin) & \
        (cand[:, 1] <= ymax)
    cand = cand[inw]
    ob_packed = pack_polygons(shapes)
    if len(cand):
        bad = points_strictly_inside(cand, ob_packed, tol).any(axis=1)
        if ctx.static_packed.count:
            bad |= points_strictly_inside(cand, ctx.static_packed, tol).any(axis=1)
        cand = cand[~bad]
    # Rejoin candidates: route vertices after which the route stays clear of the shape.
    rv = route.points[1:]
    nseg = len(rv)
    seg_free = segments_free(route.points[:-1], route.points[1:], ob_packed, tol)
    ok_after = np.zeros(nseg, dtype=bool)
    clear = True
    for i in range(nseg - 1, -1, -1):
        # vertex rv[i] is valid when all segments after it are free (segment i+1 onward)
        ok_after[i] = clear and not points_strictly_inside(rv[i:i + 1], ob_packed, tol).any()
        clear = clear and bool(seg_free[i])
    remaining = route.length - route.S[1:]
    nodes = np.vstack([pos[None, :], cand, rv])
    n = len(nodes)
    ii, jj = np.triu_indices(n, 1)
    P, Qp = nodes[ii], nodes[jj]
    free = segments_free(P, Qp, ob_packed, tol)
    if ctx.static_packed.count:
        sel = np.flatnonzero(free)
        free[sel] = segments_free(P[sel], Qp[sel], ctx.static_packed, tol)
    w = np.hypot(*(P - Qp).T)
    w = np.where(w > 0, w, 1e-12)
    m = csr_matrix((w[free], (ii[free], jj[free])), shape=(n, n))
    dist, pred = dijkstra(m, directed=False, indices=0, return_predecessors=True)
    base = 1 + len(cand)
    best, bi = math.inf, -1
    for i in range(nseg):
        if not ok_after[i]:
            continue
        c = dist[base + i] + remaining[i]
        if c < best - 1e-12:
            best, bi = c, i
    if bi < 0 or not math.isfinite(best):
        return None
    walk = [base + bi]
    while walk[-1] != 0:
        p = int(pred[walk[-1]])
        if p < 0:
            return None
        walk.append(p)
    walk = walk[::-1]
    path = np.vstack([nodes[walk], rv[bi + 1:]])
    return path, rv[bi]


def _evade(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
           j: int) -> Decision | None:
    """Last-resort maneuver: step aside (static-free, inside the world) at top speed to the
    nearby place that stays safe longest, stand there, and decide again from there."""
    pos = route.points[0]
    xmin, ymin, xmax, ymax = ctx.world
    vmax = ctx.max_speed
    ang = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    dirs = np.column_stack([np.cos(ang), np.sin(ang)])
    unit = max(ctx.margin, 1.0)
    cand = np.concatenate([pos + dirs * d for d in (1.0 * unit, 2.5 * unit, 5.0 * unit)])
    inw = (cand[:, 0] > xmin) & (cand[:, 0] < xmax) & (cand[:, 1] > ymin) & (cand[:, 1] < ymax)
    cand = cand[inw]
    if not len(cand):
        return None
    P = np.repeat(pos[None, :], len(cand), axis=0)
    free = segments_free(P, cand, ctx.static_packed, ctx.tol)
    nxt = route.points[1] if len(route.points) > 1 else pos
    back = segments_free(cand, np.repeat(nxt[None, :], len(cand), axis=0), ctx.static_packed,
                         ctx.tol)
    best = None
    plain = _in_slack_ring(ctx, pos, known, t0)
    for i in np.flatnonzero(free):
        e = cand[i]
        pts = [pos, e, *route.points[1:]] if back[i] else [pos, e, *route.points]
        r = Route(pts)
        d = float(np.hypot(*(e - pos)))
        fm = forbidden_map(ctx, r, known, t0, plain)
        t_arr = t0 + d / vmax
        far = t_arr + 10.0
        th, _, kh = fm.first_hit(np.array([[0.0, t0], [d, t_arr], [d, far]]))
        if kh >= 0 and th <= t_arr + 2 * ctx.period:
            continue
        safe = min(th, far) - t_arr
        score = safe - 0.01 * d
        if best is None or score > best[0]:
            best = (score, r, d, t_arr, safe)
    if best is None:
        return None
    _, r, d, t_arr, safe = best
    t_stop = t_arr + max(ctx.period, 0.5 * safe)
    knots = np.array([[0.0, t0], [d, t_arr], [d, t_stop]])
    e = r.points[1]
    ev = [{"kind": "maneuver", "obstacle": j, "path": [_pt(pos), _pt(e)]},
          {"kind": "accelerate", "obstacle": j, "speed": float(vmax), "from": _pt(pos),
           "to": _pt(e)},
          {"kind": "wait", "obstacle": j, "duration": float(t_stop - t_arr), "at": _pt(e)}]
    return Decision("maneuver", r, knots, obstacle=j, speed=vmax, until=t_stop, events=ev,
                    wait_at=e)
