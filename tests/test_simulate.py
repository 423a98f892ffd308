"""The event-driven simulator: runs on hand-made scenes, audited by gwac.audit."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gwac
from gwac.api import simulate
from gwac.cli import main
from gwac.evaluation import audit
from gwac.maps import generate_scene
from gwac.online import summary_lines
from gwac.scenario import save_scenario, scenario_from_dict

SQ = [[-1, -1], [1, -1], [1, 1], [-1, 1]]


def scene(dyn, statics=(), max_speed=5.0, world=(0, 0, 100, 100), start=(5, 50), goal=(95, 50),
          dynamic=None):
    data = {
        "version": 1, "world": list(world), "margin": 1.0,
        "robot": {"start": list(start), "goal": list(goal), "speed": 1.5,
                  "max_speed": max_speed, "sensor_range": 20.0},
        "static_obstacles": [list(map(list, p)) for p in statics],
        "dynamic_obstacles": dyn,
        "planner": {"method": "exact"},
    }
    if dynamic:
        data["planner"]["dynamic"] = dynamic
    return scenario_from_dict(data)


def kinds(run):
    return [e["kind"] for e in run.events]


def check_run(scn, run):
    """What every run must satisfy: audited safe, consistent trajectory and totals."""
    assert audit(scn, run.trajectory, reached=run.status == "reached").ok
    tr = run.trajectory
    assert np.all(np.diff(tr[:, 0]) > 0)
    assert np.allclose(tr[0], [0.0, *scn.robot.start])
    seg = np.hypot(*np.diff(tr[:, 1:], axis=0).T)
    assert run.distance_m == pytest.approx(seg.sum())
    speed = seg / np.diff(tr[:, 0])
    assert speed.max() <= scn.robot.max_speed + 1e-6
    assert run.total_wait_s == pytest.approx(np.diff(tr[:, 0])[seg < 1e-12].sum())
    for e in run.events:  # a rejoin is logged where and when the robot is at that vertex
        if e["kind"] == "rejoin":
            at = [np.interp(e["t"], tr[:, 0], tr[:, i]) for i in (1, 2)]
            assert at == pytest.approx(e["at"], abs=1e-6)
    assert run.status in ("reached", "blocked", "timeout")
    if run.status == "reached":
        assert np.allclose(tr[-1, 1:], scn.robot.goal)
        assert run.arrival_time_s == pytest.approx(tr[-1, 0])
        assert kinds(run)[-1] == "reached"
    else:
        assert run.reason


def test_crossing_obstacle_exact_waiting_time():
    scn = scene([{"shape": SQ, "start": [50, 20], "legs": [{"velocity": [0, 1.0],
                                                              "duration": 100}]}],
                max_speed=1.5)
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    assert "wait" in kinds(run)
    # analytic waiting time (see test_dynamic): the band of half-size 1 + margin + slack
    half = 2.0 + scn.planner.dynamic.sensing_period * 2.0
    backoff = 1e-5 * 100
    x_wait = 50 - half - backoff
    t_leave = 50 + half - 20
    expected = (t_leave - backoff / 1.5) - (x_wait - 5) / 1.5
    assert run.waiting == [pytest.approx(expected, abs=1e-6)]
    assert run.total_wait_s == pytest.approx(expected, abs=1e-6)
    # it starts again exactly when the obstacle's enlarged shape has left the path
    stand = run.trajectory[np.flatnonzero(np.isclose(run.trajectory[:, 1], x_wait))]
    assert stand[-1, 0] == pytest.approx(t_leave - backoff / 1.5, abs=1e-6)


def test_crossing_obstacle_accelerate_then_cruise():
    scn = scene([{"shape": SQ, "start": [50, 22], "legs": [{"velocity": [0, 1.0],
                                                              "duration": 100}]}])
    run = simulate(scn)
    check_run(scn, run)
    ks = kinds(run)
    assert "accelerate" in ks and "cruise" in ks and "wait" not in ks
    acc = [e for e in run.events if e["kind"] == "accelerate"][0]
    assert run.speeds == [pytest.approx(acc["speed"])]
    assert acc["speed"] > scn.robot.speed
    assert run.arrival_time_s < 90 / 1.5  # faster than cruise all the way


def test_trap_fig11_wait_then_detour():
    # paper Fig. 11: the robot waits for a crossing obstacle, which stops on the path for
    # good (at t = 30.95 s, first sensed stopped at t = 31.0 s): the robot waits 3 s more,
    # then goes round it
    scn = scene([{"shape": SQ, "start": [50, 19.05], "legs": [{"velocity": [0, 1.0],
                                                                 "duration": 30.95}]}],
                max_speed=1.5)
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    ks = kinds(run)
    assert ks.index("wait") < ks.index("maneuver") < ks.index("rejoin")
    t_seen = 31.0  # the first sensing instant (period 0.1 s) after the stop
    man = [e for e in run.events if e["kind"] == "maneuver"][0]
    assert man["t"] == pytest.approx(t_seen + scn.planner.dynamic.trap_wait, abs=1e-6)
    assert man["obstacle"] == 0 and len(man["path"]) >= 3
    # the robot stood from its arrival at the waiting place to the maneuver, bar the short
    # step forward when the obstacle stopped (its slack for unseen motion fell to zero)
    tr = run.trajectory
    arrive = tr[np.flatnonzero(np.isclose(tr[:, 1], 47.799))[0], 0]
    step = 0.2 / scn.robot.speed
    assert run.total_wait_s == pytest.approx(man["t"] - arrive - step, abs=1e-6)
    assert run.total_wait_s > scn.planner.dynamic.trap_wait


def test_obstacle_stopped_before_the_robot_comes_is_gone_round_without_stopping():
    # it stops on the path at t = 20 s, seen by the robot then: the trap time is out at
    # t = 23 s, before the robot reaches its waiting place, so it turns off on the way
    scn = scene([{"shape": SQ, "start": [50, 30], "legs": [{"velocity": [0, 1.0],
                                                              "duration": 20}]}])
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    man = [e for e in run.events if e["kind"] == "maneuver"][0]
    assert man["t"] == pytest.approx(20.0 + scn.planner.dynamic.trap_wait, abs=1e-6)
    assert run.total_wait_s == 0.0
    assert "wait" not in kinds(run)
    # the detour starts where the robot was at that moment, at cruise speed from the start
    tr = run.trajectory
    at = tr[np.flatnonzero(np.isclose(tr[:, 0], man["t"]))[0], 1:]
    assert at == pytest.approx([5 + 1.5 * man["t"], 50.0])
    assert man["path"][0] == pytest.approx(list(at))


def test_two_obstacles_standing_side_by_side_are_gone_round_as_one_wall():
    # they stop across the path at t = 20 s, touching (enlarged: y from 44.6 to 52.5): a
    # detour round the first alone (below, the shorter way) runs into the second
    dyn = [{"shape": SQ, "start": [50, 70.5], "legs": [{"velocity": [0, -1.0], "duration": 20}]},
           {"shape": SQ, "start": [50, 26.6], "legs": [{"velocity": [0, 1.0], "duration": 20}]}]
    scn = scene(dyn, max_speed=1.5)
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    man = [e for e in run.events if e["kind"] == "maneuver"]
    assert len(man) == 1 and man[0]["t"] == pytest.approx(23.0, abs=1e-6)
    assert max(p[1] for p in man[0]["path"]) > 52.5  # over the top of the wall
    assert run.total_wait_s == 0.0


def test_no_rejoin_is_logged_after_a_detour_was_given_up():
    # env1-like seed 6 (frozen as tests/data/env1-seed6.yaml, so that a generator change
    # cannot silently drop the situation): a detour is replaced by a step aside before its
    # end is reached; the end of the abandoned detour must not be logged as reached
    from pathlib import Path

    from gwac.scenario import load_scenario

    scn = load_scenario(Path(__file__).parent / "data" / "env1-seed6.yaml")
    run = simulate(scn, method="exact", seed=6)
    check_run(scn, run)  # every rejoin is logged where and when the robot is there
    ks = kinds(run)
    first_rejoin = ks.index("rejoin")
    assert ks[:first_rejoin].count("maneuver") >= 2  # the situation: a detour given up


def test_second_obstacle_threatens_the_waiting_place():
    dyn = [{"shape": SQ, "start": [50, 20], "legs": [{"velocity": [0, 1.0], "duration": 100}]},
           # appears while the robot waits, heading straight for its waiting place
           {"shape": SQ, "start": [47.8, 54], "appear": 28.6,
            "legs": [{"velocity": [0, -1.0], "duration": 100}]}]
    scn = scene(dyn, max_speed=1.5)
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    ks = kinds(run)
    t_detect = [e["t"] for e in run.events if e["kind"] == "detect" and e["obstacle"] == 1][0]
    assert t_detect >= 28.6
    assert "maneuver" in ks[ks.index("wait"):]
    assert len(run.waiting) == 2


def test_obstacle_turning_back_releases_the_robot():
    dyn = [{"shape": SQ, "start": [50, 20], "legs": [{"velocity": [0, 1.0], "duration": 27},
                                                     {"velocity": [0, -1.0], "duration": 100}]}]
    scn = scene(dyn, max_speed=1.5)
    run = simulate(scn)
    check_run(scn, run)
    ks = kinds(run)
    assert ks.index("wait") < ks.index("cruise")
    t_cruise = [e["t"] for e in run.events if e["kind"] == "cruise"][0]
    # learnt at the first sensing at or after the turn (t = 27 s), not later
    assert 27.0 <= t_cruise <= 27.0 + scn.planner.dynamic.sensing_period + 1e-9
    # without the turn the robot would have waited ~3.7 s; here it does not stop
    assert run.total_wait_s < 1.0


def test_obstacle_sensed_late():
    dyn = [{"shape": SQ, "start": [60, 50], "appear": 30.0,
            "legs": [{"velocity": [0, 1.0], "duration": 100}]}]
    scn = scene(dyn)
    run = simulate(scn)
    check_run(scn, run)
    det = [e for e in run.events if e["kind"] == "detect"]
    assert det and det[0]["t"] >= 30.0
    assert det[0]["t"] == pytest.approx(30.0)  # in range as soon as it appears


def test_head_on_obstacle_maneuver():
    dyn = [{"shape": SQ, "start": [90, 50], "legs": [{"velocity": [-1.0, 0], "duration": 100}]}]
    scn = scene(dyn)
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "reached"
    assert "maneuver" in kinds(run)


def test_standing_in_a_corridor_for_good_is_waited_out_to_the_timeout_with_a_reason():
    # (until 0.2.0 the run ended "blocked" 3 s after the stop was seen: moving obstacles no
    # longer end a run before the timeout; the robot keeps standing and trying again)
    walls = [[[20, 0], [80, 0], [80, 18], [20, 18]], [[20, 22], [80, 22], [80, 40], [20, 40]]]
    dyn = [{"shape": [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]], "start": [50, 10],
            "legs": [{"velocity": [0, 0.0], "duration": 1}]}]
    # the obstacle stands in the corridor (it appears there at t = 10 s)
    dyn[0]["start"] = [50, 20]
    dyn[0]["appear"] = 10.0
    scn = scene(dyn, statics=walls, world=(0, 0, 100, 40), start=(5, 20), goal=(95, 20))
    run = simulate(scn)
    check_run(scn, run)
    assert run.status == "timeout"
    assert "obstacle 0 stopped on the path" in run.reason
    assert "blocked" not in kinds(run)
    assert run.trajectory[-1, 0] == pytest.approx(max(600.0, 20 * 90 / scn.robot.speed))
    stood = run.trajectory[-1, 1]
    assert stood < 50 - 0.5 - 1.0  # before the obstacle's enlarged shape, where it waited
    assert run.audit.ok
    # the run file is strict JSON even with an endless safety interval
    data = json.loads(json.dumps(run.to_dict(), allow_nan=False))
    assert data["status"] == "timeout" and data["arrival_time_s"] is None
    pred = [e for e in data["events"] if e["kind"] == "collision_predicted"]
    assert pred and pred[-1]["interval"][1] is None


def test_timeout_status():
    scn = scene([], dynamic={"timeout_s": 10.0})
    run = simulate(scn)
    assert run.status == "timeout" and run.reason
    assert run.trajectory[-1, 0] == pytest.approx(10.0)
    assert run.arrival_time_s is None


def test_same_seed_same_run():
    scn = generate_scene("env1", n_obstacles=4, n_moving=4, seed=3)
    a = simulate(scn, method="exact")
    b = simulate(scn, method="exact")
    assert np.array_equal(a.trajectory, b.trajectory)
    assert a.events == b.events


def test_run_file_and_cli(tmp_path, capsys):
    scn = scene([{"shape": SQ, "start": [50, 20], "legs": [{"velocity": [0, 1.0],
                                                              "duration": 100}]}],
                max_speed=1.5)
    path = tmp_path / "s.yaml"
    save_scenario(scn, path)
    out = tmp_path / "run.json"
    assert main(["simulate", str(path), "--method", "exact", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    for key in ("version", "status", "seed", "plan", "trajectory", "events", "waiting",
                "speeds", "total_wait_s", "arrival_time_s", "distance_m", "reason", "audit"):
        assert key in data
    assert data["status"] == "reached" and data["audit"]["ok"] is True
    assert all("t" in e and "kind" in e for e in data["events"])
    printed = capsys.readouterr().out
    assert "Waiting vector" in printed and "collision-free" in printed
    run = simulate(scn)
    assert any("Waiting vector" in line for line in summary_lines(run))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000), st.sampled_from(["env1", "env2"]))
def test_random_scenes_are_safe(seed, like):
    scn = generate_scene(like, n_obstacles=6, n_moving=5, seed=seed)
    run = simulate(scn, method="exact")
    check_run(scn, run)
    if run.status != "reached":
        assert run.status == "blocked" and run.reason


def test_false_reached_regression_ends_at_the_goal_or_does_not_say_reached():
    """A real crowd scene (tests/data/false-reached.json) once said ``reached`` at t = 9.6 s
    with the robot 9.5 m from its goal: a schedule that ended before the route's end was
    taken, past its end, as the whole route driven."""
    from pathlib import Path

    from gwac.scenario import load_scenario

    scn = load_scenario(Path(__file__).parent / "data" / "false-reached.json")
    run = simulate(scn, method="exact")
    end = run.trajectory[-1, 1:]
    miss = float(np.hypot(*(end - np.asarray(scn.robot.goal))))
    if run.status == "reached":
        assert miss <= 1e-6 * 17.612
    else:
        assert miss > 1.0  # it is not at the goal, and says so
    assert run.audit.ok, run.audit.violations
    check_run(scn, run)


def test_audit_refuses_a_reached_claim_away_from_the_goal():
    scn = scene([])
    traj = [[0.0, 5.0, 50.0], [10.0, 20.0, 50.0]]
    assert audit(scn, traj).ok  # nothing claimed: a safe partial trajectory
    rep = audit(scn, traj, reached=True)
    assert not rep.ok
    (v,) = rep.violations
    assert v["what"] == "goal" and v["t"] == 10.0
    assert v["clearance"] == pytest.approx(75.0)
    assert audit(scn, [[0.0, 5.0, 50.0], [60.0, 95.0, 50.0]], reached=True).ok


def test_summary_counts_the_enlarged_vertices_when_there_is_no_path():
    # four walls around the goal: no global path. One wall has 5 raw vertices (one collinear)
    # and 4 enlarged ones (bbox); the search space is the enlarged vertices, 16 (the summary
    # once counted the raw ones when there was no path: 17)
    ring = [[[70, 30], [90, 30], [90, 32], [70, 32], [70, 31]],
            [[70, 68], [90, 68], [90, 70], [70, 70]],
            [[70, 30], [72, 30], [72, 70], [70, 70]],
            [[88, 30], [90, 30], [90, 70], [88, 70]]]
    scn = scene([], statics=ring, goal=(80, 50))
    run = simulate(scn, method="exact")
    assert run.status == "blocked" and not run.plan.ok
    (line,) = [x for x in summary_lines(run) if x.startswith("Search space")]
    assert line.split()[-1] == str(sum(len(p) for p in scn.enlarged_obstacles())) == "16"


def test_an_imported_map_above_the_matrix_limit_is_simulated_with_the_exact_planner():
    # 6628 enlarged vertices, more than MAX_MATRIX_VERTICES: the exact method needs no A and B
    # (until 0.3.0 the simulator built them anyway and refused the scene)
    from gwac.maps import GridMap, scenario_from_grid
    from gwac.planning.visibility import MAX_MATRIX_VERTICES

    rng = np.random.default_rng(3)
    cells = rng.random((100, 100)) < 0.2
    cells[:3, :3] = False
    cells[-3:, -3:] = False
    scn = scenario_from_grid(GridMap(cells, 1.0, (0.0, 0.0)), margin=0.1, start=(1.5, 98.5),
                             goal=(98.5, 1.5))
    assert gwac.prepare(scn).n_vertices > MAX_MATRIX_VERTICES
    run = gwac.simulate(scn, method="exact")
    assert run.status == "reached" and run.audit.ok
    assert run.plan.length == pytest.approx(gwac.plan(scn, "exact").length)
