"""Many start/goal queries on one scene: the exact planner, prepared once.

A map is queried many times. :class:`QueryPlanner` prepares once what does not depend on
start and goal (the enlarged polygons packed, their grid, every vertex's neighbours and
convexity, the usable convex vertices: :func:`gwac.planning.exact._prepare_static`), then
answers each :meth:`QueryPlanner.plan` by inserting start and goal as the two extra nodes
and running the exact planner's lazy A* (:mod:`gwac.planning.exact`). The answer is the one
``gwac.plan(scenario_with_that_start_and_goal, "exact")`` gives (the same search on the same
arrays: same length, same vertices in the paper's numbering); only the status of an end
that is not a usable node differs: ``invalid_start`` / ``invalid_goal`` instead of
``no_path``. No N x N matrix is built.

With ``graph=True`` (or ``"auto"``, :func:`graph_pays`: at most :data:`GRAPH_MAX_KEPT`
usable convex vertices and at least :data:`GRAPH_MIN_QUERIES` queries, what
``gwac plan --queries`` uses) the preparation also tests every pair of usable convex
vertices once and keeps the free tangent segments; a query then connects its start and goal
to that graph (their free tangent segments) and runs A* on it: the same lengths (to
rounding), in a few milliseconds where the lazy A* needs seconds (the long corridors of a
maze, where the Euclidean heuristic does not guide it). When ``"auto"`` does not prepare it
up front (more than :data:`GRAPH_MAX_KEPT` vertices, or few queries),
:meth:`QueryPlanner.plan_many` builds it as soon as the lazy queries have taken as long as
the graph is estimated to (:meth:`QueryPlanner.graph_estimate_s`), up to
:data:`GRAPH_HARD_MAX` vertices.

:func:`read_queries` reads a query file (a CSV ``sx,sy,gx,gy`` in world coordinates, or a
MovingAI ``.scen`` in cell coordinates) and :func:`query_rows` turns queries and results into
the rows ``gwac plan SCENE --queries FILE --out RESULTS`` writes.

Examples
--------
>>> import gwac
>>> qp = QueryPlanner(gwac.load_scenario("fig5"))
>>> r = qp.plan((5.0, 5.0), (140.0, 140.0))
>>> r.status.value, round(r.length, 4), r.vertices[0] == qp.n_vertices + 1
('ok', 190.9188, True)
>>> qp.plan((-1.0, 5.0), (140.0, 140.0)).status.value
'invalid_start'
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OptionError, ScenarioError
from ..scenario.models import Scenario
from ..scenario.problem import Problem, prepare
from .exact import BLOCKER_CACHE, _astar, _ends_usable, _prepare_static, _search
from .result import PlanResult, PlanStatus, result_from_nodes

__all__ = ["QueryPlanner", "Query", "read_queries", "query_rows", "graph_pays", "CSV_COLUMNS",
           "GRAPH_MAX_KEPT", "GRAPH_MIN_QUERIES", "GRAPH_HARD_MAX", "LAZY_SETTLE"]


#: The columns of a RESULTS.csv (``optimal_octile`` and ``ratio`` follow for a ``.scen``).
CSV_COLUMNS = ("sx", "sy", "gx", "gy", "status", "length", "compute_time_s")


#: ``QueryPlanner(..., graph=True)`` refuses scenes with more usable convex vertices than
#: this (its graph tests all their pairs once).
GRAPH_MAX_KEPT = 4000


#: With the graph prepared, a query first runs the exact planner's lazy A* for at most this
#: many settled nodes, and A* on the graph answers when it has not reached the goal by then.
#: 0 (the default): every query on the graph, the fastest on the benchmark maps (a query on
#: the graph takes 2-6 ms; a lazy A* that gives up after 50 settled nodes in a maze's
#: corridors has spent 15-20 ms).
LAZY_SETTLE = 0


#: ``QueryPlanner(..., graph="auto")`` prepares the graph for at least this many queries.
GRAPH_MIN_QUERIES = 20


#: The most usable convex vertices the segment graph is built for: by ``graph=True``, or by
#: ``"auto"`` during :meth:`QueryPlanner.plan_many` once the lazy queries have cost as much
#: as the graph is estimated to (above :data:`GRAPH_MAX_KEPT` it is never built up front).
GRAPH_HARD_MAX = 20000

#: Vertices of the sample whose graph is timed to estimate the whole graph's preparation
#: (pairs scale as the square of the vertices).
GRAPH_SAMPLE = 400


def _segment_graph(st):
    """The free tangent segments between the kept vertices: (i, j, length) arrays, i < j
    (every pair tested once, compiled: :func:`gwac.planning._graph_kernels._segment_graph`)."""
    from ._graph_kernels import _segment_graph as kernel

    p = st.packed
    return kernel(st.VX, st.VY, st.VNB, p.V, p.off, p.bbox, float(st.tol), *st.grid_args,
                  st.use_grid, BLOCKER_CACHE)


def _point_edges(st, point):
    """The free segments from ``point`` to the kept vertices that are tangent at the
    vertex: (kept indices, lengths)."""
    from ._graph_kernels import _point_edges as kernel

    p = st.packed
    return kernel(float(point[0]), float(point[1]), st.VX, st.VY, st.VNB, p.V, p.off,
                  p.bbox, float(st.tol), *st.grid_args, st.use_grid, BLOCKER_CACHE)


def _csr(m, I, J, W):
    """The symmetric adjacency of the edges (I, J, W) of m nodes: (indptr, indices,
    weights)."""
    src, dst, w = np.concatenate([I, J]), np.concatenate([J, I]), np.concatenate([W, W])
    order = np.argsort(src, kind="stable")
    indptr = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=m), out=indptr[1:])
    return indptr, np.ascontiguousarray(dst[order]), np.ascontiguousarray(w[order])


def graph_pays(n_kept: int, n_queries: int | None) -> bool:
    """Whether ``graph="auto"`` prepares the segment graph: at most
    :data:`GRAPH_MAX_KEPT` usable convex vertices and at least :data:`GRAPH_MIN_QUERIES`
    queries (an unknown number, None, counts as enough).

    Parameters
    ----------
    n_kept : int
        The scene's usable convex vertices (:attr:`QueryPlanner.n_kept`).
    n_queries : int or None
        How many queries will be asked.

    Returns
    -------
    bool

    Examples
    --------
    >>> graph_pays(3000, 50), graph_pays(3000, 5), graph_pays(GRAPH_MAX_KEPT + 1, 10**6)
    (True, False, False)
    """
    return n_kept <= GRAPH_MAX_KEPT and (n_queries is None or n_queries >= GRAPH_MIN_QUERIES)


class QueryPlanner:
    """The exact planner of one scene, prepared once for many start/goal queries.

    Parameters
    ----------
    scenario : Scenario or Problem
        The scene (its robot's start and goal are not used; a scenario is prepared first).
    graph : {False, True, "auto"}, optional
        True: also prepare the graph of free tangent segments between the usable convex
        vertices (every pair tested once, up to :data:`GRAPH_HARD_MAX` of them: more is
        an :class:`~gwac.errors.OptionError`). A query then runs the exact planner's lazy
        A* for at most :data:`LAZY_SETTLE` settled nodes and, when that has not reached
        the goal, A* on the graph plus the free tangent segments of its start and goal
        (mazes: long corridors, where the Euclidean heuristic of the lazy A* does not
        help). Answers found on the graph have the same length (to rounding) as the
        exact planner's; where two paths are equally short they may take the other one.
        ``"auto"``: the graph up front when :func:`graph_pays` (``n_kept``,
        ``n_queries``); else :meth:`plan_many` builds it once its lazy queries have taken
        as long as :meth:`graph_estimate_s` (up to :data:`GRAPH_HARD_MAX` vertices).
        Default False: every query is the exact planner's lazy A*.
    n_queries : int, optional
        How many queries will be asked (for ``graph="auto"``; None: unknown, as many).

    Attributes
    ----------
    problem : Problem
        The prepared scene.
    prepare_time_s : float
        Wall time of the preparation (packing, grid, neighbours, usable convex vertices,
        and the graph when there is one).
    graph_time_s : float
        The part of it spent on the graph (0 without one).

    Examples
    --------
    >>> import gwac
    >>> scn = gwac.load_scenario("fig5")
    >>> qp = QueryPlanner(scn)
    >>> r = qp.plan(scn.robot.start, scn.robot.goal)
    >>> r.vertices == gwac.plan(scn, "exact").vertices
    True
    >>> qg = QueryPlanner(scn, graph="auto", n_queries=100)
    >>> qg.uses_graph, round(qg.plan(scn.robot.start, scn.robot.goal).length - r.length, 9)
    (True, 0.0)
    """

    def __init__(self, scenario: Scenario | Problem, graph: bool | str = False,
                 n_queries: int | None = None):
        if graph not in (True, False, "auto"):
            raise OptionError(f"graph: expected True, False or 'auto', got {graph!r}")
        t0 = time.perf_counter()
        self.problem = prepare(scenario)
        p = self.problem
        self._static = _prepare_static(p.polygons, p.world, packed=p.packed)
        self._vertices = p.packed.V
        kept = len(self._static.vidx)
        late = graph == "auto" and kept <= GRAPH_HARD_MAX
        if graph == "auto":
            graph = graph_pays(kept, n_queries)
        if graph and kept > GRAPH_HARD_MAX:
            raise OptionError(f"{kept} usable convex vertices, more than {GRAPH_HARD_MAX} for "
                              f"the segment graph (it tests all their pairs)")
        # load the compiled search once, here, so that no query's time includes it
        corner = np.asarray(p.world[:2], dtype=float)
        _search(self._static, corner, corner, np.ones(2, dtype=bool))
        self._graph = None
        self.graph_time_s = 0.0
        #: lazy queries answered before the graph was built (0: built up front; None: not)
        self.graph_after: int | None = None
        self._late = late and not graph
        if graph:
            self._build_graph()
            self.graph_after = 0
        self.prepare_time_s = time.perf_counter() - t0

    def _build_graph(self) -> None:
        t1 = time.perf_counter()
        I, J, W = _segment_graph(self._static)
        self._graph = (I, J, W)
        self._csr = _csr(self.n_kept, I, J, W)
        self.graph_time_s = time.perf_counter() - t1
        corner = np.asarray(self.problem.world[:2], dtype=float)
        self._on_graph(corner, corner)  # load the graph kernels (outside query times)

    def graph_estimate_s(self) -> float:
        """Estimated preparation time of the segment graph, s: the graph of an evenly spread
        sample of :data:`GRAPH_SAMPLE` usable convex vertices is built and timed, and the
        time scaled by the number of pairs.

        Returns
        -------
        float
        """
        st = self._static
        k = self.n_kept
        if k < 2:
            return 0.0
        m = min(k, GRAPH_SAMPLE)
        sel = np.unique(np.linspace(0, k - 1, m).astype(np.int64))
        from ._graph_kernels import _segment_graph as kernel

        p = st.packed
        args = (np.ascontiguousarray(st.VX[sel]), np.ascontiguousarray(st.VY[sel]),
                np.ascontiguousarray(st.VNB[sel]), p.V, p.off, p.bbox, float(st.tol),
                *st.grid_args, st.use_grid, BLOCKER_CACHE)
        kernel(*args)  # compiled before it is timed
        t0 = time.perf_counter()
        kernel(*args)
        dt = time.perf_counter() - t0
        return dt * (k * (k - 1)) / max(len(sel) * (len(sel) - 1), 1)

    @property
    def n_vertices(self) -> int:
        """N, the number of enlarged obstacle vertices (start is node N+1, goal N+2)."""
        return len(self._vertices)

    @property
    def n_kept(self) -> int:
        """How many vertices can be path vertices (usable and convex)."""
        return len(self._static.vidx)

    @property
    def uses_graph(self) -> bool:
        """Whether the segment graph is prepared (``graph=True``, or ``"auto"`` chose it)."""
        return self._graph is not None

    def endpoints_usable(self, start, goal) -> tuple[bool, bool]:
        """Whether ``start`` and ``goal`` are usable nodes (in the closed world, not strictly
        inside an enlarged obstacle).

        Parameters
        ----------
        start, goal : array_like, shape (2,)
            The two points.

        Returns
        -------
        (bool, bool)
        """
        ok = _ends_usable(self._static, start, goal)
        return bool(ok[0]), bool(ok[1])

    def plan(self, start, goal) -> PlanResult:
        """The exact shortest path from ``start`` to ``goal``.

        Parameters
        ----------
        start, goal : array_like, shape (2,)
            World coordinates.

        Returns
        -------
        PlanResult
            Method ``exact``; status ``ok``, ``no_path``, ``invalid_start`` or
            ``invalid_goal`` (a point strictly inside an enlarged obstacle or outside the
            world; the start is checked first). ``vertices`` are in the paper's numbering
            of the scene (start N+1, goal N+2); ``compute_time_s`` is this query's wall
            time; ``problem`` is the scene's with the robot's start and goal replaced.
        """
        t0 = time.perf_counter()
        start = np.asarray(start, dtype=float).reshape(2)
        goal = np.asarray(goal, dtype=float).reshape(2)
        ok = _ends_usable(self._static, start, goal)
        if not ok[0]:
            status, length, nodes = PlanStatus.INVALID_START, math.inf, []
        elif not ok[1]:
            status, length, nodes = PlanStatus.INVALID_GOAL, math.inf, []
        else:
            if self._graph is None:
                found, _ = _search(self._static, start, goal, ok)
            else:
                found = self._lazy(start, goal, LAZY_SETTLE) if LAZY_SETTLE > 0 else None
                if found is None:
                    found = self._on_graph(start, goal)
            length, nodes = found
            status = PlanStatus.OK if nodes else PlanStatus.NO_PATH
        coords = np.concatenate([self._vertices, [start, goal]]) if nodes else self._vertices
        dt = time.perf_counter() - t0
        return result_from_nodes(coords, "exact", status, nodes, length, dt,
                                 problem=self.problem.with_ends(start, goal))

    def plan_many(self, queries: Iterable, progress: Callable[[int], Any] | None = None,
                  ) -> list[PlanResult]:
        """:meth:`plan` for each query, in order.

        Parameters
        ----------
        queries : iterable of Query or of (start, goal)
            The queries.
        progress : callable, optional
            Called as ``progress(done)`` after each query.

        Returns
        -------
        list of PlanResult
        """
        queries = list(queries)
        out = []
        # graph="auto" without the graph up front (a big scene, or few queries): build it once
        # the lazy queries have cost as much as it is estimated to (so the whole never costs
        # more than about twice what the better choice in hindsight would have)
        budget = self.graph_estimate_s() if self._late and len(queries) > 1 else math.inf
        spent = 0.0
        for i, q in enumerate(queries):
            start, goal = (q.start, q.goal) if isinstance(q, Query) else q
            r = self.plan(start, goal)
            out.append(r)
            if self._graph is None and self._late:
                spent += r.compute_time_s
                if spent >= budget and i + 1 < len(queries):
                    self._build_graph()
                    self.graph_after = i + 1
            if progress is not None:
                progress(len(out))
        return out

    @property
    def n_graph_edges(self) -> int | None:
        """Free tangent segments between usable convex vertices (None: no graph)."""
        return None if self._graph is None else len(self._graph[0])

    def _lazy(self, start, goal, budget):
        """The exact planner's lazy A* (:func:`gwac.planning.exact._astar`) for at most
        ``budget`` settled nodes, without its walled-in-goal check (the graph finds that
        as fast): (length, nodes), or None when it gave up."""
        st = self._static
        p = st.packed
        m = len(st.vidx) + 2
        X = np.concatenate([st.VX, [start[0], goal[0]]])
        Y = np.concatenate([st.VY, [start[1], goal[1]]])
        isv = np.zeros(m, dtype=np.bool_)
        isv[: m - 2] = True
        nb = np.zeros((m, 4))
        nb[: m - 2] = st.VNB
        L, pred, _, exhausted = _astar(X, Y, isv, nb, m - 2, m - 1, p.V, p.off, p.bbox,
                                       float(st.tol), *st.grid_args, st.use_grid,
                                       min(m + 1, int(budget)), BLOCKER_CACHE)
        if not np.isfinite(L):
            return (math.inf, []) if exhausted else None
        return self._finish(pred, m - 2, np.concatenate([self._vertices, [start, goal]]))

    def _finish(self, pred, s, coords):
        """The path to the goal s + 1 from the start s through the kept vertices, from
        the predecessors ``pred``: (length, nodes in the paper's numbering)."""
        st = self._static
        path = [s + 1]
        while path[-1] != s:
            path.append(int(pred[path[-1]]))
        M = len(self._vertices)
        nodes = [int(st.vidx[k]) if k < s else M + (k - s) for k in path[::-1]]
        pts = coords[nodes]
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))), nodes

    def _on_graph(self, start, goal):
        """A* over the prepared graph plus the free tangent segments of start and goal:
        (length, nodes in the paper's numbering)."""
        from ..geometry.predicates import segments_free
        from ._graph_kernels import _graph_astar

        st = self._static
        m = len(st.vidx)
        js, ws = _point_edges(st, start)
        jg, wg = _point_edges(st, goal)
        gw = np.full(m, np.inf)
        gw[jg] = wg
        direct = math.inf
        if segments_free(start[None], goal[None], st.packed, st.tol)[0]:
            direct = max(float(np.hypot(*(goal - start))), 1e-300)
        X = np.concatenate([st.VX, [start[0], goal[0]]])
        Y = np.concatenate([st.VY, [start[1], goal[1]]])
        dist, pred = _graph_astar(*self._csr, X, Y, js, ws, gw, direct)
        if not np.isfinite(dist):
            return math.inf, []
        return self._finish(pred, m, np.concatenate([self._vertices, [start, goal]]))


@dataclass(frozen=True)
class Query:
    """One start/goal pair of a query file.

    Attributes
    ----------
    start, goal : tuple of float
        World coordinates.
    optimal : float or None
        The ``.scen`` file's optimal octile length in metres (None for a CSV).
    line : int
        The 1-based line of the file it came from.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    optimal: float | None = None
    line: int = 0


def _fail(path, line: int, problem: str) -> ScenarioError:
    return ScenarioError(problem, field=f"line {line}", source=str(path))


def _number(path, n: int, text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise _fail(path, n, f"{what}: expected a number, got {text.strip()!r}") from None
    if not math.isfinite(v):
        raise _fail(path, n, f"{what}: expected a finite number, got {text.strip()!r}")
    return v


def _read_csv(path, lines: list[str]) -> list[Query]:
    rows = [(n, line) for n, line in enumerate(lines, 1) if line.strip()]
    if not rows:
        raise ScenarioError("empty query file (expected a header sx,sy,gx,gy)",
                            source=str(path))
    n0, header = rows[0]
    names = [h.strip().lower() for h in next(csv.reader([header]))]
    missing = [c for c in ("sx", "sy", "gx", "gy") if c not in names]
    if missing:
        raise _fail(path, n0, f"header must name the columns sx,sy,gx,gy "
                              f"(missing {','.join(missing)}; got {header.strip()!r})")
    col = [names.index(c) for c in ("sx", "sy", "gx", "gy")]
    out = []
    for n, line in rows[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(names):
            raise _fail(path, n, f"expected {len(names)} values like the header, "
                                 f"got {len(cells)}")
        sx, sy, gx, gy = (_number(path, n, cells[i], names[i]) for i in col)
        out.append(Query((sx, sy), (gx, gy), None, n))
    return out


def _read_scen(path, lines: list[str], world) -> list[Query]:
    xmin, ymin, xmax, ymax = (float(v) for v in world)
    out = []
    for n, line in enumerate(lines, 1):
        text = line.strip()
        if not text or (n == 1 and text.lower().startswith("version")):
            continue
        f = text.split("\t") if "\t" in text else text.split()
        if len(f) != 9:
            raise _fail(path, n, f"expected 9 fields (bucket, map, width, height, start x, "
                                 f"start y, goal x, goal y, optimal length), got {len(f)}")
        try:
            w, h, sc, sr, gc, gr = (int(v) for v in f[2:8])
        except ValueError:
            raise _fail(path, n, "map width, height and the four cell coordinates must be "
                                 "whole numbers") from None
        opt = _number(path, n, f[8], "optimal length")
        if w <= 0 or h <= 0:
            raise _fail(path, n, f"map size must be positive (got {w} x {h})")
        for c, r, what in ((sc, sr, "start"), (gc, gr, "goal")):
            if not (0 <= c < w and 0 <= r < h):
                raise _fail(path, n, f"{what} cell ({c}, {r}) is outside the {w} x {h} map")
        R = (xmax - xmin) / w
        if abs(h * R - (ymax - ymin)) > 1e-6 * max(ymax - ymin, 1e-300):
            raise _fail(path, n, f"a {w} x {h} map does not fit the scene's world "
                                 f"{xmax - xmin:g} x {ymax - ymin:g} (cells would not be "
                                 f"square)")
        start = (xmin + (sc + 0.5) * R, ymin + (h - sr - 0.5) * R)
        goal = (xmin + (gc + 0.5) * R, ymin + (h - gr - 0.5) * R)
        out.append(Query(start, goal, opt * R, n))
    return out


def read_queries(path: str | Path, world: Sequence[float]) -> list[Query]:
    """The queries of a query file.

    Parameters
    ----------
    path : str or Path
        A CSV with a header naming the columns ``sx,sy,gx,gy`` (world coordinates; other
        columns are ignored), or a MovingAI ``.scen`` (``version 1``, then per line
        bucket, map, map width, map height, start column, start row, goal column, goal
        row, optimal octile length, tab-separated).
    world : (xmin, ymin, xmax, ymax)
        The scene's world. A ``.scen`` cell (column c, row r) of a map of W x H cells
        becomes its centre with the grid importer's convention: R = world width / W,
        ``x = xmin + (c + 0.5) R``, ``y = ymin + (H - r - 0.5) R`` (row 0 is the top row),
        and the optimal length is multiplied by R.

    Returns
    -------
    list of Query
        In file order.

    Raises
    ------
    ScenarioError
        For an unreadable file or a bad line (the message names the file and the line).

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = os.path.join(d, "q.csv")
    ...     _ = open(f, "w").write("sx,sy,gx,gy\\n1,2,3,4\\n")
    ...     read_queries(f, (0, 0, 10, 10))[0].goal
    (3.0, 4.0)
    """
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ScenarioError("no such file", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read ({getattr(exc, 'strerror', None) or exc})",
                            source=str(path)) from None
    lines = text.splitlines()
    queries = (_read_scen(path, lines, world) if str(path).lower().endswith(".scen")
               else _read_csv(path, lines))
    if not queries:
        raise ScenarioError("no queries in the file", source=str(path))
    return queries


def query_rows(queries: Sequence[Query], results: Sequence[PlanResult]) -> list[dict]:
    """The rows of a results file: one dict per query, in order.

    Parameters
    ----------
    queries : sequence of Query
        As :func:`read_queries` returns them.
    results : sequence of PlanResult
        One per query (:meth:`QueryPlanner.plan_many`).

    Returns
    -------
    list of dict
        ``start``, ``goal`` ([x, y]), ``status``, ``length`` (None when there is no path),
        ``path`` ([[x, y], ...]), ``compute_time_s``; when a query has an ``optimal``
        length (a ``.scen``) also ``optimal_octile`` and ``ratio`` (length over it; None
        without a path or for a zero optimum).
    """
    rows = []
    for q, r in zip(queries, results, strict=True):
        length = float(r.length) if r.ok else None
        row: dict[str, Any] = {
            "start": [float(v) for v in q.start], "goal": [float(v) for v in q.goal],
            "status": r.status.value, "length": length,
            "path": np.asarray(r.path, dtype=float).tolist(),
            "compute_time_s": float(r.compute_time_s),
        }
        if q.optimal is not None:
            row["optimal_octile"] = float(q.optimal)
            row["ratio"] = (length / q.optimal if length is not None and q.optimal > 0
                            else None)
        rows.append(row)
    return rows
