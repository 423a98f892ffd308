"""The peer planners of ``gwac bench`` (gwac.bench.peers): extremitypathfinder and
pyvisgraph reach gwac's exact optimum, OMPL's RRT*, BIT*, PRM* give valid paths no shorter
than it, every peer's path is checked by gwac, a missing package is skipped in one line.

OMPL is only ever run in forked children (the runner's ``execute_run``, or ``_in_child``):
OMPL takes a seed only before its first random number generator exists, so this process
must never plan with it, or the children forked later would inherit a started generator.
"""

from __future__ import annotations

import importlib.util
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
import shapely

from gwac import plan
from gwac.bench import BENCH_STATUSES, BenchmarkDB, experiment_from_dict
from gwac.bench.adapters import adapter_for, plan_peer, simulate_strategy, skip_reason
from gwac.bench.peers import PEERS, PeerPlan, path_length, path_problem, peer_module
from gwac.bench.runner import execute_run
from gwac.maps.generate import generate_scene
from gwac.scenario import load_scenario, prepare, scenario_from_dict

VISIBILITY = ("extremitypathfinder", "pyvisgraph")
OMPL = ("ompl-rrtstar", "ompl-bitstar", "ompl-prmstar")
SCENES = [("fig5", None), ("env1", 0), ("env1", 1), ("env1", 2), ("env2", 0), ("env2", 1)]


def _scene(kind, seed):
    return load_scenario(kind) if seed is None else generate_scene(kind, seed=seed)


def _need(planner):
    pytest.importorskip(peer_module(planner).MODULE)


def _config(run, **extra):
    data = {"experiment": "t", "scenes": [{"generate": "env1", "seeds": [0]}], "runs": [run]}
    return experiment_from_dict(data | extra)


def _edge_scene(block=False):
    """A wall from the world's left edge (its enlargement sticks out of the world), so the
    only way round is on the right; ``block``: a second wall across the whole world."""
    walls = [[[0, 40], [60, 40], [60, 50], [0, 50]], [[30, 60], [50, 60], [50, 70], [30, 70]],
             [[40, 65], [70, 65], [70, 80], [40, 80]]]
    if block:
        walls.append([[0, 20], [100, 20], [100, 25], [0, 25]])
    return scenario_from_dict({
        "version": 1, "name": "edge", "world": [0, 0, 100, 100], "margin": 1.0,
        "enlarge": "offset", "static_obstacles": walls, "dynamic_obstacles": [],
        "robot": {"start": [10, 10], "goal": [10, 90], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 10.0}})


def _independent_check(problem, path):
    """The path's ends, the world and the obstacles checked with shapely alone (not gwac's
    predicates): nothing of the path inside an enlarged obstacle shrunk by 1e-6."""
    P = np.asarray(path, dtype=float)
    assert np.allclose(P[0], problem.start) and np.allclose(P[-1], problem.goal)
    xmin, ymin, xmax, ymax = problem.world
    assert (P[:, 0] >= xmin - 1e-9).all() and (P[:, 0] <= xmax + 1e-9).all()
    assert (P[:, 1] >= ymin - 1e-9).all() and (P[:, 1] <= ymax + 1e-9).all()
    core = shapely.union_all([shapely.Polygon(p).buffer(-1e-6) for p in problem.polygons])
    assert not shapely.LineString(P).intersects(core)


# -- the exact visibility-graph peers -------------------------------------------------------


@pytest.mark.parametrize("planner", VISIBILITY)
@pytest.mark.parametrize("kind,seed", SCENES)
def test_visibility_peers_reach_the_exact_optimum(planner, kind, seed):
    _need(planner)
    problem = prepare(_scene(kind, seed))
    got = peer_module(planner).plan(problem)
    exact = plan(problem, "exact")
    assert got.status == "ok" and path_problem(problem, got.path) is None
    _independent_check(problem, got.path)
    assert path_length(got.path) == pytest.approx(exact.length, rel=1e-6)


@pytest.mark.parametrize("planner", VISIBILITY)
def test_visibility_peers_keep_to_the_world(planner):
    _need(planner)
    problem = prepare(_edge_scene())
    got = peer_module(planner).plan(problem)
    exact = plan(problem, "exact")
    assert got.status == "ok" and path_problem(problem, got.path) is None
    assert path_length(got.path) == pytest.approx(exact.length, rel=1e-6)
    blocked = prepare(_edge_scene(block=True))
    assert plan(blocked, "exact").status.value == "no_path"
    assert peer_module(planner).plan(blocked).status == "no_path"


@pytest.mark.parametrize("planner", VISIBILITY)
def test_an_end_inside_an_obstacle_is_not_given_to_the_peer(planner):
    _need(planner)
    scn = load_scenario("fig5")
    inside = np.mean(prepare(scn).polygons[0], axis=0)
    assert peer_module(planner).plan(prepare(scn.with_robot(start=inside))).status == \
        "invalid_start"
    assert peer_module(planner).plan(prepare(scn.with_robot(goal=inside))).status == \
        "invalid_goal"


@pytest.mark.parametrize("planner", VISIBILITY)
def test_peer_rows_have_gwacs_static_keys(planner):
    _need(planner)
    cfg, = _config({"planner": planner}).configs
    scn = generate_scene("env1", seed=0)
    row = adapter_for(cfg)(scn, cfg, None, 60.0)
    mine, = _config({"planner": "gwac-exact"}).configs
    exact = adapter_for(mine)(scn, mine, None, 60.0)
    assert set(exact) <= set(row)
    assert row["status"] == "ok" and row["solved"] is True
    assert row["length_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert row["min_clearance"] == pytest.approx(exact["min_clearance"], abs=1e-6)
    assert row["min_clearance"] >= scn.margin - 1e-6  # on the enlarged obstacles at best


@pytest.mark.parametrize("planner", VISIBILITY)
def test_an_online_run_follows_the_peers_path(planner):
    _need(planner)
    cfg, = _config({"simulate": "gwac", "planner": planner}).configs
    scn = generate_scene("env1", seed=1)
    row = simulate_strategy(scn, cfg, None, 60.0)
    assert row["status"] == "reached" and row["avoidable"] == 0
    assert row["path_length"] == pytest.approx(plan(scn, "exact").length, rel=1e-6)


# -- gwac checks every peer's path -----------------------------------------------------------


def test_a_bad_peer_path_is_an_invalid_path_row(monkeypatch):
    scn = load_scenario("fig5")
    problem = prepare(scn)
    through = np.array([problem.start, np.mean(problem.polygons[0], axis=0), problem.goal])
    outside = np.array([problem.start, [200.0, 10.0], problem.goal])
    short = np.array([problem.start, [20.0, 20.0]])
    module = peer_module("pyvisgraph")
    cfg, = _config({"planner": "pyvisgraph"}).configs
    for path, word in ((through, "enters an enlarged obstacle"), (outside, "outside the world"),
                       (short, "does not end at the goal")):
        monkeypatch.setattr(module, "plan", lambda problem, p=path: PeerPlan(p, 0.01))
        row = plan_peer(scn, cfg, None, 60.0)
        assert row["status"] == "invalid_path" and row["solved"] is False
        assert word in row["error"] and math.isnan(row["path_length"])
    monkeypatch.setattr(module, "plan", lambda problem: PeerPlan(None, 0.01, "no_path"))
    row = plan_peer(scn, cfg, None, 60.0)
    assert row["status"] == "no_path" and row["solved"] is False
    assert "invalid_path" in BENCH_STATUSES
    with BenchmarkDB(":memory:") as db:
        run = _config({"planner": "pyvisgraph"}).expand()[0]
        db.record(run, {"status": "invalid_path", "solved": False, "time": 0.0}, experiment="t")
        value, = db.conn.execute("SELECT status FROM runs").fetchone()
        assert BENCH_STATUSES[value] == "invalid_path"


# -- a missing package ------------------------------------------------------------------------


@pytest.mark.parametrize("planner", [*VISIBILITY, *OMPL])
def test_a_missing_peer_is_skipped_with_its_line(planner, monkeypatch):
    package = peer_module(planner).MODULE
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == package else real(name, *a))
    line = f"{package}: not installed (pip install gwac[peers]); skipped"
    cfg, = _config({"planner": planner}).configs
    assert peer_module(planner).missing() == line
    assert skip_reason(cfg) == line and adapter_for(cfg) is None
    online, = _config({"simulate": "gwac", "planner": planner}).configs
    assert skip_reason(online) == f"{online.name}: {line}"
    assert execute_run(_config({"planner": planner}).expand()[0])["status"] == "skipped"


def test_installed_peers_are_not_skipped_and_orca_only_without_pyrvo(monkeypatch):
    from gwac.online import orca

    for planner in PEERS:
        cfg, = _config({"planner": planner}).configs
        assert skip_reason(cfg) == peer_module(planner).missing()
    cfg, = _config({"simulate": "orca"}).configs
    assert skip_reason(cfg) == (None if orca.missing() is None
                                else f"{cfg.name}: {orca.missing()} (skipped)")
    monkeypatch.setattr(orca, "missing", lambda: "strategy orca needs pyrvo")
    assert skip_reason(cfg) == f"{cfg.name}: strategy orca needs pyrvo (skipped)"


# -- OMPL, in forked children ------------------------------------------------------------------


def _ompl_child(kind, seed, planner, budget_s, params):
    from gwac.bench.peers import ompl as peer

    return peer.plan(prepare(_scene(kind, seed)), planner, seed=0, budget_s=budget_s,
                     params=params)


def _in_child(fn, *args):
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        return pool.submit(fn, *args).result(timeout=60)


@pytest.mark.parametrize("planner", OMPL)
@pytest.mark.parametrize("kind,seed", [("fig5", None), ("env1", 0), ("env2", 0)])
def test_ompl_paths_are_valid_and_no_shorter_than_the_optimum(planner, kind, seed):
    _need(planner)
    got = _in_child(_ompl_child, kind, seed, planner, 0.5, None)
    problem = prepare(_scene(kind, seed))
    assert got.status == "ok" and path_problem(problem, got.path) is None
    _independent_check(problem, got.path)
    assert path_length(got.path) >= plan(problem, "exact").length - 1e-9
    assert got.extra["budget"] == 0.5 and got.extra["ompl_seed"] == 1.0


def _row(planner, seed, **extra):
    run = {"planner": planner, "seeds": [seed], **extra}
    return execute_run(_config(run, time_limit_s=20).expand()[0])


@pytest.mark.parametrize("planner", ["ompl-rrtstar", "ompl-bitstar"])
def test_the_seed_makes_an_ompl_run_repeatable(planner):
    _need(planner)
    first = _row(planner, 3, params={"iterations": 1500})
    again = _row(planner, 3, params={"iterations": 1500})
    other = _row(planner, 4, params={"iterations": 1500})
    assert first["status"] == again["status"] == other["status"] == "ok"
    assert first["ompl_seed"] == again["ompl_seed"] == 4.0 and other["ompl_seed"] == 5.0
    assert first["path_length"] == again["path_length"]
    assert first["path_length"] != other["path_length"]
    assert first["length_ratio"] >= 1.0 - 1e-9


def test_ompl_params_are_set_and_checked():
    _need("ompl-rrtstar")
    ok = _row("ompl-rrtstar", 0, params={"range": 5.0, "goal_bias": 0.1, "budget_s": 0.3,
                                         "simplify": True})
    assert ok["status"] == "ok" and ok["budget"] == 0.3
    bad = _row("ompl-rrtstar", 0, params={"no_such_param": 1})
    assert bad["status"] == "error" and "no_such_param" in bad["error"]
    wrong = _row("ompl-rrtstar", 0, params={"range": "far"})
    assert wrong["status"] == "error" and "params.range" in wrong["error"]
    prm = _row("ompl-prmstar", 0, params={"iterations": 100})
    assert prm["status"] == "error" and "params.iterations" in prm["error"]


def test_an_online_run_follows_an_ompl_path():
    _need("ompl-rrtstar")
    row = execute_run(_config({"simulate": "gwac", "planner": "ompl-rrtstar", "seeds": [1],
                               "params": {"budget_s": 0.5}}, time_limit_s=30).expand()[0])
    assert row["status"] == "reached" and row["avoidable"] == 0
    assert row["length_ratio"] >= 1.0 - 1e-9 and row["plan_time"] > 0.0
