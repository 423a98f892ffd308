"""Adapters of ``gwac bench``: one function per planner or on-line strategy, each turning a
run of an experiment into a row of metrics.

An adapter is called as ``adapter(scenario, config, seed, time_limit_s)`` (the scenario
built, the run's :class:`~gwac.bench.experiment.RunConfig`, its seed or None, its limit in
seconds: from the runner, what is left of the run's limit once its scene is built) and
returns a dict of metrics, the columns of the run's ``runs`` row:

* every row: ``status`` (a word of :data:`gwac.bench.ompldb.BENCH_STATUSES`), ``solved``,
  ``time`` (planning seconds; for on-line rows the total decision time), ``path_length``
  and ``length_ratio`` (to the exact optimum of the same scene);
* static rows also ``min_clearance`` (the path's smallest distance to the raw static
  obstacles); peers' rows ``error`` (why gwac refused the peer's path, status
  ``invalid_path``) and their own numbers (``convert_time``; OMPL's ``budget``,
  ``iterations``, ``ompl_seed``, ``ompl_status``: :mod:`gwac.bench.peers.ompl`);
  ``gwac-ga`` rows ``generations_run`` and ``stopped`` (``generations``, ``stall`` or
  ``budget``: its time budget is what the run's limit leaves it, :func:`plan_ga`);
* on-line rows also: ``arrival_time``, ``time_optimal_arrival`` and ``arrival_ratio``
  (:func:`gwac.evaluation.time_optimal_arrival` of the same path with the robot's speed
  limit raised to its top speed ``max_speed``: a lower bound for every strategy, so the ratio
  is >= 1), ``time_optimal_arrival_cruise`` and ``arrival_ratio_cruise`` (the same at the
  cruise speed, as the evaluation module defines it; a robot that accelerates can beat it,
  and it is infinite where no cruise-speed traversal is safe), ``min_clearance``,
  ``avoidable`` / ``unavoidable`` (the audit's contacts), ``waits``, ``accelerations``,
  ``maneuvers`` (counts of those events), ``plan_time`` (the global planner's seconds).

Undefined values are NaN (stored as NULL). Here are ``gwac-exact``, ``gwac-ga``, the peers
(``extremitypathfinder``, ``pyvisgraph``, ``ompl-rrtstar``, ``ompl-bitstar``,
``ompl-prmstar``: :mod:`gwac.bench.peers`, each path checked by gwac) and
``{simulate: gwac | vo | gwac-steer | orca | wait}`` along the global path of any of them.
A peer whose package is not installed is skipped with one line (:func:`skip_reason`), and
so is ``orca`` without ``pyrvo``. The limit is enforced by the runner
(:mod:`gwac.bench.runner`); the GA and OMPL's planners also get a budget from it here, so
that they stop with their best path before the runner's kill.

Examples
--------
>>> from gwac.bench import experiment_from_dict
>>> from gwac.scenario import load_scenario
>>> exp = experiment_from_dict({"experiment": "x", "scenes": [{"generate": "env1",
...     "seeds": [0]}], "runs": [{"planner": "gwac-exact"}, {"planner": "pyvisgraph"}]})
>>> exact, peer = exp.configs
>>> row = adapter_for(exact)(load_scenario("fig5"), exact, None, 60.0)
>>> row["status"], row["solved"], row["length_ratio"]
('ok', True, 1.0)
>>> skip_reason(peer) in (None, 'pyvisgraph: not installed (pip install gwac[peers]); skipped')
True
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..online.kinds import EventKind
from ..planning.planner import plan
from ..planning.result import Method, PlanResult, PlanStatus
from ..scenario.models import Scenario
from ..scenario.problem import Problem, prepare
from .experiment import OMPL_PLANNERS
from .peers import PEERS, path_length, path_problem, peer_module
from .peers import min_clearance as _clearance

__all__ = ["ADAPTERS", "ONLINE_STRATEGIES", "ONLINE_BUDGET_FRACTION", "adapter_for",
           "skip_reason", "plan_exact", "plan_ga", "plan_peer", "simulate_strategy"]

NAN = float("nan")

#: The strategies that :func:`simulate_strategy` drives (:func:`gwac.online.simulate`).
ONLINE_STRATEGIES = ("gwac", "vo", "gwac-steer", "orca", "wait")

#: gwac's own global planners.
_GWAC_GLOBAL = ("gwac-exact", "gwac-ga")

#: The global planners an on-line run may follow here (a peer when it is installed).
_GLOBAL = (*_GWAC_GLOBAL, *PEERS)

#: The share of an on-line run's limit that its global planner gets when it is OMPL's or the
#: GA (less the set-up): the simulation and its audit need the rest.
ONLINE_BUDGET_FRACTION = 0.4


def _ratio(value: float, reference: float) -> float:
    if not (math.isfinite(value) and math.isfinite(reference)) or reference <= 0.0:
        return NAN
    return float(value / reference)


def _static_row(result, optimum: float) -> dict[str, Any]:
    ok = result.status == PlanStatus.OK
    length = float(result.length) if ok else NAN
    clearance = NAN
    if ok and result.problem is not None:
        clearance = _clearance(result.problem, result.path)
    return {"status": str(result.status.value), "solved": bool(ok),
            "time": float(result.compute_time_s), "path_length": length,
            "length_ratio": _ratio(length, optimum), "min_clearance": clearance}


def _optimum(exact: PlanResult) -> float:
    return float(exact.length) if exact.status == PlanStatus.OK else NAN


def _run_peer(problem: Problem, config, seed: int | None, time_limit_s: float,
              started: float, fraction: float | None) -> tuple[dict[str, Any], PlanResult | None]:
    """The peer's row (``length_ratio`` still to fill in) and its path as a plan (None when
    it has no valid path)."""
    module = peer_module(config.planner)
    if config.planner in OMPL_PLANNERS:
        if seed is None:
            seed = problem.scenario.planner.seed
        spent = time.perf_counter() - started
        room = module.budget(time_limit_s, spent, config.params,
                             fraction=module.BUDGET_FRACTION if fraction is None else fraction)
        got = module.plan(problem, config.planner, seed=seed, budget_s=room,
                          params=config.params)
    else:
        got = module.plan(problem)
    row: dict[str, Any] = {"status": got.status, "solved": False, "time": float(got.time_s),
                           "path_length": NAN, "min_clearance": NAN, **got.extra}
    if got.path is None:
        return row, None
    why = path_problem(problem, got.path)
    if why is not None:
        row.update(status="invalid_path", error=f"{config.planner}: {why}")
        return row, None
    length = path_length(got.path)
    row.update(status="ok", solved=True, path_length=length,
               min_clearance=_clearance(problem, got.path))
    result = PlanResult(Method.EXACT, PlanStatus.OK, (), np.asarray(got.path, dtype=float),
                        length, float(got.time_s), extra={"planner": config.planner},
                        problem=problem)
    return row, result


def _run_ga(problem: Problem, config, seed: int | None, time_limit_s: float,
            started: float, fraction: float | None) -> PlanResult:
    """The GA with the room the run's limit leaves it, as an OMPL peer gets
    (:func:`_run_peer`; ``fraction`` None: the static share)."""
    from .peers.ompl import BUDGET_FRACTION, budget

    room = budget(time_limit_s, time.perf_counter() - started, None,
                  fraction=BUDGET_FRACTION if fraction is None else fraction)
    return plan(problem, "ga", seed=seed, ga=config.ga, time_budget_s=room)


def _global(problem: Problem, config, seed: int | None, time_limit_s: float,
            started: float) -> tuple[PlanResult | None, float, dict[str, Any] | None]:
    """The global plan of an on-line run, the scene's exact optimum, and the global
    planner's static row when it has no (valid) path (None when it has one)."""
    exact = plan(problem, "exact")
    optimum = _optimum(exact)
    if config.planner in _GWAC_GLOBAL:
        if config.planner == "gwac-exact":
            glob = exact
        else:
            glob = _run_ga(problem, config, seed, time_limit_s, started,
                           ONLINE_BUDGET_FRACTION)
        failed = None if glob.status == PlanStatus.OK else _static_row(glob, optimum)
        return glob, optimum, failed
    row, glob = _run_peer(problem, config, seed, time_limit_s, started,
                          ONLINE_BUDGET_FRACTION)
    row["length_ratio"] = _ratio(row["path_length"], optimum)
    return glob, optimum, row if glob is None else None


def _at_top_speed(scn: Scenario) -> Scenario:
    """The scene with the robot's cruise speed raised to its top speed (the time-optimal
    traversal then bounds every strategy, which may accelerate up to ``max_speed``)."""
    if scn.robot.max_speed == scn.robot.speed:
        return scn
    return scn.model_copy(update={"robot": scn.robot.model_copy(
        update={"speed": scn.robot.max_speed})})


def plan_exact(scn: Scenario, config, seed: int | None, time_limit_s: float) -> dict[str, Any]:
    """``gwac-exact``: the exact shortest path (the optimum, so its ratio is 1).

    Parameters
    ----------
    scn : Scenario
        The run's scene.
    config : gwac.bench.experiment.RunConfig
        The run's configuration.
    seed : int or None
        The run's seed (unused: the method is deterministic).
    time_limit_s : float
        The run's limit (enforced by the runner).

    Returns
    -------
    dict
        The metrics of the module docstring.
    """
    result = plan(scn, "exact")
    return _static_row(result, _optimum(result))


def plan_ga(scn: Scenario, config, seed: int | None, time_limit_s: float) -> dict[str, Any]:
    """``gwac-ga``: the genetic planner with the run's seed and GA settings, its time
    budget what the run's limit leaves it.

    Parameters
    ----------
    scn : Scenario
        The run's scene.
    config : gwac.bench.experiment.RunConfig
        The run's configuration (``config.ga``: GA settings, None for the scene's).
    seed : int or None
        The GA's seed (None: the scene's ``planner.seed``).
    time_limit_s : float
        What the runner leaves of the run's limit once the scene is built: the GA's time
        budget (``gwac.plan``'s ``time_budget_s``) is
        :data:`gwac.bench.peers.ompl.BUDGET_FRACTION` of it less the seconds spent here
        before the GA starts (preparing the scene, the exact optimum), as an OMPL
        planner's; the rest is the margin before the runner's kill.

    Returns
    -------
    dict
        The metrics of the module docstring; ``length_ratio`` against
        :func:`gwac.plan` with ``"exact"`` (computed first, not counted in ``time``);
        ``generations_run`` and ``stopped`` (``generations``, ``stall`` or ``budget``:
        :data:`gwac.planning.ga.planner.STOP_REASONS`). A GA stopped by its budget gives
        its best chromosome so far, so its row is ``ok`` or ``infeasible``, not
        ``time_limit``.
    """
    started = time.perf_counter()
    problem = prepare(scn)
    optimum = _optimum(plan(problem, "exact"))
    result = _run_ga(problem, config, seed, time_limit_s, started, None)
    row = _static_row(result, optimum)
    # the budget itself is a timing (it varies from run to run), so it is not in the row
    row.update(generations_run=int(result.extra["generations_run"]),
               stopped=str(result.extra["stopped"]))
    return row


def plan_peer(scn: Scenario, config, seed: int | None, time_limit_s: float) -> dict[str, Any]:
    """A peer planner (``extremitypathfinder``, ``pyvisgraph``, ``ompl-*``) on gwac's search
    space (:mod:`gwac.bench.peers`), its path checked by gwac.

    Parameters
    ----------
    scn : Scenario
        The run's scene.
    config : gwac.bench.experiment.RunConfig
        The run's configuration (``config.params``: the OMPL planners' parameters).
    seed : int or None
        The OMPL planners' seed (None: the scene's ``planner.seed``); the visibility-graph
        peers are deterministic.
    time_limit_s : float
        The run's limit: an OMPL planner's budget is
        :data:`gwac.bench.peers.ompl.BUDGET_FRACTION` of it, less the seconds spent here
        before it starts (the exact optimum, the set-up).

    Returns
    -------
    dict
        The metrics of the module docstring: ``status`` ``ok`` (a valid path),
        ``no_path`` (the peer found none), ``invalid_path`` (the peer's path touches the
        enlarged obstacles' interiors, leaves the world, or does not join the start to the
        goal; ``error`` says how), ``invalid_start`` / ``invalid_goal`` (an end inside an
        enlarged obstacle or outside the world: the peer is not called); ``length_ratio``
        against gwac's exact optimum (not counted in ``time``).
    """
    started = time.perf_counter()
    problem = prepare(scn)
    optimum = _optimum(plan(problem, "exact"))
    row, _ = _run_peer(problem, config, seed, time_limit_s, started, None)
    row["length_ratio"] = _ratio(row["path_length"], optimum)
    return row


def simulate_strategy(scn: Scenario, config, seed: int | None,
                      time_limit_s: float) -> dict[str, Any]:
    """``{simulate: S}``: the on-line phase with strategy ``S`` along the global path of
    ``config.planner`` (gwac-exact, gwac-ga or a peer, whose path gwac checks first), audited.

    Parameters
    ----------
    scn : Scenario
        The run's scene (``config.dynamic``, when given, replaces its ``planner.dynamic``).
    config : gwac.bench.experiment.RunConfig
        The run's configuration (``config.strategy`` one of :data:`ONLINE_STRATEGIES`).
    seed : int or None
        The global planner's seed (gwac-ga and OMPL paths only).
    time_limit_s : float
        The run's limit (enforced by the runner); an OMPL global planner's budget is
        :data:`ONLINE_BUDGET_FRACTION` of it, less the set-up.

    Returns
    -------
    dict
        The metrics of the module docstring; ``status`` is the run's (``reached``,
        ``blocked``, ``timeout``) or the global planner's when it has no (valid) path.
    """
    from ..evaluation.reference import time_optimal_arrival
    from ..online.simulate import simulate

    if config.dynamic is not None:
        scn = scn.with_planner(dynamic=config.dynamic)
    started = time.perf_counter()
    problem = prepare(scn)
    glob, optimum, failed = _global(problem, config, seed, time_limit_s, started)
    if failed is not None:
        failed.update(plan_time=failed["time"], time=0.0)
        return failed
    run = simulate(problem, plan=glob, strategy=config.strategy)
    kinds = [e["kind"] for e in run.events]
    arrival = float(run.arrival_time_s) if run.arrival_time_s is not None else NAN
    bound = float(time_optimal_arrival(_at_top_speed(scn), glob.path))
    cruise = float(time_optimal_arrival(scn, glob.path))
    reached = run.status.value == "reached"
    return {"status": str(run.status.value), "solved": bool(reached),
            "time": float(sum(run.decision_times_s)),
            "plan_time": float(glob.compute_time_s),
            "path_length": float(glob.length),
            "length_ratio": _ratio(float(glob.length), optimum),
            "arrival_time": arrival if reached else NAN,
            "time_optimal_arrival": bound,
            "arrival_ratio": _ratio(arrival, bound) if reached else NAN,
            "time_optimal_arrival_cruise": cruise,
            "arrival_ratio_cruise": _ratio(arrival, cruise) if reached else NAN,
            "min_clearance": float(run.audit.min_clearance),
            "avoidable": len(run.audit.avoidable), "unavoidable": len(run.audit.unavoidable),
            "waits": kinds.count(EventKind.WAIT),
            "accelerations": kinds.count(EventKind.ACCELERATE),
            "maneuvers": kinds.count(EventKind.MANEUVER)}


#: The static planners with an adapter here.
ADAPTERS: dict[str, Callable[..., dict[str, Any]]] = {
    "gwac-exact": plan_exact, "gwac-ga": plan_ga, **{name: plan_peer for name in PEERS}}


def _missing(planner: str) -> str | None:
    """A peer's one line when its package is not installed (None for gwac's planners)."""
    return peer_module(planner).missing() if planner in PEERS else None


def skip_reason(config) -> str | None:
    """Why a run configuration cannot run here (one line), or None when it can.

    Parameters
    ----------
    config : gwac.bench.experiment.RunConfig
        A run configuration of the experiment.

    Returns
    -------
    str or None
    """
    if config.online:
        if config.strategy not in ONLINE_STRATEGIES:
            return (f"{config.name}: strategy {config.strategy!r} has no adapter in this "
                    f"version of gwac (skipped)")
        if config.strategy == "orca":
            from ..online.orca import missing

            why = missing()
            if why is not None:
                return f"{config.name}: {why} (skipped)"
        if config.planner not in _GLOBAL:
            return (f"{config.name}: global planner {config.planner!r} has no adapter in "
                    f"this version of gwac (skipped)")
        why = _missing(config.planner)
        return None if why is None else f"{config.name}: {why}"
    if config.planner not in ADAPTERS:
        return f"{config.name}: no adapter in this version of gwac (skipped)"
    return _missing(config.planner)


def adapter_for(config) -> Callable[..., dict[str, Any]] | None:
    """The adapter of a run configuration, None when it has none (see :func:`skip_reason`).

    Parameters
    ----------
    config : gwac.bench.experiment.RunConfig
        A run configuration of the experiment.

    Returns
    -------
    callable or None
        Called as ``adapter(scenario, config, seed, time_limit_s)``, returning the metrics.
    """
    if skip_reason(config) is not None:
        return None
    if config.online:
        return simulate_strategy
    return ADAPTERS[config.planner]
