"""What the robot knows and where it drives: :class:`Sensed` obstacles and the
:class:`Route` it follows."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Sensed", "Route", "motion_arrays"]


@dataclass
class Sensed:
    """What the robot knows of one moving obstacle (from its last sensing).

    Attributes
    ----------
    index : int
        Index in ``scenario.dynamic_obstacles``.
    t : float
        Time of the sensing the prediction starts from.
    q : ndarray (2,)
        Reference point at ``t``.
    v : ndarray (2,)
        Velocity at ``t`` (predicted to last).
    shape : ndarray (m, 2)
        Raw shape around the reference point.
    stopped_since : float or None
        Time since which it has been seen standing still.

    Notes
    -----
    Made once per sensing and not changed: ``speed`` (of ``v``) and ``row``, ``(q_x, q_y,
    v_x, v_y, t)`` in Python floats (the steering builds its arrays of many sensings from
    these rows), are computed when it is made.
    """

    index: int
    t: float
    q: np.ndarray
    v: np.ndarray
    shape: np.ndarray
    stopped_since: float | None = None

    def __post_init__(self):
        self.speed = float(math.hypot(self.v[0], self.v[1]))
        # (q, v, t) as Python floats: arrays of many sensings are built from these rows
        self.row = (float(self.q[0]), float(self.q[1]), float(self.v[0]), float(self.v[1]),
                    float(self.t))

    @property
    def stopped(self) -> bool:
        """True when its sensed velocity is zero."""
        return self.speed == 0.0

    def position(self, t: float) -> np.ndarray:
        """Predicted reference point at time ``t``.

        Parameters
        ----------
        t : float
            Time, s (also before the sensing time ``self.t``: the prediction is linear).

        Returns
        -------
        numpy.ndarray, shape (2,)
            ``q + v * (t - self.t)``.
        """
        return self.q + self.v * (t - self.t)


def motion_arrays(known: list[Sensed]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference points, velocities and sensing times of ``known`` as arrays.

    Parameters
    ----------
    known : list of Sensed

    Returns
    -------
    q, v : numpy.ndarray, shape (n, 2)
    t : numpy.ndarray, shape (n,)
        Built from each sensing's :attr:`Sensed.row` (one conversion for all three).

    Examples
    --------
    >>> sq = np.zeros((4, 2))
    >>> q, v, t = motion_arrays([Sensed(0, 0.5, np.array([1.0, 2.0]), np.array([0.0, -1.0]),
    ...                                 sq)])
    >>> q.tolist(), v.tolist(), t.tolist()
    ([[1.0, 2.0]], [[0.0, -1.0]], [0.5])
    """
    qvt = np.array([ob.row for ob in known], dtype=float).reshape(-1, 5)
    return (np.ascontiguousarray(qvt[:, 0:2]), np.ascontiguousarray(qvt[:, 2:4]),
            np.ascontiguousarray(qvt[:, 4]))


class Route:
    """A polyline the robot follows, with arc lengths.

    Parameters
    ----------
    points : array_like (k, 2)
        Waypoints; consecutive duplicates are dropped.
    rejoin : array_like (2,), optional
        After a maneuver, the global-path vertex where the detour rejoins.
    """

    def __init__(self, points, rejoin=None):
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) > 1:
            keep = np.ones(len(pts), dtype=bool)
            keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > 1e-12
            pts = pts[keep]
        self.points = pts
        seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        self.S = np.concatenate([[0.0], np.cumsum(seg)])
        self.seg_len = seg
        self.length = float(self.S[-1])
        self.rejoin = None if rejoin is None else np.asarray(rejoin, dtype=float)
        self._segments: tuple[np.ndarray, ...] | None = None  # made by segments()

    def point_at(self, s) -> np.ndarray:
        """Point(s) at arc length ``s`` (clamped to the route).

        Parameters
        ----------
        s : float or array_like
            Arc length(s), m, from the route's first point.

        Returns
        -------
        numpy.ndarray, shape ``np.shape(s) + (2,)``
        """
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        if len(self.points) == 1:
            return np.broadcast_to(self.points[0], np.shape(s) + (2,)).copy()
        x = np.interp(s, self.S, self.points[:, 0])
        y = np.interp(s, self.S, self.points[:, 1])
        return np.stack([x, y], axis=-1)

    def cut(self, s: float) -> Route:
        """The rest of the route from arc length ``s`` on.

        Parameters
        ----------
        s : float
            Arc length, m (clamped to the route).

        Returns
        -------
        Route
            Starting at :meth:`point_at` ``(s)``, then the waypoints beyond ``s``; its arc
            length restarts at 0. It keeps :attr:`rejoin` only when that vertex is still
            ahead.
        """
        p = self.point_at(s)
        rest = self.points[self.S > s + 1e-9]
        rejoin = self.rejoin
        if rejoin is not None and not any(np.allclose(rejoin, r) for r in rest):
            rejoin = None
        return Route(np.vstack([p[None, :], rest]), rejoin=rejoin)

    def segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Start points, unit directions, arc offsets and lengths of the segments (made on
        the first call; a route does not change)."""
        got = self._segments
        if got is None:
            A = self.points[:-1]
            L = self.seg_len
            U = np.diff(self.points, axis=0) / np.where(L > 0, L, 1.0)[:, None]
            got = tuple(np.ascontiguousarray(x) for x in (A, U, self.S[:-1], L))
            self._segments = got
        return got
