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
from typing import Any

import numpy as np

from ..._rng import Seed, normalize_seed, seed_label
from ...errors import OptionError
from ...scenario.models import GAConfig
from ..result import PlanResult, PlanStatus, result_from_nodes
from ..visibility import VisibilityGraph, build_visibility_from
from .evolve import _evolve
from .operators import (
    _N_COUNTS,
    _UNKNOWN,
    OPERATOR_COUNTS,
    _crossover,
    _fitness,
    _get_detour,
    _init_population,
    _invert_block,
    _invert_genes,
    _mutate,
    _random_chromosome,
    _repair,
)

__all__ = ["plan_ga", "GAProblem", "penalty", "check_budget", "OPERATOR_COUNTS",
           "STOP_REASONS"]


def penalty(graph: VisibilityGraph) -> float:
    """The infeasibility penalty ``pi = (N + 2) * D`` of eq. 3.

    ``D`` is the largest distance between any two nodes of the graph (feasible or not), so
    that ``pi`` exceeds the length of every feasible path (at most N + 1 segments). ``D`` is
    taken as at least 1, so that the penalty stays positive in degenerate scenes (all nodes
    at one point).

    Parameters
    ----------
    graph : VisibilityGraph
        Its nodes (all of them, start and goal included) and ``n_vertices`` (N).

    Returns
    -------
    float
    """
    nodes = np.asarray(graph.nodes, dtype=float)
    diff = nodes[:, None, :] - nodes[None, :, :]
    D = float(np.hypot(diff[..., 0], diff[..., 1]).max()) if len(nodes) else 0.0
    return (graph.n_vertices + 2) * max(D, 1.0)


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
        """(fitness, feasible) of a chromosome.

        Parameters
        ----------
        chrom : list of int
            0-based nodes, start first, goal last.

        Returns
        -------
        fitness : float
            The path length ``E_f`` when feasible, else ``pi + gamma + beta`` (eqs. 2, 3).
        feasible : bool
            True when every segment is collision-free (``A >= 0``).
        """
        f, ok = _fitness(self._arr(chrom), len(chrom), self.A, self.B, self.pi)
        return float(f), bool(ok)

    def is_valid(self, chrom) -> bool:
        """Start first, goal last, distinct usable vertices in between.

        Parameters
        ----------
        chrom : sequence of int
            0-based nodes.

        Returns
        -------
        bool
            True when ``chrom`` is a chromosome of this graph (feasible or not); start and
            goal may not appear in between.
        """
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
        """A chromosome of the initial population (III.A.c).

        Parameters
        ----------
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        list of int
            Start, a random number k >= 1 of distinct usable vertices drawn at random (in
            the order drawn), goal; just ``[start, goal]`` when no vertex is usable.
        """
        out = np.empty(self.n + 2, dtype=np.int64)
        scratch = np.empty(len(self.genes) + 1, dtype=np.int64)
        ln = _random_chromosome(out, self.genes, self.start, self.goal, rng, scratch)
        return out[:ln].tolist()

    def crossover(self, a, b, rng: np.random.Generator) -> tuple[list[int], list[int]]:
        """Two-point crossover; duplicates are kept at their first occurrence.

        Parameters
        ----------
        a, b : list of int
            The parents: 0-based nodes, start first, goal last.
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        tuple of list of int
            The two children ``a[:p1] + b[q1:q2] + a[p2:]`` and ``b[:q1] + a[p1:p2] + b[q2:]``,
            with cut points ``1 <= p1 <= p2 <= len(a) - 1`` and ``1 <= q1 <= q2 <= len(b) - 1``
            drawn independently in each parent.
        """
        M = self.n + 2
        c1, c2 = np.empty(M, dtype=np.int64), np.empty(M, dtype=np.int64)
        tmp = np.empty(2 * M + 2, dtype=np.int64)
        seen = np.zeros(self.n, dtype=np.int64)
        l1, l2, _ = _crossover(self._arr(a), len(a), self._arr(b), len(b), c1, c2, tmp, seen,
                               1, rng)
        return c1[:l1].tolist(), c2[:l2].tolist()

    def mutate(self, a, rng: np.random.Generator) -> list[int] | None:
        """Replace, insert or delete a gene (None when none is possible).

        Parameters
        ----------
        a : list of int
            The parent: 0-based nodes, start first, goal last.
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        list of int or None
            The child: an intermediate gene replaced by a usable vertex not in ``a``, such a
            vertex inserted between start and goal, or an intermediate gene deleted (one of
            the three, uniformly among those possible); None when ``a`` has no intermediate
            gene and every usable vertex is in it.
        """
        out = np.empty(self.n + 2, dtype=np.int64)
        mark = np.zeros(self.n, dtype=np.int64)
        ln = _mutate(self._arr(a), len(a), out, self.genes, mark, 1, rng)
        return out[:ln].tolist() if ln else None

    def invert_genes(self, a, rng: np.random.Generator) -> list[int] | None:
        """Swap two intermediate genes (None with fewer than two).

        Parameters
        ----------
        a : list of int
            The parent: 0-based nodes, start first, goal last.
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        list of int or None
            The child, two distinct intermediate positions (drawn uniformly) swapped.
        """
        out = np.empty(self.n + 2, dtype=np.int64)
        ln = _invert_genes(self._arr(a), len(a), out, rng)
        return out[:ln].tolist() if ln else None

    def invert_block(self, a, rng: np.random.Generator) -> list[int] | None:
        """Reverse a block of intermediate genes (None with fewer than two).

        Parameters
        ----------
        a : list of int
            The parent: 0-based nodes, start first, goal last.
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        list of int or None
            The child, the genes from one to another of two distinct intermediate positions
            (drawn uniformly, both included) in reverse order.
        """
        out = np.empty(self.n + 2, dtype=np.int64)
        ln = _invert_block(self._arr(a), len(a), out, rng)
        return out[:ln].tolist() if ln else None

    def detour(self, u: int, v: int) -> tuple[list[int], int]:
        """The repair detour of segment (u, v) and the widening level used (3: none).

        Computed once per unordered pair and cached (until :meth:`reset_cache`).

        Parameters
        ----------
        u, v : int
            0-based nodes, the segment's ends.

        Returns
        -------
        detour : list of int
            The shortest feasible path from ``u`` to ``v`` (both included) over the level's
            candidate vertices; empty when there is none at any level.
        level : int
            0: the vertices of the obstacles the segment enters; 1: also those of the ends'
            obstacles and of every obstacle with a vertex within half the segment's length
            of it; 2: every vertex; 3: no detour.
        """
        self.buf, o, ln, lvl = _get_detour(
            int(u), int(v), self.A, self.nodes, self.obstacle, self.n_vertices, self.V,
            self.off, self.bb, self.tol, self.cache_off, self.cache_len, self.cache_lvl,
            self.buf, self.used, self.counts)
        if ln == 0:
            return [], int(lvl)
        d = self.buf[o: o + ln].tolist()
        return (d if u < v else d[::-1]), int(lvl)

    def repair(self, a, rng: np.random.Generator) -> tuple[list[int] | None, int]:
        """Repair one random infeasible segment: (child or None, segment position or -1).

        Parameters
        ----------
        a : list of int
            The parent: 0-based nodes, start first, goal last.
        rng : numpy.random.Generator
            Drawn from (and so advanced).

        Returns
        -------
        child : list of int or None
            ``a`` with the chosen segment replaced by its :meth:`detour` (loops it closes cut
            out); None when ``a`` is feasible or the segment has no detour.
        segment : int
            Position ``t`` of the chosen segment ``(a[t], a[t + 1])``, drawn uniformly among
            the infeasible ones; -1 when ``a`` is feasible.
        """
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


#: The kernel variant used (bit flags), for measuring the deviations from a literal reading
#: of Fig. 7: bit 0 set (used): mutation, repair and inversion take their individuals from the
#: pool as it stands (parents and the children made so far this generation; repair among its
#: infeasible members, its own still-infeasible children included); clear: from the parents
#: P(t) only. Bit 1 set: the next generation is the best N with duplicates allowed (clear,
#: used: the best N distinct chromosomes). ``benchmarks/ga.py --variant`` measures the others
#: through :func:`plan_ga`'s ``variant`` argument.
DEFAULT_VARIANT = 1


def _warm_up() -> None:
    """Load the compiled kernels once per process (kept out of ``compute_time_s``)."""
    global _warm
    if _warm:
        return
    square = np.array([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])
    g = build_visibility_from([square], (1.0, 1.0), (9.0, 9.0), (0.0, 0.0, 10.0, 10.0))
    _run(GAProblem(g), GAConfig(population=4, generations=2), 0, None)
    _warm = True


#: With a time budget the generations run in chunks, the clock read between them: a chunk
#: lasts at most this share of the budget, or :data:`CHECK_EVERY_S`, whichever is smaller
#: (sized from the measured seconds per generation, starting at one generation and growing
#: at most :data:`CHUNK_GROWTH` times per chunk).
CHECK_SHARE = 1 / 20
#: The longest a chunk lasts between two looks at the clock, s.
CHECK_EVERY_S = 0.05
#: A chunk is at most this many times the previous one.
CHUNK_GROWTH = 4

#: The words of ``extra["stopped"]``: all generations run, a stall stop, the time budget.
STOP_REASONS = ("generations", "stall", "budget")


def check_budget(time_budget_s: Any, name: str = "time_budget_s") -> float | None:
    """A time budget checked: None, or a number of seconds >= 0 (``inf``: no limit).

    Parameters
    ----------
    time_budget_s : float or None
        The value to check.
    name : str, optional
        The option's name in the message.

    Returns
    -------
    float or None
        ``float(time_budget_s)``, or None.

    Raises
    ------
    OptionError
        Not a number (a bool is not), NaN or negative.

    Examples
    --------
    >>> check_budget(2), check_budget(None)
    (2.0, None)
    >>> check_budget(-1)
    Traceback (most recent call last):
    ...
    gwac.errors.OptionError: time_budget_s: must be a number of seconds >= 0 (got -1)
    """
    if time_budget_s is None:
        return None
    ok = isinstance(time_budget_s, (int, float, np.integer, np.floating)) and not isinstance(
        time_budget_s, (bool, np.bool_))
    if not ok or math.isnan(time_budget_s) or time_budget_s < 0:
        got = f"{float(time_budget_s):g}" if ok else repr(time_budget_s)
        raise OptionError(f"{name}: must be a number of seconds >= 0 (got {got})")
    return float(time_budget_s)


def _run(prob: GAProblem, config: GAConfig, seed: int | np.random.Generator,
         progress, variant: int = DEFAULT_VARIANT,
         deadline: tuple[float, float] | None = None) -> dict[str, Any]:
    """Evolve; ``deadline`` (``perf_counter`` time to stop by, seconds between two looks at
    the clock) or None for no time budget."""
    rng = np.random.default_rng(seed)  # a Generator is used as it is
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

    def evolve(n_gens: int) -> None:
        prob.buf = _evolve(
            rng, n_gens, state, hist_min, hist_mean, stall, P, plen, fit, feas, rates,
            prob.genes, prob.A, prob.B, prob.pi, prob.nodes, prob.obstacle, prob.n_vertices,
            prob.V, prob.off, prob.bb, prob.tol, prob.cache_off, prob.cache_len,
            prob.cache_lvl, prob.buf, prob.used, prob.counts, variant)
        if progress is not None:
            progress(int(state[0]), float(fit[0]))

    if deadline is None:
        # Passing the Generator into compiled code costs ~0.1 ms, so without a progress
        # callback all generations run in one call.
        chunk = 1 if progress is not None else G
        while state[0] < G and not state[3]:
            evolve(chunk)
    else:
        # The same generations (one Generator, drawn in the same order) in chunks, the clock
        # read between them; a progress callback keeps chunks of one generation.
        stop_at, every = deadline
        chunk = 1
        now = time.perf_counter()
        while state[0] < G and not state[3] and now < stop_at:
            done = int(state[0])
            evolve(min(chunk, G - done))
            then, now = now, time.perf_counter()
            ran = int(state[0]) - done
            if progress is None and ran > 0:
                per_gen = max((now - then) / ran, 1e-9)
                room = min(every, stop_at - now)
                chunk = max(1, min(CHUNK_GROWTH * chunk, int(room / per_gen)))
    gen = int(state[0])
    best_gen = int(state[1])
    first_feasible = None if state[2] < 0 else int(state[2])
    hist_min = hist_min[: gen + 1].tolist()
    hist_mean = hist_mean[: gen + 1].tolist()
    i = int(np.argmin(fit))
    stopped = "stall" if state[3] else ("generations" if gen >= G else "budget")
    return {
        "chromosome": P[i, : plen[i]].tolist(),
        "fitness": float(fit[i]),
        "feasible": bool(feas[i]),
        "history": {"min": hist_min, "mean": hist_mean},
        "first_feasible_generation": first_feasible,
        "best_generation": best_gen,
        "generations_run": gen,
        "stopped": stopped,
    }


def plan_ga(graph: VisibilityGraph, config: GAConfig, seed: Seed = 0,
            progress=None, *, variant: int = DEFAULT_VARIANT,
            time_budget_s: float | None = None) -> PlanResult:
    """Plan with the paper's genetic algorithm.

    Parameters
    ----------
    graph : VisibilityGraph
        The scene's nodes and matrices A, B.
    config : GAConfig
        Population, generations, optional stall limit and the operator rates.
    seed : int, numpy.random.Generator or None
        Seed of the one ``numpy.random.Generator`` all random choices draw from (or that
        Generator itself; None means 0).
    progress : callable, optional
        ``progress(generation, best_fitness)``, called after each generation.
    variant : int
        Kernel variant bits (:data:`DEFAULT_VARIANT`, the one used; others for benchmarks).
    time_budget_s : float, optional
        Wall seconds for this call (>= 0; ``inf`` for no limit). The clock starts when the
        call starts (the first call in a process loads the compiled code within it, then
        the arrays are prepared and the initial population drawn); the GA stops evolving
        once the budget is spent and returns the best chromosome so far, which may be the
        initial population's best (``generations_run`` 0). The clock is read between chunks
        of generations (at most 1/20 of the budget or 50 ms apart, or one generation when a
        generation takes longer), so the call may overrun the budget by about that much.
        Until the budget stops it, a run gives exactly the generations and result it gives
        without one. None (default): no budget.

    Returns
    -------
    PlanResult
        ``status`` ``ok`` with the best feasible chromosome, or ``infeasible`` with the best
        infeasible one (``length`` is then ``inf``). ``extra`` holds ``history`` (``min`` and
        ``mean`` fitness of the population per generation, index 0 being the initial
        population; infeasible fitness values include the penalty), ``penalty``,
        ``first_feasible_generation`` (None if never), ``best_generation``,
        ``generations_run``, ``stopped`` (why the GA stopped, one of
        :data:`STOP_REASONS`: ``generations`` all of them run, ``stall`` the stall stop,
        ``budget`` the time budget), ``time_budget_s`` (None without one), ``seed`` and
        ``operator_counts``.

    Raises
    ------
    OptionError
        ``time_budget_s`` not a number >= 0 (:func:`check_budget`).

    Examples
    --------
    >>> from gwac.scenario import GAConfig, load_scenario
    >>> from gwac.planning import build_visibility
    >>> r = plan_ga(build_visibility(load_scenario("fig5")), GAConfig(), seed=1)
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    budget = check_budget(time_budget_s)
    called = time.perf_counter()
    _warm_up()
    t0 = time.perf_counter()
    prob = GAProblem(graph)
    seed = normalize_seed(seed)
    deadline = None
    if budget is not None:
        deadline = (called + budget, min(CHECK_SHARE * budget, CHECK_EVERY_S))
    out = _run(prob, config, seed, progress, variant, deadline)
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
        stopped=out["stopped"], time_budget_s=budget, seed=seed_label(seed),
        operator_counts=counts, problem=graph.problem,
    )
