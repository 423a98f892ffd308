"""Blocked grid cells as simple polygons (scenario format v1 has no holes).

The obstacles cover the union of the blocked cells, slightly over (conservatively):

1. **Rectangles.** Runs of blocked cells in each row, merged with identical runs in the rows
   below, become rectangles.
2. **Fillers.** Two blocked cells that touch only at a corner (a diagonal pinch) get a
   filler square of side :data:`FILLER` cell centred on that corner, so that the union is one
   piece there and no path passes the zero-width pinch, even with margin 0.
3. **Union** (``shapely.union_all``) of each 8-connected component, in cell units.
4. **Cuts.** A polygon with holes (a room enclosed by walls) is cut by vertical lines at
   cell centres (``x = c + 0.5``, which never meet a vertex), chosen so that every hole is
   crossed by one (the fewest lines: greedy interval stabbing), into strips without holes.
5. **Tiles.** A piece wider or taller than :data:`TILE` cells is cut along the lines
   ``x = i T + 0.5`` and ``y = j T + 0.5`` (``T`` = :data:`TILE`, the same lines for every
   piece, at cell centres again; halving at the line nearest the middle of the longer side)
   until no piece is larger than ``T`` in x or y. The planner indexes polygons by bounding
   box: uncut, the walls of a maze, one polygon as large as the map, would be walked edge by
   edge in every segment test. A simple polygon cut by a half-plane has no holes.
6. **Simplification** (only with ``simplify`` > 0): each piece's boundary is simplified
   *outward* by :func:`outward_simplify`: runs of vertices (the steps of a staircase, a
   notch) are replaced by one chord only when all of them lie on the piece's side of it,
   within ``simplify`` of it and between its ends. The simplified piece contains the exact
   one, lies within ``simplify`` of it (Hausdorff distance) and is simple.
7. **Overlap.** Every piece is grown by :data:`GROW` cell (mitred corners; ``2 GROW`` for
   simplified pieces, so that each contains the grown exact piece too), so that pieces
   that meet along a cut overlap by at least ``2 GROW``: the planner treats touching as
   free, so a wall of merely touching pieces would leak.

Examples
--------
>>> import numpy as np
>>> ring = np.ones((3, 3), dtype=bool)
>>> ring[1, 1] = False                     # a room of one free cell
>>> polys = polygonize(ring, 1.0, (0.0, 0.0))
>>> len(polys), all(len(p) >= 4 for p in polys)
(2, True)
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = ["polygonize", "cell_rectangles", "outward_simplify", "FILLER", "GROW", "TILE"]

#: Side (in cells) of the filler square centred on the shared corner of a diagonal pinch
FILLER = 2e-3
#: How far (in cells) every piece is grown, so that pieces overlap by twice this
GROW = 1e-3
#: Side (in cells) of the tiles that pieces larger than this are cut into
TILE = 32
#: The most vertices one chord of :func:`outward_simplify` replaces
CHORD_SPAN = 96


def cell_rectangles(blocked: np.ndarray) -> np.ndarray:
    """Blocked cells merged into disjoint rectangles, in cell units (y up).

    Parameters
    ----------
    blocked : numpy.ndarray of bool, shape (H, W)
        Row 0 is the top row.

    Returns
    -------
    numpy.ndarray, shape (n, 4)
        ``x0, y0, x1, y1`` per rectangle: columns ``x0 .. x1 - 1`` and the rows whose
        ``H - 1 - r`` lie in ``y0 .. y1 - 1``; together they cover the blocked cells once.

    Examples
    --------
    >>> cell_rectangles(np.array([[1, 1, 0], [1, 1, 0], [1, 1, 1]], dtype=bool)).tolist()
    [[0, 1, 2, 3], [0, 0, 3, 1]]
    """
    b = np.asarray(blocked, dtype=bool)
    h, w = b.shape
    pad = np.zeros((h, w + 2), dtype=np.int8)
    pad[:, 1:-1] = b
    d = np.diff(pad, axis=1)
    rs, cs = np.nonzero(d == 1)   # run starts, row-major order
    _, ce = np.nonzero(d == -1)   # run ends (exclusive), same order
    if rs.size == 0:
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rs, ce, cs))
    rs, cs, ce = rs[order], cs[order], ce[order]
    new = np.ones(len(rs), dtype=bool)
    new[1:] = (cs[1:] != cs[:-1]) | (ce[1:] != ce[:-1]) | (rs[1:] != rs[:-1] + 1)
    first = np.flatnonzero(new)
    r_top = rs[first]
    r_bottom = np.maximum.reduceat(rs, first)
    out = np.column_stack([cs[first], h - 1 - r_bottom, ce[first], h - r_top])
    return out.astype(np.int64)


def _fillers(b: np.ndarray) -> np.ndarray:
    """Shared corners (x, y in cell units) of blocked cells touching only diagonally."""
    h = b.shape[0]
    a, bb, c, d = b[:-1, :-1], b[:-1, 1:], b[1:, :-1], b[1:, 1:]  # top-left, top-right, ...
    pinch = (a & d & ~bb & ~c) | (bb & c & ~a & ~d)
    r, col = np.nonzero(pinch)
    return np.column_stack([col + 1.0, h - 1.0 - r])


def _cut_lines(holes_x: np.ndarray) -> np.ndarray:
    """The fewest cell-centre lines ``x = c + 0.5`` crossing every hole (interval stabbing).

    ``holes_x`` holds each hole's ``(xmin, xmax)`` in cell units; a line at ``c + 0.5``
    crosses the hole when ``round(xmin) <= c <= round(xmax) - 1``.
    """
    lo = np.rint(holes_x[:, 0]).astype(np.int64)
    hi = np.rint(holes_x[:, 1]).astype(np.int64) - 1
    order = np.argsort(hi, kind="stable")
    cuts = []
    last = None
    for k in order:
        if last is None or lo[k] > last:
            last = hi[k]
            cuts.append(last)
    return np.asarray(cuts, dtype=float) + 0.5


def _simple_pieces(poly) -> list:
    """``poly`` (a shapely Polygon) cut into polygons without holes."""
    if not poly.interiors:
        return [poly]
    holes = np.array([r.bounds[::2] for r in poly.interiors])  # (minx, maxx)
    cuts = _cut_lines(holes)
    x0, y0, x1, y1 = poly.bounds
    edges = np.concatenate([[x0 - 1.0], cuts, [x1 + 1.0]])
    strips = shapely.box(edges[:-1], y0 - 1.0, edges[1:], y1 + 1.0)
    out = []
    for part in shapely.get_parts(shapely.intersection(poly, strips)):
        if isinstance(part, shapely.Polygon) and not part.is_empty:
            out.extend(_simple_pieces(part) if part.interiors else [part])
        else:  # a collection: keep its polygons
            for sub in shapely.get_parts(part):
                if isinstance(sub, shapely.Polygon) and sub.area > 0:
                    out.extend(_simple_pieces(sub))
    return out


def _polygons(geoms) -> list:
    """The polygons of positive area among ``geoms`` and their parts (cut into simple ones)."""
    out = []
    for part in shapely.get_parts(geoms):
        if isinstance(part, shapely.Polygon):
            if part.area > 0:
                out.extend(_simple_pieces(part))
        elif not isinstance(part, (shapely.Point, shapely.LineString, shapely.LinearRing)):
            out.extend(_polygons(part))  # a collection
    return out


def _tiled(poly, tile: int) -> list:
    """``poly`` (a Polygon without holes) cut along the lines ``x = i tile + 0.5`` and
    ``y = j tile + 0.5`` until no piece is larger than ``tile`` cells in x or y (halving:
    each cut at the tile line nearest the middle of the longer side)."""
    x0, y0, x1, y1 = poly.bounds
    if x1 - x0 <= tile and y1 - y0 <= tile:
        return [poly]
    if x1 - x0 >= y1 - y0:
        c = np.floor(((x0 + x1) / 2 - 0.5) / tile + 0.5) * tile + 0.5
        halves = shapely.box([x0 - 1.0, c], y0 - 1.0, [c, x1 + 1.0], y1 + 1.0)
    else:
        c = np.floor(((y0 + y1) / 2 - 0.5) / tile + 0.5) * tile + 0.5
        halves = shapely.box(x0 - 1.0, [y0 - 1.0, c], x1 + 1.0, [c, y1 + 1.0])
    out = []
    for part in _polygons(shapely.intersection(poly, halves)):
        out.extend(_tiled(part, tile))
    return out


def _orient(px, py, qx, qy, ax, ay):
    """``cross(q - p, a - p)``: > 0 when ``a`` is left of ``p -> q`` (numpy broadcasting)."""
    return (qx - px) * (ay - py) - (qy - py) * (ax - px)


def _crossing(p, q, a, b) -> np.ndarray:
    """For each segment ``a[i] b[i]``: True when it meets the closed segment ``p q``."""
    o1 = _orient(p[0], p[1], q[0], q[1], a[:, 0], a[:, 1])
    o2 = _orient(p[0], p[1], q[0], q[1], b[:, 0], b[:, 1])
    o3 = _orient(a[:, 0], a[:, 1], b[:, 0], b[:, 1], p[0], p[1])
    o4 = _orient(a[:, 0], a[:, 1], b[:, 0], b[:, 1], q[0], q[1])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    box = ((np.minimum(p, q) <= hi) & (np.maximum(p, q) >= lo)).all(axis=1)
    return (o1 * o2 <= 0) & (o3 * o4 <= 0) & box


def _folds_back(p, q, r) -> bool:
    """True when the segment from ``p`` to ``r`` runs along ``p -> q`` (collinear, same way):
    a segment sharing only the end ``p`` with the chord ``p q`` must not do that."""
    return (_orient(p[0], p[1], q[0], q[1], r[0], r[1]) == 0
            and (q[0] - p[0]) * (r[0] - p[0]) + (q[1] - p[1]) * (r[1] - p[1]) > 0)


def _chord_free(W, n, cur, j, chords) -> bool:
    """The chord ``W[cur] W[j]`` meets the ring's other edges and the chords taken so far
    only at its own two ends (and there without running along them)."""
    p, q = W[cur], W[j]
    e = np.arange(n)
    inside = (e >= cur) & (e < j)                 # the chain's own edges
    before, after = (cur - 1) % n, j % n          # the edges sharing p and q
    other = ~inside
    other[before] = other[after] = False
    if other.any() and _crossing(p, q, W[e[other]], W[e[other] + 1]).any():
        return False
    if _folds_back(p, q, W[before]) or _folds_back(q, p, W[after + 1]):
        return False
    if chords:  # every step so far: chords[-1] ends at p, chords[0] starts at W[0]
        ca = np.array([c[0] for c in chords])
        cb = np.array([c[1] for c in chords])
        far = np.ones(len(chords), dtype=bool)
        far[-1] = False
        if j == n:
            far[0] = False
        if far.any() and _crossing(p, q, ca[far], cb[far]).any():
            return False
        if _folds_back(p, q, ca[-1]) or (j == n and _folds_back(q, p, cb[0])):
            return False
    return True


def outward_simplify(ring, tol: float, span: int | None = None) -> np.ndarray:
    """A simple ring with fewer vertices that contains ``ring`` and lies within ``tol`` of it.

    Greedy, from the lowest of the leftmost vertices (always kept): from the last kept vertex
    ``p``, the chord to the farthest vertex ``q`` (at most ``span`` vertices on) is taken when

    1. every vertex between them lies in the rectangle on the polygon's side of the chord:
       at a distance 0 to ``tol`` from its line, and projecting between ``p`` and ``q``;
    2. the chord meets no other edge of the ring and no chord taken so far (but at its ends).

    By (2) the region between the chord and the vertices it replaces lies outside the
    polygon, so the result contains it and is simple; by (1) that region lies within ``tol``
    of the replaced vertices (every point of it is within ``tol`` of the replaced boundary
    along the chord's normal), so the Hausdorff distance is at most ``tol``. Vertices only
    disappear: the kept ones do not move.

    Parameters
    ----------
    ring : array_like, shape (n, 2)
        A simple polygon, counter-clockwise, without a closing vertex.
    tol : float
        The largest distance (in the ring's units) the boundary may move outward, >= 0.
    span : int, optional
        The most vertices one chord may replace (default :data:`CHORD_SPAN`).

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        The kept vertices, counter-clockwise, ``m <= n``.

    Examples
    --------
    A staircase of unit steps: its outer corners are on one line, the inner ones 0.71 from it.

    >>> stairs = [[0, 0], [4, 0], [4, 1], [3, 1], [3, 2], [2, 2], [2, 3], [1, 3], [1, 4],
    ...           [0, 4]]
    >>> outward_simplify(stairs, 0.8).tolist()
    [[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [1.0, 4.0], [0.0, 4.0]]
    >>> len(outward_simplify(stairs, 0.5))  # the inner corners are farther than 0.5
    10
    """
    V = np.asarray(ring, dtype=float)
    n = len(V)
    if n <= 3 or tol <= 0:
        return V
    span = CHORD_SPAN if span is None else int(span)
    a = int(np.lexsort((V[:, 1], V[:, 0]))[0])
    V = np.roll(V, -a, axis=0)
    W = np.vstack([V, V[:1]])  # W[n] is W[0]
    keep = [0]
    chords: list[tuple[np.ndarray, np.ndarray]] = []
    cur = 0
    while cur < n:
        best = cur + 1
        top = min(cur + span, n if cur > 0 else n - 1)
        if top >= cur + 2:
            js = np.arange(cur + 2, top + 1)
            ks = np.arange(cur + 1, top)
            d = W[js] - W[cur]
            r = W[ks] - W[cur]
            cr = d[:, :1] * r[None, :, 1] - d[:, 1:] * r[None, :, 0]
            dt = d[:, :1] * r[None, :, 0] + d[:, 1:] * r[None, :, 1]
            L2 = (d * d).sum(axis=1)[:, None]
            good = (cr >= 0) & (cr * cr <= tol * tol * L2) & (dt >= 0) & (dt <= L2)
            good |= ks[None, :] >= js[:, None]     # only the vertices between count
            valid = good.all(axis=1) & (L2[:, 0] > 0)
            for j in js[valid][::-1]:
                if _chord_free(W, n, cur, int(j), chords):
                    best = int(j)
                    break
        chords.append((W[cur], W[best]))  # a chord or a kept edge: both bound later chords
        cur = best
        if cur < n:
            keep.append(cur)
    return V[keep]


def _simplified(pieces: np.ndarray, tol: float) -> np.ndarray:
    """Each piece (a Polygon without holes) simplified outward by ``tol`` (cell units); a piece
    whose result fails the checks (valid, covering the piece) is kept as it was."""
    pieces = shapely.orient_polygons(pieces, exterior_cw=False)
    out = []
    for poly in pieces:
        ring = shapely.get_coordinates(poly.exterior)[:-1]
        kept = outward_simplify(ring, tol)
        out.append(poly if len(kept) == len(ring) else shapely.Polygon(kept))
    out = np.asarray(out, dtype=object)
    ok = shapely.is_valid(out) & shapely.covers(out, pieces)
    return np.where(ok, out, pieces)


def polygonize(blocked, resolution: float, origin,
               simplify: float = 0.0) -> list[np.ndarray]:
    """The blocked cells of a grid as simple, slightly overlapping polygons.

    Parameters
    ----------
    blocked : array_like of bool, shape (H, W)
        Row 0 is the top row of the map.
    resolution : float
        Cell side (m).
    origin : (float, float)
        World position (m) of the grid's bottom-left corner.
    simplify : float, optional
        Outward simplification tolerance (m), >= 0 (default 0: none). Each piece is replaced
        by one with fewer vertices that contains it and lies within ``simplify`` of it
        (:func:`outward_simplify`); pieces that met still overlap.

    Returns
    -------
    list of numpy.ndarray, shape (k, 2)
        Counter-clockwise vertices in metres, without a closing vertex. Their union contains
        every blocked cell and lies within ``3e-3 * resolution`` of them (fillers, growth;
        plus ``simplify`` and ``1e-3 * resolution`` more when simplified); pieces that meet
        overlap by a positive width (see the module's description).

    Examples
    --------
    >>> (poly,) = polygonize([[True, False], [True, True]], 2.0, (10, 0))  # an L of 3 cells
    >>> len(poly), poly.min(axis=0).round(3).tolist(), poly.max(axis=0).round(3).tolist()
    (6, [9.998, -0.002], [14.002, 4.002])

    The cells cover ``[10, 14] x [0, 4]`` but the top right one; the polygon is grown by
    :data:`GROW` = 1e-3 cell (2 mm here).
    """
    b = np.asarray(blocked, dtype=bool)
    rects = cell_rectangles(b).astype(float)
    if rects.size == 0:
        return []
    corners = _fillers(b)
    boxes = shapely.box(rects[:, 0], rects[:, 1], rects[:, 2], rects[:, 3])
    f = FILLER / 2
    boxes = np.concatenate([boxes, shapely.box(corners[:, 0] - f, corners[:, 1] - f,
                                               corners[:, 0] + f, corners[:, 1] + f)])
    # one union per 8-connected component (much faster than one union of everything)
    from scipy import ndimage

    h = b.shape[0]
    label, _ = ndimage.label(b, structure=np.ones((3, 3), dtype=bool))
    ri = rects.astype(np.int64)
    cx, cy = corners[:, 0].astype(np.int64), corners[:, 1].astype(np.int64)
    comp = np.concatenate([label[h - 1 - ri[:, 1], ri[:, 0]],
                           np.maximum(label[h - 1 - cy, cx - 1], label[h - 1 - cy, cx])])
    order = np.argsort(comp, kind="stable")
    sc = comp[order]
    starts = np.flatnonzero(np.concatenate([[True], sc[1:] != sc[:-1]]))
    ends = np.concatenate([starts[1:], [len(sc)]])
    unions = [boxes[order[s0]] if e0 - s0 == 1 else shapely.union_all(boxes[order[s0:e0]])
              for s0, e0 in zip(starts, ends, strict=True)]
    union = shapely.GeometryCollection(unions)
    pieces = []
    for poly in shapely.get_parts(union):
        for piece in _simple_pieces(poly):
            pieces.extend(_tiled(piece, TILE))
    pieces = shapely.simplify(np.asarray(pieces, dtype=object), 0.0)  # collinear vertices
    tol = float(simplify) / float(resolution)
    if tol > 0:
        pieces = _simplified(pieces, tol)
    grown = shapely.buffer(pieces, GROW * (2 if tol > 0 else 1), join_style="mitre",
                           mitre_limit=2.0)
    grown = shapely.orient_polygons(grown, exterior_cw=False)
    rings = shapely.get_exterior_ring(grown)
    coords, owner = shapely.get_coordinates(rings, return_index=True)
    counts = np.bincount(owner, minlength=len(rings))
    ends = np.cumsum(counts)
    keep = np.ones(len(coords), dtype=bool)
    keep[ends - 1] = False  # the closing vertex
    coords = coords[keep] * float(resolution) + np.asarray(origin, dtype=float)
    return np.split(coords, (ends - np.arange(1, len(ends) + 1))[:-1])
