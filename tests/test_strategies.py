"""The strategy interface: named strategies, custom ones, and the ``gwac-steer`` hybrid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gwac
from gwac.errors import OptionError
from gwac.online.decision import Decision
from gwac.online.kinds import DecisionKind, EventKind, RunStatus
from gwac.online.strategy import STRATEGIES, GwacStrategy, SteerStrategy, make_strategy

DATA = Path(__file__).parent / "data"


def test_every_named_strategy_drives_the_paper_scene_to_its_goal_with_a_clean_audit():
    scn = gwac.load_scenario("fig5")
    from gwac.online.orca import missing

    for name in STRATEGIES:
        if name == "orca" and missing():
            continue
        run = gwac.simulate(scn, method="exact", strategy=name)
        assert run.status is RunStatus.REACHED and run.audit.ok, name
        assert run.strategy == name and run.to_dict()["strategy"] == name


def test_an_unknown_strategy_is_an_option_error_and_the_cli_refuses_it(capsys):
    with pytest.raises(OptionError, match="unknown strategy 'tabu'"):
        gwac.simulate(gwac.load_scenario("fig5"), method="exact", strategy="tabu")
    from gwac.cli import main

    assert main(["simulate", "fig5", "--strategy", "tabu"]) == 2
    err = capsys.readouterr().err
    assert "--strategy" in err and len(err.strip().splitlines()) == 1


def test_a_strategy_object_of_ones_own_drives_the_robot():
    class Crawl:
        """Creeps along the route at half the cruise speed, one period at a time."""

        name = "crawl"

        def __init__(self, ctx):
            self.ctx = ctx
            self.calls = 0

        def decide(self, t, route, known):
            self.calls += 1
            v = 0.5 * self.ctx.speed
            s = min(route.length, v * self.ctx.period)
            knots = np.array([[0.0, t], [s, t + s / v]])
            return Decision(DecisionKind.CRUISE, route, knots, speed=v, until=t + s / v)

    scn = gwac.load_scenario("fig5")
    ctx = gwac.online.DynamicContext.from_problem(scn)
    crawl = Crawl(ctx)
    run = gwac.simulate(scn, method="exact", strategy=crawl)
    assert run.status is RunStatus.REACHED and run.strategy == "crawl"
    assert run.arrival_time_s == pytest.approx(run.plan.length / (0.5 * scn.robot.speed))
    assert crawl.calls > 10
    with pytest.raises(OptionError, match="needs a 'name' and a 'decide'"):
        make_strategy(object(), ctx)


def test_gwac_steer_is_gwac_where_gwac_only_cruises_and_accelerates():
    # the built-in Environment 1: up to the first wait of the W/A C run, both strategies make
    # the same decisions (cruise, accelerate), so the trajectories agree row for row
    scn = gwac.load_scenario("env1")
    a = gwac.simulate(scn, method="exact")
    b = gwac.simulate(scn, method="exact", strategy="gwac-steer")
    assert b.status is RunStatus.REACHED and b.audit.ok
    first_wait = next(e["t"] for e in a.events if e["kind"] == EventKind.WAIT)
    ta, tb = a.trajectory, b.trajectory
    before = ta[ta[:, 0] < first_wait]
    assert len(before) >= 2
    np.testing.assert_allclose(tb[:len(before)], before)
    # where W/A C waits, gwac-steer does not stand that long
    assert b.total_wait_s < a.total_wait_s


def test_gwac_steer_holds_before_a_person_standing_in_the_only_door():
    # W/A C's answer to a standing obstacle (stand, try again) is kept: steering would only
    # push the robot along the wall
    scn = gwac.load_scenario(DATA / "online" / "door1.yaml")
    run = gwac.simulate(scn, strategy="gwac-steer")
    assert run.status is RunStatus.REACHED and run.audit.ok
    t = run.trajectory
    assert t[np.flatnonzero(t[:, 1] > 10.0)[0], 0] > 20.0


@pytest.mark.parametrize("name", ["false-reached.json", "crowd-contact.json"])
def test_gwac_steer_in_real_crowds_reaches_without_an_avoidable_violation(name):
    scn = gwac.load_scenario(DATA / name)
    run = gwac.simulate(scn, method="exact", strategy="gwac-steer")
    assert run.status is RunStatus.REACHED
    assert not run.audit.avoidable, run.audit.avoidable
    straight = np.hypot(*(np.asarray(scn.robot.goal) - scn.robot.start)) / scn.robot.speed
    w = gwac.simulate(_with_crowd(scn, "never"), method="exact")  # the paper's rules alone
    assert not any(e["kind"] == EventKind.CROWD for e in w.events)
    assert run.arrival_time_s < w.arrival_time_s  # faster than the paper's rules here
    assert run.arrival_time_s < 2.0 * straight


def test_strategies_are_made_from_the_context():
    ctx = gwac.online.DynamicContext.from_problem(gwac.load_scenario("fig5"))
    assert isinstance(make_strategy("gwac", ctx), GwacStrategy)
    s = make_strategy("gwac-steer", ctx)
    assert isinstance(s, SteerStrategy) and s.ctx is ctx


def test_the_command_line_offers_every_named_strategy():
    from gwac.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    simulate = sub.choices["simulate"]
    strategy = next(a for a in simulate._actions if a.dest == "strategy")
    assert tuple(strategy.choices) == tuple(STRATEGIES)


# -- gwac in a crowd: W/A C below planner.dynamic.crowd moving obstacles in range, steering above

def _crowd_scene(crowd=10, people=12):
    """The robot crosses a 20 x 12 m room from left to right while ``people`` walk down
    across its way, side by side in a loose row."""
    dyn = [{"shape": [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]],
            "start": [7.0 + 0.5 * k, 11.0 - 0.4 * (k % 3)],
            "legs": [{"velocity": [0.0, -0.8 - 0.05 * (k % 4)], "duration": 30.0}]}
           for k in range(people)]
    d = {"version": 1, "world": [0, 0, 20, 12], "margin": 0.3, "enlarge": "offset",
         "robot": {"start": [1.0, 6.0], "goal": [19.0, 6.0], "speed": 1.0, "max_speed": 2.0,
                   "sensor_range": 6.0},
         "static_obstacles": [], "dynamic_obstacles": dyn,
         "planner": {"method": "exact", "dynamic": {"timeout_s": 120.0}}}
    if crowd is not ...:  # ...: the format's default
        d["planner"]["dynamic"]["crowd"] = crowd
    return gwac.scenario_from_dict(d)


def _crowd_events(run):
    return [e for e in run.events if e["kind"] == EventKind.CROWD]


def _with_crowd(scn, crowd):
    d = scn.model_dump()
    d["planner"]["dynamic"]["crowd"] = crowd
    return gwac.scenario_from_dict(d)


@pytest.mark.parametrize("name", ["false-reached.json", "crowd-contact.json"])
def test_gwac_steers_in_real_crowds_and_the_audit_finds_no_avoidable_violation(name):
    old = gwac.load_scenario(DATA / name)  # written before planner.dynamic.crowd existed
    assert old.planner.dynamic.crowd == "never"
    assert not _crowd_events(gwac.simulate(old, method="exact"))  # its meaning is kept
    scn = _with_crowd(old, 10)
    run = gwac.simulate(scn, method="exact")
    assert run.strategy == "gwac"
    ev = _crowd_events(run)
    assert ev and ev[0]["steering"] is True and ev[0]["sensed"] >= 10
    # on and off alternate; off when fewer are in range
    assert [e["steering"] for e in ev] == [k % 2 == 0 for k in range(len(ev))]
    assert all(e["sensed"] < 10 for e in ev if not e["steering"])
    assert run.status is RunStatus.REACHED
    assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    # (since 0.9.0 crowd-contact's robot, taking a way out at t = 0.43 s, is elsewhere at
    # 17.6 s, where two people appear with it inside their margins: unavoidable contacts)
    assert not run.audit.avoidable, run.audit.avoidable


def test_with_foresight_gwac_does_not_run_ahead_of_a_row_of_people_to_the_wall():
    # a row walking down across the robot's way: steering on the 3 s horizon alone, the robot
    # runs ahead of it down towards the bottom wall, where the row catches it; with 6 s of
    # foresight it stays clear (the W/A C rules alone wait for the row to pass)
    scn = _crowd_scene()
    ctx = gwac.online.DynamicContext.from_problem(scn)
    run = gwac.simulate(scn, strategy=GwacStrategy(ctx, foresight=6.0))
    ev = _crowd_events(run)
    assert ev and ev[0]["steering"] is True and ev[-1]["steering"] is False
    assert run.status is RunStatus.REACHED
    assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    assert run.audit.ok, run.audit.violations
    assert run.trajectory[:, 2].min() > 3.0
    assert gwac.simulate(_crowd_scene("never")).audit.ok


def test_below_the_crowd_threshold_gwac_is_the_paper_rules():
    never = gwac.simulate(_crowd_scene("never"))
    above = gwac.simulate(_crowd_scene(13))  # more than there are people
    default = gwac.simulate(_crowd_scene(...))
    assert not _crowd_events(default)
    np.testing.assert_array_equal(never.trajectory, default.trajectory)
    assert not _crowd_events(never) and not _crowd_events(above)
    np.testing.assert_array_equal(never.trajectory, above.trajectory)
    assert never.events == above.events
    steered = gwac.simulate(_crowd_scene())
    assert not np.array_equal(steered.trajectory, never.trajectory)


@pytest.mark.parametrize("name", ["fig5", "env1"])
def test_the_paper_scenes_would_not_steer_even_with_crowd_10(name):
    scn = gwac.load_scenario(name)
    assert scn.planner.dynamic.crowd == "never" and len(scn.dynamic_obstacles) < 10
    run = gwac.simulate(scn, method="exact")
    w = gwac.simulate(_with_crowd(scn, 10), method="exact")
    assert not _crowd_events(w)
    np.testing.assert_array_equal(run.trajectory, w.trajectory)
    assert run.events == w.events


def test_the_crowd_threshold_is_checked_at_the_file_boundary():
    for bad in [0, "often", 2.5, True, None]:
        with pytest.raises(gwac.ScenarioError, match=r"planner\.dynamic\.crowd") as e:
            _crowd_scene(bad)
        assert str(e.value).endswith(f"must be an integer >= 1 or never, got {bad!r}")
        assert "\n" not in str(e.value)


def test_a_strategy_made_with_its_own_threshold():
    ctx = gwac.online.DynamicContext.from_problem(_crowd_scene())
    assert GwacStrategy(ctx).crowd == 10
    assert GwacStrategy(ctx, crowd=None).crowd is None
    assert GwacStrategy(ctx, crowd="never").crowd is None
    for bad in (0, -1, 2.5, True, "often"):
        with pytest.raises(OptionError, match="crowd: must be an integer >= 1 or never"):
            GwacStrategy(ctx, crowd=bad)
    s = GwacStrategy(ctx, crowd=3)
    scn = _crowd_scene()
    from gwac.online.route import Route, Sensed

    known = [Sensed(k, 0.0, np.asarray(o.start, float), np.asarray(o.legs[0].velocity, float),
                    np.asarray(o.shape, float)) for k, o in enumerate(scn.dynamic_obstacles)]
    pos = np.array([4.0, 6.0])
    inside = sum(np.hypot(*(np.asarray(o.start) - pos)) <= 6.0 for o in scn.dynamic_obstacles)
    assert 3 <= inside < len(known)
    assert s.in_range(0.0, pos, known) == inside
    d = s.decide(0.0, Route([pos, scn.robot.goal]), known)
    assert d.steering and d.events[0] == {"kind": EventKind.CROWD, "steering": True,
                                          "sensed": inside}
    # two of them left in range: back to W/A C, and the event says how many are in range
    two = [ob for ob in known if np.hypot(*(ob.q - pos)) <= 6.0][:2]
    back = s.decide(0.1, Route([pos, scn.robot.goal]), two)
    assert not back.steering
    assert back.events[0] == {"kind": EventKind.CROWD, "steering": False, "sensed": 2}
    # a new run (t = 0) starts with W/A C: no stale switch is logged
    s.steering = True
    assert not any(e["kind"] == EventKind.CROWD
                   for e in s.decide(0.0, Route([pos, scn.robot.goal]), []).events)


@pytest.mark.parametrize("which", ["gwac", "gwac-steer"])
def test_back_from_steering_behind_a_wall_w_a_c_replans_first(which):
    # steering left the robot where its route's next vertex is behind a wall: W/A C must not
    # cruise through it
    wall = [[9, 2], [11, 2], [11, 10], [9, 10]]
    scn = gwac.scenario_from_dict({
        "version": 1, "world": [0, 0, 20, 12], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [2, 6], "goal": [18, 6], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "static_obstacles": [wall], "dynamic_obstacles": [],
        "planner": {"method": "exact", "dynamic": {"crowd": 3}}})
    from gwac.geometry.predicates import segments_free
    from gwac.online.route import Route

    ctx = gwac.online.DynamicContext.from_problem(scn)
    if which == "gwac":
        s = GwacStrategy(ctx)
        s.steering = True  # as after a crowd
    else:
        s = SteerStrategy(ctx)
        s._steered = True  # as after a steering step
    pos = np.array([7.0, 6.0])
    d = s.decide(5.0, Route([pos, [12.0, 6.0], [18.0, 6.0]]), [])
    assert not d.steering and d.kind == DecisionKind.CRUISE
    kinds = [e["kind"] for e in d.events]
    first = [EventKind.CROWD, EventKind.REPLAN] if which == "gwac" else [EventKind.REPLAN]
    assert kinds[:len(first)] == first
    pts = d.route.points
    assert np.allclose(pts[0], pos) and np.allclose(pts[-1], [18.0, 6.0])
    assert segments_free(pts[:-1], pts[1:], ctx.static_packed, ctx.tol).all()


def test_the_steering_buffer_is_an_option():
    scn = _crowd_scene(crowd=3)
    ctx = gwac.online.DynamicContext.from_problem(scn)
    assert GwacStrategy(ctx)._steering().buffer == 0.1
    assert GwacStrategy(ctx, buffer=0.0)._steering().buffer == 0.0
    for bad in (-0.1, float("nan")):
        with pytest.raises(OptionError, match="buffer"):
            GwacStrategy(ctx, buffer=bad)
    # it takes effect: the steering's choices differ, and the run is still audited
    plain = gwac.simulate(scn, strategy=GwacStrategy(ctx, buffer=0.0))
    kept = gwac.simulate(scn, strategy=GwacStrategy(ctx, buffer=0.3))
    assert _crowd_events(plain) and _crowd_events(kept)
    assert not np.array_equal(plain.trajectory, kept.trajectory)
    for run in (plain, kept):
        assert run.status is RunStatus.REACHED
        assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
        assert run.audit.min_clearance > 0  # in margins at times (herding), never a body


def test_the_steering_evade_looks_near_first():
    from gwac.online.strategy import STEER_EVADE_NEAR
    from gwac.online.vo import VOStrategy

    ctx = gwac.online.DynamicContext.from_problem(_crowd_scene(crowd=3))
    assert GwacStrategy(ctx)._steering().evade_near == STEER_EVADE_NEAR == 0.5
    assert VOStrategy(ctx).evade_near is None  # the vo baseline is unchanged
    for bad in ({"evade_near": 0.5}, {"evade": "clearance", "evade_near": 0.0},
                {"evade": "clearance", "evade_near": float("nan")}):
        with pytest.raises(OptionError, match="evade_near"):
            VOStrategy(ctx, **bad)


def _benchmark_scene(seed: int, name: str):
    """A scene of the crowd benchmark (benchmarks/crowds.py, ``--runs 48 --seed SEED``)."""
    import sys

    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    import crowds

    spec = next(s for s in crowds.scene_specs(48, seed) if s["name"] == name)
    return crowds.make_scene(spec)


class _Recorder:
    """The ``gwac`` strategy, recording each decision with what it was made from."""

    name = "gwac"

    def __init__(self, inner: GwacStrategy):
        self.inner, self.log = inner, []

    def decide(self, t, route, known):
        d = self.inner.decide(t, route, known)
        self.log.append((t, list(known), d, self.inner._escaping is not None))
        return d


def test_the_steering_escape_is_an_option():
    from gwac.online.strategy import STEER_ESCAPE

    ctx = gwac.online.DynamicContext.from_problem(_crowd_scene(crowd=3))
    assert STEER_ESCAPE is True and GwacStrategy(ctx).escape is True
    assert GwacStrategy(ctx, escape=False).escape is False


@pytest.mark.parametrize("seed,name", [(1, "groups-s1-c3-t34-along"),
                                       (2, "groups-s2-c7-t46-across")])
def test_the_steering_evade_drives_a_way_out_where_the_fan_went_into_margins(seed, name):
    from gwac.geometry.convex import convex_hull, distance_to_convex

    scn = _benchmark_scene(seed, name)
    runs, logs = {}, {}
    for escape in (True, False):
        rec = _Recorder(GwacStrategy(gwac.online.DynamicContext.from_problem(scn),
                                     escape=escape))
        runs[escape], logs[escape] = gwac.simulate(scn, strategy=rec), rec.log
    # the fan of straight moves alone (gwac 0.9.2) went into people's margins here
    assert runs[False].audit.avoidable
    run = runs[True]
    assert run.status is RunStatus.REACHED
    assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    assert not run.audit.avoidable, run.audit.avoidable
    # the ways out: steering evades, each first period keeping every sensed obstacle's
    # margin as predicted when it was decided
    ways = [(t, known, d) for t, known, d, esc in logs[True] if esc]
    assert ways
    margin, tol = scn.margin, 1e-9 * max(scn.world[2] - scn.world[0], 1.0)
    for t, known, d in ways:
        assert d.kind is DecisionKind.EVADE and d.steering
        taus = np.linspace(t, d.until, 11)
        s = np.interp(taus, d.knots[:, 1], d.knots[:, 0])
        pts = np.array([d.route.point_at(x) for x in s])
        for ob in known:
            hull = convex_hull(np.asarray(ob.shape, float))
            gap = [distance_to_convex(p[None, :], hull + ob.position(tau))[0]
                   for p, tau in zip(pts, taus, strict=True)]
            assert min(gap) >= margin - tol, (t, ob.index, min(gap))
    # every change between driving a way and the fan's evade is in the event log: each
    # evade decision's event says which (a way keeps the margin: clearance >= margin)
    evades = [(t, d, esc) for t, _, d, esc in logs[True] if d.kind is DecisionKind.EVADE]
    for (_, _, a), (t, d, b) in zip(evades, evades[1:], strict=False):
        if a != b:
            ev = [e for e in d.events if e["kind"] == EventKind.EVADE]
            assert ev, t
            if b:
                assert ev[0]["clearance"] >= margin - tol, (t, ev[0])


SQUARE = np.array([[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]])


def _people(rng, n, shape=SQUARE):
    from gwac.online.route import Sensed

    out = []
    for _ in range(n):
        v = rng.uniform(-1.5, 1.5, 2) if rng.random() < 0.7 else np.zeros(2)
        out.append(Sensed(int(rng.integers(0, max(1, n // 2))), float(rng.uniform(-1, 0)),
                          rng.uniform(0, 12, 2), v, shape))
    return out


@pytest.mark.parametrize("seed", range(20))
def test_the_people_in_range_are_counted_over_the_first_of_the_steered_list(seed):
    # the decision counts over the steered list (the sensed people, then their second
    # predictions): the count of its first len(known) is the count of known alone
    ctx = gwac.online.DynamicContext.from_problem(gwac.load_scenario("fig5"))
    rng = np.random.default_rng(seed)
    known = _people(rng, int(rng.integers(0, 30)))
    extra = _people(rng, int(rng.integers(0, 10)))
    pos, t = rng.uniform(0, 12, 2), float(rng.uniform(0, 2))
    alone = GwacStrategy(ctx, crowd=2).in_range(t, pos, known)
    want = sum(np.hypot(*(ob.position(t) - pos)) <= ctx.sensor_range for ob in known)
    assert alone == want
    assert GwacStrategy(ctx, crowd=2).in_range(t, pos, known + extra, len(known)) == alone


@pytest.mark.parametrize("seed", range(20))
def test_an_obstacle_blocking_the_way_stands_still_as_its_sensing_says(seed):
    from gwac.online.vo import VOStrategy

    ctx = gwac.online.DynamicContext.from_problem(gwac.load_scenario("fig5"))
    rng = np.random.default_rng(seed)
    # indices repeat (as a person's second prediction repeats it), some people stand
    known = _people(rng, int(rng.integers(1, 30)))
    meets = [int(k) for k in rng.integers(0, 20, int(rng.integers(1, 5)))]
    stopped = {ob.index for ob in known if ob.stopped}
    assert VOStrategy(ctx)._any_stopped(meets, known) == any(m in stopped for m in meets)
