"""Real crowds: the ``disappear`` field, the audit's unavoidable violations, the reference
and the figures with obstacles that vanish, and the crowd importer (``gwac import-crowd``)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gwac.cli import main
from gwac.errors import OptionError, ScenarioError
from gwac.evaluation.audit import AuditReport, audit, is_unavoidable
from gwac.evaluation.reference import brute_force_arrival, time_optimal_arrival
from gwac.geometry import tolerance
from gwac.maps.crowd import (
    CROWD_DEFAULTS,
    body_polygon,
    crowd_names,
    crowd_path,
    crowd_scenario,
    load_crowd,
)
from gwac.scenario import (
    builtin_names,
    builtin_path,
    load_scenario,
    save_scenario,
    scenario_from_dict,
    scenario_json_schema,
    scenario_to_dict,
    track_of,
)

SQUARE = [[-1, -1], [1, -1], [1, 1], [-1, 1]]
DATA = Path(__file__).parent / "data" / "crowds"
ZARA = Path(__file__).parents[1] / "src" / "gwac" / "maps" / "data" / "crowds_zara01.txt"


def scene(dynamic=(), margin=1.0, world=(0, 0, 100, 100), start=(1, 1), goal=(99, 99),
          static=()):
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": margin,
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.0, "max_speed": 3.0,
                  "sensor_range": 10.0},
        "static_obstacles": [list(map(list, p)) for p in static],
        "dynamic_obstacles": list(dynamic),
    })


def moving(start, legs=(), appear=0.0, disappear=None, shape=SQUARE):
    d = {"shape": shape, "start": list(start), "appear": appear,
         "legs": [{"velocity": list(v), "duration": t} for v, t in legs]}
    if disappear is not None:
        d["disappear"] = disappear
    return d


# --------------------------------------------------------------------------------------
# the format


def test_disappear_is_optional_and_read():
    scn = scene([moving((50, 50), appear=2.0, disappear=7.5), moving((20, 20))])
    a, b = scn.dynamic_obstacles
    assert a.disappear == 7.5 and b.disappear is None
    ta, tb = track_of(a), track_of(b)
    assert ta.disappear == 7.5 and tb.disappear == math.inf
    assert [ta.exists(t) for t in (1.9, 2.0, 7.4, 7.5, 9.0)] == [False, True, True, False,
                                                                  False]
    assert tb.exists(1e9) and not tb.exists(-1.0)
    ts = np.linspace(0, 10, 101)
    np.testing.assert_array_equal(ta.exists_at(ts), [ta.exists(t) for t in ts])
    np.testing.assert_array_equal(tb.exists_at(ts), [tb.exists(t) for t in ts])
    assert ta.exists_at(3.0).shape == (1,)


@pytest.mark.parametrize("appear, disappear, ok", [(2.0, 2.0, False), (2.0, 1.5, False),
                                                   (0.0, 0.0, False), (3, 10, True)])
def test_disappear_must_come_after_appear(appear, disappear, ok):
    data = [moving((50, 50), appear=appear, disappear=disappear)]
    if ok:
        assert scene(data).dynamic_obstacles[0].disappear == disappear
        return
    with pytest.raises(ScenarioError) as exc:
        scene(data)
    msg = str(exc.value)
    assert "dynamic_obstacles[0].disappear" in msg and "> appear" in msg
    assert "\n" not in msg


def test_bad_disappear_values_are_one_line(tmp_path, capsys):
    base = yaml.safe_load(builtin_path("env1").read_text())
    base["dynamic_obstacles"][0]["disappear"] = "soon"
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(base))
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "dynamic_obstacles[0].disappear" in err


def test_saving_writes_disappear_only_when_set(tmp_path):
    for name in builtin_names():
        scn = load_scenario(name)
        for suffix in (".yaml", ".json"):
            out = save_scenario(scn, tmp_path / f"{name}{suffix}")
            assert "disappear" not in out.read_text()
    scn = scene([moving((50, 50), [((1, 0), 3)], appear=1.0, disappear=4.0), moving((9, 9))])
    for suffix in (".yaml", ".json"):
        out = save_scenario(scn, tmp_path / f"d{suffix}")
        back = load_scenario(out)
        assert back == scn
        assert out.read_text().count("disappear") == 1


def test_json_schema_knows_disappear():
    jsonschema = pytest.importorskip("jsonschema")
    schema = scenario_json_schema()
    props = schema["$defs"]["DynamicObstacle"]["properties"]
    assert "disappear" in props and "appear" in props["disappear"]["description"]
    good = json.loads(json.dumps(scenario_to_dict(scene([moving((5, 5), disappear=3.0)]))))
    jsonschema.validate(good, schema)
    good["dynamic_obstacles"][0]["disappear"] = -1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(good, schema)


# --------------------------------------------------------------------------------------
# the audit


def line(y=50.0, t_end=98.0):
    """The robot along y = ``y`` from x = 1 at t = 0, 1 m/s."""
    return [[0.0, 1.0, y], [t_end, 1.0 + t_end, y]]


def test_appearing_inside_the_margin_is_unavoidable():
    # at t = 10 the robot is at x = 11; the square appears centred at (11.5, 50)
    scn = scene([moving((11.5, 50), appear=10.0)])
    traj = line()
    r = audit(scn, traj)
    assert not r.ok
    (v,) = r.violations
    assert v["what"] == "dynamic" and v["t"] == pytest.approx(10.0)
    assert v["unavoidable"] is True and is_unavoidable(scn, traj, v)
    assert r.unavoidable == [v] and r.avoidable == []
    assert v["depth"] == pytest.approx(scn.margin - v["clearance"]) and v["depth"] > 0


def test_appearing_at_time_zero_on_the_start_is_unavoidable():
    scn = scene([moving((1.5, 50))])
    r = audit(scn, line())
    (v,) = r.violations
    assert v["t"] == 0.0 and v["unavoidable"] and is_unavoidable(scn, line(), v)


def test_appearing_outside_then_approached_is_avoidable():
    # appears at t = 10 at x = 30, 19 m ahead of the robot, and stays: the robot walks in
    scn = scene([moving((30, 50), appear=10.0)])
    traj = line()
    r = audit(scn, traj)
    (v,) = r.violations
    assert v["t"] == pytest.approx(27.0)            # x = 28 is 1 m from the square's side
    assert v["unavoidable"] is False and not is_unavoidable(scn, traj, v)
    assert r.avoidable == [v] and r.unavoidable == []
    assert v["depth"] == pytest.approx(1.0)         # straight through: clearance 0


def test_only_the_episode_at_the_appearance_is_unavoidable():
    # appears on the robot at t = 10 (x = 11); the robot goes back, then comes through again
    scn = scene([moving((11, 50), appear=10.0)])
    traj = [[0, 1, 50], [10, 11, 50], [20, 1, 50], [40, 21, 50]]   # out at t = 12
    r = audit(scn, traj)
    first, second = r.violations
    assert first["t"] == pytest.approx(10.0) and first["unavoidable"]
    assert second["t"] > 20 and not second["unavoidable"]
    assert [is_unavoidable(scn, traj, v) for v in r.violations] == [True, False]
    assert len(r.avoidable) == len(r.unavoidable) == 1


def test_an_obstacle_that_vanished_before_the_robot_got_there_is_no_violation():
    # parked at x = 30 until t = 20; the robot reaches x = 28 at t = 27
    gone = scene([moving((30, 50), disappear=20.0)])
    r = audit(gone, line())
    assert r.ok and r.violations == []
    assert r.min_clearance > 5
    stays = scene([moving((30, 50))])               # the same obstacle without disappear
    assert not audit(stays, line()).ok
    # vanishing later than the robot's arrival: caught, and its episode ends at disappear
    late = scene([moving((30, 50), disappear=28.0)])
    (v,) = audit(late, line()).violations
    assert v["t"] == pytest.approx(27.0) and v["clearance"] == pytest.approx(0.0, abs=1e-9)
    assert v["depth"] == pytest.approx(1.0)


def test_static_and_world_violations_are_avoidable_with_a_depth():
    scn = scene(static=[[[40, 40], [60, 40], [60, 60], [40, 60]]],
                dynamic=[moving((1.5, 50))])
    traj = line()
    r = audit(scn, traj, reached=True)
    kinds = {v["what"]: v for v in r.violations}
    assert set(kinds) == {"dynamic", "static", "goal"}
    assert kinds["static"]["depth"] == pytest.approx(1.0)
    for v in r.violations:
        assert is_unavoidable(scn, traj, v) == (v["what"] == "dynamic")
    assert len(r.avoidable) == 2 and len(r.unavoidable) == 1
    out = audit(scene(), [[0, 1, 1], [3, -2, 1]])
    (w,) = out.violations
    assert w["what"] == "world" and w["depth"] == pytest.approx(-w["clearance"]) == 2.0


def test_report_round_trips_with_its_unavoidable_violations():
    scn = scene([moving((11.5, 50), appear=10.0), moving((30, 50), appear=10.0)])
    r = audit(scn, line())
    assert len(r.unavoidable) == 1 and len(r.avoidable) == 1
    data = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    back = AuditReport.from_dict(data, scn.margin)
    assert back.ok == r.ok is False
    assert back.unavoidable == r.unavoidable and back.avoidable == r.avoidable
    # an old run file without the flags: every violation counts as avoidable
    for v in data["violations"]:
        del v["unavoidable"]
    old = AuditReport.from_dict(data, scn.margin)
    assert old.unavoidable == [] and len(old.avoidable) == 2


@settings(max_examples=40, deadline=None)
@given(appear=st.floats(0, 20), life=st.floats(0.01, 30), y=st.floats(45, 55),
       vx=st.floats(-1, 1))
def test_audit_agrees_with_sampling_while_the_obstacle_exists(appear, life, y, vx):
    scn = scene([moving((25, 50), [((vx, 0.0), 40.0)], appear=appear,
                        disappear=appear + life)])
    traj = line(y=y, t_end=40.0)
    r = audit(scn, traj)
    tr = track_of(scn.dynamic_obstacles[0])
    ts = np.linspace(0, 40, 4001)
    alive = tr.exists_at(ts)
    robot = np.column_stack([1 + ts, np.full_like(ts, y)])
    g = shapely.Polygon(tr.shape)
    d = shapely.distance(shapely.points(robot - tr.positions(ts)), g)
    sampled = np.where(alive, d, np.inf)
    tol = tolerance(scn.world)
    if np.min(sampled) < scn.margin - tol - 1e-6:
        assert not r.ok
    if np.min(np.where(alive, d, np.inf)) > scn.margin + 0.02:   # sampling step 0.01 m
        assert r.ok
    for v in r.violations:
        assert appear - 1e-9 <= v["t"] < appear + life
        # unavoidable exactly when the robot was inside at the appearance, for this episode
        inside0 = float(shapely.distance(shapely.Point(robot[0] + [appear, 0]
                                                       - tr.position(appear)), g))
        assert v["unavoidable"] == (abs(v["t"] - appear) < 1e-9 and inside0 < scn.margin - tol)
    assert r.min_clearance <= np.min(sampled) + 1e-9


# --------------------------------------------------------------------------------------
# the time-optimal reference


def ref_scene(dynamic, margin=0.5):
    return scenario_from_dict({
        "version": 1, "world": [-100, -100, 100, 100], "margin": margin,
        "robot": {"start": [0, 0], "goal": [20, 0], "speed": 1.0, "max_speed": 3.0,
                  "sensor_range": 10.0},
        "dynamic_obstacles": list(dynamic),
    })


LINE = [[0, 0], [20, 0]]


def test_reference_waits_for_a_parked_obstacle_to_vanish():
    # parked on the path at x = 10 (enlarged half-size 1.5) until t = 10: reach x = 8.5 at
    # t = 10, then 11.5 m more
    parked = ref_scene([moving((10, 0), disappear=10.0)])
    assert time_optimal_arrival(parked, LINE) == pytest.approx(21.5)
    assert time_optimal_arrival(ref_scene([moving((10, 0))]), LINE) == math.inf
    lattice = brute_force_arrival(parked, LINE, dt=0.1, ds=0.1)
    assert 21.5 - 1e-6 <= lattice <= 21.5 + 0.5


def test_reference_ignores_an_obstacle_after_it_vanishes_mid_crossing():
    # a crossing obstacle that would block the path at x = 10 over t in (8.5, 11.5) vanishes
    # at t = 9.5: the robot passes x = 8.5 .. 11.5 after t = 9.5
    scn = ref_scene([moving((10, -10), [((0, 1), 30)], disappear=9.5)])
    full = ref_scene([moving((10, -10), [((0, 1), 30)])])
    assert time_optimal_arrival(full, LINE) == pytest.approx(23.0)
    exact = time_optimal_arrival(scn, LINE)
    assert exact == pytest.approx(9.5 - 8.5 + 20.0)      # at x = 8.5 by t = 9.5: 1 s late
    lattice = brute_force_arrival(scn, LINE, dt=0.05, ds=0.05)
    assert exact <= lattice + 1e-6 <= exact + 0.5


def random_vanishing_case(seed):
    rng = np.random.default_rng(seed)
    path = np.array([[0.0, 0.0], [6.0, 0.0], [9.0, 3.0]])
    obs = []
    for _ in range(3):
        k = int(rng.integers(0, 2))
        c = path[k] + rng.uniform(0.2, 0.8) * (path[k + 1] - path[k])
        t_meet = rng.uniform(0.5, 1.3) * float(np.hypot(*c))
        d = rng.uniform(0, 2 * np.pi)
        vel = rng.uniform(0.3, 1.0) * np.array([np.cos(d), np.sin(d)])
        appear = float(rng.uniform(0, 2))
        life = float(rng.uniform(1, 8))
        legs = [(tuple(vel), t_meet + 3.0), ((0.0, 0.0), 3.0)]
        obs.append(moving(c - vel * t_meet, legs, appear=appear, disappear=appear + life))
    return ref_scene(obs, margin=0.3), path


@pytest.mark.parametrize("seed", range(4))
def test_reference_is_below_and_close_to_the_lattice_with_vanishing_obstacles(seed):
    scn, path = random_vanishing_case(seed)
    exact = time_optimal_arrival(scn, path)
    lattice = brute_force_arrival(scn, path, dt=0.08, ds=0.08)
    assert exact <= lattice + 1e-6
    if math.isfinite(lattice):
        assert lattice - exact <= 1.0


def test_random_vanishing_cases_are_not_trivial():
    delays = []
    for s in range(4):
        scn, path = random_vanishing_case(s)
        L = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
        exact = time_optimal_arrival(scn, path)
        never = scn.model_copy(update={"dynamic_obstacles": [
            o.model_copy(update={"disappear": None}) for o in scn.dynamic_obstacles]})
        delays.append((exact > L + 1e-6, time_optimal_arrival(never, path) > exact + 1e-6))
    assert sum(a for a, _ in delays) >= 1       # obstacles get in the way
    assert sum(b for _, b in delays) >= 1       # and their vanishing matters


# --------------------------------------------------------------------------------------
# figures and animation


def marker_lines(artists, marker):
    return [a for a in artists if isinstance(a, Line2D) and a.get_marker() == marker]


def test_plot_scene_ends_a_vanishing_trajectory_and_marks_it():
    from gwac.plotting import plot_scene

    scn = scene([moving((10, 10), [((1, 0), 10), ((0, 1), 10)], disappear=15.0),
                 moving((50, 10), [((1, 0), 10), ((0, 1), 10)])])
    ax = Figure().add_subplot(1, 1, 1)
    artists = plot_scene(scn, ax=ax)
    paths = [a for a in artists if isinstance(a, Line2D) and a.get_marker() in ("None", None)
             and len(a.get_xdata()) > 1]
    vanish, stays = paths
    np.testing.assert_allclose(np.column_stack(vanish.get_data()),
                               [[10, 10], [20, 10], [20, 15]])
    np.testing.assert_allclose(np.column_stack(stays.get_data()),
                               track_of(scn.dynamic_obstacles[1]).p0)
    (x,) = marker_lines(artists, "x")
    np.testing.assert_allclose(np.column_stack(x.get_data()), [[20, 15]])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "where it vanishes" in labels


def test_plot_scene_without_disappear_has_no_vanishing_mark():
    from gwac.plotting import plot_scene

    scn = load_scenario("fig5")
    ax = Figure().add_subplot(1, 1, 1)
    artists = plot_scene(scn, ax=ax)
    assert marker_lines(artists, "x") == []
    assert "where it vanishes" not in [t.get_text() for t in ax.get_legend().get_texts()]


def red_pixels(rgb):
    target = np.array([0xD6, 0x27, 0x28])
    return int(np.sum(np.abs(rgb.astype(int) - target).sum(axis=2) < 60))


@pytest.mark.parametrize("disappear, shown_at_end", [(5.0, False), (None, True)])
def test_animation_stops_drawing_an_obstacle_after_it_vanishes(tmp_path, disappear,
                                                               shown_at_end):
    from PIL import Image

    from gwac.online import Run
    from gwac.planning import plan
    from gwac.plotting import animate_run

    big = [[-3, -3], [3, -3], [3, 3], [-3, 3]]
    scn = scene([moving((10, 14), appear=0.0, disappear=disappear, shape=big)],
                world=(0, 0, 20, 20), start=(1, 1), goal=(19, 1), margin=0.5)
    res = plan(scn, "exact")
    run = Run.from_dict({
        "version": 1, "status": "reached", "reason": "", "seed": 0, "plan": res.to_dict(),
        "trajectory": [[0.0, 1, 1], [18.0, 19, 1]], "events": [], "waiting": [],
        "speeds": [], "total_wait_s": 0.0, "arrival_time_s": 18.0, "distance_m": 18.0}, scn)
    out = animate_run(run, tmp_path / "a.gif", frames=4, dpi=40)
    with Image.open(out) as im:
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(3)
        last = np.asarray(im.convert("RGB")).copy()
    assert red_pixels(first) > 200
    assert (red_pixels(last) > 200) == shown_at_end


# --------------------------------------------------------------------------------------
# the importer


def zara_raw():
    a = np.loadtxt(ZARA)
    return a[:, 0].astype(int), a[:, 1].astype(int), a[:, 2:4]


def test_zara_sample_is_bundled_and_named():
    assert "zara01" in crowd_names()
    assert crowd_path("zara01").read_bytes() == ZARA.read_bytes()
    with pytest.raises(ScenarioError, match="bundled: zara01"):
        crowd_path("zara99")


def test_zara_counts_and_times_on_the_grid():
    frames, ids, _ = zara_raw()
    crowd = load_crowd("zara01")
    assert crowd.frame_step == 10 and crowd.dt == 0.4
    assert len(crowd.t) == len(frames)
    assert len(crowd.pedestrians) == len(np.unique(ids))
    steps = crowd.t / 0.4
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert crowd.span == (0.0, pytest.approx((frames.max() - frames.min()) / 10 * 0.4))


def test_every_zara_pedestrian_is_at_each_sample_at_its_time():
    frames, ids, xy = zara_raw()
    scn = crowd_scenario("zara01", start=(1, 6), goal=(14, 6))
    assert len(scn.dynamic_obstacles) == len(np.unique(ids))   # all have >= 2 samples
    for k, pid in enumerate(np.unique(ids)):               # obstacles in increasing id
        sel = ids == pid
        t = (frames[sel] - frames.min()) / 10 * 0.4
        o = scn.dynamic_obstacles[k]
        tr = track_of(o)
        assert o.appear == pytest.approx(t.min()) and o.disappear == pytest.approx(t.max())
        assert len(o.legs) == sel.sum() - 1
        np.testing.assert_allclose(tr.positions(t), xy[sel], atol=1e-9, rtol=0)
        assert tr.exists(t.min()) and not tr.exists(t.max())
    x0, y0, x1, y1 = scn.world
    assert (x0, y0, x1, y1) == pytest.approx((xy[:, 0].min() - 1, xy[:, 1].min() - 1,
                                              xy[:, 0].max() + 1, xy[:, 1].max() + 1),
                                             abs=1e-6)
    assert scn.margin == 0.3 and scn.enlarge == "offset" and scn.planner.method == "exact"
    assert scn.planner.dynamic.timeout_s == 600
    assert (scn.robot.speed, scn.robot.max_speed, scn.robot.sensor_range) == (1, 2, 6)


def test_window_interpolates_at_its_start_and_cuts_at_its_end():
    crowd = load_crowd("zara01")
    t0, t1 = 101.0, 121.0                      # 101 is between samples (every 0.4 s)
    scn = crowd_scenario(crowd, start=(1, 6), goal=(14, 6), t_from=t0, t_to=t1)
    win = crowd.window(t0, t1)
    assert len(scn.dynamic_obstacles) == len(win.ids)
    present = 0
    for k, pid in enumerate(win.ids):
        ts, xy = crowd.samples(pid)
        o = scn.dynamic_obstacles[k]
        tr = track_of(o)
        used = (ts >= t0) & (ts <= t1)
        if ts[0] < t0:                              # already walking at t0
            present += 1
            assert o.appear == 0.0
            np.testing.assert_allclose(tr.position(0.0),
                                       [np.interp(t0, ts, xy[:, 0]),
                                        np.interp(t0, ts, xy[:, 1])], atol=1e-9)
        else:
            assert o.appear == pytest.approx(ts[used][0] - t0)
        assert o.disappear == pytest.approx(ts[used][-1] - t0)
        assert o.disappear <= t1 - t0 + 1e-9
        np.testing.assert_allclose(tr.positions(ts[used] - t0), xy[used], atol=1e-9)
    assert present >= 1
    # every pedestrian with two samples in the window is there, no other
    expected = [p for p in crowd.pedestrians
                if np.count_nonzero((crowd.samples(p)[0] >= t0) & (crowd.samples(p)[0] <= t1))
                + (crowd.samples(p)[0][0] < t0 <= crowd.samples(p)[0][-1]) >= 2]
    assert win.ids == [int(p) for p in expected]


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


TEXT = """\
# frame ped x y (extra columns ignored)
100 1 0.0 0.0 9 9
110 1 1.0 0.0 9 9
120 1 2.0 0.0
130 1 2.0 0.0
140 1 2.0 1.0
110 2 5.0 5.0
120 3 -1.0 4.0
130 3 -1.5 4.0
"""


def test_text_file_legs_stops_skips_and_frame_step(tmp_path):
    f = write(tmp_path, "c.txt", TEXT)
    crowd = load_crowd(f)
    assert crowd.frame_step == 10
    assert crowd.t.tolist() == pytest.approx([0, 0.4, 0.8, 1.2, 1.6, 0.4, 0.8, 1.2])
    win = crowd.window()
    assert win.ids == [1, 3] and win.skipped == [2]
    scn = crowd_scenario(crowd, start=(0, 2), goal=(3, 2))
    a, b = scn.dynamic_obstacles
    assert [leg.velocity for leg in a.legs] == [pytest.approx([2.5, 0]),
                                                pytest.approx([2.5, 0]), [0.0, 0.0],
                                                pytest.approx([0, 2.5])]
    assert a.disappear == pytest.approx(1.6) and b.appear == pytest.approx(0.8)
    assert b.disappear == pytest.approx(1.2)
    assert scn.world == pytest.approx([-2.5, -1, 3, 5])   # data box padded by 1 m
    # --frame-step and --dt
    slow = load_crowd(f, frame_step=5, dt=1.0)
    assert slow.t.max() == pytest.approx(8.0)


def test_frame_step_is_the_most_common_difference(tmp_path):
    rows = [f"{fr} 1 {i * 0.1} 0" for i, fr in enumerate([0, 6, 12, 18, 24, 100, 106])]
    crowd = load_crowd(write(tmp_path, "e.txt", "\n".join(rows) + "\n"))
    assert crowd.frame_step == 6
    assert crowd.t[-1] == pytest.approx(106 / 6 * 0.4)


def test_csv_matches_the_text_file(tmp_path):
    txt = load_crowd(write(tmp_path, "c.txt", TEXT))
    rows = ["x,id,t,y,extra"] + [f"{x},{i},{t},{y},z" for t, i, (x, y)
                                  in zip(txt.t, txt.ids, txt.xy, strict=True)]
    csv = load_crowd(write(tmp_path, "c.csv", "\n".join(rows) + "\n"))
    assert csv.frame_step is None
    np.testing.assert_array_equal(csv.ids, txt.ids)
    np.testing.assert_allclose(csv.t, txt.t)
    np.testing.assert_array_equal(csv.xy, txt.xy)
    a = crowd_scenario(csv, start=(0, 2), goal=(3, 2))
    b = crowd_scenario(txt, start=(0, 2), goal=(3, 2))
    assert a.dynamic_obstacles == b.dynamic_obstacles
    with pytest.raises(OptionError, match="CSV"):
        load_crowd(tmp_path / "c.csv", dt=0.4)


@pytest.mark.parametrize("name, text, words", [
    ("a.txt", "0 1 1 2\n10 1 abc 2\n", ["line 2", "x (column 3)", "not a number"]),
    ("b.txt", "0 1 1 2\n10.5 1 1 2\n", ["line 2", "frame", "not an integer"]),
    ("c.txt", "0 1 1 2\n10 x 1 2\n", ["line 2", "pedestrian id", "not an integer"]),
    ("d.txt", "0 1 1\n", ["line 1", "at least 4 columns"]),
    ("e.txt", "0 1 1 nan\n", ["line 1", "finite"]),
    ("f.txt", "0 1 1 2\n0 1 1 3\n", ["pedestrian 1", "two samples", "lines 1 and 2"]),
    ("g.txt", "\n# nothing\n", ["no samples"]),
    ("h.txt", "", ["empty"]),
    ("i.csv", "0,1,1,2\n1,1,2,2\n", ["line 1", "header", "t,id,x,y"]),
    ("j.csv", "t,id,x,y\n0,1,1\n", ["line 2", "fields"]),
    ("k.csv", "t,id,x,y\n0,1.5,1,2\n", ["line 2", "id", "not an integer"]),
])
def test_bad_files_are_one_line(tmp_path, name, text, words):
    f = write(tmp_path, name, text)
    with pytest.raises(ScenarioError) as exc:
        load_crowd(f)
    msg = str(exc.value)
    assert msg.startswith(str(f)) and "\n" not in msg
    for w in words:
        assert w in msg


def test_integral_float_frames_are_integers(tmp_path):
    crowd = load_crowd(write(tmp_path, "f.txt", "1.0e1 1 0 0\n20.0 1.0 1 0\n"))
    assert crowd.t.tolist() == [0.0, 0.4] and crowd.ids.tolist() == [1, 1]


def test_empty_window_and_bad_options(tmp_path):
    crowd = load_crowd(write(tmp_path, "c.txt", TEXT))
    with pytest.raises(ScenarioError, match="empty"):
        crowd.window(10, 20)
    with pytest.raises(ScenarioError, match="empty"):
        crowd.window(0.5, 0.7)        # one point each at most: pedestrians 1 and 3 skipped
    with pytest.raises(OptionError):
        crowd.window(2, 1)
    with pytest.raises(OptionError):
        crowd_scenario(crowd)         # no start/goal, no template
    with pytest.raises(OptionError):
        load_crowd(tmp_path / "c.txt", frame_step=0)


@pytest.mark.parametrize("sides", [6, 7, 8])
@pytest.mark.parametrize("radius", [0.05, 0.25, 0.3, 1.7])
def test_body_polygon_contains_the_disc(sides, radius):
    p = body_polygon(radius, sides)
    assert len(p) == sides
    poly = shapely.Polygon(p)
    assert poly.is_valid and shapely.Point(0, 0).within(poly)
    assert shapely.geometry.polygon.orient(poly, 1.0).equals(poly)      # counter-clockwise
    e = np.roll(p, -1, axis=0) - p
    # distance from the centre to each edge's line: the apothem, >= radius, and tight
    dist = np.abs(e[:, 0] * p[:, 1] - e[:, 1] * p[:, 0]) / np.hypot(*e.T)
    assert np.all(dist >= radius)
    assert np.all(dist <= radius * (1 + 1e-9))
    # the disc (as a fine polygon just outside it) is inside
    disc = shapely.Point(0, 0).buffer(radius, quad_segs=256)
    assert poly.buffer(1e-12 * radius).contains(disc)


def test_body_polygon_options():
    with pytest.raises(OptionError):
        body_polygon(0.25, 5)
    with pytest.raises(OptionError):
        body_polygon(-1.0)


def test_template_gives_world_static_obstacles_margin_and_robot():
    tpl = load_scenario("env1")
    scn = crowd_scenario("zara01", template=tpl, t_from=200, t_to=210,
                         start=(3, 3), timeout_s=50)
    assert scn.world == tpl.world and scn.static_obstacles == tpl.static_obstacles
    assert scn.margin == tpl.margin and scn.enlarge == tpl.enlarge
    assert scn.robot.start == [3, 3] and scn.robot.goal == tpl.robot.goal
    assert scn.robot.speed == tpl.robot.speed
    assert scn.planner.dynamic.timeout_s == 50
    assert len(scn.dynamic_obstacles) == len(load_crowd("zara01").window(200, 210).ids)


def test_an_imported_crowd_steers_unless_its_template_says_otherwise():
    plain = crowd_scenario("zara01", start=(1, 6), goal=(14, 6), t_from=200, t_to=210)
    assert plain.planner.dynamic.crowd == CROWD_DEFAULTS["crowd"] == 2
    tpl = load_scenario("env1")  # no crowd key: the format's default, never
    assert tpl.planner.dynamic.crowd == "never"
    assert crowd_scenario("zara01", template=tpl, t_from=200, t_to=210,
                          start=(3, 3)).planner.dynamic.crowd == CROWD_DEFAULTS["crowd"]
    d = tpl.model_dump()
    for setting in ("never", 4):
        d["planner"]["dynamic"]["crowd"] = setting
        own = scenario_from_dict(d)
        assert crowd_scenario("zara01", template=own, t_from=200, t_to=210,
                              start=(3, 3)).planner.dynamic.crowd == setting


def test_saved_crowd_scene_loads_back_identical(tmp_path):
    scn = crowd_scenario("zara01", start=(1, 6), goal=(14, 6), t_from=200, t_to=230)
    for suffix in (".yaml", ".json"):
        back = load_scenario(save_scenario(scn, tmp_path / f"z{suffix}"))
        assert back == scn


def test_cli_import_crowd_with_a_negative_start(tmp_path, capsys):
    out = tmp_path / "z.yaml"
    status = main(["import-crowd", "zara01", "--out", str(out), "--start", "-0.67,4.29",
                   "--goal", "14,6", "--from", "200", "--to", "260", "--radius", "0.3",
                   "--margin", "0.2", "--speed", "1.2", "--sensor-range", "5",
                   "--timeout", "90"])
    assert status == 0
    line = capsys.readouterr().out.strip()
    win = load_crowd("zara01").window(200, 260)
    assert line.startswith(f"wrote {out}: {len(win.ids)} pedestrians")
    assert f"at most {win.max_at_once()} at once" in line
    scn = load_scenario(out)
    assert scn.robot.start == [-0.67, 4.29] and scn.robot.goal == [14, 6]
    assert scn.margin == 0.2 and scn.robot.speed == 1.2 and scn.robot.sensor_range == 5
    assert scn.planner.dynamic.timeout_s == 90
    r = np.abs(np.asarray(scn.dynamic_obstacles[0].shape)).max()
    assert 0.3 < r < 0.3 / math.cos(math.pi / 8) + 1e-9
    assert len(scn.dynamic_obstacles) == len(win.ids)


def test_cli_import_crowd_csv_and_skipped_count(tmp_path, capsys):
    f = write(tmp_path, "c.csv", "t,id,x,y\n0,1,0,0\n0.5,1,1,0\n2,2,4,4\n")
    out = tmp_path / "c.json"
    assert main(["import-crowd", str(f), "--out", str(out), "--start", "0,0.5",
                 "--goal", "1,0.5"]) == 0
    assert "(1 skipped: fewer than 2 samples in the window)" in capsys.readouterr().out
    assert len(load_scenario(out).dynamic_obstacles) == 1


@pytest.mark.parametrize("argv, words", [
    (["missing.txt"], ["missing.txt", "no such file"]),
    (["BAD"], ["line 2", "not a number"]),
    (["zara01", "--from", "400", "--to", "500"], ["empty"]),
    (["zara01", "--from", "5", "--to", "1"], ["--from/--to"]),
    (["zara01", "--radius", "0"], ["--radius"]),
    (["zara01", "--frame-step", "0"], ["--frame-step"]),
    (["CSV", "--dt", "0.4"], ["--dt", "CSV"]),
    (["zara01", "--start", "50,50"], ["robot.start", "outside the world"]),
])
def test_cli_import_crowd_bad_input_exit_2(tmp_path, capsys, argv, words):
    bad = write(tmp_path, "bad.txt", "0 1 1 2\n10 1 x 2\n")
    csvf = write(tmp_path, "c.csv", "t,id,x,y\n0,1,0,0\n0.5,1,1,0\n")
    argv = [str(bad) if a == "BAD" else str(csvf) if a == "CSV" else a for a in argv]
    base = ["--out", str(tmp_path / "o.yaml")]
    if "--start" not in argv:
        base += ["--start", "1,6", "--goal", "14,6"]
    else:
        base += ["--goal", "14,6"]
    assert main(["import-crowd", *argv, *base]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    for w in words:
        assert w in err
    assert not (tmp_path / "o.yaml").exists()


def test_cli_import_crowd_needs_start_and_goal_without_template(tmp_path, capsys):
    assert main(["import-crowd", "zara01", "--out", str(tmp_path / "o.yaml")]) == 2
    assert "--start and --goal" in capsys.readouterr().err
    assert main(["import-crowd", "zara01", "--out", str(tmp_path / "o.yaml"),
                 "--template", "env1", "--from", "200", "--to", "205", "--quiet"]) == 0
