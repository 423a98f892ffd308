"""The fixed part of every on-line decision: scene, robot and W/A C settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.convex import convex_hull, halfplanes
from ..geometry.polygons import enlarge_polygon
from ..planning.visibility import node_usable
from ..scenario.models import Scenario, crowd_threshold
from ..scenario.problem import Problem, prepare
from ._kernels import FOREVER
from .route import Sensed

__all__ = ["DynamicContext"]


@dataclass
class DynamicContext:
    """The fixed part of every decision: scene, robot and W/A C settings.

    Built once per run by :meth:`from_problem`.
    """

    world: tuple[float, float, float, float]
    tol: float
    margin: float
    mode: str
    speed: float
    max_speed: float
    speed_step: float
    trap_wait: float
    period: float
    static_packed: Any
    static_nodes: np.ndarray
    horizon: float = FOREVER
    sensor_range: float = FOREVER
    crowd: int | None = None
    backoff: float = 1e-3
    hulls: dict = field(default_factory=dict)
    problem: Any = field(default=None, repr=False)
    _speeds: np.ndarray | None = None
    _obs_cache: Any = None
    _escape_way: Any = None  # the last way out found (gwac.online.escape)

    @classmethod
    def from_problem(cls, scenario: Scenario | Problem) -> DynamicContext:
        """Context of a scenario or prepared problem.

        Parameters
        ----------
        scenario : Scenario or Problem

        Returns
        -------
        DynamicContext
            Its ``static_nodes`` are the usable enlarged vertices (in the world, not strictly
            inside another enlarged obstacle), the candidate waypoints of detours.
        """
        problem = prepare(scenario)
        scn = problem.scenario
        dyn = scn.planner.dynamic
        packed = problem.packed
        world = problem.world
        verts = packed.V
        nodes = verts[node_usable(verts, packed, world, problem.tol)] if len(verts) else verts
        size = max(world[2] - world[0], world[3] - world[1])
        ctx = cls(
            world=world, tol=problem.tol, margin=float(scn.margin), mode=scn.enlarge,
            speed=float(scn.robot.speed), max_speed=float(scn.robot.max_speed),
            speed_step=float(dyn.speed_step), trap_wait=float(dyn.trap_wait),
            period=float(dyn.sensing_period), static_packed=packed,
            static_nodes=np.ascontiguousarray(nodes), backoff=max(1e-6, 1e-5 * size),
            problem=problem, sensor_range=float(scn.robot.sensor_range),
            crowd=crowd_threshold(dyn.crowd),
        )
        # warm the hull cache (pure geometry of each shape; used once the shape is sensed)
        for k, ob in enumerate(scn.dynamic_obstacles):
            ctx.hull_hp(Sensed(k, 0.0, np.zeros(2), np.zeros(2), np.asarray(ob.shape, float)),
                        0.0)
        return ctx

    def hull_hp(self, ob: Sensed, slack: float) -> tuple[np.ndarray, np.ndarray]:
        """Half-planes ``n . x <= c`` (outward unit normals, offsets) of the convex enlarged
        shape of a sensed obstacle around its reference point: the convex hull of its
        enlargement by ``margin``, every edge pushed out by ``slack``.

        Parameters
        ----------
        ob : Sensed
            The obstacle; only its ``index`` and ``shape`` are used. The hull is computed
            once per ``index`` and kept in :attr:`hulls`.
        slack : float
            Distance, m, added to every offset (0 for the enlarged hull itself).

        Returns
        -------
        n : numpy.ndarray, shape (e, 2)
            Outward unit normals, counter-clockwise (the cached array itself: do not modify).
        c : numpy.ndarray, shape (e,)
            Offsets, slack included.
        """
        h = self.hulls.get(ob.index)
        if h is None:
            hull = convex_hull(enlarge_polygon(ob.shape, self.margin, self.mode))
            h = halfplanes(hull)
            self.hulls[ob.index] = h
        return h[0], h[1] + slack

    def look(self, seconds: float) -> float:
        """``seconds``, but at least 10 sensing periods: how long ahead W/A C checks that a
        place or a move stays safe, so that the robot has time to get away from it.

        Parameters
        ----------
        seconds : float
            The look-ahead asked for, s.

        Returns
        -------
        float
        """
        return max(seconds, 10 * self.period)

    def speeds(self) -> np.ndarray:
        """Candidate accelerated speeds, lowest first, up to ``max_speed``."""
        if self._speeds is None:
            self._speeds = np.asarray(self._speed_list(), dtype=float)
        return self._speeds

    def _speed_list(self) -> list[float]:
        out = []
        k = 1
        while True:
            v = self.speed + k * self.speed_step
            if v > self.max_speed + 1e-9:
                break
            out.append(round(v, 9))
            k += 1
        if self.max_speed > self.speed and (not out or out[-1] < self.max_speed - 1e-9):
            out.append(self.max_speed)
        return out
