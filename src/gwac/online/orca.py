"""The ``orca`` strategy: ORCA (RVO2, through the ``pyrvo`` package) as an on-line robot.

Every decision (the simulator asks once per sensing period, and at once on news from
sensing), :class:`OrcaStrategy` builds an RVO2 simulator (``pyrvo.RVOSimulator``, time step =
the sensing period) around the robot and takes one step of it:

* **the robot** is an agent of radius 0 (a point: the margin is in the obstacles' sizes, as
  everywhere in gwac), maximum speed ``max_speed``, whose preferred velocity points at the
  *target* -- the next vertex of the route (``route.points[1]``) -- at the cruise speed, and
  whose current velocity is the one it moved with last. While a sensed obstacle blocks that
  velocity (the ``vo`` contact test over the horizon), it is turned by ``turn`` (0.05 rad) to
  the right: RVO2's examples perturb preferred velocities at random for the same reason
  (a perfectly symmetric head-on meeting, where ORCA only slows down and backs off, and a
  person who does not react pushes the robot back across the world); a fixed turn keeps
  runs deterministic;
* **every sensed moving obstacle** is an agent moving with its sensed velocity, placed where
  the constant-velocity prediction puts it now (:meth:`Sensed.position`). Its disc is the
  smallest circle holding its *raw* shape (shapely's minimum bounding circle, centred where
  that circle is, not at the reference point) grown by the ``margin``: the tightest disc
  that holds every point closer than ``margin`` to the shape, which is what the audit
  requires the robot to stay out of. (The enlarged polygon's own enclosing circle would be
  larger by the mitred corners of the enlargement -- up to 41 % of the margin for a square --
  without being any safer by the audit.)
* **the static obstacles** are RVO2 obstacles: the enlarged static polygons (counter-clockwise,
  RVO2's convention), shrunk by a hair (``ctx.backoff``, 1e-5 of the world's size) so that a
  robot standing on one of their vertices -- every vertex of the global path is one -- is
  outside them for RVO2 too; and the world's border as a clockwise ("negative") obstacle
  grown by the same hair. Only those within reach of the robot over ``time_horizon_obst``
  are given to RVO2. Coordinates are relative to the robot (RVO2 computes in single
  precision).

RVO2's ORCA is *reciprocal*: for each pair of agents it takes half of the avoidance (the
ORCA half-plane goes through ``v + u / 2``), expecting the other agent to take the other
half. The moving obstacles here do not react (they are replayed), and ``pyrvo`` 0.4.3 has
no per-agent responsibility to set, so the robot corrects only half of what a pair needs at
each step. It decides again every sensing period, so what is left halves every period (10
times a second with the default period); an obstacle that comes within a few periods of
contact can still catch it. That is the baseline as published; the audit counts what
follows from it.

**Safety net** (gwac's own check, as :mod:`gwac.online.vo` does it): ORCA's velocity is
taken when its straight move over one sensing period plus the stopping stretch (``stop_time``,
default one more period) is free of the enlarged static obstacles
(:func:`gwac.geometry.segments_free`) and ends in the world; a velocity that points at the
target (within 1e-6 rad) is taken along the route, whose segment to the target is free. If
ORCA's velocity fails the check (or is not finite), the robot takes the best *free* candidate
of the ``vo`` strategy's sampling (:meth:`VOStrategy.candidates`, free of the static obstacles
over the same stretch and of the sensed obstacles over the ``vo`` horizon
(:meth:`VOStrategy.contact_keys`), most progress towards the target first); when none is free,
the static-free candidate (standing still among them) whose first predicted contact is latest,
as ``vo`` does (an ``evade``).

**Replanning**, as ``vo`` does: when the straight segment from the robot to the target is not
free of the static obstacles (ORCA has pushed it off its path), it plans a new exact path from
where it stands to the goal and follows that (a ``replan`` event, not logged again for the
same path). When it has made no progress for ``trap_wait`` seconds with the preferred
velocity blocked by an obstacle standing still, it replans around the obstacles standing
still (their discs, where they stand; ``replan`` with ``around``), and tries again after
another ``trap_wait`` if that fails.

A move lasts one sensing period (``until = t + period``); a move at the target that gets
there sooner ends at the target (at the goal, the run ends). Kinds and events, as ``vo``'s:
``wait`` when the robot stands (ORCA's velocity is zero), ``accelerate`` while it moves faster
than cruise (the episode held ``accelerate_hold`` s), ``evade`` when ORCA's constraints had no
common solution (RVO2 then returns the velocity that violates them least) or the safety net
found no free candidate (with the ``clearance`` it expects to the raw shapes and
``contact_in``), ``cruise`` otherwise; events are logged when the kind changes. The
decision's ``meets`` are the sensed obstacles that make the preferred velocity not free (as
``vo`` counts them).

Without ``pyrvo`` (``pip install gwac[peers]``) the strategy cannot be made:
``make_strategy("orca", ctx)`` raises :class:`gwac.errors.OptionError` with the line
:func:`missing` returns.

Examples
--------
>>> missing() is None or missing().startswith("strategy orca needs pyrvo")
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._optional import installed
from .context import DynamicContext
from .decision import Decision, _pt
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed
from .vo import VOStrategy, _reroute

__all__ = ["OrcaStrategy", "missing", "MISSING"]

#: The one line said when ``pyrvo`` is not installed.
MISSING = "strategy orca needs pyrvo: pip install gwac[peers]"

#: ORCA's velocity counts as pointing at the target within this angle (rad): RVO2 computes in
#: single precision, and returns the preferred velocity when it is free.
_AIM_RAD = 1e-6


def missing() -> str | None:
    """Why the ``orca`` strategy cannot run here, or None when it can.

    Returns
    -------
    str or None
        ``"strategy orca needs pyrvo: pip install gwac[peers]"`` when the ``pyrvo`` package
        cannot be found (:func:`importlib.util.find_spec`), else None.

    Examples
    --------
    >>> missing() in (None, MISSING)
    True
    """
    return None if installed("pyrvo") else MISSING


def _ccw(poly: np.ndarray) -> np.ndarray:
    """The ring's vertices counter-clockwise (RVO2's orientation of a solid obstacle)."""
    x, y = poly[:, 0], poly[:, 1]
    area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return poly if area2 > 0 else poly[::-1]


def _shrunk(polygons, d: float) -> list[np.ndarray]:
    """Each polygon shrunk by ``d`` (mitred), as counter-clockwise vertex arrays (a polygon
    that splits gives its parts; one that vanishes, none)."""
    import shapely

    out = []
    for p in polygons:
        g = shapely.Polygon(np.asarray(p, float)).buffer(-d, join_style="mitre")
        for part in getattr(g, "geoms", [g]):
            if part.is_empty or part.geom_type != "Polygon":
                continue
            ring = np.asarray(part.exterior.coords, float)[:-1]
            if len(ring) >= 3:
                out.append(_ccw(ring))
    return out


class OrcaStrategy:
    """ORCA through ``pyrvo`` (the ``orca`` strategy; see :mod:`gwac.online.orca`).

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed context (scene, robot, sensing period, margin).
    time_horizon : float, optional
        ORCA's time horizon against the moving obstacles, s (default 3, the ``vo``
        horizon).
    time_horizon_obst : float, optional
        ORCA's time horizon against the static obstacles, s (default: one sensing period
        plus ``stop_time``, the stretch the safety net checks).
    stop_time : float, optional
        Seconds of motion beyond the sensing period that must be free of the static
        obstacles (default: one sensing period, as ``vo``).
    turn : float, optional
        Angle, rad, by which the preferred velocity is turned to the right (clockwise)
        while a sensed obstacle blocks it (default 0.05; 0: plain ORCA).
    problem : Problem, optional
        The run's prepared problem, for replanning (default ``ctx.problem``).

    Attributes
    ----------
    name : str
        ``"orca"``.
    vo : VOStrategy
        The ``vo`` strategy whose helpers it uses (static check, candidates, contacts,
        replanning).
    last : dict
        What the last decision saw: ``orca`` (ORCA's velocity), ``feasible`` (ORCA's
        constraints had a common solution), ``static_ok`` (its move passed the safety net),
        ``velocity`` (the one taken), ``fallback`` (the safety net chose it) and ``target``.

    Raises
    ------
    OptionError
        When ``pyrvo`` is not installed.
    """

    name = "orca"

    def __init__(self, ctx: DynamicContext, *, time_horizon: float = 3.0,
                 time_horizon_obst: float | None = None, stop_time: float | None = None,
                 turn: float = 0.05, problem: Any = None):
        why = missing()
        if why is not None:
            from ..errors import OptionError

            raise OptionError(why)
        import pyrvo

        self._rvo = pyrvo
        self.ctx = ctx
        self.vo = VOStrategy(ctx, stop_time=stop_time, horizon=time_horizon, problem=problem)
        self.time_horizon = float(time_horizon)
        self.turn = float(turn)
        self.time_horizon_obst = float(ctx.period + self.vo.stop_time
                                       if time_horizon_obst is None else time_horizon_obst)
        d = ctx.backoff
        self._static = _shrunk(self.vo.static_polygons(), d)
        self._lo = np.array([p.min(axis=0) for p in self._static]).reshape(-1, 2)
        self._hi = np.array([p.max(axis=0) for p in self._static]).reshape(-1, 2)
        x0, y0, x1, y1 = ctx.world
        # the world's border: clockwise, a "negative" obstacle (the robot inside it)
        self._border = np.array([[x0 - d, y0 - d], [x0 - d, y1 + d], [x1 + d, y1 + d],
                                 [x1 + d, y0 - d]])
        self._discs: dict[int, tuple[np.ndarray, float]] = {}
        self._reset()
        self.last: dict = {}

    def _reset(self) -> None:
        self._state: tuple | None = None
        self._v_last = np.zeros(2)
        self._via: np.ndarray | None = None
        self._replanned: np.ndarray | None = None
        self._stuck_since: float | None = None
        self._best_left, self._best_t = math.inf, 0.0
        self.vo._fast_until = -math.inf

    # -- the RVO2 scene ------------------------------------------------------------------
    def _disc(self, ob: Sensed) -> tuple[np.ndarray, float]:
        """(centre offset from the reference point, radius) of an obstacle's agent: the
        raw shape's minimum bounding circle grown by the margin (cached by index)."""
        disc = self._discs.get(ob.index)
        if disc is None:
            import shapely

            shape = shapely.Polygon(np.asarray(ob.shape, float))
            c = shapely.minimum_bounding_circle(shape).centroid
            r = float(shapely.minimum_bounding_radius(shape))
            disc = (np.array([c.x, c.y]), r * (1 + 1e-9) + self.ctx.margin + self.ctx.tol)
            self._discs[ob.index] = disc
        return disc

    def orca_velocity(self, t: float, pos, pref, known: list[Sensed]) -> tuple[np.ndarray, bool]:
        """One RVO2 step for the robot at ``pos``: its new velocity.

        Parameters
        ----------
        t : float
            Current time, s.
        pos : array_like, shape (2,)
            The robot's position.
        pref : array_like, shape (2,)
            Its preferred velocity, m/s.
        known : list of Sensed
            The sensed obstacles (agents at their predicted positions, with their sensed
            velocities).

        Returns
        -------
        velocity : numpy.ndarray, shape (2,)
            ORCA's new velocity (single precision, as RVO2 computes it).
        feasible : bool
            Whether it satisfies every ORCA half-plane (False: RVO2 found no common
            solution and returned the least violating velocity).
        """
        ctx = self.ctx
        rvo = self._rvo
        pos = np.asarray(pos, dtype=float)
        T = ctx.period
        far = 2.0 * max(ctx.world[2] - ctx.world[0], ctx.world[3] - ctx.world[1])
        n = len(known)
        sim = rvo.RVOSimulator(T, far, n + 1, self.time_horizon, self.time_horizon_obst,
                               0.0, ctx.max_speed)
        reach = ctx.max_speed * self.time_horizon_obst + ctx.backoff + 1.0
        lo, hi = pos - reach, pos + reach
        if len(self._static):
            near = np.flatnonzero(np.all(self._lo <= hi, axis=1) & np.all(self._hi >= lo, axis=1))
            for i in near:
                sim.add_obstacle([tuple(v) for v in (self._static[i] - pos)])
        x0, y0, x1, y1 = ctx.world
        if lo[0] < x0 or lo[1] < y0 or hi[0] > x1 or hi[1] > y1:
            sim.add_obstacle([tuple(v) for v in (self._border - pos)])
        sim.process_obstacles()
        me = sim.add_agent((0.0, 0.0), far, n, self.time_horizon, self.time_horizon_obst, 0.0,
                           ctx.max_speed, tuple(map(float, self._v_last)))
        sim.set_agent_pref_velocity(me, tuple(map(float, pref)))
        for ob in known:
            off, r = self._disc(ob)
            p = ob.position(t) + off - pos
            v = tuple(map(float, ob.v))
            a = sim.add_agent(tuple(map(float, p)), 0.0, 0, self.time_horizon,
                              self.time_horizon_obst, r, ob.speed + 1e-6, v)
            sim.set_agent_pref_velocity(a, v)
        sim.do_step()
        v = np.array(sim.get_agent_velocity(me).to_tuple(), dtype=float)
        feasible = True
        for j in range(sim.get_agent_num_orca_lines(me)):
            (dx, dy), (px, py) = sim.get_agent_orca_line(me, j)  # (direction, point)
            # RVO2: v violates the line when det(direction, point - v) > 0
            if dx * (py - v[1]) - dy * (px - v[0]) > 1e-4 * (1.0 + math.hypot(px, py)):
                feasible = False
                break
        return v, feasible

    # -- the decision ------------------------------------------------------------------
    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One ORCA decision (see :class:`~gwac.online.strategy.Strategy`).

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
            A move at the velocity taken for one sensing period (``cruise``, ``accelerate``
            or ``evade``), or standing still for one period (``wait``, or ``evade`` when
            nothing was free).
        """
        ctx, vo = self.ctx, self.vo
        T = ctx.period
        if t <= 0.0:
            self._reset()
        pos = route.points[0]
        events: list[dict] = []
        if len(route.points) < 2:  # at the goal
            return Decision(DecisionKind.WAIT, route, np.array([[0.0, t], [0.0, t + T]]),
                            until=t + T, standing=True, wait_at=pos)
        if (self._via is not None and len(route.points) > 2
                and np.allclose(route.points[1], self._via, rtol=0.0, atol=1e-9)):
            # a move cut short by news: head for the route's vertex, not the move's end
            route = Route(np.vstack([pos[None, :], route.points[2:]]))
        self._via = None
        route = _reroute(self, vo, t, pos, route, known, events)
        target = route.points[1]
        dvec = target - pos
        dist = float(math.hypot(dvec[0], dvec[1]))
        u = dvec / dist
        pref = u * ctx.speed
        # the preferred velocity against the sensed obstacles (as vo counts contacts)
        k0, idx0 = vo._contacts(t, pos, pref[None, :], known)
        meets = [int(idx0[m]) for m in np.argsort(k0[0], kind="stable")
                 if math.isfinite(k0[0, m])] if k0.shape[1] else []
        # blocked: turn the preferred velocity a little to the right, so that a head-on
        # meeting is not a perfectly symmetric one (ORCA would only slow down and back off)
        c, sn = math.cos(self.turn), math.sin(self.turn)
        ask = np.array([c * pref[0] + sn * pref[1], -sn * pref[0] + c * pref[1]]) if meets \
            else pref
        v, feasible = self.orca_velocity(t, pos, ask, known)
        s = float(math.hypot(v[0], v[1]))
        ok = bool(np.all(np.isfinite(v)))
        if not ok:
            s = 0.0
        if s <= 1e-9 * max(1.0, ctx.max_speed):
            v, s = np.zeros(2), 0.0
        aim = s > 0.0 and float(v @ u) > 0.0 and abs(u[0] * v[1] - u[1] * v[0]) <= _AIM_RAD * s
        if aim:
            v = u * s
            static_ok = True  # along the route's segment to the target: free
        elif s > 0.0:
            end = pos + v * (T + vo.stop_time)
            static_ok = bool(vo._static_free(pos[None, :], end[None, :])[0])
        else:
            static_ok = ok
        fallback = not static_ok
        if fallback:  # the safety net: the best free vo candidate, else stand
            v, free = self._fallback(t, pos, target, dist, u, known)
            feasible = free
            s = float(math.hypot(v[0], v[1]))
            aim = s > 0.0 and abs(u[0] * v[1] - u[1] * v[0]) <= _AIM_RAD * s and v @ u > 0
        orca_v = v.copy()
        # the velocity taken, against the sensed obstacles
        k, idx = vo._contacts(t, pos, v[None, :], known)
        if k.shape[1]:
            jm = int(np.argmin(k[0]))
            key = float(k[0, jm])
            first = int(idx[jm]) if math.isfinite(key) else None
        else:
            key, first = math.inf, None
        obstacle = first if first is not None else (meets[0] if meets else None)
        # stuck: the remaining route has not got shorter for a while, and an obstacle
        # standing still blocks the preferred velocity (as vo counts it)
        if route.length < self._best_left - 0.5 * ctx.speed * T:
            self._best_left, self._best_t = route.length, t
        stopped = {ob.index for ob in known if ob.stopped}
        if any(m in stopped for m in meets):
            if self._stuck_since is None:
                self._stuck_since = t
        else:
            self._stuck_since = None
        self.last = {"orca": orca_v, "feasible": feasible, "static_ok": static_ok,
                     "velocity": v, "fallback": fallback, "target": target}
        self._v_last = v.copy()
        if s == 0.0:
            knots = np.array([[0.0, t], [0.0, t + T]])
            kind = DecisionKind.WAIT if feasible else DecisionKind.EVADE
            vo._fast_until = -math.inf
            new = route
        elif aim and s * T >= dist - 1e-12:  # straight to the target, ends there
            knots = np.array([[0.0, t], [dist, t + dist / s]])
            new = route
            kind = vo._moving_kind(t, s, feasible)
        elif aim:  # along the route's segment
            knots = np.array([[0.0, t], [s * T, t + T]])
            new = route
            kind = vo._moving_kind(t, s, feasible)
        else:
            self._via = pos + v * T
            new = Route(np.vstack([pos[None, :], self._via[None, :], route.points[1:]]))
            knots = np.array([[0.0, t], [s * T, t + T]])
            kind = vo._moving_kind(t, s, feasible)
        state = (kind, obstacle if kind in (DecisionKind.WAIT, DecisionKind.EVADE) else None)
        if state != self._state:
            if kind is DecisionKind.WAIT:
                events.append({"kind": EventKind.WAIT, "obstacle": obstacle, "duration": T,
                               "at": _pt(pos)})
            elif kind is DecisionKind.ACCELERATE:
                events.append({"kind": EventKind.ACCELERATE, "obstacle": obstacle, "speed": s,
                               "from": _pt(pos), "to": _pt(new.point_at(knots[-1, 0]))})
            elif kind is DecisionKind.EVADE:
                ev = {"kind": EventKind.EVADE, "obstacle": obstacle,
                      "clearance": vo._clearance(t, pos, v, known),
                      "contact_in": key if math.isfinite(key) else None, "speed": s}
                if s == 0.0:
                    ev["at"] = _pt(pos)
                else:
                    ev.update({"from": _pt(pos), "to": _pt(new.point_at(knots[-1, 0]))})
                events.append(ev)
            self._state = state
        return Decision(kind, new, knots, obstacle=obstacle, speed=s, until=t + T,
                        events=events, meets=meets, standing=s == 0.0,
                        wait_at=pos if s == 0.0 else None)

    def _replan_around(self, t: float, pos: np.ndarray, goal: np.ndarray,
                       standing: list[Sensed]) -> np.ndarray | None:
        """The exact shortest path from ``pos`` to ``goal`` around the static obstacles and
        the discs of the obstacles standing still, where they stand (as polygons of 16 sides
        inscribed in their discs; those that hold the robot are left out). The discs, not
        the enlarged shapes as ``vo`` takes them: a disc is what stops ORCA."""
        extra = []
        ang = 2.0 * np.pi * np.arange(16) / 16
        ring = np.column_stack([np.cos(ang), np.sin(ang)])
        for ob in standing:
            off, r = self._disc(ob)
            c = ob.position(t) + off
            if math.hypot(*(pos - c)) < r * math.cos(math.pi / 16) - self.ctx.backoff:
                continue
            extra.append(c + r * ring)
        if not extra:
            return None
        return self.vo.plan_around(pos, goal, extra)

    def _fallback(self, t: float, pos: np.ndarray, target: np.ndarray, dist: float,
                  u: np.ndarray, known: list[Sensed]) -> tuple[np.ndarray, bool]:
        """The best free ``vo`` candidate -- free of the static obstacles over the period
        plus the stopping stretch (moves at the target up to it), and of the sensed
        obstacles over the ``vo`` horizon; most progress towards the target (capped at
        cruise), then the slowest, then the nearest to the last velocity -- and whether one
        was free. When none is, the candidate free of the static obstacles whose first
        predicted contact is latest (standing still among them), as ``vo`` chooses."""
        vo, ctx = self.vo, self.ctx
        T = ctx.period
        V = vo.candidates(pos, target)
        sp = vo._cand_speed
        aim = vo._cand_heading == 0
        static_ok, _ = vo._standing(pos, V, target, dist, T + vo.stop_time)  # one level
        key, _ = vo.contact_keys(t, pos, V, known)
        free = static_ok & np.isinf(key)
        some_free = bool(free.any())
        cand = np.flatnonzero(free if some_free else static_ok)
        # without a free one: the latest first contact (vo's own rule when none is free)
        late = np.zeros(len(cand)) if some_free else key[cand]
        cap = np.where(aim, ctx.speed, min(ctx.speed, dist / T))
        progress = np.round(np.minimum(V @ u, cap), 9)
        dev = np.round(np.hypot(*(V[cand] - self._v_last).T), 9)
        order = np.lexsort((vo._cand_heading[cand], dev, sp[cand], -progress[cand], -late))
        return V[int(cand[order[0]])].copy(), some_free
