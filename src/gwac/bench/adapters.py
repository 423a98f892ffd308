"""Adapters of ``gwac bench``: one function per planner or on-line strategy, each turning a
run of an experiment into a row of metrics.

An adapter is called as ``adapter(scenario, config, seed, time_limit_s)`` (the scenario
built, the run's :class:`~gwac.bench.experiment.RunConfig`, its seed or None, its limit in
seconds) and returns a dict of metrics, the columns of the run's ``runs`` row:

* every row: ``status`` (a word of :data:`gwac.bench.ompldb.BENCH_STATUSES`), ``solved``,
  ``time`` (planning seconds; for on-line rows the total decision time), ``path_length``
  and ``length_ratio`` (to the exact optimum of the same scene);
* on-line rows also: ``arrival_time``, ``time_optimal_arrival`` and ``arrival_ratio``
  (:func:`gwac.evaluation.time_optimal_arrival` of the same path with the robot's speed
  limit raised to its top speed ``max_speed``: a lower bound for every strategy, so the ratio
  is >= 1), ``time_optimal_arrival_cruise`` and ``arrival_ratio_cruise`` (the same at the
  cruise speed, as the evaluation module defines it; a robot that accelerates can beat it,
  and it is infinite where no cruise-speed traversal is safe), ``min_clearance``,
  ``avoidable`` / ``unavoidable`` (the audit's contacts), ``waits``, ``accelerations``,
  ``maneuvers`` (counts of those events), ``plan_time`` (the global planner's seconds).

Undefined values are NaN (stored as NULL). Here are ``gwac-exact``, ``gwac-ga`` and
``{simulate: gwac | vo | gwac-steer}`` along a gwac-exact or gwac-ga global path; the other
names of the experiment file (the peers extremitypathfinder, pyvisgraph, ompl-*, and the
strategies orca and wait) have no adapter yet: :func:`skip_reason` says so in one line.
The limit is enforced by the runner (:mod:`gwac.bench.runner`), not here.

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
>>> skip_reason(peer)
'pyvisgraph: no adapter in this version of gwac (skipped)'
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..online.kinds import EventKind
from ..planning.planner import plan
from ..planning.result import PlanStatus
from ..scenario.models import Scenario

__all__ = ["ADAPTERS", "ONLINE_STRATEGIES", "adapter_for", "skip_reason", "plan_exact",
           "plan_ga", "simulate_strategy"]

NAN = float("nan")

#: The strategies that :func:`simulate_strategy` drives (:func:`gwac.online.simulate`).
ONLINE_STRATEGIES = ("gwac", "vo", "gwac-steer")

#: The global planners an on-line run may follow here.
_GLOBAL = ("gwac-exact", "gwac-ga")


def _ratio(value: float, reference: float) -> float:
    if not (math.isfinite(value) and math.isfinite(reference)) or reference <= 0.0:
        return NAN
    return float(value / reference)


def _static_row(result, optimum: float) -> dict[str, Any]:
    ok = result.status == PlanStatus.OK
    length = float(result.length) if ok else NAN
    return {"status": str(result.status.value), "solved": bool(ok),
            "time": float(result.compute_time_s), "path_length": length,
            "length_ratio": _ratio(length, optimum)}


def _global(scn: Scenario, config, seed: int | None):
    """The global plan of an on-line run and the exact one (the same object for gwac-exact)."""
    exact = plan(scn, "exact")
    if config.planner == "gwac-exact":
        return exact, exact
    return plan(scn, "ga", seed=seed, ga=config.ga), exact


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
    return _static_row(result, float(result.length) if result.status == PlanStatus.OK
                       else NAN)


def plan_ga(scn: Scenario, config, seed: int | None, time_limit_s: float) -> dict[str, Any]:
    """``gwac-ga``: the genetic planner with the run's seed and GA settings.

    Parameters
    ----------
    scn : Scenario
        The run's scene.
    config : gwac.bench.experiment.RunConfig
        The run's configuration (``config.ga``: GA settings, None for the scene's).
    seed : int or None
        The GA's seed (None: the scene's ``planner.seed``).
    time_limit_s : float
        The run's limit (enforced by the runner).

    Returns
    -------
    dict
        The metrics of the module docstring; ``length_ratio`` against
        :func:`gwac.plan` with ``"exact"`` (not counted in ``time``).
    """
    result = plan(scn, "ga", seed=seed, ga=config.ga)
    exact = plan(scn, "exact")
    optimum = float(exact.length) if exact.status == PlanStatus.OK else NAN
    return _static_row(result, optimum)


def simulate_strategy(scn: Scenario, config, seed: int | None,
                      time_limit_s: float) -> dict[str, Any]:
    """``{simulate: S}``: the on-line phase with strategy ``S`` along the global path of
    ``config.planner`` (gwac-exact or gwac-ga), audited.

    Parameters
    ----------
    scn : Scenario
        The run's scene (``config.dynamic``, when given, replaces its ``planner.dynamic``).
    config : gwac.bench.experiment.RunConfig
        The run's configuration (``config.strategy`` one of :data:`ONLINE_STRATEGIES`).
    seed : int or None
        The global GA's seed (gwac-ga paths only).
    time_limit_s : float
        The run's limit (enforced by the runner).

    Returns
    -------
    dict
        The metrics of the module docstring; ``status`` is the run's (``reached``,
        ``blocked``, ``timeout``) or the global planner's when it finds no path.
    """
    from ..evaluation.reference import time_optimal_arrival
    from ..online.simulate import simulate

    if config.dynamic is not None:
        scn = scn.model_copy(update={"planner": scn.planner.model_copy(
            update={"dynamic": config.dynamic})})
    glob, exact = _global(scn, config, seed)
    optimum = float(exact.length) if exact.status == PlanStatus.OK else NAN
    if glob.status != PlanStatus.OK:
        row = _static_row(glob, optimum)
        row.update(plan_time=row["time"], time=0.0)
        return row
    run = simulate(scn, plan=glob, strategy=config.strategy)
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
    "gwac-exact": plan_exact, "gwac-ga": plan_ga}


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
        if config.planner not in _GLOBAL:
            return (f"{config.name}: global planner {config.planner!r} has no adapter in "
                    f"this version of gwac (skipped)")
        return None
    if config.planner not in ADAPTERS:
        return f"{config.name}: no adapter in this version of gwac (skipped)"
    return None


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
