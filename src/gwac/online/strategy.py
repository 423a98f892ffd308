"""On-line strategies: what decides the robot's motion, behind one interface.

The simulator (:func:`gwac.online.simulate`), sensing, the audit and the run file are shared;
a *strategy* makes the decisions. At every decision point the simulator calls
``strategy.decide(t, route, known)`` with the current time, the remaining route (its first
point is where the robot stands; its last point is the goal) and what the robot has sensed,
and follows the schedule of the returned :class:`~gwac.online.decision.Decision` along its
``route`` until the schedule ends, its ``until`` time, or news from sensing, whichever comes
first; then it asks again.

Strategies:

* ``gwac`` (:class:`GwacStrategy`): the paper's W/A C decisions (:func:`gwac.online.decide`);
* ``vo`` (:class:`gwac.online.vo.VOStrategy`): a sampling velocity-obstacle robot, the
  baseline;
* ``gwac-steer`` (:class:`SteerStrategy`): W/A C where it cruises or accelerates, the ``vo``
  steering where it would wait, detour round a moving obstacle or step aside (for crowds);
* ``orca`` (:class:`gwac.online.orca.OrcaStrategy`): ORCA (RVO2) through the optional
  ``pyrvo`` package (``pip install gwac[peers]``);
* ``wait`` (:class:`gwac.online.wait.WaitStrategy`): stop-and-go along the global path.

Write your own by implementing :class:`Strategy` (a ``name`` and a ``decide`` method) and pass
an instance to :func:`gwac.simulate` (``strategy=``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import OptionError
from ..scenario.models import crowd_threshold
from .context import DynamicContext
from .decide import decide
from .decision import Decision, _pt
from .escape import _escape
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed
from .second import SecondPrediction

__all__ = ["Strategy", "GwacStrategy", "SteerStrategy", "STRATEGIES", "STEER_BUFFER",
           "STEER_ESCAPE", "STEER_EVADE_NEAR", "STEER_FINE_GRID", "STEER_SECOND",
           "make_strategy"]

#: the clearance buffer of the ``gwac`` strategy's steering in a crowd
#: (:class:`~gwac.online.vo.VOStrategy`'s ``buffer`` options): of the free velocities, one
#: that comes within 0.1 m of an obstacle's enlarged shape in the next 0.5 s gives up 2 m/s
#: of progress per metre it falls short (at most 0.2 m/s), and the clearance-keeping evade
#: counts clearance up to 0.1 m beyond the bare margin. Without it the steering took the
#: free velocity that passed closest, and a person who turned (seen one sensing period
#: late) stepped into the margin (docs/online.md#crowds).
STEER_BUFFER = {"buffer": 0.1, "buffer_horizon": 0.5, "buffer_cost": 2.0}

#: seconds of the first look of the ``gwac`` strategy's clearance-keeping evade in a crowd
#: (:class:`~gwac.online.vo.VOStrategy`'s ``evade_near``): when no velocity is free, the move
#: that keeps clearest of the enlarged shapes over the next 0.5 s comes first, and the one
#: least deep over the 1.5 s horizon only among those. Ranked by the 1.5 s alone, the evade
#: took moves predicted to enter a margin within 0.5 s when some stayed out, to avoid a
#: deeper contact a second later that the decisions in between could still avoid
#: (docs/online.md#crowds).
STEER_EVADE_NEAR = 0.5

#: whether the ``gwac`` strategy's steering, when no velocity is free, first searches a way
#: out in space and time (:func:`gwac.online.escape.escape_path`, the W/A C rules' last
#: resort, among any number of people) and drives it, before the fan of straight moves
#: (docs/online.md#crowds). The fan keeps one velocity and then stands; the way may turn
#: and change speed, and keeps the margin for 2 s under the prediction.
STEER_ESCAPE = True

#: whether that way out, when its three searches find none, searches once more, in the
#: third's steps (quarter periods), on a grid whose robot makes at least 0.89 of its top
#: speed in every direction (:data:`gwac.online.escape.ESCAPE_FINE_GRID`; the other
#: searches' robot makes 0.71 along the diagonals, all of it along the axes)
#: (docs/online.md#crowds)
STEER_FINE_GRID = True

#: whether the ``gwac`` strategy's steering predicts some people twice
#: (:class:`gwac.online.second.SecondPrediction`, default settings): those for whom, 1.2 s
#: ahead, their mean velocity over 1.2 s has predicted better than their sensed velocity
#: kept (jittering walkers; not people standing) are also predicted at their mean velocity
#: over the 1.2 s before their last sensing, and the steering -- its velocity choice and its
#: way out -- keeps clear of both predictions (docs/online.md#crowds)
STEER_SECOND = True


@runtime_checkable
class Strategy(Protocol):
    """The interface of an on-line strategy.

    Attributes
    ----------
    name : str
        Its name in run files and benchmark tables.
    """

    name: str

    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One decision at time ``t`` for a robot at ``route.points[0]``.

        Parameters
        ----------
        t : float
            Current time, s.
        route : Route
            The remaining route (first point: the robot; last point: the goal).
        known : list of Sensed
            The sensed obstacles, by index.

        Returns
        -------
        Decision
            The route to follow and the schedule (``knots``) along it.
        """
        ...  # pragma: no cover - protocol


class GwacStrategy:
    """The paper's W/A C on-line phase (:func:`gwac.online.decide`), steering through crowds.

    Every decision is the paper's W/A C one unless the scene sets ``planner.dynamic.crowd``
    (scenes made by ``gwac import-crowd`` set 2). The paper's rules reason about one
    conflicting obstacle at a time (and one more threatening the waiting place); in a crowd --
    ``crowd`` or more moving obstacles within the robot's sensor range (their predicted
    reference points) -- the robot steers instead, one sensing period at a time, with
    the ``vo`` strategy's velocity choice (:class:`gwac.online.vo.VOStrategy`) along the same
    global path, but with its ``evade="clearance"`` rule when no velocity is free (the move
    that keeps clearest of the obstacles' margins over the next 0.5 s, :data:`STEER_EVADE_NEAR`,
    and among those the least deep over the next 1.5 s) and a clearance
    buffer (:data:`STEER_BUFFER`: of the free velocities, those that pass closer than 0.1 m
    in the next 0.5 s give up some progress). Before that fan evade, the steering searches a
    way out in space and time that keeps every margin for 2 s under the prediction
    (:data:`STEER_ESCAPE`, the W/A C rules' last resort, :mod:`gwac.online.escape`, and
    when those searches fail, one more on a grid without slow diagonals,
    :data:`STEER_FINE_GRID`) and drives its first sensing period when it finds one.
    People whose mean velocity (over 1.2 s) has predicted them better than their sensed
    velocity are predicted both ways (:data:`STEER_SECOND`). A ``crowd`` event
    is logged when it starts steering (``steering: true``, with the number ``sensed`` in
    range) and when it goes back to W/A C (first replanning, when the steering left the
    route's next vertex behind a static obstacle). The paper's scenes have at most 8 moving
    obstacles, so they would not steer even with ``crowd: 10`` (with ``crowd: 3`` env1
    would, at times).

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed context (``ctx.crowd``: the threshold, None for never).
    crowd : int, "never" or None, optional
        The threshold instead of ``ctx.crowd`` (``"never"`` or None: never steer).
    foresight : float, optional
        Seconds the steering's free velocities should stay free for, when some do
        (:class:`~gwac.online.vo.VOStrategy`'s ``foresight``; default none: the 3 s horizon
        only). With 6 s the robot no longer runs ahead of a row of people towards a wall,
        where they catch it; in the crowd benchmark it arrived later.
    buffer : float, optional
        Metres of clearance the steering's free velocities should keep over the next 0.5 s
        (default :data:`STEER_BUFFER`'s 0.1; 0: none, as in 0.6.0), at 2 m/s of progress
        per metre short (:class:`~gwac.online.vo.VOStrategy`'s ``buffer`` options).
    escape : bool, optional
        Whether the steering's evade searches a way out first (default
        :data:`STEER_ESCAPE`, True; False: the fan alone, as up to 0.9.2).
    second : bool, optional
        Whether the steering predicts jittering people twice (default :data:`STEER_SECOND`,
        True; False: the sensed velocity only, as the steering of 0.10.0 did).

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> ctx = DynamicContext.from_problem(load_scenario("fig5"))
    >>> GwacStrategy(ctx).crowd is None, GwacStrategy(ctx, crowd=10).crowd
    (True, 10)
    >>> GwacStrategy(ctx, crowd=0)
    Traceback (most recent call last):
    ...
    gwac.errors.OptionError: crowd: must be an integer >= 1 or never, got 0
    >>> GwacStrategy(ctx).buffer, GwacStrategy(ctx, buffer=0.0).buffer
    (0.1, 0.0)
    """

    name = "gwac"

    def __init__(self, ctx: DynamicContext, crowd: int | None | str = "context",
                 foresight: float | None = None, buffer: float | None = None,
                 escape: bool | None = None, second: bool | None = None):
        if crowd == "context":
            crowd = ctx.crowd
        try:
            self.crowd = None if crowd is None else crowd_threshold(crowd)
        except ValueError as exc:
            raise OptionError(f"crowd: {exc}") from None
        self.ctx = ctx
        self.foresight = foresight
        self.buffer = STEER_BUFFER["buffer"] if buffer is None else buffer
        self.escape = STEER_ESCAPE if escape is None else bool(escape)
        use = STEER_SECOND if second is None else bool(second)
        self._second = SecondPrediction() if use and self.crowd is not None else None
        self._escaping = None  # (obstacle,) of the way out driven last (None: none)
        self._steer = None
        self.steering = False
        if foresight is not None or buffer is not None:
            self._steering()  # a bad foresight or buffer is an OptionError here, not in a run

    def in_range(self, t: float, pos, known: list[Sensed], first: int | None = None) -> int:
        """How many sensed obstacles are predicted within sensor range at ``t``.

        Parameters
        ----------
        t : float
            Current time, s.
        pos : array_like, shape (2,)
            The robot's position.
        known : list of Sensed
            The sensed obstacles.
        first : int, optional
            Count only the first ``first`` of them (default all): the decision passes the
            list it steers among, the sensed obstacles followed by their second
            predictions, so that the steering's arrays are built once.

        Returns
        -------
        int
        """
        m = len(known) if first is None else int(first)
        if not m:
            return 0
        _, q, u, ts, _ = self._steering()._arrays(known)
        q, u, ts = q[:m], u[:m], ts[:m]
        p = q + u * (t - ts)[:, None] - np.asarray(pos, dtype=float)
        return int(np.count_nonzero(np.hypot(p[:, 0], p[:, 1]) <= self.ctx.sensor_range))

    def _steering(self):
        if self._steer is None:
            from .vo import VOStrategy  # the crowd steering

            self._steer = VOStrategy(self.ctx, evade="clearance", foresight=self.foresight,
                                     evade_near=STEER_EVADE_NEAR,
                                     **{**STEER_BUFFER, "buffer": self.buffer})
        return self._steer

    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One W/A C decision, or one steering decision in a crowd (see :class:`Strategy`).

        Parameters
        ----------
        t : float
            Current time, s.
        route : Route
            The remaining route.
        known : list of Sensed
            The sensed obstacles.

        Returns
        -------
        Decision
        """
        crowd = self.crowd
        if t <= 0.0:
            self.steering = False
            if self._second is not None:
                self._second.reset()
        # the second predictions, made at every decision so that no sensing is missed
        extra = self._second.extra(known) if self._second is not None else []
        both = [*known, *extra] if extra else known
        n = (self.in_range(t, route.points[0], both, len(known))
             if crowd is not None and (self.steering or len(known) >= crowd) else 0)
        steer = crowd is not None and n >= crowd
        back: list[dict] = []
        if steer:
            vo = self._steering()
            if not self.steering:
                vo.reset(t)  # nothing left from an earlier crowd
            was = self._escaping
            if was:  # a fan evade after a way logs its event, whatever the obstacle
                vo._state = None
            d = vo.decide(t, route, both)
            self._escaping = None
            if self.escape and d.kind is DecisionKind.EVADE:
                d = self._way_out(t, d, both, was)
            d.steering = True
        else:
            self._escaping = None
            if self.steering:  # back to W/A C: from here, clear of the static obstacles
                route = _clear_of_walls(self._steering(), route, back)
            d = decide(self.ctx, t, route, known)
        if steer != self.steering:
            d.events = [{"kind": EventKind.CROWD, "steering": steer, "sensed": n}, *back,
                        *d.events]
            self.steering = steer
        return d

    def _way_out(self, t: float, d: Decision, known: list[Sensed],
                 was: tuple | None) -> Decision:
        """The steering's evade ``d``, or the first sensing period of a way out in space
        and time (:func:`gwac.online.escape._escape`) when one is found. The way's ``evade``
        event replaces the fan's; it is logged when the robot starts driving ways (``was``:
        ``(obstacle,)`` of the way driven in the last decision, None if none), or when the
        obstacle changes. A fan evade after a way always logs its own."""
        vo = self._steer
        route = vo.last["route"]
        e = _escape(self.ctx, t, route, known, d.obstacle, gate=False,
                    fine_grid=STEER_FINE_GRID)
        if e is None:
            return d
        log = was != (d.obstacle,)
        e.events = [*(ev for ev in d.events if ev["kind"] != EventKind.EVADE),
                    *(e.events if log else [])]
        e.meets = d.meets
        end = e.route.point_at(e.knots[-1, 0])
        vo._v_last = (end - route.points[0]) / self.ctx.period
        self._escaping = (d.obstacle,)
        return e


class SteerStrategy:
    """W/A C where it cruises or accelerates; velocity-obstacle steering where it would stop.

    The ``gwac-steer`` strategy, for crowds: each decision is first the paper's
    (:func:`gwac.online.decide`). A ``cruise`` or ``accelerate`` answer is taken as it is, and
    so are the answers to an obstacle standing on the path (a new global path around it, or
    standing while no way round exists yet). Where W/A C would wait, take a detour round a
    moving obstacle, step aside or evade, the robot steers instead: one sensing period of the
    ``vo`` strategy's velocity choice (:class:`gwac.online.vo.VOStrategy`: the free velocity
    that makes most progress towards the route's next vertex), then W/A C decides again. In a
    crowd a wait is rarely the fastest way past, and a detour planned round a person's swept
    shape is usually a long way round.

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed context.
    max_wait : float, optional
        W/A C waits up to this long (s) are kept (default 0: every wait is steered).
    """

    name = "gwac-steer"

    def __init__(self, ctx: DynamicContext, max_wait: float = 0.0):
        from .vo import VOStrategy  # the steering

        self.ctx = ctx
        self.vo = VOStrategy(ctx)
        self.max_wait = float(max_wait)
        self._steered = False

    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One decision (see :class:`Strategy`).

        Parameters
        ----------
        t : float
            Current time, s.
        route : Route
            The remaining route.
        known : list of Sensed
            The sensed obstacles.

        Returns
        -------
        Decision
            The W/A C decision when it cruises, accelerates, replans or holds before a
            standing obstacle (or waits at most ``max_wait``); else the ``vo`` one.
        """
        back: list[dict] = []
        if t <= 0.0:
            self._steered = False
        if self._steered:  # after a steering step: W/A C from here, clear of the walls
            route = _clear_of_walls(self.vo, route, back)
        d = decide(self.ctx, t, route, known)
        keep = d.kind in (DecisionKind.CRUISE, DecisionKind.ACCELERATE) or d.around_standing
        if (keep or (d.kind is DecisionKind.WAIT and not d.reason
                     and d.until - t <= self.max_wait)):
            self._steered = False
        else:
            self._steered = True
            d = self.vo.decide(t, route, known)
        d.events = [*back, *d.events]
        return d


def _clear_of_walls(vo, route: Route, events: list[dict]) -> Route:
    """``route``, or when a steering step left its next vertex hidden by a static obstacle
    from the robot, the exact path from the robot to the goal (``vo._replan``; a ``replan``
    event appended to ``events``)."""
    from .vo import _unhidden

    new = _unhidden(vo, route) if len(route.points) >= 2 else None
    if new is None:
        return route
    events.append({"kind": EventKind.REPLAN, "around": [], "path": [_pt(p) for p in new.points]})
    return new


def _vo(ctx: DynamicContext) -> Strategy:
    from .vo import VOStrategy  # imported when asked for

    return VOStrategy(ctx)


def _orca(ctx: DynamicContext) -> Strategy:
    from .orca import OrcaStrategy  # imported when asked for (pyrvo is optional)

    return OrcaStrategy(ctx)  # OptionError, one line, without pyrvo


def _wait(ctx: DynamicContext) -> Strategy:
    from .wait import WaitStrategy

    return WaitStrategy(ctx)


#: Strategy names and how to make each from a run's context.
STRATEGIES: dict[str, Callable[[DynamicContext], Strategy]] = {
    "gwac": GwacStrategy, "vo": _vo, "gwac-steer": SteerStrategy, "orca": _orca, "wait": _wait}


def make_strategy(strategy: str | Strategy, ctx: DynamicContext) -> Strategy:
    """The strategy of a name (or the strategy itself).

    Parameters
    ----------
    strategy : str or Strategy
        A name of :data:`STRATEGIES`, or an object with ``name`` and ``decide``.
    ctx : DynamicContext
        The run's context (given to a named strategy).

    Returns
    -------
    Strategy

    Raises
    ------
    OptionError
        For an unknown name, or ``"orca"`` without the ``pyrvo`` package (the line
        :func:`gwac.online.orca.missing` gives).

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> ctx = DynamicContext.from_problem(load_scenario("fig5"))
    >>> make_strategy("gwac", ctx).name
    'gwac'
    >>> make_strategy("tabu", ctx)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gwac.errors.OptionError: unknown strategy 'tabu' (expected one of: gwac, vo, ..., wait)
    """
    if isinstance(strategy, str):
        make = STRATEGIES.get(strategy)
        if make is None:
            raise OptionError(f"unknown strategy {strategy!r} (expected one of: "
                              f"{', '.join(STRATEGIES)})")
        return make(ctx)
    if not isinstance(strategy, Strategy):
        raise OptionError(f"a strategy needs a 'name' and a 'decide' method, got "
                          f"{type(strategy).__name__}")
    return strategy
