"""The OMPL peers: RRT*, BIT* and PRM* of the ``ompl`` Python bindings, time-budgeted.

The search space is gwac's: ``ompl.base.RealVectorStateSpace(2)`` bounded by the world
rectangle (the robot a point, no heading), a state valid when it is not strictly inside an
enlarged obstacle (:func:`gwac.geometry.points_inside_any`, gwac's compiled test, about
4 us a call), and a **motion validator that checks each motion exactly**, the segment
against the enlarged obstacles with :func:`gwac.geometry.segments_free` (the predicate of
gwac's own planners). So no motion-check resolution is involved: OMPL's default discrete
validator, at any resolution, lets a segment clip an obstacle's corner between two checked
states, which gwac's exact check of the path would then call ``invalid_path``; the exact
validator makes the peers' paths valid by construction, as gwac's are (the path is still
checked afterwards). The state validity checking resolution is set all the same, to a
quarter of the narrowest enlarged obstacle's width over the space's extent, for anything of
OMPL that would use it.

The objective is the path length (``PathLengthOptimizationObjective``); the planner plans
until its budget is used up (anytime planners) and its best exact solution is the path, **not
simplified** (the raw planner's path) unless the run's params say ``simplify: true``
(``PathSimplifier.simplifyMax``, its time counted). An approximate solution is ``no_path``.

Seeds: ``ompl.util.RNG.setSeed(seed + 1)`` (OMPL refuses the seed 0) is called before
anything of OMPL exists in the process; OMPL takes a seed only before its first random
number generator is made, so the caller must plan in a process that has not used OMPL
before. ``gwac bench`` runs each run in a freshly forked child of a worker that never
imports ``ompl``, so each OMPL run's seed takes effect (``ompl_seed`` in the row is the seed
OMPL reports using). A time budget makes the result depend on the machine's speed all the
same; ``iterations`` (below) makes RRT* and BIT* runs repeatable. PRM* looks for a
solution in a second thread while it grows its roadmap, so its runs are not repeatable.

Threads: the validity checker and the motion validator are Python functions, and the
bindings hold the GIL during ``solve``. PRM*'s second thread must therefore never wait for
Python when ``solve`` joins it: its termination condition is OMPL's timed one alone (a
Python condition there deadlocked runs, which the runner then stopped at their limit).

Params: the run's ``params`` are OMPL's parameter names (its ``ParamSet``: ``range``,
``goal_bias``, ``rewire_factor``, ...), set with ``planner.params().setParam(name,
str(value))`` where the bindings offer it; the ``ompl`` 2.0.1 bindings cannot return a
``ParamSet`` to Python, so each name is then set through the planner's setter that OMPL's
``declareParam`` binds to it (:data:`OMPL_PARAMS`), the text converted as ParamSet does.
An unknown name is an error. gwac's own keys, not passed to OMPL: ``budget_s`` (the
planner's time, at most the default below), ``iterations`` (also stop after this many
checks of the termination condition: one per iteration; RRT* and BIT* only) and
``simplify``.

Budget: ``0.8 * time_limit_s`` less the seconds already spent in the adapter (the exact
optimum for the ratio, the set-up), so that the runner, which kills the run at its limit,
leaves the planner room to return its path.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ...scenario.problem import Problem
from ..experiment import OMPL_PLANNERS
from . import PeerPlan, end_status, missing_line

__all__ = ["MODULE", "OMPL_PARAMS", "GWAC_PARAMS", "BUDGET_FRACTION", "missing", "budget",
           "plan"]

#: The pip package (and import name).
MODULE = "ompl"

#: The share of the run's time limit given to the planner (less the set-up).
BUDGET_FRACTION = 0.8

#: The params that gwac reads itself (not OMPL parameters).
GWAC_PARAMS = ("budget_s", "iterations", "simplify")

#: OMPL's parameter names of each planner (its ``declareParam`` calls) -> the setter they
#: are bound to and the value's type. PRM* removes PRM's only one (``max_nearest_neighbors``).
OMPL_PARAMS: dict[str, dict[str, tuple[str, type]]] = {
    "RRTstar": {
        "range": ("setRange", float), "goal_bias": ("setGoalBias", float),
        "rewire_factor": ("setRewireFactor", float), "use_k_nearest": ("setKNearest", bool),
        "delay_collision_checking": ("setDelayCC", bool),
        "tree_pruning": ("setTreePruning", bool),
        "prune_threshold": ("setPruneThreshold", float),
        "pruned_measure": ("setPrunedMeasure", bool),
        "informed_sampling": ("setInformedSampling", bool),
        "sample_rejection": ("setSampleRejection", bool),
        "new_state_rejection": ("setNewStateRejection", bool),
        "use_admissible_heuristic": ("setAdmissibleCostToCome", bool),
        "ordered_sampling": ("setOrderedSampling", bool),
        "ordering_batch_size": ("setBatchSize", int),
        "focus_search": ("setFocusSearch", bool),
        "number_sampling_attempts": ("setNumSamplingAttempts", int)},
    "BITstar": {
        "rewire_factor": ("setRewireFactor", float),
        "samples_per_batch": ("setSamplesPerBatch", int),
        "use_k_nearest": ("setUseKNearest", bool),
        "use_graph_pruning": ("setPruning", bool),
        "prune_threshold_as_fractional_cost_change": ("setPruneThresholdFraction", float),
        "delay_rewiring_to_first_solution": ("setDelayRewiringUntilInitialSolution", bool),
        "use_just_in_time_sampling": ("setJustInTimeSampling", bool),
        "drop_unconnected_samples_on_prune": ("setDropSamplesOnPrune", bool),
        "stop_on_each_solution_improvement": ("setStopOnSolnImprovement", bool),
        "use_strict_queue_ordering": ("setStrictQueueOrdering", bool),
        "find_approximate_solutions": ("setConsiderApproximateSolutions", bool)},
    "PRMstar": {},
}


def missing() -> str | None:
    """One line when ``ompl`` cannot be imported, else None.

    Returns
    -------
    str or None
    """
    return missing_line(MODULE)


def budget(time_limit_s: float, spent_s: float, params: dict[str, Any] | None,
           fraction: float = BUDGET_FRACTION) -> float:
    """The planner's budget, s: ``fraction * time_limit_s - spent_s``, or the params'
    ``budget_s`` when that is smaller; never below 0.

    Parameters
    ----------
    time_limit_s : float
        The run's limit.
    spent_s : float
        Seconds already spent by the run's adapter.
    params : dict or None
        The run's params.
    fraction : float, optional
        The share of the limit for the planner (default :data:`BUDGET_FRACTION`; on-line
        runs give less, :data:`gwac.bench.adapters.ONLINE_BUDGET_FRACTION`).

    Returns
    -------
    float

    Examples
    --------
    >>> budget(10.0, 0.5, None), budget(10.0, 0.5, {"budget_s": 1})
    (7.5, 1.0)
    """
    room = float(fraction) * float(time_limit_s) - float(spent_s)
    asked = (params or {}).get("budget_s")
    if asked is not None:
        room = min(room, _as(asked, float, "budget_s"))
    return max(0.0, room)


def _as(value: Any, kind: type, name: str):
    """``str(value)`` read back as ParamSet reads it (``true``/``false``/``1``/``0`` for a
    bool)."""
    text = str(value).strip()
    try:
        if kind is bool:
            low = text.lower()
            if low in ("true", "1"):
                return True
            if low in ("false", "0"):
                return False
            raise ValueError(text)
        if kind is int:
            return int(text)
        out = float(text)
        if not math.isfinite(out):
            raise ValueError(text)
        return out
    except ValueError:
        raise ValueError(f"params.{name}: expected {kind.__name__}, got {text!r}") from None


def _set_params(planner, cls_name: str, params: dict[str, Any]) -> None:
    try:
        pset = planner.params()
    except TypeError:  # the bindings cannot hand the ParamSet to Python
        pset = None
    table = OMPL_PARAMS.get(cls_name, {})
    for name, value in sorted(params.items()):
        if name in GWAC_PARAMS:
            continue
        if pset is not None:
            if not pset.setParam(name, str(value)):
                raise ValueError(f"params.{name}: OMPL's {cls_name} refused it")
            continue
        if name not in table:
            known = ", ".join(sorted([*table, *GWAC_PARAMS]))
            raise ValueError(f"params.{name}: not a parameter of OMPL's {cls_name} "
                             f"(known: {known})")
        setter, kind = table[name]
        getattr(planner, setter)(_as(value, kind, name))


def _narrowest(problem: Problem) -> float:
    """The smallest width of an enlarged obstacle (over its edges' normals)."""
    best = math.inf
    for V in problem.polygons:
        E = np.roll(V, -1, axis=0) - V
        L = np.hypot(E[:, 0], E[:, 1])
        ok = L > 0
        N = np.stack([-E[ok, 1], E[ok, 0]], axis=1) / L[ok, None]
        proj = V @ N.T
        if len(N):
            best = min(best, float((proj.max(axis=0) - proj.min(axis=0)).min()))
    return best


def plan(problem: Problem, planner: str, *, seed: int | None, budget_s: float,
         params: dict[str, Any] | None = None) -> PeerPlan:
    """Plan with one of OMPL's planners on the scene's search space.

    Call it in a process where OMPL has not been used yet, or the seed has no effect (the
    module docstring says why).

    Parameters
    ----------
    problem : Problem
        The prepared scene.
    planner : str
        ``ompl-rrtstar``, ``ompl-bitstar`` or ``ompl-prmstar``
        (:data:`gwac.bench.experiment.OMPL_PLANNERS`).
    seed : int or None
        The run's seed (OMPL gets ``seed + 1``); None: OMPL's own (not repeatable).
    budget_s : float
        The planner's time, s (:func:`budget`).
    params : dict, optional
        The run's params (OMPL parameter names and gwac's :data:`GWAC_PARAMS`).

    Returns
    -------
    PeerPlan
        ``time_s`` covers OMPL's set-up, the solve and the simplification (when asked for);
        ``extra`` has ``budget`` (s), ``ompl_seed`` (NaN without a seed), ``iterations``
        (the termination checks made) and ``ompl_status`` (the planner's status text).

    Raises
    ------
    ValueError
        For an unknown parameter name or a value of the wrong kind.
    """
    params = dict(params or {})
    from ompl import util as ou

    if seed is not None:
        ou.RNG.setSeed(int(seed) + 1)  # first of all: before any OMPL object exists
    from ompl import base as ob
    from ompl import geometric as og

    from ...geometry.predicates import points_inside_any, segments_free

    cls_name = OMPL_PLANNERS[planner]
    max_checks = params.get("iterations")
    max_checks = None if max_checks is None else _as(max_checks, int, "iterations")
    if max_checks is not None and cls_name == "PRMstar":
        raise ValueError("params.iterations: not for PRM* (it checks its termination "
                         "condition in two threads; only the time budget applies)")
    simplify = _as(params.get("simplify", False), bool, "simplify")
    bad = end_status(problem)
    if bad is not None:
        return PeerPlan(None, 0.0, bad)
    ou.setLogLevel(ou.LOG_ERROR)
    packed, tol = problem.packed, problem.tol
    xmin, ymin, xmax, ymax = problem.world
    pt = np.zeros((1, 2))
    p, q = np.zeros((1, 2)), np.zeros((1, 2))

    def valid(state) -> bool:
        pt[0, 0], pt[0, 1] = state[0], state[1]
        return not points_inside_any(pt, packed, tol)[0]

    class ExactMotion(ob.MotionValidator):
        """A motion is valid when its segment enters no enlarged obstacle."""

        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 - OMPL's name
            p[0, 0], p[0, 1], q[0, 0], q[0, 1] = s1[0], s1[1], s2[0], s2[1]
            return bool(segments_free(p, q, packed, tol)[0])

    t0 = time.perf_counter()
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, ymin)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(valid)
    motion = ExactMotion(si)
    si.setMotionValidator(motion)
    extent = math.hypot(xmax - xmin, ymax - ymin)
    narrow = _narrowest(problem)
    if math.isfinite(narrow) and narrow > 0 and extent > 0:
        si.setStateValidityCheckingResolution(min(0.01, 0.25 * narrow / extent))
    si.setup()
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = map(float, problem.start)
    goal[0], goal[1] = map(float, problem.goal)
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    algo = getattr(og, cls_name)(si)
    _set_params(algo, cls_name, params)
    algo.setProblemDefinition(pdef)
    algo.setup()
    checks = [0]

    def enough() -> bool:
        checks[0] += 1
        return max_checks is not None and checks[0] > max_checks

    left = max(0.0, budget_s - (time.perf_counter() - t0))
    stop = ob.timedPlannerTerminationCondition(left)
    if cls_name != "PRMstar":  # PRM* checks it in its second thread too: C++ only there
        stop = ob.plannerOrTerminationCondition(stop, ob.PlannerTerminationCondition(enough))
    status = algo.solve(stop)
    path = None
    if pdef.hasExactSolution():
        sol = pdef.getSolutionPath()
        if simplify:
            og.PathSimplifier(si).simplifyMax(sol)
        path = np.array([[s[0], s[1]] for s in sol.getStates()], dtype=float).reshape(-1, 2)
    dt = time.perf_counter() - t0
    extra = {"budget": float(budget_s),
             "iterations": int(checks[0]) if cls_name != "PRMstar" else math.nan,
             "ompl_seed": float(ou.RNG.getSeed()) if seed is not None else math.nan,
             "ompl_status": str(status)}
    if path is None or len(path) < 2:
        return PeerPlan(None, dt, "no_path", extra)
    return PeerPlan(path, dt, "ok", extra)
