"""The outcome of one simulated run (:class:`Run`), its run file and its Table III-like
summary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..evaluation.audit import AuditReport
from ..planning.result import PlanResult
from ..scenario.models import Scenario
from ..scenario.problem import Problem, prepare
from .kinds import EventKind, RunStatus

__all__ = ["Run", "summary_lines", "SUMMARY_WIDTH"]


@dataclass
class Run:
    """The outcome of one simulated run.

    Attributes
    ----------
    status : RunStatus
        ``reached``, ``blocked`` or ``timeout``.
    reason : str
        Why the robot did not reach the goal ("" when it did).
    seed : int or None
        Seed of the global planner (None when it drew from a Generator passed in).
    plan : PlanResult
        The global plan the robot started on.
    trajectory : ndarray (k, 3)
        Executed motion, rows ``[t, x, y]``.
    events : list of dict
        Decision log (see the README: detect, collision_predicted, accelerate, wait, maneuver,
        rejoin, cruise, blocked, reached).
    waiting : list of float
        Table III's waiting vector: one entry per *conflicting* obstacle (a sensed obstacle
        whose predicted motion met the remaining path), in the order they were first found
        to meet it: the time (s) the robot stood still because of that obstacle (0 when it
        did not have to wait; a trap wait counts fully).
    speeds : list of float
        Table III's speed vector, same entries: the highest speed (m/s) the robot used to get
        past that obstacle (the accelerated speed, else the cruise speed).
    conflicting : list of int
        The obstacle index of each entry of ``waiting`` / ``speeds``.
    total_wait_s : float
        Total time standing still.
    arrival_time_s : float or None
        Time at the goal (None when not reached).
    distance_m : float
        Length of the executed trajectory.
    audit : AuditReport
        The independent safety check of ``trajectory``.
    decision_times_s : list of float
        Wall time of each W/A C decision (for benchmarks; not written to the run file).
    wall_time_s : float
        Wall time of the simulation loop (planning and audit excluded).
    problem : Problem or None
        The prepared problem the run was made in (its ``scenario`` is the run's scenario).
    strategy : str
        The on-line strategy that drove the robot (``gwac``, ``vo``, ...).
    """

    status: RunStatus
    reason: str
    seed: int | None
    plan: PlanResult
    trajectory: np.ndarray
    events: list[dict]
    waiting: list[float]
    speeds: list[float]
    conflicting: list[int]
    total_wait_s: float
    arrival_time_s: float | None
    distance_m: float
    audit: AuditReport | None = None
    decision_times_s: list[float] = field(default_factory=list)
    wall_time_s: float = 0.0
    problem: Problem | None = field(default=None, repr=False, compare=False)
    strategy: str = "gwac"

    @property
    def reached(self) -> bool:
        """True when the robot reached the goal."""
        return self.status == RunStatus.REACHED

    def to_dict(self) -> dict[str, Any]:
        """The run file of ``scenario-format.md`` (format version 1) plus ``reason``,
        ``strategy``, ``conflicting`` (the obstacle index of each ``waiting``/``speeds``
        entry) and ``audit``."""
        return {
            "version": 1,
            "status": self.status,
            "reason": self.reason,
            "seed": None if self.seed is None else int(self.seed),
            "strategy": str(self.strategy),
            "plan": self.plan.to_dict(),
            "trajectory": np.round(np.asarray(self.trajectory, float), 6).tolist(),
            "events": [_jsonable(e) for e in self.events],
            "waiting": [round(float(w), 6) for w in self.waiting],
            "speeds": [round(float(v), 6) for v in self.speeds],
            "conflicting": [int(k) for k in self.conflicting],
            "total_wait_s": round(float(self.total_wait_s), 6),
            "arrival_time_s": (None if self.arrival_time_s is None
                               else round(float(self.arrival_time_s), 6)),
            "distance_m": round(float(self.distance_m), 6),
            "audit": None if self.audit is None else self.audit.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], scenario: Scenario | Problem) -> Run:
        """The run of a run file, in ``scenario``.

        Parameters
        ----------
        data : dict
            A run file's content, as written by :meth:`to_dict`.
        scenario : Scenario or Problem
            The scenario the run was made in.

        Returns
        -------
        Run
            ``to_dict()`` of it gives ``data`` back (decision and wall times are not in the
            file: they are empty).

        Examples
        --------
        >>> import gwac
        >>> scn = gwac.load_scenario("fig5")
        >>> run = gwac.simulate(scn, method="exact")
        >>> Run.from_dict(run.to_dict(), scn).to_dict() == run.to_dict()
        True
        """
        problem = prepare(scenario)
        arrival = data.get("arrival_time_s")
        return cls(
            status=RunStatus(data["status"]), reason=data.get("reason", ""),
            seed=data.get("seed"), plan=PlanResult.from_dict(data["plan"], problem),
            trajectory=np.asarray(data["trajectory"], dtype=float).reshape(-1, 3),
            events=[_event(e) for e in data.get("events", [])],
            waiting=[float(w) for w in data.get("waiting", [])],
            speeds=[float(v) for v in data.get("speeds", [])],
            conflicting=[int(k) for k in data.get("conflicting", [])],
            total_wait_s=float(data.get("total_wait_s", 0.0)),
            arrival_time_s=None if arrival is None else float(arrival),
            distance_m=float(data.get("distance_m", 0.0)),
            audit=(AuditReport.from_dict(data["audit"], problem.scenario.margin)
                   if data.get("audit") is not None else None),
            problem=problem, strategy=str(data.get("strategy", "gwac")),
        )

    def plot(self, ax=None) -> list:
        """Draw the executed run (:func:`gwac.plotting.plot_run`); returns the artists.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw; default the axes of a fresh figure (not managed by pyplot).

        Returns
        -------
        list of matplotlib artists

        Raises
        ------
        InputTypeError
            When the run does not know its ``problem``.
        """
        from ..plotting.figures import plot_run  # the one upward step: a figure hand-off

        return plot_run(self, ax=ax)

    def summary(self) -> list[str]:
        """The Table III-like summary (:func:`summary_lines`)."""
        return summary_lines(self)


def _event(ev: dict[str, Any]) -> dict[str, Any]:
    """An event of a run file, its ``kind`` as an :class:`EventKind`."""
    out = dict(ev)
    if out.get("kind") in EventKind.__members__.values():
        out["kind"] = EventKind(out["kind"])
    return out


def _jsonable(ev: dict) -> dict:
    out = {}
    for k, v in ev.items():
        if isinstance(v, float):
            out[k] = None if not math.isfinite(v) else round(v, 6)
        elif isinstance(v, list):
            out[k] = _list(v)
        else:
            out[k] = v
    return out


def _list(v):
    res = []
    for x in v:
        if isinstance(x, list):
            res.append(_list(x))
        elif isinstance(x, float):
            res.append(None if not math.isfinite(x) else round(x, 6))
        else:
            res.append(x)
    return res


#: Width of the label column of :func:`summary_lines` (``gwac demo`` appends rows to it).
SUMMARY_WIDTH = 36


def summary_lines(run: Run) -> list[str]:
    """A Table III-like summary of a run (list of printable lines).

    Parameters
    ----------
    run : Run
        A run that knows its ``problem`` (every run made by :func:`gwac.simulate` does).

    Returns
    -------
    list of str
    """
    scn = run.problem.scenario
    p = run.plan
    # the paper's search space: the enlarged vertices (nodes 1..N; the start is node N+1)
    n_vertices = run.problem.n_vertices
    fmt = " ".join
    aud = run.audit
    verdict = "collision-free" if aud.ok else f"{len(aud.violations)} violation(s)"
    mc = aud.min_clearance
    rows = [
        ("Search space (number of vertices)", f"{n_vertices}"),
        ("Number of dynamic obstacles", f"{len(scn.dynamic_obstacles)}"),
        ("Number of static obstacles", f"{len(scn.static_obstacles)}"),
        (f"Best chromosome ({p.method})", f"[{fmt(str(v) for v in p.vertices)}]"),
        ("Path length of the global plan (m)",
         f"{p.length:.4f}" if math.isfinite(p.length) else "-"),
        ("Computation time of the planner (s)", f"{p.compute_time_s:.6f}"),
        ("Conflicting obstacles", f"[{fmt(str(k) for k in run.conflicting)}]"),
        ("Robot speed (m/s)", f"[{fmt(f'{v:.1f}' for v in run.speeds)}]"),
        ("Waiting vector (s)", f"[{fmt(f'{w:.4g}' for w in run.waiting)}]"),
        ("Global time of waiting (s)", f"{run.total_wait_s:.6f}"),
        ("Status", f"{run.status}" + (f" ({run.reason})" if run.reason else "")),
        ("Arrival time (s)",
         f"{run.arrival_time_s:.3f}" if run.arrival_time_s is not None else "-"),
        ("Distance travelled (m)", f"{run.distance_m:.3f}"),
        ("Audit", f"{verdict}, min clearance "
         + (f"{mc:.3f} m" if math.isfinite(mc) else "-") + f" (margin {scn.margin:g} m)"),
    ]
    lines = [f"{k:<{SUMMARY_WIDTH}} {v}" for k, v in rows]
    return lines
