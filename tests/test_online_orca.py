"""The ``orca`` strategy (gwac.online.orca): ORCA through pyrvo, judged by the shared simulator
and the independent audit; the one-line error without pyrvo."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gwac
from gwac.errors import OptionError
from gwac.geometry.predicates import segments_free
from gwac.maps.generate import generate_scene
from gwac.online.context import DynamicContext
from gwac.online.orca import MISSING, missing
from gwac.online.strategy import make_strategy
from gwac.planning.planner import plan
from gwac.scenario import load_scenario, scenario_from_dict
from gwac.scenario.problem import prepare

DATA = Path(__file__).parent / "data"
SQ = [[-1, -1], [1, -1], [1, 1], [-1, 1]]


@pytest.fixture
def rvo():
    return pytest.importorskip("pyrvo")


def scene(dyn, statics=(), world=(0, 0, 100, 100), start=(5, 50), goal=(95, 50), margin=1.0,
          enlarge="bbox", timeout=None):
    dynamic = {} if timeout is None else {"dynamic": {"timeout_s": timeout}}
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": margin, "enlarge": enlarge,
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.5, "max_speed": 3.0,
                  "sensor_range": 20.0},
        "static_obstacles": [list(map(list, p)) for p in statics],
        "dynamic_obstacles": dyn, "planner": {"method": "exact", **dynamic}})


def mover(start, velocity, duration=200.0, shape=SQ):
    return {"shape": shape, "start": list(start),
            "legs": [{"velocity": list(velocity), "duration": duration}]}


def arrived(scn, run):
    """The run says reached, and the audit agrees: the trajectory ends at the goal, no
    violation of the static obstacles, the world or the goal, speeds within max_speed."""
    assert run.strategy == "orca"
    assert run.status == "reached", run.reason
    assert not [v for v in run.audit.violations if v["what"] != "dynamic"], run.audit.violations
    tr = run.trajectory
    assert np.allclose(tr[-1, 1:], scn.robot.goal)
    assert np.all(np.diff(tr[:, 0]) > 0)
    seg = np.hypot(*np.diff(tr[:, 1:], axis=0).T)
    assert np.max(seg / np.diff(tr[:, 0])) <= scn.robot.max_speed + 1e-6


SCENES = ["fig5", "env1", "env2", DATA / "online" / "door1.yaml",
          DATA / "online" / "door2.yaml", DATA / "env1-seed6.yaml"]


@pytest.mark.parametrize("name", SCENES, ids=lambda p: Path(str(p)).stem)
def test_built_in_and_door_scenes_reach_with_a_clean_audit(rvo, name):
    scn = load_scenario(name)
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert run.audit.ok, run.audit.violations


@pytest.mark.parametrize(("like", "seed"), [("env1", 0), ("env1", 3), ("env2", 1)])
def test_generated_scenes_reach_with_a_clean_audit(rvo, like, seed):
    scn = generate_scene(like, seed=seed)
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert not run.audit.avoidable, run.audit.avoidable


def test_a_person_that_pops_up_inside_the_margin_is_the_only_contact(rvo):
    scn = load_scenario(DATA / "online" / "popup.yaml")
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert not run.audit.avoidable and run.audit.unavoidable


@pytest.mark.parametrize("name", ["crowd-contact.json", "false-reached.json"])
def test_recorded_crowds_reach_and_touch_only_people(rvo, name):
    # ORCA is reciprocal: it takes half of each avoidance and the replayed people take none,
    # so it may come inside a person's margin; it never touches the static obstacles, the
    # world, and it ends at the goal
    scn = load_scenario(DATA / name)
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert run.audit.min_clearance > 0.0  # never into a body


def test_head_on_obstacle_is_passed_aside(rvo):
    scn = scene([mover([60, 50], [-1.0, 0.0])])
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert run.audit.ok, run.audit.violations
    assert 0 in run.conflicting
    assert np.max(np.abs(run.trajectory[:, 2] - 50.0)) > 1.0  # it left the straight line


def test_empty_scene_goes_straight_at_cruise(rvo):
    scn = scene([])
    run = gwac.simulate(scn, method="exact", strategy="orca")
    arrived(scn, run)
    assert run.distance_m == pytest.approx(90.0)
    assert run.arrival_time_s == pytest.approx(90.0 / 1.5, abs=1e-4)
    assert [e["kind"] for e in run.events] == ["reached"]


def test_without_pyrvo_it_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrvo", None)  # import pyrvo fails, find_spec is None
    assert missing() == MISSING == "strategy orca needs pyrvo: pip install gwac[peers]"
    ctx = DynamicContext.from_problem(load_scenario("fig5"))
    with pytest.raises(OptionError) as err:
        make_strategy("orca", ctx)
    assert str(err.value) == MISSING and "\n" not in str(err.value)
    with pytest.raises(OptionError, match="needs pyrvo"):
        gwac.simulate(load_scenario("fig5"), method="exact", strategy="orca")
    # the other strategies are unaffected
    assert make_strategy("wait", ctx).name == "wait"


def test_missing_is_none_with_pyrvo(rvo):
    assert missing() is None


BOXES = st.lists(st.tuples(st.floats(8, 32), st.floats(3, 17), st.floats(0.5, 2.5),
                           st.floats(0.5, 2.5)), min_size=1, max_size=4)
MOVERS = st.lists(st.tuples(st.floats(5, 35), st.floats(1, 19), st.floats(-1.5, 1.5),
                            st.floats(-1.5, 1.5)), min_size=0, max_size=6)


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(boxes=BOXES, movers=MOVERS, enlarge=st.sampled_from(["bbox", "offset"]))
def test_moves_never_enter_the_enlarged_static_obstacles(boxes, movers, enlarge):
    pytest.importorskip("pyrvo")
    statics = [[[x - w, y - h], [x + w, y - h], [x + w, y + h], [x - w, y + h]]
               for x, y, w, h in boxes]
    dyn = [mover([x, y], [vx, vy], duration=60.0) for x, y, vx, vy in movers]
    try:
        scn = scene(dyn, statics=statics, world=(0, 0, 40, 20), start=(1.5, 10),
                    goal=(38.5, 10), margin=0.5, enlarge=enlarge, timeout=60.0)
        problem = prepare(scn)
    except Exception:  # start or goal inside an obstacle: not a scene
        return
    if not plan(problem, "exact").ok:
        return
    run = gwac.simulate(problem, method="exact", strategy="orca")
    tr = run.trajectory
    moved = np.hypot(*np.diff(tr[:, 1:], axis=0).T) > 0
    P, Q = tr[:-1, 1:][moved], tr[1:, 1:][moved]
    assert np.all(segments_free(P, Q, problem.packed, problem.tol))
    assert not [v for v in run.audit.violations if v["what"] in ("static", "world")]
