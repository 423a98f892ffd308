"""Ground truth and what the robot senses of it: moving obstacles within ``sensor_range``
(any part of the raw shape), at the sensing instants.

Vectorised over the obstacles: all tracks' pieces are packed into arrays once (per-obstacle
offsets), the piece in force at every (instant, obstacle) is found with one ``searchsorted``
over integer keys (times are compared through their rank among the pieces' start times,
after adding :data:`SNAP_S` to the instants), and the distance test uses each shape's
bounding circle around its reference point: only the pairs whose circle straddles the sensor
range get the exact polygon distance (the same arithmetic as a per-obstacle computation,
batched per vertex count).

An obstacle exists for ``appear <= t + SNAP_S < disappear``. One that is in view at a
sensing and gone at the next (it disappeared, or left the range and disappeared before that
sensing) is forgotten: removed from :attr:`_World.known`. One that disappears out of view
stays known (the robot cannot tell) until the place where the robot predicts it comes into
view: a known obstacle out of view whose predicted shape (its last sensed velocity kept) is
within range at a sensing is forgotten too, since the robot sees that place empty (it
disappeared, or it turned or stopped out of view; it is detected again when it comes into
view). Without that, a person who stood still, walked out of view and left the scene stayed
known standing there, and could cover the goal for good.
"""

from __future__ import annotations

import numpy as np

from ..scenario.motion import track_of
from .kinds import EventKind
from .route import Sensed

#: instants examined per batch by :meth:`_World.first_change` (it stops at the first batch
#: with news); the last size repeats
_BATCHES = (4, 16, 64, 256)
#: Seconds: a piece start, an appearance or a disappearance at most this long after a
#: sensing instant counts as at it. Times summed from legs (37 of 0.4 s end at
#: 14.800000000000008) and sensing instants (148 x 0.1 = 14.8) differ by rounding errors,
#: which decided whether the robot saw a person's new velocity at the instant it took it,
#: or one period later.
SNAP_S = 1e-9


def _dist_to_polygons(R: np.ndarray, Pk: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Distance from robot points R (n, 2) to the polygon ``shape`` placed at Pk (n, 2)."""
    return _dist_batched(R - Pk, np.broadcast_to(shape, (len(R), *shape.shape)))


def _dist_batched(r: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Distance from points ``r`` (p, 2) to polygons ``A`` (p, m, 2), both relative to the
    polygons' reference points; 0 inside (crossing-number test)."""
    B = np.roll(A, -1, axis=1)
    E = B - A
    l2 = np.einsum("pij,pij->pi", E, E)
    rx = r[:, None, :] - A
    lam = np.clip(np.einsum("pij,pij->pi", rx, E) / np.where(l2 > 0, l2, 1.0), 0.0, 1.0)
    d = rx - lam[..., None] * E
    dist = np.sqrt(np.einsum("pij,pij->pi", d, d)).min(axis=1)
    x, y = r[:, 0:1], r[:, 1:2]
    yi, yj = A[:, :, 1], B[:, :, 1]
    xi, xj = A[:, :, 0], B[:, :, 0]
    cond = (yi > y) != (yj > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = xi + (y - yi) * (xj - xi) / (yj - yi)
    inside = (np.sum(cond & (x < xc), axis=1) % 2) == 1
    return np.where(inside, 0.0, dist)


class _World:
    """Ground truth and what the robot has sensed of it.

    Attributes
    ----------
    tracks : list of Track
        The obstacles' ground-truth motion, in scenario order.
    shapes : list of numpy.ndarray
        Their raw shapes around the reference point.
    R : float
        The sensor range, m.
    known : dict of int to Sensed
        What the robot knows, by obstacle index.
    in_view : set of int
        The obstacles in view at the last sensing.

    :meth:`sense` writes :attr:`known` and :attr:`in_view` and keeps array copies of them in
    step; a change from outside is noticed when it changes their sizes (or replaces the
    dict), so replace entries only through :meth:`sense`.
    """

    def __init__(self, scn):
        obs = scn.dynamic_obstacles
        self.tracks = [track_of(o) for o in obs]
        self.shapes = [np.asarray(o.shape, dtype=float) for o in obs]
        self.R = float(scn.robot.sensor_range)
        self.known: dict[int, Sensed] = {}
        self.in_view: set[int] = set()
        K = len(self.tracks)
        self._K = K
        self._appear = np.array([tr.appear for tr in self.tracks], dtype=float)
        self._disappear = np.array([tr.disappear for tr in self.tracks], dtype=float)
        counts = np.array([len(tr.t0) for tr in self.tracks], dtype=np.int64)
        self._off = np.zeros(K + 1, dtype=np.int64)
        self._off[1:] = np.cumsum(counts)
        if K:
            self._T0 = np.concatenate([tr.t0 for tr in self.tracks])
            self._P0 = np.concatenate([tr.p0 for tr in self.tracks])
            self._V = np.concatenate([tr.v for tr in self.tracks])
        else:
            self._T0, self._P0, self._V = np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
        # piece k of obstacle j gets the key j * M + rank(t0), increasing over the packing
        self._U = np.unique(self._T0)
        self._M = len(self._U) + 1
        owner = np.repeat(np.arange(K, dtype=np.int64), counts)
        self._keys = owner * self._M + np.searchsorted(self._U, self._T0)
        self._first = self._off[:-1]
        self._last = self._off[1:] - 1
        self._rad = np.array([float(np.sqrt(np.einsum("ij,ij->i", s, s)).max())
                              for s in self.shapes]) if K else np.zeros(0)
        self._nv = np.array([len(s) for s in self.shapes], dtype=np.int64)
        # the shapes of each vertex count, stacked (row of obstacle j: _row[j])
        self._stack: dict[int, np.ndarray] = {}
        self._row = np.zeros(K, dtype=np.int64)
        for m in np.unique(self._nv):
            ks = np.flatnonzero(self._nv == m)
            self._stack[int(m)] = np.stack([self.shapes[k] for k in ks])
            self._row[ks] = np.arange(len(ks))
        # what the robot knows, as arrays (kept in step with known and in_view by sense)
        self._iv = np.zeros(K, dtype=bool)
        self._has = np.zeros(K, dtype=bool)
        self._kv = np.zeros((K, 2))
        self._kq = np.zeros((K, 2))  # the known reference point at its sensing time _kt
        self._kt = np.zeros(K)
        self._sync()
        # the bounding-circle test decides alone outside this band around the range
        self._eps = 1e-9 * (1.0 + self.R + (float(self._rad.max()) if K else 0.0))

    # -- ground truth
    def true_state(self, k: int, ts: np.ndarray):
        """Position, velocity and existence of obstacle ``k`` at the instants ``ts``.

        Parameters
        ----------
        k : int
            Obstacle index.
        ts : numpy.ndarray, shape (n,)
            Times, s.

        Returns
        -------
        pos, vel : numpy.ndarray, shape (n, 2)
        exists : numpy.ndarray of bool, shape (n,)
            ``appear <= t < disappear``. Here and for the piece in force, a time at most
            :data:`SNAP_S` before another counts as equal to it.
        """
        pos, vel, exists = self._states(np.asarray(ts, dtype=float), np.array([k]))
        return pos[:, 0], vel[:, 0], exists[:, 0]

    def _states(self, ts: np.ndarray, ks: np.ndarray):
        """Positions, velocities (n, g, 2) and existence (n, g) of obstacles ``ks`` at ``ts``."""
        ts_snap = ts + SNAP_S
        rq = np.searchsorted(self._U, ts_snap, side="right")  # piece starts <= t + SNAP_S
        q = ks[None, :] * self._M + rq[:, None]
        g = np.searchsorted(self._keys, q, side="left") - 1  # the last of them
        g = np.clip(g, self._first[ks][None, :], self._last[ks][None, :])
        dt = np.maximum(ts[:, None] - self._T0[g], 0.0)
        vel = self._V[g]
        pos = self._P0[g] + vel * dt[..., None]
        t = ts_snap[:, None]
        exists = (t >= self._appear[ks][None, :]) & (t < self._disappear[ks][None, :])
        return pos, vel, exists

    def _near(self, robot: np.ndarray, pos: np.ndarray, exists: np.ndarray,
              ks: np.ndarray) -> np.ndarray:
        """(n, g) bool: obstacle ``ks[j]`` placed at ``pos[i, j]`` exists and some part of it
        is within the range of ``robot[i]``."""
        r = robot[:, None, :] - pos
        cd = np.sqrt(r[..., 0] * r[..., 0] + r[..., 1] * r[..., 1])
        rad = self._rad[ks][None, :]
        near = exists & (cd + rad <= self.R - self._eps)
        amb = exists & ~near & (cd - rad <= self.R + self._eps)
        ii, jj = np.nonzero(amb)
        if len(ii):
            kk = ks[jj]
            nv = self._nv[kk]
            for m in np.unique(nv):
                sel = np.flatnonzero(nv == m)
                A = self._stack[int(m)][self._row[kk[sel]]]
                d = _dist_batched(r[ii[sel], jj[sel]], A)
                near[ii[sel], jj[sel]] = d <= self.R
        return near

    def view_all(self, ts: np.ndarray, robot: np.ndarray, ks: np.ndarray | None = None):
        """What sensing would see at the instants ``ts`` from ``robot``, for all obstacles (or
        those of ``ks``).

        Parameters
        ----------
        ts : numpy.ndarray, shape (n,)
            Instants, s.
        robot : numpy.ndarray, shape (n, 2)
            The robot's position at each instant.
        ks : numpy.ndarray of int, optional
            Obstacle indices (default all, in order).

        Returns
        -------
        near : numpy.ndarray of bool, shape (n, g)
            In view: it exists and some part of it is within ``sensor_range``.
        vel, pos : numpy.ndarray, shape (n, g, 2)
            Its true velocity and reference point.
        """
        ts = np.asarray(ts, dtype=float)
        ks = np.arange(self._K) if ks is None else np.asarray(ks, dtype=np.int64)
        pos, vel, exists = self._states(ts, ks)
        return self._near(np.asarray(robot, dtype=float), pos, exists, ks), vel, pos

    def view(self, ts: np.ndarray, robot: np.ndarray):
        """Per obstacle: (in view?, velocity, position) at the instants ``ts``.

        Parameters
        ----------
        ts : numpy.ndarray, shape (n,)
            Instants, s.
        robot : numpy.ndarray, shape (n, 2)
            The robot's position at each instant.

        Returns
        -------
        list of tuple
            For every obstacle, ``(near (n,), vel (n, 2), pos (n, 2))``
            (see :meth:`view_all`).
        """
        near, vel, pos = self.view_all(ts, robot)
        return [(near[:, k], vel[:, k], pos[:, k]) for k in range(self._K)]

    def _mirrors(self):
        """``(in view, known, known velocity)`` as arrays over all obstacles, rebuilt from
        :attr:`in_view` and :attr:`known` when those were changed from outside."""
        if (self._mirror_of is not self.known or len(self.known) != self._n_known
                or len(self.in_view) != self._n_view):
            self._iv[:] = False
            self._iv[list(self.in_view)] = True
            self._has[:] = False
            for k, kn in self.known.items():
                self._has[k] = True
                self._kv[k] = kn.v
                self._kq[k] = kn.q
                self._kt[k] = kn.t
            self._sync()
        return self._iv, self._has, self._kv

    def _seen_empty(self, ts: np.ndarray, robot: np.ndarray, ks: np.ndarray,
                    out: np.ndarray) -> np.ndarray:
        """(n, g) bool: obstacle ``ks[j]`` is known, marked in ``out`` (out of view), and its
        predicted shape (from its last sensing, the velocity kept) is within the range of
        ``robot[i]`` at ``ts[i]``: the robot sees the place empty."""
        P = self._kq[ks][None, :, :] + self._kv[ks][None, :, :] * (
            ts[:, None] - self._kt[ks][None, :])[..., None]
        return self._near(robot, P, out & self._has[ks][None, :], ks)

    def _sync(self) -> None:
        self._mirror_of = self.known
        self._n_known = len(self.known)
        self._n_view = len(self.in_view)

    def first_change(self, ts: np.ndarray, robot: np.ndarray) -> int:
        """Index of the first instant at which sensing brings something new (-1: none).

        News is an obstacle coming into view, leaving it (also by disappearing), in view
        with a velocity that is not the one the robot knows, or known and out of view with
        its predicted shape coming within range (the robot sees the place empty).

        Parameters
        ----------
        ts : numpy.ndarray, shape (n,)
            Instants, s, increasing.
        robot : numpy.ndarray, shape (n, 2)
            The robot's position at each instant.

        Returns
        -------
        int
            Index into ``ts``, -1 when none of them brings news.
        """
        ts = np.asarray(ts, dtype=float)
        robot = np.asarray(robot, dtype=float)
        n = len(ts)
        if n == 0 or self._K == 0:
            return -1
        iv, has, kv = self._mirrors()
        alive = (self._appear <= ts[-1] + SNAP_S) & (self._disappear > ts[0] + SNAP_S)
        ks = np.flatnonzero(alive | iv | has)
        if len(ks) == 0:
            return -1
        was, has, kv = iv[ks], has[ks], kv[ks]
        i0, b = 0, 0
        while i0 < n:
            i1 = min(n, i0 + _BATCHES[min(b, len(_BATCHES) - 1)])
            b += 1
            near, vel, _ = self.view_all(ts[i0:i1], robot[i0:i1], ks)
            change = near != was[None, :]
            change |= near & has[None, :] & np.any(vel != kv[None, :, :], axis=2)
            # a known obstacle out of view whose predicted place comes into view, empty
            change |= self._seen_empty(ts[i0:i1], robot[i0:i1], ks, ~near & ~was[None, :])
            hit = np.flatnonzero(change.any(axis=1))
            if len(hit):
                return i0 + int(hit[0])
            i0 = i1
        return -1

    def sense(self, t: float, robot_xy: np.ndarray) -> list[dict]:
        """Apply a sensing at time ``t``; returns its ``detect`` events (without ``t``).

        Parameters
        ----------
        t : float
            Time, s.
        robot_xy : numpy.ndarray, shape (2,)
            The robot's position.

        Returns
        -------
        list of dict
            A ``detect`` event per obstacle coming into view, by obstacle index.
        """
        events: list[dict] = []
        if self._K == 0:
            return events
        ts = np.array([float(t)])
        ks = np.arange(self._K)
        pos, vel, exists = self._states(ts, ks)
        near = self._near(np.asarray(robot_xy, dtype=float)[None, :], pos, exists, ks)[0]
        pos, vel, exists = pos[0], vel[0], exists[0]
        was, has, kv = self._mirrors()  # the arrays themselves: has sees the forgetting below
        # forgotten: in view at the last sensing and gone now (the robot sees it vanish), or
        # known, out of view, and its predicted place in view (the robot sees it empty)
        forget = was & ~near & ~exists
        out = np.flatnonzero(self._has & ~near & ~forget)
        if len(out):
            forget[out[self._seen_empty(ts, np.asarray(robot_xy, dtype=float)[None, :], out,
                                        np.ones((1, len(out)), dtype=bool))[0]]] = True
        for k in map(int, np.flatnonzero(forget)):
            self.known.pop(k, None)
            self._has[k] = False
        new = near & ~was
        upd = near & (~has | np.any(vel != kv, axis=1) | ~was)
        events = [{"kind": EventKind.DETECT, "obstacle": int(k)} for k in np.flatnonzero(new)]
        for k in map(int, np.flatnonzero(upd)):
            v = vel[k].copy()
            kn = self.known.get(k)
            # seen standing still since: kept while it stands at the same place
            same = (kn is not None and kn.stopped and not np.any(v)
                    and np.array_equal(pos[k], kn.q))
            stopped = kn.stopped_since if same else t
            self.known[k] = Sensed(k, t, pos[k].copy(), v, self.shapes[k],
                                   stopped_since=stopped if not np.any(v) else None)
            self._has[k] = True
            self._kv[k] = v
            self._kq[k] = pos[k]
            self._kt[k] = t
        self.in_view.clear()
        self.in_view.update(map(int, np.flatnonzero(near)))
        self._iv[:] = near
        self._sync()
        return events
