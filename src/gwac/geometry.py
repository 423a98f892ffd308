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
from functools import cached_property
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
    "Grid",
    "build_grid",
    "pack_polygons",
    "segments_enter_count",
    "segments_free",
    "points_strictly_inside",
    "points_inside_any",
    "visibility_matrices",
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
    # Start at the enlarged vertex nearest to the raw first vertex.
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


def obstacles_containing(p, polys: list[np.ndarray], tol: float) -> list[int]:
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

    @cached_property
    def grid(self) -> Grid:
        """A uniform spatial grid over the polygons (built on first use, then kept)."""
        return build_grid(self)


def pack_polygons(polys: list[np.ndarray]) -> Packed:
    """Pack a list of (k, 2) vertex arrays into a :class:`Packed`."""
    if not polys:
        return Packed(np.zeros((0, 2)), np.zeros(1, dtype=np.int64), np.zeros((0, 4)))
    V = np.ascontiguousarray(np.concatenate(polys), dtype=float)
    off = np.zeros(len(polys) + 1, dtype=np.int64)
    off[1:] = np.cumsum([len(p) for p in polys])
    lo = np.minimum.reduceat(V, off[:-1], axis=0)
    hi = np.maximum.reduceat(V, off[:-1], axis=0)
    bbox = np.ascontiguousarray(np.column_stack([lo, hi]))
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
    """True when segment pq enters the interior of polygon V[s:e]; ``ts`` is scratch.

    Quick exit first: if every vertex is within ``tol / 2`` of one closed side of the
    segment's line, no point of the segment is farther than ``tol / 2`` from the polygon's
    boundary, so none is strictly inside (by more than ``tol``).
    """
    dx = qx - px
    dy = qy - py
    L2 = dx * dx + dy * dy
    if L2 <= tol * tol:
        return _strictly_inside(px, py, V, s, e, tol)
    L = np.sqrt(L2)
    half = 0.5 * tol * L  # cross products compared with tol / 2 times |PQ|
    pos = False
    neg = False
    for i in range(s, e):
        o = dx * (V[i, 1] - py) - dy * (V[i, 0] - px)
        if o > half:
            pos = True
            if neg:
                break
        elif o < -half:
            neg = True
            if pos:
                break
    if not (pos and neg):
        return False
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
    maxv = _maxv(off)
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


@njit(cache=True)
def _brute_chunk(c0, step, P, Q, V, off, bb, tol, stop_at_first, out):
    K = off.shape[0] - 1
    ts = np.empty(2 * _maxv(off) + 2)
    for i in range(c0, P.shape[0], step):
        px, py, qx, qy = P[i, 0], P[i, 1], Q[i, 0], Q[i, 1]
        c = 0
        for k in range(K):
            if _bbox_overlap(px, py, qx, qy, bb, k, tol):
                if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                    c += 1
                    if stop_at_first:
                        break
        out[i] = c


@njit(cache=True, parallel=True)
def _count_pairs(P, Q, V, off, bb, tol, stop_at_first):
    """Brute force: every segment against every polygon (bbox reject, then ``_enters``)."""
    out = np.zeros(P.shape[0], dtype=np.int64)
    nchunks = 16
    for c in prange(nchunks):
        _brute_chunk(c, nchunks, P, Q, V, off, bb, tol, stop_at_first, out)
    return out


@njit(cache=True)
def _count_pairs_ser(P, Q, V, off, bb, tol, stop_at_first):
    """Serial twin of :func:`_count_pairs`."""
    out = np.zeros(P.shape[0], dtype=np.int64)
    _brute_chunk(0, 1, P, Q, V, off, bb, tol, stop_at_first, out)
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


# --------------------------------------------------------------------------------------
# Uniform grid over the polygons' bounding boxes, and the grid-walking segment kernels.
#
# A segment can only enter polygon k inside k's bounding box, so it is enough to test the
# polygons registered in the grid cells the segment crosses (walked in order from P to Q,
# Amanatides-Woo); a stamp array makes each polygon be tested once per segment. The answers
# are exactly those of the brute-force kernels (same ``_enters`` decision, same tolerance).

#: Grid cell side as a multiple of sqrt(area / polygons).
GRID_FACTOR = 0.5
#: Most cells along one axis.
GRID_MAX_CELLS = 2048
#: Below this many polygons the brute-force kernels (bbox reject only) are used.
GRID_MIN_POLYGONS = 24
#: Below this much work (segments x polygons) the serial kernels are used (thread start-up
#: costs more than it saves).
PARALLEL_MIN_WORK = 4_000_000


@dataclass(frozen=True)
class Grid:
    """A uniform grid: cell ``(ix, iy)`` (``c = iy * nx + ix``) covers
    ``[x0 + ix h, x0 + (ix+1) h] x [y0 + iy h, y0 + (iy+1) h]`` and lists the polygons whose
    bounding box meets it: ``items[start[c]:start[c+1]]``."""

    x0: float
    y0: float
    h: float
    nx: int
    ny: int
    start: np.ndarray
    items: np.ndarray

    def args(self) -> tuple:
        """The grid as kernel arguments."""
        return (self.x0, self.y0, self.h, self.nx, self.ny, self.start, self.items)

    @classmethod
    def empty(cls) -> Grid:
        """A one-cell grid listing no polygon (the kernels' argument when no grid is used)."""
        return cls(0.0, 0.0, 1.0, 1, 1, np.zeros(2, dtype=np.int64), np.zeros(0, np.int64))


@njit(cache=True)
def _grid_cells(bb, x0, y0, h, nx, ny, pad):
    K = bb.shape[0]
    lo = np.empty((K, 2), dtype=np.int64)
    hi = np.empty((K, 2), dtype=np.int64)
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    for k in range(K):
        ax = min(nx - 1, max(0, int(np.floor((bb[k, 0] - pad - x0) / h))))
        bx = min(nx - 1, max(0, int(np.floor((bb[k, 2] + pad - x0) / h))))
        ay = min(ny - 1, max(0, int(np.floor((bb[k, 1] - pad - y0) / h))))
        by = min(ny - 1, max(0, int(np.floor((bb[k, 3] + pad - y0) / h))))
        lo[k, 0], lo[k, 1], hi[k, 0], hi[k, 1] = ax, ay, bx, by
        for iy in range(ay, by + 1):
            for ix in range(ax, bx + 1):
                counts[iy * nx + ix + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for k in range(K):
        for iy in range(lo[k, 1], hi[k, 1] + 1):
            for ix in range(lo[k, 0], hi[k, 0] + 1):
                c = iy * nx + ix
                items[fill[c]] = k
                fill[c] += 1
    return start, items


def build_grid(packed: Packed, cell: float | None = None) -> Grid:
    """A uniform grid over the bounding box of ``packed``'s polygons.

    Parameters
    ----------
    packed : Packed
    cell : float, optional
        Cell side; default ``GRID_FACTOR * sqrt(area / polygons)``.
    """
    bb = packed.bbox
    if packed.count == 0:
        return Grid.empty()
    xmin, ymin = float(bb[:, 0].min()), float(bb[:, 1].min())
    xmax, ymax = float(bb[:, 2].max()), float(bb[:, 3].max())
    size = max(xmax - xmin, ymax - ymin, 1e-300)
    pad = 1e-7 * size
    x0, y0 = xmin - pad, ymin - pad
    w, hgt = xmax - xmin + 2 * pad, ymax - ymin + 2 * pad
    if cell is None:
        cell = GRID_FACTOR * np.sqrt(w * hgt / packed.count)
    cell = max(float(cell), w / GRID_MAX_CELLS, hgt / GRID_MAX_CELLS)
    nx = max(1, int(np.ceil(w / cell)))
    ny = max(1, int(np.ceil(hgt / cell)))
    start, items = _grid_cells(bb, x0, y0, cell, nx, ny, pad)
    return Grid(x0, y0, cell, nx, ny, start, items)


@njit(cache=True)
def _walk_count(px, py, qx, qy, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                stamp, sid, ts, stop_at_first):
    """Number of polygons segment PQ enters (or 1 at the first one when ``stop_at_first``),
    testing only the polygons of the grid cells it crosses, nearest to P first."""
    return _walk(px, py, qx, qy, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                 stamp, sid, ts, stop_at_first)[0]


@njit(cache=True)
def _walk(px, py, qx, qy, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
          stamp, sid, ts, stop_at_first):
    """:func:`_walk_count`, returning (count, index of the first polygon entered or -1)."""
    dx = qx - px
    dy = qy - py
    # clip PQ to the grid rectangle (Liang-Barsky); outside it there is no polygon
    X1 = gx0 + gnx * gh
    Y1 = gy0 + gny * gh
    t0 = 0.0
    t1 = 1.0
    for a in range(4):
        if a == 0:
            pp, qq = -dx, px - gx0
        elif a == 1:
            pp, qq = dx, X1 - px
        elif a == 2:
            pp, qq = -dy, py - gy0
        else:
            pp, qq = dy, Y1 - py
        if pp == 0.0:
            if qq < 0.0:
                return 0, -1
        else:
            r = qq / pp
            if pp < 0.0:
                if r > t0:
                    t0 = r
            elif r < t1:
                t1 = r
    if t0 > t1:
        return 0, -1
    fx0 = (px + t0 * dx - gx0) / gh
    fy0 = (py + t0 * dy - gy0) / gh
    fx1 = (px + t1 * dx - gx0) / gh
    fy1 = (py + t1 * dy - gy0) / gh
    ix = min(gnx - 1, max(0, int(np.floor(fx0))))
    iy = min(gny - 1, max(0, int(np.floor(fy0))))
    jx = min(gnx - 1, max(0, int(np.floor(fx1))))
    jy = min(gny - 1, max(0, int(np.floor(fy1))))
    ddx = fx1 - fx0
    ddy = fy1 - fy0
    sx = 1 if jx > ix else -1
    sy = 1 if jy > iy else -1
    if ddx > 0.0:
        tmx = (ix + 1 - fx0) / ddx
        tdx = 1.0 / ddx
    elif ddx < 0.0:
        tmx = (ix - fx0) / ddx
        tdx = -1.0 / ddx
    else:
        tmx = np.inf
        tdx = np.inf
    if ddy > 0.0:
        tmy = (iy + 1 - fy0) / ddy
        tdy = 1.0 / ddy
    elif ddy < 0.0:
        tmy = (iy - fy0) / ddy
        tdy = -1.0 / ddy
    else:
        tmy = np.inf
        tdy = np.inf
    steps = abs(jx - ix) + abs(jy - iy)
    c = 0
    first = -1
    for st in range(steps + 1):
        cell = iy * gnx + ix
        for a in range(gstart[cell], gstart[cell + 1]):
            k = gitems[a]
            if stamp[k] == sid:
                continue
            stamp[k] = sid
            if _bbox_overlap(px, py, qx, qy, bb, k, tol):
                if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                    c += 1
                    if first < 0:
                        first = k
                    if stop_at_first:
                        return c, first
        if st == steps:
            break
        if ix == jx:
            iy += sy
            tmy += tdy
        elif iy == jy:
            ix += sx
            tmx += tdx
        elif tmx < tmy:
            ix += sx
            tmx += tdx
        else:
            iy += sy
            tmy += tdy
    return c, first


@njit(cache=True)
def _maxv(off):
    maxv = 0
    for k in range(off.shape[0] - 1):
        maxv = max(maxv, off[k + 1] - off[k])
    return maxv


@njit(cache=True)
def _pairs_grid_chunk(c0, step, P, Q, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
                      gitems, stop_at_first, out):
    K = off.shape[0] - 1
    stamp = np.full(K, -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    for i in range(c0, P.shape[0], step):
        out[i] = _walk_count(P[i, 0], P[i, 1], Q[i, 0], Q[i, 1], V, off, bb, tol, gx0, gy0,
                             gh, gnx, gny, gstart, gitems, stamp, i, ts, stop_at_first)


@njit(cache=True)
def _pairs_grid_ser(P, Q, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                    stop_at_first):
    out = np.zeros(P.shape[0], dtype=np.int64)
    _pairs_grid_chunk(0, 1, P, Q, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                      stop_at_first, out)
    return out


@njit(cache=True, parallel=True)
def _pairs_grid_par(P, Q, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                    stop_at_first, nchunks):
    out = np.zeros(P.shape[0], dtype=np.int64)
    for c in prange(nchunks):
        _pairs_grid_chunk(c, nchunks, P, Q, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
                          gitems, stop_at_first, out)
    return out


@njit(cache=True)
def _ab_rows(c0, step, nodes, usable, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
             gitems, use_grid, A, B):
    """Rows c0, c0 + step, ... of A and B (upper triangle, mirrored)."""
    n = nodes.shape[0]
    K = off.shape[0] - 1
    stamp = np.full(K, -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    for i in range(c0, n, step):
        px, py = nodes[i, 0], nodes[i, 1]
        for j in range(i + 1, n):
            qx, qy = nodes[j, 0], nodes[j, 1]
            if use_grid:
                c = _walk_count(px, py, qx, qy, V, off, bb, tol, gx0, gy0, gh, gnx, gny,
                                gstart, gitems, stamp, i * n + j, ts, False)
            else:
                c = 0
                for k in range(K):
                    if _bbox_overlap(px, py, qx, qy, bb, k, tol):
                        if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                            c += 1
            B[i, j] = c
            B[j, i] = c
            if c == 0 and usable[i] and usable[j]:
                d = np.hypot(qx - px, qy - py)
                A[i, j] = d
                A[j, i] = d


@njit(cache=True)
def _ab_ser(nodes, usable, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
            use_grid):
    n = nodes.shape[0]
    A = np.full((n, n), -1.0)
    B = np.zeros((n, n), dtype=np.int64)
    _ab_rows(0, 1, nodes, usable, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
             use_grid, A, B)
    return A, B


@njit(cache=True, parallel=True)
def _ab_par(nodes, usable, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
            use_grid, nchunks):
    n = nodes.shape[0]
    A = np.full((n, n), -1.0)
    B = np.zeros((n, n), dtype=np.int64)
    for c in prange(nchunks):
        _ab_rows(c, nchunks, nodes, usable, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
                 gitems, use_grid, A, B)
    return A, B


@njit(cache=True)
def _inside_any_grid(P, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems):
    """For each point, True when it is strictly inside some polygon (grid lookup)."""
    m = P.shape[0]
    out = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        x, y = P[i, 0], P[i, 1]
        ix = int(np.floor((x - gx0) / gh))
        iy = int(np.floor((y - gy0) / gh))
        if ix < 0 or iy < 0 or ix >= gnx or iy >= gny:
            continue
        cell = iy * gnx + ix
        for a in range(gstart[cell], gstart[cell + 1]):
            k = gitems[a]
            if bb[k, 0] - tol <= x <= bb[k, 2] + tol and bb[k, 1] - tol <= y <= bb[k, 3] + tol:
                if _strictly_inside(x, y, V, off[k], off[k + 1], tol):
                    out[i] = True
                    break
    return out


def _nchunks() -> int:
    import numba

    return 8 * max(1, numba.get_num_threads())


def _use_grid(packed: Packed) -> bool:
    return packed.count >= GRID_MIN_POLYGONS


def visibility_matrices(nodes: np.ndarray, usable: np.ndarray, packed: Packed, tol: float,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The paper's A and B for ``nodes`` among the packed polygons.

    ``B[i, j]`` counts the polygons the segment enters; ``A[i, j]`` is its length when that
    count is 0 and both nodes are ``usable``, else -1 (and -1 on the diagonal).
    """
    nodes = np.ascontiguousarray(nodes, dtype=float)
    usable = np.ascontiguousarray(usable, dtype=np.bool_)
    n = len(nodes)
    use_grid = _use_grid(packed)
    g = packed.grid if use_grid else Grid.empty()
    args = (nodes, usable, packed.V, packed.off, packed.bbox, float(tol), *g.args(), use_grid)
    work = n * n // 2 * (min(packed.count, 40) if use_grid else max(packed.count, 1))
    if work >= PARALLEL_MIN_WORK:
        return _ab_par(*args, _nchunks())
    return _ab_ser(*args)


def points_inside_any(P, packed: Packed, tol: float) -> np.ndarray:
    """(m,) bool: point i is strictly inside at least one packed polygon."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    if packed.count == 0:
        return np.zeros(len(P), dtype=bool)
    if not _use_grid(packed):
        return _points_inside_matrix(P, packed.V, packed.off, packed.bbox, float(tol)).any(
            axis=1)
    return _inside_any_grid(P, packed.V, packed.off, packed.bbox, float(tol),
                            *packed.grid.args())


def _pairs(P, Q, packed: Packed, tol: float, stop_at_first: bool) -> np.ndarray:
    if not _use_grid(packed):
        brute = _count_pairs if len(P) * packed.count >= PARALLEL_MIN_WORK else _count_pairs_ser
        return brute(P, Q, packed.V, packed.off, packed.bbox, float(tol), stop_at_first)
    args = (P, Q, packed.V, packed.off, packed.bbox, float(tol), *packed.grid.args(),
            stop_at_first)
    if len(P) * min(packed.count, 40) >= PARALLEL_MIN_WORK:
        return _pairs_grid_par(*args, _nchunks())
    return _pairs_grid_ser(*args)


def count_matrix(nodes: np.ndarray, packed: Packed, tol: float) -> np.ndarray:
    """For every pair of ``nodes``, how many packed polygons the segment between them enters.

    The brute-force reference (every pair against every polygon); the visibility build uses
    the faster :func:`visibility_matrices`, which gives the same counts.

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
    return _pairs(P, Q, packed, tol, False)


def segments_free(P, Q, packed: Packed, tol: float) -> np.ndarray:
    """True for each segment ``P[i]``-``Q[i]`` that enters none of the packed polygons."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    Q = np.ascontiguousarray(np.atleast_2d(Q), dtype=float)
    if packed.count == 0 or len(P) == 0:
        return np.ones(len(P), dtype=bool)
    return _pairs(P, Q, packed, tol, True) == 0


def points_strictly_inside(P, packed: Packed, tol: float) -> np.ndarray:
    """(m, K) bool: point i strictly inside polygon k."""
    P = np.ascontiguousarray(np.atleast_2d(P), dtype=float)
    if packed.count == 0:
        return np.zeros((len(P), 0), dtype=bool)
    return _points_inside_matrix(P, packed.V, packed.off, packed.bbox, float(tol))


# --------------------------------------------------------------------------------------
# Kernels of the exact planner (:mod:`gwac.exact`). They live here, next to the segment
# kernels they call, because numba's disk cache is invalidated per source file: kernels in
# another file would keep stale copies of these after an edit here.


@njit(cache=True, inline="always")
def _tangent(ux, uy, dx, dy, L, nb, i, tol):
    """Segment from node i = (ux, uy) in direction (dx, dy), length L: False only when its
    two polygon neighbours lie strictly (beyond tol) on opposite sides of the line."""
    ca = dx * (nb[i, 1] - uy) - dy * (nb[i, 0] - ux)
    cb = dx * (nb[i, 3] - uy) - dy * (nb[i, 2] - ux)
    t = tol * L
    return not ((ca > t and cb < -t) or (ca < -t and cb > t))


@njit(cache=True, inline="always")
def _sift_up(heap, pos, key, i):
    x = heap[i]
    k = key[x]
    while i > 0:
        p = (i - 1) // 2
        y = heap[p]
        if key[y] <= k:
            break
        heap[i] = y
        pos[y] = i
        i = p
    heap[i] = x
    pos[x] = i


@njit(cache=True, inline="always")
def _pop(heap, pos, key, size):
    """Remove and return the heap's minimum (``size`` is the size before the pop)."""
    top = heap[0]
    pos[top] = -1
    size -= 1
    if size > 0:
        x = heap[size]
        k = key[x]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and key[heap[c + 1]] < key[heap[c]]:
                c += 1
            if key[heap[c]] >= k:
                break
            heap[i] = heap[c]
            pos[heap[i]] = i
            i = c
        heap[i] = x
        pos[x] = i
    return top


@njit(cache=True, inline="always")
def _cached_block(ux, uy, vx, vy, x, blk, V, off, bb, tol, ts):
    """True when segment uv enters one of the polygons that last blocked segments at x."""
    for j in range(blk.shape[1]):
        k = blk[x, j]
        if k < 0:
            return False
        if _bbox_overlap(ux, uy, vx, vy, bb, k, tol):
            if _enters(ux, uy, vx, vy, V, off[k], off[k + 1], tol, ts):
                return True
    return False


@njit(cache=True)
def _seg_hits(ux, uy, vx, vy, x, blk, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart,
              gitems, use_grid, stamp, sid, ts):
    """True when segment uv enters some polygon. The polygons that last blocked segments
    at node ``x`` (``blk[x]``) are tried first; a newly found blocker joins them."""
    nb = blk.shape[1]
    if _cached_block(ux, uy, vx, vy, x, blk, V, off, bb, tol, ts):
        return True
    if use_grid:
        k = _walk(ux, uy, vx, vy, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
                  stamp, sid, ts, True)[1]
    else:
        k = -1
        for i in range(off.shape[0] - 1):
            if _bbox_overlap(ux, uy, vx, vy, bb, i, tol):
                if _enters(ux, uy, vx, vy, V, off[i], off[i + 1], tol, ts):
                    k = i
                    break
    if k < 0:
        return False
    for j in range(nb - 1, 0, -1):
        blk[x, j] = blk[x, j - 1]
    blk[x, 0] = k
    return True


@njit(cache=True)
def _astar(X, Y, ISV, NB, s, g, V, off, bb, tol, gx0, gy0, gh, gnx, gny, gstart, gitems,
           use_grid, max_settle, ncache):
    """Lazy A* from s to g over the tangent segments between the m nodes (X, Y).

    When a node is settled, every unsettled node whose segment to it is tangent at both
    ends gets it as tentative parent if that shortens its tentative distance - untested.
    A segment is tested for collisions only when its far end is popped from the queue; if
    it is blocked, the node's other settled parents (only those settled since it last
    looked, cheaper than its best verified one) are tested cheapest first, the first free
    one is verified, and the node goes back into the queue. Each pair is thus tested at
    most once. With the consistent Euclidean heuristic the first time g is settled its
    distance is optimal. The search gives up after ``max_settle`` settled
    nodes. Returns (dist to g, pred, tests, exhausted): ``exhausted`` is True when the
    queue ran empty, i.e. every node reachable from s was settled and g is not among them.
    """
    m = X.shape[0]
    h = np.empty(m)
    for i in range(m):
        h[i] = np.hypot(X[i] - X[g], Y[i] - Y[g])
    tent = np.full(m, np.inf)
    key = np.full(m, np.inf)
    par = np.full(m, -1, dtype=np.int64)
    done = np.zeros(m, dtype=np.bool_)
    settled = np.empty(m, dtype=np.int64)
    nset = 0
    heap = np.empty(m, dtype=np.int64)
    pos = np.full(m, -1, dtype=np.int64)
    vbest = np.full(m, np.inf)  # cost through the best parent known to be free
    vpar = np.full(m, -1, dtype=np.int64)
    verified = np.zeros(m, dtype=np.bool_)  # par[x] is vpar[x]
    scan_upto = np.zeros(m, dtype=np.int64)  # settled[:scan_upto[x]] all looked at for x
    blk = np.full((m, ncache), -1, dtype=np.int64)  # recent blockers at each node
    K = off.shape[0] - 1
    stamp = np.full(max(K, 1), -1, dtype=np.int64)
    ts = np.empty(2 * _maxv(off) + 2)
    tests = 0
    tent[s] = 0.0
    key[s] = h[s]
    heap[0] = s
    pos[s] = 0
    size = 1
    while size > 0:
        x = _pop(heap, pos, key, size)
        size -= 1
        v = par[x]
        if v >= 0 and not verified[x]:
            tests += 1
            hit = _seg_hits(X[v], Y[v], X[x], Y[x], x, blk, V, off, bb, tol, gx0, gy0, gh,
                            gnx, gny, gstart, gitems, use_grid, stamp, tests, ts)
            if hit:
                # the best settled parent with a free segment: only the nodes settled since
                # x's last scan can beat its verified parent (if any); test them cheapest first
                lo = scan_upto[x]
                cost = np.empty(nset - lo)
                cand = np.empty(nset - lo, dtype=np.int64)
                nc = 0
                xx, xy = X[x], Y[x]
                for a in range(lo, nset):
                    u = settled[a]
                    if u == v:
                        continue
                    dx = xx - X[u]
                    dy = xy - Y[u]
                    L = np.sqrt(dx * dx + dy * dy)
                    c = tent[u] + max(L, 1e-300)
                    if c >= vbest[x]:
                        continue
                    if L > tol:
                        if ISV[u] and not _tangent(X[u], Y[u], dx, dy, L, NB, u, tol):
                            continue
                        if ISV[x] and not _tangent(xx, xy, -dx, -dy, L, NB, x, tol):
                            continue
                    cost[nc] = c
                    cand[nc] = u
                    nc += 1
                scan_upto[x] = nset
                order = np.argsort(cost[:nc])
                for a in range(nc):
                    u = cand[order[a]]
                    tests += 1
                    if not _seg_hits(X[u], Y[u], xx, xy, x, blk, V, off, bb, tol, gx0, gy0,
                                     gh, gnx, gny, gstart, gitems, use_grid, stamp, tests,
                                     ts):
                        vbest[x] = cost[order[a]]
                        vpar[x] = u
                        break
                tent[x] = vbest[x]
                par[x] = vpar[x]
                key[x] = vbest[x] + h[x]
                verified[x] = True
                if vpar[x] >= 0:
                    heap[size] = x
                    size += 1
                    _sift_up(heap, pos, key, size - 1)
                continue
        done[x] = True
        settled[nset] = x
        nset += 1
        if x == g or nset >= max_settle:
            break
        dv = tent[x]
        vx, vy = X[x], Y[x]
        for y in range(m):
            if done[y]:
                continue
            dx = X[y] - vx
            dy = Y[y] - vy
            L = np.sqrt(dx * dx + dy * dy)
            c = dv + max(L, 1e-300)
            if c >= tent[y]:
                continue
            if L > tol:
                if ISV[x] and not _tangent(vx, vy, dx, dy, L, NB, x, tol):
                    continue
                if ISV[y] and not _tangent(X[y], Y[y], -dx, -dy, L, NB, y, tol):
                    continue
            if _cached_block(vx, vy, X[y], Y[y], y, blk, V, off, bb, tol, ts):
                continue  # blocked by an obstacle that already blocked segments at y
            tent[y] = c
            par[y] = x
            verified[y] = False
            key[y] = c + h[y]
            if pos[y] < 0:
                heap[size] = y
                size += 1
                _sift_up(heap, pos, key, size - 1)
            else:
                _sift_up(heap, pos, key, pos[y])
    if not done[g]:
        return np.inf, par, tests, size == 0 and not (nset >= max_settle)
    return tent[g], par, tests, False


@njit(cache=True)
def _neighbours(V, off, tol):
    """Previous and next vertex of every vertex, and whether it is convex (not reflex
    beyond ``tol``), for either orientation of each polygon."""
    M = V.shape[0]
    nb = np.empty((M, 4))
    convex = np.ones(M, dtype=np.bool_)
    for k in range(off.shape[0] - 1):
        s, e = off[k], off[k + 1]
        area2 = 0.0
        for i in range(s, e):
            j = i + 1 if i + 1 < e else s
            area2 += V[i, 0] * V[j, 1] - V[j, 0] * V[i, 1]
        orient = 1.0 if area2 >= 0.0 else -1.0
        for i in range(s, e):
            p = i - 1 if i > s else e - 1
            q = i + 1 if i + 1 < e else s
            nb[i, 0], nb[i, 1] = V[p, 0], V[p, 1]
            nb[i, 2], nb[i, 3] = V[q, 0], V[q, 1]
            e1x, e1y = V[i, 0] - V[p, 0], V[i, 1] - V[p, 1]
            e2x, e2y = V[q, 0] - V[i, 0], V[q, 1] - V[i, 1]
            l1 = np.sqrt(e1x * e1x + e1y * e1y)
            if l1 > 0.0:
                convex[i] = orient * (e1x * e2y - e1y * e2x) / l1 >= -tol
    return nb, convex
