"""The hindsight check of benchmarks/crowd_hindsight.py: its liberal grid robot finds doom
only where there is no way out, its conservative one finds escapes only where there is one."""

import sys
from pathlib import Path

import pytest

from gwac.scenario import scenario_from_dict

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
crowd_hindsight = pytest.importorskip("crowd_hindsight")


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


def test_a_slower_robot_is_caught_where_a_fast_one_escapes():
    # the same short bar, walking at 1.5 m/s: a robot of 0.1 m/s cannot get out of its way
    scn = _scene((0, 0, 20, 20), (10.0, 10.0), 0.5, 10.5, 1.5)
    robot = scn.robot.model_copy(update={"speed": 0.1, "max_speed": 0.1})
    slow = scn.model_copy(update={"robot": robot})
    hs = crowd_hindsight.Hindsight(slow)
    assert hs.escape_ends([10.0, 10.0], 0.0, 1.5, liberal=True) is not None
