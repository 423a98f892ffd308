"""Compiled kernels over the (s, t) plane of a route (numba): forbidden polygons of route
segments against predicted obstacle motion, first hits of a schedule, accelerated speeds and
start-time windows."""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

#: tolerance of the (s, t) predicates (metres / seconds): touching is not entering.
ST_TOL = 1e-9


#: a route segment's forbidden region is computed on the segment extended by this (m) at both
#: ends, so that standing at a route vertex is tested strictly
SEG_EXT = 1e-6


#: the time horizon beyond which a forbidden region is treated as lasting forever (s)
FOREVER = 1e6


@njit(cache=True)
def _clip(P, n, a, b, g, out):
    """Sutherland-Hodgman: keep the part of polygon P[:n] where a*x + b*y <= g."""
    m = 0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        xi, yi = P[i, 0], P[i, 1]
        xj, yj = P[j, 0], P[j, 1]
        di = a * xi + b * yi - g
        dj = a * xj + b * yj - g
        if di <= 0.0:
            out[m, 0] = xi
            out[m, 1] = yi
            m += 1
        if (di < 0.0 and dj > 0.0) or (di > 0.0 and dj < 0.0):
            f = di / (di - dj)
            out[m, 0] = xi + f * (xj - xi)
            out[m, 1] = yi + f * (yj - yi)
            m += 1
    return m


@njit(cache=True)
def _seg_point_dist(px, py, ax, ay, bx, by):
    """Distance from point p to segment ab."""
    ex = bx - ax
    ey = by - ay
    l2 = ex * ex + ey * ey
    lam = 0.0
    if l2 > 0.0:
        lam = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / l2))
    dx = px - ax - lam * ex
    dy = py - ay - lam * ey
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def _apart(p0x, p0y, p1x, p1y, q0x, q0y, q1x, q1y, gap, eps_o, eps_d):
    """True when segments p0p1 and q0q1 are surely more than ``gap`` apart: they cannot cross
    (orientations beyond ``eps_o``) and every end is farther than ``gap + eps_d`` from the
    other segment."""
    ux = p1x - p0x
    uy = p1y - p0y
    wx = q1x - q0x
    wy = q1y - q0y
    o1 = ux * (q0y - p0y) - uy * (q0x - p0x)
    o2 = ux * (q1y - p0y) - uy * (q1x - p0x)
    o3 = wx * (p0y - q0y) - wy * (p0x - q0x)
    o4 = wx * (p1y - q0y) - wy * (p1x - q0x)
    if min(o1, o2) <= eps_o and max(o1, o2) >= -eps_o and min(o3, o4) <= eps_o and \
            max(o3, o4) >= -eps_o:
        return False  # they may cross
    g = gap + eps_d
    if _seg_point_dist(p0x, p0y, q0x, q0y, q1x, q1y) <= g:
        return False
    if _seg_point_dist(p1x, p1y, q0x, q0y, q1x, q1y) <= g:
        return False
    if _seg_point_dist(q0x, q0y, p0x, p0y, p1x, p1y) <= g:
        return False
    if _seg_point_dist(q1x, q1y, p0x, p0y, p1x, p1y) <= g:
        return False
    return True


@njit(cache=True)
def _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, reach, t_lo, t_hi, maxv, ext):
    """Forbidden (s, t) polygons of every route segment x obstacle, the non-empty ones only.

    Segment i starts at A[i] with unit direction U[i], arc offset S[i], length L[i]; obstacle k
    is at Q[k] at time TS[k] with velocity V[k]; its hull half-planes are HN/HC[HOFF[k]:...].
    Returns ``(polys, cnt, bb, obs, segs)``: the polygons (segment-major, then obstacle
    order) with at least 3 vertices, their vertex counts, bounding boxes (s_min, t_min, s_max,
    t_max), obstacle positions and segments. ``reach[k]`` bounds the distance from obstacle
    k's reference point to its hull (``inf``: unknown); a pair whose segment stays farther
    than that from the obstacle's reference path over [t_lo, t_hi] has an empty region and
    is not clipped.
    """
    nseg = A.shape[0]
    nobs = Q.shape[0]
    # the pairs that may have a region (the others are surely empty)
    pair_i = np.empty(nseg * nobs, dtype=np.int64)
    pair_k = np.empty(nseg * nobs, dtype=np.int64)
    npair = 0
    for i in range(nseg):
        p0x = A[i, 0] - ext * U[i, 0]
        p0y = A[i, 1] - ext * U[i, 1]
        p1x = A[i, 0] + (L[i] + ext) * U[i, 0]
        p1y = A[i, 1] + (L[i] + ext) * U[i, 1]
        pxlo = min(p0x, p1x)
        pxhi = max(p0x, p1x)
        pylo = min(p0y, p1y)
        pyhi = max(p0y, p1y)
        for k in range(nobs):
            if reach[k] < np.inf:
                q0x = Q[k, 0] + V[k, 0] * (t_lo - TS[k])
                q0y = Q[k, 1] + V[k, 1] * (t_lo - TS[k])
                q1x = Q[k, 0] + V[k, 0] * (t_hi - TS[k])
                q1y = Q[k, 1] + V[k, 1] * (t_hi - TS[k])
                g = 2.0 * reach[k] + 1e-6 * (1.0 + abs(q0x) + abs(q0y) + abs(q1x) + abs(q1y)
                                             + abs(pxlo) + abs(pxhi) + abs(pylo) + abs(pyhi))
                if min(q0x, q1x) > pxhi + g or max(q0x, q1x) < pxlo - g or \
                        min(q0y, q1y) > pyhi + g or max(q0y, q1y) < pylo - g:
                    continue  # boxes apart
                scale = 1.0 + abs(p0x) + abs(p0y) + abs(p1x) + abs(p1y) + abs(q0x) \
                    + abs(q0y) + abs(q1x) + abs(q1y) + reach[k]
                if scale < np.inf and _apart(p0x, p0y, p1x, p1y, q0x, q0y, q1x, q1y,
                                             reach[k], 1e-9 * scale * scale, 1e-9 * scale):
                    continue
            pair_i[npair] = i
            pair_k[npair] = k
            npair += 1
    polys = np.empty((npair, maxv, 2))
    cnt = np.empty(npair, dtype=np.int64)
    bb = np.empty((npair, 4))
    obs = np.empty(npair, dtype=np.int64)
    segs = np.empty(npair, dtype=np.int64)
    b1 = np.empty((maxv, 2))
    b2 = np.empty((maxv, 2))
    out = 0
    for p in range(npair):
        i = pair_i[p]
        k = pair_k[p]
        # the segment, extended by EXT at both ends so that a robot standing at a route
        # vertex (or at the route's start) is strictly inside, not on a clipping edge
        b1[0, 0] = S[i] - ext
        b1[0, 1] = t_lo
        b1[1, 0] = S[i] + L[i] + ext
        b1[1, 1] = t_lo
        b1[2, 0] = S[i] + L[i] + ext
        b1[2, 1] = t_hi
        b1[3, 0] = S[i] - ext
        b1[3, 1] = t_hi
        n = 4
        src = b1
        dst = b2
        for e in range(HOFF[k], HOFF[k + 1]):
            nx = HN[e, 0]
            ny = HN[e, 1]
            a = nx * U[i, 0] + ny * U[i, 1]
            b = -(nx * V[k, 0] + ny * V[k, 1])
            g = HC[e] - (nx * (A[i, 0] - Q[k, 0]) + ny * (A[i, 1] - Q[k, 1])) + a * S[i] \
                + b * TS[k]
            n = _clip(src, n, a, b, g, dst)
            tmp = src
            src = dst
            dst = tmp
            if n == 0:
                break
        # store, dropping near-duplicate vertices
        m = 0
        for v in range(n):
            x, y = src[v, 0], src[v, 1]
            if m > 0 and abs(x - polys[out, m - 1, 0]) < 1e-12 and \
                    abs(y - polys[out, m - 1, 1]) < 1e-12:
                continue
            polys[out, m, 0] = x
            polys[out, m, 1] = y
            m += 1
        if m > 1 and abs(polys[out, 0, 0] - polys[out, m - 1, 0]) < 1e-12 and \
                abs(polys[out, 0, 1] - polys[out, m - 1, 1]) < 1e-12:
            m -= 1
        if m >= 3:
            for v in range(m, maxv):  # the unused rows, as zeros
                polys[out, v, 0] = 0.0
                polys[out, v, 1] = 0.0
            cnt[out] = m
            obs[out] = k
            segs[out] = i
            bb[out, 0] = polys[out, 0, 0]
            bb[out, 1] = polys[out, 0, 1]
            bb[out, 2] = polys[out, 0, 0]
            bb[out, 3] = polys[out, 0, 1]
            for v in range(1, m):
                bb[out, 0] = min(bb[out, 0], polys[out, v, 0])
                bb[out, 1] = min(bb[out, 1], polys[out, v, 1])
                bb[out, 2] = max(bb[out, 2], polys[out, v, 0])
                bb[out, 3] = max(bb[out, 3], polys[out, v, 1])
            out += 1
    return polys[:out], cnt[:out], bb[:out], obs[:out], segs[:out]


@njit(cache=True)
def _seg_poly(s0, t0, s1, t1, poly, n, tol):
    """Cyrus-Beck: parameters (lo, hi) of the part of a segment strictly inside a CCW polygon
    (shrunk by ``tol``); lo >= hi when the segment does not enter it."""
    lo = 0.0
    hi = 1.0
    ds = s1 - s0
    dt = t1 - t0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ex = poly[j, 0] - poly[i, 0]
        ey = poly[j, 1] - poly[i, 1]
        el = math.sqrt(ex * ex + ey * ey)
        if el <= 1e-12:
            continue
        nx = ey / el
        ny = -ex / el
        c = nx * poly[i, 0] + ny * poly[i, 1] - tol
        num = c - (nx * s0 + ny * t0)
        den = nx * ds + ny * dt
        if den == 0.0:
            if num < 0.0:
                return 1.0, 0.0
            continue
        lam = num / den
        if den > 0.0:
            if lam < hi:
                hi = lam
        else:
            if lam > lo:
                lo = lam
        if lo >= hi:
            return 1.0, 0.0
    return lo, hi


@njit(cache=True)
def _first_hit(ks, kt, polys, cnt, bb, obs_of, tol):
    """Earliest entry of the schedule polyline (ks, kt) into a forbidden polygon.

    Returns (t, s, obstacle) with obstacle -1 when the schedule is safe.
    """
    best_t = np.inf
    best_s = np.nan
    best_o = -1
    npoly = cnt.shape[0]
    for p in range(ks.shape[0] - 1):
        s0 = ks[p]
        t0 = kt[p]
        s1 = ks[p + 1]
        t1 = kt[p + 1]
        smin = min(s0, s1)
        smax = max(s0, s1)
        for q in range(npoly):
            if cnt[q] < 3:
                continue
            if smax < bb[q, 0] or smin > bb[q, 2] or t1 < bb[q, 1] or t0 > bb[q, 3]:
                continue
            lo, hi = _seg_poly(s0, t0, s1, t1, polys[q], cnt[q], tol)
            if hi > lo + 1e-12:
                th = t0 + lo * (t1 - t0)
                if th < best_t:
                    best_t = th
                    best_s = s0 + lo * (s1 - s0)
                    best_o = obs_of[q]
        if best_o >= 0:
            break
    return best_t, best_s, best_o


@njit(cache=True)
def _first_speed(speeds, s_out, Lr, t0, vc, polys, cnt, bb, obs_of, tol):
    """Index of the lowest speed that carries the robot over [0, s_out] (then cruise) with no
    conflict before it leaves the stretch; -1 when none does."""
    ks = np.empty(3)
    kt = np.empty(3)
    for i in range(speeds.shape[0]):
        v = speeds[i]
        t_end = t0 + s_out / v
        ks[0] = 0.0
        kt[0] = t0
        ks[1] = s_out
        kt[1] = t_end
        ks[2] = max(Lr, s_out)
        kt[2] = t_end + (ks[2] - s_out) / vc
        t, s, o = _first_hit(ks, kt, polys, cnt, bb, obs_of, tol)
        if o < 0 or t > t_end + 1e-9:
            return i
    return -1


@njit(cache=True)
def _start_windows(polys, cnt, bb, s_lo, s_hi, s_w, inv_v, maxv):
    """For every polygon, the open window of start times t_w for which the line
    t = t_w + (s - s_w) * inv_v, s in [s_lo, s_hi], enters it (nan when never), and the
    latest time of the polygon's part over [s_lo, s_hi] (third column)."""
    npoly = cnt.shape[0]
    out = np.full((npoly, 3), np.nan)
    b1 = np.empty((maxv + 4, 2))
    b2 = np.empty((maxv + 4, 2))
    for q in range(npoly):
        n = cnt[q]
        if n < 3 or bb[q, 2] <= s_lo or bb[q, 0] >= s_hi:
            continue
        for v in range(n):
            b1[v, 0] = polys[q, v, 0]
            b1[v, 1] = polys[q, v, 1]
        n = _clip(b1, n, -1.0, 0.0, -s_lo, b2)
        if n < 3:
            continue
        n = _clip(b2, n, 1.0, 0.0, s_hi, b1)
        if n < 3:
            continue
        lo = np.inf
        hi = -np.inf
        top = -np.inf
        for v in range(n):
            tau = b1[v, 1] - (b1[v, 0] - s_w) * inv_v
            lo = min(lo, tau)
            hi = max(hi, tau)
            top = max(top, b1[v, 1])
        if hi - lo > 1e-9:
            out[q, 0] = lo
            out[q, 1] = hi
            out[q, 2] = top
    return out


@njit(cache=True)
def min_gaps(N, C, rows, r0, u, V, move, taus):
    """Smallest gap of each candidate velocity to the sensed obstacles' enlarged hulls.

    The kernel of :meth:`gwac.online.vo.VOStrategy.gaps`: candidate ``i`` has moved
    ``V[i] * move[i, s]`` at instant ``taus[s]``, obstacle ``m`` (table row ``rows[m]``, robot
    at ``r0[m]`` relative to its reference point at the start) has moved ``u[m] * taus[s]``;
    the gap is the largest signed distance ``n . r - c`` over the hull's sides (padding sides,
    ``n = 0``, are skipped), and the result the smallest over instants and obstacles
    (``inf`` when there are none).

    Parameters
    ----------
    N : numpy.ndarray, shape (E, R, 2)
        Outward unit normals of the padded half-plane table.
    C : numpy.ndarray, shape (E, R)
        Their offsets.
    rows : numpy.ndarray of int, shape (M,)
        Table rows of the obstacles.
    r0 : numpy.ndarray, shape (M, 2)
        The robot relative to each obstacle's reference point now.
    u : numpy.ndarray, shape (M, 2)
        The obstacles' velocities.
    V : numpy.ndarray, shape (n, 2)
        The candidate velocities.
    move : numpy.ndarray, shape (n, S)
        Seconds each candidate has moved by each instant.
    taus : numpy.ndarray, shape (S,)
        The instants, seconds from now.

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    n = V.shape[0]
    S = taus.shape[0]
    M = rows.shape[0]
    E = N.shape[0]
    A = np.empty((M, E))
    NU = np.empty((M, E))
    real = np.zeros((M, E), dtype=np.bool_)
    for m in range(M):
        r = rows[m]
        for e in range(E):
            nx = N[e, r, 0]
            ny = N[e, r, 1]
            real[m, e] = nx != 0.0 or ny != 0.0
            A[m, e] = nx * r0[m, 0] + ny * r0[m, 1] - C[e, r]
            NU[m, e] = nx * u[m, 0] + ny * u[m, 1]
    out = np.full(n, np.inf)
    for i in range(n):
        lo = np.inf
        for s in range(S):
            dx = V[i, 0] * move[i, s]
            dy = V[i, 1] * move[i, s]
            tau = taus[s]
            for m in range(M):
                r = rows[m]
                best = -np.inf
                for e in range(E):
                    if real[m, e]:
                        g = A[m, e] + (N[e, r, 0] * dx + N[e, r, 1] * dy) - tau * NU[m, e]
                        if g > best:
                            best = g
                if best < lo:
                    lo = best
        out[i] = lo
    return out


@njit(cache=True)
def _clip_hull(N, C, r, grow, px, py, wx, wy, span, eps):
    """Cyrus-Beck clip of the relative segment ``p + w tau``, ``tau`` in ``[0, span]``,
    against table row ``r``'s hull (its real sides moved out by ``grow``): (lo, hi) of the
    contact interval, whether there is one (longer than ``eps``), and whether ``p`` is
    inside already."""
    lo = -np.inf
    hi = np.inf
    never = False
    inside = True
    for e in range(N.shape[0]):
        nx = N[e, r, 0]
        ny = N[e, r, 1]
        c = C[e, r]
        if abs(nx) + abs(ny) > 0.0:
            c = c + grow
        num = c - (nx * px + ny * py)
        den = nx * wx + ny * wy
        if den < 0.0:
            lo = max(lo, num / den)
        else:
            lo = max(lo, 0.0)
            if den > 0.0:
                hi = min(hi, num / den)
            elif num <= 0.0:
                never = True
        if not num > 0.0:
            inside = False
    hi = min(hi, span)
    return lo, hi, (hi - lo > eps) and not never, inside


@njit(cache=True)
def contact_keys(N, C, R, Rs, rows, slack, r0, u, V, stand, H, eps):
    """First predicted contact of each candidate velocity with each sensed obstacle.

    The kernel of :meth:`gwac.online.vo.VOStrategy.contact_keys`: candidate ``i`` moves at
    ``V[i]`` for ``stand[i]`` seconds and then stands until ``H``; obstacle ``m`` (table row
    ``rows[m]``, the robot at ``r0[m]`` relative to its reference point now) moves at
    ``u[m]``. Each piece of the relative motion is clipped exactly against the enlarged hull
    (Cyrus-Beck) only when its closest approach comes within the hull's circumradius
    ``R[rows[m]]`` (``Rs[rows[m]]`` for the grown hull). The hull is grown by ``slack``
    unless the robot is already inside the grown hull (then it may move out of the ring).

    Parameters
    ----------
    N : numpy.ndarray, shape (E, R, 2)
        Outward unit normals of the padded half-plane table (padding sides ``n = 0``).
    C : numpy.ndarray, shape (E, R)
        Their offsets.
    R : numpy.ndarray, shape (R,)
        Circumradius of each row's hull around its reference point.
    Rs : numpy.ndarray, shape (R,)
        The same of the hulls grown by ``slack`` (its sides moved out by it: a corner moves
        farther than ``slack``).
    rows : numpy.ndarray of int, shape (M,)
        Table rows of the obstacles.
    slack : float
        Growth of the hulls, m.
    r0 : numpy.ndarray, shape (M, 2)
        The robot relative to each obstacle's reference point now.
    u : numpy.ndarray, shape (M, 2)
        The obstacles' velocities.
    V : numpy.ndarray, shape (n, 2)
        The candidate velocities.
    stand : numpy.ndarray, shape (n,)
        Seconds after which each candidate stands (at most ``H``).
    H : float
        The horizon, s.
    eps : float
        Shortest contact interval, s (shorter ones are touches).

    Returns
    -------
    numpy.ndarray, shape (n, M)
        Seconds to the first contact (``inf``: none within ``H``); for an obstacle whose
        hull already holds the robot, minus the seconds the candidate takes to leave it.
    """
    n = V.shape[0]
    M = rows.shape[0]
    E = N.shape[0]
    k = np.full((n, M), np.inf)
    for m in range(M):
        r = rows[m]
        rx = r0[m, 0]
        ry = r0[m, 1]
        ux = u[m, 0]
        uy = u[m, 1]
        grow = 0.0
        if slack != 0.0:  # no slack for a robot already in the ring
            ring = True
            for e in range(E):
                nx = N[e, r, 0]
                ny = N[e, r, 1]
                real = abs(nx) + abs(ny) > 0.0
                if real and not C[e, r] - (nx * rx + ny * ry) + slack > 0.0:
                    ring = False
                    break
            if not ring:
                grow = slack
        rad = Rs[r] if grow != 0.0 else R[r]
        rad2 = rad * rad
        UR = ux * rx + uy * ry
        UU = ux * ux + uy * uy
        RR = rx * rx + ry * ry
        for i in range(n):
            vx = V[i, 0]
            vy = V[i, 1]
            b = (vx * rx + vy * ry) - UR
            VU = vx * ux + vy * uy
            ww = (vx * vx + vy * vy) - 2.0 * VU + UU
            Ts = stand[i]
            # moving part: r0 + w tau, tau in [0, Ts], w = v - u
            tau = -b / ww if ww > 0.0 else 0.0
            tau = min(max(tau, 0.0), Ts)
            if RR + tau * (2.0 * b + ww * tau) <= rad2:
                lo, hi, hit, inside = _clip_hull(N, C, r, grow, rx, ry, vx - ux, vy - uy,
                                                 Ts, eps)
                if hit:
                    k[i, m] = -hi if inside else lo
            # standing part: from s = r0 + w Ts, s - u tau, tau in [0, H - Ts]
            if Ts < H:
                ss = RR + 2.0 * Ts * b + Ts * Ts * ww
                bs = -(UR + Ts * (VU - UU))
                span = H - Ts
                tau = -bs / UU if UU > 0.0 else 0.0
                tau = min(max(tau, 0.0), span)
                if ss + tau * (2.0 * bs + UU * tau) <= rad2:
                    sx = rx + (vx - ux) * Ts
                    sy = ry + (vy - uy) * Ts
                    lo, hi, hit, inside = _clip_hull(N, C, r, grow, sx, sy, -ux, -uy,
                                                     span, eps)
                    if hit and lo + Ts < k[i, m]:
                        k[i, m] = lo + Ts
    return k


@njit(cache=True)
def shortest_from_first(n, ii, jj, w):
    """Dijkstra from node 0 on the undirected graph of ``n`` nodes and edges
    ``(ii[e], jj[e])`` of weights ``w[e] > 0`` (each edge given once).

    The distances :func:`scipy.sparse.csgraph.dijkstra` (``directed=False, indices=0,
    return_predecessors=True``) gives, without its set-up cost on the small, dense graphs of
    a local detour: the nearest unsettled node is settled next (the lowest-numbered on a
    tie) and a predecessor changes only on a strictly shorter distance. Where two paths are
    equally short the predecessor may differ from scipy's (scipy's heap breaks ties in
    another order); each is on a shortest path.

    Parameters
    ----------
    n : int
        Number of nodes.
    ii, jj : numpy.ndarray of int, shape (m,)
        The edges' ends.
    w : numpy.ndarray, shape (m,)
        Their lengths.

    Returns
    -------
    dist : numpy.ndarray, shape (n,)
        Distance from node 0 (``inf``: not reachable).
    pred : numpy.ndarray of int, shape (n,)
        The node before each on its shortest path (-9999 for node 0 and unreachable ones,
        as scipy gives).
    """
    m = ii.shape[0]
    ptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        ptr[ii[e] + 1] += 1
        ptr[jj[e] + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    fill = ptr[:-1].copy()
    adj = np.empty(2 * m, dtype=np.int64)
    aw = np.empty(2 * m)
    for e in range(m):
        a, b = ii[e], jj[e]
        adj[fill[a]] = b
        aw[fill[a]] = w[e]
        fill[a] += 1
        adj[fill[b]] = a
        aw[fill[b]] = w[e]
        fill[b] += 1
    dist = np.full(n, np.inf)
    pred = np.full(n, -9999, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    if n == 0:
        return dist, pred
    dist[0] = 0.0
    for _ in range(n):
        u = -1
        best = np.inf
        for v in range(n):
            if not done[v] and dist[v] < best:
                best = dist[v]
                u = v
        if u < 0:
            break
        done[u] = True
        for a in range(ptr[u], ptr[u + 1]):
            v = adj[a]
            if not done[v]:
                nd = best + aw[a]
                if nd < dist[v]:
                    dist[v] = nd
                    pred[v] = u
    return dist, pred


@njit(cache=True)
def _grown(prev, free, out, H, w, reach_of, a0, a1, r0, r1, cols):  # pragma: no cover
    """Rows ``r0:r1`` of ``out``: the free cells (``free``, in the columns ``cols``) within
    one move of a cell of ``prev`` (packed rows, its cells in rows ``a0:a1``), a move being
    ``dj`` rows and up to ``reach_of[dj + w]`` columns; ``H`` is scratch, the rows of
    ``prev`` widened by 0 .. w cells."""
    nw = prev.shape[1]
    for a in range(a0, a1):
        for q in range(nw):
            x = prev[a, q]
            xl = prev[a, q - 1] if q > 0 else np.uint64(0)
            xr = prev[a, q + 1] if q + 1 < nw else np.uint64(0)
            acc = x
            H[0, a, q] = acc
            for h in range(1, w + 1):
                sh, back = np.uint64(h), np.uint64(64 - h)
                acc |= (x >> sh) | (xr << back) | (x << sh) | (xl >> back)
                H[h, a, q] = acc
    for a in range(r0, r1):
        for q in range(nw):
            acc = np.uint64(0)
            for dj in range(-w, w + 1):
                h = reach_of[dj + w]
                a2 = a + dj
                if h >= 0 and a0 <= a2 < a1:
                    acc |= H[h, a2, q]
            out[a, q] = acc & free[a, q] & cols[q]


@njit(cache=True)
def reach_sets(first, free, colmask_lo, steps, w, reach_of, j0, j1, i0, i1, stencils, which,
               Q0, Vo, t0, dt, x00, y00, cell):  # pragma: no cover
    """The escape search's reachable cells after each step (:mod:`gwac.online.escape`), as
    rows of bits (bit ``b % 64`` of word ``b // 64`` is column b): ``sets[0]`` is ``first``
    (the cells the first step reaches, all in the window ``[j0, j1) x [i0, i1)``), and
    ``sets[k - 1]``, for k = 2 .. ``steps``, the free cells (``free``) within one move of
    one of ``sets[k - 2]``, in the window grown by ``w`` (< 64; clamped to the grid); each
    less the cells of each obstacle's packed stencil ``stencils[which[p]]`` (odd size,
    centred) placed at its cell at ``t0 + k * dt``. A move goes ``dj`` rows (|dj| <= w) and
    up to ``reach_of[dj + w]`` columns either way (-1: none; a disk's rows).
    ``colmask_lo[c]`` is the packed row of the columns below c. Returns ``(sets, k)``: the
    sets of the first k steps have a cell, and the next one none (k = ``steps``: all have
    one)."""
    size, nw = first.shape
    sets = np.zeros((steps, size, nw), dtype=np.uint64)
    sets[0] = first
    H = np.zeros((w + 1, size, nw), dtype=np.uint64)  # rows of the last set, h cells wider
    a0, a1 = size, 0
    m = stencils.shape[1] // 2
    sw = stencils.shape[2]
    for k in range(1, steps + 1):
        out = sets[k - 1]
        if k == 1:
            r0, r1 = j0, j1
        else:
            j0, j1 = max(0, j0 - w), min(size, j1 + w)
            i0, i1 = max(0, i0 - w), min(size, i1 + w)
            r0, r1 = max(j0, a0 - w), min(j1, a1 + w)
            _grown(sets[k - 2], free, out, H, w, reach_of, a0, a1, r0, r1,
                   colmask_lo[i1] & ~colmask_lo[i0])
        t = t0 + k * dt
        for p in range(which.shape[0]):
            st = stencils[which[p]]
            cj = int(np.rint((Q0[p, 1] + Vo[p, 1] * (t - t0) - y00) / cell))
            ci = int(np.rint((Q0[p, 0] + Vo[p, 0] * (t - t0) - x00) / cell))
            for ra in range(st.shape[0]):
                a = cj - m + ra
                if a < r0 or a >= r1:
                    continue
                for u in range(sw):
                    val = st[ra, u]
                    if val == 0:
                        continue
                    start = ci - m + 64 * u
                    dw = start >> 6
                    off = start & 63
                    if 0 <= dw < nw:
                        out[a, dw] &= ~(val << np.uint64(off))
                    if off > 0 and 0 <= dw + 1 < nw:
                        out[a, dw + 1] &= ~(val >> np.uint64(64 - off))
        a0, a1 = size, 0
        for a in range(r0, r1):
            for q in range(nw):
                if out[a, q]:
                    a0, a1 = min(a0, a), max(a1, a + 1)
                    break
        if a1 == 0:
            return sets, k - 1
    return sets, steps


@njit(cache=True)
def trace_cells(sets, cj, ci, w, r):  # pragma: no cover
    """The cells of the escape search's way back (:mod:`gwac.online.escape`), from cell
    ``(cj, ci)`` of the last of the packed sets of :func:`reach_sets`: for each earlier step,
    latest first, the nearest cell of its set within ``r`` cells (within ``w`` rows and
    columns; the first in row-major order of the nearest), found from the last one taken.
    Returns an (steps - 1, 2) array of (row, column)."""
    steps, size, _ = sets.shape
    out = np.empty((steps - 1, 2), dtype=np.int64)
    for s in range(steps - 2, -1, -1):
        best, bj, bi = np.inf, -1, -1
        fj, fi = -1, -1  # the first cell of the window (none within r: as np.argmin would)
        for a in range(max(0, cj - w), min(size, cj + w + 1)):
            for b in range(max(0, ci - w), min(size, ci + w + 1)):
                if not (sets[s, a, b >> 6] >> np.uint64(b & 63)) & np.uint64(1):
                    continue
                if fj < 0:
                    fj, fi = a, b
                d = math.hypot(a - cj, b - ci)
                if d <= r * (1 + 1e-12) and d < best:
                    best, bj, bi = d, a, b
        if bj < 0:
            bj, bi = fj, fi
        cj, ci = bj, bi
        out[steps - 2 - s, 0] = cj
        out[steps - 2 - s, 1] = ci
    return out
