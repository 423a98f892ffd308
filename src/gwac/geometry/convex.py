"""Convex polygons: hull, half-planes, and the contact interval of a point moving past a
moving convex polygon (pure numpy)."""

from __future__ import annotations

import numpy as np

__all__ = ["convex_hull", "halfplanes", "offset_vertices", "contact_interval",
           "distance_to_convex"]


#: default tolerance of :func:`contact_interval` (metres / seconds): touching is not entering
CONTACT_TOL = 1e-9


def convex_hull(points) -> np.ndarray:
    """Counter-clockwise convex hull of a point set (monotone chain), shape (k, 2).

    Parameters
    ----------
    points : array_like, shape (m, 2)
        The points, in any order; duplicates are allowed.

    Returns
    -------
    numpy.ndarray, shape (k, 2)
        The hull's vertices, counter-clockwise, without collinear points or a repeated first
        vertex. With fewer than 3 distinct points, those points (sorted) are returned as they
        are; collinear points give the two ends of their segment.
    """
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        pts = pts.reshape(0, 2)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"convex_hull: points of shape (m, 2) expected, not {pts.shape}")
    # the distinct points sorted by x, then y, as np.unique(axis=0) gives them (three times
    # as fast; of points equal but for a zero's sign, the first is kept)
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]
    if len(pts) > 1:
        pts = pts[np.concatenate([[True], np.any(pts[1:] != pts[:-1], axis=1)])]
    if len(pts) < 3:
        return pts
    # Python floats: the same IEEE arithmetic as numpy's scalars, without their overhead
    P = pts.tolist()

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[list[float]] = []
    for p in P:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[list[float]] = []
    for p in reversed(P):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.asarray(lower[:-1] + upper[:-1], dtype=float)


def halfplanes(hull: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals and offsets (``n . x <= c`` inside) of a CCW convex polygon.

    Parameters
    ----------
    hull : numpy.ndarray, shape (k, 2)
        The polygon's vertices, counter-clockwise, without a repeated first vertex.

    Returns
    -------
    n : numpy.ndarray, shape (e, 2)
        Outward unit normal of each edge, edge i running from vertex i to vertex i+1;
        zero-length edges are left out (so ``e <= k``).
    c : numpy.ndarray, shape (e,)
        Each edge's offset ``n[i] . x`` for the points ``x`` of its line.
    """
    e = np.roll(hull, -1, axis=0) - hull
    ln = np.hypot(e[:, 0], e[:, 1])
    keep = ln > 0
    n = np.column_stack([e[:, 1], -e[:, 0]])[keep] / ln[keep, None]
    c = np.einsum("ij,ij->i", n, hull[keep])
    return np.ascontiguousarray(n), np.ascontiguousarray(c)


def offset_vertices(n: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Vertices of the convex polygon of half-planes ``n . x <= c`` given in CCW edge order
    (vertex i is where edge i-1 meets edge i).

    Parameters
    ----------
    n : numpy.ndarray, shape (e, 2)
        The edges' outward normals, in counter-clockwise order (as from :func:`halfplanes`).
    c : numpy.ndarray, shape (e,)
        The edges' offsets, e.g. those of :func:`halfplanes` plus a margin to grow the polygon.

    Returns
    -------
    numpy.ndarray, shape (e, 2)
        The intersections of the lines of consecutive edges (vertex 0 is where the last edge
        meets the first). Parallel consecutive edges give non-finite coordinates.
    """
    n0 = np.roll(n, 1, axis=0)
    c0 = np.roll(c, 1)
    det = n0[:, 0] * n[:, 1] - n0[:, 1] * n[:, 0]
    x = (c0 * n[:, 1] - n0[:, 1] * c) / det
    y = (n0[:, 0] * c - c0 * n[:, 0]) / det
    return np.column_stack([x, y])


def contact_interval(p0, p1, t0: float, t1: float, q0, v, hull, tol: float = CONTACT_TOL):
    """Times when a robot moving p0 -> p1 during [t0, t1] is strictly inside a moving polygon.

    The obstacle's reference point is ``q0`` at ``t0`` and moves at constant velocity ``v``;
    ``hull`` is its (convex, counter-clockwise) enlarged shape around the reference point. In the
    obstacle's frame the robot moves on a straight segment: the contact times are that segment
    clipped to the polygon (Cyrus-Beck).

    Parameters
    ----------
    p0, p1 : array_like, shape (2,)
        The robot's positions at ``t0`` and ``t1``; it moves between them at constant velocity.
    t0, t1 : float
        Start and end of the robot's move, in seconds.
    q0 : array_like, shape (2,)
        The obstacle's reference point at ``t0``.
    v : array_like, shape (2,)
        The obstacle's velocity (m/s), constant over ``[t0, t1]``.
    hull : array_like, shape (k, 2)
        The obstacle's enlarged convex shape, counter-clockwise, relative to its reference
        point.
    tol : float, optional
        Margin in metres by which the polygon is shrunk on every side, so that touching (or
        grazing) it is not entering. Default :data:`CONTACT_TOL`.

    Returns
    -------
    tuple of float or None
        ``(ta, tb)`` with ``t0 <= ta < tb <= t1``, or None when the robot never enters.

    Examples
    --------
    >>> sq = [[-1, -1], [1, -1], [1, 1], [-1, 1]]
    >>> ta, tb = contact_interval([-10, 0], [10, 0], 0.0, 20.0, [0, -10], [0, 1], sq)
    >>> round(float(ta), 6), round(float(tb), 6)  # strictly inside: shrunk by ``tol``
    (9.0, 11.0)
    """
    hull = np.asarray(hull, dtype=float)
    n, c = halfplanes(hull)
    r0 = np.asarray(p0, float) - np.asarray(q0, float)
    dr = (np.asarray(p1, float) - np.asarray(p0, float)) - np.asarray(v, float) * (t1 - t0)
    lo, hi = 0.0, 1.0
    for k in range(len(c)):
        num = c[k] - tol - n[k] @ r0
        den = n[k] @ dr
        if den == 0.0:
            if num < 0:
                return None
            continue
        lam = num / den
        if den > 0:
            hi = min(hi, lam)
        else:
            lo = max(lo, lam)
        if lo >= hi:
            return None
    return (t0 + lo * (t1 - t0), t0 + hi * (t1 - t0))


def distance_to_convex(P, poly) -> np.ndarray:
    """Distance from each point to a convex polygon (0 inside and on it).

    Parameters
    ----------
    P : array_like, shape (m, 2)
        The points.
    poly : array_like, shape (k, 2)
        The polygon's vertices, in order (either orientation), convex; with one or two
        vertices, a point or a segment.

    Returns
    -------
    numpy.ndarray, shape (m,)

    Examples
    --------
    >>> square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    >>> distance_to_convex([[0.5, 0.5], [2.0, 0.5], [4.0, 5.0]], square).tolist()
    [0.0, 1.0, 5.0]
    >>> distance_to_convex([[5.0, 0.0], [0.0, 2.0]], [[-1, 0], [1, 0]]).tolist()  # a segment
    [4.0, 2.0]
    """
    P = np.asarray(P, dtype=float).reshape(-1, 2)
    A = np.asarray(poly, dtype=float)
    B = np.roll(A, -1, axis=0)
    d = B - A                                                  # (e, 2)
    rel = P[:, None, :] - A[None, :, :]                        # (m, e, 2)
    L2 = np.einsum("ek,ek->e", d, d)
    s = np.clip(np.einsum("mek,ek->me", rel, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    near = rel - s[..., None] * d[None, :, :]
    dist = np.sqrt(np.einsum("mek,mek->me", near, near)).min(axis=1)
    cross = d[None, :, 0] * rel[..., 1] - d[None, :, 1] * rel[..., 0]
    inside = ((cross >= 0).all(axis=1) | (cross <= 0).all(axis=1)) & (len(A) >= 3)
    return np.where(inside, 0.0, dist)
