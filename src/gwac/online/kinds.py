"""The words of the on-line phase: how a run ends, what a decision is, what an event says.

They are :class:`~enum.StrEnum` members, so they compare equal to the strings of the run file
(``RunStatus.REACHED == "reached"``) and are written to JSON as those strings.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["RunStatus", "DecisionKind", "EventKind"]


class RunStatus(StrEnum):
    """How a simulated run ended."""

    REACHED = "reached"  #: the trajectory ends at the goal
    BLOCKED = "blocked"  #: no way to the goal (said why in the run's ``reason``)
    TIMEOUT = "timeout"  #: not at the goal by the timeout


class DecisionKind(StrEnum):
    """What one W/A C decision does."""

    CRUISE = "cruise"  #: follow the route at cruise speed
    ACCELERATE = "accelerate"  #: cross the conflict stretch faster, up to ``max_speed``
    WAIT = "wait"  #: stand at a safe place, then go on
    MANEUVER = "maneuver"  #: take a detour (or step aside), then rejoin the global path
    EVADE = "evade"  #: no safe action: keep the greatest clearance for a sensing period
    BLOCKED = "blocked"  #: nothing safe to do (not used by ``gwac`` since 0.3.0)


class EventKind(StrEnum):
    """The ``kind`` of an entry of a run's event log."""

    DETECT = "detect"  #: an obstacle came within sensor range
    COLLISION_PREDICTED = "collision_predicted"  #: its predicted motion meets the route
    ACCELERATE = "accelerate"
    WAIT = "wait"
    MANEUVER = "maneuver"
    REJOIN = "rejoin"  #: the robot is back on the global path after a detour
    REPLAN = "replan"  #: a new global path around obstacles standing on the old one
    EVADE = "evade"  #: no safe action existed: the move that keeps the greatest clearance
    CRUISE = "cruise"  #: back to cruise speed on the route
    CROWD = "crowd"  #: ``gwac`` starts (``steering``) or stops steering through a crowd
    BLOCKED = "blocked"
    REACHED = "reached"
