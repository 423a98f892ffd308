"""The on-line (dynamic) phase: the W/A C decisions and the event-driven simulator.

* :mod:`gwac.online.route` -- sensed obstacles and the route the robot follows;
* :mod:`gwac.online.sensing` -- ground truth and what the robot senses of it;
* :mod:`gwac.online.context` -- the fixed part of every decision;
* :mod:`gwac.online.forbidden` -- the forbidden (s, t) map of a route (compiled kernels in
  :mod:`gwac.online._kernels`);
* :mod:`gwac.online.decide` -- one decision: cruise, accelerate, wait or maneuver;
* :mod:`gwac.online.maneuver` -- detours (local Dijkstra), the step aside, the global replan
  around standing obstacles and the greatest-clearance evasion;
* :mod:`gwac.online.strategy` -- the strategy interface (``gwac``, ``vo``);
* :mod:`gwac.online.vo` -- the velocity-obstacle baseline strategy;
* :mod:`gwac.online.simulate` -- the simulator; :mod:`gwac.online.run` -- its :class:`Run`.
"""

from __future__ import annotations

from .context import DynamicContext
from .decide import decide
from .decision import Decision
from .forbidden import ForbiddenMap, forbidden_map
from .route import Route, Sensed
from .run import SUMMARY_WIDTH, Run, summary_lines
from .simulate import simulate
from .strategy import STRATEGIES, GwacStrategy, Strategy, make_strategy

__all__ = ["DynamicContext", "decide", "Decision", "ForbiddenMap", "forbidden_map", "Route",
           "Sensed", "Run", "summary_lines", "SUMMARY_WIDTH", "simulate", "Strategy",
           "GwacStrategy", "STRATEGIES", "make_strategy"]
