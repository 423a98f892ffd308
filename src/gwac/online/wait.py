"""The ``wait`` strategy: stop-and-go along the global path, the simplest baseline.

The robot follows its route at the cruise speed and never does anything else but stop:
it never accelerates, never leaves the path, never replans. Every decision (at every
sensing instant that brings news, and at the end of each wait) it runs the conflict test
W/A C uses to decide that it must act (:func:`gwac.online.decide`, step 1): the
constant-velocity prediction of every sensed obstacle, its enlarged convex shape grown by the
sensing slack, mapped into the (arc length, time) plane of the route
(:func:`gwac.online.forbidden.forbidden_map`), and the first conflict of the cruise schedule
(:meth:`ForbiddenMap.first_hit`).

* **No conflict**: cruise (to the goal, unless news comes first).
* **A conflict**: its obstacle and its conflict stretch ``[s_in, s_out]`` (the part of the
  route inside the band the obstacle's shape sweeps, :meth:`ForbiddenMap.stretch`). The robot
  goes on at cruise to the entry of the stretch backed off by ``ctx.backoff`` -- where W/A C
  would wait -- (or stops where it is, when it is at the stretch already or the way there is
  not clear), and **stands there until the prediction says the way is free**: the earliest
  start time at which a cruise crossing of the stretch enters no forbidden region of any
  sensed obstacle (:meth:`ForbiddenMap.earliest_start`, checked with ``first_hit``). It then
  decides again (the next conflict may make it stop again further on). When the way is never
  free by the prediction (an obstacle standing on the path), it stands and decides again
  after ``trap_wait`` seconds or on news from sensing, whichever comes first. A conflict
  predicted far ahead does not stop the robot where it is: it stops only at the stretch.

**Standing is not checked.** The baseline's rule is to stand: if an obstacle is predicted to
walk into the robot's own place (standing still is unsafe too), the robot still stands; and
if an obstacle holds its place already, it stands as well. The audit counts such contacts
(they are avoidable unless the obstacle appeared with the robot inside its margin).

Decisions are ``cruise`` or ``wait`` (events ``collision_predicted`` with the conflict, then
``wait`` with its obstacle, planned ``duration`` and place ``at``; the simulator logs a
decision only when it differs from the one before, and sets each wait's ``duration`` to the
time actually stood).

Examples
--------
>>> from gwac.scenario import load_scenario
>>> from gwac.online.simulate import simulate
>>> run = simulate(load_scenario("env2"), method="exact", strategy="wait")
>>> run.status.value, run.audit.ok, run.strategy, run.speeds == [1.5] * len(run.speeds)
('reached', True, 'wait', True)
"""

from __future__ import annotations

import math

import numpy as np

from .context import DynamicContext
from .decision import Decision, _cruise_tail, _pt
from .forbidden import ForbiddenMap, _in_slack_ring, forbidden_map
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed

__all__ = ["WaitStrategy"]


class WaitStrategy:
    """Stop-and-go along the route (the ``wait`` strategy; see :mod:`gwac.online.wait`).

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed context (scene, robot, sensing period, margin, backoff).

    Attributes
    ----------
    name : str
        ``"wait"``.
    """

    name = "wait"

    def __init__(self, ctx: DynamicContext):
        self.ctx = ctx

    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One stop-and-go decision (see :class:`~gwac.online.strategy.Strategy`).

        Parameters
        ----------
        t : float
            Current time, s.
        route : Route
            The remaining route (first point: the robot; last point: the goal).
        known : list of Sensed
            The sensed obstacles.

        Returns
        -------
        Decision
            ``cruise`` along the route, or ``wait``: cruise to the stop place, stand there
            until the crossing of the conflict stretch is predicted free, then cruise (the
            decision ends when the wait does: ``until``).
        """
        ctx = self.ctx
        vc = ctx.speed
        Lr = route.length
        pos = route.points[0]
        if len(route.points) < 2:  # at the goal
            stand = np.array([[0.0, t], [0.0, t + ctx.period]])
            return Decision(DecisionKind.WAIT, route, stand, until=t + ctx.period,
                            standing=True, wait_at=pos)
        fm = forbidden_map(ctx, route, known, t, _in_slack_ring(ctx, pos, known, t))
        meets = fm.meets(t + 2.0 * Lr / vc + 60.0)
        cruise = _cruise_tail([(0.0, t)], Lr, vc)
        _, sh, kh = fm.first_hit(cruise)
        if kh < 0:
            return Decision(DecisionKind.CRUISE, route, cruise, speed=vc, meets=meets)
        j = fm.obstacles[kh]
        s_in, s_out, t_a, t_b = fm.stretch(kh, sh)
        conflict = {"kind": EventKind.COLLISION_PREDICTED, "obstacle": j,
                    "at": _pt(route.point_at(sh)),
                    "interval": [float(t_a), float(t_b) if t_b < fm.t_hi - 1 else math.inf]}
        # the stop place: the stretch's entry backed off, if the way there is clear
        s_w = s_in - ctx.backoff
        if s_w <= 0.5 * ctx.backoff:
            s_w = 0.0
        elif fm.first_hit(np.array([[0.0, t], [s_w, t + s_w / vc]]))[2] >= 0:
            s_w = 0.0
        t_arr = t + s_w / vc
        t_w = _free_start(fm, s_w, max(s_out, s_w), t_arr, vc)
        at = route.point_at(s_w)
        pre = [(0.0, t)] if s_w == 0.0 else [(0.0, t), (s_w, t_arr)]
        if math.isinf(t_w) or t_w <= t_arr + 1e-9:
            # never free by the prediction (or free now by rounding only): stand, decide
            # again after trap_wait (or on news)
            until = t_arr + max(ctx.period, ctx.trap_wait if math.isinf(t_w) else 0.0)
            knots = np.asarray(pre + [(s_w, until)], dtype=float)
        else:
            until = t_w
            knots = _cruise_tail(pre + [(s_w, t_w)], Lr, vc)
        ev = {"kind": EventKind.WAIT, "obstacle": j, "duration": float(until - t_arr),
              "at": _pt(at)}
        return Decision(DecisionKind.WAIT, route, knots, obstacle=j, speed=vc, until=until,
                        events=[conflict, ev], meets=meets, standing=s_w == 0.0, wait_at=at)


def _free_start(fm: ForbiddenMap, s_w: float, s_out: float, t_arr: float, vc: float) -> float:
    """The earliest start time >= ``t_arr`` of a cruise crossing of ``[s_w, s_out]`` that
    enters no forbidden region (standing before it is not checked); ``inf`` when none is
    predicted."""
    t_w, _ = fm.earliest_start(s_w, s_out, t_arr, vc)
    for _ in range(6):
        if math.isinf(t_w):
            return t_w
        go = np.array([[s_w, t_w], [s_out, t_w + (s_out - s_w) / vc]])
        if s_out <= s_w or fm.first_hit(go)[2] < 0:
            return float(t_w)
        nxt, _ = fm.earliest_start(s_w, s_out, t_w + 1e-6, vc)
        t_w = nxt + 1e-7 if math.isfinite(nxt) else nxt
    return math.inf
