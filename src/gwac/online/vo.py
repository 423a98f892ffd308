"""The ``vo`` strategy: a sampling velocity-obstacle robot, the baseline beside ``gwac``.

Every decision (the simulator asks once per sensing period, and at once on news from
sensing), :class:`VOStrategy` samples candidate velocities -- ``headings`` directions (the
first one pointing at the target) times ``speeds`` speeds evenly spaced up to ``max_speed``
(plus the cruise speed when it is not one of them), plus standing still -- and keeps those that
are *free*:

* **static obstacles and the world**: the straight move over one sensing period plus a
  stopping stretch of ``stop_time`` seconds (default one more period) must be free of the
  enlarged static obstacles (:func:`gwac.geometry.segments_free`, one call for all
  candidates) and end in the world. Beyond that the candidate is taken to go on until its
  straight move would meet a static obstacle or the world's border (checked at a quarter,
  half, three quarters and all of the horizon) and to stand there: so a velocity is never
  called free of the moving obstacles by a way out of their path that runs through a wall
  (a person walking along a wall would herd the robot in front of it), and a wall ahead does
  not forbid a velocity that is safe for a while. Moves straight at the target are checked
  up to it, and then taken to go on straight (along the route);
* **moving obstacles**: every sensed obstacle is predicted at constant velocity
  (:meth:`Sensed.position`); following the candidate's motion (moving, then standing) for
  ``horizon`` seconds, the robot must stay outside every obstacle's enlarged convex shape
  (:meth:`DynamicContext.hull_hp`, grown by ``slack``; touching it is allowed). Relative to
  an obstacle the robot moves on straight pieces, so its first contact time is a half-plane
  interval clip (Cyrus-Beck) per piece, computed for every candidate x obstacle pair in a
  compiled kernel (:func:`gwac.online._kernels.contact_keys`), after a cheap bounding-circle
  test of the pair.

The *target* is the next vertex of the route (``route.points[1]``). When the straight segment
from the robot to it is not free of the static obstacles (the robot has been pushed off its
path), the robot replans from where it stands to the goal with the exact planner
(:class:`gwac.planning.queries.QueryPlanner`, prepared once per run) and follows that path.
When it has made no progress for ``trap_wait`` seconds (the scenario's
``planner.dynamic.trap_wait``) with the preferred velocity blocked by an obstacle standing
still, it replans around the obstacles standing still (their enlarged shapes where they
stand join the static ones), and tries again after another ``trap_wait`` if that fails.

Among the free candidates the robot takes the one that makes most *progress* towards the
target -- the velocity's component along the direction to the target, capped at the cruise
speed (a move that does not stop at the target gets no credit for passing it; one not aimed
at the target that could get to it within the period, how much nearer to it it ends, since
0.12.2) --, the
slower one on a tie (then the one nearest the last velocity, so that of two mirror images it
keeps the side it took). When none is free it takes the one whose first predicted contact is
latest (an ``evade`` decision); against an obstacle that already holds the robot, the
candidate that leaves it soonest comes first. With ``evade="clearance"`` (what the ``gwac``
strategy steers with in a crowd) it takes instead the candidate that goes least deep into the
obstacles' enlarged shapes over the next ``evade_horizon`` seconds (:meth:`VOStrategy.gaps`,
sampled every sensing period); among those that stay out of them that long, the latest
contact, then the most progress, as above.

A move lasts one sensing period (``until = t + period``); a move straight at the target that
gets there sooner ends at the target (at the goal, the run ends there). Standing still is a
``wait``. The decision's ``meets`` are the sensed obstacles that make the preferred velocity
(straight at the target at cruise speed) not free, earliest contact first. Events are logged
only when the kind of decision changes: a ``wait`` when the robot starts standing, an
``accelerate`` when it starts moving faster than cruise (the episode ends, with the
simulator's ``cruise`` event, after ``accelerate_hold`` seconds at up to cruise speed), an
``evade`` when no candidate is free (with the ``clearance`` it expects to the raw shapes over
the horizon, and ``contact_in``, the seconds to the first predicted contact, negative when an
obstacle's enlarged shape holds the robot already), a ``replan`` for a new global path
(``around``: the obstacles standing still it goes round, empty for a replan around the static
obstacles only, which is not logged again when the robot, pushed off its way once more,
replans the same way).

Examples
--------
>>> from gwac.scenario import load_scenario
>>> from gwac.online.simulate import simulate
>>> run = simulate(load_scenario("fig5"), method="exact", strategy="vo")
>>> run.status.value, run.audit.ok, run.strategy
('reached', True, 'vo')
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..geometry.convex import offset_vertices
from ..geometry.polygons import enlarge_polygon, in_world
from ..geometry.predicates import segments_free
from ._kernels import contact_keys, min_gaps
from .context import DynamicContext
from .decision import Decision, _pt
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed, motion_arrays

__all__ = ["VOStrategy"]

#: Time resolution of the contact test: an interval shorter than this is a touch, not a contact.
_TIME_EPS = 1e-9


def _circumradius(n: np.ndarray, c: np.ndarray, ob: Sensed, ctx: DynamicContext,
                  grow: float = 0.0) -> float:
    """Radius around the reference point of a circle holding the half-plane polygon
    ``n . x <= c + grow`` (its vertices; the shape enlarged by ``margin + grow``, its bounding
    box, when two consecutive edges are parallel)."""
    vert = offset_vertices(n, c + grow)
    if not np.all(np.isfinite(vert)):
        vert = enlarge_polygon(np.asarray(ob.shape, float), ctx.margin + grow, ctx.mode)
        lo, hi = vert.min(axis=0), vert.max(axis=0)
        vert = np.array([lo, hi, [lo[0], hi[1]], [hi[0], lo[1]]])
    return float(np.max(np.hypot(vert[:, 0], vert[:, 1]))) * (1 + 1e-9) + ctx.tol


class VOStrategy:
    """A sampling velocity-obstacle robot (the ``vo`` strategy; see :mod:`gwac.online.vo`).

    Parameters
    ----------
    ctx : DynamicContext
        The run's fixed context (scene, robot, sensing period, margin).
    headings : int, optional
        Number of candidate directions, evenly spaced, the first towards the target
        (default 16).
    speeds : int, optional
        Number of candidate speeds, evenly spaced in ``(0, max_speed]``; the cruise speed is
        added when it is not one of them (default 9).
    horizon : float, optional
        Seconds of constant-velocity prediction a candidate must stay free for (default 3).
    stop_time : float, optional
        Seconds of motion beyond the sensing period that must be free of the static obstacles
        and in the world for a candidate to be taken at all (default: one sensing period).
    slack : float, optional
        Metres added to every side of the moving obstacles' enlarged shapes (default 0).
    accelerate_hold : float, optional
        Seconds a decision stays ``accelerate`` after the last move faster than cruise (so
        that a crowd's push and pull does not log an event every period; default 1).
    evade : {"latest", "clearance"}, optional
        Which candidate to take when none is free: the latest first contact (default, the
        baseline's rule), or the one least deep in the enlarged shapes over ``evade_horizon``.
    evade_horizon : float, optional
        Seconds over which ``evade="clearance"`` compares the candidates (default 1.5).
    evade_near : float, optional
        With ``evade="clearance"`` only: when given, seconds (> 0; shorter than
        ``evade_horizon`` to make a difference) of a first, shorter look: the
        candidates are ranked by how far they keep out of the enlarged shapes over the next
        ``evade_near`` seconds first (up to ``buffer``), and only among equals by the gap over
        ``evade_horizon`` (default: none, the ``evade_horizon`` only). A contact soon is
        certain, a later one may be avoided by the decisions in between. The ``gwac``
        strategy's steering uses 0.5 s (:data:`gwac.online.strategy.STEER_EVADE_NEAR`).
    foresight : float, optional
        When given, seconds (longer than ``horizon``) that the free candidates are checked
        for too; those that stay free that long are preferred, if any (default: none).
    buffer : float, optional
        Metres of clearance beyond the enlarged shapes that the free candidates should keep
        over ``buffer_horizon`` (default 0: none). A free candidate that comes closer counts
        ``buffer_cost`` m/s less progress per metre it falls short; with ``evade="clearance"``
        the evade's gaps count up to ``buffer`` instead of 0. The ``gwac`` strategy's
        steering uses 0.1 m (:data:`gwac.online.strategy.STEER_BUFFER`).
    buffer_horizon : float, optional
        Seconds over which the buffer is checked (default 0.5).
    buffer_cost : float, optional
        Progress, m/s, given up per metre short of the buffer (default 2).
    problem : Problem, optional
        The run's prepared problem, for replanning; default ``ctx.problem`` when the context
        has it, else the static obstacles of ``ctx.static_packed``.

    Attributes
    ----------
    name : str
        ``"vo"``.
    last : dict
        What the last decision saw: ``velocities`` (n, 2) candidates, ``free`` (n,) bool,
        ``static_ok`` (n,) bool, ``contact`` (n,) first-contact keys (``inf``: free), ``chosen``
        (index), ``target`` and ``route`` (the route it headed along, after any replan).

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> ctx = DynamicContext.from_problem(load_scenario("fig5"))
    >>> vo = VOStrategy(ctx)
    >>> len(vo.candidates([0.0, 0.0], [1.0, 0.0]))  # 16 headings x 10 speeds (9 + cruise) + 1
    161
    """

    name = "vo"

    def __init__(self, ctx: DynamicContext, *, headings: int = 16, speeds: int = 9,
                 horizon: float = 3.0, stop_time: float | None = None, slack: float = 0.0,
                 accelerate_hold: float = 1.0, problem: Any = None, evade: str = "latest",
                 evade_horizon: float = 1.5, foresight: float | None = None,
                 buffer: float = 0.0, buffer_horizon: float = 0.5, buffer_cost: float = 2.0,
                 evade_near: float | None = None):
        if (headings < 1 or speeds < 1 or evade not in ("latest", "clearance")
                or (foresight is not None and not foresight > horizon)
                or not buffer >= 0.0 or not buffer_horizon > 0.0 or not buffer_cost >= 0.0
                or (evade_near is not None
                    and not (evade_near > 0.0 and evade == "clearance"))):
            from ..errors import OptionError

            raise OptionError(f"vo needs at least one heading and one speed, evade "
                              f"'latest' or 'clearance', a foresight longer than the "
                              f"horizon, a buffer and buffer_cost >= 0 and a buffer_horizon "
                              f"> 0, and evade_near > 0 with evade='clearance' only, got "
                              f"headings={headings}, "
                              f"speeds={speeds}, evade={evade!r}, foresight={foresight!r}, "
                              f"buffer={buffer!r}, buffer_horizon={buffer_horizon!r}, "
                              f"buffer_cost={buffer_cost!r}, evade_near={evade_near!r}")
        self.evade = evade
        self.buffer = float(buffer)
        self.buffer_horizon = float(buffer_horizon)
        self.buffer_cost = float(buffer_cost)
        self.evade_horizon = float(evade_horizon)
        self.evade_near = None if evade_near is None else float(evade_near)
        self.foresight = None if foresight is None else float(foresight)
        self.ctx = ctx
        self.horizon = float(horizon)
        self.stop_time = float(ctx.period if stop_time is None else stop_time)
        self.slack = float(slack)
        self.problem = problem if problem is not None else getattr(ctx, "problem", None)
        ang = 2.0 * np.pi * np.arange(headings) / headings
        self._fan = np.column_stack([np.cos(ang), np.sin(ang)])  # heading 0 = (1, 0)
        sp = list(np.linspace(ctx.max_speed / speeds, ctx.max_speed, speeds))
        if not any(abs(s - ctx.speed) <= 1e-9 for s in sp) and ctx.speed <= ctx.max_speed:
            sp.append(ctx.speed)
        self._speeds = np.asarray(sorted(sp), dtype=float)
        # candidate layout: 0 = stand, then speed-major (speed i, heading k)
        self._cand_speed = np.concatenate([[0.0], np.repeat(self._speeds, headings)])
        self._cand_heading = np.concatenate([[-1], np.tile(np.arange(headings), len(sp))])
        # the preferred velocity: straight at the target at cruise speed
        self._pref = 1 + int(np.argmin(np.abs(self._speeds - ctx.speed))) * headings
        self._planner = None
        self._table: dict[int, int] = {}
        self._hps: list = []
        self._N = np.zeros((1, 0, 2))
        self._C = np.ones((1, 0))
        self._R = np.zeros(0)
        self._Rb = np.zeros(0)  # the same, of the shapes grown by ``buffer``
        self._Rs = np.zeros(0)  # the same, of the shapes grown by ``slack``
        self._known_arrs: dict[tuple, tuple] = {}  # the last two lists' arrays (_arrays)
        self._levels: dict[float, np.ndarray] = {}  # the static check's instants, by horizon
        self._polygons: dict[int, tuple] = {}  # id(shape) -> (shape, polygon), for _clearance
        self._state: tuple | None = None
        self._fast_until = -math.inf
        self._v_last = np.zeros(2)
        self._replanned: np.ndarray | None = None
        self._stuck_since: float | None = None
        self._best_left, self._best_t = math.inf, 0.0
        self.accelerate_hold = float(accelerate_hold)
        self.last: dict = {}

    # -- candidates ------------------------------------------------------------------
    def candidates(self, pos, target) -> np.ndarray:
        """The candidate velocities at ``pos`` for ``target``.

        Parameters
        ----------
        pos : array_like, shape (2,)
            The robot's position.
        target : array_like, shape (2,)
            The point it heads for (the fan's first heading points at it; any direction when
            it is ``pos`` itself).

        Returns
        -------
        numpy.ndarray, shape (n, 2)
            Row 0 is standing still; then ``headings`` directions at each speed, slowest
            first.
        """
        d = np.asarray(target, float) - np.asarray(pos, float)
        L = math.hypot(d[0], d[1])
        ux, uy = (d / L) if L > 0 else (1.0, 0.0)
        rot = np.array([[ux, -uy], [uy, ux]])
        dirs = self._fan @ rot.T
        moving = (self._speeds[:, None, None] * dirs[None]).reshape(-1, 2)
        return np.vstack([np.zeros((1, 2)), moving])

    # -- the sensed obstacles as arrays ------------------------------------------------
    def _hull_rows(self, known: list[Sensed]) -> np.ndarray:
        """Rows of the padded half-plane table for the obstacles of ``known``."""
        get = self._table.get
        rows = np.fromiter((get(ob.index, -1) for ob in known), dtype=np.int64,
                           count=len(known))
        if len(rows) and rows.min() >= 0:
            return rows  # (all in the table already: the usual case)
        new = [ob for ob in known if ob.index not in self._table]
        if new:
            hps = list(self._hps)
            radii = list(self._R)
            radii_b = list(self._Rb)
            radii_s = list(self._Rs)
            for ob in new:
                n, c = self.ctx.hull_hp(ob, 0.0)
                self._table[ob.index] = len(hps)
                hps.append((n, c))
                self._hps.append((n, c))
                radii.append(_circumradius(n, c, ob, self.ctx))
                radii_b.append(_circumradius(n, c, ob, self.ctx, self.buffer)
                               if self.buffer else radii[-1])
                radii_s.append(_circumradius(n, c, ob, self.ctx, self.slack)
                               if self.slack else radii[-1])
            E = max(len(c) for _, c in hps)
            N = np.zeros((E, len(hps), 2))
            C = np.ones((E, len(hps)))  # padding: 0 . x <= 1, always true
            for r, (n, c) in enumerate(hps):
                N[:len(c), r] = n
                C[:len(c), r] = c
            self._N, self._C, self._R = N, C, np.asarray(radii, dtype=float)
            self._Rb = np.asarray(radii_b, dtype=float)
            self._Rs = np.asarray(radii_s, dtype=float)
        return np.fromiter((self._table[ob.index] for ob in known), dtype=np.int64,
                           count=len(known))

    def _arrays(self, known: list[Sensed]):
        """(index, reference point, velocity, sensing time, table row) of the sensed
        obstacles; rebuilt only when ``known`` holds other objects than both of the last two
        lists built (the ``gwac`` strategy counts the people in range in one list and steers
        among them and their second predictions in another)."""
        key = tuple(map(id, known))
        got = self._known_arrs.get(key)
        if got is None:
            idx = np.fromiter((ob.index for ob in known), dtype=np.int64, count=len(known))
            q, v, ts = motion_arrays(known)
            rows = self._hull_rows(known)
            if len(self._known_arrs) >= 2:
                del self._known_arrs[next(iter(self._known_arrs))]  # the older one
            got = self._known_arrs[key] = (idx, q, v, ts, rows, list(known))  # ids kept alive
        return got[:5]

    def _within_reach(self, t: float, pos: np.ndarray, known: list[Sensed], H: float,
                      grown: str | None = None):
        """(index, robot relative to the reference point, velocity, table row) of the sensed
        obstacles that can come within reach of the robot in ``H`` seconds (their enlarged
        shapes' circumradius, or with ``grown`` ``"buffer"`` or ``"slack"`` that of the
        shapes grown by it); the others are left out."""
        idx, q, u, ts, rows = self._arrays(known)
        r0 = pos[None, :] - (q + u * (t - ts)[:, None])
        R = {None: self._R, "buffer": self._Rb, "slack": self._Rs}[grown]
        reach = (self.ctx.max_speed + np.hypot(u[:, 0], u[:, 1])) * H + R[rows]
        near = np.flatnonzero(np.hypot(r0[:, 0], r0[:, 1]) <= reach)
        return idx[near], r0[near], u[near], rows[near]

    def contact_keys(self, t: float, pos, velocities, known: list[Sensed]):
        """First predicted contact of each candidate velocity with the sensed obstacles.

        Parameters
        ----------
        t : float
            Current time, s.
        pos : array_like, shape (2,)
            The robot's position.
        velocities : array_like, shape (n, 2)
            The candidate velocities, m/s.
        known : list of Sensed
            The sensed obstacles.

        Returns
        -------
        key : numpy.ndarray, shape (n,)
            Seconds from ``t`` to the first contact within ``horizon`` (``inf``: free); for an
            obstacle whose enlarged shape already holds the robot, minus the time the
            candidate takes to leave it (so larger is better throughout).
        first : numpy.ndarray of int, shape (n,)
            ``Sensed.index`` of the obstacle of that contact (-1 when free).
        """
        k, idx = self._contacts(t, pos, velocities, known)
        n = len(k)
        if not k.shape[1]:
            return np.full(n, np.inf), np.full(n, -1, dtype=np.int64)
        j = np.argmin(k, axis=1)
        key = k[np.arange(n), j]
        return key, np.where(np.isfinite(key), idx[j], -1)

    def _contacts(self, t: float, pos, velocities, known: list[Sensed], stand=None,
                  horizon: float | None = None):
        """(n, M) contact keys of the candidates against the M obstacles within reach, and
        those obstacles' indices. ``stand`` (n,): seconds after which a candidate stops and
        stands (default: it moves for the whole horizon, ``self.horizon`` by default)."""
        pos = np.asarray(pos, dtype=float)
        V = np.asarray(velocities, dtype=float).reshape(-1, 2)
        H = self.horizon if horizon is None else float(horizon)
        ts_c = np.full(len(V), H) if stand is None else np.minimum(np.asarray(stand, float), H)
        none = (np.full((len(V), 0), np.inf), np.zeros(0, dtype=np.int64))
        if not known:
            return none
        idx, r0, u, rows = self._within_reach(t, pos, known, H,
                                              "slack" if self.slack else None)
        if not len(idx):
            return none
        # compiled (gwac.online._kernels.contact_keys): per pair, the moving part and then
        # the standing part, each clipped exactly against the hull when it comes within the
        # hull's circumradius; the slack counts except where the robot is already in the ring
        k = contact_keys(self._N, self._C, self._R, self._Rs, rows, float(self.slack), r0, u,
                         np.ascontiguousarray(V), np.ascontiguousarray(ts_c), H, _TIME_EPS)
        return k, idx

    def gaps(self, t: float, pos, velocities, known: list[Sensed], stand=None,
             horizon: float | None = None) -> np.ndarray:
        """How far each candidate keeps out of the sensed obstacles' enlarged shapes.

        The robot moves at the candidate velocity (and stands after ``stand`` seconds), every
        obstacle at its sensed velocity; at every sensing period up to ``horizon`` the
        robot's *gap* to an obstacle is the largest of its signed distances to the lines of
        the obstacle's enlarged convex shape (:meth:`DynamicContext.hull_hp`): positive
        outside, and inside minus the distance to the nearest side. Compiled
        (:func:`gwac.online._kernels.min_gaps`), over candidates x instants x obstacles x
        sides.

        Parameters
        ----------
        t : float
            Current time, s.
        pos : array_like, shape (2,)
            The robot's position.
        velocities : array_like, shape (n, 2)
            The candidate velocities, m/s.
        known : list of Sensed
            The sensed obstacles.
        stand : array_like, shape (n,), optional
            Seconds after which each candidate stands (default: it moves throughout).
        horizon : float, optional
            Seconds (default ``evade_horizon``).

        Returns
        -------
        numpy.ndarray, shape (n,)
            The smallest gap of each candidate over the instants and obstacles, m (``inf``
            when no obstacle can come near, or with a ``buffer`` within it of the enlarged
            shapes); negative: that deep in an enlarged shape.

        Examples
        --------
        >>> from gwac.scenario import load_scenario
        >>> from gwac.online.route import Sensed
        >>> ctx = DynamicContext.from_problem(load_scenario("fig5"))
        >>> vo = VOStrategy(ctx)
        >>> square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        >>> ob = Sensed(99, 0.0, np.array([5.0, 0.0]), np.array([-1.0, 0.0]), square)
        >>> g = vo.gaps(0.0, [0.0, 0.0], [[0.0, 0.0], [-2.0, 0.0]], [ob], horizon=2.0)
        >>> np.round(g, 3)  # fig5's margin is 0: standing, 2 m left at 2 s; fleeing, 4.1 at 0.1 s
        array([2. , 4.1])
        """
        H = self.evade_horizon if horizon is None else float(horizon)
        V = np.asarray(velocities, dtype=float).reshape(-1, 2)
        pos = np.asarray(pos, dtype=float)
        steps = max(1, int(math.ceil(H / self.ctx.period - 1e-9)))
        taus = np.minimum(np.arange(1, steps + 1) * self.ctx.period, H)      # (S,)
        if not known:
            return np.full(len(V), np.inf)
        # with a buffer, the gaps below it count too: obstacles within reach of the shapes
        # grown by it
        idx, r0, u, rows = self._within_reach(t, pos, known, H,
                                              "buffer" if self.buffer else None)
        if not len(idx):
            return np.full(len(V), np.inf)
        move = np.broadcast_to(taus, (len(V), len(taus))) if stand is None else np.minimum(
            taus[None, :], np.asarray(stand, dtype=float)[:, None])          # (n, S)
        return min_gaps(self._N, self._C, rows, r0, u, np.ascontiguousarray(V),
                        np.ascontiguousarray(move), taus)

    # -- replanning ---------------------------------------------------------------------
    def _replan(self, pos: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        """The exact shortest path from ``pos`` to ``goal`` among the static obstacles."""
        if self.problem is not None:
            if self._planner is None:
                from ..planning.queries import QueryPlanner

                self._planner = QueryPlanner(self.problem)
            res = self._planner.plan(pos, goal)
            ok = res.ok and len(res.path) >= 2
            return np.asarray(res.path, dtype=float) if ok else None
        return self.plan_around(pos, goal, [])

    def static_polygons(self) -> list[np.ndarray]:
        """The enlarged static obstacles as vertex arrays: the problem's polygons, or those
        of the context's packed obstacles when there is no problem.

        Returns
        -------
        list of numpy.ndarray
        """
        if self.problem is not None:
            return list(self.problem.polygons)
        pk = self.ctx.static_packed
        return [pk.V[pk.off[i]:pk.off[i + 1]] for i in range(pk.count)]

    def plan_around(self, pos: np.ndarray, goal: np.ndarray,
                    extra: list[np.ndarray]) -> np.ndarray | None:
        """The exact shortest path from ``pos`` to ``goal`` around the static obstacles and
        the polygons ``extra`` (:func:`gwac.planning.exact.exact_plan`), None when there is
        none.

        Parameters
        ----------
        pos, goal : numpy.ndarray, shape (2,)
            The ends.
        extra : list of numpy.ndarray
            More obstacles (vertex arrays), e.g. obstacles standing still where they stand.

        Returns
        -------
        numpy.ndarray or None
            The path's points, ``pos`` first.
        """
        from ..planning.exact import exact_plan

        polys = [*self.static_polygons(), *extra]
        _, nodes = exact_plan(polys, pos, goal, self.ctx.world)
        if not nodes:
            return None
        return np.concatenate([*polys, [pos, goal]])[nodes]

    def _replan_around(self, t: float, pos: np.ndarray, goal: np.ndarray,
                       standing: list[Sensed]) -> np.ndarray | None:
        """The exact shortest path from ``pos`` to ``goal`` around the static obstacles and
        the enlarged shapes of the obstacles standing still, placed where they stand (those
        that hold the robot left out)."""
        extra = []
        for ob in standing:
            n, c = self.ctx.hull_hp(ob, self.ctx.backoff)
            here = ob.position(t)
            if np.all(n @ (pos - here) < c):
                continue
            vert = offset_vertices(n, c)
            if np.all(np.isfinite(vert)):
                extra.append(vert + here)
        if not extra:
            return None
        return self.plan_around(pos, goal, extra)

    def _static_free(self, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
        ok = in_world(Q, self.ctx.world, self.ctx.tol)
        if self.ctx.static_packed.count:
            sel = np.flatnonzero(ok)
            ok[sel] = segments_free(P[sel], Q[sel], self.ctx.static_packed, self.ctx.tol)
        return ok

    # -- the decision -------------------------------------------------------------------
    def _standing(self, pos: np.ndarray, V: np.ndarray, target: np.ndarray, dist: float,
                  H: float) -> tuple[np.ndarray, np.ndarray]:
        """(static_ok, stand) of the candidates over ``H`` seconds: whether the first period
        plus the stopping stretch is free of the static obstacles and in the world, and when
        each candidate stands (its straight move meets a static obstacle or the border at
        the next fraction of ``H``; ``H``: it moves throughout)."""
        sp = self._cand_speed
        aim = self._cand_heading == 0
        levels = self._levels.get(H)
        if levels is None:
            t_check = self.ctx.period + self.stop_time
            levels = self._levels[H] = np.unique(
                np.clip([t_check, 0.25 * H, 0.5 * H, 0.75 * H, H], t_check, None))
        reach = sp[None, :] * levels[:, None]                  # (levels, n)
        ends = pos + V[None, :, :] * levels[:, None, None]
        clip = aim[None, :] & (reach >= dist)
        ends[clip] = target
        ok = self._static_free(np.broadcast_to(pos, ends.shape).reshape(-1, 2),
                               ends.reshape(-1, 2)).reshape(len(levels), len(V))
        ok[:, 0] = True
        ok = np.logical_and.accumulate(ok, axis=0)             # free up to each level
        stand = np.where(ok.any(axis=0), levels[np.maximum(ok.sum(axis=0) - 1, 0)], 0.0)
        stand[aim & (sp * H >= dist)] = H
        stand[ok[-1]] = H
        stand[0] = H
        return ok[0], stand

    def _foreseen(self, t: float, pos: np.ndarray, V: np.ndarray, known: list[Sensed],
                  target: np.ndarray, dist: float, ranked: np.ndarray, best: int) -> int:
        """The first of the free candidates ``ranked`` (best first) that stays free for
        ``foresight`` seconds too, checked a few at a time in that order; ``best`` when none
        does."""
        F = self.foresight
        _, stand = self._standing(pos, V, target, dist, F)
        for lo in range(0, len(ranked), 8):
            chunk = ranked[lo:lo + 8]
            k, _ = self._contacts(t, pos, V[chunk], known, stand[chunk], F)
            far = np.flatnonzero(np.isinf(k).all(axis=1))
            if len(far):
                return int(chunk[far[0]])
        return best

    def reset(self, t: float) -> None:
        """Forget what earlier decisions left (the run starts, or steering starts again).

        Parameters
        ----------
        t : float
            Current time, s.
        """
        self._state, self._fast_until, self._v_last = None, -math.inf, np.zeros(2)
        self._replanned = None
        self._stuck_since = None
        self._best_left, self._best_t = math.inf, t

    def decide(self, t: float, route: Route, known: list[Sensed]) -> Decision:
        """One velocity-obstacle decision (see :class:`~gwac.online.strategy.Strategy`).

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
            A move at the chosen velocity for one sensing period (``cruise``,
            ``accelerate`` or ``evade``), or standing still for one period (``wait``).
        """
        ctx = self.ctx
        T = ctx.period
        if t <= 0.0:
            self.reset(t)
        pos = route.points[0]
        events: list[dict] = []
        if len(route.points) < 2:  # at the goal
            return Decision(DecisionKind.WAIT, route, np.array([[0.0, t], [0.0, t + T]]),
                            until=t + T, standing=True, wait_at=pos)
        route = _reroute(self, self, t, pos, route, known, events)
        target = route.points[1]
        dvec = target - pos
        dist = float(math.hypot(dvec[0], dvec[1]))
        u = dvec / dist
        V = self.candidates(pos, target)
        sp = self._cand_speed
        aim = self._cand_heading == 0
        # static check: the first period plus the stopping stretch must be free; then the
        # candidate moves on until its straight move would meet a static obstacle or the
        # world's border (checked at a few fractions of the horizon) and stands there. Moves
        # straight at the target are checked up to it (then they go on along the route).
        static_ok, stand = self._standing(pos, V, target, dist, self.horizon)
        k, idx = self._contacts(t, pos, V, known, stand)
        if k.shape[1]:
            jf = np.argmin(k, axis=1)
            key = k[np.arange(len(V)), jf]
            first = np.where(np.isfinite(key), idx[jf], -1)
        else:
            key, first = np.full(len(V), np.inf), np.full(len(V), -1)
        free = static_ok & np.isinf(key)
        # progress: the component along the direction to the target, capped at cruise speed;
        # a move that does not stop at the target gets no credit for passing it
        cap = np.where(aim, ctx.speed, min(ctx.speed, dist / T))
        progress = np.minimum(V @ u, cap)
        # nor for passing beside it: one that could get to it within the period is credited
        # with how much nearer to it it ends (else it swings past the target and back)
        past = ~aim & (sp * T > dist)
        if past.any():
            end = pos + V[past] * T - target
            progress[past] = np.minimum((dist - np.hypot(end[:, 0], end[:, 1])) / T,
                                        cap[past])
        progress = np.round(progress, 9)
        some_free = bool(free.any())
        cand = np.flatnonzero(free if some_free else static_ok)
        # without a free one: the latest first contact, counted in whole sensing periods (a
        # contact k periods ahead leaves k periods to act; within that, progress decides)
        late = np.zeros(len(cand)) if some_free else key[cand]
        # evade="clearance": before that, the least deep in the enlarged shapes over
        # evade_horizon (the same, ``buffer``, for all those that keep that far out of them
        # that long), to the millimetre; with evade_near, before that the same over the
        # next evade_near seconds
        deep = np.zeros(len(cand))
        soon = np.zeros(len(cand))
        if not some_free and self.evade == "clearance":
            deep = np.round(np.minimum(self.gaps(t, pos, V[cand], known, stand[cand]),
                                       self.buffer), 3)
            if self.evade_near:
                soon = np.round(np.minimum(self.gaps(t, pos, V[cand], known, stand[cand],
                                                     self.evade_near), self.buffer), 3)
        # buffer: a free candidate that comes closer than ``buffer`` to the enlarged shapes
        # within buffer_horizon gives up buffer_cost m/s of progress per metre it falls short
        # (a person who turns is seen one sensing period late); only those that could still
        # come first need their gaps
        if some_free and self.buffer and self.buffer_cost:
            # (with foresight every free one is ranked, so every one needs its gaps)
            top = cand if self.foresight else cand[
                progress[cand] >= progress[cand].max() - self.buffer_cost * self.buffer - 1e-9]
            near = np.minimum(self.gaps(t, pos, V[top], known, stand[top],
                                        self.buffer_horizon), self.buffer)
            progress[top] = np.round(progress[top] - self.buffer_cost * (self.buffer - near), 9)
        # best: least deep soon, least deep, latest contact (all inf when free), most
        # progress, slowest, then
        # the nearest to the last velocity (of two mirror images about the target direction,
        # keep the side taken: no zigzag), then the first heading
        dev = np.round(np.hypot(*(V[cand] - self._v_last).T), 9)
        order = np.lexsort((self._cand_heading[cand], dev, sp[cand], -progress[cand], -late,
                            -deep, -soon))
        i = int(cand[order[0]])
        if some_free and self.foresight:
            i = self._foreseen(t, pos, V, known, target, dist, cand[order], i)
        self._v_last = V[i].copy()
        # the preferred velocity (straight at the target at cruise) and what blocks it
        if k.shape[1]:
            kp = k[self._pref]
            order = np.argsort(kp, kind="stable")
            meets = idx[order[np.isfinite(kp[order])]].tolist()
        else:
            meets = []
        obstacle = int(first[i]) if first[i] >= 0 else (meets[0] if meets else None)
        # stuck: the remaining route has not got shorter for a while, and an obstacle
        # standing still blocks the preferred velocity
        left = route.length
        if left < self._best_left - 0.5 * ctx.speed * T:
            self._best_left, self._best_t = left, t
        if meets and self._any_stopped(meets, known):
            if self._stuck_since is None:
                self._stuck_since = t
        else:
            self._stuck_since = None
        self.last = {"velocities": V, "free": free, "static_ok": static_ok, "contact": key,
                     "chosen": i, "target": target, "route": route}
        s = float(sp[i])
        if s == 0.0:
            knots = np.array([[0.0, t], [0.0, t + T]])
            kind = DecisionKind.WAIT if some_free else DecisionKind.EVADE
            self._fast_until = -math.inf
            new = route
        elif aim[i] and s * T >= dist - 1e-12:  # straight to the target, ends there
            knots = np.array([[0.0, t], [dist, t + dist / s]])
            new = route
            kind = self._moving_kind(t, s, some_free)
        else:
            new = Route(np.vstack([pos[None, :], (pos + V[i] * T)[None, :], route.points[1:]]))
            knots = np.array([[0.0, t], [s * T, t + T]])
            kind = self._moving_kind(t, s, some_free)
        state = (kind, obstacle if kind in (DecisionKind.WAIT, DecisionKind.EVADE) else None)
        if state != self._state:
            if kind is DecisionKind.WAIT:
                events.append({"kind": EventKind.WAIT, "obstacle": obstacle, "duration": T,
                               "at": _pt(pos)})
            elif kind is DecisionKind.ACCELERATE:
                events.append({"kind": EventKind.ACCELERATE, "obstacle": obstacle, "speed": s,
                               "from": _pt(pos), "to": _pt(new.point_at(knots[-1, 0]))})
            elif kind is DecisionKind.EVADE:
                c = float(key[i])
                ev = {"kind": EventKind.EVADE, "obstacle": obstacle,
                      "clearance": self._clearance(t, pos, V[i], known),
                      "contact_in": c if math.isfinite(c) else None, "speed": s}
                if s == 0.0:
                    ev["at"] = _pt(pos)
                else:
                    ev.update({"from": _pt(pos), "to": _pt(new.point_at(knots[-1, 0]))})
                events.append(ev)
            self._state = state
        return Decision(kind, new, knots, obstacle=obstacle, speed=s, until=t + T,
                        events=events, meets=meets, standing=s == 0.0,
                        wait_at=pos if s == 0.0 else None)

    def _clearance(self, t: float, pos: np.ndarray, v: np.ndarray,
                   known: list[Sensed]) -> float | None:
        """Smallest predicted distance from the robot moving at ``v`` to the raw shape of a
        sensed obstacle over the horizon (None when nothing is sensed)."""
        import shapely

        if not known:
            return None
        _, q, u, ts, _ = self._arrays(known)
        a = pos[None, :] - (q + u * (t - ts)[:, None])
        b = a + (v[None, :] - u) * self.horizon
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        shapes = np.asarray([self._polygon(ob.shape) for ob in known], dtype=object)
        return float(np.min(shapely.distance(lines, shapes)))

    def _polygon(self, shape):
        """The shapely polygon of a raw shape, made once per shape array."""
        got = self._polygons.get(id(shape))
        if got is None or got[0] is not shape:
            import shapely

            if len(self._polygons) > 4096:
                self._polygons.clear()
            got = self._polygons[id(shape)] = (shape,
                                               shapely.Polygon(np.asarray(shape, float)))
        return got[1]

    def _any_stopped(self, meets: list[int], known: list[Sensed]) -> bool:
        """Whether an obstacle of ``meets`` (indices) is sensed standing still in ``known``
        (a zero sensed velocity, :attr:`Sensed.stopped`), from the arrays of ``known``."""
        idx, _, v, _, _ = self._arrays(known)
        still = idx[(v[:, 0] == 0.0) & (v[:, 1] == 0.0)]
        if not len(still):
            return False
        still = set(still.tolist())
        return any(m in still for m in meets)

    def _moving_kind(self, t: float, s: float, free: bool) -> DecisionKind:
        """``evade`` without a free candidate; ``accelerate`` from a move faster than cruise
        until ``accelerate_hold`` seconds without one; else ``cruise``."""
        if not free:
            return DecisionKind.EVADE
        if s > self.ctx.speed + 1e-9:
            self._fast_until = t + self.accelerate_hold
            return DecisionKind.ACCELERATE
        if t < self._fast_until - 1e-9:
            return DecisionKind.ACCELERATE
        return DecisionKind.CRUISE


def _unhidden(vo: VOStrategy, route: Route) -> Route | None:
    """A new route from the robot (``route.points[0]``) when a static obstacle hides the
    route's next vertex from it (the robot was pushed off its path): the exact path to the
    goal (``vo._replan``); None when the vertex is in sight or there is no path."""
    pos = route.points[0]
    if vo._static_free(pos[None, :], route.points[1][None, :])[0]:
        return None
    path = vo._replan(pos, route.points[-1])
    return None if path is None else Route(np.vstack([pos[None, :], path[1:]]))


def _reroute(host, vo: VOStrategy, t: float, pos: np.ndarray, route: Route,
             known: list[Sensed], events: list[dict]) -> Route:
    """The route a steering strategy (``vo``, ``orca``) heads along now: the same, or a new
    one from where the robot stands when its next vertex is hidden by a static obstacle
    (the robot was pushed off its path: ``vo._replan``), or round the obstacles standing
    still after ``trap_wait`` seconds without progress (``host._replan_around``, tried again
    after another ``trap_wait``). ``host`` keeps the state (``_replanned``,
    ``_stuck_since``, ``_best_left``, ``_best_t``); the ``replan`` events go to ``events``.
    """
    ctx = vo.ctx
    new = _unhidden(vo, route)
    if new is not None:
        route = new
        tail = route.points[1:]
        same = (host._replanned is not None and len(tail) == len(host._replanned)
                and np.allclose(tail, host._replanned, rtol=0.0, atol=1e-9))
        if not same:  # the same way again (pushed off it again): no new event
            events.append({"kind": EventKind.REPLAN, "around": [],
                           "path": [_pt(p) for p in route.points]})
        host._replanned = tail.copy()
    stood = host._stuck_since
    if stood is not None and t - max(stood, host._best_t) >= ctx.trap_wait - 1e-9:
        # no progress for trap_wait s against obstacles standing on the way: a new global
        # path around the ones standing still (tried again after another trap_wait)
        host._stuck_since = t
        standing = [ob for ob in known if ob.stopped]
        path = host._replan_around(t, pos, route.points[-1], standing)
        if path is not None:
            route = Route(np.vstack([pos[None, :], path[1:]]))
            events.append({"kind": EventKind.REPLAN, "around": [ob.index for ob in standing],
                           "path": [_pt(p) for p in route.points]})
            host._replanned = route.points[1:].copy()
            host._best_left, host._best_t = route.length, t
    return route
