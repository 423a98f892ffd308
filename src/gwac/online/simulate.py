"""The event-driven simulator of the on-line phase, and the :class:`Run` it returns.

The robot starts at ``t = 0`` on the global plan and follows the schedule of its latest W/A C
decision (:func:`gwac.online.decide`). Moving obstacles follow their legs exactly
(:mod:`gwac.scenario.motion`). Time jumps from event to event:

* sensing instants ``k * sensing_period`` at which the robot learns something new: an obstacle
  comes within ``sensor_range`` (any part of its raw shape), leaves it, or its velocity is not
  the one the robot knows (a new leg, a stop, a turn back). Sensing instants that bring nothing
  new are skipped (they would not change any decision: the prediction is unchanged);
* planned decision points: the end of a wait, of an acceleration, of the trap wait;
* arrival at the goal.

The executed trajectory is exact: rows ``[t, x, y]``, straight at constant speed between rows,
a wait being two rows at the same place. It is audited by :func:`gwac.evaluation.audit` against the
ground truth, independently of the decisions.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._rng import Seed, normalize_seed, seed_label
from ..evaluation.audit import audit
from ..geometry.polygons import goal_tolerance
from ..planning.planner import plan as plan_global
from ..planning.result import PlanResult
from ..planning.visibility import VisibilityGraph
from ..scenario.models import GAConfig, Scenario
from ..scenario.problem import Problem, prepare
from .context import DynamicContext
from .decision import Decision
from .kinds import DecisionKind, EventKind, RunStatus
from .route import Route
from .run import Run
from .sensing import _dist_to_polygons, _World
from .strategy import Strategy, make_strategy

__all__ = ["simulate"]


def _rows(route: Route, knots: np.ndarray) -> np.ndarray:
    """Trajectory rows [t, x, y] of a schedule (knots (s, t)) on ``route``, including the route
    vertices it passes."""
    out = []
    for p in range(len(knots) - 1):
        s0, t0 = knots[p]
        s1, t1 = knots[p + 1]
        out.append((t0, s0))
        if s1 > s0 + 1e-12:
            inner = route.S[(route.S > s0 + 1e-12) & (route.S < s1 - 1e-12)]
            for s in inner:
                out.append((t0 + (s - s0) / (s1 - s0) * (t1 - t0), s))
    out.append((knots[-1, 1], knots[-1, 0]))
    arr = np.asarray(out, dtype=float)
    xy = route.point_at(arr[:, 1])
    return np.column_stack([arr[:, 0], xy])


def _sample(rows: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Robot positions at times ``ts`` along rows (constant after the last row)."""
    x = np.interp(ts, rows[:, 0], rows[:, 1])
    y = np.interp(ts, rows[:, 0], rows[:, 2])
    return np.column_stack([x, y])


def _s_at(knots: np.ndarray, t: float) -> float:
    return float(np.interp(t, knots[:, 1], knots[:, 0]))


def simulate(scenario: Scenario | Problem, *, method: str | None = None, seed: Seed = None,
             ga: GAConfig | None = None, plan: PlanResult | None = None,
             graph: VisibilityGraph | None = None, strategy: str | Strategy = "gwac") -> Run:
    """Plan the global path, drive the robot through the moving obstacles, audit the run.

    Parameters
    ----------
    scenario : Scenario or Problem
    method : {"ga", "exact"}, optional
        Global planner (None: the scenario's ``planner.method``).
    seed : int, numpy.random.Generator or None, optional
        Global planner seed (None: the scenario's ``planner.seed``).
    ga : GAConfig, optional
        GA settings (None: the scenario's).
    plan : PlanResult, optional
        A global plan already made for the scenario (then ``method``, ``seed`` and ``ga`` are
        unused).
    graph : VisibilityGraph, optional
        The scenario's visibility graph when already built (the GA uses it; without one the
        GA builds it and the exact method builds no matrices, so maps above
        ``MAX_MATRIX_VERTICES`` can be simulated with ``method="exact"``).
    strategy : str or Strategy, optional
        Who decides on-line (:mod:`gwac.online.strategy`): ``"gwac"`` (the paper's W/A C,
        default), ``"vo"`` (the velocity-obstacle baseline), ``"gwac-steer"`` (W/A C with
        the ``vo`` steering where it would wait or detour), ``"orca"`` (RVO2 through the
        optional ``pyrvo``), ``"wait"`` (stop-and-go along the path), or a
        :class:`Strategy` object.

    Returns
    -------
    Run
        Its ``status`` says how the run ended (it never raises for an unreachable goal or a
        trapped robot); ``run.audit`` is the independent safety check of its trajectory
        (:func:`gwac.evaluation.audit`), which also checks that a run that says ``reached``
        ends at the goal; ``run.problem`` is the prepared problem.

    Examples
    --------
    >>> from gwac.scenario import load_scenario
    >>> run = simulate(load_scenario("fig5"), method="exact")
    >>> run.status.value, run.audit.ok
    ('reached', True)
    """
    problem = prepare(scenario)
    scn = problem.scenario
    seed = normalize_seed(seed, scn.planner.seed)
    plan_result = plan
    if plan_result is None:
        plan_result = plan_global(problem, method, seed=seed, ga=ga, graph=graph)
    start = np.asarray(scn.robot.start, dtype=float)
    traj = [[0.0, float(start[0]), float(start[1])]]
    if not plan_result.ok or len(plan_result.path) < 1:
        reason = f"no global path ({plan_result.status.value})"
        traj_arr = np.asarray(traj)
        return Run(RunStatus.BLOCKED, reason, seed_label(seed), plan_result, traj_arr,
                   [{"t": 0.0, "kind": EventKind.BLOCKED, "reason": reason}], [], [], [], 0.0,
                   None, 0.0, audit=audit(scn, traj_arr), problem=problem,
                   strategy=_strategy_name(strategy))
    return _Sim(problem, plan_result, seed_label(seed), strategy).run()


def _strategy_name(strategy: str | Strategy) -> str:
    return strategy if isinstance(strategy, str) else str(strategy.name)


class _Sim:
    def __init__(self, problem: Problem, plan_result: PlanResult, seed: int | None,
                 strategy: str | Strategy = "gwac"):
        scn = problem.scenario
        self.problem = problem
        self.scn = scn
        self.plan = plan_result
        self.seed = seed
        self.ctx = DynamicContext.from_problem(problem)
        self.world = _World(scn)
        dyn = scn.planner.dynamic
        self.T = float(dyn.sensing_period)
        L = float(plan_result.length) if math.isfinite(plan_result.length) else 0.0
        self.timeout = (float(dyn.timeout_s) if dyn.timeout_s is not None
                        else max(600.0, 20.0 * L / scn.robot.speed))
        self.ctx.horizon = self.timeout + 10.0
        self.strategy = make_strategy(strategy, self.ctx)
        self.events: list[dict] = []
        self.traj: list[list[float]] = [[0.0, *map(float, scn.robot.start)]]
        self.order: list[int] = []
        self.wait: dict[int, float] = {}
        self.top: dict[int, float] = {}
        self.dtimes: list[float] = []
        self.last_sig = None
        self.last_kind = DecisionKind.CRUISE

    # -- helpers
    def _at_goal(self, pos: np.ndarray) -> bool:
        """True when ``pos`` is the goal (within 1e-6 of the world's size, as the audit)."""
        goal = np.asarray(self.scn.robot.goal, dtype=float)
        return float(np.hypot(*(pos - goal))) <= goal_tolerance(self.scn.world)

    def _alarm(self, t: float, te: float, rows: np.ndarray) -> float | None:
        """The first time in (t, te) at which an obstacle appears so close that it could reach
        the robot's margin before the next sensing instant (None if none does).

        Periodic sensing alone would let such a newcomer (a person stepping out of a doorway)
        walk into the robot unseen; a real sensor sees it at once, and so does the simulated
        one: the robot senses at that instant. Newcomers farther away wait for the next
        periodic sensing, as before.
        """
        app = self.world._appear
        sel = np.flatnonzero((app > t + 1e-12) & (app < te - 1e-12))
        if not len(sel):
            return None
        sel = sel[np.argsort(app[sel], kind="stable")]
        robot = _sample(rows, app[sel])
        for k, r in zip(sel, robot, strict=True):
            tr = self.world.tracks[k]
            reach = self.scn.margin + self.T * (self.scn.robot.max_speed
                                                + float(np.hypot(*tr.v[0])))
            reach = min(reach, float(self.scn.robot.sensor_range))
            at = tr.position(float(app[k]))[None, :]
            if _dist_to_polygons(r[None, :], at, tr.shape)[0] <= reach:
                return float(app[k])
        return None

    def _log(self, t: float, ev: dict) -> None:
        e = {"t": float(t)}
        e.update(ev)
        self.events.append(e)

    def _decide(self, t: float, route: Route) -> Decision:
        known = [self.world.known[k] for k in sorted(self.world.known)]
        c0 = time.perf_counter()
        d = self.strategy.decide(t, route, known)
        self.dtimes.append(time.perf_counter() - c0)
        for k in d.meets:
            if k not in self.wait:
                self.order.append(k)
                self.wait[k] = 0.0
                self.top[k] = self.ctx.speed
        if d.obstacle is not None and d.obstacle in self.top:
            self.top[d.obstacle] = max(self.top[d.obstacle], d.speed)
        sig = d.signature()
        if sig != self.last_sig:
            if d.kind is DecisionKind.CRUISE and self.last_kind is not DecisionKind.CRUISE:
                self._log(t, {"kind": EventKind.CRUISE})
            for ev in d.events:
                if ev["kind"] == EventKind.BLOCKED:
                    continue
                self._log(t, ev)
            self.last_sig = sig
            self.last_kind = d.kind
        return d

    def _advance(self, rows: np.ndarray, t_from: float, t_to: float, obstacle) -> None:
        """Append the executed rows in (t_from, t_to], and book standing time."""
        inner = rows[(rows[:, 0] > t_from + 1e-12) & (rows[:, 0] < t_to - 1e-12)]
        end = _sample(rows, np.array([t_to]))[0]
        new = [list(map(float, r)) for r in inner] + [[float(t_to), float(end[0]),
                                                       float(end[1])]]
        for r in new:
            prev = self.traj[-1]
            if r[0] <= prev[0] + 1e-12:
                continue
            if abs(r[1] - prev[1]) < 1e-12 and abs(r[2] - prev[2]) < 1e-12:
                r[1], r[2] = prev[1], prev[2]
                if obstacle is not None and obstacle in self.wait:
                    self.wait[obstacle] += r[0] - prev[0]
            self.traj.append(r)

    def run(self) -> Run:
        wall0 = time.perf_counter()
        route = Route(self.plan.path)
        t = 0.0
        status, reason = RunStatus.TIMEOUT, ""
        pos = route.points[0]
        for e in self.world.sense(0.0, pos):
            self._log(0.0, e)
        d = self._decide(t, route)
        if route.length <= 1e-9:  # already at the goal
            self._log(t, {"kind": EventKind.REACHED})
            return self._result(RunStatus.REACHED, "", wall0)
        for _ in range(200000):
            if d.kind is DecisionKind.BLOCKED:
                status, reason = RunStatus.BLOCKED, d.reason
                self._log(t, {"kind": EventKind.BLOCKED, "reason": d.reason})
                break
            route = d.route
            rejoin = route.rejoin  # the detour's end, while it is ahead
            rows = _rows(route, d.knots)
            t_plan_end = float(d.knots[-1, 1])
            t_end = min(d.until, t_plan_end, self.timeout)
            # next sensing instant that brings news, in (t, t_end]
            te = t_end
            news = False
            k0 = math.floor(t / self.T + 1e-9) + 1
            k1 = math.floor(t_end / self.T + 1e-9)
            while k0 <= k1:
                kk = np.arange(k0, min(k1, k0 + 511) + 1)
                ts = kk * self.T
                i = self.world.first_change(ts, _sample(rows, ts))
                if i >= 0:
                    te, news = float(ts[i]), True
                    break
                k0 = int(kk[-1]) + 1
            ta = self._alarm(t, te, rows)
            if ta is not None:
                te, news = ta, True
            if te <= t + 1e-12 and not news:
                te = (math.floor(t / self.T + 1e-9) + 1) * self.T
                news = True
            self._advance(rows, t, te, d.obstacle)
            # where the robot is at te: past the schedule's end it stands at its last knot
            # (np.interp holds the last value), which is the route's end only when the
            # schedule goes there
            s_now = _s_at(d.knots, te)
            t = te
            pos = np.asarray(self.traj[-1][1:])
            route = route.cut(s_now)
            if rejoin is not None and route.rejoin is None:  # reached it on this stretch
                tr = np.asarray(self.traj)
                hit = np.flatnonzero(np.all(np.abs(tr[:, 1:] - rejoin) < 1e-9, axis=1))
                tj = float(tr[hit[0], 0]) if len(hit) else t
                self._log(tj, {"kind": EventKind.REJOIN, "at": [float(v) for v in rejoin]})
            if route.length <= 1e-9:
                if not self._at_goal(pos):  # a bug, not an outcome: never say reached here
                    raise RuntimeError(f"internal error: the route ended at {pos.tolist()}, "
                                       f"not at the goal")
                status = RunStatus.REACHED
                self._log(t, {"kind": EventKind.REACHED})
                break
            if t >= self.timeout - 1e-9:
                status, reason = RunStatus.TIMEOUT, f"not at the goal after {self.timeout:g} s"
                if d.reason:  # what held the robot up last
                    reason += f" ({d.reason})"
                break
            if news:
                for e in self.world.sense(t, pos):
                    self._log(t, e)
            d = self._decide(t, route)
        else:  # pragma: no cover - safety net
            status, reason = RunStatus.TIMEOUT, "too many events"
        return self._result(status, reason, wall0)

    def _result(self, status: str, reason: str, wall0: float) -> Run:
        traj = np.asarray(self.traj, dtype=float)
        seg = np.hypot(*np.diff(traj[:, 1:], axis=0).T) if len(traj) > 1 else np.zeros(0)
        dt = np.diff(traj[:, 0]) if len(traj) > 1 else np.zeros(0)
        total_wait = float(dt[seg < 1e-12].sum()) if len(dt) else 0.0
        wall = time.perf_counter() - wall0  # the simulation loop, audit excluded
        _settle_waits(self.events, traj)
        return Run(
            status=status, reason=reason, seed=self.seed, plan=self.plan, trajectory=traj,
            events=self.events, waiting=[self.wait[k] for k in self.order],
            speeds=[self.top[k] for k in self.order], conflicting=list(self.order),
            total_wait_s=total_wait,
            arrival_time_s=float(traj[-1, 0]) if status is RunStatus.REACHED else None,
            distance_m=float(seg.sum()),
            audit=audit(self.scn, traj, reached=status is RunStatus.REACHED),
            decision_times_s=self.dtimes, wall_time_s=wall, problem=self.problem,
            strategy=str(self.strategy.name),
        )


#: events that end a wait (a new decision, or the end of the run)
_DECISIONS_AND_ENDS = (EventKind.WAIT, EventKind.MANEUVER, EventKind.ACCELERATE, EventKind.CRUISE,
                       EventKind.BLOCKED, EventKind.REACHED, EventKind.CROWD)


def _settle_waits(events: list[dict], traj: np.ndarray) -> None:
    """Give each wait event the time actually waited.

    A wait is decided with a planned duration; a later decision (news from sensing) may end
    it early or replace it before the robot gets to the place. ``duration`` becomes the time
    the robot then stood at ``at``; the planned value is kept as ``planned_duration``.
    """
    for i, ev in enumerate(events):
        if ev.get("kind") != EventKind.WAIT or "at" not in ev:
            continue
        t_next = next((e["t"] for e in events[i + 1:]
                       if e.get("kind") in _DECISIONS_AND_ENDS and e["t"] > ev["t"]),
                      float("inf"))
        at = np.asarray(ev["at"], dtype=float)
        here = np.all(np.abs(traj[:, 1:] - at) < 1e-6, axis=1)
        stood = 0.0
        for k in range(1, len(traj)):
            if here[k] and here[k - 1]:
                lo, hi = max(traj[k - 1, 0], ev["t"]), min(traj[k, 0], t_next)
                stood += max(0.0, hi - lo)
        ev["planned_duration"] = ev["duration"]
        ev["duration"] = float(stood)
