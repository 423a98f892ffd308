"""Maneuvers around moving obstacles: a local Dijkstra detour that rejoins the global path,
and the last-resort step aside (:func:`_evade`).

A detour is checked with the same W/A C decision as the global path (without a further
maneuver); :func:`_maneuver` takes that decision function as its last argument, so that this
module does not import :mod:`gwac.online.decide`, which calls it."""

from __future__ import annotations

import functools
import math

import numpy as np

from ..geometry.convex import convex_hull
from ..geometry.polygons import in_world
from ..geometry.predicates import pack_polygons, points_strictly_inside, segments_free
from ._kernels import shortest_from_first
from .context import DynamicContext
from .decision import Decision, _pt
from .forbidden import ForbiddenMap, _in_slack_ring, first_hits
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed


def _holding(p: np.ndarray, polys: list[np.ndarray], tol: float) -> np.ndarray:
    """Which of the polygons ``polys`` hold the point ``p`` strictly (farther than ``tol``
    inside), in one compiled call (the arithmetic of
    :func:`gwac.geometry.polygons.strictly_inside`)."""
    if not polys:
        return np.zeros(0, dtype=bool)
    return points_strictly_inside(p, pack_polygons(polys), tol)[0]


def _push_out(poly: np.ndarray, eps: float) -> np.ndarray:
    """Vertices of a convex polygon pushed radially outward by ``eps`` (really outside)."""
    c = poly.mean(axis=0)
    d = poly - c
    n = np.hypot(d[:, 0], d[:, 1])[:, None]
    return poly + eps * d / np.where(n > 0, n, 1.0)


def _maneuver(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed], kh: int,
              fm: ForbiddenMap, found: list[bool], decide) -> Decision | None:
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
    for k, poly, c, extent in _standing(ctx, t0, pos, known, fm):
        reach = radius + extent
        if k != kh and (math.dist(c, pos) <= reach or math.dist(c, here) <= reach):
            others.append(poly)
    pairs = None
    # the detours (path and rejoin vertex, as bytes) that failed their check in this
    # decision's maneuvers so far
    failed = fm.scratch.setdefault("failed", set())
    for shape, holds in zip(shapes, _holding(pos, shapes, ctx.tol), strict=True):
        if holds:
            continue
        if pairs is None:
            pairs = _FixedPairs.of(ctx, pos, route, others, shapes, radius, fm)
        detour = _local_dijkstra(ctx, pos, route, [shape, *others], radius, xmin, ymin, xmax,
                                 ymax, pairs)
        if detour is None:
            continue
        path, rejoin = detour
        found.append(True)
        # a detour that failed before in this decision (round another shape or obstacle)
        # fails again: the check below depends on nothing else
        key = (path.tobytes(), rejoin.tobytes())
        if key in failed:
            continue
        new = Route(path, rejoin=rejoin)
        d = decide(ctx, t0, new, known, allow_maneuver=False)
        if d.kind is DecisionKind.BLOCKED or (d.kind is DecisionKind.WAIT and math.isinf(d.until)) \
                or (d.kind is DecisionKind.WAIT and d.reason):
            failed.add(key)
            continue
        n_detour = int(np.flatnonzero(np.all(np.isclose(new.points, rejoin), axis=1))[0]) + 1
        ev = {"kind": EventKind.MANEUVER, "obstacle": ob.index,
              "path": [_pt(p) for p in new.points[:n_detour]]}
        d.events = [ev] + [e for e in d.events if e["kind"] != EventKind.COLLISION_PREDICTED]
        return Decision(DecisionKind.MANEUVER, new, d.knots, obstacle=ob.index, speed=d.speed,
                        until=d.until, events=d.events, meets=d.meets, standing=d.standing,
                        wait_at=d.wait_at)
    return None


def _standing(ctx: DynamicContext, t0: float, pos: np.ndarray, known: list[Sensed],
              fm: ForbiddenMap) -> list[tuple[int, np.ndarray, tuple[float, float], float]]:
    """The obstacles standing still that do not hold the robot at ``pos``, as ``(k, polygon,
    centre, extent)``: position in ``known``, forbidden shape where it stands (``fm.hull``),
    its vertices' mean and their greatest distance from it.

    The same for every :func:`_maneuver` of one decision (one ``fm``, for the robot at
    ``pos`` at ``t0``), so it is kept on ``fm``."""
    got = fm.scratch.get("standing")
    if got is not None:
        return got
    ks = [k for k, b in enumerate(known) if b.stopped]
    polys = [fm.hull(k) + known[k].position(t0) for k in ks]
    out = []
    for k, poly, holds in zip(ks, polys, _holding(pos, polys, ctx.tol), strict=True):
        if not holds:
            c = poly.mean(axis=0)
            out.append((k, poly, (float(c[0]), float(c[1])),
                        float(np.max(np.hypot(*(poly - c).T)))))
    fm.scratch["standing"] = out
    return out


class _FixedPairs:
    """Segment tests shared by the local graphs of one decision's :func:`_maneuver` calls.

    Its graphs (one per shape of the obstacle to go round, and per obstacle while the
    others stay the same, :meth:`of`) have the same other obstacles (``others``), robot
    position and route; their nodes other than the shape's own ring are
    drawn from the same set: the robot, the others' rings, the static nodes near the robot or
    a shape's centre, the route's vertices. Whether the segment between two of those avoids
    ``others`` and the static obstacles is tested once (lazily) and reused; a segment enters
    the union of polygons exactly when it enters one of them, so the graphs are the ones
    testing every pair against all polygons at once.
    """

    @classmethod
    def of(cls, ctx: DynamicContext, pos: np.ndarray, route: Route, others: list[np.ndarray],
           shapes: list[np.ndarray], radius: float, fm: ForbiddenMap) -> _FixedPairs:
        """The tests for these graphs: those of an earlier :func:`_maneuver` of the same
        decision (kept on ``fm``, whose route and robot position they share) when its
        graphs had the same other obstacles (the same arrays) and static nodes, else new
        ones."""
        sn = ctx.static_nodes
        close = np.zeros(len(sn), dtype=bool)
        if len(sn):
            close |= np.hypot(*(sn - pos).T) <= radius
            for shape in shapes:
                close |= np.hypot(*(sn - shape.mean(axis=0)).T) <= radius
        key = (tuple(map(id, others)), close.tobytes())
        got = fm.scratch.get("pairs")
        if got is not None and got[0] == key:
            return got[1]
        pairs = cls(ctx, pos, route, others, close)
        fm.scratch["pairs"] = (key, pairs, others)  # no id of the key is reused while kept
        return pairs

    def __init__(self, ctx: DynamicContext, pos: np.ndarray, route: Route,
                 others: list[np.ndarray], close: np.ndarray):
        self.ctx = ctx
        #: the others' rings of nodes (pushed out by ``backoff``), one after the other
        self.ring_nodes = np.vstack([np.zeros((0, 2)),
                                     *(_push_out(p, ctx.backoff) for p in others)])
        self.packed = pack_polygons(others)
        n_ring = len(self.ring_nodes)
        sn = ctx.static_nodes
        slot = np.full(len(sn), -1, dtype=np.int64)
        if len(sn):
            idx = np.flatnonzero(close)
            slot[idx] = 1 + n_ring + np.arange(len(idx))
            n_sn = len(idx)
        else:
            n_sn = 0
        self.ring_ids = 1 + np.arange(n_ring, dtype=np.int64)
        self.sn_slot = slot
        n_rv = len(route.points) - 1
        self.rv_ids = 1 + n_ring + n_sn + np.arange(n_rv, dtype=np.int64)
        size = 1 + n_ring + n_sn + n_rv
        #: -1 not tested yet, else whether the segment (lower id first) avoids them all
        self.state = np.full((size, size), -1, dtype=np.int8)

    def free(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Segments ``P[i]``-``Q[i]`` that enter neither the other obstacles nor a static one."""
        ctx = self.ctx
        f = segments_free(P, Q, self.packed, ctx.tol)
        if ctx.static_packed.count:
            sel = np.flatnonzero(f)
            f[sel] = segments_free(P[sel], Q[sel], ctx.static_packed, ctx.tol)
        return f


def _pairs_of(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.triu_indices(n, 1)`` (read-only and cached up to 512 nodes)."""
    return _pairs_cached(n) if n <= 512 else np.triu_indices(n, 1)


@functools.lru_cache(maxsize=32)
def _pairs_cached(n: int) -> tuple[np.ndarray, np.ndarray]:
    ii, jj = np.triu_indices(n, 1)
    ii.flags.writeable = False
    jj.flags.writeable = False
    return ii, jj


def _local_dijkstra(ctx, pos, route: Route, shapes, radius, xmin, ymin, xmax, ymax,
                    pairs: _FixedPairs | None = None, prune: bool = True):
    """Shortest detour from ``pos`` around the convex ``shapes`` (the first one the obstacle
    to go round) to a later route vertex, or None.

    ``pairs``, when given, holds the tests of the segments between nodes that do not depend
    on ``shapes[0]`` (``shapes[1:]`` must be its ``others``). With ``prune`` the graph
    leaves out the nodes that a lower bound shows cannot be on a shortest detour (same
    result, fewer segments to test); without it, the graph of all nodes (the reference)."""
    tol = ctx.tol
    if pairs is None:
        ring = np.vstack([_push_out(p, ctx.backoff) for p in shapes])
    else:
        ring = np.vstack([_push_out(shapes[0], ctx.backoff), pairs.ring_nodes])
    sn = ctx.static_nodes
    centre = shapes[0].mean(axis=0)
    if len(sn):
        close = (np.hypot(*(sn - pos).T) <= radius) | (np.hypot(*(sn - centre).T) <= radius)
        near = sn[close]
    else:
        near = np.zeros((0, 2))
    cand = np.vstack([ring, near]) if len(near) else ring
    keep = in_world(cand, (xmin, ymin, xmax, ymax), tol)
    cand = cand[keep]
    if pairs is not None:
        n_own = len(ring) - len(pairs.ring_ids)
        ids = np.concatenate([np.full(n_own, -1, dtype=np.int64), pairs.ring_ids,
                              pairs.sn_slot[close] if len(near) else np.zeros(0, np.int64)])
        ids = ids[keep]
    ob_packed = pack_polygons(shapes)
    if len(cand):
        bad = points_strictly_inside(cand, ob_packed, tol).any(axis=1)
        if ctx.static_packed.count:
            bad |= points_strictly_inside(cand, ctx.static_packed, tol).any(axis=1)
        cand = cand[~bad]
        if pairs is not None:
            ids = ids[~bad]
    # Rejoin candidates: route vertices after which the route stays clear of the shape.
    rv = route.points[1:]
    nseg = len(rv)
    seg_free = segments_free(route.points[:-1], route.points[1:], ob_packed, tol)
    ok_after = np.zeros(nseg, dtype=bool)
    rv_in = points_strictly_inside(rv, ob_packed, tol).any(axis=1) if nseg else ok_after
    clear = True
    for i in range(nseg - 1, -1, -1):
        # vertex rv[i] is valid when all segments after it are free (segment i+1 onward)
        ok_after[i] = clear and not rv_in[i]
        clear = clear and bool(seg_free[i])
    remaining = route.length - route.S[1:]
    ok = np.flatnonzero(ok_after)
    if not len(ok):
        return None
    # A lower bound of the cost (length to a rejoin vertex, then the route's remaining
    # length) of every path through a node: straight to it, then straight to the best rejoin
    # vertex. A node whose bound exceeds the best cost cannot be on a shortest path, so the
    # graph of the nodes within a bound B has the whole graph's shortest detours, as long
    # as B is at least their cost (plus rounding, ``slop``). First the graph within half
    # the shape's extent (and two backoffs) of going straight; when its best detour costs
    # more than that, or it has none, the graph within that cost, or of all nodes.
    to_rv = np.hypot(cand[:, None, 0] - rv[None, ok, 0], cand[:, None, 1] - rv[None, ok, 1])
    bound = np.hypot(*(cand - pos).T) + np.min(to_rv + remaining[None, ok], axis=1)
    direct = float(np.min(np.hypot(*(rv[ok] - pos).T) + remaining[ok]))
    extent = float(np.max(np.ptp(shapes[0], axis=0)))
    limit = direct + 0.5 * extent + 2.0 * ctx.backoff if prune else math.inf
    take = bound <= limit
    got = _detour_graph(ctx, pos, cand[take], None if pairs is None else ids[take], rv, ok_after,
                        remaining, shapes, ob_packed, pairs)
    if got is not None:
        slop = 1e-9 * (1.0 + got[0])
        if got[0] + slop <= limit:
            return got[1:]
        take2 = bound <= got[0] + slop
    else:
        take2 = np.ones(len(cand), dtype=bool)
    if np.array_equal(take2, take):
        return None if got is None else got[1:]
    got = _detour_graph(ctx, pos, cand[take2], None if pairs is None else ids[take2], rv,
                        ok_after, remaining, shapes, ob_packed, pairs)
    return None if got is None else got[1:]


def _detour_graph(ctx, pos, cand, ids, rv, ok_after, remaining, shapes, ob_packed,
                  pairs: _FixedPairs | None):
    """:func:`_local_dijkstra` on the graph of the robot, the nodes ``cand`` (``ids``: their
    ids in ``pairs``) and the route vertices ``rv``: ``(cost, path, rejoin vertex)`` of the
    shortest detour, or None."""
    tol = ctx.tol
    nseg = len(rv)
    nodes = np.vstack([pos[None, :], cand, rv])
    n = len(nodes)
    ii, jj = _pairs_of(n)
    P, Qp = nodes[ii], nodes[jj]
    if pairs is None:
        free = segments_free(P, Qp, ob_packed, tol)
        if ctx.static_packed.count:
            sel = np.flatnonzero(free)
            free[sel] = segments_free(P[sel], Qp[sel], ctx.static_packed, tol)
    else:
        free = segments_free(P, Qp, pack_polygons(shapes[:1]), tol)
        gid = np.concatenate([[0], ids, pairs.rv_ids])
        sel = np.flatnonzero(free)
        gi, gj = gid[ii[sel]], gid[jj[sel]]
        shared = (gi >= 0) & (gj >= 0)
        st = np.full(len(sel), -1, dtype=np.int8)
        st[shared] = pairs.state[gi[shared], gj[shared]]
        todo = st < 0
        val = st > 0
        val[todo] = pairs.free(P[sel[todo]], Qp[sel[todo]])
        put = todo & shared
        pairs.state[gi[put], gj[put]] = val[put]
        free[sel] = val
    # the free edges and their lengths: the graph's shortest paths from the robot (node 0)
    fi = np.flatnonzero(free)
    dd = P[fi] - Qp[fi]
    w = np.hypot(dd[:, 0], dd[:, 1])
    dist, pred = shortest_from_first(n, ii[fi], jj[fi], np.where(w > 0, w, 1e-12))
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
    return best, path, rv[bi]


#: 16 unit directions, counter-clockwise from +x (step-aside places, evasive moves)
_DIRS16 = np.column_stack([np.cos(np.linspace(0.0, 2 * np.pi, 16, endpoint=False)),
                           np.sin(np.linspace(0.0, 2 * np.pi, 16, endpoint=False))])


#: seconds (at least 10 sensing periods, :meth:`DynamicContext.look`) a step-aside place must
#: stay safe after the robot gets there
STEP_ASIDE_SAFE_S = 1.0


def _evade_candidates(ctx: DynamicContext, pos: np.ndarray) -> np.ndarray:
    """Places to step aside to: 16 directions at 1, 2.5 and 5 times ``max(margin, 1)``, those
    in the (closed) world."""
    unit = max(ctx.margin, 1.0)
    cand = np.concatenate([pos + _DIRS16 * d for d in (1.0 * unit, 2.5 * unit, 5.0 * unit)])
    return cand[in_world(cand, ctx.world, ctx.tol)]


#: metres of the route beyond a step-aside place that :func:`_evade` maps (>> SEG_EXT)
_EVADE_REACH = 1e-3


def _head(pos: np.ndarray, e: np.ndarray, rest: np.ndarray, beyond: float) -> np.ndarray:
    """The points ``pos, e, rest...`` up to the first one more than ``beyond`` metres of
    route past ``e`` (all of them when there is none)."""
    pts = np.vstack([pos, e, rest])
    seg = np.hypot(*np.diff(pts[1:], axis=0).T)
    past = np.flatnonzero(np.cumsum(seg) > beyond)
    return pts if not len(past) else pts[:past[0] + 3]


def _head_segments(pos: np.ndarray, ends: np.ndarray, rests: list[np.ndarray],
                   beyond: float) -> list[tuple[np.ndarray, ...]]:
    """``Route(_head(pos, e, rest, beyond)).segments()`` for each place ``e`` of ``ends``.

    Where the route goes on straight from ``e`` to ``rest[0]``, farther than ``beyond``,
    and ``e`` is not ``pos`` (the usual case), its two segments are computed for all such
    places at once, with the same arithmetic as :class:`Route`."""
    ends = np.asarray(ends, dtype=float).reshape(-1, 2)
    if not len(ends):
        return []
    nxt = np.array([r[0] if len(r) else e for r, e in zip(rests, ends, strict=True)])
    d1v, d2v = ends - pos, nxt - ends
    d1, d2 = np.hypot(d1v[:, 0], d1v[:, 1]), np.hypot(d2v[:, 0], d2v[:, 1])
    plain = (d1 > 1e-12) & (d2 > beyond)
    out = []
    for c, e in enumerate(ends):
        if not plain[c]:
            out.append(Route(_head(pos, e, rests[c], beyond)).segments())
            continue
        L = np.array([d1[c], d2[c]])
        U = np.array([d1v[c], d2v[c]]) / L[:, None]
        out.append((np.array([pos, e]), U, np.array([0.0, d1[c]]), L))
    return out


def _evade(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
           j: int) -> Decision | None:
    """Last-resort maneuver: step aside (static-free, inside the world) at top speed to the
    nearby place that stays safe longest, stand there, and decide again from there."""
    pos = route.points[0]
    vmax = ctx.max_speed
    cand = _evade_candidates(ctx, pos)
    if not len(cand):
        return None
    P = np.repeat(pos[None, :], len(cand), axis=0)
    free = segments_free(P, cand, ctx.static_packed, ctx.tol)
    nxt = route.points[1] if len(route.points) > 1 else pos
    back = segments_free(cand, np.repeat(nxt[None, :], len(cand), axis=0), ctx.static_packed,
                         ctx.tol)
    best = None
    plain = _in_slack_ring(ctx, pos, known, t0)
    # a place safe for less than this after arrival leaves no time to get away from it
    look = ctx.look(STEP_ASIDE_SAFE_S)
    idx = np.flatnonzero(free)
    dist = [float(np.hypot(*(cand[i] - pos))) for i in idx]
    # The schedule (go to e, stand there) only meets the polygons of the first segment and,
    # within SEG_EXT of e, of the next ones: the map of the route's first ``_EVADE_REACH``
    # metres beyond e is the whole route's there. All candidates' maps in one pass.
    rests = [route.points[1:] if back[i] else route.points for i in idx]
    plans = [np.array([[0.0, t0], [d, t0 + d / vmax], [d, t0 + d / vmax + 10.0]])
             for d in dist]
    hits = first_hits(ctx, _head_segments(pos, cand[idx], rests, _EVADE_REACH), plans, known,
                      t0, plain)
    for i, d, rest, plan, (th, _, kh) in zip(idx, dist, rests, plans, hits, strict=True):
        e = cand[i]
        t_arr, far = float(plan[1, 1]), float(plan[2, 1])
        # its score is at most (far - t_arr) - 0.01 d: one that cannot beat the best so far
        # (the first best is kept) is not looked at
        if best is not None and (far - t_arr) - 0.01 * d < best[0]:
            continue
        if kh >= 0 and th <= t_arr + look:
            continue
        safe = min(th, far) - t_arr
        score = safe - 0.01 * d
        if best is None or score > best[0]:
            best = (score, e, rest, d, t_arr, safe)
    if best is None:
        return None
    _, e, rest, d, t_arr, safe = best
    r = Route(np.vstack([pos, e, rest]))
    t_stop = t_arr + max(ctx.period, 0.5 * safe)
    knots = np.array([[0.0, t0], [d, t_arr], [d, t_stop]])
    e = r.points[1]
    ev = [{"kind": EventKind.MANEUVER, "obstacle": j, "path": [_pt(pos), _pt(e)]},
          {"kind": EventKind.ACCELERATE, "obstacle": j, "speed": float(vmax), "from": _pt(pos),
           "to": _pt(e)},
          {"kind": EventKind.WAIT, "obstacle": j, "duration": float(t_stop - t_arr), "at": _pt(e)}]
    return Decision(DecisionKind.MANEUVER, r, knots, obstacle=j, speed=vmax, until=t_stop,
                    events=ev, wait_at=e)


#: seconds over which an evasive move's clearance is judged (at least 10 sensing periods)
EVADE_HORIZON = 3.0


def _keep_clear(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
                j: int | None) -> Decision:
    """When no safe action exists: the move that keeps the greatest clearance.

    Candidates: standing still, and straight moves in 16 directions at a quarter, half and all
    of ``max_speed``, each twice: a hop (1 s of motion, then standing) and a flight (moving for
    the whole horizon, as the robot will if it keeps fleeing), static-free and in the world
    for as long as they move. Each is judged by its smallest predicted distance to the raw
    shape of every sensed obstacle over the next ``max(EVADE_HORIZON, 10 periods)`` seconds
    (constant-velocity prediction, exact per obstacle: the relative motion is a straight
    segment, measured with shapely). Clearances of ``margin`` plus one sensing period of
    closing speed (``period * (max_speed + the fastest sensed speed)``) or more count the
    same, so that a move that only just keeps the margin does not win over one that keeps
    more; among equals the move whose hop ends nearest the route's next vertex is taken
    (standing first on a tie). The robot moves for one sensing period and decides again; the
    ``evade`` event carries the clearance it expects.
    """
    pos = route.points[0]
    H = ctx.look(EVADE_HORIZON)
    speeds = ctx.max_speed * np.array([0.25, 0.5, 1.0])
    hop = max(ctx.period, 1.0)  # seconds of motion of a hop, then it stands
    fan = np.concatenate([_DIRS16 * v for v in speeds])
    # each velocity twice: a hop (then standing) and a flight (moving for the whole horizon,
    # as the robot will if it keeps fleeing)
    vel = np.vstack([np.zeros((1, 2)), fan, fan])
    move = np.concatenate([[hop], np.full(len(fan), hop), np.full(len(fan), H)])
    reach_end = pos + vel * move[:, None]
    ok = in_world(reach_end, ctx.world, ctx.tol)
    if ctx.static_packed.count:
        sel = np.flatnonzero(ok[1:]) + 1
        ok[sel] = segments_free(np.repeat(pos[None, :], len(sel), axis=0), reach_end[sel],
                                ctx.static_packed, ctx.tol)
    ok[0] = True
    vel, move = vel[ok], move[ok]
    ends = pos + vel * hop
    clear = np.full(len(vel), np.inf)
    # clearances count up to the margin plus one sensing period of closing speed: a move that
    # only just keeps the margin is lost to the next period's news
    v_ob = max((b.speed for b in known), default=0.0)
    cap = ctx.margin + ctx.period * (ctx.max_speed + v_ob)
    reach = H * (ctx.max_speed + v_ob) + cap
    radius = _radii([b.shape for b in known])
    at = [b.position(t0) for b in known]
    near_i = [i for i, q in enumerate(at) if math.dist(q, pos) <= reach + radius[i]]
    near = [known[i] for i in near_i]
    if near:
        # relative to each obstacle's reference point the robot moves on two straight pieces
        # (moving, then standing): all (obstacle, candidate) pieces in two shapely calls
        q0 = np.array([at[i] for i in near_i])                      # (k, 2)
        bv = np.array([b.v for b in near])                          # (k, 2)
        a = np.broadcast_to((pos - q0)[:, None, :], (len(near), len(vel), 2))
        m = a + (vel[None, :, :] - bv[:, None, :]) * move[None, :, None]
        e = m - bv[:, None, :] * (H - move)[None, :, None]
        polys = _shapely_polygons([b.shape for b in near])
        seg1 = np.stack([a, m], axis=2)                             # (k, c, 2, 2)
        seg2 = np.stack([m, e], axis=2)
        # Only a clearance below ``cap`` changes a candidate's score: a pair whose pieces
        # stay farther than cap from the obstacle's reference disc (a lower bound of the
        # distance to its shape) needs no exact distance, except for the chosen candidate,
        # whose clearance is reported (all its pairs are measured below).
        rad = np.array([radius[i] for i in near_i])
        lb = np.minimum(_origin_dist(a, m), _origin_dist(m, e)) - rad[:, None]
        d = np.full((len(near), len(vel)), np.inf)
        _exact_dist(d, lb < cap + 1e-6 * (1.0 + cap), seg1, seg2, polys)
        clear = d.min(axis=0)
    nxt = route.points[1] if len(route.points) > 1 else pos
    score = np.minimum(clear, cap)
    togo = np.hypot(*(ends - nxt).T)
    best = int(np.lexsort((togo, -score))[0])
    if near:
        col = np.zeros_like(d, dtype=bool)
        col[:, best] = ~np.isfinite(d[:, best])
        _exact_dist(d, col, seg1, seg2, polys)
        clear[best] = d[:, best].min()
    c = float(clear[best])
    v = vel[best]
    ev = {"kind": EventKind.EVADE, "obstacle": j, "clearance": c if math.isfinite(c) else None}
    if not np.any(v):
        knots = np.array([[0.0, t0], [0.0, t0 + ctx.period]])
        ev["at"] = _pt(pos)
        return Decision(DecisionKind.EVADE, route, knots, obstacle=j, speed=0.0,
                        until=t0 + ctx.period, events=[ev], standing=True, wait_at=pos)
    e = ends[best]
    back = bool(segments_free(e[None, :], nxt[None, :], ctx.static_packed, ctx.tol)[0]) \
        if ctx.static_packed.count else True
    pts = [pos, e, *route.points[1:]] if back else [pos, e, *route.points]
    r = Route(pts)
    d = float(np.hypot(*(e - pos)))
    sp = float(np.hypot(*v))
    knots = np.array([[0.0, t0], [d, t0 + d / sp]])
    ev.update({"from": _pt(pos), "to": _pt(e), "speed": sp})
    return Decision(DecisionKind.EVADE, r, knots, obstacle=j, speed=sp,
                    until=t0 + ctx.period, events=[ev])


def _by_size(arrays: list[np.ndarray]) -> dict[tuple, list[int]]:
    """Positions of the arrays in ``arrays`` grouped by shape (so each group stacks)."""
    groups: dict[tuple, list[int]] = {}
    for i, a in enumerate(arrays):
        groups.setdefault(a.shape, []).append(i)
    return groups


def _radii(shapes: list[np.ndarray]) -> np.ndarray:
    """``max |vertex|`` of each shape (vertices around its reference point)."""
    out = np.empty(len(shapes))
    for idx in _by_size(shapes).values():
        V = np.stack([shapes[i] for i in idx])
        out[idx] = np.max(np.hypot(V[..., 0], V[..., 1]), axis=1)
    return out


def _shapely_polygons(shapes: list[np.ndarray]) -> np.ndarray:
    """``shapely.Polygon(shape)`` of each shape, made a group of equal sizes at a time."""
    import shapely

    out = np.empty(len(shapes), dtype=object)
    for idx in _by_size(shapes).values():
        out[idx] = shapely.polygons(np.stack([shapes[i] for i in idx]))
    return out


def _origin_dist(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance from the origin to each segment ``p[...]``-``q[...]`` (shape ``p.shape[:-1]``)."""
    u = q - p
    uu = np.einsum("...i,...i->...", u, u)
    pu = np.einsum("...i,...i->...", p, u)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(uu > 0, np.clip(-pu / np.where(uu > 0, uu, 1.0), 0.0, 1.0), 0.0)
    x = p + t[..., None] * u
    return np.hypot(x[..., 0], x[..., 1])


def _exact_dist(d: np.ndarray, sel: np.ndarray, seg1: np.ndarray, seg2: np.ndarray,
                polys: np.ndarray) -> None:
    """Fill ``d[sel]`` (obstacle x candidate) with the shapely distance of the two pieces of
    each selected pair to the obstacle's shape (the smaller one)."""
    import shapely

    rows, cols = np.nonzero(sel)
    if not len(rows):
        return
    sh = polys[rows]
    d[rows, cols] = np.minimum(shapely.distance(shapely.linestrings(seg1[rows, cols]), sh),
                               shapely.distance(shapely.linestrings(seg2[rows, cols]), sh))


def _replan_around(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
                   fm: ForbiddenMap, decide) -> Decision | None:
    """A new global path from the robot to the goal around the obstacles standing still.

    Each standing obstacle's forbidden shape (its enlarged convex hull grown by its sensing
    slack, ``fm.hull``), placed where it stands, joins the enlarged static obstacles; the
    exact planner plans from the robot's position; the path is then checked like a detour
    (``decide`` without maneuvers) against the moving obstacles. None when there is no such
    path or it is not safe now.
    """
    from ..planning.exact import plan_exact_scenario
    from ..scenario.problem import Problem

    problem = ctx.problem
    standing = [k for k, b in enumerate(known) if b.stopped]
    if problem is None or not standing:
        return None
    pos = route.points[0]
    extra = [fm.hull(k) + known[k].position(t0) for k in standing]
    new = Problem(problem.scenario.with_robot(start=[float(pos[0]), float(pos[1])]),
                  (*problem.polygons, *extra), problem.tol)
    res = plan_exact_scenario(new)
    if not res.ok or len(res.path) < 2:
        return None
    path = np.asarray(res.path, dtype=float)
    sub = decide(ctx, t0, Route(path), known, allow_maneuver=False)
    if sub.kind is DecisionKind.BLOCKED or (sub.kind is DecisionKind.WAIT
                                            and (math.isinf(sub.until) or sub.reason)):
        return None
    ev = {"kind": EventKind.REPLAN, "around": [known[k].index for k in standing],
          "path": [_pt(p) for p in path]}
    events = [ev] + [e for e in sub.events if e["kind"] != EventKind.COLLISION_PREDICTED]
    return Decision(DecisionKind.MANEUVER, sub.route, sub.knots, obstacle=sub.obstacle,
                    speed=sub.speed, until=sub.until, events=events, meets=sub.meets,
                    standing=sub.standing, wait_at=sub.wait_at, around_standing=True)
