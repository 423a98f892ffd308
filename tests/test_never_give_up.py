"""The on-line phase never gives up while moving obstacles are the problem (issue 11).

Every scene here ended ``blocked`` before 0.3.0 (the two repro files are real crowd data, the
others constructed); each test asserts what the independent audit says of the trajectory,
not only the run's status.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gwac
from gwac.geometry.polygons import goal_tolerance
from gwac.online.kinds import EventKind, RunStatus

DATA = Path(__file__).parent / "data"


def _kinds(run):
    return [e["kind"] for e in run.events]


def _ends_at_goal(run, scn):
    miss = np.hypot(*(run.trajectory[-1, 1:] - np.asarray(scn.robot.goal)))
    return miss <= goal_tolerance(scn.world)


@pytest.mark.parametrize("name", ["false-reached.json", "crowd-contact.json"])
def test_real_crowd_repros_reach_the_goal_with_a_clean_audit(name):
    # false-reached: reported reached 9.5 m from the goal, then (0.2.0) blocked;
    # crowd-contact: blocked after coming within 0.295 m of a pedestrian (margin 0.3 m) who
    # appeared between two sensing instants 0.31 m away
    scn = gwac.load_scenario(DATA / name)
    run = gwac.simulate(scn, method="exact")
    assert run.status is RunStatus.REACHED
    assert _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    assert run.audit.min_clearance >= scn.margin - 1e-6 * 20
    assert EventKind.BLOCKED not in _kinds(run)


def test_a_person_standing_in_the_only_door_is_waited_for():
    # stands in the door for 20 s, then walks on: no detour, no other way; the robot keeps
    # standing (trying again every trap wait) and goes through once the door is free
    scn = gwac.load_scenario(DATA / "online" / "door1.yaml")
    run = gwac.simulate(scn)
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    t = run.trajectory
    through = t[np.flatnonzero(t[:, 1] > 10.0)[0], 0]  # first row past the wall
    assert through > 20.0  # not before the person left the door
    assert run.total_wait_s > 10.0


def test_a_person_standing_in_a_door_for_good_makes_the_robot_replan_through_another():
    # the other door is farther than any local detour looks: a new global path around the
    # standing person
    scn = gwac.load_scenario(DATA / "online" / "door2.yaml")
    run = gwac.simulate(scn)
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    replans = [e for e in run.events if e["kind"] == EventKind.REPLAN]
    assert replans and replans[0]["around"] == [0]
    x, y = run.trajectory[:, 1], run.trajectory[:, 2]
    i = np.flatnonzero((x[:-1] < 30.0) & (x[1:] >= 30.0))
    assert len(i) == 1  # crosses the wall once, by the far door (y in [60, 62])
    y_cross = np.interp(30.0, x[i[0]:i[0] + 2], y[i[0]:i[0] + 2])
    assert 60.0 < y_cross < 62.0


def test_an_obstacle_appearing_on_the_robot_is_evaded_and_the_run_goes_on():
    # appears with the robot inside its margin: no safe action exists; the robot takes the
    # move that keeps the greatest clearance, and the only violation is that unavoidable one
    scn = gwac.load_scenario(DATA / "online" / "popup.yaml")
    run = gwac.simulate(scn)
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    evades = [e for e in run.events if e["kind"] == EventKind.EVADE]
    assert evades and evades[0]["t"] == pytest.approx(2.05)
    assert evades[0]["clearance"] < scn.margin
    v = run.audit.violations
    assert v and all(x["what"] == "dynamic" and x["index"] == 0 for x in v)
    assert v[0]["t"] == pytest.approx(2.05)
    assert all(x["unavoidable"] for x in v)
    # clearance grows after the evasive moves: not deeper into the obstacle
    assert run.audit.min_clearance >= evades[0]["clearance"] - 1e-9


def test_a_second_obstacle_nearing_the_waiting_place_is_left_in_time():
    # env2-like seed 2800 (gwac generate --like env2 --seed 2800, frozen), the one avoidable
    # contact of a 10 000-run experiment in 0.5.0: the robot waited, one sensing period at a
    # time, for obstacle 2 to clear its path while obstacle 1 walked at its waiting place; it
    # stood while standing was safe for the next period and evaded only when it was not,
    # and then no move kept clear of both (0.061 m inside obstacle 1's 3 m margin). Now it
    # stands for one period only while the place stays safe for the look-ahead too (0.6.0).
    scn = gwac.load_scenario(DATA / "online" / "env2-seed2800.yaml")
    run = gwac.simulate(scn, method="exact")
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    assert run.audit.min_clearance >= scn.margin - 1e-6 * 300
    evades = [e for e in run.events if e["kind"] == EventKind.EVADE]
    assert evades  # it left the waiting place before obstacle 1 got there


def test_four_obstacles_side_by_side_do_not_squeeze_the_robot():
    # env1-like seed 1692 (frozen): the one avoidable contact of 10 000 runs in 0.6.0-0.8.0.
    # In a pocket between an enlarged static obstacle and four obstacles walking past, no
    # straight move of the fallback's fan kept the margin (it dithered, and two of them
    # squeezed it, 0.057 m deep); the space-time search finds the way out (0.9.0).
    _left_by_an_evade("env1-seed1692.yaml")


def _left_by_an_evade(name: str) -> None:
    """The frozen scene ``name`` reaches its goal with a clean audit, having evaded."""
    scn = gwac.load_scenario(DATA / "online" / name)
    run = gwac.simulate(scn, method="exact")
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    assert run.audit.min_clearance >= scn.margin - 1e-6 * 100
    assert EventKind.EVADE in _kinds(run)


def test_a_closing_pocket_beside_a_standing_obstacle_is_left_on_the_fine_grid():
    # env1-like seed 15425 (gwac generate --like env1 --seed 15425, frozen), one of the three
    # avoidable contacts of seeds 15 000-19 999 in 0.9.2-0.12.0: an obstacle has stopped,
    # two others walk at it on either side of the robot's line, and for 3 s the evades moved
    # the robot back and forth in the closing pocket until one squeezed it (0.15 m inside the
    # 1.5 m margin). The last resort's fourth search, on the grid without slow diagonals,
    # finds the way out (0.12.1).
    _left_by_an_evade("env1-seed15425.yaml")


def _swinging_scene(crowd, timeout_s: float | None) -> gwac.Scenario:
    scn = gwac.load_scenario(DATA / "online" / "env1-seed166-crowd2.yaml")
    return scn.with_planner(dynamic=scn.planner.dynamic.model_copy(
        update={"crowd": crowd, "timeout_s": timeout_s}))


def test_the_crowd_steering_does_not_swing_past_a_vertex_for_good():
    # env1-like seed 166 with crowd: 2 (frozen), one of the 6 timeouts of
    # `env_scan.py --seeds 0 1000 --crowd 2` in 0.12.1, all of this kind: from t = 45 s the
    # robot moved at 2.2 m/s between two points 0.22 m apart with its route's next vertex
    # between them, until the time-out, without an event. A move that passes beside the
    # vertex no longer gets the credit of one that gets there (0.12.2). The W/A C rules
    # arrive after 92 s; 200 s is time enough.
    scn = _swinging_scene(2, 200.0)
    run = gwac.simulate(scn, method="exact")
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations
    assert EventKind.CROWD in _kinds(run)  # it did steer


def test_the_swinging_scene_is_reached_by_the_paper_rules():
    # the same scene without the crowd steering (and the generated scene's own time-out):
    # the W/A C rules reach the goal
    scn = _swinging_scene("never", None)
    run = gwac.simulate(scn, method="exact")
    assert run.status is RunStatus.REACHED and _ends_at_goal(run, scn)
    assert run.audit.ok, run.audit.violations


def _crowd(seed: int, n: int) -> gwac.Scenario:
    """A small random crowd crossing the robot's way (hexagon people, legs of 0.4 s)."""
    rng = np.random.default_rng(seed)
    hexagon = [[0.25 * np.cos(a), 0.25 * np.sin(a)] for a in np.arange(6) * np.pi / 3]
    obs = []
    for _ in range(n):
        p = rng.uniform([1, 1], [11, 7])
        legs = []
        for _ in range(int(rng.integers(5, 40))):
            v = rng.normal(0, 0.8, 2) if rng.random() > 0.2 else np.zeros(2)
            legs.append({"velocity": v.round(3).tolist(), "duration": 0.4})
        obs.append({"shape": hexagon, "start": p.round(3).tolist(),
                    "appear": float(rng.choice([0.0, rng.uniform(0, 8)]).round(2)),
                    "legs": legs})
    return gwac.scenario_from_dict({
        "version": 1, "world": [0, 0, 12, 8], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [0.5, 4], "goal": [11.5, 4], "speed": 1, "max_speed": 2,
                  "sensor_range": 6},
        "dynamic_obstacles": obs,
        "planner": {"method": "exact", "dynamic": {"timeout_s": 40}}})


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.integers(3, 25))
def test_moving_obstacles_never_end_a_run_before_the_timeout(seed, n):
    scn = _crowd(seed, n)
    run = gwac.simulate(scn)
    assert run.status in (RunStatus.REACHED, RunStatus.TIMEOUT)
    assert EventKind.BLOCKED not in _kinds(run)
    if run.status is RunStatus.REACHED:
        assert _ends_at_goal(run, scn)
        assert all(v["what"] != "goal" for v in run.audit.violations)
    else:
        assert run.trajectory[-1, 0] == pytest.approx(40.0)
