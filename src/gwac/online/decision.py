"""The outcome of one W/A C decision: :class:`Decision`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .kinds import DecisionKind
from .route import Route

__all__ = ["Decision"]


@dataclass
class Decision:
    """The outcome of one W/A C decision.

    Attributes
    ----------
    kind : DecisionKind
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
    around_standing : bool
        True for the answer to an obstacle standing on the path with no local detour: a new
        global path round the standing obstacles, or standing until there is one.
    steering : bool
        True for a ``gwac`` decision taken by its crowd steering (see
        :class:`gwac.online.strategy.GwacStrategy`).
    """

    kind: DecisionKind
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
    around_standing: bool = False
    steering: bool = False

    def signature(self) -> tuple:
        """What identifies the decision for the event log (a repeat is not logged again)."""
        w = None if self.wait_at is None else tuple(np.round(self.wait_at, 6))
        return (self.kind, self.obstacle, round(self.speed, 6), w,
                tuple(np.round(self.route.points[-min(3, len(self.route.points)):], 6).ravel()),
                self.steering)


def _pt(p) -> list[float]:
    return [float(p[0]), float(p[1])]


def _cruise_tail(knots: list[tuple[float, float]], L: float, v: float) -> np.ndarray:
    s, t = knots[-1]
    if L > s + 1e-12:
        knots.append((L, t + (L - s) / v))
    return np.asarray(knots, dtype=float)
