"""``plan(scenario, method)``: the global (static) planner of a scenario, ``ga`` or
``exact``."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from .._rng import Seed, normalize_seed
from ..errors import OptionError
from ..scenario.models import GAConfig, Scenario
from ..scenario.problem import Problem, prepare
from .exact import plan_exact, plan_exact_scenario
from .ga.planner import check_budget, plan_ga
from .result import METHODS, PlanResult
from .visibility import VisibilityGraph, build_visibility

__all__ = ["plan"]


def plan(
    scenario: Scenario | Problem,
    method: str | None = None,
    *,
    seed: Seed = None,
    ga: GAConfig | None = None,
    graph: VisibilityGraph | None = None,
    progress: Any = None,
    time_budget_s: float | None = None,
    budget_from: float | None = None,
) -> PlanResult:
    """Plan the global (static) path of a scenario.

    Parameters
    ----------
    scenario : Scenario or Problem
        What to plan (a scenario is prepared first: :func:`gwac.scenario.prepare`).
    method : {"ga", "exact"}, optional
        None means the scenario's ``planner.method``.
    seed : int, numpy.random.Generator or None, optional
        GA seed; None means the scenario's ``planner.seed``.
    ga : GAConfig, optional
        GA settings; None means the scenario's ``planner.ga``.
    graph : VisibilityGraph, optional
        A prebuilt graph of the scenario (saves rebuilding it). Without one, the exact method
        builds no matrices (:func:`plan_exact_scenario`); the GA builds the graph.
    progress : callable, optional
        Called by the GA as ``progress(generation, best_fitness)`` after each generation.
    time_budget_s : float, optional
        The GA's time budget: wall seconds for this call (>= 0), building the graph
        included; the GA stops once it is spent and returns its best path so far, with
        ``extra["stopped"] == "budget"`` (:func:`gwac.planning.plan_ga`). The exact planner
        has no budget: it checks the value and ignores it. None (default): no budget.
    budget_from : float, optional
        The ``time.perf_counter()`` instant the budget counts from (default: this call), for
        a caller that built ``graph`` itself and wants that counted too.

    Returns
    -------
    PlanResult
        Its ``status`` says whether a path was found; planning never raises for an
        unreachable goal. Its ``problem`` is the prepared problem.

    Raises
    ------
    OptionError
        An unknown method, or ``time_budget_s`` not a number >= 0.

    Examples
    --------
    >>> import gwac
    >>> r = plan(gwac.load_scenario("fig5"), "ga", seed=1)
    >>> r.status.value, r.vertices, round(r.length, 4)
    ('ok', (9, 10), 183.9837)
    """
    called = time.perf_counter() if budget_from is None else float(budget_from)
    budget = check_budget(time_budget_s)
    problem = prepare(scenario)
    scn = problem.scenario
    method = method or scn.planner.method
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
    if method == "exact":
        result = plan_exact(graph) if graph is not None else plan_exact_scenario(problem)
        return result if result.problem is problem else replace(result, problem=problem)
    graph = graph if graph is not None else build_visibility(problem)
    # the GA gets what is left of the budget once the graph is built
    left = None if budget is None else max(0.0, budget - (time.perf_counter() - called))
    result = plan_ga(
        graph,
        ga if ga is not None else scn.planner.ga,
        seed=normalize_seed(seed, scn.planner.seed),
        progress=progress,
        time_budget_s=left,
    )
    if budget is not None:  # the budget asked for, not what was left of it
        result = replace(result, extra={**result.extra, "time_budget_s": budget})
    return result if result.problem is problem else replace(result, problem=problem)
