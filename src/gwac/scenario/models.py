"""Scenario models, format version 1 (pydantic, at the file boundary): world, margin,
robot, static and moving obstacles, planner settings.

The format is the public contract documented on the docs site's "Scenario and run files"
page; :mod:`gwac.scenario.io` reads and writes it.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..geometry.polygons import enlarge_all, polygon_problem, surely_simple

__all__ = [
    "Rate", "GAConfig", "DynamicConfig", "PlannerConfig", "Robot", "Leg", "DynamicObstacle",
    "Scenario", "FORMAT_VERSION", "crowd_threshold",
]


FORMAT_VERSION = 1


_CONFIG = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)


Number = Annotated[float, Field(allow_inf_nan=False)]


Point = Annotated[list[Number], Field(min_length=2, max_length=2)]


Polygon = Annotated[list[Point], Field(min_length=3)]


def _polygon_problem(coords: list[list[float]]) -> str | None:
    """Return why ``coords`` is not a simple polygon, or None when it is one.

    All-collinear vertices are reported as a zero-area polygon (rather than as the
    self-intersection that a flat ring also is); the rest is
    :func:`gwac.geometry.polygon_problem`.
    """
    pts = [(float(x), float(y)) for x, y in coords]
    distinct = sorted(set(pts))
    if len(distinct) >= 3:
        (x0, y0), far = distinct[0], distinct[-1]
        dx, dy = far[0] - x0, far[1] - y0
        scale = math.hypot(dx, dy)
        if all(abs(dx * (y - y0) - dy * (x - x0)) <= 1e-12 * scale * max(scale, 1.0)
               for x, y in distinct):
            return "polygon has zero area (all its vertices lie on one line)"
    return polygon_problem(coords)


class Rate(BaseModel):
    """Two-level probability of a GA operator (paper Table II).

    ``generation`` is the probability that the operator is applied in a generation;
    ``individual`` is the share of the population it is applied to in that generation.
    """

    model_config = _CONFIG
    generation: Annotated[float, Field(ge=0.0, le=1.0)]
    individual: Annotated[float, Field(ge=0.0, le=1.0)]


class GAConfig(BaseModel):
    """Settings of the genetic planner; defaults are the paper's (Section IV.A, Table II)."""

    model_config = _CONFIG
    population: Annotated[int, Field(ge=2)] = 30
    generations: Annotated[int, Field(ge=1)] = 100
    stall_generations: Annotated[int, Field(ge=1)] | None = None
    crossover: Rate = Rate(generation=0.7, individual=0.6)
    mutation: Rate = Rate(generation=0.4, individual=0.3)
    repair: Rate = Rate(generation=0.85, individual=0.8)
    gene_inversion: Rate = Rate(generation=0.1, individual=0.05)
    block_inversion: Rate = Rate(generation=0.05, individual=0.5)


def crowd_threshold(value: Any) -> int | None:
    """The count of a ``planner.dynamic.crowd`` value, None for ``never``.

    Parameters
    ----------
    value : int or "never"
        The value.

    Returns
    -------
    int or None

    Raises
    ------
    ValueError
        For anything else (``must be an integer >= 1 or never, got ...``).

    Examples
    --------
    >>> crowd_threshold(10), crowd_threshold("never")
    (10, None)
    """
    if value == "never":
        return None
    if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
        return int(value)
    raise ValueError(f"must be an integer >= 1 or never, got {value!r}")


class DynamicConfig(BaseModel):
    """Settings of the on-line (W/A C) planner and of the simulator."""

    model_config = _CONFIG
    trap_wait: Annotated[float, Field(gt=0.0)] = 3.0
    sensing_period: Annotated[float, Field(gt=0.0)] = 0.1
    speed_step: Annotated[float, Field(gt=0.0)] = 0.1
    timeout_s: Annotated[float, Field(gt=0.0)] | None = None
    crowd: Annotated[int, Field(ge=1)] | Literal["never"] = "never"

    @field_validator("crowd", mode="before")
    @classmethod
    def _crowd_count_or_never(cls, v: Any) -> Any:
        crowd_threshold(v)
        return v


class PlannerConfig(BaseModel):
    """The ``planner`` section: global method, seed, GA and dynamic settings."""

    model_config = _CONFIG
    method: Literal["ga", "exact"] = "ga"
    seed: Annotated[int, Field(ge=0)] = 0
    ga: GAConfig = GAConfig()
    dynamic: DynamicConfig = DynamicConfig()


class Robot(BaseModel):
    """The robot: a point with a cruise speed, a top speed and a sensor radius."""

    model_config = _CONFIG
    start: Point
    goal: Point
    speed: Annotated[float, Field(gt=0.0)]
    max_speed: Annotated[float, Field(gt=0.0)]
    sensor_range: Annotated[float, Field(gt=0.0)]

    @model_validator(mode="after")
    def _max_speed_at_least_speed(self) -> Robot:
        if self.max_speed < self.speed:
            raise _Located(
                f"must be >= speed ({self.speed:g}), got {self.max_speed:g}", ("max_speed",)
            )
        return self


class Leg(BaseModel):
    """One constant-velocity leg of a moving obstacle."""

    model_config = _CONFIG
    velocity: Point
    duration: Annotated[float, Field(ge=0.0)]


class DynamicObstacle(BaseModel):
    """A moving obstacle: ``shape`` around its reference point, which appears at ``start``
    at time ``appear`` and then follows ``legs``; after the last leg it stands still. It
    vanishes at time ``disappear`` when that is given (it exists for ``appear <= t <
    disappear``); absent, it never does."""

    model_config = _CONFIG
    shape: Polygon
    start: Point
    appear: Annotated[float, Field(ge=0.0)] = 0.0
    disappear: Annotated[float, Field(ge=0.0)] | None = Field(
        None, description="time it vanishes, s, > appear (absent: never)")
    legs: list[Leg] = []

    @model_validator(mode="after")
    def _disappear_after_appear(self) -> DynamicObstacle:
        if self.disappear is not None and self.disappear <= self.appear:
            raise _Located(
                f"must be > appear ({self.appear:g}), got {self.disappear:g}", ("disappear",)
            )
        return self

    @field_validator("shape")
    @classmethod
    def _shape_simple(cls, v: list[list[float]]) -> list[list[float]]:
        problem = _polygon_problem(v)
        if problem:
            raise ValueError(problem)
        return v


class Scenario(BaseModel):
    """A whole scenario: world, margin, robot, static and moving obstacles, planner settings.

    Attributes follow the file format one to one; see the README for their meaning.
    """

    model_config = _CONFIG
    version: Literal[1]
    name: str | None = None
    world: Annotated[list[Number], Field(min_length=4, max_length=4)]
    margin: Annotated[float, Field(ge=0.0)]
    enlarge: Literal["bbox", "offset"] = "bbox"
    robot: Robot
    static_obstacles: list[Polygon] = []
    dynamic_obstacles: list[DynamicObstacle] = []
    planner: PlannerConfig = PlannerConfig()

    @field_validator("version", mode="before")
    @classmethod
    def _version_is_an_integer(cls, v: Any) -> Any:
        if isinstance(v, float):  # Literal[1] would take 1.0
            raise ValueError(f"expected the integer {FORMAT_VERSION}, got the number {v!r}")
        return v

    @field_validator("world")
    @classmethod
    def _world_not_inverted(cls, v: list[float]) -> list[float]:
        xmin, ymin, xmax, ymax = v
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(
                f"world [xmin, ymin, xmax, ymax] is inverted or empty "
                f"(xmax {xmax:g} <= xmin {xmin:g} or ymax {ymax:g} <= ymin {ymin:g})"
            )
        return v

    @field_validator("static_obstacles")
    @classmethod
    def _polygons_simple(cls, v: list[list[list[float]]]) -> list[list[list[float]]]:
        # all at once; a polygon that is not surely fine is looked at closely (same message)
        for k in np.flatnonzero(~surely_simple(v)):
            problem = _polygon_problem(v[k])
            if problem:
                raise _Located(problem, (int(k),))
        return v

    def enlarged_obstacles(self) -> list[np.ndarray]:
        """The static obstacles enlarged by ``margin`` (``enlarge`` mode), in file order."""
        return enlarge_all(self.static_obstacles, self.margin, self.enlarge)

    def with_robot(self, start=None, goal=None) -> Scenario:
        """Return a copy with the robot's start and/or goal replaced (not validated again:
        the loader checks them, :func:`gwac.scenario.scenario_from_dict`).

        Parameters
        ----------
        start, goal : (x, y), optional
            The new start and goal; None keeps the scenario's.

        Returns
        -------
        Scenario
        """
        update = {k: [float(v[0]), float(v[1])] for k, v in (("start", start), ("goal", goal))
                  if v is not None}
        if not update:
            return self
        return self.model_copy(update={"robot": self.robot.model_copy(update=update)})

    def with_planner(self, **changes: Any) -> Scenario:
        """Return a copy with planner settings replaced (e.g. ``method="exact"``, ``seed=3``)."""
        planner = self.planner.model_copy(update=changes)
        return self.model_copy(update={"planner": planner})


class _Located(ValueError):
    """A validator error that knows a sub-location inside its field."""

    def __init__(self, problem: str, loc: tuple[Any, ...]):
        super().__init__(problem)
        self.loc = loc
