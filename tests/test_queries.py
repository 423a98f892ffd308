"""Many queries on one prepared scene (``gwac.planning.queries``), the query files, the
``gwac plan --queries`` / ``--start`` / ``--goal`` command line and the size limit of the
dense matrices A and B.

The prepared planner must give, for every start/goal pair, exactly what
``gwac.plan(scene_with_that_start_and_goal, "exact")`` gives (same length, same vertices),
with ``invalid_start`` / ``invalid_goal`` where that says ``no_path`` because an end is
not a usable node.
"""

from __future__ import annotations

import csv
import heapq
import json
import math

import numpy as np
import pytest

import gwac
from gwac.cli import main
from gwac.errors import OptionError, ScenarioError
from gwac.maps import generate_scene, random_static_scene
from gwac.planning import (
    MAX_MATRIX_VERTICES,
    PlanStatus,
    Query,
    QueryPlanner,
    build_visibility,
    build_visibility_from,
    plan,
    query_rows,
    read_queries,
)
from gwac.scenario import save_scenario, scenario_from_dict

# ---------------------------------------------------------------------------------------
# the same answers as gwac.plan


def _with_ends(scn, start, goal):
    return scn.with_robot(start, goal)


def _points(rng, problem, k):
    """Free points, obstacle vertices, points on edges, inside obstacles, outside the world."""
    x0, y0, x1, y1 = problem.world
    polys = problem.polygons
    out = []
    for _ in range(k):
        u = rng.random()
        if u < 0.15:
            p = polys[int(rng.integers(len(polys)))]
            out.append(p[int(rng.integers(len(p)))].copy())
        elif u < 0.25:
            p = polys[int(rng.integers(len(polys)))]
            i = int(rng.integers(len(p)))
            t = rng.random()
            out.append((1 - t) * p[i] + t * p[(i + 1) % len(p)])
        elif u < 0.32:
            out.append(np.mean(polys[int(rng.integers(len(polys)))], axis=0))  # inside
        elif u < 0.35:
            out.append(np.array([x1 + 1.0, rng.uniform(y0, y1)]))  # outside the world
        else:
            out.append(rng.uniform([x0, y0], [x1, y1]))
    return out


def _scenes():
    for n, seed, shapes, enlarge in ((8, 0, "mixed", "bbox"), (40, 1, "convex", "offset"),
                                     (120, 2, "rect", "bbox"), (300, 3, "mixed", "offset"),
                                     (600, 4, "convex", "bbox")):
        yield f"random-{n}", random_static_scene(n, seed=seed, shapes=shapes, enlarge=enlarge)
    for like, seed in (("env1", 1), ("env2", 4)):
        yield f"{like}-{seed}", generate_scene(like, seed=seed)


@pytest.mark.parametrize("name,scn", list(_scenes()), ids=lambda v: v if isinstance(v, str)
                         else "")
def test_same_answer_as_plan(name, scn):
    qp = QueryPlanner(scn)
    rng = np.random.default_rng(len(name))
    pts = _points(rng, qp.problem, 80)
    seen = set()
    for start, goal in zip(pts[::2], pts[1::2], strict=True):
        r = qp.plan(start, goal)
        ref = plan(_with_ends(scn, start, goal), "exact")
        seen.add(r.status)
        if r.status in (PlanStatus.INVALID_START, PlanStatus.INVALID_GOAL):
            assert ref.status is PlanStatus.NO_PATH
            s_ok, g_ok = qp.endpoints_usable(start, goal)
            assert (s_ok, g_ok) != (True, True)
            assert (r.status is PlanStatus.INVALID_START) == (not s_ok)
            continue
        assert r.status is ref.status
        if r.ok:
            assert r.length == pytest.approx(ref.length, rel=1e-9, abs=1e-12)
            assert r.vertices == ref.vertices
            np.testing.assert_array_equal(r.path, ref.path)
        assert r.compute_time_s >= 0
        assert r.problem.start.tolist() == [float(start[0]), float(start[1])]
    assert PlanStatus.OK in seen


@pytest.mark.parametrize("n,seed,settle", [(40, 1, 0), (120, 2, 0), (120, 2, 5)])
def test_graph_mode_same_lengths(n, seed, settle, monkeypatch):
    """With the prepared segment graph (LAZY_SETTLE 0: A* on the graph answers every query;
    5: the lazy A* first, the graph when it has not finished): the exact planner's lengths,
    and free paths."""
    import gwac.planning.queries as queries
    from gwac.geometry import segments_free

    monkeypatch.setattr(queries, "LAZY_SETTLE", settle)
    scn = random_static_scene(n, seed=seed, shapes="mixed", enlarge="offset")
    qp, lazy = QueryPlanner(scn, graph=True), QueryPlanner(scn)
    assert qp.n_graph_edges > 0 and lazy.n_graph_edges is None
    rng = np.random.default_rng(seed)
    pts = _points(rng, qp.problem, 40)
    for a, b in zip(pts[::2], pts[1::2], strict=True):
        r, ref = qp.plan(a, b), lazy.plan(a, b)
        assert r.status is ref.status
        if r.ok:
            assert r.length == pytest.approx(ref.length, rel=1e-9, abs=1e-12)
            assert segments_free(r.path[:-1], r.path[1:], qp.problem.packed,
                                 qp.problem.tol).all()


def test_graph_auto(monkeypatch):
    """graph="auto" prepares the graph for GRAPH_MIN_QUERIES queries or more (or an unknown
    number) on at most GRAPH_MAX_KEPT usable convex vertices; its answers keep the lengths of
    the lazy A*; True above the limit and a bad value are OptionErrors."""
    import gwac.planning.queries as queries
    from gwac.planning.queries import GRAPH_MIN_QUERIES, graph_pays

    scn = random_static_scene(60, seed=7, shapes="mixed", enlarge="offset")
    lazy = QueryPlanner(scn, graph="auto", n_queries=GRAPH_MIN_QUERIES - 1)
    auto = QueryPlanner(scn, graph="auto", n_queries=GRAPH_MIN_QUERIES)
    assert not lazy.uses_graph and lazy.n_graph_edges is None and lazy.graph_time_s == 0
    assert auto.uses_graph and auto.n_graph_edges > 0
    assert 0 < auto.graph_time_s <= auto.prepare_time_s
    assert QueryPlanner(scn, graph="auto").uses_graph  # unknown count: as many
    assert graph_pays(auto.n_kept, GRAPH_MIN_QUERIES)
    assert not graph_pays(auto.n_kept, GRAPH_MIN_QUERIES - 1)
    rng = np.random.default_rng(7)
    pts = _points(rng, auto.problem, 60)
    statuses = set()
    for a, b in zip(pts[::2], pts[1::2], strict=True):
        r, ref = auto.plan(a, b), lazy.plan(a, b)
        assert r.status is ref.status
        statuses.add(r.status)
        if r.ok:
            assert r.length == pytest.approx(ref.length, rel=1e-9, abs=1e-12)
    assert PlanStatus.OK in statuses
    monkeypatch.setattr(queries, "GRAPH_MAX_KEPT", auto.n_kept - 1)
    assert not QueryPlanner(scn, graph="auto", n_queries=10**6).uses_graph
    assert QueryPlanner(scn, graph=True).uses_graph  # True: up to GRAPH_HARD_MAX
    monkeypatch.setattr(queries, "GRAPH_HARD_MAX", auto.n_kept - 1)
    with pytest.raises(OptionError, match="more than"):
        QueryPlanner(scn, graph=True)
    with pytest.raises(OptionError, match="graph: expected True, False or 'auto'"):
        QueryPlanner(scn, graph="on")


def test_auto_builds_the_graph_once_the_lazy_queries_have_cost_as_much(monkeypatch):
    """Above GRAPH_MAX_KEPT, graph="auto" starts lazy and builds the graph during plan_many
    when the lazy queries' time reaches the graph's estimated preparation time (ski rental);
    the answers are the lazy A*'s either way."""
    import gwac.planning.queries as queries

    scn = random_static_scene(60, seed=7, shapes="mixed", enlarge="offset")
    lazy = QueryPlanner(scn)
    rng = np.random.default_rng(3)
    pts = _points(rng, lazy.problem, 24)
    qs = list(zip(pts[::2], pts[1::2], strict=True))
    ref = lazy.plan_many(qs)
    monkeypatch.setattr(queries, "GRAPH_MAX_KEPT", lazy.n_kept - 1)
    est = QueryPlanner(scn, graph="auto").graph_estimate_s()
    assert 0 < est < math.inf
    for budget, after in ((0.0, 1), (math.inf, None)):
        qp = QueryPlanner(scn, graph="auto", n_queries=len(qs))
        assert not qp.uses_graph and qp.graph_after is None
        monkeypatch.setattr(qp, "graph_estimate_s", lambda b=budget: b)
        got = qp.plan_many(qs)
        assert qp.graph_after == after and qp.uses_graph is (after is not None)
        for r, e in zip(got, ref, strict=True):
            assert r.status is e.status
            if e.ok:
                assert r.length == pytest.approx(e.length, rel=1e-9, abs=1e-12)
    # never above GRAPH_HARD_MAX, nor for a planner that was told not to
    monkeypatch.setattr(queries, "GRAPH_HARD_MAX", lazy.n_kept - 1)
    qp = QueryPlanner(scn, graph="auto")
    monkeypatch.setattr(qp, "graph_estimate_s", lambda: 0.0)
    qp.plan_many(qs)
    assert not qp.uses_graph
    off = QueryPlanner(scn, graph=False)
    off.plan_many(qs)
    assert not off.uses_graph


def test_graph_no_path_walled_in():
    """On the graph, a goal walled in is no_path (in a pocket, reachable from inside)."""
    bars = [[[40, 40], [60, 40], [60, 44], [40, 44]], [[40, 56], [60, 56], [60, 60], [40, 60]],
            [[40, 40], [44, 40], [44, 60], [40, 60]], [[56, 40], [60, 40], [60, 60], [56, 60]],
            [[70, 10], [80, 10], [80, 80], [70, 80]]]
    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 100, 100], "margin": 0.5, "enlarge": "offset",
        "robot": {"start": [5, 5], "goal": [95, 95], "speed": 1, "max_speed": 2,
                  "sensor_range": 5},
        "static_obstacles": bars})
    qp, lazy = QueryPlanner(scn, graph=True), QueryPlanner(scn)
    assert qp.plan((5, 5), (50, 50)).status is PlanStatus.NO_PATH
    assert qp.plan((50, 50), (5, 5)).status is PlanStatus.NO_PATH
    r = qp.plan((50, 50), (48, 52))
    assert r.ok and r.length == pytest.approx(math.hypot(2, 2), rel=1e-12)
    r, ref = qp.plan((5, 5), (95, 50)), lazy.plan((5, 5), (95, 50))
    assert r.ok and len(r.path) > 2 and r.length == pytest.approx(ref.length, rel=1e-12)
    assert qp.plan((5, 5), (5, 5)).length == 0


def test_same_answer_as_exact_plan_concave_overlapping():
    """Concave and overlapping obstacles, ends on vertices, edges and the world's border
    (the scenes of tests/test_exact_fast.py), as bare polygons in a Problem."""
    from test_exact_fast import random_scene

    from gwac.geometry import tolerance
    from gwac.planning.exact import exact_plan
    from gwac.scenario import Problem

    for seed in range(60):
        polys, start, goal, world = random_scene(seed)
        if not polys:
            continue
        scn = scenario_from_dict({
            "version": 1, "world": list(world), "margin": 0.0,
            "robot": {"start": [1, 1], "goal": [2, 2], "speed": 1, "max_speed": 2,
                      "sensor_range": 5}})
        qp = QueryPlanner(Problem(scn, tuple(polys), tolerance(world)))
        rng = np.random.default_rng(seed)
        ends = [(start, goal), *zip(_points(rng, qp.problem, 6)[::2],
                                    _points(rng, qp.problem, 6)[1::2], strict=True)]
        for a, b in ends:
            length, nodes = exact_plan(polys, a, b, world)
            r = qp.plan(a, b)
            if r.status in (PlanStatus.INVALID_START, PlanStatus.INVALID_GOAL):
                assert not nodes
                continue
            assert r.length == length or (math.isinf(length) and math.isinf(r.length))
            assert r.nodes == nodes


def test_invalid_and_unreachable_ends():
    # a goal walled in by four overlapping bars; the start outside, in, and beyond the world
    bars = [[[40, 40], [60, 40], [60, 44], [40, 44]], [[40, 56], [60, 56], [60, 60], [40, 60]],
            [[40, 40], [44, 40], [44, 60], [40, 60]], [[56, 40], [60, 40], [60, 60], [56, 60]]]
    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 100, 100], "margin": 0.5, "enlarge": "offset",
        "robot": {"start": [5, 5], "goal": [95, 95], "speed": 1, "max_speed": 2,
                  "sensor_range": 5},
        "static_obstacles": bars})
    qp = QueryPlanner(scn)
    assert qp.plan((5, 5), (50, 50)).status is PlanStatus.NO_PATH
    assert qp.plan((50, 50), (48, 52)).ok  # inside the pocket
    assert qp.plan((42, 50), (5, 5)).status is PlanStatus.INVALID_START  # in a bar
    assert qp.plan((5, 5), (101, 5)).status is PlanStatus.INVALID_GOAL  # outside the world
    r = qp.plan((-1, 5), (42, 50))  # both bad: the start is reported
    assert r.status is PlanStatus.INVALID_START and r.length == math.inf and len(r.path) == 0
    r = qp.plan((5, 5), (5, 5))
    assert r.ok and r.length == 0
    r = qp.plan((0, 0), (100, 100))  # on the world's corners: in the closed world
    assert r.ok and r.length == pytest.approx(plan(_with_ends(scn, (0, 0), (100, 100)),
                                                   "exact").length, rel=1e-12)
    done = []
    qp.plan_many([Query((5, 5), (95, 95)), ((5, 5), (95, 5))], progress=done.append)
    assert done == [1, 2]


# ---------------------------------------------------------------------------------------
# query files


def test_read_csv(tmp_path):
    f = tmp_path / "q.csv"
    f.write_text("gx, gy, sx, sy, note\n3,4,1,2,a\n\n-1.5,0,2e1,5,b\n")
    qs = read_queries(f, (0, 0, 10, 10))
    assert [(q.start, q.goal, q.line) for q in qs] == [((1.0, 2.0), (3.0, 4.0), 2),
                                                        ((20.0, 5.0), (-1.5, 0.0), 4)]
    assert qs[0].optimal is None


@pytest.mark.parametrize("text,needle", [
    ("", "empty query file"),
    ("sx,sy,gx\n1,2,3\n", "line 1: header must name the columns sx,sy,gx,gy (missing gy"),
    ("sx,sy,gx,gy\n1,2,3\n", "line 2: expected 4 values"),
    ("sx,sy,gx,gy\n1,2,3,4\n1,2,nan,4\n", "line 3: gx: expected a finite number"),
    ("sx,sy,gx,gy\n", "no queries"),
])
def test_bad_csv(tmp_path, text, needle):
    f = tmp_path / "q.csv"
    f.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        read_queries(f, (0, 0, 10, 10))
    assert str(exc.value).startswith(f"{f}: ")
    assert needle in str(exc.value)


def test_read_scen(tmp_path):
    f = tmp_path / "m.map.scen"
    f.write_text("version 1\n0\tm.map\t4\t2\t1\t0\t3\t1\t3.5\n")
    (q,) = read_queries(f, (0, 0, 20, 10))  # 4 x 2 cells of 5 m
    assert q.start == (7.5, 7.5) and q.goal == (17.5, 2.5) and q.optimal == 17.5
    (q,) = read_queries(f, (-10, 100, -6, 102))  # shifted, 1 m cells
    assert q.start == (-8.5, 101.5) and q.goal == (-6.5, 100.5) and q.optimal == 3.5


@pytest.mark.parametrize("line,needle", [
    ("0\tm.map\t4\t2\t1\t0\t3\t1", "line 2: expected 9 fields"),
    ("0\tm.map\t4\t2\t1\t0\t4\t1\t3", "line 2: goal cell (4, 1) is outside the 4 x 2 map"),
    ("0\tm.map\t4\t2\t1\t0\tx\t1\t3", "line 2: map width, height and the four cell"),
    ("0\tm.map\t4\t4\t1\t0\t3\t1\t3", "line 2: a 4 x 4 map does not fit the scene's world"),
    ("0\tm.map\t4\t2\t1\t0\t3\t1\tinf", "line 2: optimal length: expected a finite number"),
])
def test_bad_scen(tmp_path, line, needle):
    f = tmp_path / "m.scen"
    f.write_text(f"version 1\n{line}\n")
    with pytest.raises(ScenarioError, match=None) as exc:
        read_queries(f, (0, 0, 20, 10))
    assert needle in str(exc.value) and str(exc.value).startswith(str(f))


def test_query_rows():
    qp = QueryPlanner(gwac.load_scenario("fig5"))
    qs = [Query((5.0, 5.0), (140.0, 140.0), 200.0), Query((-5.0, 5.0), (1.0, 1.0), 3.0)]
    rows = query_rows(qs, qp.plan_many(qs))
    assert rows[0]["status"] == "ok" and rows[0]["ratio"] == pytest.approx(
        rows[0]["length"] / 200.0)
    assert rows[1] == {"start": [-5.0, 5.0], "goal": [1.0, 1.0], "status": "invalid_start",
                       "length": None, "path": [], "compute_time_s": rows[1]["compute_time_s"],
                       "optimal_octile": 3.0, "ratio": None}


# ---------------------------------------------------------------------------------------
# a grid map with its .scen: no path longer than the octile optimum (margin < 0.5 cell)


def _octile(blocked, a, b):
    """MovingAI octile distance (no corner cutting) between cells (col, row)."""
    h, w = blocked.shape
    dist = {a: 0.0}
    heap = [(0.0, a)]
    while heap:
        d, (c, r) = heapq.heappop(heap)
        if (c, r) == b:
            return d
        if d > dist[(c, r)]:
            continue
        for dc in (-1, 0, 1):
            for dr in (-1, 0, 1):
                nc, nr = c + dc, r + dr
                if (dc or dr) and 0 <= nc < w and 0 <= nr < h and not blocked[nr, nc]:
                    if dc and dr and (blocked[r, nc] or blocked[nr, c]):
                        continue
                    nd = d + (math.sqrt(2) if dc and dr else 1.0)
                    if nd < dist.get((nc, nr), math.inf):
                        dist[(nc, nr)] = nd
                        heapq.heappush(heap, (nd, (nc, nr)))
    return math.inf


def test_scen_on_an_imported_map(tmp_path):
    maps = pytest.importorskip("gwac.maps.gridmap")
    rng = np.random.default_rng(5)
    blocked = rng.random((14, 18)) < 0.25
    blocked[0, 0] = blocked[-1, -1] = False
    text = "".join("".join("@" if b else "." for b in row) + "\n" for row in blocked)
    (tmp_path / "m.map").write_text(f"type octile\nheight 14\nwidth 18\nmap\n{text}")
    res = 0.5
    scn = maps.scenario_from_grid(maps.load_grid_map(tmp_path / "m.map", resolution=res),
                                  margin=0.2)
    free = np.argwhere(~blocked)
    lines = ["version 1"]
    for _ in range(12):
        (ra, ca), (rb, cb) = free[rng.integers(len(free), size=2)]
        opt = _octile(blocked, (int(ca), int(ra)), (int(cb), int(rb)))
        if math.isfinite(opt):
            lines.append(f"0\tm.map\t18\t14\t{ca}\t{ra}\t{cb}\t{rb}\t{opt:.8f}")
    (tmp_path / "m.map.scen").write_text("\n".join(lines) + "\n")
    scene = tmp_path / "m.json"
    save_scenario(scn, scene)
    out = tmp_path / "r.json"
    assert main(["plan", str(scene), "--queries", str(tmp_path / "m.map.scen"),
                 "--out", str(out), "--quiet"]) == 0
    rows = json.loads(out.read_text())
    assert len(rows) == len(lines) - 1
    for row in rows:
        assert row["status"] == "ok"
        assert row["ratio"] <= 1 + 1e-7 or row["optimal_octile"] == 0
        assert row["path"][0] == row["start"] and row["path"][-1] == row["goal"]


# ---------------------------------------------------------------------------------------
# the command line


@pytest.fixture
def scene(tmp_path):
    scn = scenario_from_dict({
        "version": 1, "world": [-10, -10, 10, 10], "margin": 0.5,
        "robot": {"start": [-9, -9], "goal": [9, 9], "speed": 1, "max_speed": 2,
                  "sensor_range": 5},
        "static_obstacles": [[[-3, -3], [3, -3], [3, 3], [-3, 3]]],
        "planner": {"method": "exact"}})
    path = tmp_path / "scene.json"
    save_scenario(scn, path)
    return path


def test_cli_queries_json_and_csv(scene, tmp_path, capsys):
    q = tmp_path / "q.csv"
    q.write_text("sx,sy,gx,gy\n-9,-9,9,9\n-9,9,9,-9\n")
    out = tmp_path / "r.json"
    assert main(["plan", str(scene), "--queries", str(q), "--out", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert set(rows[0]) == {"start", "goal", "status", "length", "path", "compute_time_s"}
    assert rows[0]["length"] == pytest.approx(gwac.plan(gwac.load_scenario(str(scene)),
                                                        "exact").length, rel=1e-12)
    assert "2 queries" in capsys.readouterr().out
    q.write_text("sx,sy,gx,gy\n-9,-9,9,9\n0,0,9,9\n-9,-9,20,0\n")
    out = tmp_path / "r.csv"
    assert main(["plan", str(scene), "--queries", str(q), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "2 of 3 queries found no path" in err
    with open(out, newline="") as fh:
        table = list(csv.DictReader(fh))
    assert list(table[0]) == ["sx", "sy", "gx", "gy", "status", "length", "compute_time_s"]
    assert [r["status"] for r in table] == ["ok", "invalid_start", "invalid_goal"]
    assert table[1]["length"] == "" and float(table[0]["length"]) == pytest.approx(
        rows[0]["length"])


@pytest.mark.parametrize("extra,needle", [
    (["--out", "X/r.json"], "folder"),
    ([], "--queries needs --out"),
    (["--out", "r.json", "--method", "ga"], "exact planner only"),
    (["--out", "r.json", "--start", "1,1"], "--start: not with --queries"),
    (["--out", "r.txt"], "--out must end in .json or .csv"),
])
def test_cli_queries_bad_options(scene, tmp_path, capsys, monkeypatch, extra, needle):
    monkeypatch.chdir(tmp_path)
    q = tmp_path / "q.csv"
    q.write_text("sx,sy,gx,gy\n-9,-9,9,9\n")
    assert main(["plan", str(scene), "--queries", str(q), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_cli_queries_graph(scene, tmp_path, capsys, monkeypatch):
    """--graph on/off/auto: the same lengths; the summary line says whether the graph was
    used; --graph on above the limit is one line, exit 2."""
    import gwac.planning.queries as queries

    q = tmp_path / "q.csv"
    rng = np.random.default_rng(3)
    pts = rng.uniform(-9.5, 9.5, size=(25, 4))
    pts = pts[~((np.abs(pts[:, :2]) < 4).all(axis=1) | (np.abs(pts[:, 2:]) < 4).all(axis=1))]
    q.write_text("sx,sy,gx,gy\n" + "".join(",".join(map(str, p)) + "\n" for p in pts))
    lengths = {}
    # auto: fewer queries than GRAPH_MIN_QUERIES, so not up front; the graph of this small
    # scene costs next to nothing, so it is built after the first lazy query
    assert len(pts) < queries.GRAPH_MIN_QUERIES
    for mode, used in (("off", False), ("on", True), ("auto", True)):
        out = tmp_path / f"r-{mode}.json"
        assert main(["plan", str(scene), "--queries", str(q), "--out", str(out),
                     "--graph", mode]) == 0
        line = capsys.readouterr().out
        assert ("with the segment graph" in line) is used
        assert ("without the segment graph" in line) is not used
        assert ("built after 1 lazy query)" in line) is (mode == "auto")
        lengths[mode] = [r["length"] for r in json.loads(out.read_text())]
    assert lengths["on"] == pytest.approx(lengths["off"], rel=1e-9)
    assert lengths["auto"] == pytest.approx(lengths["off"], rel=1e-9)
    monkeypatch.setattr(queries, "GRAPH_MAX_KEPT", 1)
    monkeypatch.setattr(queries, "GRAPH_HARD_MAX", 1)
    assert main(["plan", str(scene), "--queries", str(q), "--out",
                 str(tmp_path / "r.json"), "--graph", "on"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--graph on:" in err and "more than 1" in err
    assert main(["plan", str(scene), "--queries", str(q), "--out",
                 str(tmp_path / "r.json")]) == 0  # auto: no graph above the limit
    assert "without the segment graph" in capsys.readouterr().out


def test_cli_bad_query_file(scene, tmp_path, capsys):
    q = tmp_path / "q.csv"
    q.write_text("sx,sy,gx,gy\n-9,-9,9,9\n1,2,three,4\n")
    assert main(["plan", str(scene), "--queries", str(q), "--out",
                 str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err
    assert err == f"gwac: error: {q}: line 3: gx: expected a number, got 'three'\n"
    assert main(["plan", str(scene), "--queries", str(tmp_path / "none.csv"), "--out",
                 str(tmp_path / "r.json")]) == 2
    assert capsys.readouterr().err == f"gwac: error: {tmp_path / 'none.csv'}: no such file\n"


def test_cli_start_goal_override(scene, tmp_path, capsys):
    out = tmp_path / "p.json"
    # a negative value after a space is the option's value, not an option
    assert main(["plan", str(scene), "--start", "-0.67,4.29", "--goal", "-9.5,-2e0",
                 "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert data["path"][0] == [-0.67, 4.29] and data["path"][-1] == [-9.5, -2.0]
    ref = gwac.plan(_with_ends(gwac.load_scenario(str(scene)), (-0.67, 4.29), (-9.5, -2.0)),
                    "exact")
    assert data["length"] == pytest.approx(ref.length, rel=1e-12)
    assert main(["plan", str(scene), "--start=-9,0", "--goal", "0,0", "--quiet"]) == 3
    assert capsys.readouterr().err.endswith(
        "no path: the goal (0, 0) is inside enlarged static obstacle 0\n")
    assert main(["plan", str(scene), "--start", "-11,0", "--quiet"]) == 3
    assert "the start (-11, 0) is outside the world" in capsys.readouterr().err
    assert main(["plan", str(scene), "--start", "1,x"]) == 2
    assert "expected X,Y" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------
# the dense matrices are refused above MAX_MATRIX_VERTICES


def _squares(n):
    side = math.ceil(math.sqrt(n))
    return [[[3 * (k % side), 3 * (k // side)], [3 * (k % side) + 1, 3 * (k // side)],
             [3 * (k % side) + 1, 3 * (k // side) + 1], [3 * (k % side), 3 * (k // side) + 1]]
            for k in range(n)]


def test_matrix_size_limit(tmp_path, capsys):
    n = MAX_MATRIX_VERTICES // 4 + 1  # squares: 4 vertices each
    polys = [np.asarray(p, float) for p in _squares(n)]
    with pytest.raises(OptionError, match=r"^5004 vertices: too many for the paper's dense"):
        build_visibility_from(polys, (-1, -1), (-1, -2), (-5, -5, 200, 200))
    scn = scenario_from_dict({
        "version": 1, "world": [-5, -5, 120, 120], "margin": 0.0,
        "robot": {"start": [-2, -2], "goal": [119, 119], "speed": 1, "max_speed": 2,
                  "sensor_range": 5},
        "static_obstacles": _squares(n)})
    with pytest.raises(OptionError):
        build_visibility(scn)
    with pytest.raises(OptionError):
        plan(scn, "ga")
    assert plan(scn, "exact").ok  # the exact planner builds no matrix
    path = tmp_path / "big.json"
    save_scenario(scn, path)
    for argv in (["graph", str(path)], ["plan", str(path), "--method", "ga"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "too many for the paper's dense matrices" in err
