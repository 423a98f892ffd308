"""The paper's genetic planner (Section III.A, Figs. 6, 7, 10, Table II).

A chromosome is a variable-length sequence of 0-based graph nodes: the start
(``graph.start``, the paper's N+1) first, the goal (``graph.goal``, N+2) last, and in
between distinct, usable obstacle vertices (Fig. 6). Fitness (lower is better):

* feasible path (every segment collision-free, ``A >= 0``): ``E_f``, the sum of its
  segment lengths (eq. 1);
* infeasible path: ``pi + gamma + beta`` (eqs. 2, 3), with ``gamma`` the sum of ``B`` over
  its segments (obstacles intersected along the path), ``beta = gamma / segments`` and
  ``pi = (N + 2) * D``, ``D`` the largest node-to-node distance of the scene (the largest
  entry of the segment-length matrix over all node pairs, feasible or not). A feasible path
  has at most N + 1 segments, each at most ``D`` long, so ``E_f <= (N + 1) D < pi <= E_i``:
  every feasible path ranks before every infeasible one.

Every generation (Fig. 7) each operator first decides with its *generation* probability
whether it runs, then works on ``round(individual * population)`` individuals. Every
operator makes children (the parents stay). Crossover takes its parents from the population;
mutation, repair and the inversions, in that order, take their individuals from the pool as
it stands (parents plus the children made so far in this generation), repair choosing among
the pool's infeasible members, its own still-infeasible children included (a deviation from
a literal reading of Fig. 7, where all take individuals from the parents only: see the
README). The next generation is the best ``population`` distinct chromosomes among parents
and children (duplicates only fill up when there are too few distinct ones). Operators:

* multi-point (two-point) crossover of two roulette-selected parents (weights ``1/fitness``);
  cut points are drawn independently in each parent, so children have new lengths; a vertex
  that a child would carry twice is kept at its first occurrence only;
* mutation: replace a gene by an unused vertex, insert an unused vertex, or delete a gene
  (one of the three, uniformly among those possible);
* repair (Fig. 10): an infeasible segment chosen at random is replaced by the Dijkstra
  shortest detour over the vertices of the obstacles it crosses; when that local graph has
  no detour, it is widened (level 1: also the obstacles of the segment's two end vertices and
  every obstacle with a vertex within half the segment's length of it; level 2: every
  vertex); a detour is deterministic, so it is computed once per (i, j) and cached for the
  run; a vertex the detour brings a second time closes a loop, which is cut out;
* inversion of two genes (swap) and inversion of a block of genes (reverse).

All randomness comes from one ``numpy.random.default_rng(seed)``; the hot loops are
compiled with numba (which draws from the same generator), so the same graph, settings and
seed give the same result bit for bit.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from .geometry import _bbox_overlap, _enters, _maxv
from .plan import PlanResult, PlanStatus, result_from_nodes

if TYPE_CHECKING:  # pragma: no cover
    from .scenario import GAConfig
    from .visibility import VisibilityGraph

__all__ = ["plan_ga", "GAProblem", "penalty", "OPERATOR_COUNTS"]

#: Names of the entries of ``extra["operator_counts"]`` (in the kernel's counter order).
OPERATOR_COUNTS = (
    "crossover_children",
    "crossover_duplicates_removed",
    "mutations",
    "repairs",
    "repair_level0",
    "repair_level1",
    "repair_level2",
    "repair_failed",
    "repair_loops_cut",
    "gene_inversions",
    "block_inversions",
    "detours_computed",
)
_C_XCHILD, _C_XDUP, _C_MUT, _C_REP, _C_L0, _C_L1, _C_L2, _C_FAIL, _C_LOOP = range(9)
_C_INV2, _C_INVB, _C_DETOUR = 9, 10, 11
_N_COUNTS = len(OPERATOR_COUNTS)

# cache states of a (u, v) detour
_UNKNOWN = -1
_FAILED = -2


def penalty(graph: VisibilityGraph) -> float:
    """The infeasibility penalty ``pi = (N + 2) * D`` of eq. 3.

    ``D`` is the largest distance between any two nodes of the graph (feasible or not), so
    that ``pi`` exceeds the length of every feasible path (at most N + 1 segments). ``D`` is
    taken as at least 1, so that the penalty stays positive in degenerate scenes (all nodes
    at one point).
    """
    nodes = np.asarray(graph.nodes, dtype=float)
    diff = nodes[:, None, :] - nodes[None, :, :]
    D = float(np.hypot(diff[..., 0], diff[..., 1]).max()) if len(nodes) else 0.0
    return (graph.n_vertices + 2) * max(D, 1.0)


# --------------------------------------------------------------------------------------
# compiled kernels: chromosomes are rows of int64 arrays with a separate length


@njit(cache=True)
def _fitness(c, ln, A, B, pi):
    """Fitness of chromosome ``c[:ln]`` and whether it is feasible."""
    total = 0.0
    gamma = 0
    bad = False
    for t in range(ln - 1):
        a = A[c[t], c[t + 1]]
        if a < 0.0:
            bad = True
            gamma += B[c[t], c[t + 1]]
        else:
            total += a
    if not bad:
        return total, True
    return pi + gamma + gamma / (ln - 1), False


@njit(cache=True)
def _roulette(cum, rng):
    """Index drawn with probability proportional to the weights whose cumsum is ``cum``."""
    r = rng.random() * cum[-1]
    lo = 0
    hi = cum.shape[0] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if cum[mid] > r:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def _pick_distinct(n, k, rng, scratch):
    """The first ``k`` of a partial Fisher-Yates shuffle of ``0..n-1`` (in ``scratch``)."""
    for i in range(n):
        scratch[i] = i
    k = min(k, n)
    for i in range(k):
        j = i + rng.integers(0, n - i)
        tmp = scratch[i]
        scratch[i] = scratch[j]
        scratch[j] = tmp
    return k


@njit(cache=True)
def _random_chromosome(out, genes, start, goal, rng, scratch):
    """III.A.c: a random number k >= 1 of distinct random usable vertices; returns length."""
    U = genes.shape[0]
    if U == 0:
        out[0] = start
        out[1] = goal
        return 2
    k = 1 + rng.integers(0, U)
    _pick_distinct(U, k, rng, scratch)
    out[0] = start
    for i in range(k):
        out[1 + i] = genes[scratch[i]]
    out[k + 1] = goal
    return k + 2


@njit(cache=True)
def _unique_into(src, n_src, out, seen, stamp):
    """Copy ``src[:n_src]`` into ``out`` keeping the first occurrence of every node.

    ``seen`` is an int array over nodes; entries equal to ``stamp`` mark seen nodes.
    Returns (length, number removed).
    """
    m = 0
    for t in range(n_src):
        v = src[t]
        if seen[v] == stamp:
            continue
        seen[v] = stamp
        out[m] = v
        m += 1
    return m, n_src - m


@njit(cache=True)
def _crossover(a, la, b, lb, c1, c2, tmp, seen, stamp, rng):
    """Two-point crossover of variable-length parents; returns (l1, l2, duplicates removed).

    Cut points ``1 <= p1 <= p2 <= la - 1`` in ``a`` and ``1 <= q1 <= q2 <= lb - 1`` in ``b``;
    child 1 is ``a[:p1] + b[q1:q2] + a[p2:]``, child 2 is ``b[:q1] + a[p1:p2] + b[q2:]``.
    """
    p1 = 1 + rng.integers(0, la - 1)
    p2 = 1 + rng.integers(0, la - 1)
    if p1 > p2:
        p1, p2 = p2, p1
    q1 = 1 + rng.integers(0, lb - 1)
    q2 = 1 + rng.integers(0, lb - 1)
    if q1 > q2:
        q1, q2 = q2, q1
    n = 0
    for t in range(p1):
        tmp[n] = a[t]
        n += 1
    for t in range(q1, q2):
        tmp[n] = b[t]
        n += 1
    for t in range(p2, la):
        tmp[n] = a[t]
        n += 1
    l1, d1 = _unique_into(tmp, n, c1, seen, stamp)
    n = 0
    for t in range(q1):
        tmp[n] = b[t]
        n += 1
    for t in range(p1, p2):
        tmp[n] = a[t]
        n += 1
    for t in range(q2, lb):
        tmp[n] = b[t]
        n += 1
    l2, d2 = _unique_into(tmp, n, c2, seen, stamp + 1)
    return l1, l2, d1 + d2


@njit(cache=True)
def _mutate(a, la, out, genes, mark, stamp, rng):
    """Replace, insert or delete one gene; returns the child's length (0: no child)."""
    m = la - 2
    U = genes.shape[0]
    for t in range(la):
        mark[a[t]] = stamp
    n_unused = U - m
    ops = np.empty(3, dtype=np.int64)
    n_ops = 0
    if m >= 1 and n_unused >= 1:
        ops[n_ops] = 0  # replace
        n_ops += 1
    if n_unused >= 1:
        ops[n_ops] = 1  # insert
        n_ops += 1
    if m >= 1:
        ops[n_ops] = 2  # delete
        n_ops += 1
    if n_ops == 0:
        return 0
    op = ops[rng.integers(0, n_ops)]
    new = -1
    if op != 2:
        r = rng.integers(0, n_unused)  # the r-th unused usable vertex
        for g in range(U):
            if mark[genes[g]] != stamp:
                if r == 0:
                    new = genes[g]
                    break
                r -= 1
    if op == 0:
        pos = 1 + rng.integers(0, m)
        for t in range(la):
            out[t] = a[t]
        out[pos] = new
        return la
    if op == 1:
        pos = 1 + rng.integers(0, m + 1)  # insert before a[pos]
        for t in range(pos):
            out[t] = a[t]
        out[pos] = new
        for t in range(pos, la):
            out[t + 1] = a[t]
        return la + 1
    pos = 1 + rng.integers(0, m)
    n = 0
    for t in range(la):
        if t != pos:
            out[n] = a[t]
            n += 1
    return n


@njit(cache=True)
def _two_positions(m, rng):
    """Two distinct intermediate positions in 1..m, uniformly (m >= 2)."""
    i = 1 + rng.integers(0, m)
    j = 1 + rng.integers(0, m - 1)
    if j >= i:
        j += 1
    return i, j


@njit(cache=True)
def _invert_genes(a, la, out, rng):
    """Swap two intermediate genes; returns the child's length (0: no child)."""
    if la - 2 < 2:
        return 0
    i, j = _two_positions(la - 2, rng)
    for t in range(la):
        out[t] = a[t]
    out[i] = a[j]
    out[j] = a[i]
    return la


@njit(cache=True)
def _invert_block(a, la, out, rng):
    """Reverse a block of at least two intermediate genes; returns the child's length."""
    if la - 2 < 2:
        return 0
    i, j = _two_positions(la - 2, rng)
    if i > j:
        i, j = j, i
    for t in range(la):
        out[t] = a[t]
    for t in range(i, j + 1):
        out[t] = a[i + j - t]
    return la


@njit(cache=True)
def _dijkstra_subset(A, sub, ns, s, d, dist, prev, done, out):
    """Dense Dijkstra from ``sub[s]`` to ``sub[d]`` over the nodes ``sub[:ns]`` and the
    feasible segments of ``A``; writes the node path into ``out``, returns its length
    (0 when there is no path). Ties go to the lowest position in ``sub``."""
    for k in range(ns):
        dist[k] = np.inf
        prev[k] = -1
        done[k] = False
    dist[s] = 0.0
    for _ in range(ns):
        best = -1
        bd = np.inf
        for k in range(ns):
            if not done[k] and dist[k] < bd:
                bd = dist[k]
                best = k
        if best < 0:
            break
        if best == d:
            break
        done[best] = True
        u = sub[best]
        for k in range(ns):
            if not done[k]:
                w = A[u, sub[k]]
                if w >= 0.0:
                    nd = bd + w
                    if nd < dist[k]:
                        dist[k] = nd
                        prev[k] = best
    if not np.isfinite(dist[d]):
        return 0
    n = 0
    k = d
    while k >= 0:
        out[n] = sub[k]
        n += 1
        k = prev[k]
    # reverse into source -> destination order
    for t in range(n // 2):
        tmp = out[t]
        out[t] = out[n - 1 - t]
        out[n - 1 - t] = tmp
    return n


@njit(cache=True)
def _seg_point_dist2(px, py, qx, qy, x, y):
    dx = qx - px
    dy = qy - py
    l2 = dx * dx + dy * dy
    t = 0.0
    if l2 > 0.0:
        t = ((x - px) * dx + (y - py) * dy) / l2
        t = min(1.0, max(0.0, t))
    ex = px + t * dx - x
    ey = py + t * dy - y
    return ex * ex + ey * ey


@njit(cache=True)
def _detour_level(u, v, level, A, nodes, obstacle, n_vertices, V, off, bb, tol, sub, ts):
    """Fill ``sub`` with u, v and the candidate vertices of repair level 0, 1 or 2."""
    K = off.shape[0] - 1
    px, py = nodes[u, 0], nodes[u, 1]
    qx, qy = nodes[v, 0], nodes[v, 1]
    ns = 0
    sub[ns] = u
    ns += 1
    sub[ns] = v
    ns += 1
    if level >= 2:
        for w in range(n_vertices):
            if w != u and w != v:
                sub[ns] = w
                ns += 1
        return ns
    L2 = (qx - px) ** 2 + (qy - py) ** 2
    near2 = 0.25 * L2
    for k in range(K):
        take = False
        if _bbox_overlap(px, py, qx, qy, bb, k, tol):
            if _enters(px, py, qx, qy, V, off[k], off[k + 1], tol, ts):
                take = True
        if not take and level == 1:
            if obstacle[u] == k or obstacle[v] == k:
                take = True
            else:
                for w in range(off[k], off[k + 1]):
                    if _seg_point_dist2(px, py, qx, qy, V[w, 0], V[w, 1]) <= near2:
                        take = True
                        break
        if take:
            for w in range(off[k], off[k + 1]):
                if w != u and w != v:
                    sub[ns] = w
                    ns += 1
    return ns


@njit(cache=True)
def _compute_detour(u, v, A, nodes, obstacle, n_vertices, V, off, bb, tol, out):
    """Shortest detour u -> v (path into ``out``); returns (length, level), length 0: none."""
    n = A.shape[0]
    ts = np.empty(2 * _maxv(off) + 2)
    sub = np.empty(n + 2, dtype=np.int64)
    dist = np.empty(n + 2)
    prev = np.empty(n + 2, dtype=np.int64)
    done = np.empty(n + 2, dtype=np.bool_)
    for level in range(3):
        ns = _detour_level(u, v, level, A, nodes, obstacle, n_vertices, V, off, bb, tol,
                           sub, ts)
        ln = _dijkstra_subset(A, sub, ns, 0, 1, dist, prev, done, out)
        if ln > 0:
            return ln, level
    return 0, 3


@njit(cache=True)
def _get_detour(u, v, A, nodes, obstacle, n_vertices, V, off, bb, tol,
                cache_off, cache_len, cache_lvl, buf, used, counts):
    """Cached detour of the segment (u, v); returns (buf, offset, length, level).

    The detour is stored for the unordered pair (min, max); the caller reverses it when
    ``u > v``. ``used[0]`` is the number of entries of ``buf`` in use.
    """
    a = min(u, v)
    b = max(u, v)
    if cache_off[a, b] == _UNKNOWN:
        n = A.shape[0]
        tmp = np.empty(n + 2, dtype=np.int64)
        ln, lvl = _compute_detour(a, b, A, nodes, obstacle, n_vertices, V, off, bb, tol, tmp)
        counts[_C_DETOUR] += 1
        if ln == 0:
            cache_off[a, b] = _FAILED
            cache_lvl[a, b] = 3
        else:
            if used[0] + ln > buf.shape[0]:
                nb = np.empty(2 * buf.shape[0] + ln, dtype=np.int64)
                nb[: used[0]] = buf[: used[0]]
                buf = nb
            buf[used[0]: used[0] + ln] = tmp[:ln]
            cache_off[a, b] = used[0]
            cache_len[a, b] = ln
            cache_lvl[a, b] = lvl
            used[0] += ln
    if cache_off[a, b] == _FAILED:
        return buf, -1, 0, 3
    return buf, cache_off[a, b], cache_len[a, b], cache_lvl[a, b]


@njit(cache=True)
def _repair(a, la, out, A, nodes, obstacle, n_vertices, V, off, bb, tol,
            cache_off, cache_len, cache_lvl, buf, used, counts, pos_of, rng):
    """Repair one randomly chosen infeasible segment of ``a``.

    Returns (buf, child length (0: no child), chosen segment position (-1: none)).
    ``pos_of`` is an int array over nodes filled with -1 (restored on return).
    """
    n_bad = 0
    for t in range(la - 1):
        if A[a[t], a[t + 1]] < 0.0:
            n_bad += 1
    if n_bad == 0:
        return buf, 0, -1
    r = rng.integers(0, n_bad)
    seg = -1
    for t in range(la - 1):
        if A[a[t], a[t + 1]] < 0.0:
            if r == 0:
                seg = t
                break
            r -= 1
    u = a[seg]
    v = a[seg + 1]
    buf, o, ln, lvl = _get_detour(u, v, A, nodes, obstacle, n_vertices, V, off, bb, tol,
                                  cache_off, cache_len, cache_lvl, buf, used, counts)
    counts[_C_L0 + lvl] += 1
    if ln == 0:
        return buf, 0, seg
    # sequence: a[:seg+1] + detour interior + a[seg+1:], loops cut as they close
    m = 0
    total = la + ln - 2
    for idx in range(total):
        if idx <= seg:
            w = a[idx]
        elif idx < seg + ln - 1:
            k = idx - seg  # 1 .. ln-2
            w = buf[o + k] if u < v else buf[o + ln - 1 - k]
        else:
            w = a[idx - (ln - 2)]
        p = pos_of[w]
        if p >= 0:
            for t in range(p + 1, m):
                pos_of[out[t]] = -1
            m = p + 1
            counts[_C_LOOP] += 1
        else:
            pos_of[w] = m
            out[m] = w
            m += 1
    for t in range(m):
        pos_of[out[t]] = -1
    return buf, m, seg


@njit(cache=True)
def _init_population(P, plen, fit, feas, genes, start, goal, A, B, pi, rng, scratch):
    for i in range(P.shape[0]):
        plen[i] = _random_chromosome(P[i], genes, start, goal, rng, scratch)
        fit[i], feas[i] = _fitness(P[i], plen[i], A, B, pi)


@njit(cache=True)
def _same(P, i, plen, Q, j, qlen):
    if plen[i] != qlen[j]:
        return False
    for t in range(plen[i]):
        if P[i, t] != Q[j, t]:
            return False
    return True


@njit(cache=True)
def _generation(rng, P, plen, fit, feas, rates, genes, A, B, pi, nodes, obstacle,
                n_vertices, V, off, bb, tol, cache_off, cache_len, cache_lvl, buf, used,
                counts, variant):
    """One generation of Fig. 7 in place on (P, plen, fit, feas); returns ``buf``."""
    N = P.shape[0]
    M = P.shape[1]
    n = A.shape[0]
    cap = 6 * N + 4
    Q = np.empty((cap, M), dtype=np.int64)
    qlen = np.empty(cap, dtype=np.int64)
    qfit = np.empty(cap)
    qfeas = np.empty(cap, dtype=np.bool_)
    for i in range(N):
        Q[i, :] = P[i, :]
        qlen[i] = plen[i]
        qfit[i] = fit[i]
        qfeas[i] = feas[i]
    nq = N
    scratch = np.empty(max(cap, genes.shape[0]) + 1, dtype=np.int64)
    seen = np.zeros(n, dtype=np.int64)
    pos_of = np.full(n, -1, dtype=np.int64)
    tmp = np.empty(2 * M + 2, dtype=np.int64)
    stamp = 1
    # per-generation draws: does each operator run this generation?
    run = np.empty(5, dtype=np.bool_)
    for k in range(5):
        run[k] = rng.random() < rates[2 * k]
    # crossover: K = round(Ppc * N) parents chosen by roulette wheel, weights 1 / fitness
    if run[0]:
        K = int(round(rates[1] * N))
        cum = np.empty(N)
        acc = 0.0
        for i in range(N):
            acc += 1.0 / max(fit[i], 1e-12)
            cum[i] = acc
        for _ in range((K + 1) // 2):
            i = _roulette(cum, rng)
            j = _roulette(cum, rng)
            l1, l2, dup = _crossover(P[i], plen[i], P[j], plen[j], Q[nq], Q[nq + 1], tmp,
                                     seen, stamp, rng)
            stamp += 2
            qlen[nq] = l1
            qlen[nq + 1] = l2
            nq += 2
            counts[_C_XCHILD] += 2
            counts[_C_XDUP] += dup
    for i in range(N, nq):
        qfit[i], qfeas[i] = _fitness(Q[i], qlen[i], A, B, pi)
    # mutation, repair, gene inversion, block inversion on randomly chosen individuals
    cand = np.empty(cap, dtype=np.int64)
    for op in range(1, 5):
        if not run[op]:
            continue
        want = int(round(rates[2 * op + 1] * N))
        pool = variant & 1
        src_n = nq if pool else N
        if op == 2 and pool:
            nc = 0
            for i in range(nq):
                if not qfeas[i]:
                    cand[nc] = i
                    nc += 1
            done = 0
            while done < want and nc > 0:
                r = rng.integers(0, nc)
                i = cand[r]
                cand[r] = cand[nc - 1]
                nc -= 1
                buf, ln, seg = _repair(Q[i], qlen[i], Q[nq], A, nodes, obstacle, n_vertices,
                                       V, off, bb, tol, cache_off, cache_len, cache_lvl, buf,
                                       used, counts, pos_of, rng)
                done += 1
                if ln:
                    counts[_C_REP] += 1
                    qlen[nq] = ln
                    qfit[nq], qfeas[nq] = _fitness(Q[nq], ln, A, B, pi)
                    if not qfeas[nq]:
                        cand[nc] = nq
                        nc += 1
                    nq += 1
            continue
        k = _pick_distinct(src_n, want, rng, scratch)
        for s in range(k):
            i = scratch[s]
            ln = 0
            if op == 1:
                ln = _mutate(Q[i], qlen[i], Q[nq], genes, seen, stamp, rng)
                stamp += 1
                if ln:
                    counts[_C_MUT] += 1
            elif op == 2:
                buf, ln, seg = _repair(Q[i], qlen[i], Q[nq], A, nodes, obstacle, n_vertices,
                                       V, off, bb, tol, cache_off, cache_len, cache_lvl, buf,
                                       used, counts, pos_of, rng)
                if ln:
                    counts[_C_REP] += 1
            elif op == 3:
                ln = _invert_genes(Q[i], qlen[i], Q[nq], rng)
                if ln:
                    counts[_C_INV2] += 1
            else:
                ln = _invert_block(Q[i], qlen[i], Q[nq], rng)
                if ln:
                    counts[_C_INVB] += 1
            if ln:
                qlen[nq] = ln
                qfit[nq], qfeas[nq] = _fitness(Q[nq], ln, A, B, pi)
                nq += 1
    # next generation: the best N distinct chromosomes of parents + children
    order = np.argsort(qfit[:nq], kind="mergesort")
    taken = np.zeros(nq, dtype=np.bool_)
    m = 0
    for r in range(nq):
        if m == N:
            break
        i = order[r]
        dup = False
        for s in range(m if variant & 2 == 0 else 0):
            j = scratch[s]
            if qfit[j] == qfit[i] and _same(Q, j, qlen, Q, i, qlen):
                dup = True
                break
        if not dup:
            scratch[m] = i
            taken[r] = True
            m += 1
    r = 0
    while m < N:  # not enough distinct chromosomes: fill with the best duplicates
        if not taken[r]:
            scratch[m] = order[r]
            taken[r] = True
            m += 1
        r += 1
    for s in range(N):
        i = scratch[s]
        P[s, :] = Q[i, :]
        plen[s] = qlen[i]
        fit[s] = qfit[i]
        feas[s] = qfeas[i]
    return buf


@njit(cache=True)
def _evolve(rng, n_gens, state, hist_min, hist_mean, stall, P, plen, fit, feas, rates, genes,
            A, B, pi, nodes, obstacle, n_vertices, V, off, bb, tol, cache_off, cache_len,
            cache_lvl, buf, used, counts, variant):
    """Run up to ``n_gens`` generations; returns ``buf``.

    ``state`` = [generations done, best generation, first feasible generation (-1: none),
    stopped (1 after a stall stop)]; ``hist_min[g]``, ``hist_mean[g]`` get generation g.
    ``stall`` <= 0 disables the stall stop.
    """
    for _ in range(n_gens):
        if state[3]:
            break
        buf = _generation(rng, P, plen, fit, feas, rates, genes, A, B, pi, nodes, obstacle,
                          n_vertices, V, off, bb, tol, cache_off, cache_len, cache_lvl, buf,
                          used, counts, variant)
        state[0] += 1
        g = state[0]
        f0 = fit[0]  # the population is sorted, best first
        hist_min[g] = f0
        hist_mean[g] = fit.mean()
        if state[2] < 0 and feas[0]:
            state[2] = g
        if f0 < hist_min[state[1]]:
            state[1] = g
        if stall > 0 and g - state[1] >= stall:
            state[3] = 1
    return buf


# --------------------------------------------------------------------------------------
# Python side


class GAProblem:
    """The arrays of one graph prepared for the GA kernels, and the operators one by one.

    ``plan_ga`` uses it for the whole run; the single-operator methods exist for testing and
    exploration. Chromosomes are lists of 0-based nodes (start first, goal last).

    Parameters
    ----------
    graph : VisibilityGraph
    """

    def __init__(self, graph: VisibilityGraph):
        self.graph = graph
        n = len(graph.nodes)
        self.n = n
        self.A = np.ascontiguousarray(graph.A, dtype=np.float64)
        self.B = np.ascontiguousarray(graph.B, dtype=np.int64)
        self.nodes = np.ascontiguousarray(graph.nodes, dtype=np.float64)
        self.obstacle = np.ascontiguousarray(graph.obstacle, dtype=np.int64)
        self.n_vertices = int(graph.n_vertices)
        usable = np.asarray(graph.usable, dtype=bool)
        self.genes = np.flatnonzero(usable[: self.n_vertices]).astype(np.int64)
        self.start = int(graph.start)
        self.goal = int(graph.goal)
        self.pi = penalty(graph)
        packed = graph.packed
        self.V = np.ascontiguousarray(packed.V, dtype=np.float64)
        self.off = np.ascontiguousarray(packed.off, dtype=np.int64)
        self.bb = np.ascontiguousarray(packed.bbox, dtype=np.float64).reshape(-1, 4)
        self.tol = float(graph.tol)
        self.reset_cache()

    def reset_cache(self) -> None:
        """Forget the cached repair detours and zero the operator counters."""
        n = self.n
        self.cache_off = np.full((n, n), _UNKNOWN, dtype=np.int64)
        self.cache_len = np.zeros((n, n), dtype=np.int64)
        self.cache_lvl = np.zeros((n, n), dtype=np.int64)
        self.buf = np.empty(max(16, 4 * n), dtype=np.int64)
        self.used = np.zeros(1, dtype=np.int64)
        self.counts = np.zeros(_N_COUNTS, dtype=np.int64)

    # -- single operators (lists in, lists out) ------------------------------------------

    def _arr(self, chrom) -> np.ndarray:
        a = np.empty(self.n + 2, dtype=np.int64)
        a[: len(chrom)] = chrom
        return a

    def fitness(self, chrom) -> tuple[float, bool]:
        """(fitness, feasible) of a chromosome."""
        f, ok = _fitness(self._arr(chrom), len(chrom), self.A, self.B, self.pi)
        return float(f), bool(ok)

    def is_valid(self, chrom) -> bool:
        """Start first, goal last, distinct usable vertices in between."""
        chrom = [int(v) for v in chrom]
        mid = chrom[1:-1]
        genes = set(self.genes.tolist())
        return (
            len(chrom) >= 2
            and chrom[0] == self.start
            and chrom[-1] == self.goal
            and len(set(mid)) == len(mid)
            and all(v in genes for v in mid)
        )

    def random_chromosome(self, rng: np.random.Generator) -> list[int]:
        """A chromosome of the initial population (III.A.c)."""
        out = np.empty(self.n + 2, dtype=np.int64)
        scratch = np.empty(len(self.genes) + 1, dtype=np.int64)
        ln = _random_chromosome(out, self.genes, self.start, self.goal, rng, scratch)
        return out[:ln].tolist()

    def crossover(self, a, b, rng: np.random.Generator) -> tuple[list[int], list[int]]:
        """Two-point crossover; duplicates are kept at their first occurrence."""
        M = self.n + 2
        c1, c2 = np.empty(M, dtype=np.int64), np.empty(M, dtype=np.int64)
        tmp = np.empty(2 * M + 2, dtype=np.int64)
        seen = np.zeros(self.n, dtype=np.int64)
        l1, l2, _ = _crossover(self._arr(a), len(a), self._arr(b), len(b), c1, c2, tmp, seen,
                               1, rng)
        return c1[:l1].tolist(), c2[:l2].tolist()

    def mutate(self, a, rng: np.random.Generator) -> list[int] | None:
        """Replace, insert or delete a gene (None when none is possible)."""
        out = np.empty(self.n + 2, dtype=np.int64)
        mark = np.zeros(self.n, dtype=np.int64)
        ln = _mutate(self._arr(a), len(a), out, self.genes, mark, 1, rng)
        return out[:ln].tolist() if ln else None

    def invert_genes(self, a, rng: np.random.Generator) -> list[int] | None:
        """Swap two intermediate genes (None with fewer than two)."""
        out = np.empty(self.n + 2, dtype=np.int64)
        ln = _invert_genes(self._arr(a), len(a), out, rng)
        return out[:ln].tolist() if ln else None

    def invert_block(self, a, rng: np.random.Generator) -> list[int] | None:
        """Reverse a block of intermediate genes (None with fewer than two)."""
        out = np.empty(self.n + 2, dtype=np.int64)
        ln = _invert_block(self._arr(a), len(a), out, rng)
        return out[:ln].tolist() if ln else None

    def detour(self, u: int, v: int) -> tuple[list[int], int]:
        """The repair detour of segment (u, v) and the widening level used (3: none)."""
        self.buf, o, ln, lvl = _get_detour(
            int(u), int(v), self.A, self.nodes, self.obstacle, self.n_vertices, self.V,
            self.off, self.bb, self.tol, self.cache_off, self.cache_len, self.cache_lvl,
            self.buf, self.used, self.counts)
        if ln == 0:
            return [], int(lvl)
        d = self.buf[o: o + ln].tolist()
        return (d if u < v else d[::-1]), int(lvl)

    def repair(self, a, rng: np.random.Generator) -> tuple[list[int] | None, int]:
        """Repair one random infeasible segment: (child or None, segment position or -1)."""
        out = np.empty(self.n + 2, dtype=np.int64)
        pos_of = np.full(self.n, -1, dtype=np.int64)
        self.buf, ln, seg = _repair(
            self._arr(a), len(a), out, self.A, self.nodes, self.obstacle, self.n_vertices,
            self.V, self.off, self.bb, self.tol, self.cache_off, self.cache_len,
            self.cache_lvl, self.buf, self.used, self.counts, pos_of, rng)
        return (out[:ln].tolist() if ln else None), int(seg)


def _rates(config: GAConfig) -> np.ndarray:
    ops = (config.crossover, config.mutation, config.repair, config.gene_inversion,
           config.block_inversion)
    return np.array([x for r in ops for x in (r.generation, r.individual)], dtype=np.float64)


_warm = False
#: Kernel variant, for measuring the deviations from a literal reading of Fig. 7 (bit flags):
#: bit 0 set (used): mutation, repair and inversion take their individuals from the pool as it
#: stands (parents and the children made so far this generation; repair among its infeasible
#: members, its own still-infeasible children included); clear: from the parents P(t) only.
#: Bit 1 set: the next generation is the best N with duplicates allowed (clear, used: the best
#: N distinct chromosomes). ``benchmarks/ga.py --variant`` measures the others.
_variant = 1


def _warm_up() -> None:
    """Load the compiled kernels once per process (kept out of ``compute_time_s``)."""
    global _warm
    if _warm:
        return
    from .visibility import build_visibility_from

    square = np.array([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])
    g = build_visibility_from([square], (1.0, 1.0), (9.0, 9.0), (0.0, 0.0, 10.0, 10.0))
    from .scenario import GAConfig

    _run(GAProblem(g), GAConfig(population=4, generations=2), 0, None)
    _warm = True


def _run(prob: GAProblem, config: GAConfig, seed: int, progress) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    N = int(config.population)
    M = prob.n + 2
    P = np.zeros((N, M), dtype=np.int64)
    plen = np.zeros(N, dtype=np.int64)
    fit = np.zeros(N)
    feas = np.zeros(N, dtype=np.bool_)
    scratch = np.empty(max(N, len(prob.genes)) + 1, dtype=np.int64)
    _init_population(P, plen, fit, feas, prob.genes, prob.start, prob.goal, prob.A, prob.B,
                     prob.pi, rng, scratch)
    rates = _rates(config)
    G = int(config.generations)
    hist_min = np.zeros(G + 1)
    hist_mean = np.zeros(G + 1)
    hist_min[0] = fit.min()
    hist_mean[0] = fit.mean()
    state = np.array([0, 0, 0 if feas.any() else -1, 0], dtype=np.int64)
    stall = int(config.stall_generations or 0)
    # Passing the Generator into compiled code costs ~0.1 ms, so without a progress
    # callback all generations run in one call.
    chunk = 1 if progress is not None else G
    while state[0] < G and not state[3]:
        prob.buf = _evolve(
            rng, chunk, state, hist_min, hist_mean, stall, P, plen, fit, feas, rates,
            prob.genes, prob.A, prob.B, prob.pi, prob.nodes, prob.obstacle, prob.n_vertices,
            prob.V, prob.off, prob.bb, prob.tol, prob.cache_off, prob.cache_len,
            prob.cache_lvl, prob.buf, prob.used, prob.counts, _variant)
        if progress is not None:
            progress(int(state[0]), float(fit[0]))
    gen = int(state[0])
    best_gen = int(state[1])
    first_feasible = None if state[2] < 0 else int(state[2])
    hist_min = hist_min[: gen + 1].tolist()
    hist_mean = hist_mean[: gen + 1].tolist()
    i = int(np.argmin(fit))
    return {
        "chromosome": P[i, : plen[i]].tolist(),
        "fitness": float(fit[i]),
        "feasible": bool(feas[i]),
        "history": {"min": hist_min, "mean": hist_mean},
        "first_feasible_generation": first_feasible,
        "best_generation": best_gen,
        "generations_run": gen,
    }


def plan_ga(graph: VisibilityGraph, config: GAConfig, seed: int = 0,
            progress=None) -> PlanResult:
    """Plan with the paper's genetic algorithm.

    Parameters
    ----------
    graph : VisibilityGraph
        The scene's nodes and matrices A, B.
    config : GAConfig
        Population, generations, optional stall limit and the operator rates.
    seed : int
        Seed of the one ``numpy.random.Generator`` all random choices draw from.
    progress : callable, optional
        ``progress(generation, best_fitness)``, called after each generation.

    Returns
    -------
    PlanResult
        ``status`` ``ok`` with the best feasible chromosome, or ``infeasible`` with the best
        infeasible one (``length`` is then ``inf``). ``extra`` holds ``history`` (``min`` and
        ``mean`` fitness of the population per generation, index 0 being the initial
        population; infeasible fitness values include the penalty), ``penalty``,
        ``first_feasible_generation`` (None if never), ``best_generation``,
        ``generations_run``, ``seed`` and ``operator_counts``.

    Examples
    --------
    >>> from gwac.scenario import GAConfig, load_scenario
    >>> from gwac.visibility import build_visibility
    >>> r = plan_ga(build_visibility(load_scenario("fig5")), GAConfig(), seed=1)
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    _warm_up()
    t0 = time.perf_counter()
    prob = GAProblem(graph)
    out = _run(prob, config, int(seed), progress)
    dt = time.perf_counter() - t0
    ok = out["feasible"]
    status = PlanStatus.OK if ok else PlanStatus.INFEASIBLE
    length = out["fitness"] if ok else math.inf
    counts = {k: int(v) for k, v in zip(OPERATOR_COUNTS, prob.counts, strict=True)}
    return result_from_nodes(
        graph.nodes, "ga", status, out["chromosome"], length, dt,
        history=out["history"], penalty=prob.pi,
        first_feasible_generation=out["first_feasible_generation"],
        best_generation=out["best_generation"], generations_run=out["generations_run"],
        seed=int(seed), operator_counts=counts,
    )
