"""The forbidden map of a route: the (s, t) polygons where the robot would be inside a
sensed obstacle's enlarged, slack-grown shape, under constant-velocity prediction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..geometry.convex import offset_vertices
from ._kernels import SEG_EXT, ST_TOL, _first_hit, _forbidden, _start_windows
from .context import DynamicContext
from .route import Route, Sensed

__all__ = ["ForbiddenMap", "first_hits", "forbidden_map"]


@dataclass
class ForbiddenMap:
    """The forbidden (s, t) polygons of a route against the sensed obstacles."""

    route: Route
    obstacles: list[int]
    hp: Sequence[tuple[np.ndarray, np.ndarray]]
    polys: np.ndarray
    cnt: np.ndarray
    bb: np.ndarray
    obs_of: np.ndarray
    t0: float
    t_hi: float
    maxv: int
    #: what the decision made with this map keeps for its later steps (the maneuvers'
    #: standing obstacles, shared segment tests and failed detours,
    #: :mod:`gwac.online.maneuver`); a map belongs to one decision
    scratch: dict = field(default_factory=dict, repr=False, compare=False)

    def hull(self, k: int) -> np.ndarray:
        """Vertices of the shape used for obstacle position ``k``, around its reference.

        Parameters
        ----------
        k : int
            Position in :attr:`obstacles` (not the scenario's obstacle index).

        Returns
        -------
        numpy.ndarray, shape (e, 2)
            Counter-clockwise vertices of its enlarged convex hull grown by the slack it was
            mapped with (see :meth:`DynamicContext.hull_hp`).
        """
        if isinstance(self.hp, _HullSet):
            return self.hp.vertices(k)
        return offset_vertices(*self.hp[k])

    def first_hit(self, knots: np.ndarray) -> tuple[float, float, int]:
        """Earliest conflict ``(t, s, k)`` of a schedule; ``k`` is a position in
        :attr:`obstacles` (-1 when safe).

        Parameters
        ----------
        knots : array_like, shape (m, 2)
            The schedule as rows ``(s, t)``, arc length along :attr:`route` and time, in
            time order, straight between rows.

        Returns
        -------
        t, s : float
            Time and arc length where the schedule first enters a forbidden polygon;
            ``inf`` and ``nan`` when it never does (or has fewer than 2 rows).
        k : int
            Position in :attr:`obstacles` of the obstacle entered, -1 when safe.
        """
        if len(self.cnt) == 0 or len(knots) < 2:
            return math.inf, math.nan, -1
        k = np.ascontiguousarray(knots, dtype=float)
        t, s, o = _first_hit(k[:, 0], k[:, 1], self.polys, self.cnt, self.bb, self.obs_of,
                             ST_TOL)
        return float(t), float(s), int(o)

    def stretch(self, k: int, s_hit: float) -> tuple[float, float, float, float]:
        """``(s_in, s_out, t_a, t_b)``: the connected forbidden region of obstacle position
        ``k`` containing arc length ``s_hit``; its s-extent and time extent.

        Parameters
        ----------
        k : int
            Position in :attr:`obstacles`.
        s_hit : float
            Arc length along :attr:`route` (e.g. from :meth:`first_hit`).

        Returns
        -------
        tuple of float
            The extents of the union of ``k``'s polygons whose s-ranges chain together
            (bounding boxes, s-ranges touching within 1e-9) around ``s_hit``; when none
            contains ``s_hit``, the one starting nearest to it; ``(s_hit, s_hit, t0, t0)``
            when ``k`` has no polygon.
        """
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
        """Obstacle indices whose predicted motion meets the route before ``t_until``.

        Parameters
        ----------
        t_until : float
            Time, s: an obstacle counts when one of its forbidden polygons begins before it.

        Returns
        -------
        list of int
            Indices in ``scenario.dynamic_obstacles`` (values of :attr:`obstacles`), sorted.
        """
        hit = (self.cnt >= 3) & (self.bb[:, 1] < t_until)
        return sorted({self.obstacles[int(k)] for k in np.unique(self.obs_of[hit])})

    def earliest_start(self, s_w: float, s_out: float, t_arr: float,
                       v: float) -> tuple[float, list[int]]:
        """Earliest start time >= ``t_arr`` of a crossing of ``[s_w, s_out]`` at speed ``v``
        outside every forbidden start window.

        Returns ``(t, ks)``: ``t`` is ``inf`` when it would be never, and then ``ks`` lists
        the positions in :attr:`obstacles` of the obstacles that cover the stretch for good
        (their forbidden region over the stretch lasts to the horizon), in the order they
        get there; else ``ks`` is empty.

        Parameters
        ----------
        s_w, s_out : float
            The stretch of arc length along :attr:`route` to cross, from ``s_w`` to
            ``s_out``; when ``s_out <= s_w`` (or nothing is mapped) ``(t_arr, [])`` is
            returned.
        t_arr : float
            The earliest time the robot can be at ``s_w``.
        v : float
            The crossing speed, m/s (> 0).
        """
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


class _HullSet(Sequence):
    """``hp[k]``: the half-planes ``(n, c)`` of the obstacle at position ``k``, slack
    included, read from the packed arrays (made on demand); their vertices are cached in
    ``verts`` by (obstacle index, slack)."""

    def __init__(self, HN, HC, HOFF, index=(), slack=(), verts=None):
        self._n, self._c, self._off = HN, HC, HOFF
        self._index, self._slack = index, slack
        self._verts: dict = {} if verts is None else verts

    def __len__(self) -> int:
        return len(self._off) - 1

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        if k < 0:
            k += len(self)
        if not 0 <= k < len(self):
            raise IndexError(k)
        a, b = self._off[k], self._off[k + 1]
        return self._n[a:b], self._c[a:b]

    def vertices(self, k: int) -> np.ndarray:
        key = (self._index[k], float(self._slack[k]))
        v = self._verts.get(key)
        if v is None:
            v = offset_vertices(*self[k])
            if len(self._verts) > 100_000:
                self._verts.clear()
            self._verts[key] = v
        return v.copy()


class _Cache:
    """What :func:`forbidden_map` and :func:`_in_slack_ring` keep on the context between
    calls (in ``ctx._obs_cache``).

    The enlarged hulls (without slack) of the obstacles met so far, packed by obstacle index;
    the arrays of the last list of sensed obstacles (recognised by the identity of its
    :class:`Sensed` objects, which are kept alive here so that no identity is reused while
    cached: a sensing that brings news makes new objects, and nothing changes a
    :class:`Sensed` in place); the arrays of the last map's obstacle set (such a list and
    its ``plain`` set).
    """

    def __init__(self):
        self.where: dict[int, int] = {}
        self.t_start = np.zeros(0, np.int64)
        self.t_count = np.zeros(0, np.int64)
        self.t_r0 = np.zeros(0)
        self.t_r1 = np.zeros(0)
        self.rowof: dict[int, int] = {}
        self.N = np.zeros((0, 2))
        self.C = np.zeros(0)
        self.base_key = None
        self.base = None
        self.edges = None
        self.reach = None
        self.refs: list[Sensed] = []
        self.fm_key = None
        self.fm = None
        self.fm_refs: list[Sensed] = []
        self.verts: dict = {}

    def hulls(self, ctx: DynamicContext, known: list[Sensed]) -> None:
        """Pack the hulls of obstacles not seen before, with their reach: the hull grown by
        slack ``d`` lies within ``r0 + d * r1`` of the reference point (tables by obstacle
        index: first packed row, edge count, r0, r1)."""
        new = [i for i in dict.fromkeys(o.index for o in known) if i not in self.where]
        if not new:
            return
        by_index = {o.index: o for o in known}
        size = len(self.C)
        top = max(max(new) + 1, len(self.t_start))
        grow = top - len(self.t_start)
        if grow > 0:
            self.t_start = np.concatenate([self.t_start, np.zeros(grow, np.int64)])
            self.t_count = np.concatenate([self.t_count, np.zeros(grow, np.int64)])
            self.t_r0 = np.concatenate([self.t_r0, np.full(grow, math.inf)])
            self.t_r1 = np.concatenate([self.t_r1, np.full(grow, math.inf)])
        parts_n, parts_c = [self.N], [self.C]
        for i in new:
            n, c = ctx.hull_hp(by_index[i], 0.0)
            self.where[i] = size
            self.t_start[i], self.t_count[i] = size, len(c)
            self.t_r0[i], self.t_r1[i] = _reach(n, c)
            parts_n.append(n)
            parts_c.append(c)
            size += len(c)
        self.N = np.concatenate(parts_n)
        self.C = np.concatenate(parts_c)

    def arrays(self, ctx: DynamicContext, known: list[Sensed]):
        """``(rows, counts, own, speeds, vref, Q, V, TS)`` of the list ``known``: the packed
        rows of their hull edges, edge counts, the position in ``known`` of each edge, the
        obstacles' speeds, the fastest one, their sensed positions, velocities and times.

        Rebuilt when ``known`` holds other objects than last time; the rows of the objects
        that were already there are copied from the previous arrays."""
        key = tuple(map(id, known))
        if key == self.base_key:
            return self.base
        n = len(known)
        prev = np.fromiter((self.rowof.get(i, -1) for i in key), dtype=np.int64, count=n)
        fresh = np.flatnonzero(prev < 0)
        self.hulls(ctx, [known[i] for i in fresh])
        idx = np.fromiter((o.index for o in known), dtype=np.int64, count=n)
        starts, counts = self.t_start[idx], self.t_count[idx]
        self.reach = (self.t_r0[idx], self.t_r1[idx])
        own = np.repeat(np.arange(n, dtype=np.int64), counts)
        first = np.zeros(n, dtype=np.int64)
        first[1:] = np.cumsum(counts)[:-1]
        rows = starts[own] + (np.arange(len(own), dtype=np.int64) - first[own])
        speeds, Q, V, TS = np.empty(n), np.empty((n, 2)), np.empty((n, 2)), np.empty(n)
        have = np.flatnonzero(prev >= 0)
        if len(have):
            _, _, _, speeds0, _, Q0, V0, TS0 = self.base
            p = prev[have]
            speeds[have], Q[have], V[have], TS[have] = speeds0[p], Q0[p], V0[p], TS0[p]
        if len(fresh):
            new = [known[i] for i in fresh]
            speeds[fresh] = [o.speed for o in new]
            Q[fresh] = np.array([o.q for o in new], dtype=float).reshape(-1, 2)
            V[fresh] = np.array([o.v for o in new], dtype=float).reshape(-1, 2)
            TS[fresh] = [o.t for o in new]
        vref = float(speeds.max()) if n else 0.0
        self.base = (rows, counts, own, speeds, vref, Q, V, TS)
        self.edges = (self.N[rows], self.C[rows])
        self.base_key = key
        self.refs = list(known)
        self.rowof = dict(zip(key, range(n), strict=True))
        return self.base


def _reach(n: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """``(r0, r1)``: the hull ``n . x <= c + d`` (CCW edges, d >= 0) lies within
    ``r0 + d * r1`` of the origin; ``inf`` when that cannot be told (fewer than 3 edges, a
    vertex that is not a left turn, non-finite values)."""
    if len(c) < 3:
        return math.inf, math.inf
    n0 = np.roll(n, 1, axis=0)
    if not np.all(n0[:, 0] * n[:, 1] - n0[:, 1] * n[:, 0] > 1e-9):
        return math.inf, math.inf
    v0 = offset_vertices(n, c)
    if not np.all(n @ v0.T <= c[:, None] + 1e-9 * (1.0 + np.abs(c[:, None]))):
        return math.inf, math.inf  # not the polygon of its consecutive edges
    w = offset_vertices(n, c + 1.0) - v0  # how far each vertex moves per unit of slack
    r0 = float(np.max(np.hypot(v0[:, 0], v0[:, 1])))
    r1 = float(np.max(np.hypot(w[:, 0], w[:, 1])))
    if not (math.isfinite(r0) and math.isfinite(r1)):
        return math.inf, math.inf
    return r0, r1


def _cache(ctx: DynamicContext) -> _Cache:
    c = ctx._obs_cache
    if not isinstance(c, _Cache):
        c = _Cache()
        ctx._obs_cache = c
    return c


def _in_slack_ring(ctx: DynamicContext, pos, known: list[Sensed], t0: float) -> set[int]:
    """Obstacles whose slack ring already holds the robot at ``pos``: they are taken without
    slack, so the robot may move out of the ring.

    All obstacles at once; an obstacle whose test is within rounding of an edge is decided
    by the exact per-obstacle product ``n @ (pos - position)``."""
    if not known:
        return set()
    cache = _cache(ctx)
    rows, counts, own, speeds, vref, Q, V, TS = cache.arrays(ctx, known)
    slack = ctx.period * (speeds + vref)
    X = pos - (Q + V * (t0 - TS)[:, None])
    Xe = X[own]
    HN, HC = cache.edges
    lim = (HC + slack[own]) - ctx.tol
    margin = lim - (HN[:, 0] * Xe[:, 0] + HN[:, 1] * Xe[:, 1])
    band = 1e-12 * (1.0 + np.abs(Xe).sum(axis=1) + np.abs(lim))
    n = len(known)
    inside = np.bincount(own, weights=margin > band, minlength=n) == counts
    outside = np.bincount(own, weights=margin < -band, minlength=n) > 0
    plain = {known[k].index for k in np.flatnonzero(inside)}
    for k in np.flatnonzero(~inside & ~outside):  # within rounding: as a single obstacle
        o = known[k]
        nk, ck = ctx.hull_hp(o, _slack(ctx, o, vref))
        if np.all(nk @ (pos - o.position(t0)) < ck - ctx.tol):
            plain.add(o.index)
    return plain


def forbidden_map(ctx: DynamicContext, route: Route, known: list[Sensed], t0: float,
                  plain: set[int] | None = None) -> ForbiddenMap:
    """Forbidden (s, t) polygons of ``route`` (starting at time ``t0``) against ``known``.

    ``plain`` names obstacles for which the sensing slack is not added (the robot is already
    inside the slack ring and must be allowed to move out of it).

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed settings (margin, sensing period, horizon); it also caches the
        obstacles' half-planes between calls with the same ``known`` and ``plain``.
    route : Route
        The route, its arc length 0 at time ``t0``.
    known : list of Sensed
        The sensed obstacles, each predicted to keep its sensed velocity.
    t0 : float
        The time the robot is at the route's start, s; polygons cover
        ``[t0, t0 + ctx.horizon]``.
    plain : set of int, optional
        Obstacle indices (``Sensed.index``) mapped without the sensing slack; default none.

    Returns
    -------
    ForbiddenMap
        Only the non-empty polygons are kept (segment by segment, in the order of
        ``known``); an obstacle whose predicted path stays out of reach of a segment is not
        mapped there.
    """
    hp, arrays, index = _mapped(ctx, known, plain or set())
    A, U, S, L = route.segments()
    t_hi = t0 + ctx.horizon
    obstacles = list(index)
    if not known or len(L) == 0:
        z = np.zeros((0, 4, 2))
        return ForbiddenMap(route, obstacles, hp, z, np.zeros(0, np.int64), np.zeros((0, 4)),
                            np.zeros(0, np.int64), t0, t_hi, 4)
    HN, HC, HOFF, reach, Q, V, TS, maxv = arrays
    polys, cnt, bb, obs_of, _ = _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, reach,
                                           float(t0), float(t_hi), maxv, SEG_EXT)
    return ForbiddenMap(route, obstacles, hp, polys, cnt, bb, obs_of, t0, t_hi, maxv)


def first_hits(ctx: DynamicContext, segments: list[tuple[np.ndarray, ...]],
               knots: list[np.ndarray], known: list[Sensed], t0: float,
               plain: set[int] | None = None) -> list[tuple[float, float, int]]:
    """``forbidden_map(ctx, route, known, t0, plain).first_hit(k)`` for many routes, given by
    their :meth:`Route.segments`, and a schedule ``k`` on each: the same answers, their
    polygons made in one compiled pass.

    Parameters
    ----------
    ctx : DynamicContext
    segments : list of tuple
        ``(A, U, S, L)`` of each route, as :meth:`Route.segments` gives them.
    knots : list of numpy.ndarray, shape (m, 2)
        The schedule on each route, rows ``(s, t)`` (see :meth:`ForbiddenMap.first_hit`).
    known : list of Sensed
    t0 : float
    plain : set of int, optional

    Returns
    -------
    list of tuple
        ``(t, s, k)`` for each route, ``k`` a position in ``known`` (-1 when safe).
    """
    _, arrays, _ = _mapped(ctx, known, plain or set())
    n = len(segments)
    out = [(math.inf, math.nan, -1)] * n
    if not known or not n:
        return out
    HN, HC, HOFF, reach, Q, V, TS, maxv = arrays
    A, U, S, L = (np.ascontiguousarray(np.concatenate(x)) for x in zip(*segments, strict=True))
    if not len(L):
        return out
    first = np.zeros(n + 1, dtype=np.int64)
    first[1:] = np.cumsum([len(g[3]) for g in segments])
    polys, cnt, bb, obs_of, seg = _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, reach,
                                             float(t0), float(t0 + ctx.horizon), maxv, SEG_EXT)
    # segment-major: the polygons of route c are those of its segments, in one block
    cut = np.searchsorted(seg, first)
    for c in range(n):
        a, b = cut[c], cut[c + 1]
        k = np.ascontiguousarray(knots[c], dtype=float)
        if b > a and len(k) >= 2:
            t, s, o = _first_hit(k[:, 0], k[:, 1], polys[a:b], cnt[a:b], bb[a:b], obs_of[a:b],
                                 ST_TOL)
            out[c] = (float(t), float(s), int(o))
    return out


def _mapped(ctx: DynamicContext, known: list[Sensed], plain: set[int]):
    """``(hp, arrays, index)`` of :func:`forbidden_map` for ``known`` and ``plain``: the hull
    set, the packed arrays of the compiled kernel and the obstacles' indices (made when the
    list or ``plain`` changes, else the cached ones)."""
    cache = _cache(ctx)
    key = (tuple(map(id, known)), frozenset(plain))
    if key != cache.fm_key:
        if known:
            rows, counts, own, speeds, vref, Q, V, TS = cache.arrays(ctx, known)
            pl = np.array([o.index in plain for o in known], dtype=bool)
            slack = np.where(pl, 0.0, ctx.period * (speeds + vref))
            HN = np.ascontiguousarray(cache.edges[0])
            HC = np.ascontiguousarray(cache.edges[1] + slack[own])
            HOFF = np.zeros(len(known) + 1, dtype=np.int64)
            HOFF[1:] = np.cumsum(counts)
            maxv = 4 + int(counts.max()) + 4
            r0, r1 = cache.reach
            with np.errstate(invalid="ignore"):  # inf * 0: unknown reach, never skipped
                reach = (r0 + slack * r1) * (1.0 + 1e-9) + 1e-9
            reach = np.ascontiguousarray(np.where(np.isnan(reach), np.inf, reach))
            hp = _HullSet(HN, HC, HOFF, [o.index for o in known], slack, cache.verts)
            arrays = (HN, HC, HOFF, reach, Q, V, TS, maxv)
        else:
            hp, arrays = _HullSet(np.zeros((0, 2)), np.zeros(0), np.zeros(1, np.int64)), None
        cache.fm = (hp, arrays, tuple(o.index for o in known))
        cache.fm_key = key
        cache.fm_refs = list(known)  # no identity of the key is reused while it is cached
    return cache.fm
