"""Geometry: polygon checks, obstacle enlargement and vectorised segment predicates.

Conventions (one tolerance, in one place: :func:`tolerance`):

* A point is *strictly inside* a polygon when it is inside and farther than the tolerance
  from its boundary. Points on the boundary are free.
* A segment *enters* a polygon when some part of it (longer than the tolerance) lies strictly
  inside. A segment that runs along an edge or touches a vertex does not enter; a diagonal of a
  convex polygon does.

The segment kernels are compiled with numba (cached on disk) and take polygons packed into
flat arrays (:class:`Packed`), so the N x N visibility build has no Python loop over pairs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numba import njit, prange
from shapely.geometry import LinearRing, Polygon

if TYPE_CHECKING:  # pragma: no cover
    from .scenario import Scenario

__all__ = [
    "tolerance",
    "polygon_problem",
    "clean_polygon",
    "enlarge_polygon",
    "enlarge_all",
    "inside_world",
    "obstacles_containing",
    "Packed",
    "pack_polygons",
    "segments_enter_count",
    "segments_free",
    "points_strictly_inside",
]

ENLARGE_MODES = ("bbox", "offset")
MITRE_LIMIT = 5.0


def tolerance(world) -> float:
    """The one geometric tolerance of a scene: 1e-9 of its size (at least 1e-9 m)."""
    xmin, ymin, xmax, ymax = (float(v) for v in world)
    return 1e-9 * max(1.0, xmax - xmin, ymax - ymin)


def _dedup(coords: np.ndarray) -> np.ndarray:
    """Drop repeated consecutive vertices (and a closing vertex equal to the first)."""
    keep = np.ones(len(coords), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(coords, axis=0)) > 0.0, axis=1)
    out = coords[keep]
    if len(out) > 1 and np.all(out[0] == out[-1]):
        out = out[:-1]
    return out


def polygon_problem(coords) -> str | None:
    """Say why ``coords`` is not a usable simple polygon, or return None.

    Examples
    --------
    >>> polygon_problem([[0, 0], [1, 0], [0, 1]]) is None
    True
    >>> polygon_problem([[0, 0], [1, 1], [1, 0], [0, 1]])
    'polygon is self-intersecting (near 0.5, 0.5)'
    """
    arr = np.asarray(coords, dtype=float)
    pts = _dedup(arr)
    distinct = len(np.unique(pts, axis=0))
    if distinct < 3:
        return f"polygon needs at least 3 distinct vertices (got {distinct})"
    ring = LinearRing(pts)
    if not ring.is_simple:
        reason = shapely.is_valid_reason(Polygon(pts))
        near = ""
        if "[" in reason:
            xy = reason[reason.index("[") + 1 : reason.index("]")].split()
            try:
                near = f" (near {float(xy[0]):g}, {float(xy[1]):g})"
            except (ValueError, IndexError):  # pragma: no cover - defensive
                near = ""
        return f"polygon is self-intersecting{near}"
    if abs(Polygon(pts).area) <= 0.0:
        return "polygon has zero area (its vertices are collinear)"
    return None


def clean_polygon(coords) -> np.ndarray:
    """Vertices as a float array (k, 2), counter-clockwise, without repeated vertices.

    The first vertex stays first; a clockwise polygon is reversed (``v0, v3, v2, v1``).
    """
    pts = _dedup(np.asarray(coords, dtype=float))
    x, y = pts[:, 0], pts[:, 1]
    area2 = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    if area2 < 0:
        pts = np.concatenate([pts[:1], pts[:0:-1]])
    return pts


def enlarge_polygon(coords, margin: float, mode: str = "bbox") -> np.ndarray:
    """Grow a raw obstacle by ``margin``.

    Parameters
    ----------
    coords : array_like, shape (k, 2)
        The raw polygon, either orientation.
    margin : float
        Enlargement distance, >= 0.
    mode : {"bbox", "offset"}
        ``bbox``: the paper's enclosing rectangle grown by ``margin`` (Fig. 8), vertices
        ``(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)``. ``offset``: the polygon
        itself grown by ``margin`` with mitred corners (tighter; keeps concave shapes); the
        first vertex is the one grown from the raw first vertex.

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        Counter-clockwise vertices. Either mode contains every point within ``margin`` of the
        raw shape.

    Examples
    --------
    >>> enlarge_polygon([[0, 0], [2, 0], [1, 1]], 1.0).tolist()
    [[-1.0, -1.0], [3.0, -1.0], [3.0, 2.0], [-1.0, 2.0]]
    """
    if mode not in ENLARGE_MODES:
        raise ValueError(f"unknown enlarge mode {mode!r} (choose from {', '.join(ENLARGE_MODES)})")
    pts = clean_polygon(coords)
    if mode == "bbox":
        x0, y0 = pts.min(axis=0) - margin
        x1, y1 = pts.max(axis=0) + margin
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    if margin == 0:
        return pts
    grown = Polygon(pts).buffer(margin, join_style="mitre", mitre_limit=MITRE_LIMIT)
    grown = shapely.geometry.polygon.orient(grown, 1.0)
    ring = np.asarray(grown.exterior.coords)[:-1]
    ring = _drop_collinear(ring)
    # Start at the enlarged vertex nearest to the raw first vertex's mitre direction.
    first = int(np.argmin(np.hypot(*(ring - pts[0]).T)))
    return np.roll(ring, -first, axis=0)


def _drop_collinear(ring: np.ndarray) -> np.ndarray:
    prev = np.roll(ring, 1, axis=0)
    nxt = np.roll(ring, -1, axis=0)
    cross = (ring[:, 0] - prev[:, 0]) * (nxt[:, 1] - prev[:, 1]) - (
        ring[:, 1] - prev[:, 1]
    ) * (nxt[:, 0] - prev[:, 0])
    scale = np.hypot(*(nxt - prev).T) * np.hypot(*(ring - prev).T) + 1e-300
    keep = np.abs(cross) / scale > 1e-12
    return ring[keep] if keep.sum() >= 3 else ring


def enlarge_all(scn: Scenario) -> list[np.ndarray]:
    """The enlarged static obstacles of a scenario, in file order."""
    return [enlarge_polygon(p, scn.margin, scn.enlarge) for p in scn.static_obstacles]


def inside_world(p, world, tol: float | None = None) -> bool:
    """True when point ``p`` lies in the closed world rectangle."""
    tol = tolerance(world) if tol is None else tol
    xmin, ymin, xmax, ymax = world
    return bool(xmin - tol <= p[0] <= xmax + tol and ymin - tol <= p[1] <= ymax + tol)


def obstacles_containing(p, polys: list[np.ndarray], tol: float = 1e-9) -> list[int]:
    """Indices of the polygons that contain ``p`` strictly (not on the boundary)."""
    if not polys:
        return []
    packed = pack_polygons(polys)
    pt = np.asarray([p], dtype=float)
    inside = _points_inside_matrix(pt, packed.V, packed.off, packed.bbox, tol)
    return [int(k) for k in np.flatnonzero(inside[0])]


# --------------------------------------------------------------------------------------
# Packed polygons and the compiled kernels


@dataclass(frozen=True)
class Packed:
    """Polygons packed for the kernels: vertices ``V`` (M, 2), polygon k is
    ``V[off[k]:off[k+1]]``, and bounding boxes ``bbox`` (K, 4) as xmin, ymin, xmax, ymax."""

    V: np.ndarray
    off: np.ndarray
    bbox: np.ndarray

    @property
    def count(self) -> int:
        """Number of polygons."""
        return len(self.off) - 1


def pack_polygons(polys: list[np.ndarray]) -> Packed:
    """Pack a list of (k, 2) vertex arrays into a :class:`Packed`."""
    if not polys:
        return Packed(np.zeros((0, 2)), np.zeros(1, dtype=np.int64), np.zeros((0, 4)))
    V = np.ascontiguousarray(np.concatenate(polys).astype(float))
    off = np.zeros(len(polys) + 1, dtype=np.int64)
    off[1:] = np.cumsum([len(p) for p in polys])
    bbox = np.array([[*p.min(axis=0), *p.max(axis=0)] for p in polys], dtype=float)
    return Packed(V, off, bbox)


@njit(cache=True, inline="always")
def _strictly_inside(x, y, V, s, e, tol):
    """Point strictly inside polygon V[s:e] (crossing number, then boundary distance)."""
    inside = False
    j = e - 1
    for i in range(s, e):
        xi, yi = V[i, 0], V[i, 1]
        xj, yj = V[j, 0], V[j, 1]
        if (yi > y) != (yj > y):
            xc = xi + (y - yi) * (xj - xi) / (yj - yi)
            if x < xc:
                inside = not inside
        j = i
    if not inside:
        return False
    tol2 = tol * tol
    j = e - 1
    for i in range(s, e):
        ax, ay = V[j, 0], V[j, 1]
        ex, ey = V[i, 0] - ax, V[i, 1] - ay
        l2 = ex * ex + ey * ey
        t = 0.0
        if l2 > 0.0:
            t = ((x - ax) * ex + (y - ay) * ey) / l2
            t = min(1.0, max(0.0, t))
        dx = ax + t * ex - x
        dy = ay + t * ey - y
        if dx * dx + dy * dy <= tol2:
            return False
        j = i
    return True


@njit(cache=True)
def _enters(px, py, qx, qy, V, s, e, tol, ts):
    """True when segment pq enters the interior of polygon V[s:e]; ``ts`` is scratch."""
    dx = qx - px
    dy = qy - py
    L2 = dx * dx + dy * dy
    if L2 <= tol * tol:
        return _strictly_inside(px, py, V, s, e, tol)
    L = np.sqrt(L2)
    ts[0] = 0.0
    ts[1] = 1.0
    n = 2
    j = e - 1
    for i in range(s, e):
        ax, ay = V[j, 0], V[j, 1]
        bx, by = V[i, 0], V[i, 1]
        oa = (dx * (ay - py) - dy * (ax - px)) / L
        ob = (dx * (by - py) - dy * (bx - px)) / L
        if abs(oa) <= tol:
            t = ((ax - px) * dx + (ay - py) * dy) / L2
            if 0.0 < t < 1.0:
                ts[n] = t
                n += 1
        if (oa > tol and ob < -tol) or (oa < -tol and ob > tol):
            ex = bx - ax
            ey = by - ay
            den = dx * ey - dy * ex
            t = ((ax - px) * ey - (ay - py) * ex) / den
            if 0.0 < t < 1.0:
                ts[n] = t
                n += 1
        j = i
    # insertion sort of the contact parameters
    for a in range(1, n):
        v = ts[a]
        b = a - 1
        while b >= 0 and ts[b] > v:
            ts[b + 1] = ts[b]
            b -= 1
        ts[b + 1] = v
    step = tol / L
    for a in range(n - 1):
        t0 = ts[a]
        t1 = ts[a + 1]
        if t1 - t0 <= step:
            continue
        tm = 0.5 * (t0 + t1)
        if _strictly_inside(px + tm * dx, py + tm * dy, V, s, e, tol):
            return True
    return False


@njit(cache=True)
def _bbox_overlap(px, py, qx, qy, bb, k, tol):
    return not (
        max(px, qx) < bb[k, 0] - tol
        or min(px, qx) > bb[k, 2] + tol
        or max(py, qy) < bb[k, 1] - tol
        or min(py, qy) > bb[k, 3] + tol
    )


@njit(cache=True, parallel=True)
def _count_matrix(nodes, V, off, bb, tol):
    """B-like matrix: for every node pair, the number of polygons the segment enters."""
    n = nodes.shape[0]
    K = off.shape[0] - 1
    maxv = 0
    for k in range(K):
        maxv = max(maxv, off[k + 1] - off[k])
    out = np.zeros((n, n), dtype=np.int64)
    for i in prange(n):
        ts = np.empty(2 * maxv + 2)
        px, py = nodes[i, 0], nodes[i, 1]
        for j in range(i + 1, n):
            qx, qy = nodes[j, 0], nodes[j, 1]
            c = 0
            for k in range(K):
                if _bbox_overlap(px, py, qx, qy, bb, k, tol):
                    if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                        c += 1
            out[i, j] = c
    for i in range(n):
        for j in range(i + 1, n):
            out[j, i] = out[i, j]
    return out


@njit(cache=True, parallel=True)
def _count_pairs(P, Q, V, off, bb, tol, stop_at_first):
    m = P.shape[0]
    K = off.shape[0] - 1
    maxv = 0
    for k in range(K):
        maxv = max(maxv, off[k + 1] - off[k])
    out = np.zeros(m, dtype=np.int64)
    for i in prange(m):
        ts = np.empty(2 * maxv + 2)
        px, py, qx, qy = P[i, 0], P[i, 1], Q[i, 0], Q[i, 1]
        c = 0
        for k in range(K):
            if _bbox_overlap(px, py, qx, qy, bb, k, tol):
                if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                    c += 1
                    if stop_at_first:
                        break
        out[i] = c
    return out


@njit(cache=True)
def _points_inside_matrix(P, V, off, bb, tol):
    m = P.shape[0]
    K = off.shape[0] - 1
    out = np.zeros((m, K), dtype=np.bool_)
    for i in range(m):
        x, y = P[i, 0], P[i, 1]
        for k in range(K):
            if bb[k, 0] - tol <= x <= bb[k, 2] + tol and bb[k, 1] - tol <= y <= bb[k, 3] + tol:
                out[i, k] = _strictly_inside(x, y, V, off[k], off[k + 1], tol)
    return out


def count_matrix(nodes: np.ndarray, packed: Packed, tol: float) -> np.ndarray:
    """For every pair of ``nodes``, how many packed polygons the segment between them enters.

    Returns a symmetric (n, n) int array with a zero diagonal.
    """
    nodes = np.ascontiguousarray(nodes, dtype=float)
    if packed.count == 0:
        return np.zeros((len(nodes), len(nodes)), dtype=np.int64)
    return _count_matrix(nodes, packed.V, packed.off, packed.bbox, float(tol))


def segments_enter_count(P, Q, packed: Packed, tol: float) -> np.ndarray:
    """For segments ``P[i]``-``Q[i]``, the number of packed polygons each enters."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=float)
    if packed.count == 0 or len(P) == 0:
        return np.zeros(len(P), dtype=np.int64)
    return _count_pairs(P, Q, packed.V, packed.off, packed.bbox, float(tol), False)


def segments_free(P, Q, packed: Packed, tol: float) -> np.ndarray:
    """True for each segment ``P[i]``-``Q[i]`` that enters none of the packed polygons."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=float)
    if packed.count == 0 or len(P) == 0:
        return np.ones(len(P), dtype=bool)
    return _count_pairs(P, Q, packed.V, packed.off, packed.bbox, float(tol), True) == 0


def points_strictly_inside(P, packed: Packed, tol: float) -> np.ndarray:
    """(m, K) bool: point i strictly inside polygon k."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    if packed.count == 0:
        return np.zeros((len(P), 0), dtype=bool)
    return _points_inside_matrix(P, packed.V, packed.off, packed.bbox, float(tol))
