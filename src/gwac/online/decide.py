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
   motion of all sensed obstacles; a detour may be combined with an acceleration or a wait.
   When no detour can be driven now, the robot stands one sensing period at a time while its
   place stays safe for the next ``max(3 s, 10 periods)``, and gets clear at once when a
   threat will reach the place sooner: along a way out searched in space and time that
   keeps the margin for 2 s (:mod:`gwac.online.escape`), else by the straight move that
   keeps the greatest clearance;
5. no conflict: cruise.

The enlarged shape of a moving obstacle is the scenario's enlargement (``margin``, ``bbox`` or
``offset``) plus a slack of one sensing period of unseen velocity change
(``period * (|v| + v_ref)``, ``v_ref`` the fastest sensed obstacle), convexified (the convex
hull, conservative for non-convex shapes).
"""

from __future__ import annotations

import math

import numpy as np

from ._kernels import ST_TOL, _first_speed
from .context import DynamicContext
from .decision import Decision, _cruise_tail, _pt
from .escape import _escape
from .forbidden import ForbiddenMap, _in_slack_ring, forbidden_map
from .kinds import DecisionKind, EventKind
from .maneuver import _evade, _keep_clear, _maneuver, _replan_around
from .route import Route, Sensed

__all__ = ["decide", "LAST_RESORT_FINE_GRID"]

#: whether the last resort's way out, when its three searches find none, searches once more
#: on the grid of :data:`gwac.online.escape.ESCAPE_FINE_GRID` (the crowd steering's fourth
#: search, :data:`gwac.online.strategy.STEER_FINE_GRID`) (docs/online.md)
LAST_RESORT_FINE_GRID = True

#: seconds (at least 10 sensing periods, :meth:`DynamicContext.look`) a waiting place must
#: stay safe beyond the wait, and a last-resort standing place beyond the next period
HOLD_SAFE_S = 3.0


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
        return Decision(DecisionKind.CRUISE, route, cruise, speed=vc, meets=meets)
    j = fm.obstacles[kh]
    s_in, s_out, t_a, t_b = fm.stretch(kh, sh)
    conflict = {"kind": EventKind.COLLISION_PREDICTED, "obstacle": j, "at": _pt(route.point_at(sh)),
                "interval": [float(t_a), float(t_b) if t_b < fm.t_hi - 1 else math.inf]}
    # 4. accelerate
    speeds = ctx.speeds()
    i_ok = _first_speed(speeds, float(s_out), float(Lr), float(t0), vc, fm.polys, fm.cnt,
                        fm.bb, fm.obs_of, ST_TOL) if len(speeds) and len(fm.cnt) else -1
    if i_ok >= 0:
        v = float(speeds[i_ok])
        t_end = t0 + s_out / v
        knots = _cruise_tail([(0.0, t0), (s_out, t_end)], Lr, vc)
        ev = {"kind": EventKind.ACCELERATE, "obstacle": j, "speed": v,
              "from": _pt(pos), "to": _pt(route.point_at(s_out))}
        return Decision(DecisionKind.ACCELERATE, route, knots, obstacle=j, speed=v,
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
                    d = _maneuver(ctx, t0, route, known, around, fm, found, decide)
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
            check[-1, 1] += ctx.look(HOLD_SAFE_S)
            t1, _, k1 = fm.first_hit(check)
            if k1 >= 0:
                trapped_reason = f"obstacle {fm.obstacles[k1]} threatens the waiting place"
                threats.append(k1)
                continue
            at = route.point_at(s_w)
            evs = [conflict]
            if t_stop > t_arr + 1e-9:
                evs.append({"kind": EventKind.WAIT, "obstacle": jb,
                            "duration": float(t_stop - t_arr), "at": _pt(at)})
            return Decision(DecisionKind.WAIT, route, knots, obstacle=jb, speed=vc, until=until,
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
        ev = {"kind": EventKind.WAIT, "obstacle": j, "duration": float(t_w - t_arr), "at": _pt(at)}
        return Decision(DecisionKind.WAIT, route, knots, obstacle=j, speed=vc, until=t_w,
                        events=[conflict, ev], meets=meets, standing=here, wait_at=at)
    # 5. trapped: maneuver
    if allow_maneuver:
        for k in dict.fromkeys([around, kh, *threats]):
            d = None if k in tried else _maneuver(ctx, t0, route, known, k, fm, found, decide)
            if d is not None:
                return _with_conflict(d, conflict, meets)
        if stopped_trap and not found:
            # Stepping aside does not help against an obstacle that stays on the path: a new
            # global path around the standing obstacles, else stand (while safe) and try again
            # after another trap wait.
            d = _replan_around(ctx, t0, route, known, fm, decide)
            if d is not None:
                return _with_conflict(d, conflict, meets)
            stand = np.array([[0.0, t0], [0.0, t0 + ctx.trap_wait]])
            if fm.first_hit(stand)[2] < 0:
                reason = trapped_reason + " and no way around it yet"
                ev = {"kind": EventKind.WAIT, "obstacle": j, "duration": float(ctx.trap_wait),
                      "at": _pt(pos)}
                return Decision(DecisionKind.WAIT, route, stand, obstacle=j, speed=vc,
                                until=t0 + ctx.trap_wait, events=[conflict, ev], meets=meets,
                                standing=True, wait_at=pos, reason=reason,
                                around_standing=True)
        # Against an obstacle that stays on the path, keep standing (and try the detour again
        # at the next decision) while that is safe; step aside only when it is not.
        hold_safe = fm.first_hit(np.array([[0.0, t0], [0.0, t0 + ctx.look(HOLD_SAFE_S)]]))[2] < 0
        d = None if (stopped_trap and hold_safe) else _evade(ctx, t0, route, known, j)
        if d is not None:
            return _with_conflict(d, conflict, meets)
    reason = trapped_reason or f"no safe way past obstacle {j}"
    # Last resort: stand here for one sensing period if that is safe (and, when maneuvers
    # are allowed, the place stays safe for the look-ahead too), and decide again.
    hold = np.array([[0.0, t0], [0.0, t0 + ctx.period]])
    t1, _, k1 = fm.first_hit(hold)
    if allow_maneuver and (k1 >= 0 or not hold_safe):
        # No safe action, or standing is safe for one period only (a threat reaches this
        # place within the look-ahead): keep the greatest clearance and decide again soon,
        # while moves with clearance still exist, not when the threat is here.
        # a way out searched in space and time, else the fan of straight moves
        d = (_escape(ctx, t0, route, known, j, fine_grid=LAST_RESORT_FINE_GRID)
             or _keep_clear(ctx, t0, route, known, j))
        return _with_conflict(d, conflict, meets)
    if k1 < 0:
        ev = {"kind": EventKind.WAIT, "obstacle": j, "duration": float(ctx.period), "at": _pt(pos)}
        return Decision(DecisionKind.WAIT, route, hold, obstacle=j, speed=vc, until=t0 + ctx.period,
                        events=[conflict, ev], meets=meets, standing=True, wait_at=pos,
                        reason=reason)
    return Decision(DecisionKind.BLOCKED, route, np.array([[0.0, t0]]), obstacle=j, meets=meets,
                    reason=reason + "; no safe place to stand",
                    events=[conflict, {"kind": EventKind.BLOCKED, "reason": reason}])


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
