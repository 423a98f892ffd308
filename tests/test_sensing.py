"""Sensing (gwac.online.sensing._World), vectorised over the obstacles, against a
straightforward per-obstacle reference; appear / disappear; what the robot forgets."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gwac.online.kinds import EventKind
from gwac.online.route import Sensed
from gwac.online.sensing import SNAP_S, _World
from gwac.scenario import scenario_from_dict
from gwac.scenario.motion import track_of

# -- the reference: one obstacle at a time, as the simulator did before vectorising


def _ref_dist(R, Pk, shape):
    """Distance from robot points R (n, 2) to the polygon ``shape`` placed at Pk (n, 2)."""
    r = R - Pk
    a = shape
    b = np.roll(shape, -1, axis=0)
    e = b - a
    l2 = np.einsum("ij,ij->i", e, e)
    rx = r[:, None, :] - a[None, :, :]
    lam = np.clip(np.einsum("nij,ij->ni", rx, e) / np.where(l2 > 0, l2, 1.0), 0.0, 1.0)
    d = rx - lam[..., None] * e[None, :, :]
    dist = np.sqrt(np.einsum("nij,nij->ni", d, d)).min(axis=1)
    x, y = r[:, 0:1], r[:, 1:2]
    yi, yj = a[None, :, 1], b[None, :, 1]
    xi, xj = a[None, :, 0], b[None, :, 0]
    cond = (yi > y) != (yj > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = xi + (y - yi) * (xj - xi) / (yj - yi)
    inside = (np.sum(cond & (x < xc), axis=1) % 2) == 1
    return np.where(inside, 0.0, dist)


class _RefWorld:
    """Per-obstacle loops; an obstacle exists for appear <= t < disappear; one in view at
    the last sensing that no longer exists is forgotten, and so is one out of view whose
    predicted shape is within range (its place seen empty)."""

    def __init__(self, scn):
        self.tracks = [track_of(o) for o in scn.dynamic_obstacles]
        self.disappear = [math.inf if o.disappear is None else float(o.disappear)
                          for o in scn.dynamic_obstacles]
        self.shapes = [np.asarray(o.shape, dtype=float) for o in scn.dynamic_obstacles]
        self.R = float(scn.robot.sensor_range)
        self.known: dict[int, Sensed] = {}
        self.in_view: set[int] = set()

    def true_state(self, k, ts):
        tr = self.tracks[k]
        tq = ts + SNAP_S  # a piece start, appearance or disappearance this close: at t
        idx = np.clip(np.searchsorted(tr.t0, tq, side="right") - 1, 0, len(tr.t0) - 1)
        dt = np.maximum(ts - tr.t0[idx], 0.0)
        pos = tr.p0[idx] + tr.v[idx] * dt[:, None]
        return pos, tr.v[idx], (tq >= tr.appear) & (tq < self.disappear[k])

    def view(self, ts, robot):
        out = []
        for k in range(len(self.tracks)):
            pos, vel, exists = self.true_state(k, ts)
            near = np.zeros(len(ts), dtype=bool)
            if exists.any():
                near[exists] = _ref_dist(robot[exists], pos[exists], self.shapes[k]) <= self.R
            out.append((near, vel, pos, exists))
        return out

    def first_change(self, ts, robot):
        first = len(ts)
        for k, (near, vel, _, _) in enumerate(self.view(ts, robot)):
            kn = self.known.get(k)
            change = near != (k in self.in_view)
            if kn is not None:
                change |= near & np.any(vel != kn.v[None, :], axis=1)
                if k not in self.in_view:
                    change |= ~near & self._predicted_near(kn, ts, robot)
            hit = np.flatnonzero(change)
            if len(hit):
                first = min(first, int(hit[0]))
        return -1 if first == len(ts) else first

    def sense(self, t, robot_xy):
        events = []
        for k, (near, vel, pos, exists) in enumerate(self.view(np.array([t]), robot_xy[None])):
            if near[0]:
                v = vel[0].copy()
                kn = self.known.get(k)
                if k not in self.in_view:
                    events.append({"kind": EventKind.DETECT, "obstacle": k})
                if kn is None or np.any(v != kn.v) or k not in self.in_view:
                    same = (kn is not None and kn.stopped and not np.any(v)
                            and np.array_equal(pos[0], kn.q))
                    stopped = kn.stopped_since if same else t
                    self.known[k] = Sensed(k, t, pos[0].copy(), v, self.shapes[k],
                                           stopped_since=stopped if not np.any(v) else None)
                self.in_view.add(k)
            else:
                kn = self.known.get(k)
                if k in self.in_view and not exists[0]:
                    self.known.pop(k, None)
                elif kn is not None and self._predicted_near(kn, np.array([t]),
                                                             robot_xy[None])[0]:
                    self.known.pop(k, None)
                self.in_view.discard(k)
        return events

    def _predicted_near(self, kn, ts, robot):
        pk = kn.q[None, :] + kn.v[None, :] * (ts - kn.t)[:, None]
        return _ref_dist(robot, pk, self.shapes[kn.index]) <= self.R


# -- scenes


def _polygon(rng, n):
    """A regular n-gon (random size, rotation, offset from the reference point), or a
    non-convex arrow."""
    if n == 9:
        s = rng.uniform(0.2, 1.5)
        return (np.array([[0, 0], [2, 1], [0, 2], [0.7, 1]]) * s - [s, s]).tolist()
    r = rng.choice([rng.uniform(0.01, 0.1), rng.uniform(0.1, 1.5)])
    a0 = rng.uniform(0, 2 * math.pi)
    c = rng.uniform(-0.5, 0.5, 2)
    ang = a0 + np.arange(n) * 2 * math.pi / n
    return (np.column_stack([np.cos(ang), np.sin(ang)]) * r + c).tolist()


def _scene(seed, n_obs, sensor_range=4.0, disappear=True):
    rng = np.random.default_rng(seed)
    obs = []
    for _ in range(n_obs):
        legs = [{"velocity": rng.uniform(-1.5, 1.5, 2).round(3).tolist(),
                 "duration": float(rng.choice([0.0, 0.2, 0.4, 0.35, 1.0]))}
                for _ in range(int(rng.integers(0, 6)))]
        for leg in legs:
            if rng.random() < 0.2:
                leg["velocity"] = [0.0, 0.0]  # a stop
        o = {"shape": _polygon(rng, int(rng.integers(3, 10))),
             "start": rng.uniform(0, 10, 2).round(2).tolist(),
             "appear": float(rng.choice([0.0, 0.0, round(float(rng.uniform(0, 3)), 1),
                                         rng.uniform(0, 3)])),
             "legs": legs}
        if disappear and rng.random() < 0.5:
            o["disappear"] = o["appear"] + float(rng.choice([0.01, 0.3, rng.uniform(0.001, 4)]))
        obs.append(o)
    return scenario_from_dict({
        "version": 1, "world": [-2, -2, 12, 12], "margin": 0.3,
        "robot": {"start": [0, 5], "goal": [10, 5], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": sensor_range},
        "dynamic_obstacles": obs,
    })


def _robot_path(rng, ts):
    """Robot positions at ``ts``: straight pieces between random waypoints (with stops)."""
    way = rng.uniform(0, 10, (4, 2))
    tw = np.sort(rng.uniform(ts.min(), ts.max() + 1e-9, 4))
    x = np.interp(ts, tw, way[:, 0])
    y = np.interp(ts, tw, way[:, 1])
    return np.column_stack([x, y])


def _same_known(a: dict, b: dict) -> bool:
    if list(a) != list(b):
        return False
    for k in a:
        x, y = a[k], b[k]
        if not (x.index == y.index and x.t == y.t and np.array_equal(x.q, y.q)
                and np.array_equal(x.v, y.v) and x.stopped_since == y.stopped_since):
            return False
    return True


# -- the properties


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_obs=st.integers(0, 9),
       sensor=st.sampled_from([0.5, 2.0, 4.0, 8.0]))
def test_view_matches_the_per_obstacle_reference(seed, n_obs, sensor):
    scn = _scene(seed, n_obs, sensor)
    rng = np.random.default_rng(seed + 1)
    ts = np.concatenate([np.sort(rng.uniform(0, 6, 30)), np.arange(0, 61) * 0.1,
                         [o.appear for o in scn.dynamic_obstacles]])
    robot = _robot_path(rng, ts)
    world, ref = _World(scn), _RefWorld(scn)
    got = world.view(ts, robot)
    exp = ref.view(ts, robot)
    assert len(got) == len(exp) == n_obs
    for (near, vel, pos), (rnear, rvel, rpos, _) in zip(got, exp, strict=True):
        assert np.array_equal(near, rnear)
        assert np.array_equal(vel, rvel) and np.array_equal(pos, rpos)
    for k in range(n_obs):
        pos, vel, ex = world.true_state(k, ts)
        rpos, rvel, rex = ref.true_state(k, ts)
        assert np.array_equal(pos, rpos) and np.array_equal(vel, rvel)
        assert np.array_equal(ex, rex)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_obs=st.integers(1, 9),
       sensor=st.sampled_from([1.0, 3.0, 6.0]))
def test_sensing_sequence_matches_the_reference(seed, n_obs, sensor):
    """Drive both from news to news, as the simulator does: same instants, same detect
    events, same knowledge (including what is forgotten)."""
    scn = _scene(seed, n_obs, sensor)
    rng = np.random.default_rng(seed + 2)
    world, ref = _World(scn), _RefWorld(scn)
    period = 0.1
    ts_all = np.arange(0, 81) * period
    robot_all = _robot_path(rng, ts_all)
    assert world.sense(0.0, robot_all[0]) == ref.sense(0.0, robot_all[0])
    i = 0
    while i + 1 < len(ts_all):
        ts, robot = ts_all[i + 1:], robot_all[i + 1:]
        j = world.first_change(ts, robot)
        assert j == ref.first_change(ts, robot)
        if j < 0:
            break
        i += 1 + j
        ev = world.sense(float(ts_all[i]), robot_all[i])
        assert ev == ref.sense(float(ts_all[i]), robot_all[i])
        assert world.in_view == ref.in_view
        assert _same_known(world.known, ref.known)
    # an obstacle in view never is one that does not exist
    for k in world.in_view:
        assert world.true_state(k, np.array([ts_all[i]]))[2][0]


def _one(shape, start, legs, appear=0.0, disappear=None, sensor=3.0):
    o = {"shape": shape, "start": start, "appear": appear, "legs": legs}
    if disappear is not None:
        o["disappear"] = disappear
    return scenario_from_dict({
        "version": 1, "world": [-20, -20, 20, 20], "margin": 0.3,
        "robot": {"start": [0, 0], "goal": [10, 0], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": sensor},
        "dynamic_obstacles": [o],
    })


SQUARE = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]


def test_an_obstacle_that_disappears_in_view_is_news_and_forgotten():
    scn = _one(SQUARE, [2, 0], [{"velocity": [0, 0.1], "duration": 10}], disappear=1.05)
    w = _World(scn)
    robot = np.zeros(2)
    assert w.sense(0.0, robot) == [{"kind": EventKind.DETECT, "obstacle": 0}]
    assert 0 in w.known and w.in_view == {0}
    ts = np.arange(1, 30) * 0.1
    i = w.first_change(ts, np.zeros((len(ts), 2)))
    assert math.isclose(ts[i], 1.1)  # the first sensing after it vanished
    w.sense(float(ts[i]), robot)
    assert 0 not in w.known and not w.in_view
    assert w.first_change(ts[i + 1:], np.zeros((len(ts) - i - 1, 2))) == -1


def test_an_obstacle_that_disappears_out_of_view_is_kept():
    # seen at t = 0, walks out of range, vanishes far away: the robot cannot know
    scn = _one(SQUARE, [2, 0], [{"velocity": [3, 0], "duration": 10}], disappear=3.0)
    w = _World(scn)
    robot = np.zeros(2)
    w.sense(0.0, robot)
    ts = np.arange(1, 60) * 0.1
    i = w.first_change(ts, np.zeros((len(ts), 2)))
    assert 0.1 < ts[i] < 3.0  # it left the range (distance 2 + 3t - 0.5 > 3 from t = 0.5)
    w.sense(float(ts[i]), robot)
    assert w.in_view == set() and 0 in w.known
    rest = ts[i + 1:]
    assert w.first_change(rest, np.zeros((len(rest), 2))) == -1  # its vanishing is no news
    w.sense(5.0, robot)
    assert 0 in w.known
    assert np.array_equal(w.known[0].v, [3.0, 0.0])


def test_appear_and_disappear_bounds():
    # exists for appear <= t < disappear
    scn = _one(SQUARE, [1, 0], [], appear=1.0, disappear=2.0)
    w = _World(scn)
    ts = np.array([0.9, 1.0, 1.5, 1.999, 2.0, 2.5])
    near, _, _ = w.view_all(ts, np.zeros((len(ts), 2)))
    assert near[:, 0].tolist() == [False, True, True, True, False, False]
    # there only between two sensing instants: never sensed, no news
    brief = _World(_one(SQUARE, [1, 0], [], appear=1.02, disappear=1.08))
    ts = np.arange(1, 40) * 0.1
    assert brief.first_change(ts, np.zeros((len(ts), 2))) == -1


def test_a_leg_that_starts_at_a_sensing_instant_is_sensed_there_despite_rounding():
    # 37 legs of 0.4 s end at 14.800000000000008 s (rounding), the sensing instant 148 x 0.1
    # is 14.8: the person takes its new velocity then, and the robot sees it then, as it
    # does when the times are equal (it saw the old one for a whole sensing period)
    legs = [{"velocity": [0.5, 0.0], "duration": 0.4}] * 37 + [
        {"velocity": [0.0, -1.0], "duration": 0.4}]
    scn = _one(SQUARE, [0, 0], legs, appear=0.0)
    knot = track_of(scn.dynamic_obstacles[0]).t0[37]
    t = 148 * 0.1
    assert t < knot < t + 1e-12  # the rounding this is about
    w = _World(scn)
    _, vel, exists = w.true_state(0, np.array([t - 0.05, t, t + 0.05]))
    assert vel.tolist() == [[0.5, 0.0], [0.0, -1.0], [0.0, -1.0]]
    assert exists.all()
    robot = np.array([7.4, 1.0])  # beside the person (at x = 7.4 then)
    w.sense(t - 0.1, robot)
    assert w.known[0].v.tolist() == [0.5, 0.0]
    assert w.first_change(np.array([t]), robot[None, :]) == 0  # news at the instant
    w.sense(t, robot)
    assert w.known[0].v.tolist() == [0.0, -1.0]
    # one that appears just after a sensing instant (by rounding) is seen there too
    late = _World(_one(SQUARE, [1, 0], [], appear=knot, disappear=knot + 1.0))
    near, _, _ = late.view_all(np.array([t - 0.1, t]), np.zeros((2, 2)))
    assert near[:, 0].tolist() == [False, True]
    assert late.first_change(np.array([t]), np.zeros((1, 2))) == 0  # news there too
    # and one that disappears just after a sensing instant is gone there
    gone = _World(_one(SQUARE, [1, 0], [], appear=0.0, disappear=knot))
    near, _, _ = gone.view_all(np.array([t - 0.1, t]), np.zeros((2, 2)))
    assert near[:, 0].tolist() == [True, False]


def test_a_known_obstacle_is_forgotten_when_its_predicted_place_is_seen_empty():
    # seen standing at (2, 0); out of view it walks off and leaves the scene; the robot,
    # coming back towards the place, sees it empty and forgets it (0.10.0 kept it there)
    scn = _one(SQUARE, [2, 0], [{"velocity": [0, 0], "duration": 1.0},
                                {"velocity": [0, 3], "duration": 3.0}], disappear=4.0)
    w = _World(scn)
    w.sense(0.0, np.zeros(2))
    assert w.known[0].stopped
    far = np.array([-6.0, 0.0])  # out of range of the place: (2, 0) is 7.5 m from its edge
    w.sense(0.5, far)
    assert w.in_view == set() and 0 in w.known  # left the range; still believed standing
    # the robot drives back from (-6, 0) at 1 m/s; the place comes within 3 m at x = -1.5
    ts = 5.0 + np.arange(1, 80) * 0.1
    robot = np.column_stack([-6.0 + (ts - 5.0), np.zeros(len(ts))])
    i = w.first_change(ts, robot)
    assert math.isclose(robot[i, 0], -1.5, abs_tol=0.1 + 1e-9) and robot[i, 0] >= -1.5 - 1e-9
    assert w.first_change(ts[:i], robot[:i]) == -1
    assert w.sense(float(ts[i]), robot[i]) == []  # no detection: nothing is there
    assert 0 not in w.known
    assert w.first_change(ts[i + 1:], robot[i + 1:]) == -1


def test_a_forgotten_obstacle_is_detected_again():
    # it turns out of view (the prediction goes on straight), its predicted place comes
    # into view empty, it is forgotten, and it is detected again when it comes into view
    scn = _one(SQUARE, [2, 0], [{"velocity": [2, 0], "duration": 2.0},
                                {"velocity": [0, 0], "duration": 30.0}])
    w = _World(scn)
    robot = np.zeros(2)
    assert w.sense(0.0, robot) == [{"kind": EventKind.DETECT, "obstacle": 0}]
    w.sense(1.0, robot)  # at (4, 0): its edge 3.5 m away, out of the 3 m range
    assert 0 in w.known and w.in_view == set()
    # it stands at (6, 0) from t = 2; the prediction runs on to (2 + 2t, 0). The robot
    # drives towards +x at 1 m/s from t = 1: the prediction stays ahead, out of range,
    # and the real one, standing, comes into view first (at x = 2.5)
    ts = 1.0 + np.arange(1, 60) * 0.1
    robot_path = np.column_stack([ts - 1.0, np.zeros(len(ts))])
    i = w.first_change(ts, robot_path)
    assert math.isclose(robot_path[i, 0], 2.5, abs_tol=0.1 + 1e-9)
    w.sense(float(ts[i]), robot_path[i])
    assert w.known[0].stopped and w.in_view == {0}
    # once more, from the start: the robot waits until the prediction runs into view
    w = _World(scn)
    w.sense(0.0, robot)
    w.sense(1.0, robot)
    back = np.array([16.0, 0.0])  # the prediction (2 + 2t, 0) reaches 12.5 m at t = 5.25
    ts = 1.0 + np.arange(1, 80) * 0.1
    i = w.first_change(ts, np.tile(back, (len(ts), 1)))
    assert 5.2 < ts[i] < 5.4
    w.sense(float(ts[i]), back)
    assert 0 not in w.known
    # the robot then drives to (9, 0): the real one (at (6, 0)) comes into view, news again
    path = np.column_stack([np.linspace(16.0, 9.0, 20), np.zeros(20)])
    ts2 = ts[i] + np.arange(1, 21) * 0.1
    j = w.first_change(ts2, path)
    assert j >= 0 and w.sense(float(ts2[j]), path[j]) == [
        {"kind": EventKind.DETECT, "obstacle": 0}]
    assert 0 in w.known


@pytest.mark.parametrize("half", [0.01, 0.1, 0.5, 3.0])
def test_range_boundary_is_exact(half):
    # a square's nearest edge at the sensor range, just inside, just beyond, and beyond by
    # a fraction of its size (seen iff some part is within the range)
    R = 3.0
    sq = (np.asarray(SQUARE) * 2 * half).tolist()
    for gap, seen in ((0.0, True), (1e-12, False), (-1e-12, True), (0.3 * half, False),
                      (2 * half, False), (-0.3 * half, True)):
        scn = _one(sq, [R + half + gap, 0.2 * half], [], sensor=R)
        w = _World(scn)
        assert bool(w.view_all(np.array([0.0]), np.zeros((1, 2)))[0][0, 0]) is seen
        assert bool(_RefWorld(scn).view(np.array([0.0]), np.zeros((1, 2)))[0][0][0]) is seen


# -- prediction: the forbidden map skips only obstacle/segment pairs that cannot meet


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_obs=st.integers(1, 9))
def test_forbidden_map_pruning_and_slack_ring_match_unpruned(seed, n_obs):
    from gwac.online._kernels import SEG_EXT, _forbidden
    from gwac.online.context import DynamicContext
    from gwac.online.forbidden import _in_slack_ring, _slack, forbidden_map
    from gwac.online.route import Route

    scn = _scene(seed, n_obs, 8.0, disappear=False)
    rng = np.random.default_rng(seed + 3)
    ctx = DynamicContext.from_problem(scn)
    ctx.horizon = float(rng.choice([5.0, 60.0]))
    t0 = float(rng.uniform(0, 3))
    world = _World(scn)
    known = []
    for k in range(n_obs):
        pos, vel, _ = world.true_state(k, np.array([t0 - 0.1]))
        known.append(Sensed(k, t0 - 0.1, pos[0], vel[0], world.shapes[k]))
    pts = rng.uniform(0, 10, (int(rng.integers(2, 5)), 2))
    pts[0] = known[0].position(t0) + rng.uniform(-1, 1, 2)  # sometimes in a slack ring
    plain = _in_slack_ring(ctx, pts[0], known, t0)
    vref = max(o.speed for o in known)
    exp = set()
    for o in known:
        n, c = ctx.hull_hp(o, _slack(ctx, o, vref))
        if np.all(n @ (pts[0] - o.position(t0)) < c - ctx.tol):
            exp.add(o.index)
    assert plain == exp
    route = Route(pts)
    fm = forbidden_map(ctx, route, known, t0, plain)
    HN, HC, HOFF, reach, Q, V, TS, maxv = ctx._obs_cache.fm[1]
    A, U, S, L = route.segments()
    full = _forbidden(A, U, S, L, Q, V, TS, HN, HC, HOFF, np.full(len(reach), np.inf), t0,
                      t0 + ctx.horizon, maxv, SEG_EXT)
    for a, b in zip((fm.polys, fm.cnt, fm.bb, fm.obs_of), full[:4], strict=True):
        assert np.array_equal(a, b)
    for k in range(n_obs):  # the hulls of the map are the context's, slack included
        n, c = ctx.hull_hp(known[k], 0.0 if k in plain else _slack(ctx, known[k], vref))
        assert np.array_equal(fm.hp[k][0], n) and np.array_equal(fm.hp[k][1], c)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_obs=st.integers(1, 9), steps=st.integers(1, 5))
def test_forbidden_map_cache_follows_the_known_list(seed, n_obs, steps):
    """Maps made one after the other on one context (lists sharing some objects, others
    replaced, dropped or added) equal maps made on a fresh context."""
    from gwac.online.context import DynamicContext
    from gwac.online.forbidden import _in_slack_ring, forbidden_map
    from gwac.online.route import Route

    scn = _scene(seed, n_obs, 8.0, disappear=False)
    rng = np.random.default_rng(seed + 4)
    ctx = DynamicContext.from_problem(scn)
    ctx.horizon = 30.0
    world = _World(scn)
    known = {}
    for step in range(steps):
        t = 0.5 * step
        for k in range(n_obs):
            if k not in known or rng.random() < 0.4:
                pos, vel, _ = world.true_state(k, np.array([t]))
                known[k] = Sensed(k, t, pos[0], vel[0] * rng.choice([1.0, 0.0]),
                                  world.shapes[k])
            elif rng.random() < 0.2:
                del known[k]
        ks = [known[k] for k in sorted(known)]
        route = Route(rng.uniform(0, 10, (3, 2)))
        pos = route.points[0]
        plain = _in_slack_ring(ctx, pos, ks, t)
        fm = forbidden_map(ctx, route, ks, t, plain)
        fresh = DynamicContext.from_problem(scn)
        fresh.horizon = 30.0
        assert plain == _in_slack_ring(fresh, pos, ks, t)
        ref = forbidden_map(fresh, route, ks, t, plain)
        for a, b in ((fm.polys, ref.polys), (fm.cnt, ref.cnt), (fm.bb, ref.bb),
                     (fm.obs_of, ref.obs_of)):
            assert np.array_equal(a, b)
        assert fm.obstacles == ref.obstacles
        for k in range(len(ks)):
            assert np.array_equal(fm.hull(k), ref.hull(k))
