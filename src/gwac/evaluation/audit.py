"""Independent safety audit of an executed trajectory, exact and continuous in time.

The audit answers one question about a run: did the robot keep at least ``margin`` from every
raw obstacle shape (static polygons and moving obstacles at their ground-truth positions), at
every instant, and stay inside the world? It reads only the scenario (raw shapes, the moving
obstacles' legs through :func:`gwac.scenario.motion.track_of`) and the trajectory; it uses none
of the planner's enlarged polygons or compiled kernels, only shapely.

Method
------
The trajectory ``[t, x, y]`` rows mean straight motion at constant speed between consecutive
rows. Time is split at every row and at every velocity change of each moving obstacle. On each
piece the robot's position *relative* to the obstacle's reference point moves on a straight
segment, so the smallest distance over the piece is the distance between that segment and the
obstacle's shape at its reference position, which shapely computes exactly. All pieces of all
obstacles are built as one array of LineStrings and measured with one ``shapely.distance`` call.
For a violating piece, the first instant the clearance drops below ``margin`` is found
analytically: the first time the relative segment enters the ``margin``-capsule of one of the
shape's edges (the union of two discs and a rectangle).

A moving obstacle is checked only while it exists, ``appear <= t < disappear``: the pieces are
clipped to that interval (an obstacle that vanished before the robot got there is no
violation).

**Unavoidable** violations. One definition, used by the audit, the run file and the
benchmarks: a violation against a moving obstacle is *unavoidable* when the obstacle appeared
(at its ``appear`` time; at t = 0 when ``appear`` is 0) with the robot already closer than
``margin`` (less the tolerance) to it, and the violation is the episode that starts at that
instant. Every other violation (the same obstacle approached later, a static obstacle, the
world, the goal) is avoidable. :func:`is_unavoidable` answers it for one violation.

One tolerance, :func:`gwac.geometry.tolerance` of the world: a clearance of ``margin - tol`` or
more passes (grazing at exactly ``margin`` is safe), and the robot may be up to ``tol`` outside
the world rectangle. With ``margin <= tol`` (a point robot with no clearance) a piece violates
when it enters the shape shrunk by ``tol - margin``: touching is safe, entering is not.

Examples
--------
>>> from gwac.scenario import scenario_from_dict
>>> scn = scenario_from_dict({
...     "version": 1, "world": [0, 0, 10, 10], "margin": 1.0,
...     "robot": {"start": [1, 1], "goal": [9, 1], "speed": 1, "max_speed": 2,
...               "sensor_range": 5},
...     "static_obstacles": [[[4, 2], [6, 2], [6, 4], [4, 4]]]})
>>> audit(scn, [[0, 1, 1], [8, 9, 1]]).ok          # passes 1 m below the square: grazing
True
>>> r = audit(scn, [[0, 1, 1.5], [8, 9, 1.5]])   # 0.5 m below: too close from x = 4 - 0.866
>>> r.ok, r.violations[0]["what"], round(r.violations[0]["t"], 6), r.min_clearance
(False, 'static', 2.133975, 0.5)
>>> r.violations[0]["depth"], len(r.avoidable), len(r.unavoidable)
(0.5, 1, 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from ..errors import OptionError
from ..geometry.polygons import goal_tolerance, tolerance
from ..scenario.motion import track_of

__all__ = ["AuditReport", "audit", "audit_run", "goal_tolerance", "is_unavoidable"]


@dataclass(frozen=True)
class AuditReport:
    """Verdict of :func:`audit`.

    Attributes
    ----------
    ok : bool
        True when there is no violation at all.
    min_clearance : float
        Smallest distance from the robot to any raw obstacle shape (static or moving) over the
        whole run; 0 when it touched or entered one; ``inf`` when there is no obstacle.
    violations : list of dict
        One dict per violation episode (a maximal run of consecutive violating pieces against
        the same obstacle), in time order: ``{"t", "what", "index", "clearance"}``.

        * ``t``: the earliest instant of the episode (the clearance first drops below
          ``margin``; the robot first leaves the world).
        * ``what``: ``"static"`` (``index`` in ``static_obstacles``), ``"dynamic"`` (``index``
          in ``dynamic_obstacles``), ``"world"`` (``index`` None; ``clearance`` is the signed
          distance to the world's border, negative outside), or ``"trajectory"`` (the
          trajectory itself is malformed: a teleport, a row with equal time and another place,
          or decreasing times; ``index`` is the offending row, ``clearance`` None, and a
          ``"detail"`` string says what), or ``"goal"`` (the run claims it reached the goal
          but the trajectory ends elsewhere: ``t`` is its end, ``index`` None, ``clearance``
          the distance from the goal).
        * ``clearance``: the smallest distance to the obstacle during the episode.
        * ``depth`` (``"static"``, ``"dynamic"``, ``"world"``): how deep the episode went,
          ``margin - clearance`` for an obstacle, ``-clearance`` (how far outside) for the
          world.
        * ``unavoidable`` (``"dynamic"`` only): True when the obstacle appeared with the
          robot already inside its margin and this is the episode that starts at that
          instant (see the module docstring); every other violation is avoidable.
    margin : float
        The margin that was required.

    Notes
    -----
    :attr:`avoidable` and :attr:`unavoidable` are derived from ``violations`` (the
    ``unavoidable`` flag of each), so they survive :meth:`to_dict` / :meth:`from_dict`; a
    violation without the flag (a run file written before it existed) counts as avoidable.
    ``ok`` still means no violation at all, avoidable or not.
    """

    ok: bool
    min_clearance: float
    violations: list[dict[str, Any]] = field(default_factory=list)
    margin: float = 0.0

    @property
    def unavoidable(self) -> list[dict[str, Any]]:
        """The unavoidable violations (flag ``unavoidable`` true), in time order."""
        return [v for v in self.violations if v.get("unavoidable", False)]

    @property
    def avoidable(self) -> list[dict[str, Any]]:
        """Every other violation, in time order: the ones that count."""
        return [v for v in self.violations if not v.get("unavoidable", False)]

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the run file: ``{"ok", "min_clearance", "violations"}``
        (``min_clearance`` is None when infinite, since JSON has no infinity)."""
        mc = self.min_clearance
        return {
            "ok": bool(self.ok),
            "min_clearance": None if not math.isfinite(mc) else float(mc),
            "violations": [dict(v) for v in self.violations],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], margin: float = 0.0) -> AuditReport:
        """The report of a run file's ``audit`` (None clearance: infinite).

        Parameters
        ----------
        data : dict
            As written by :meth:`to_dict`.
        margin : float
            The margin that was required (the scenario's).

        Returns
        -------
        AuditReport
        """
        mc = data.get("min_clearance")
        return cls(ok=bool(data["ok"]), min_clearance=math.inf if mc is None else float(mc),
                   violations=[dict(v) for v in data.get("violations", [])],
                   margin=float(margin))


# --------------------------------------------------------------------------------------


def _as_trajectory(trajectory) -> np.ndarray:
    traj = np.asarray(trajectory, dtype=float)
    if traj.ndim != 2 or traj.shape[1] != 3 or len(traj) == 0:
        raise OptionError(f"trajectory must be a non-empty (k, 3) array of [t, x, y] rows, "
                         f"got shape {traj.shape}")
    if not np.all(np.isfinite(traj)):
        row = int(np.flatnonzero(~np.all(np.isfinite(traj), axis=1))[0])
        raise OptionError(f"trajectory row {row} is not finite: {traj[row].tolist()}")
    if len(traj) == 1:
        traj = np.vstack([traj, traj])
    return traj


def _first_entry(a: np.ndarray, b: np.ndarray, ring: np.ndarray, geom, thr: float) -> float:
    """Smallest tau in [0, 1] where ``a + tau (b - a)`` comes closer than ``thr`` to ``geom``.

    ``ring`` is the polygon's closed exterior ring (``ring[0] == ring[-1]``). The caller knows
    the segment does come that close. Exact (closed form per edge capsule), with a fallback to
    the segment's nearest point if rounding makes every capsule test miss.
    """
    d = b - a
    dd = float(d @ d)
    if thr <= 0.0:
        # no clearance required: the first point of the segment inside the shrunk shape
        line = shapely.LineString([a, b]) if dd > 0.0 else shapely.Point(a)
        inner = geom.buffer(thr) if thr < 0 else geom
        hit = shapely.intersection(line, inner)
        length = math.sqrt(dd)
        if hit.is_empty or dd == 0.0:
            return 0.0
        pts = shapely.get_coordinates(hit)
        return float(np.min(np.hypot(*(pts - a).T)) / length)
    if shapely.distance(shapely.Point(a), geom) < thr:
        return 0.0
    best = math.inf
    if dd > 0.0:
        # discs around the vertices
        w = a - ring[:-1]
        qb = 2.0 * (w @ d)
        qc = np.einsum("ij,ij->i", w, w) - thr * thr
        disc = qb * qb - 4.0 * dd * qc
        ok = disc > 0.0
        if np.any(ok):
            sq = np.sqrt(disc[ok])
            t1 = (-qb[ok] - sq) / (2.0 * dd)
            t2 = (-qb[ok] + sq) / (2.0 * dd)
            good = (t2 > 0.0) & (t1 < 1.0)
            if np.any(good):
                best = min(best, float(np.max([0.0, np.min(t1[good])])))
        # rectangles along the edges
        e = ring[1:] - ring[:-1]
        ln = np.hypot(e[:, 0], e[:, 1])
        keep = ln > 0
        e, ln, p = e[keep], ln[keep], ring[:-1][keep]
        u = e / ln[:, None]
        n = np.column_stack([-u[:, 1], u[:, 0]])
        rel = a - p
        lo = np.zeros(len(e))
        hi = np.ones(len(e))
        for vec, low, high in ((u, np.zeros(len(e)), ln), (n, -thr, thr)):
            c0 = np.einsum("ij,ij->i", rel, vec)
            c1 = vec @ d
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = (low - c0) / c1
                tb = (high - c0) / c1
            moving = c1 != 0
            t_in = np.where(moving, np.minimum(ta, tb), -np.inf)
            t_out = np.where(moving, np.maximum(ta, tb), np.inf)
            still_out = ~moving & ((c0 < low) | (c0 > high))
            t_in = np.where(still_out, np.inf, t_in)
            lo = np.maximum(lo, t_in)
            hi = np.minimum(hi, t_out)
        good = lo < hi
        if np.any(good):
            best = min(best, float(np.min(lo[good])))
    if math.isfinite(best):
        return min(max(best, 0.0), 1.0)
    line = shapely.LineString([a, b]) if dd > 0 else shapely.Point(a)
    near = shapely.get_coordinates(shapely.shortest_line(line, geom))[0]
    return float(np.hypot(*(near - a)) / math.sqrt(dd)) if dd > 0 else 0.0


def _episodes(pos: np.ndarray, bad: np.ndarray, rows: np.ndarray | None = None,
              clean_end: np.ndarray | None = None) -> list[tuple[int, int]]:
    """Maximal runs of violating pieces adjacent in time, as (first, last) indices.

    ``pos`` are the pieces' positions in their time line (adjacent pieces differ by one),
    ``bad`` flags the violating ones, ``rows`` (optional) the trajectory row of each piece:
    a run also breaks where rows jump by more than one, and after a piece whose end is clean
    (``clean_end``, optional: the robot is outside the margin at the piece's last instant).
    Returns index pairs into ``pos``.
    """
    idx = np.flatnonzero(bad)
    if len(idx) == 0:
        return []
    p = pos[idx]
    gap = np.diff(p) > 1
    if rows is not None:
        gap |= np.diff(rows[idx]) > 1
    if clean_end is not None:
        gap |= clean_end[idx[:-1]]
    cuts = np.flatnonzero(gap)
    starts = np.concatenate([[idx[0]], idx[cuts + 1]])
    ends = np.concatenate([idx[cuts], [idx[-1]]])
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _segments(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shapely segments a[i]-b[i]; one whose squared length is 0 in floating point is a
    Point (GEOS divides by that squared length, with a warning)."""
    out = np.empty(len(a), dtype=object)
    d = b - a
    same = np.einsum("ij,ij->i", d, d) == 0.0
    if np.any(~same):
        out[~same] = shapely.linestrings(np.stack([a[~same], b[~same]], axis=1))
    if np.any(same):
        out[same] = shapely.points(a[same])
    return out


def _bbox_gap(a, b, lo, hi):
    """Distance between each segment's bounding box and a box ``[lo, hi]`` (a lower bound of
    the segment-to-shape distance)."""
    smin = np.minimum(a, b)
    smax = np.maximum(a, b)
    gap = np.maximum(0.0, np.maximum(lo - smax, smin - hi))
    return np.hypot(gap[:, 0], gap[:, 1])


def _too_close(lines, geoms, dist, thr):
    """Boolean per piece: closer than ``thr`` (or, with ``thr <= 0``, entering the shape
    shrunk by ``-thr``)."""
    if thr > 0.0:
        return dist < thr
    shrunk = shapely.buffer(geoms, thr) if thr < 0 else geoms
    return shapely.intersects(lines, shrunk) & ~shapely.is_empty(shrunk)


def _closer(rel, geom, thr: float) -> bool:
    """True when the point ``rel`` (relative to the shape's reference point) is closer than
    ``thr`` to ``geom`` (with ``thr <= 0``: inside the shape shrunk by ``-thr``), the test of
    :func:`_too_close` for one point."""
    pt = shapely.Point(float(rel[0]), float(rel[1]))
    if thr > 0.0:
        return bool(shapely.distance(pt, geom) < thr)
    inner = shapely.buffer(geom, thr) if thr < 0 else geom
    return bool(not inner.is_empty and shapely.intersects(pt, inner))


def _position_at(traj: np.ndarray, t: float) -> np.ndarray | None:
    """The robot's position at ``t`` on the first row interval that contains it (the one
    the audit's time-ordered pieces meet first); None outside the trajectory's times."""
    times = traj[:, 0]
    for i in range(len(traj) - 1):
        t0, t1 = times[i], times[i + 1]
        if t0 <= t <= t1:
            f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
            return traj[i, 1:] + f * (traj[i + 1, 1:] - traj[i, 1:])
    return None


def is_unavoidable(scn, trajectory, violation: dict[str, Any]) -> bool:
    """Whether one violation of :func:`audit` is unavoidable, by the one definition.

    A violation is unavoidable when it is against a moving obstacle (``"what"`` is
    ``"dynamic"``), the obstacle appeared (at its ``appear`` time; at t = 0 when ``appear`` is
    0) with the robot already closer than ``margin`` less the audit's tolerance to its raw
    shape, and the violation is the episode that starts at that instant (its ``"t"`` is the
    ``appear`` time). Every other violation (static, world, goal, trajectory, or a moving
    obstacle approached after it appeared) is avoidable. The audit sets each violation's
    ``"unavoidable"`` flag with the same test; this function recomputes it from the scenario
    and the trajectory (for violations read from elsewhere, e.g. an old run file).

    Parameters
    ----------
    scn : Scenario
        The scenario the trajectory was driven in.
    trajectory : array_like, shape (k, 3)
        Rows ``[t, x, y]``, as for :func:`audit`.
    violation : dict
        One of :attr:`AuditReport.violations` (``"what"``, ``"index"``, ``"t"`` are read).

    Returns
    -------
    bool

    Raises
    ------
    OptionError (a ValueError)
        If ``trajectory`` is not a non-empty finite (k, 3) array.

    Examples
    --------
    >>> from gwac.scenario import scenario_from_dict
    >>> scn = scenario_from_dict({
    ...     "version": 1, "world": [0, 0, 10, 10], "margin": 1.0,
    ...     "robot": {"start": [1, 5], "goal": [9, 5], "speed": 1, "max_speed": 2,
    ...               "sensor_range": 5},
    ...     "dynamic_obstacles": [{"shape": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5],
    ...                                      [-0.5, 0.5]], "start": [3, 5], "appear": 2}]})
    >>> traj = [[0, 1, 5], [8, 9, 5]]              # at x = 3 when it appears there
    >>> (v,) = audit(scn, traj).violations
    >>> v["t"], v["unavoidable"], is_unavoidable(scn, traj, v)
    (2.0, True, True)
    """
    traj = _as_trajectory(trajectory)
    if violation.get("what") != "dynamic" or violation.get("index") is None:
        return False
    k = int(violation["index"])
    if not 0 <= k < len(scn.dynamic_obstacles):
        return False
    tr = track_of(scn.dynamic_obstacles[k])
    if not tr.appear < tr.disappear:
        return False
    t = float(violation["t"])
    if abs(t - tr.appear) > 1e-9 * max(1.0, abs(tr.appear)):
        return False
    pos = _position_at(traj, tr.appear)
    if pos is None:
        return False
    thr = float(scn.margin) - tolerance(scn.world)
    return _closer(pos - tr.position(tr.appear), shapely.Polygon(tr.shape), thr)


def audit(scn, trajectory, *, reached: bool = False) -> AuditReport:
    """Check an executed trajectory against the scenario's ground truth, exactly.

    Parameters
    ----------
    scn : Scenario
        The scenario (its raw static polygons, moving obstacles' legs, world and margin).
    trajectory : array_like, shape (k, 3)
        Rows ``[t, x, y]``; straight motion at constant speed between consecutive rows.
    reached : bool, optional
        The run claims to have reached the goal: then the trajectory must end at the goal
        (within :func:`goal_tolerance`), else it is a ``"goal"`` violation.

    Returns
    -------
    AuditReport
        ``ok`` is True when the robot kept at least ``margin - tol`` from every raw obstacle
        at every instant, stayed in the world (within ``tol``) and the trajectory is
        well-formed (times never decrease, no jump in zero time).

    Raises
    ------
    OptionError (a ValueError)
        If ``trajectory`` is not a non-empty finite (k, 3) array.

    Notes
    -----
    A moving obstacle is checked while it exists, from its ``appear`` time (including that
    instant) until its ``disappear`` time (excluded; never without one); after its last leg
    it stands still. Each violation says how deep it went (``depth``); a moving obstacle's
    says whether it was ``unavoidable`` (the obstacle appeared with the robot already inside
    its margin: :func:`is_unavoidable`). Equal consecutive times with the same place are
    allowed (a zero-length wait); rows are not required to be distinct.
    """
    traj = _as_trajectory(trajectory)
    tol = tolerance(scn.world)
    margin = float(scn.margin)
    thr = margin - tol
    t = traj[:, 0]
    P = traj[:, 1:]
    A, B = P[:-1], P[1:]
    ta, tb = t[:-1], t[1:]
    dt = tb - ta
    n = len(A)
    violations: list[dict[str, Any]] = []

    # -- the trajectory itself ---------------------------------------------------------
    jump = np.hypot(*(B - A).T)
    for i in np.flatnonzero(dt < 0):
        violations.append({"t": float(ta[i]), "what": "trajectory", "index": int(i + 1),
                           "clearance": None,
                           "detail": f"time goes back from {ta[i]:g} to {tb[i]:g} s"})
    for i in np.flatnonzero((dt == 0) & (jump > tol)):
        violations.append({"t": float(ta[i]), "what": "trajectory", "index": int(i + 1),
                           "clearance": None,
                           "detail": f"jumps {jump[i]:g} m in zero time"})

    # -- the world ---------------------------------------------------------------------
    xmin, ymin, xmax, ymax = (float(v) for v in scn.world)

    def sides(p):
        return np.column_stack([p[:, 0] - xmin, xmax - p[:, 0], p[:, 1] - ymin, ymax - p[:, 1]])

    SA, SB = sides(A), sides(B)
    wclear = np.minimum(SA.min(axis=1), SB.min(axis=1))   # linear along a segment: ends
    for s0, s1 in _episodes(np.arange(n), wclear < -tol):
        # first time one side's signed clearance (linear in tau) drops below -tol
        tau = 1.0
        for sa, sb in zip(SA[s0], SB[s0], strict=True):
            if sa < -tol:
                tau = 0.0
            elif sb < -tol:
                tau = min(tau, (-tol - sa) / (sb - sa))
        wc = float(np.min(wclear[s0:s1 + 1]))
        violations.append({"t": float(ta[s0] + tau * (tb[s0] - ta[s0])), "what": "world",
                           "index": None, "clearance": wc, "depth": -wc})

    # -- static obstacles: the robot's own segments, through an STRtree -----------------
    min_clearance = math.inf
    static = [shapely.Polygon(np.asarray(p, dtype=float)) for p in scn.static_obstacles]
    if static and n:
        lines = _segments(A, B)
        tree = shapely.STRtree(static)
        sarr = np.asarray(static, dtype=object)
        # an upper bound of the smallest clearance, from a sample of rows, then every pair
        # (segment, polygon) within reach of it or of the threshold, measured exactly
        sample = np.unique(np.linspace(0, n - 1, min(n, 128)).astype(int))
        ub = float(np.min(shapely.distance(lines[sample][:, None], sarr[None, :])))
        li, pk = tree.query(lines, predicate="dwithin", distance=max(thr, ub) + tol)
        if len(li):
            geoms = sarr[pk]
            d = shapely.distance(lines[li], geoms)
            min_clearance = float(np.min(d))
            bad = _too_close(lines[li], geoms, d, thr)
            li, pk, d = li[bad], pk[bad], d[bad]
            for k in np.unique(pk):
                sel = np.argsort(li[pk == k], kind="stable")
                rows, dk = li[pk == k][sel], d[pk == k][sel]
                g = static[int(k)]
                ring = np.asarray(g.exterior.coords)
                for s0, s1 in _episodes(np.arange(len(rows)), np.ones(len(rows), bool), rows):
                    i = int(rows[s0])
                    tau = _first_entry(A[i], B[i], ring, g, thr)
                    ck = float(np.min(dk[s0:s1 + 1]))
                    violations.append({"t": float(ta[i] + tau * (tb[i] - ta[i])),
                                       "what": "static", "index": int(k),
                                       "clearance": ck, "depth": margin - ck})

    # -- moving obstacles: relative segments per (row interval x leg) piece --------------
    ok_time = dt >= 0
    pieces = []   # per obstacle: (rel_a, rel_b, lo, hi, row, shape)
    tracks = [track_of(obs) for obs in scn.dynamic_obstacles]
    for tr in tracks:
        # the pieces clipped to [appear, disappear): a piece must start before disappear
        ends = np.minimum(np.append(tr.t0[1:], np.inf), tr.disappear)
        lo = np.maximum(ta[:, None], tr.t0[None, :])           # (n, legs): row-major order
        hi = np.minimum(tb[:, None], ends[None, :])            # = time order
        keep = ok_time[:, None] & (hi >= lo) & (lo < tr.disappear)
        row, j = np.nonzero(keep)
        lo, hi = lo[row, j], hi[row, j]
        d = dt[row]
        with np.errstate(divide="ignore", invalid="ignore"):
            f_lo = np.where(d > 0, (lo - ta[row]) / d, 0.0)[:, None]
            f_hi = np.where(d > 0, (hi - ta[row]) / d, 1.0)[:, None]
        seg = B[row] - A[row]
        ra = A[row] + f_lo * seg - (tr.p0[j] + tr.v[j] * (lo - tr.t0[j])[:, None])
        rb = A[row] + f_hi * seg - (tr.p0[j] + tr.v[j] * (hi - tr.t0[j])[:, None])
        pieces.append((ra, rb, lo, hi, row, shapely.Polygon(tr.shape)))
    if pieces:
        counts = [len(p[0]) for p in pieces]
        owner = np.repeat(np.arange(len(pieces)), counts)
        ra = np.concatenate([p[0] for p in pieces])
        rb = np.concatenate([p[1] for p in pieces])
        lo_all = np.concatenate([p[2] for p in pieces])
        hi_all = np.concatenate([p[3] for p in pieces])
        row_all = np.concatenate([p[4] for p in pieces])
        shapes = np.asarray([p[5] for p in pieces], dtype=object)
        rings = [np.asarray(g.exterior.coords) for g in shapes]
        bmin = np.asarray([r.min(axis=0) for r in rings])[owner]
        bmax = np.asarray([r.max(axis=0) for r in rings])[owner]
        # Exact distances only where they can matter: a piece whose bounding box is farther
        # from the shape's bounding box than both the threshold and a known upper bound of
        # the minimum can neither violate nor be the minimum.
        lb = _bbox_gap(ra, rb, bmin, bmax)
        if len(lb):
            few = np.argpartition(lb, min(7, len(lb) - 1))[:8]
            ub = shapely.distance(_segments(ra[few], rb[few]), shapes[owner[few]])
            cand = np.flatnonzero(lb <= max(thr, float(np.min(ub))) + tol)   # + rounding
            lines = _segments(ra[cand], rb[cand])
            geoms = shapes[owner[cand]]
            dist = shapely.distance(lines, geoms)
            if len(dist):
                min_clearance = min(min_clearance, float(np.min(dist)))
            bad = _too_close(lines, geoms, dist, thr)
            # a violating piece whose last instant is clean ends its episode (the robot got
            # out; coming back in on the next piece is a new episode)
            ends_in = np.zeros(len(cand), dtype=bool)
            if np.any(bad):
                ends = shapely.points(rb[cand[bad]])
                ends_in[bad] = _too_close(ends, geoms[bad],
                                          shapely.distance(ends, geoms[bad]), thr)
            for k in np.unique(owner[cand[bad]]):
                mine = owner[cand] == k
                c, dk, bk = cand[mine], dist[mine], bad[mine]
                # c is in time order; pieces adjacent in time are adjacent in the obstacle's
                # piece list (consecutive positions) and do not skip a row
                pos = c - np.searchsorted(owner, k)
                for s0, s1 in _episodes(pos, bk, row_all[c], ~ends_in[mine]):
                    p = int(c[s0])
                    g = shapes[k]
                    tau = _first_entry(ra[p], rb[p], rings[k], g, thr)
                    members = slice(s0, s1 + 1)
                    ck = float(np.min(dk[members][bk[members]]))
                    # the episode starts at the instant the obstacle appears, the robot
                    # (relative start point ra) already too close: the one definition
                    at_appear = lo_all[p] == tracks[k].appear and _closer(ra[p], g, thr)
                    violations.append({
                        "t": float(lo_all[p] + tau * (hi_all[p] - lo_all[p])),
                        "what": "dynamic", "index": int(k),
                        "clearance": ck, "depth": margin - ck,
                        "unavoidable": bool(at_appear),
                    })

    # -- the end ------------------------------------------------------------------------
    if reached:
        miss = float(np.hypot(*(traj[-1, 1:] - np.asarray(scn.robot.goal, dtype=float))))
        if miss > goal_tolerance(scn.world):
            violations.append({"t": float(traj[-1, 0]), "what": "goal", "index": None,
                               "clearance": miss,
                               "detail": f"claims to have reached the goal but ends {miss:g} m "
                                         f"from it"})

    violations.sort(key=lambda v: (v["t"], v["what"], -1 if v["index"] is None else v["index"]))
    return AuditReport(ok=not violations, min_clearance=min_clearance, violations=violations,
                       margin=margin)


def audit_run(scn, run) -> AuditReport:
    """:func:`audit` of a run.

    Parameters
    ----------
    scn : Scenario
        The scenario the run was made in.
    run : Run or dict
        A ``gwac.Run`` (its ``.trajectory``) or a run file's dict (its
        ``"trajectory"``).

    Returns
    -------
    AuditReport
    """
    traj = run["trajectory"] if isinstance(run, dict) else run.trajectory
    status = run.get("status") if isinstance(run, dict) else getattr(run, "status", None)
    return audit(scn, traj, reached=status == "reached")
