"""Ground-truth motion of moving obstacles: the legs of the scenario as timed pieces.

An obstacle exists for ``appear <= t < disappear`` (``disappear`` is ``inf`` when the scenario
gives none). From ``appear`` its reference point moves from ``start`` along its legs at
constant velocity; after the last leg it stands still until it disappears (forever, without
``disappear``). The simulator uses this to produce what the robot senses; the audit uses it to
check runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .models import DynamicObstacle

__all__ = ["Track", "track_of"]


@dataclass(frozen=True, eq=False)
class Track:
    """Piecewise-linear motion of one obstacle's reference point.

    Piece ``k`` covers ``t0[k] <= t < t0[k + 1]`` (the last piece has no end): the reference
    point is ``p0[k] + v[k] * (t - t0[k])``. The arrays are read-only. Tracks compare by
    identity (``eq=False``: element-wise array comparison has no single truth value).

    The pieces describe the motion regardless of ``disappear``: the position methods answer
    for any time, and :meth:`exists` / :meth:`exists_at` say whether the obstacle is there.

    Attributes
    ----------
    appear : float
        Time it appears.
    t0 : ndarray, shape (k,)
        Start time of each piece (``t0[0] == appear``); the last piece lasts forever.
    p0 : ndarray, shape (k, 2)
        Reference point at ``t0``.
    v : ndarray, shape (k, 2)
        Velocity during each piece (the last one is zero).
    shape : ndarray, shape (m, 2)
        The obstacle's polygon relative to its reference point.
    disappear : float
        Time it vanishes (it exists for ``appear <= t < disappear``); ``math.inf`` (the
        default) when it never does.
    """

    appear: float
    t0: np.ndarray
    p0: np.ndarray
    v: np.ndarray
    shape: np.ndarray
    disappear: float = math.inf

    def __post_init__(self):
        for name in ("t0", "p0", "v", "shape"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "disappear", float(self.disappear))

    @property
    def end(self) -> float:
        """Time from which the obstacle stands still forever (start of the last piece)."""
        return float(self.t0[-1])

    @property
    def last_change(self) -> float:
        """Time after which the obstacle changes no more: its :attr:`disappear` time when it
        has one, else :attr:`end`."""
        return self.disappear if math.isfinite(self.disappear) else self.end

    def exists(self, t: float) -> bool:
        """True while the obstacle is in the scene.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        bool
            ``appear <= t < disappear``.
        """
        return self.appear <= t < self.disappear

    def exists_at(self, ts) -> np.ndarray:
        """Vectorised :meth:`exists`.

        Parameters
        ----------
        ts : array_like of float, shape (n,)
            Times, s (a scalar is taken as one time).

        Returns
        -------
        numpy.ndarray of bool, shape (n,)
            ``appear <= ts < disappear``, element-wise.
        """
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        return (ts >= self.appear) & (ts < self.disappear)

    def piece(self, t: float) -> int:
        """Index of the piece in force at time ``t`` (>= appear).

        Parameters
        ----------
        t : float
            Time, s; a piece starts at its ``t0`` (so ``t == t0[k]`` gives ``k``).

        Returns
        -------
        int
            Index into ``t0``, ``p0`` and ``v``; -1 for ``t`` before ``appear``.
        """
        return int(np.searchsorted(self.t0, t, side="right") - 1)

    def position(self, t: float) -> np.ndarray:
        """Reference point at time ``t`` (``t`` before ``appear`` gives the start point).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray, shape (2,)
        """
        k = max(self.piece(t), 0)
        return self.p0[k] + self.v[k] * max(t - self.t0[k], 0.0)

    def velocity(self, t: float) -> np.ndarray:
        """Velocity at time ``t`` (zero before it appears and after its last leg).

        Parameters
        ----------
        t : float
            Time, s; at a piece's start time the new piece's velocity is given.

        Returns
        -------
        numpy.ndarray, shape (2,)
            A copy, m/s.
        """
        if t < self.appear:
            return np.zeros(2)
        return self.v[self.piece(t)].copy()

    def polygon(self, t: float) -> np.ndarray:
        """The occupied polygon at time ``t``.

        Parameters
        ----------
        t : float
            Time, s (before ``appear`` the polygon is placed at the start point).

        Returns
        -------
        numpy.ndarray, shape (m, 2)
            ``shape`` moved to :meth:`position` ``(t)`` (the raw shape, not enlarged).
        """
        return self.shape + self.position(t)

    def positions(self, t) -> np.ndarray:
        """Reference points at an array of times, shape ``(len(t), 2)`` (vectorised
        :meth:`position`).

        Parameters
        ----------
        t : array_like of float, shape (n,)
            Times, s (a scalar is taken as one time).

        Returns
        -------
        numpy.ndarray, shape (n, 2)
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.t0, t, side="right") - 1, 0, None)
        dt = np.maximum(t - self.t0[k], 0.0)
        return self.p0[k] + self.v[k] * dt[:, None]

    def breakpoints(self, t_from: float, t_to: float) -> np.ndarray:
        """Times in (t_from, t_to) where the velocity changes (including ``appear``).

        Parameters
        ----------
        t_from, t_to : float
            The open time interval, s.

        Returns
        -------
        numpy.ndarray, shape (j,)
            The pieces' start times ``t0`` strictly inside the interval, increasing (a copy).
        """
        b = self.t0[(self.t0 > t_from) & (self.t0 < t_to)]
        return b.copy()


def track_of(obs: DynamicObstacle) -> Track:
    """The :class:`Track` of a scenario's moving obstacle.

    Parameters
    ----------
    obs : DynamicObstacle
        Its ``appear`` time, ``start`` point, ``legs`` (legs of duration <= 0 are skipped),
        ``shape`` and ``disappear`` time (None: never, ``math.inf``).

    Returns
    -------
    Track
        One piece per leg, then a last piece standing still at the end of the legs (the
        pieces are not cut at ``disappear``; :meth:`Track.exists` is).
    """
    t0 = [float(obs.appear)]
    p0 = [np.asarray(obs.start, dtype=float)]
    v = []
    for leg in obs.legs:
        if leg.duration <= 0:
            continue
        vel = np.asarray(leg.velocity, dtype=float)
        v.append(vel)
        p0.append(p0[-1] + vel * leg.duration)
        t0.append(t0[-1] + leg.duration)
    v.append(np.zeros(2))
    return Track(
        appear=float(obs.appear),
        t0=np.asarray(t0),
        p0=np.asarray(p0),
        v=np.asarray(v),
        shape=np.asarray(obs.shape, dtype=float),
        disappear=math.inf if obs.disappear is None else float(obs.disappear),
    )
