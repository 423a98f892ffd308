"""The ``wait`` strategy (gwac.online.wait): stop-and-go along the global path, judged by the
shared simulator and the independent audit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

import gwac
from gwac.maps.generate import generate_scene
from gwac.scenario import load_scenario, scenario_from_dict

DATA = Path(__file__).parent / "data"
SQ = [[-1, -1], [1, -1], [1, 1], [-1, 1]]


def scene(dyn, world=(0, 0, 100, 100), start=(5, 50), goal=(95, 50), margin=1.0):
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": margin, "enlarge": "bbox",
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.5, "max_speed": 3.0,
                  "sensor_range": 20.0},
        "static_obstacles": [], "dynamic_obstacles": dyn,
        "planner": {"method": "exact", "dynamic": {"timeout_s": 300}}})


def mover(start, velocity, duration=200.0, shape=SQ):
    return {"shape": shape, "start": list(start),
            "legs": [{"velocity": list(velocity), "duration": duration}]}


def along_the_path(scn, run):
    """Never off the global path, never faster than cruise."""
    tr = run.trajectory
    path = shapely.LineString(run.plan.path)
    d = shapely.distance(shapely.points(tr[:, 1:]), path)
    assert np.max(d) <= 1e-6
    seg = np.hypot(*np.diff(tr[:, 1:], axis=0).T)
    assert np.max(seg / np.diff(tr[:, 0])) <= scn.robot.speed + 1e-9
    assert run.speeds == [scn.robot.speed] * len(run.speeds)  # never accelerated


def reached(scn, run):
    assert run.strategy == "wait"
    assert run.status == "reached", run.reason
    assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    assert not run.audit.avoidable, run.audit.avoidable
    along_the_path(scn, run)


def stood(run) -> list[tuple[float, float, np.ndarray]]:
    """(from, to, place) of each stretch of the trajectory standing still."""
    tr = run.trajectory
    out = []
    for a, b in zip(tr[:-1], tr[1:], strict=True):
        if np.allclose(a[1:], b[1:], rtol=0.0, atol=1e-12):
            if out and np.allclose(out[-1][2], a[1:]) and abs(out[-1][1] - a[0]) < 1e-9:
                out[-1] = (out[-1][0], b[0], out[-1][2])
            else:
                out.append((a[0], b[0], a[1:].copy()))
    return out


SCENES = ["fig5", "env2", DATA / "online" / "door1.yaml"]


@pytest.mark.parametrize("name", SCENES, ids=lambda p: Path(str(p)).stem)
def test_scenes_reach_along_the_path_with_a_clean_audit(name):
    scn = load_scenario(name)
    run = gwac.simulate(scn, method="exact", strategy="wait")
    reached(scn, run)
    assert run.audit.ok


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_generated_env2_scenes_reach(seed):
    scn = generate_scene("env2", seed=seed)
    run = gwac.simulate(scn, method="exact", strategy="wait")
    reached(scn, run)


def test_a_person_appearing_inside_the_margin_is_the_only_contact():
    scn = load_scenario(DATA / "online" / "popup.yaml")
    run = gwac.simulate(scn, method="exact", strategy="wait")
    reached(scn, run)
    assert run.audit.unavoidable


@pytest.mark.parametrize("name", ["env1", DATA / "online" / "door2.yaml"],
                         ids=["env1", "door2"])
def test_an_obstacle_standing_on_the_path_for_good_holds_it_up_to_the_timeout(name):
    # env1's obstacle 3 ends its last leg on the path and stays; door2's person stands in the
    # near door for good: the baseline never leaves the path, so it stands (safely) until the
    # time-out, where gwac and vo go round
    scn = load_scenario(name)
    run = gwac.simulate(scn, method="exact", strategy="wait")
    assert run.status == "timeout"
    assert run.audit.ok, run.audit.violations
    along_the_path(scn, run)
    last = stood(run)[-1]
    assert last[1] == pytest.approx(run.trajectory[-1, 0])  # standing at the end
    assert last[1] - last[0] > 100.0
    waits = [e for e in run.events if e["kind"] == "wait"]
    blocker = waits[-1]["obstacle"]
    ob = scn.dynamic_obstacles[blocker]
    t_stop = sum(leg.duration for leg in ob.legs)
    assert t_stop < last[0] + 1e-6  # it stood still on the path before the robot's last wait


def test_stands_before_an_obstacle_crossing_the_path():
    # a box crossing y = 50 at x = 30 just when the robot at cruise would get there
    t_cross = (30 - 5) / 1.5
    scn = scene([mover([30, 50 - 1.0 * t_cross], [0.0, 1.0])])
    run = gwac.simulate(scn, method="exact", strategy="wait")
    reached(scn, run)
    assert run.audit.ok and run.audit.min_clearance >= scn.margin - 1e-6
    waits = stood(run)
    assert waits, "it never stood"
    t0, t1, at = max(waits, key=lambda w: w[1] - w[0])
    assert t1 - t0 > 1.0
    assert at[0] < 30 - 1 - scn.margin  # before the box's band, on the path
    assert at[1] == pytest.approx(50.0)
    # it waited for the box to cross: the box's lower edge is past the robot's margin then
    assert 50 - 1.0 * t_cross + 1.0 * t1 - 1.0 >= 50 + scn.margin - 1e-6
    assert [e["obstacle"] for e in run.events if e["kind"] == "wait"] == [0]
    assert 0 in run.conflicting


def test_standing_is_its_rule_even_when_an_obstacle_walks_into_it():
    # head-on along the path: no start time of the crossing is ever free, so the robot stands
    # where the conflict stretch begins, and the box walks into it; the audit counts it
    scn = scene([mover([60, 50], [-1.0, 0.0], duration=40.0)])
    run = gwac.simulate(scn, method="exact", strategy="wait")
    along_the_path(scn, run)
    bad = run.audit.avoidable
    assert bad and all(v["what"] == "dynamic" and v["index"] == 0 for v in bad)
    t = bad[0]["t"]
    assert any(a - 1e-9 <= t <= b + 1e-9 for a, b, _ in stood(run))  # it was standing
