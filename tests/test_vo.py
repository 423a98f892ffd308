"""The ``vo`` strategy (gwac.online.vo): runs judged by the shared simulator and audit, and
its choice checked against an independent brute-force sampling in time."""

import functools
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from gwac.api import simulate
from gwac.geometry.polygons import enlarge_polygon
from gwac.online.context import DynamicContext
from gwac.online.route import Route, Sensed
from gwac.online.vo import VOStrategy
from gwac.planning.queries import QueryPlanner
from gwac.scenario import load_scenario, scenario_from_dict

DATA = Path(__file__).parent / "data"
SQ = [[-1, -1], [1, -1], [1, 1], [-1, 1]]


def scene(dyn, statics=(), max_speed=3.0, world=(0, 0, 100, 100), start=(5, 50), goal=(95, 50),
          margin=1.0, enlarge="bbox"):
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": margin, "enlarge": enlarge,
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.5,
                  "max_speed": max_speed, "sensor_range": 20.0},
        "static_obstacles": [list(map(list, p)) for p in statics],
        "dynamic_obstacles": dyn,
        "planner": {"method": "exact"},
    })


def mover(start, velocity, duration=200.0, shape=SQ):
    return {"shape": shape, "start": list(start),
            "legs": [{"velocity": list(velocity), "duration": duration}]}


def check(scn, run):
    """A vo run that must reach: status, audit, the trajectory ends at the goal, speeds."""
    assert run.strategy == "vo"
    assert run.status == "reached", run.reason
    assert run.audit.ok, run.audit.violations
    tr = run.trajectory
    assert np.allclose(tr[-1, 1:], scn.robot.goal)
    assert np.all(np.diff(tr[:, 0]) > 0)
    seg = np.hypot(*np.diff(tr[:, 1:], axis=0).T)
    assert np.max(seg / np.diff(tr[:, 0])) <= scn.robot.max_speed + 1e-6


def test_empty_scene_goes_straight_at_cruise():
    scn = scene([])
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)
    straight = math.dist(scn.robot.start, scn.robot.goal) / scn.robot.speed
    assert abs(run.arrival_time_s - straight) <= scn.planner.dynamic.sensing_period
    assert run.distance_m == pytest.approx(math.dist(scn.robot.start, scn.robot.goal))
    assert [e["kind"] for e in run.events] == ["reached"]


def test_head_on_obstacle_is_passed():
    scn = scene([mover([60, 50], [-1.0, 0.0])])
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)
    assert 0 in run.conflicting  # it blocked the straight velocity at some decision
    # it left the straight line to get past
    assert np.max(np.abs(run.trajectory[:, 2] - 50.0)) > 2.0


def test_crossing_obstacles():
    # each would be on the robot's straight way (y = 50) when a robot at cruise gets there
    def crossing(x, v):
        t = (x - 5) / 1.5
        return mover([x - v[0] * t, 50 - v[1] * t], v)

    dyn = [crossing(30, [0.0, 1.0]), crossing(50, [0.0, -1.2]), crossing(60, [-0.5, 0.5]),
           crossing(70, [0.0, 0.8]), crossing(85, [0.0, -0.6])]
    scn = scene(dyn)
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)
    assert len(run.conflicting) >= 3  # they blocked the straight velocity


@pytest.mark.parametrize("name", ["fig5", "env1", "env2"])
def test_paper_like_scenes(name):
    scn = load_scenario(name)
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)


@pytest.mark.parametrize("name", ["crowd-contact.json", "false-reached.json"])
def test_recorded_crowds(name):
    scn = load_scenario(DATA / name)
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)


BOX = [[18, 6], [22, 6], [22, 14], [18, 14]]


@pytest.mark.parametrize("with_problem", [True, False])
def test_replans_when_the_target_is_hidden(with_problem):
    scn = scene([], statics=[BOX], world=(0, 0, 40, 20), start=(5, 10), goal=(35, 10))
    ctx = DynamicContext.from_problem(scn)
    if not with_problem:  # replanning from the context's packed static obstacles alone
        ctx.problem = None
    vo = VOStrategy(ctx)
    assert (vo.problem is not None) == with_problem
    pos = np.array([20.0, 16.5])  # above the box: the segment to (17, 5) crosses it
    route = Route([pos, [17, 5], [23, 5], [35, 10]])
    d = vo.decide(3.0, route, [])
    assert any(e["kind"] == "replan" for e in d.events)
    expected = QueryPlanner(scn).plan(pos, (35, 10))
    assert expected.ok
    assert np.allclose(d.route.points[0], pos) and np.allclose(d.route.points[-1], (35, 10))
    # the move lies on the new exact path: same length from the robot to the goal
    assert d.route.length == pytest.approx(expected.length)
    assert d.kind == "cruise" and d.speed == pytest.approx(scn.robot.speed)


CORNER = [(x0, speed) for x0 in (24, 26, 28, 30) for speed in (0.8, 1.2)]


@functools.cache
def corner_run(x0, speed):
    """A person walks along the top of the box towards the robot, over the corner it heads
    for (start and goal a little above the box's middle, so that the way over the top is
    strictly the shortest, whichever way the exact planner breaks a tie)."""
    scn = scene([mover([x0, 15.5], [-speed, 0.0])], statics=[BOX], world=(0, 0, 40, 20),
                start=(5, 10.2), goal=(35, 10.2), margin=0.5)
    return scn, simulate(scn, method="exact", strategy="vo")


@pytest.mark.parametrize(("x0", "speed"), CORNER)
def test_person_along_the_box_against_the_robot(x0, speed):
    scn, run = corner_run(x0, speed)
    check(scn, run)
    # it goes round the person, not in front of it all the way back
    assert run.arrival_time_s < 2.0 * run.plan.length / scn.robot.speed
    qp = QueryPlanner(scn)
    for e in run.events:  # a replan is the exact shortest path from where the robot stood
        if e["kind"] == "replan":
            path = np.asarray(e["path"])
            assert np.allclose(path[-1], scn.robot.goal)
            expected = qp.plan(path[0], scn.robot.goal)
            assert np.sum(np.hypot(*np.diff(path, axis=0).T)) == pytest.approx(expected.length)


def test_pushed_round_the_corner_it_replans():
    # in some of those runs the person pushes the robot back round the corner, where the next
    # vertex is hidden behind the box
    assert any(e["kind"] == "replan" for c in CORNER for e in corner_run(*c)[1].events)


def test_replans_around_a_person_standing_in_the_way():
    # the shortest way goes over the box, where a person stands between box and world border
    big = (np.array(SQ) * 2).tolist()
    scn = scene([mover([20, 16.5], [0.0, 0.0], shape=big)], statics=[BOX],
                world=(0, 0, 40, 19), start=(5, 11), goal=(35, 11), margin=0.5)
    run = simulate(scn, method="exact", strategy="vo")
    assert np.all(run.plan.path[:, 1] >= 11)  # planned over the top
    check(scn, run)
    around = [e for e in run.events if e["kind"] == "replan" and e["around"] == [0]]
    assert around
    path = np.asarray(around[0]["path"])
    assert np.min(path[:, 1]) < 6  # the new way goes under the box
    assert np.max(run.trajectory[run.trajectory[:, 0] > around[0]["t"], 2]) < 15.0


def test_static_scene_with_movers_near_the_box():
    dyn = [mover([23, 4.0], [-0.8, 0.0]), mover([15, 16.0], [0.8, 0.0]),
           mover([30, 3], [-0.3, 0.6])]
    scn = scene(dyn, statics=[BOX], world=(0, 0, 40, 20), start=(5, 10), goal=(35, 10),
                margin=0.5)
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)


def test_goal_within_one_period_is_reached_exactly():
    scn = scene([], start=(50, 50), goal=(50.1, 50))  # 0.1 m at 1.5 m/s: one short move
    run = simulate(scn, method="exact", strategy="vo")
    check(scn, run)
    assert run.arrival_time_s == pytest.approx(0.1 / 1.5)


def _ring(n=8, radius=2.9):
    ang = 2 * np.pi * np.arange(n) / n
    return [mover([50 + radius * math.cos(a), 50 + radius * math.sin(a)], [0.0, 0.0])
            for a in ang]


def _sensed(scn, t=0.0):
    return [Sensed(k, t, np.asarray(o.start, float), np.asarray(o.legs[0].velocity, float),
                   np.asarray(o.shape, float)) for k, o in enumerate(scn.dynamic_obstacles)]


def test_stands_when_only_standing_is_free():
    # people standing all around: every move meets one within the horizon, standing does not
    scn = scene(_ring(), start=(50, 50), goal=(90, 50))
    vo = VOStrategy(DynamicContext.from_problem(scn))
    known = _sensed(scn)
    route = Route([[50, 50], [90, 50]])
    d = vo.decide(1.0, route, known)
    assert d.kind == "wait" and d.standing and d.speed == 0.0
    assert np.allclose(d.knots, [[0, 1.0], [0, 1.0 + scn.planner.dynamic.sensing_period]])
    assert [e["kind"] for e in d.events] == ["wait"]
    assert d.obstacle in d.meets and d.meets[0] == 0  # the one straight ahead, first
    again = vo.decide(1.1, route, known)  # still standing: no new event
    assert again.kind == "wait" and again.events == []


def test_evades_out_of_an_obstacle_that_holds_it():
    # an obstacle appeared on the robot: no velocity is free; the one that leaves it soonest
    scn = scene([mover([50.5, 50.0], [0.0, 0.0])], start=(50, 50), goal=(90, 50))
    vo = VOStrategy(DynamicContext.from_problem(scn))
    d = vo.decide(0.0, Route([[50, 50], [90, 50]]), _sensed(scn))
    assert d.kind == "evade" and [e["kind"] for e in d.events] == ["evade"]
    ev = d.events[0]
    assert ev["obstacle"] == 0 and ev["contact_in"] < 0  # it is inside already
    assert 0.0 <= ev["clearance"] < scn.margin
    assert d.speed == pytest.approx(scn.robot.max_speed)
    step = d.route.point_at(d.knots[-1, 0]) - np.array([50.0, 50.0])
    assert step[0] < 0  # away from the obstacle's centre, at 50.5


def test_events_are_few():
    scn = scene([mover([60, 50], [-1.0, 0.0])])
    run = simulate(scn, method="exact", strategy="vo")
    decisions = [e for e in run.events if e["kind"] not in ("detect", "reached")]
    assert len(decisions) <= 10
    assert len(run.decision_times_s) > 10 * len(decisions)


# -- the choice, against brute force ------------------------------------------------------

H = 3.0
SAMPLES = 1200


def _brute_free(pos, vel, obs, polys, grow, horizon=H):
    """Sampled in time: moving at ``vel`` for ``horizon`` s, the robot stays out of every
    polygon (grown by ``grow``; negative: shrunk) at every sample."""
    tau = np.linspace(0.0, horizon, SAMPLES)
    free = np.ones(len(vel), dtype=bool)
    for ob, poly in zip(obs, polys, strict=True):
        g = poly.buffer(grow, join_style="mitre") if grow else poly
        # relative to the obstacle's reference point, as a (n, SAMPLES) array of points
        rel = (pos - ob.q)[None, None, :] + (vel[:, None, :] - ob.v[None, None, :]) \
            * tau[None, :, None]
        inside = shapely.contains_xy(g, rel[..., 0].ravel(), rel[..., 1].ravel())
        free &= ~inside.reshape(len(vel), SAMPLES).any(axis=1)
    return free


obstacle = st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(-2.5, 2.5),
                     st.floats(-2.5, 2.5), st.floats(0.3, 1.5))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(obstacle, min_size=1, max_size=8), heading=st.floats(0, 2 * math.pi),
       mode=st.sampled_from(["bbox", "offset"]))
def test_chosen_velocity_is_free_when_some_is(obs, heading, mode):
    pos = np.array([50.0, 50.0])
    target = pos + 30.0 * np.array([math.cos(heading), math.sin(heading)])
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=(np.array(SQ) * s).tolist())
           for x, y, vx, vy, s in obs]
    scn = scene(dyn, start=pos.tolist(), goal=target.tolist(), margin=0.4, enlarge=mode)
    ctx = DynamicContext.from_problem(scn)
    vo = VOStrategy(ctx, horizon=H)
    known = [Sensed(k, 0.0, np.array([50 + x, 50 + y]), np.array([vx, vy]),
                    np.asarray(dyn[k]["shape"], float)) for k, (x, y, vx, vy, _) in enumerate(obs)]
    t = 0.0
    d = vo.decide(t, Route([pos, target]), known)
    # the chosen velocity, from the decision itself
    (_, t0), (s1, t1) = d.knots[0], d.knots[1]
    v = (d.route.point_at(s1) - pos) / (t1 - t0)
    # the enlarged convex shapes, independently (shapely's hull of the enlargement)
    polys = [shapely.Polygon(enlarge_polygon(ob.shape, scn.margin, mode)).convex_hull
             for ob in known]
    cands = vo.candidates(pos, target)
    # sampled, a path that enters a shape has a sample within half a step of it: the shapes
    # grown by that much catch every contact, so "free" here is free exactly
    step = (scn.robot.max_speed + 2.5 * math.sqrt(2)) * H / (SAMPLES - 1)
    some_free = _brute_free(pos, cands, known, polys, 0.5 * step + 1e-9).any()
    if some_free:
        assert d.kind != "evade"
        assert _brute_free(pos, v[None, :], known, polys, -1e-7)[0], (v, d.kind)
        # and it is the one that makes most progress at up to cruise among the free ones
        u = (target - pos) / np.hypot(*(target - pos))
        free_exact = vo.last["free"]
        best = np.max(np.minimum(cands[free_exact] @ u, scn.robot.speed))
        assert min(v @ u, scn.robot.speed) == pytest.approx(best, abs=1e-9)


# -- the crowd steering's options: the clearance evade and foresight ------------------------

@settings(max_examples=40, deadline=None)
@given(x=st.floats(-4, 4), y=st.floats(-4, 4), vx=st.floats(-2, 2), vy=st.floats(-2, 2),
       rx=st.floats(-2, 2), ry=st.floats(-2, 2), size=st.floats(0.3, 1.5),
       mode=st.sampled_from(["bbox", "offset"]))
def test_gaps_are_the_signed_distance_to_the_enlarged_hull(x, y, vx, vy, rx, ry, size, mode):
    shape = (np.array(SQ) * size).tolist()
    scn = scene([mover([50 + x, 50 + y], [vx, vy], shape=shape)], start=(50, 50),
                margin=0.4, enlarge=mode)
    vo = VOStrategy(DynamicContext.from_problem(scn))
    ob = Sensed(0, 0.0, np.array([50 + x, 50 + y]), np.array([vx, vy]), np.asarray(shape, float))
    T = scn.planner.dynamic.sensing_period
    g = vo.gaps(0.0, [50.0, 50.0], [[rx, ry]], [ob], horizon=T)[0]
    # after one period, independently: the robot and the obstacle where they are then
    hull = shapely.Polygon(enlarge_polygon(ob.shape, scn.margin, mode)).convex_hull
    rel = shapely.Point(np.array([50.0 + rx * T, 50.0 + ry * T]) - (ob.q + ob.v * T))
    if hull.contains(rel):
        assert g < 0 and g == pytest.approx(-hull.exterior.distance(rel), abs=1e-9)
    elif math.isinf(g):  # too far to come near within the horizon: out of the hull
        assert hull.distance(rel) > 0
    elif hull.distance(rel) > 1e-9:
        assert 0 < g <= hull.distance(rel) + 1e-9  # a side's line is never further away


def _closing_ring(n=10, radius=2.0, speed=1.2):
    ang = 2 * np.pi * (np.arange(n) + 0.5) / n
    return [mover([50 + radius * math.cos(a), 50 + radius * math.sin(a)],
                  [-speed * math.cos(a), -speed * math.sin(a)], shape=(np.array(SQ) * 0.3).tolist())
            for a in ang]


@pytest.mark.parametrize("n", [10, 14])
def test_the_clearance_evade_takes_the_move_least_deep_in_the_margins(n):
    # people closing in from all round: no velocity is free for 3 s
    scn = scene(_closing_ring(n), start=(50, 50), goal=(90, 50), margin=0.3, enlarge="offset")
    known = _sensed(scn)
    route = Route([[50, 50], [90, 50]])
    late = VOStrategy(DynamicContext.from_problem(scn))
    clear = VOStrategy(DynamicContext.from_problem(scn), evade="clearance")
    a, b = late.decide(0.0, route, known), clear.decide(0.0, route, known)
    assert a.kind == b.kind == "evade"
    V, ok = clear.last["velocities"], clear.last["static_ok"]
    deep = np.round(np.minimum(clear.gaps(0.0, [50, 50], V, known), 0.0), 3)
    assert deep[clear.last["chosen"]] == deep[ok].max()
    assert deep[late.last["chosen"]] < deep[clear.last["chosen"]]  # it stands; this escapes


def _row(people=12):
    # a row of people walking down across the robot's way, in a room 20 x 12 m
    return [mover([7.0 + 0.5 * k, 11.0 - 0.4 * (k % 3)], [0.0, -0.8 - 0.05 * (k % 4)],
                  duration=30.0, shape=(np.array(SQ) * 0.25).tolist()) for k in range(people)]


def test_foresight_keeps_the_robot_from_running_ahead_of_a_row_towards_the_wall():
    scn = scene(_row(), world=(0, 0, 20, 12), start=(1, 6), goal=(19, 6), margin=0.3,
                enlarge="offset", max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    run = simulate(scn, method="exact", strategy=VOStrategy(ctx, foresight=6.0))
    assert run.status == "reached" and np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    assert run.audit.ok, run.audit.violations
    # it never went near the bottom wall, where the row ends
    assert run.trajectory[:, 2].min() > 3.0


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(obstacle, min_size=1, max_size=6), heading=st.floats(0, 2 * math.pi))
def test_with_foresight_the_choice_is_free_that_long_when_a_free_one_is(obs, heading):
    pos = np.array([50.0, 50.0])
    target = pos + 30.0 * np.array([math.cos(heading), math.sin(heading)])
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=(np.array(SQ) * s).tolist())
           for x, y, vx, vy, s in obs]
    scn = scene(dyn, start=pos.tolist(), goal=target.tolist(), margin=0.4)
    F = 6.0
    vo = VOStrategy(DynamicContext.from_problem(scn), foresight=F)
    known = [Sensed(k, 0.0, np.array([50 + x, 50 + y]), np.array([vx, vy]),
                    np.asarray(dyn[k]["shape"], float)) for k, (x, y, vx, vy, _) in enumerate(obs)]
    d = vo.decide(0.0, Route([pos, target]), known)
    (_, t0), (s1, t1) = d.knots[0], d.knots[1]
    v = (d.route.point_at(s1) - pos) / (t1 - t0)
    polys = [shapely.Polygon(enlarge_polygon(ob.shape, scn.margin, "bbox")).convex_hull
             for ob in known]
    free = vo.last["free"]
    cands = vo.last["velocities"]
    step = (scn.robot.max_speed + 2.5 * math.sqrt(2)) * F / (SAMPLES - 1)
    long_free = free & _brute_free(pos, cands, known, polys, 0.5 * step + 1e-9, F)
    if long_free.any():
        assert _brute_free(pos, v[None, :], known, polys, -1e-7, F)[0], (v, d.kind)


# -- the clearance buffer of the gwac strategy's crowd steering ------------------------------

HEXAGON = [[0.25 / math.cos(math.pi / 6) * math.cos(a), 0.25 / math.cos(math.pi / 6) * math.sin(a)]
           for a in np.arange(6) * math.pi / 3]


def _chosen_velocity(d, pos):
    (_, t0), (s1, t1) = d.knots[0], d.knots[1]
    return (d.route.point_at(s1) - np.asarray(pos, float)) / (t1 - t0)


def test_the_buffer_passes_a_person_with_room_to_spare():
    # a person walking head-on 0.6 m beside the robot's line: straight ahead is free, 0.05 m
    # outside the enlarged shape (apothem 0.25 + margin 0.3)
    pos, target = np.array([50.0, 50.0]), np.array([80.0, 50.0])
    dyn = [mover([53.0, 50.6], [-1.0, 0.0], shape=HEXAGON)]
    scn = scene(dyn, start=pos.tolist(), goal=target.tolist(), margin=0.3, enlarge="offset",
                max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    known = _sensed(scn)
    plain = VOStrategy(ctx)
    kept = VOStrategy(ctx, buffer=0.1, buffer_horizon=1.5)
    route = Route([pos, target])
    a, b = plain.decide(0.0, route, known), kept.decide(0.0, route, known)
    va, vb = _chosen_velocity(a, pos), _chosen_velocity(b, pos)
    assert a.kind == "cruise" and b.kind in ("cruise", "accelerate")
    assert np.allclose(va, [scn.robot.speed, 0.0])  # the plain one goes straight at it
    # independently (shapely): the closest approach over 1.5 s, robot and person moving
    hull = shapely.Polygon(enlarge_polygon(np.asarray(HEXAGON), 0.3, "offset")).convex_hull

    def closest(v):
        tau = np.linspace(0.0, 1.5, 301)
        rel = (pos - known[0].q)[None, :] + (v - known[0].v)[None, :] * tau[:, None]
        return min(hull.exterior.distance(shapely.Point(p)) for p in rel)

    assert closest(va) < 0.06
    assert closest(vb) >= 0.1 - 1e-6
    # at no more than the buffer's cost in progress (2 m/s per m, 0.1 m: 0.2 m/s)
    u = (target - pos) / np.hypot(*(target - pos))
    assert min(vb @ u, scn.robot.speed) >= min(va @ u, scn.robot.speed) - 0.2 - 1e-9


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(obstacle, min_size=0, max_size=7), heading=st.floats(0, 2 * math.pi),
       buffer=st.sampled_from([0.05, 0.1, 0.3]), cost=st.sampled_from([0.5, 2.0, 10.0]),
       offset=st.floats(-0.2, 0.4))
def test_with_a_buffer_the_choice_is_free_and_best_after_the_buffer_cost(obs, heading, buffer,
                                                                         cost, offset):
    pos = np.array([50.0, 50.0])
    target = pos + 30.0 * np.array([math.cos(heading), math.sin(heading)])
    # and one person walking head-on just beside the preferred line, so that the fastest
    # free velocities pass close to it
    u = (target - pos) / np.hypot(*(target - pos))
    side = np.array([-u[1], u[0]])
    near = pos + 2.0 * u + (0.3 + 0.25 + 0.4 + offset) * side
    obs = [*obs, (near[0] - 50, near[1] - 50, -u[0], -u[1], 0.3)]
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=(np.array(SQ) * s).tolist())
           for x, y, vx, vy, s in obs]
    scn = scene(dyn, start=pos.tolist(), goal=target.tolist(), margin=0.4, enlarge="offset")
    vo = VOStrategy(DynamicContext.from_problem(scn), buffer=buffer, buffer_cost=cost)
    known = [Sensed(k, 0.0, np.array([50 + x, 50 + y]), np.array([vx, vy]),
                    np.asarray(dyn[k]["shape"], float)) for k, (x, y, vx, vy, _) in enumerate(obs)]
    d = vo.decide(0.0, Route([pos, target]), known)
    free = vo.last["free"]
    if not free.any():
        return
    i = vo.last["chosen"]
    assert free[i]
    # the score of every free candidate, from the gaps of all of them (no pruning)
    V = vo.last["velocities"]
    progress = np.minimum(V @ u, scn.robot.speed)
    g = vo.gaps(0.0, pos, V, known, horizon=vo.buffer_horizon)
    score = progress - cost * (buffer - np.minimum(g, buffer))
    assert score[i] == pytest.approx(score[free].max(), abs=1e-6)
    assert np.allclose(_chosen_velocity(d, pos), V[i])


def test_the_clearance_evade_with_a_buffer_takes_the_move_clearest_up_to_it():
    scn = scene(_closing_ring(10), start=(50, 50), goal=(90, 50), margin=0.3, enlarge="offset")
    known = _sensed(scn)
    vo = VOStrategy(DynamicContext.from_problem(scn), evade="clearance", buffer=0.1)
    d = vo.decide(0.0, Route([[50, 50], [90, 50]]), known)
    assert d.kind == "evade"
    V, ok = vo.last["velocities"], vo.last["static_ok"]
    score = np.round(np.minimum(vo.gaps(0.0, [50, 50], V, known), 0.1), 3)
    assert score[vo.last["chosen"]] == score[ok].max()


@settings(max_examples=30, deadline=None)
@given(dist=st.floats(0.0, 0.3), buffer=st.sampled_from([0.05, 0.1, 0.3]),
       horizon=st.sampled_from([0.5, 1.5]))
def test_with_a_buffer_gaps_below_it_are_found_at_the_edge_of_reach(dist, buffer, horizon):
    # a square walking corner first at the robot from just beyond where the shapes without
    # the buffer could reach it: its gap, below the buffer, must not come back as inf
    scn = scene([], start=(50, 50), margin=0.4, enlarge="bbox", max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    plain, kept = VOStrategy(ctx), VOStrategy(ctx, buffer=buffer)
    shape = np.array(SQ, float) * 0.5
    ob = Sensed(0, 0.0, np.array([50.0, 50.0]), np.array([0.0, 0.0]), shape)
    plain._arrays([ob])  # fills its radius table
    reach = (2.0 + 1.0) * horizon + plain._R[0]
    diag = np.array([1.0, 1.0]) / math.sqrt(2.0)
    q = np.array([50.0, 50.0]) + (reach + dist) * diag
    ob = Sensed(0, 0.0, q, -diag, shape)
    v = 2.0 * diag[None, :]
    g = kept.gaps(0.0, [50.0, 50.0], v, [ob], horizon=horizon)[0]
    # brute force over the same instants and lines, with no reach cut-off
    n, c = ctx.hull_hp(ob, 0.0)
    T = scn.planner.dynamic.sensing_period
    taus = np.minimum(np.arange(1, int(math.ceil(horizon / T - 1e-9)) + 1) * T, horizon)
    rel = (np.array([50.0, 50.0]) - q)[None, :] + (v[0] - ob.v)[None, :] * taus[:, None]
    want = float(np.min(np.max(rel @ n.T - c[None, :], axis=1)))
    if want < buffer:
        assert g == pytest.approx(want, abs=1e-12)
    else:
        assert g >= buffer - 1e-12  # inf when out of reach of the grown shapes


def _gaps_brute(vo, ctx, t, pos, V, known, stand, H):
    """The definition of VOStrategy.gaps, obstacle by obstacle and instant by instant (the
    smallest of :func:`_depths` at the sensing instants, without a slack)."""
    T = ctx.period
    taus = np.minimum(np.arange(1, max(1, int(math.ceil(H / T - 1e-9))) + 1) * T, H)
    out = np.full(len(V), np.inf)
    for ob in known:
        for i, v in enumerate(V):
            st_i = math.inf if stand is None else stand[i]
            out[i] = min(out[i], float(_depths(ctx, ob, t, pos, v, st_i, taus, 0.0).min()))
    return out


_shapes = st.sampled_from([SQ, [[0, 0], [1.2, 0], [0.3, 0.9]], HEXAGON,
                           [[-2, -0.3], [2, -0.3], [2, 0.3], [-2, 0.3]]])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-1.5, 1.5),
                              st.floats(-1.5, 1.5), _shapes), min_size=1, max_size=5),
       mode=st.sampled_from(["bbox", "offset"]), stand=st.booleans(),
       H=st.sampled_from([0.5, 1.5]), seed=st.integers(0, 2**16))
def test_gaps_of_mixed_shapes_are_their_definition(obs, mode, stand, H, seed):
    # shapes with different numbers of sides share the padded table (its padding sides must
    # not count), and candidates stand at different times
    rng = np.random.default_rng(seed)
    pos = np.array([50.0, 50.0])
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=shape) for x, y, vx, vy, shape in obs]
    scn = scene(dyn, start=pos.tolist(), margin=0.3, enlarge=mode, max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    vo = VOStrategy(ctx)
    known = _sensed(scn)
    V = rng.uniform(-2.0, 2.0, (12, 2))
    st_ = rng.uniform(0.0, H, 12) if stand else None
    got = vo.gaps(0.0, pos, V, known, st_, horizon=H)
    want = _gaps_brute(vo, ctx, 0.0, pos, V, known, st_, H)
    for g, w in zip(got, want, strict=True):
        # never below the definition; exact where it is <= 0 (an obstacle that can reach the
        # robot's margin is always within reach; a farther one may be left out)
        assert g >= w - 1e-9
        if w <= 0:
            assert g == pytest.approx(w, abs=1e-9)


def _depths(ctx, ob, t, pos, v, stand, taus, slack):
    """Depth (largest n . r - c over the hull's sides, negative inside) of the robot moving
    at ``v`` (standing after ``stand`` s) in the enlarged hull of ``ob`` at the instants
    ``taus``, with the hull grown by ``slack`` unless the robot starts inside the grown hull
    (then not grown)."""
    n, c = ctx.hull_hp(ob, 0.0)
    r0 = pos - (ob.q + ob.v * (t - ob.t))
    grow = 0.0 if np.max(n @ r0 - c - slack) < 0 else slack
    moved = np.minimum(taus, stand)
    rel = r0[None, :] + v[None, :] * moved[:, None] - ob.v[None, :] * taus[:, None]
    return np.max(rel @ n.T - c[None, :] - grow, axis=1)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-1.5, 1.5),
                              st.floats(-1.5, 1.5), _shapes), min_size=1, max_size=4),
       mode=st.sampled_from(["bbox", "offset"]), slack=st.sampled_from([0.0, 0.1]),
       stand=st.booleans(), seed=st.integers(0, 2**16))
# the robot 0.05 m outside an enlarged square (in the ring of slack 0.1), and 0.3 m inside one
@example(obs=[(1.35, 0.0, -0.5, 0.0, SQ), (-1.0, 0.2, 0.3, 0.4, SQ)], mode="bbox", slack=0.1,
         stand=True, seed=1)
# a person passing the robot so that only a corner of its slack-grown shape reaches it (the
# corners move out by more than the slack)
@example(obs=[(0.0, 0.0, 0.0, 0.0, SQ), (-0.25, -1.625, 0.75, 1.375, HEXAGON)], mode="bbox",
         slack=0.1, stand=False, seed=0)
def test_contact_keys_are_their_definition(obs, mode, slack, stand, seed):
    # the compiled contact keys (VOStrategy._contacts), pair by pair, against the depth of the
    # robot in the enlarged hull sampled finely in time: the first entry for a robot outside,
    # minus the time to leave it for one inside, inf when it never enters
    rng = np.random.default_rng(seed)
    pos, H, G = np.array([50.0, 50.0]), 1.5, 15001
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=shape) for x, y, vx, vy, shape in obs]
    scn = scene(dyn, start=pos.tolist(), margin=0.3, enlarge=mode, max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    vo = VOStrategy(ctx, horizon=H, slack=slack)
    known = _sensed(scn)
    V = rng.uniform(-2.0, 2.0, (10, 2))
    st_ = rng.uniform(0.0, H, 10) if stand else np.full(10, H)
    k, idx = vo._contacts(0.0, pos, V, known, st_ if stand else None)
    taus = np.linspace(0.0, H, G)
    step = H / (G - 1)
    for ob in known:
        col = np.flatnonzero(idx == ob.index)
        for i, v in enumerate(V):
            d = _depths(ctx, ob, 0.0, pos, v, st_[i], taus, slack)
            got = float(k[i, col[0]]) if len(col) else math.inf
            if abs(d[0]) < 1e-6:
                continue  # starts on the boundary: either answer is right
            if d[0] < 0:  # inside: minus the time to leave, within the moving part
                moving = taus <= st_[i]
                out = np.flatnonzero(moving & (d >= 0))
                want = -(taus[out[0]] if len(out) else st_[i])
                assert got == pytest.approx(want, abs=step + 1e-9)
            elif math.isinf(got):
                assert d.min() > -1e-9  # never enters
            else:
                j = int(np.ceil(got / step - 1e-9))
                assert 0 <= got <= H
                assert d[:max(j - 1, 0)].min(initial=np.inf) > -1e-9  # not in before
                # at the boundary then: the depth moves by at most 2 sqrt(2) + 1.5 sqrt(2)
                # m/s, and a sample lies within half a step of the entry
                assert np.abs(d[max(j - 1, 0):j + 2]).min() <= 4.2 * step


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obs=st.lists(st.tuples(st.floats(-2.5, 2.5), st.floats(-2.5, 2.5), st.floats(-1.5, 1.5),
                              st.floats(-1.5, 1.5)), min_size=6, max_size=12),
       near=st.sampled_from([0.3, 0.5]))
def test_the_near_first_evade_takes_the_clearest_move_soon_then_later(obs, near):
    # with evade_near, the clearance evade ranks by the gap over the next `near` seconds
    # first (up to the buffer), and only among equals by the gap over the evade horizon
    pos = np.array([50.0, 50.0])
    dyn = [mover([50 + x, 50 + y], [vx, vy], shape=HEXAGON) for x, y, vx, vy in obs]
    scn = scene(dyn, start=pos.tolist(), margin=0.3, enlarge="offset", max_speed=2.0)
    ctx = DynamicContext.from_problem(scn)
    vo = VOStrategy(ctx, evade="clearance", buffer=0.1, evade_near=near)
    known = _sensed(scn)
    d = vo.decide(0.0, Route([pos, [95.0, 50.0]]), known)
    assume(not vo.last["free"].any())
    assert d.kind == "evade"
    V, ok, i = vo.last["velocities"], vo.last["static_ok"], vo.last["chosen"]
    # the gaps by their definition (obstacle by obstacle, instant by instant), to the
    # millimetre as decide ranks them (so within a millimetre of the best)
    soon = np.minimum(_gaps_brute(vo, ctx, 0.0, pos, V, known, None, near), 0.1)
    deep = np.minimum(_gaps_brute(vo, ctx, 0.0, pos, V, known, None, vo.evade_horizon), 0.1)
    assert soon[i] >= soon[ok].max() - 1e-3
    # those at least as clear soon were equals (else one would have come first): among them
    # it is the least deep over the horizon
    assert deep[i] >= deep[ok & (soon >= soon[i] - 1e-9)].max() - 1e-3 - 1e-9
