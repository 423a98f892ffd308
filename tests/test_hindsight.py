"""The hindsight check of benchmarks/crowd_hindsight.py: its liberal grid robot finds doom
only where there is no way out, its conservative one finds escapes only where there is one."""

import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gwac.evaluation import audit
from gwac.scenario import scenario_from_dict

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
import crowd_hindsight  # noqa: E402


def _scene(world, robot, bar_half_length, bar_y, speed):
    """A robot and one person: a bar (half-length ``bar_half_length``, 0.2 m thick) at
    height ``bar_y`` above the robot's x, walking down (-y) at ``speed``; margin 0.3."""
    x = robot[0]
    bar = [[-bar_half_length, -0.1], [bar_half_length, -0.1], [bar_half_length, 0.1],
           [-bar_half_length, 0.1]]
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": 0.3, "enlarge": "offset",
        "robot": {"start": list(robot), "goal": [world[2] - 0.5, world[3] - 0.5],
                  "speed": 1.0, "max_speed": 2.0, "sensor_range": 6.0},
        "dynamic_obstacles": [{"shape": bar, "start": [x, bar_y],
                               "legs": [{"velocity": [0.0, -speed], "duration": 20.0}]}],
        "planner": {"method": "exact"},
    })


def test_a_bar_across_a_small_world_dooms_the_robot():
    # the bar spans the 2 m wide world: fleeing down at 2 m/s, the robot meets the bottom
    # edge at 0.5 s and the bar's margin reaches it at about 0.73 s
    scn = _scene((0, 0, 2, 2), (1.0, 1.0), 2.0, 1.5, 1.5)
    hs = crowd_hindsight.Hindsight(scn)
    t = hs.escape_ends([1.0, 1.0], 0.0, 1.0, liberal=True)
    assert t is not None and 0.6 <= t <= 0.8
    assert hs.escape_ends([1.0, 1.0], 0.0, 1.0, liberal=False) is not None  # no sure escape


def test_a_short_bar_in_the_open_lets_the_robot_step_aside():
    scn = _scene((0, 0, 20, 20), (10.0, 10.0), 0.5, 10.5, 1.5)
    hs = crowd_hindsight.Hindsight(scn)
    assert hs.escape_ends([10.0, 10.0], 0.0, 1.5, liberal=False) is None  # a sure escape
    assert hs.escape_ends([10.0, 10.0], 0.0, 1.5, liberal=True) is None
    path = hs.escape_path([10.0, 10.0], 0.0, 1.0)
    assert path[0].tolist() == [0.0, 10.0, 10.0] and path[-1, 0] == 1.0
    assert audit(scn, path).ok  # the way out keeps the margin, by the exact audit


def test_a_slower_robot_is_caught_where_a_fast_one_escapes():
    # the same short bar, walking at 1.5 m/s: a robot of 0.1 m/s cannot get out of its way
    scn = _scene((0, 0, 20, 20), (10.0, 10.0), 0.5, 10.5, 1.5)
    robot = scn.robot.model_copy(update={"speed": 0.1, "max_speed": 0.1})
    slow = scn.model_copy(update={"robot": robot})
    hs = crowd_hindsight.Hindsight(slow)
    assert hs.escape_ends([10.0, 10.0], 0.0, 1.5, liberal=True) is not None


def _walls(lifetime):
    """Four walls round a robot at (2, 2), 0.001 m outside its margin, closing in at 0.5 m/s,
    that exist from 0.025 s for ``lifetime`` seconds."""
    g, a = 0.301 + 0.5, 0.025

    def wall(cx, cy, hx, hy, vx, vy):
        return {"shape": [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]], "start": [cx, cy],
                "appear": a, "disappear": a + lifetime,
                "legs": [{"velocity": [vx, vy], "duration": 5.0}]}

    return scenario_from_dict({
        "version": 1, "world": [0, 0, 4, 4], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [2, 2], "goal": [3.5, 3.5], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "dynamic_obstacles": [wall(2 + g, 2, 0.5, 1.5, -0.5, 0), wall(2 - g, 2, 0.5, 1.5, 0.5, 0),
                              wall(2, 2 + g, 1.5, 0.5, 0, -0.5), wall(2, 2 - g, 1.5, 0.5, 0, 0.5)],
        "planner": {"method": "exact"},
    })


def test_people_living_between_two_checks_still_count_for_a_sure_escape():
    # walls that exist for 0.01 s only, between two of the conservative check's instants
    # (every 0.02 s): a robot standing still is caught (the audit says so), and the
    # conservative check must not call it a sure escape
    scn = _walls(0.01)
    assert audit(scn, [[0.0, 2.0, 2.0], [0.1, 2.0, 2.0]]).avoidable
    assert crowd_hindsight.Hindsight(scn).escape_ends([2, 2], 0.0, 0.1, liberal=False) is not None


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**16), n=st.integers(1, 6))
def test_a_sure_escape_is_never_a_sure_doom_and_passes_the_audit(seed, n):
    # random walkers round the robot, some appearing or vanishing within the window: the two
    # checks may both be unsure, but never contradict each other, and the conservative
    # check's way out, rebuilt from its grid, keeps every margin by the exact audit
    rng = np.random.default_rng(seed)
    dyn = []
    for _ in range(n):
        p = rng.uniform(-1.5, 1.5, 2)
        v = rng.uniform(-1.5, 1.5, 2)
        a = float(rng.choice([0.0, rng.uniform(0.0, 0.8)]))
        dyn.append({"shape": [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]],
                    "start": (np.array([5.0, 5.0]) + p).tolist(), "appear": a,
                    "disappear": a + float(rng.uniform(0.05, 2.0)),
                    "legs": [{"velocity": v.tolist(), "duration": 5.0}]})
    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 10, 10], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [5, 5], "goal": [9, 9], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "dynamic_obstacles": dyn, "planner": {"method": "exact"},
    })
    hs = crowd_hindsight.Hindsight(scn, cell=0.01)
    path = hs.escape_path([5.0, 5.0], 0.0, 0.6)
    if path is not None:
        assert hs.escape_ends([5.0, 5.0], 0.0, 0.6, liberal=True) is None
        # the way out itself, audited exactly: no violation, within the top speed
        assert audit(scn, path).ok
        speed = np.hypot(*np.diff(path[:, 1:], axis=0).T) / np.diff(path[:, 0])
        assert speed.max() <= 2.0 + 1e-9


def test_a_gap_narrower_than_two_margins_is_no_way_out():
    # a wall across the world comes down on the robot at 1.5 m/s; below it a fence of people
    # standing still leaves a gap of 0.56 m, which their 0.3 m margins close: no way out
    # (a check that let the robot through the gap would fail the audit of its path)
    def block(x0, x1, y0, y1, v=0.0):
        return {"shape": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]], "start": [0.0, 0.0],
                "legs": [{"velocity": [0.0, v], "duration": 5.0}]}

    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 10, 10], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [5.0, 4.95], "goal": [9, 9], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "dynamic_obstacles": [block(0.0, 10.0, 5.301, 5.5, -1.5), block(0.5, 4.72, 4.1, 4.5),
                              block(5.28, 9.5, 4.1, 4.5)],
        "planner": {"method": "exact"},
    })
    hs = crowd_hindsight.Hindsight(scn)
    assert hs.escape_path([5.0, 4.95], 0.0, 0.5) is None
    assert hs.escape_ends([5.0, 4.95], 0.0, 0.5, liberal=True) is not None  # certainly caught
    # with the fence's gap 0.1 m wider the robot slips through, and its path passes the audit
    wide = scn.model_copy(update={"dynamic_obstacles": scenario_from_dict({
        "version": 1, "world": [0, 0, 10, 10], "margin": 0.3,
        "robot": {"start": [5.0, 4.95], "goal": [9, 9], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "dynamic_obstacles": [block(0.0, 10.0, 5.301, 5.5, -1.5), block(0.5, 4.62, 4.1, 4.5),
                              block(5.38, 9.5, 4.1, 4.5)]}).dynamic_obstacles})
    path = crowd_hindsight.Hindsight(wide).escape_path([5.0, 4.95], 0.0, 0.5)
    assert path is not None and audit(wide, path).ok


def _walled(seed, n):
    """A bbox-enlarged static box whose enlarged side the robot stands on (x = 4.7), and
    ``n`` random walkers near it."""
    rng = np.random.default_rng(seed)
    dyn = []
    for _ in range(n):
        p = rng.uniform([0.5, -1.5], [1.5, 1.5])
        v = rng.uniform(-1.5, 1.5, 2)
        dyn.append({"shape": [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]],
                    "start": (np.array([4.7, 5.0]) + p).tolist(),
                    "legs": [{"velocity": v.tolist(), "duration": 5.0}]})
    return scenario_from_dict({
        "version": 1, "world": [0, 0, 10, 10], "margin": 0.3, "enlarge": "bbox",
        "robot": {"start": [4.7, 5.0], "goal": [9, 9], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "static_obstacles": [[[3.0, 4.0], [4.4, 4.0], [4.4, 6.0], [3.0, 6.0]]],
        "dynamic_obstacles": dyn, "planner": {"method": "exact"},
    })


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**16), n=st.integers(0, 4))
def test_a_way_out_past_walls_stays_out_of_them(seed, n):
    # the robot on the boundary of an enlarged (bbox) static obstacle, walkers about: the
    # conservative check's way out never enters the enlarged obstacle (the planner's test),
    # keeps every margin by the exact audit, and the liberal check does not contradict it
    from gwac.geometry.predicates import pack_polygons, segments_free
    from gwac.online.context import prepare

    scn = _walled(seed, n)
    walls = prepare(scn).polygons
    hs = crowd_hindsight.Hindsight(scn, cell=0.01, walls=walls)
    path = hs.escape_path([4.7, 5.0], 0.0, 0.6)
    if n == 0:
        assert path is not None  # nobody about: the wall alone does not hold the robot
    if path is None:
        return
    assert hs.escape_ends([4.7, 5.0], 0.0, 0.6, liberal=True) is None
    pts = path[:, 1:]
    assert segments_free(pts[:-1], pts[1:], pack_polygons(walls), hs.tol).all()
    assert audit(scn, path).ok
    speed = np.hypot(*np.diff(pts, axis=0).T) / np.diff(path[:, 0])
    assert speed.max() <= 2.0 + 1e-9

