"""Scenes from elsewhere: random paper-like environments (:mod:`gwac.maps.generate`) and
occupancy-grid maps, MovingAI ``.map`` and ROS map_server YAML + PGM/PNG
(:mod:`gwac.maps.gridmap`, whose blocked cells :mod:`gwac.maps.polygonize` turns into simple
polygons), and recorded pedestrian trajectories (ETH/UCY) as moving obstacles
(:mod:`gwac.maps.crowd`)."""

from __future__ import annotations

from .crowd import Crowd, CrowdWindow, body_polygon, crowd_names, crowd_scenario, load_crowd
from .generate import LIKE, generate_scene, random_polygon, random_static_scene
from .gridmap import GridMap, load_grid_map, read_pgm, scenario_from_grid
from .polygonize import polygonize

__all__ = ["generate_scene", "random_static_scene", "random_polygon", "LIKE",
           "GridMap", "load_grid_map", "read_pgm", "scenario_from_grid", "polygonize",
           "Crowd", "CrowdWindow", "body_polygon", "crowd_names", "crowd_scenario", "load_crowd"]
