"""Occupancy-grid maps (MovingAI .map, ROS map_server YAML + PGM/PNG) as scenes: reading,
the polygons of the blocked cells, and exact paths checked against the cells themselves."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from unittest.mock import patch

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from gwac.cli import main
from gwac.errors import OptionError, ScenarioError
from gwac.geometry import tolerance
from gwac.geometry.polygons import surely_simple
from gwac.geometry.predicates import pack_polygons, segments_free
from gwac.maps import GridMap, load_grid_map, polygonize, read_pgm, scenario_from_grid
from gwac.maps.polygonize import GROW, TILE, outward_simplify
from gwac.planning import PlanStatus, plan
from gwac.planning.exact import exact_plan
from gwac.scenario import load_scenario

DATA = Path(__file__).parent / "data" / "maps"


def _grid(rows: list[str], resolution=1.0, origin=(0.0, 0.0)) -> GridMap:
    return GridMap(np.array([[ch == "@" for ch in r] for r in rows]), resolution, origin)


def _cells(grid: GridMap):
    """The blocked cells as shapely boxes in world coordinates (independent of polygonize)."""
    h = grid.blocked.shape[0]
    r, c = np.nonzero(grid.blocked)
    R = grid.resolution
    ox, oy = grid.origin
    return shapely.union_all(shapely.box(ox + c * R, oy + (h - 1 - r) * R,
                                         ox + (c + 1) * R, oy + (h - r) * R))


def _check_path(grid: GridMap, path, margin: float) -> None:
    """The path keeps ``margin`` from every blocked cell and stays in the map."""
    cells = _cells(grid)
    line = shapely.LineString(path) if len(path) > 1 else shapely.Point(path[0])
    if not cells.is_empty:  # (no blocked cell: nothing to keep clear of)
        assert line.distance(cells) >= margin - 1e-9 * max(1.0, grid.world[2] - grid.world[0])
    x0, y0, x1, y1 = grid.world
    P = np.asarray(path)
    eps = 1e-9 * (x1 - x0)
    assert np.all((P[:, 0] >= x0 - eps) & (P[:, 0] <= x1 + eps))
    assert np.all((P[:, 1] >= y0 - eps) & (P[:, 1] <= y1 + eps))


def _plan(grid, start, goal, margin=0.0):
    scn = scenario_from_grid(grid, margin=margin, start=start, goal=goal)
    return plan(scn, "exact")


# --------------------------------------------------------------------------------------
# reading


def test_movingai_reading_and_conventions():
    g = load_grid_map(DATA / "small.map", resolution=0.5)
    assert g.blocked.shape == (9, 12)
    assert g.blocked[0].all() and not g.blocked[1, 1]
    assert g.world == [0.0, 0.0, 6.0, 4.5]
    assert g.cell_center(0, 0) == (0.25, 4.25)  # row 0 is the top row
    arena = load_grid_map(DATA / "arena.map")
    assert arena.blocked.shape == (49, 49) and arena.world == [0.0, 0.0, 49.0, 49.0]


def test_ros_yaml_same_cells_as_the_movingai_file():
    m = load_grid_map(DATA / "small.map")
    r = load_grid_map(DATA / "small.yaml")
    assert np.array_equal(m.blocked, r.blocked)
    assert r.resolution == 0.25 and r.origin == (-2.0, -1.5)
    p2 = load_grid_map(DATA / "small_p2.yaml")  # one unknown cell (205), blocked by default
    assert p2.blocked[1, 1] and (p2.blocked ^ m.blocked).sum() == 1
    assert not load_grid_map(DATA / "small_p2.yaml", unknown="free").blocked[1, 1]


def _ros(tmp_path, pixels, name="m", fmt="pgm", **keys):
    arr = np.asarray(pixels, dtype=np.uint8)
    if fmt == "pgm":
        h, w = arr.shape
        (tmp_path / f"{name}.pgm").write_bytes(f"P5\n{w} {h}\n255\n".encode() + arr.tobytes())
    else:
        from PIL import Image

        Image.fromarray(arr).save(tmp_path / f"{name}.png")
    keys = {"image": f"{name}.{fmt}", "resolution": 0.1, "origin": [0, 0, 0], **keys}
    (tmp_path / f"{name}.yaml").write_text(json.dumps(keys))  # JSON is YAML
    return tmp_path / f"{name}.yaml"


@pytest.mark.parametrize("fmt", ["pgm", "png"])
def test_map_server_thresholds_negate_and_modes(tmp_path, fmt):
    # p = (255 - v) / 255: 0 -> 1 (blocked), 254 -> 0.004 (free), 205 -> 0.196 (unknown),
    # 100 -> 0.61 (unknown in trinary and scale)
    pix = [[0, 254, 205, 100, 255]]
    g = load_grid_map(_ros(tmp_path, pix, fmt=fmt))
    assert g.blocked.tolist() == [[True, False, True, True, False]]
    g = load_grid_map(_ros(tmp_path, pix, fmt=fmt), unknown="free")
    assert g.blocked.tolist() == [[True, False, False, False, False]]
    g = load_grid_map(_ros(tmp_path, pix, fmt=fmt, negate=1), unknown="free")  # p = v / 255
    assert g.blocked.tolist() == [[False, True, True, False, True]]
    g = load_grid_map(_ros(tmp_path, pix, fmt=fmt, mode="scale"), unknown="free")
    assert g.blocked.tolist() == [[True, False, False, False, False]]
    # raw: the value is the occupancy in percent; 255 (-1) is unknown
    g = load_grid_map(_ros(tmp_path, [[0, 100, 10, 255, 50]], fmt=fmt, mode="raw"))
    assert g.blocked.tolist() == [[False, True, False, True, True]]


def test_pgm_plain_and_binary_maxval():
    assert read_pgm(b"P2 2 1 15 # c\n0 15\n").tolist() == [[0, 255]]
    assert read_pgm(b"P5 2 1 65535\n" + bytes([0, 0, 255, 255])).tolist() == [[0, 255]]


def test_ros_negative_origin_and_the_cli_negative_start(tmp_path, capsys):
    yaml_path = _ros(tmp_path, np.full((10, 10), 254), origin=[-1.0, 4.0, 0.0])
    out = tmp_path / "scene.json"
    assert main(["import-map", str(yaml_path), "--out", str(out),
                 "--start", "-0.67,4.29", "--goal", "-0.05,4.95"]) == 0
    line = capsys.readouterr().out.strip().splitlines()
    assert len(line) == 1 and "10 x 10 cells" in line[0] and "vertices" in line[0]
    scn = load_scenario(out)
    assert scn.robot.start == [-0.67, 4.29] and scn.world == [-1.0, 4.0, 0.0, 5.0]
    assert scn.enlarge == "offset" and scn.planner.method == "exact"


# --------------------------------------------------------------------------------------
# polygons


def _pieces_ok(blocked):
    polys = polygonize(blocked, 1.0, (0.0, 0.0))
    assert surely_simple(polys).all()
    geoms = np.array([shapely.Polygon(p) for p in polys], dtype=object)
    grid = GridMap(np.asarray(blocked), 1.0, (0.0, 0.0))
    cells = _cells(grid)
    if not np.asarray(blocked).any():  # nothing blocked: no pieces at all
        assert polys == []
        return polys
    union = shapely.union_all(geoms)
    assert union.buffer(1e-9).covers(cells)  # every blocked cell is covered
    assert union.difference(cells).area <= 5 * GROW * cells.length  # slightly over only
    tree = shapely.STRtree(geoms)
    a, b = tree.query(geoms, predicate="intersects")
    pair = a < b
    inter = shapely.intersection(geoms[a[pair]], geoms[b[pair]])
    # pieces that meet overlap by a positive width: never just an edge or a point
    assert np.all(shapely.area(inter) >= (GROW ** 2) * 0.9)
    return polys


def test_a_ring_is_cut_into_overlapping_simple_pieces():
    ring = np.ones((5, 6), dtype=bool)
    ring[1:4, 1:5] = False
    polys = _pieces_ok(ring)
    assert len(polys) >= 2


def test_checkerboard_is_one_piece_joined_by_fillers():
    board = (np.add.outer(np.arange(6), np.arange(6)) % 2).astype(bool)
    polys = _pieces_ok(board)
    assert len(polys) >= 1
    g = GridMap(board, 1.0, (0.0, 0.0))
    # no path between two free cells: every free cell is walled in at its corners
    r = _plan(g, g.cell_center(0, 0), g.cell_center(1, 1))
    assert r.status is PlanStatus.NO_PATH


def test_a_segment_through_a_diagonal_pinch_is_blocked_with_margin_0():
    g = _grid(["....",
               ".@..",
               "..@.",
               "...."])
    polys = scenario_from_grid(g, start=(0.5, 0.5), goal=(3.5, 3.5)).enlarged_obstacles()
    packed = pack_polygons(polys)
    tol = tolerance(g.world)
    # through the shared corner (2, 2) of the two blocked cells, from free cell to free cell
    P, Q = np.array([[1.5, 1.5], [1.0, 1.0]]), np.array([[2.5, 2.5], [3.0, 3.0]])
    assert not segments_free(P, Q, packed, tol).any()
    assert segments_free([[1.5, 1.5]], [[1.5, 0.5]], packed, tol).all()  # a free one
    # so the path from one free side of the pinch to the other goes round
    r = _plan(g, (1.5, 1.5), (2.5, 2.5))
    assert r.ok and r.length > math.sqrt(2) + 0.5
    _check_path(g, r.path, 0.0)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(3, 10), st.integers(3, 10), st.integers(0, 2**32 - 1),
       st.floats(0.2, 0.55), st.sampled_from([0.0, 0.25, 0.45]))
def test_random_grids_pieces_and_paths(h, w, seed, density, margin):
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    free = np.argwhere(~blocked)
    if len(free) < 2:
        return
    _pieces_ok(blocked)
    grid = GridMap(blocked, 1.0, (0.0, 0.0))
    (r0, c0), (r1, c1) = free[rng.choice(len(free), 2, replace=False)]
    r = _plan(grid, grid.cell_center(r0, c0), grid.cell_center(r1, c1), margin)
    # with a margin below half a cell, a path exists exactly when the cells are 4-connected
    # through free cells (a diagonal pinch of free cells is closed)
    label, _ = ndimage.label(~blocked)
    assert r.ok == (label[r0, c0] == label[r1, c1])
    if r.ok:
        _check_path(grid, r.path, margin)
        # never longer than the 4-connected grid path (breadth-first search length)
        assert r.length <= _bfs(~blocked, (r0, c0), (r1, c1)) + 1e-9


def _maze(n: int, seed: int) -> np.ndarray:
    """A depth-first maze of one-cell corridors, ``2 n + 1`` cells square (walls blocked)."""
    rng = np.random.default_rng(seed)
    b = np.ones((2 * n + 1, 2 * n + 1), dtype=bool)
    seen = np.zeros((n, n), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    b[1, 1] = False
    while stack:
        r, c = stack[-1]
        nxt = [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
               if 0 <= r + dr < n and 0 <= c + dc < n and not seen[r + dr, c + dc]]
        if not nxt:
            stack.pop()
            continue
        r2, c2 = nxt[rng.integers(len(nxt))]
        seen[r2, c2] = True
        b[2 * r2 + 1, 2 * c2 + 1] = b[r + r2 + 1, c + c2 + 1] = False
        stack.append((r2, c2))
    return b


def test_a_maze_is_cut_into_small_tiles():
    maze = _maze(30, 3)  # 61 x 61 cells: the walls are one 8-connected component
    label, n = ndimage.label(maze, structure=np.ones((3, 3), dtype=bool))
    assert n == 1
    polys = _pieces_ok(maze)
    assert len(polys) >= (61 // TILE) ** 2
    size = np.array([np.ptp(p, axis=0) for p in polys])
    assert size.max() <= TILE + 2 * GROW + 1e-9  # no piece larger than a tile (grown)
    # the paths still keep the walls and find the corridors
    g = GridMap(maze, 1.0, (0.0, 0.0))
    r = _plan(g, g.cell_center(1, 1), g.cell_center(59, 59), 0.45)
    assert r.ok
    _check_path(g, r.path, 0.45)
    assert r.length <= _bfs(~maze, (1, 1), (59, 59)) + 1e-9


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(3, 14), st.integers(3, 14), st.integers(0, 2**32 - 1),
       st.floats(0.2, 0.7), st.sampled_from([2, 3, 5]), st.sampled_from([0.0, 0.25, 0.45]))
def test_random_grids_cut_into_small_tiles(h, w, seed, density, tile, margin):
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    if not blocked.any():
        return
    with patch.object(sys.modules["gwac.maps.polygonize"], "TILE", tile):
        polys = _pieces_ok(blocked)
        size = np.array([np.ptp(p, axis=0) for p in polys]).reshape(-1, 2)
        assert np.all(size <= tile + 2 * GROW + 1e-9)
        free = np.argwhere(~blocked)
        if len(free) < 2:
            return
        grid = GridMap(blocked, 1.0, (0.0, 0.0))
        (r0, c0), (r1, c1) = free[rng.choice(len(free), 2, replace=False)]
        r = _plan(grid, grid.cell_center(r0, c0), grid.cell_center(r1, c1), margin)
    label, _ = ndimage.label(~blocked)
    assert r.ok == (label[r0, c0] == label[r1, c1])  # no leak between the tiles
    if r.ok:
        _check_path(grid, r.path, margin)
        assert r.length <= _bfs(~blocked, (r0, c0), (r1, c1)) + 1e-9


def _bfs(free, a, b):
    from collections import deque

    dist = {tuple(a): 0}
    q = deque([tuple(a)])
    while q:
        u = q.popleft()
        if u == tuple(b):
            return dist[u]
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < free.shape[0] and 0 <= v[1] < free.shape[1] and free[v] \
                    and v not in dist:
                dist[v] = dist[u] + 1
                q.append(v)
    return math.inf


# --------------------------------------------------------------------------------------
# --simplify: outward only, within the tolerance, pieces simple and still overlapping


def _simplified_ok(blocked, tol, resolution=1.0, origin=(0.0, 0.0)):
    """Check the simplified pieces against the exact ones and the cells; returns both."""
    exact = polygonize(blocked, resolution, origin)
    simp = polygonize(blocked, resolution, origin, simplify=tol)
    assert len(simp) == len(exact)  # one simplified piece per exact piece, in order
    if not exact:
        return exact, simp
    assert surely_simple(simp).all()
    P = np.array([shapely.Polygon(p) for p in exact], dtype=object)
    Q = np.array([shapely.Polygon(p) for p in simp], dtype=object)
    cells = _cells(GridMap(np.asarray(blocked), resolution, origin))
    assert shapely.union_all(Q).buffer(1e-9 * resolution).covers(cells)
    # outward only: each simplified piece contains its exact piece (never cuts into a cell)
    assert shapely.covers(Q, P).all()
    # ... and reaches at most tol further (Hausdorff; + the extra growth of GROW cell)
    reach = shapely.buffer(P, tol + 2 * GROW * resolution + 1e-9 * resolution, quad_segs=32)
    assert shapely.covers(reach, Q).all()
    # pieces that overlapped still overlap by a positive width
    tree = shapely.STRtree(P)
    a, b = tree.query(P, predicate="intersects")
    pair = a < b
    inter = shapely.intersection(Q[a[pair]], Q[b[pair]])
    assert np.all(shapely.area(inter) >= (GROW * resolution) ** 2 * 0.9)
    return exact, simp


def test_outward_simplify_merges_a_staircase_but_never_cuts_in():
    # a diagonal wall of cells: a staircase on both sides
    b = np.eye(12, dtype=bool) | np.eye(12, k=1, dtype=bool)
    exact, simp = _simplified_ok(b, 0.75)
    assert sum(map(len, simp)) < sum(map(len, exact)) / 3
    exact, simp = _simplified_ok(b, 0.5)  # the inner corners are 0.71 from the outer line
    assert sum(map(len, simp)) >= sum(map(len, exact)) - 4 * len(exact)
    # a convex corner is never cut: a rectangle stays a rectangle
    square = [[0, 0], [3, 0], [3, 2], [0, 2]]
    assert outward_simplify(square, 10.0).tolist() == square
    # a notch one cell wide and three deep: a corner of its floor goes at 0.95 (the triangle
    # (3, 4) (3, 1) (2, 1) is filled), the whole notch only when tol reaches its depth
    notch = [[0, 0], [5, 0], [5, 4], [3, 4], [3, 1], [2, 1], [2, 4], [0, 4]]
    assert len(outward_simplify(notch, 0.9)) == len(notch)
    assert len(outward_simplify(notch, 2.9)) == len(notch) - 1
    assert outward_simplify(notch, 3.0).tolist() == [[0, 0], [5, 0], [5, 4], [0, 4]]


def test_cli_simplify_fewer_vertices_same_cells_covered(tmp_path, capsys):
    b = np.eye(20, dtype=bool) | np.eye(20, k=1, dtype=bool) | np.eye(20, k=-1, dtype=bool)
    b[0, 10:] = False
    path = tmp_path / "diag.map"
    path.write_text("type octile\nheight 20\nwidth 20\nmap\n"
                    + "\n".join("".join("@" if v else "." for v in row) for row in b) + "\n")
    counts = []
    for extra in ([], ["--simplify", "0.4"]):  # 0.8 cell at resolution 0.5
        out = tmp_path / f"s{len(extra)}.json"
        assert main(["import-map", str(path), "--out", str(out), "--resolution", "0.5",
                     "--start", "9.75,9.25", "--goal", "0.25,0.25", *extra]) == 0
        capsys.readouterr()
        scn = load_scenario(out)
        counts.append(sum(len(p) for p in scn.static_obstacles))
        union = shapely.union_all([shapely.Polygon(p) for p in scn.static_obstacles])
        assert union.covers(_cells(GridMap(b, 0.5, (0.0, 0.0))))
    assert counts[1] < counts[0] / 2


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(3, 12), st.integers(3, 12), st.integers(0, 2**32 - 1),
       st.floats(0.2, 0.6), st.sampled_from([0.3, 0.75, 1.5, 4.0]),
       st.sampled_from([0.0, 0.2, 0.45]), st.sampled_from([1.0, 0.5]))
def test_random_grids_simplified_outward_and_paths_keep_the_margin(h, w, seed, density, tol,
                                                                 margin, res):
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    origin = (-1.5, 2.0)
    _simplified_ok(blocked, tol * res, res, origin)
    free = np.argwhere(~blocked)
    if len(free) < 2:
        return
    grid = GridMap(blocked, res, origin)
    for _ in range(6):  # cell centres that the simplified obstacles leave free
        (r0, c0), (r1, c1) = free[rng.choice(len(free), 2, replace=False)]
        s, g = grid.cell_center(r0, c0), grid.cell_center(r1, c1)
        try:
            scn = scenario_from_grid(grid, margin=margin * res, start=s, goal=g,
                                     simplify=tol * res)
        except ScenarioError as exc:
            assert "inside enlarged obstacle" in str(exc)
            continue
        r = plan(scn, "exact")
        if r.ok:  # (the mitred enlargement is not monotone: no comparison with the exact one)
            _check_path(grid, r.path, margin * res)
        break


# --------------------------------------------------------------------------------------
# constructed maps: paths keep the margin from the cells


ROOM = ["..........",
        ".@@@@@@@@.",
        ".@......@.",
        ".@......@.",
        ".@......@.",
        ".@@@@.@@@.",  # the door
        ".........."]


@pytest.mark.parametrize("margin", [0.0, 0.3])
@pytest.mark.parametrize("where", ["inside-out", "inside-inside", "outside-outside"])
def test_room_with_a_door(margin, where):
    g = _grid(ROOM)
    inside, inside2 = g.cell_center(2, 2), g.cell_center(4, 7)
    outside, outside2 = g.cell_center(0, 0), g.cell_center(6, 9)
    start, goal = {"inside-out": (inside, outside), "inside-inside": (inside, inside2),
                   "outside-outside": (outside, outside2)}[where]
    r = _plan(g, start, goal, margin)
    assert r.ok
    _check_path(g, r.path, margin)
    if where == "inside-out":  # through the door, not through a wall
        assert r.length > 8


@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_a_ring_with_the_robot_inside_has_no_way_out(margin):
    g = _grid(["......",
               ".@@@@.",
               ".@..@.",
               ".@..@.",
               ".@@@@.",
               "......"])
    r = _plan(g, g.cell_center(2, 2), g.cell_center(0, 0), margin)
    assert r.status is PlanStatus.NO_PATH
    r = _plan(g, g.cell_center(2, 2), g.cell_center(3, 3), margin)
    assert r.ok and math.isclose(r.length, math.sqrt(2), rel_tol=1e-9)


@pytest.mark.parametrize("margin", [0.0, 0.45])
def test_a_winding_corridor(margin):
    g = _grid(["@@@@@@@@@",
               "@.......@",
               "@@@@@@@.@",
               "@.......@",
               "@.@@@@@@@",
               "@.......@",
               "@@@@@@@@@"])
    r = _plan(g, g.cell_center(1, 1), g.cell_center(5, 7), margin)
    assert r.ok
    _check_path(g, r.path, margin)
    assert r.length > 18


def test_a_door_narrower_than_the_robot_is_closed():
    g = _grid(ROOM)
    r = _plan(g, g.cell_center(2, 2), g.cell_center(0, 0), 0.49)
    assert r.status is PlanStatus.NO_PATH or r.length > 8  # door 1 cell: 2 x 0.49 fits
    with pytest.raises(ScenarioError, match="inside enlarged obstacle"):
        scenario_from_grid(g, margin=0.6, start=g.cell_center(2, 2),
                           goal=g.cell_center(0, 0))


# --------------------------------------------------------------------------------------
# the MovingAI sample and its optimal octile lengths


def _scen():
    lines = (DATA / "arena.map.scen").read_text().splitlines()[1:]
    return [ln.split("\t") for ln in lines if ln.strip()]


def test_arena_scen_no_longer_than_the_octile_optimum():
    R, margin = 0.5, 0.2  # margin < 0.5 cell
    grid = load_grid_map(DATA / "arena.map", resolution=R)
    scn = scenario_from_grid(grid, margin=margin)
    polys = scn.enlarged_obstacles()
    h = grid.blocked.shape[0]
    cells = _cells(grid)
    worst = 0.0
    for q in _scen():
        sx, sy, gx, gy = (int(v) for v in q[4:8])
        opt = float(q[8]) * R
        s = grid.cell_center(sy, sx)
        g = grid.cell_center(gy, gx)
        assert int(q[3]) == h
        length, nodes = exact_plan(polys, s, g, scn.world)
        assert math.isfinite(length)
        # the file's lengths have 6 significant digits: allow their rounding (5e-6 relative)
        assert length <= opt * (1 + 5e-6) * (1 + 1e-9)
        worst = max(worst, length / opt)
        pts = np.concatenate([np.concatenate(polys), [s, g]])[nodes]
        line = shapely.LineString(pts) if len(pts) > 1 else shapely.Point(pts[0])
        assert line.distance(cells) >= margin - 1e-9
    assert worst <= 1.0 + 5e-6


def test_arena_walled_in_goal_is_no_path():
    grid = load_grid_map(DATA / "arena.map")
    b = grid.blocked.copy()
    b[19:24, 19:24] = True
    b[20:23, 20:23] = False  # a closed room of 3 x 3 cells
    g = GridMap(b, 1.0, (0.0, 0.0))
    r = _plan(g, g.cell_center(21, 21), g.cell_center(3, 3))
    assert r.status is PlanStatus.NO_PATH


def test_same_map_as_movingai_and_ros_gives_the_same_paths_scaled_and_shifted():
    m = load_grid_map(DATA / "small.map")
    r = load_grid_map(DATA / "small.yaml")  # resolution 0.25, origin (-2, -1.5)
    pairs = [((1, 1), (7, 10)), ((7, 1), (1, 10)), ((4, 3), (2, 7))]
    for a, b in pairs:
        pm = _plan(m, m.cell_center(*a), m.cell_center(*b), 0.1)
        pr = _plan(r, r.cell_center(*a), r.cell_center(*b), 0.1 * 0.25)
        assert pm.ok and pr.ok
        assert math.isclose(pr.length, pm.length * 0.25, rel_tol=1e-9)
        assert np.allclose(pr.path, pm.path * 0.25 + [-2.0, -1.5], atol=1e-9)
        _check_path(r, pr.path, 0.1 * 0.25)


def test_default_start_and_goal_are_the_first_and_last_free_cells():
    g = load_grid_map(DATA / "small.map")
    scn = scenario_from_grid(g)
    assert scn.robot.start == [1.5, 7.5] and scn.robot.goal == [10.5, 1.5]
    assert (scn.robot.speed, scn.robot.max_speed, scn.robot.sensor_range) == (1.0, 2.0, 6.0)
    r = plan(scn, "exact")
    assert r.ok
    _check_path(g, r.path, 0.0)


def test_a_game_like_map_imports_and_plans(tmp_path, capsys):
    rng = np.random.default_rng(3)
    b = rng.random((120, 120)) < 0.12
    b[30, 5:100] = True
    b[31:90, 60] = True
    b[0, :] = b[-1, :] = b[:, 0] = b[:, -1] = True
    path = tmp_path / "game.map"
    path.write_text("type octile\nheight 120\nwidth 120\nmap\n"
                    + "\n".join("".join("@" if v else "." for v in row) for row in b) + "\n")
    out = tmp_path / "game.json"
    assert main(["import-map", str(path), "--out", str(out), "--margin", "0.1"]) == 0
    assert "polygons" in capsys.readouterr().out
    scn = load_scenario(out)
    assert surely_simple(scn.static_obstacles).all()
    grid = load_grid_map(path)
    r = plan(scn, "exact")
    label, _ = ndimage.label(~b)
    (r0, c0), (r1, c1) = np.argwhere(~b)[[0, -1]]
    assert r.ok == (label[r0, c0] == label[r1, c1])
    if r.ok:
        _check_path(grid, r.path, 0.1)


# --------------------------------------------------------------------------------------
# bad input: one line, exit 2, no traceback


def _write(tmp_path, name, content):
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


HEAD = "type octile\nheight 2\nwidth 3\nmap\n"
YAML_OK = "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
PGM_OK = b"P5\n3 2\n255\n" + bytes([254] * 6)

BAD = {
    "truncated map": ({"m.map": HEAD + "...\n"}, "m.map", [], ["truncated", "2 rows"]),
    "truncated header": ({"m.map": "type octile\nheight 2\n"}, "m.map", [], ["map"]),
    "wrong width": ({"m.map": HEAD + "...\n..\n"}, "m.map", [], ["line 6", "width 3"]),
    "unknown char": ({"m.map": HEAD + "...\n.x.\n"}, "m.map", [], ["line 6, column 2", "'x'"]),
    "no free cell": ({"m.map": HEAD + "@@@\nTTT\n"}, "m.map", [], ["no free cell"]),
    "map resolution 0": ({"m.map": HEAD + "...\n...\n"}, "m.map", ["--resolution", "0"],
                         ["resolution", "> 0"]),
    "map resolution negative": ({"m.map": HEAD + "...\n...\n"}, "m.map",
                                ["--resolution", "-1"], ["resolution", "> 0"]),
    "yaml without image": ({"m.yaml": "resolution: 0.1\norigin: [0, 0, 0]\n"}, "m.yaml", [],
                           ["image", "missing"]),
    "missing image": ({"m.yaml": YAML_OK}, "m.yaml", [], ["image", "no such file"]),
    "unreadable image": ({"m.yaml": YAML_OK.replace("pgm", "png"), "m.png": b"not a png"},
                         "m.yaml", [], ["image", "cannot read"]),
    "pgm bad header": ({"m.yaml": YAML_OK, "m.pgm": b"P5\n3 x\n255\n"}, "m.yaml", [],
                       ["bad PGM header", "height"]),
    "pgm bad magic": ({"m.yaml": YAML_OK, "m.pgm": b"P6\n3 2\n255\n"}, "m.yaml", [],
                      ["P2 or P5"]),
    "pgm too few bytes": ({"m.yaml": YAML_OK, "m.pgm": PGM_OK[:-2]}, "m.yaml", [],
                          ["too few bytes", "6 bytes"]),
    "pgm too few values": ({"m.yaml": YAML_OK, "m.pgm": b"P2 3 2 255 1 2 3 4"}, "m.yaml", [],
                           ["too few pixels"]),
    "yaml resolution 0": ({"m.yaml": YAML_OK.replace("0.1", "0"), "m.pgm": PGM_OK}, "m.yaml",
                          [], ["resolution", "> 0"]),
    "yaml resolution negative": ({"m.yaml": YAML_OK.replace("0.1", "-0.1"), "m.pgm": PGM_OK},
                                 "m.yaml", [], ["resolution", "> 0"]),
    "yaw": ({"m.yaml": YAML_OK.replace("0, 0]", "0, 1.5]"), "m.pgm": PGM_OK}, "m.yaml", [],
            ["origin", "yaw"]),
    "ros no free cell": ({"m.yaml": YAML_OK, "m.pgm": b"P5\n3 2\n255\n" + bytes(6)},
                         "m.yaml", [], ["no free cell"]),
    "resolution for ros": ({"m.yaml": YAML_OK, "m.pgm": PGM_OK}, "m.yaml",
                           ["--resolution", "2"], [".map files only"]),
    "bad mode": ({"m.yaml": YAML_OK + "mode: fancy\n", "m.pgm": PGM_OK}, "m.yaml", [],
                 ["mode"]),
    "unknown type": ({"m.txt": "x"}, "m.txt", [], ["unknown map type"]),
    "no such map": ({}, "none.map", [], ["no such file"]),
    "start inside": ({"m.map": HEAD + ".@.\n...\n"}, "m.map", ["--start", "1.5,1.5",
                                                              "--goal", "0.5,0.5"],
                     ["robot.start", "inside enlarged obstacle"]),
    "start alone": ({"m.map": HEAD + "...\n...\n"}, "m.map", ["--start", "0.5,0.5"],
                    ["--goal"]),
    "bad point": ({"m.map": HEAD + "...\n...\n"}, "m.map", ["--start", "1;2", "--goal", "1,1"],
                  ["X,Y"]),
    "simplify negative": ({"m.map": HEAD + "...\n...\n"}, "m.map", ["--simplify", "-0.1"],
                          ["--simplify", ">= 0"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_one_line_exit_2(tmp_path, capsys, case):
    files, target, extra, words = BAD[case]
    for name, content in files.items():
        _write(tmp_path, name, content)
    out = tmp_path / "scene.json"
    status = main(["import-map", str(tmp_path / target), "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and lines[0].startswith("gwac")
    if case not in ("bad point", "start alone", "simplify negative"):
        assert target in lines[0]
    for w in words:
        assert w in lines[0], lines[0]
    assert not out.exists()


def test_python_errors_are_scenario_and_option_errors(tmp_path):
    _write(tmp_path, "m.map", HEAD + "...\n")
    with pytest.raises(ScenarioError) as exc:
        load_grid_map(tmp_path / "m.map")
    assert exc.value.source == str(tmp_path / "m.map")
    with pytest.raises(OptionError):
        load_grid_map(DATA / "small.map", unknown="maybe")
