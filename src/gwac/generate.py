"""Random scenes: paper-like environments (``gwac generate``) and benchmark scenes.

Static obstacles are placed on a jittered grid, one per cell at most, so enlarged obstacles
never overlap and start and goal (in opposite corners) stay free. Every random choice draws
from one ``numpy.random.Generator`` made from the seed: same arguments, same scene.
"""

from __future__ import annotations

import math

import numpy as np

from .scenario import Scenario, scenario_from_dict

__all__ = ["random_polygon", "random_static_scene", "generate_scene", "LIKE"]

#: Parameters of the paper-like environments (Table I): obstacles, moving obstacles,
#: world side (m), enlargement mode, shapes.
LIKE = {
    "env1": {"obstacles": 8, "moving": 8, "side": 100.0, "enlarge": "bbox", "shapes": "convex",
             "margin": 1.5, "speed": 1.5, "max_speed": 5.0, "sensor_range": 20.0},
    "env2": {"obstacles": 20, "moving": 7, "side": 300.0, "enlarge": "offset",
             "shapes": "convex", "margin": 3.0, "speed": 1.5, "max_speed": 5.0,
             "sensor_range": 30.0},
}


def random_polygon(rng: np.random.Generator, center, radius: float, kind: str = "convex",
                   ) -> list[list[float]]:
    """A random polygon inside the disc (``center``, ``radius``).

    ``kind`` is ``"rect"`` (axis-aligned rectangle) or ``"convex"`` (3 to 6 vertices on a
    jittered circle, so convex, counter-clockwise).
    """
    cx, cy = center
    if kind == "rect":
        a = rng.uniform(0.35, 0.7) * radius
        b = rng.uniform(0.35, 0.7) * radius
        return [[cx - a, cy - b], [cx + a, cy - b], [cx + a, cy + b], [cx - a, cy + b]]
    k = int(rng.integers(3, 7))
    base = rng.uniform(0, 2 * math.pi)
    gaps = rng.uniform(0.6, 1.4, size=k)
    angles = base + np.cumsum(gaps) / gaps.sum() * 2 * math.pi
    radii = rng.uniform(0.6, 1.0, size=k) * radius
    pts = np.column_stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)])
    from shapely.geometry import MultiPoint

    hull = MultiPoint(pts).convex_hull
    coords = np.asarray(hull.exterior.coords)[:-1]
    return np.round(coords, 3).tolist()


def _grid_obstacles(rng, n, side, margin, shapes, keep_free, cells_per_side=None):
    """Place ``n`` obstacles in distinct cells of a jittered grid over [0, side]^2."""
    m = cells_per_side or max(2, math.ceil(math.sqrt(n * 1.6)))
    cell = side / m
    centers = [((i + 0.5) * cell, (j + 0.5) * cell) for j in range(m) for i in range(m)]
    usable = [c for c in centers
              if all(math.dist(c, p) > cell * 0.9 for p in keep_free)]
    if len(usable) < n:
        raise ValueError(f"cannot place {n} obstacles in a {m} x {m} grid")
    chosen = rng.choice(len(usable), size=n, replace=False)
    # room for the obstacle and its enlargement inside half a cell, leaving a corridor
    radius_max = cell / 2 - margin * math.sqrt(2) - cell * 0.08
    polys = []
    for idx in chosen:
        cx, cy = usable[int(idx)]
        r = rng.uniform(0.55, 1.0) * radius_max
        jitter = (radius_max - r) * 0.9
        c = (cx + rng.uniform(-jitter, jitter), cy + rng.uniform(-jitter, jitter))
        kind = shapes if shapes != "mixed" else ("rect" if rng.random() < 0.5 else "convex")
        polys.append(random_polygon(rng, c, r, kind))
    return polys


def random_static_scene(n_obstacles: int, seed: int = 0, shapes: str = "mixed",
                        margin: float = 1.0, enlarge: str = "bbox",
                        density_side: float = 100.0 / math.sqrt(8)) -> Scenario:
    """A benchmark scene of ``n_obstacles`` static obstacles at constant density.

    The world side grows as ``density_side * sqrt(n_obstacles)`` (100 m for 8 obstacles);
    start and goal sit near opposite corners.
    """
    rng = np.random.default_rng(seed)
    side = density_side * math.sqrt(n_obstacles)
    start, goal = (0.02 * side, 0.02 * side), (0.98 * side, 0.98 * side)
    polys = _grid_obstacles(rng, n_obstacles, side, margin, shapes, [start, goal])
    return scenario_from_dict({
        "version": 1, "name": f"random-{n_obstacles}-{shapes}-seed{seed}",
        "world": [0.0, 0.0, side, side], "margin": margin, "enlarge": enlarge,
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.5, "max_speed": 5.0,
                  "sensor_range": 20.0},
        "static_obstacles": polys,
    })


def generate_scene(like: str = "env1", n_obstacles: int | None = None,
                   n_moving: int | None = None, seed: int = 0) -> Scenario:
    """A random scene of the kind of the paper's Environment 1 or 2.

    Parameters
    ----------
    like : {"env1", "env2"}
        Environment 1: 8 static obstacles (32 vertices, bbox enlargement) in about 100 m
        square. Environment 2: 20 static obstacles (about 90 vertices, offset enlargement) in
        about 300 m square.
    n_obstacles, n_moving : int, optional
        Override the numbers of static and moving obstacles.
    seed : int
        Same seed, same scene.
    """
    if like not in LIKE:
        raise ValueError(f"unknown kind {like!r} (choose from {', '.join(LIKE)})")
    p = LIKE[like]
    n = p["obstacles"] if n_obstacles is None else int(n_obstacles)
    rng = np.random.default_rng(seed)
    side = p["side"] * math.sqrt(n / p["obstacles"])
    start, goal = [0.05 * side, 0.05 * side], [0.95 * side, 0.92 * side]
    polys = _grid_obstacles(rng, n, side, p["margin"], p["shapes"], [start, goal],
                            cells_per_side=max(3, math.ceil(math.sqrt(n * 1.5))))
    data = {
        "version": 1, "name": f"{like}-like seed {seed}",
        "world": [0.0, 0.0, side, side], "margin": p["margin"], "enlarge": p["enlarge"],
        "robot": {"start": start, "goal": goal, "speed": p["speed"],
                  "max_speed": p["max_speed"], "sensor_range": p["sensor_range"]},
        "static_obstacles": polys,
        "planner": {"seed": int(seed)},
    }
    m = p["moving"] if n_moving is None else int(n_moving)
    if m:
        data["dynamic_obstacles"] = _moving_obstacles(rng, data, m, like)
    return scenario_from_dict(data)


def _moving_obstacles(rng, data, m, like):
    """Moving obstacles timed to cross the planned path (filled in by issue 5's generator)."""
    return []
