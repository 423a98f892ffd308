"""Benchmark: grid maps in MovingAI format, imported, loaded and queried many times.

Generates MovingAI ``.map`` files (seeded, so the same maps every run): game-like maps
(rectangular rooms with doors, and random blobs) from 49 x 49 to 400 x 400 cells, and
256 x 256 mazes (corridors of 1 and of 4 cells, a seeded depth-first maze). Each map, in a
fresh process (so that its peak memory is its own):

* **import**: :func:`gwac.maps.load_grid_map`, :func:`gwac.maps.scenario_from_grid` (margin
  0.25 cell) and writing the JSON scene (:func:`gwac.save_scenario`);
* **load**: :func:`gwac.load_scenario` of that JSON;
* **prepare**: :class:`gwac.planning.QueryPlanner` (packing, grid, usable convex vertices,
  and the graph of free tangent segments between them when ``graph="auto"`` chooses it for
  that many queries, as ``gwac plan --queries`` does; ``--graph on|off`` forces it), the
  compiled kernels already loaded (a fresh process spends 0.3-0.6 s more loading them);
* **queries**: 50 random pairs of free cell centres, the median, 95th percentile and
  largest query time, and how many found a path; ``total`` is the preparation plus all
  the queries (what the whole ``gwac plan --queries`` spends after loading);
* the peak resident memory of the process (``resource.getrusage``), the vertices N and
  the usable convex ones.

With ``--sample DIR`` (a folder with a MovingAI map and its ``.scen``, e.g.
``../shared/data/maps``) the sample's ``.scen`` queries are run too, with the ratio of our
length to the file's octile optimum (<= 1 with margin < 0.5 cell).

When the importer is not there (``gwac.maps.load_grid_map``), the QueryPlanner is measured on
:func:`gwac.maps.random_static_scene` scenes of 200 to 2000 obstacles instead.

With ``--graph both`` each map is prepared and queried twice, without and with the graph, on
the same queries, and a second table puts them side by side (graph preparation, median and
p95 query, total) with the largest relative difference of the lengths (rounding only) and
what ``auto`` would choose.

With ``--simplify TOL`` every map is measured a second time imported with
``simplify = TOL`` cells (outward simplification), for the vertex counts and query times.

Targets (issue 10): import <= 3 s, load <= 1 s, median query <= 0.2 s, memory < 2 GB.

Usage::

    .venv/bin/python benchmarks/maps.py                  # all maps (a few minutes)
    .venv/bin/python benchmarks/maps.py --quick          # 49 x 49, 100 x 100, one maze
    .venv/bin/python benchmarks/maps.py --sample ../shared/data/maps --out /tmp/maps
    .venv/bin/python benchmarks/maps.py --quick --simplify 0.75   # exact and simplified
    .venv/bin/python benchmarks/maps.py --kinds game,maze4 --graph both  # lazy vs graph
    .venv/bin/python benchmarks/maps.py --yaml-load 100000        # YAML loaders only
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: (kind, width, height, seed): the generated maps
MAPS = (("game", 49, 49, 0), ("game", 100, 100, 1), ("game", 193, 289, 2),
        ("game", 256, 256, 3), ("game", 400, 400, 4), ("maze1", 256, 256, 5),
        ("maze4", 256, 256, 6))
QUICK = (("game", 49, 49, 0), ("game", 100, 100, 1), ("maze4", 256, 256, 6))
QUERIES = 50
MARGIN = 0.25  # cells
BLOB_COVER = 0.1  # the share of a game map the blobs cover (before overlaps)
ROOM_MAX = 40  # the largest side of a room (cells)


# --------------------------------------------------------------------------------------
# map generators (boolean arrays, True = blocked, row 0 the top row)


def game_map(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """A game-like map: a border wall, rectangular rooms with one-cell walls and 1 to 3 doors
    of 2-4 cells, and round or ragged blobs of rock in the open."""
    b = np.zeros((height, width), dtype=bool)
    b[0, :] = b[-1, :] = b[:, 0] = b[:, -1] = True
    area = width * height
    for _ in range(max(2, area // 2500)):
        w, h = (int(v) for v in rng.integers(8, max(9, min(min(width, height) // 3, ROOM_MAX)),
                                              size=2))
        x0 = int(rng.integers(1, max(2, width - w - 1)))
        y0 = int(rng.integers(1, max(2, height - h - 1)))
        x1, y1 = min(x0 + w, width - 2), min(y0 + h, height - 2)
        b[y0, x0:x1 + 1] = b[y1, x0:x1 + 1] = True
        b[y0:y1 + 1, x0] = b[y0:y1 + 1, x1] = True
        for _ in range(int(rng.integers(1, 4))):
            side = int(rng.integers(4))
            d = int(rng.integers(2, 5))
            if side < 2:
                lo, hi = x0 + 1, max(x0 + 2, x1 - d)
                c = int(rng.integers(lo, hi))
                b[y0 if side == 0 else y1, c:c + d] = False
            else:
                lo, hi = y0 + 1, max(y0 + 2, y1 - d)
                c = int(rng.integers(lo, hi))
                b[c:c + d, x0 if side == 2 else x1] = False
    yy, xx = np.mgrid[0:height, 0:width]
    # as many blobs as cover about BLOB_COVER of the map (their radius grows with the map, so
    # a count proportional to the area alone would wall most of a large map in)
    r_max = max(2.0, min(width, height) / 25)
    mean_area = np.pi * (r_max ** 3 - 1.0) / (3.0 * (r_max - 1.0))  # pi E[r^2], r ~ U(1, r_max)
    for _ in range(max(3, int(BLOB_COVER * area / mean_area))):
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        r = rng.uniform(1.0, r_max)
        k, phase = int(rng.integers(2, 6)), rng.uniform(0, 2 * np.pi)
        ragged = 0.35 * rng.random()  # 0: round, up to 0.35: lobed
        ang = np.arctan2(yy - cy, xx - cx)
        rad = r * (1 + ragged * np.sin(k * ang + phase))
        b |= (xx - cx) ** 2 + (yy - cy) ** 2 <= rad ** 2
    return b


def maze_map(width: int, height: int, corridor: int, rng: np.random.Generator) -> np.ndarray:
    """A perfect maze (seeded depth-first search) of ``corridor``-cell corridors between
    one-cell walls, padded with blocked cells to ``width`` x ``height``."""
    step = corridor + 1
    nx, ny = (width - 1) // step, (height - 1) // step
    b = np.ones((height, width), dtype=bool)
    seen = np.zeros((ny, nx), dtype=bool)

    def carve(i, j):
        b[1 + j * step:1 + j * step + corridor, 1 + i * step:1 + i * step + corridor] = False

    stack = [(0, 0)]
    seen[0, 0] = True
    carve(0, 0)
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < nx and 0 <= j + dj < ny and not seen[j + dj, i + di]]
        if not nbrs:
            stack.pop()
            continue
        a, c = nbrs[int(rng.integers(len(nbrs)))]
        seen[c, a] = True
        carve(a, c)
        # open the wall between (i, j) and (a, c)
        x0 = 1 + min(i, a) * step
        y0 = 1 + min(j, c) * step
        if a != i:
            b[y0:y0 + corridor, x0 + corridor] = False
        else:
            b[y0 + corridor, x0:x0 + corridor] = False
        stack.append((a, c))
    return b


def write_movingai(path: Path, blocked: np.ndarray) -> None:
    """Write ``blocked`` as a MovingAI ``.map`` (``@`` blocked, ``.`` free).

    Parameters
    ----------
    path : Path
        The file to write.
    blocked : numpy.ndarray of bool, shape (H, W)
        True for a blocked cell, row 0 the top row.
    """
    h, w = blocked.shape
    rows = np.where(blocked, "@", ".")
    path.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n"
                    + "".join("".join(r) + "\n" for r in rows))


def make_map(kind: str, width: int, height: int, seed: int) -> np.ndarray:
    """The generated map ``kind`` (``game``, ``maze1``, ``maze4``) of the given size."""
    rng = np.random.default_rng(seed)
    if kind == "game":
        return game_map(width, height, rng)
    return maze_map(width, height, int(kind[4:]), rng)


# --------------------------------------------------------------------------------------
# one map, in its own process


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _queries(planner, blocked, res, origin, rng, k):
    h, w = blocked.shape
    free = np.argwhere(~blocked)
    pick = free[rng.integers(len(free), size=(k, 2))]
    ox, oy = origin

    def centre(rc):
        return (ox + (rc[1] + 0.5) * res, oy + (h - rc[0] - 0.5) * res)

    return [(centre(a), centre(b)) for a, b in pick]


def _graph_cell(r: dict) -> str:
    """The table's graph column: no, yes (up front), or when plan_many built it."""
    if not r.get("graph"):
        return "no"
    after = r.get("graph_after")
    return (f"after {after} lazy quer{'y' if after == 1 else 'ies'} ({_fmt(r['graph_s'], 's')})"
            if after else "yes")


def _summary(results, times):
    return {"queries": len(results), "ok": sum(r.ok for r in results),
            "median_s": statistics.median(times),
            "p95_s": float(np.percentile(times, 95)), "max_s": max(times)}


def run_one(map_path: Path, out_dir: Path, seed: int, scen: Path | None = None,
            k: int = QUERIES, simplify: float = 0.0, graph: str = "auto") -> dict:
    """Import, load, prepare and query one ``.map`` (``simplify`` in cells; ``graph``:
    auto, on, off or both); returns the measurements."""
    import gwac
    import gwac.errors
    from gwac.maps import load_grid_map, scenario_from_grid
    from gwac.planning import QueryPlanner
    from gwac.planning.queries import graph_pays, read_queries

    t0 = time.perf_counter()
    grid = load_grid_map(map_path)
    ends = {}
    if simplify:  # the default ends (corner cells) may lie in the fatter walls: cells clear
        from scipy import ndimage  # of every wall by more than margin + simplify + 1 cell

        clear = np.flatnonzero(ndimage.distance_transform_edt(~grid.blocked).ravel()
                               > MARGIN + simplify + 1.5)
        if len(clear):
            w = grid.blocked.shape[1]
            ends = {"start": grid.cell_center(*divmod(int(clear[0]), w)),
                    "goal": grid.cell_center(*divmod(int(clear[-1]), w))}
    scn = scenario_from_grid(grid, margin=MARGIN * grid.resolution,
                             simplify=simplify * grid.resolution, **ends)
    scene = out_dir / (map_path.stem + (f"-s{simplify:g}" if simplify else "") + ".json")
    gwac.save_scenario(scn, scene)
    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    scn = gwac.load_scenario(str(scene))
    t_load = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    qs = _queries(None, grid.blocked, grid.resolution, grid.origin, rng, k)
    # load every compiled kernel (lazy and graph) once, so that no run's preparation
    # includes it (a fresh process loads them from the disk cache: 0.3-0.6 s)
    QueryPlanner(gwac.load_scenario("fig5"), graph=True).plan((5.0, 5.0), (140.0, 140.0))
    runs, planners = {}, {}
    todo = {"auto": [("auto", "auto")], "on": [("graph", True)], "off": [("lazy", False)],
            "both": [("lazy", False), ("graph", True)]}[graph]
    while todo:
        name, mode = todo.pop(0)
        try:
            planner = QueryPlanner(scn, graph=mode, n_queries=k)
        except gwac.errors.OptionError as exc:  # more usable convex vertices than allowed
            runs[name] = {"error": str(exc)}
            if graph == "on":
                todo.append(("lazy", False))
            continue
        results = planner.plan_many(qs)
        times = [r.compute_time_s for r in results]
        planners[name] = planner
        late = planner.graph_time_s if planner.graph_after else 0.0  # built in plan_many
        runs[name] = {"graph": planner.uses_graph, "graph_s": planner.graph_time_s,
                      "graph_after": planner.graph_after,
                      "edges": planner.n_graph_edges, "prepare_s": planner.prepare_time_s,
                      "total_s": planner.prepare_time_s + sum(times) + late,
                      **_summary(results, times), "lengths": [r.length for r in results]}
    name = next(iter(planners))
    planner = planners[name]
    out = {"map": map_path.name + (f" (simplify {simplify:g})" if simplify else ""),
           "cells": f"{grid.blocked.shape[1]} x {grid.blocked.shape[0]}",
           "obstacles": len(scn.static_obstacles), "vertices": planner.n_vertices,
           "kept": planner.n_kept, "import_s": t_import, "load_s": t_load,
           **{key: v for key, v in runs[name].items() if key != "lengths"},
           "auto_graph": graph_pays(planner.n_kept, k)}
    if graph == "both":
        out["runs"] = {name: {key: v for key, v in r.items() if key != "lengths"}
                       for name, r in runs.items()}
        if len(planners) == 2:
            a, b = runs["lazy"]["lengths"], runs["graph"]["lengths"]
            out["max_rel_diff"] = max([abs(x - y) / y for x, y in zip(a, b, strict=True)
                                       if np.isfinite(y)] + [0.0])
            out["same_status"] = ([np.isfinite(x) for x in a]
                                  == [np.isfinite(y) for y in b])
    if scen is not None:
        sq = read_queries(scen, scn.world)
        sr = planner.plan_many(sq)
        ratios = [r.length / q.optimal for q, r in zip(sq, sr, strict=True)
                  if r.ok and q.optimal > 0]
        out["scen"] = {**_summary(sr, [r.compute_time_s for r in sr]),
                       "max_ratio": max(ratios), "median_ratio": statistics.median(ratios)}
    out["peak_mb"] = _peak_mb()
    return out


def run_random(n: int, seed: int) -> dict:
    """The fallback: the QueryPlanner on a random_static_scene of ``n`` obstacles."""
    from gwac.maps import random_static_scene
    from gwac.planning import QueryPlanner

    scn = random_static_scene(n, seed=seed)
    planner = QueryPlanner(scn)
    x0, y0, x1, y1 = scn.world
    rng = np.random.default_rng(seed)
    pts = rng.uniform([x0, y0], [x1, y1], size=(QUERIES, 2, 2))
    results = planner.plan_many([(a, b) for a, b in pts])
    times = [r.compute_time_s for r in results if r.ok] or [0.0]
    return {"map": f"random {n}", "cells": "-", "obstacles": n,
            "vertices": planner.n_vertices, "kept": planner.n_kept, "import_s": None,
            "load_s": None, "prepare_s": planner.prepare_time_s,
            **_summary(results, times), "peak_mb": _peak_mb()}


def yaml_load(n: int) -> int:
    """Time reading a YAML scene of about ``n`` vertices (squares of 4, coordinates with
    three decimals as an imported map has): PyYAML's pure-Python loader, the libyaml loader
    that :func:`gwac.load_scenario` uses, the whole ``load_scenario`` of the YAML and of the
    same scene as JSON.

    Parameters
    ----------
    n : int
        Number of vertices.
    """
    import yaml

    import gwac
    from gwac.scenario import io

    k = max(1, n // 4)
    side = int(np.ceil(np.sqrt(k)))
    i = np.arange(k)
    x0, y0 = (i % side) * 2.0 + 0.999, (i // side) * 2.0 + 0.999
    sq = np.stack([np.column_stack([x0, y0]), np.column_stack([x0 + 1.002, y0]),
                   np.column_stack([x0 + 1.002, y0 + 1.002]),
                   np.column_stack([x0, y0 + 1.002])], axis=1).round(3)
    world = [0.0, 0.0, 2.0 * side + 1, 2.0 * side + 1]
    data = {"version": 1, "world": world, "margin": 0.0,
            "robot": {"start": [0.5, 0.5], "goal": [world[2] - 0.5, world[3] - 0.5],
                      "speed": 1.0, "max_speed": 2.0, "sensor_range": 6.0},
            "static_obstacles": sq.tolist()}
    scn = gwac.scenario.scenario_from_dict(data)
    d = Path(tempfile.mkdtemp(prefix="gwac-yaml-"))
    gwac.save_scenario(scn, d / "big.yaml")
    gwac.save_scenario(scn, d / "big.json")
    text = (d / "big.yaml").read_text()
    rows = []
    for name, fn in (
            ("parse, pure-Python SafeLoader (before)",
             lambda: yaml.load(text, Loader=io._PyUniqueKeyLoader)),  # noqa: S506
            (f"parse, {io._UniqueKeyLoader.__mro__[1].__name__} (now)",
             lambda: io.parse_text(text, "yaml")),
            ("load_scenario(.yaml)", lambda: gwac.load_scenario(str(d / "big.yaml"))),
            ("load_scenario(.json)", lambda: gwac.load_scenario(str(d / "big.json")))):
        times = []
        for _ in range(3):  # the best of 3 (a shared machine)
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        rows.append((name, min(times)))
    print(f"YAML scene of {4 * k} vertices ({len(text) / 1e6:.1f} MB):")
    for name, t in rows:
        print(f"  {name}: {t:.2f} s")
    return 0


# --------------------------------------------------------------------------------------
# the table


def _fmt(v, unit=""):
    if v is None:
        return "-"
    if unit == "s":
        return f"{v * 1e3:.1f} ms" if v < 1 else f"{v:.2f} s"
    return str(v)


def main(argv=None) -> int:
    """Run the benchmark; print a Markdown table.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="three small maps")
    ap.add_argument("--out", metavar="DIR", help="keep the maps and scenes here")
    ap.add_argument("--sample", metavar="DIR", help="a folder with a .map and its .scen")
    ap.add_argument("--queries", type=int, default=QUERIES, metavar="K",
                    help=f"random queries per map (default {QUERIES})")
    ap.add_argument("--maze-queries", type=int, metavar="K",
                    help="random queries per maze (default: as --queries)")
    ap.add_argument("--one", nargs=4, metavar=("MAP", "OUTDIR", "SEED", "K"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--kinds", metavar="K,K", help="only these kinds of generated maps "
                    "(game, maze1, maze4; default all)")
    ap.add_argument("--graph", choices=("auto", "on", "off", "both"), default="auto",
                    help="the segment graph of the queries: as gwac plan --queries decides "
                         "(auto, default), always, never, or both side by side")
    ap.add_argument("--json", metavar="FILE", help="also write the measurements here")
    ap.add_argument("--simplify", type=float, metavar="TOL",
                    help="also measure every map imported with --simplify TOL cells")
    ap.add_argument("--yaml-load", type=int, metavar="N",
                    help="only time loading a YAML scene of N vertices (pure-Python and "
                         "libyaml loaders, and JSON) and exit")
    ap.add_argument("--scen", help=argparse.SUPPRESS)
    ap.add_argument("--simp", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--random", type=int, nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        res = run_one(Path(args.one[0]), Path(args.one[1]), int(args.one[2]),
                      Path(args.scen) if args.scen else None, int(args.one[3]), args.simp,
                      args.graph)
        print(json.dumps(res))
        return 0
    if args.random:
        print(json.dumps(run_random(*args.random)))
        return 0
    if args.yaml_load:
        return yaml_load(args.yaml_load)
    import gwac.maps

    out_dir = Path(args.out or tempfile.mkdtemp(prefix="gwac-maps-"))
    out_dir.mkdir(parents=True, exist_ok=True)
    # compile (or load) the kernels once, outside the timed runs
    subprocess.run([sys.executable, "-c", "import gwac; gwac.plan(gwac.load_scenario('fig5'),"
                    " 'exact')"], check=True)
    rows = []
    if not hasattr(gwac.maps, "load_grid_map"):
        print("gwac.maps.load_grid_map is not there (no grid importer yet): measuring the "
              "QueryPlanner on random_static_scene scenes instead", file=sys.stderr)
        jobs = [["--random", str(n), str(s)] for s, n in enumerate((200, 500, 1000, 2000))]
    else:
        jobs = []
        kinds = set(args.kinds.split(",")) if args.kinds else None
        for kind, w, h, seed in (QUICK if args.quick else MAPS):
            if kinds is not None and kind not in kinds:
                continue
            path = out_dir / f"{kind}-{w}x{h}.map"
            write_movingai(path, make_map(kind, w, h, seed))
            k = args.queries if not kind.startswith("maze") else (args.maze_queries
                                                                 or args.queries)
            jobs.append(["--one", str(path), str(out_dir), str(seed), str(k),
                         "--graph", args.graph])
            if args.simplify:
                jobs.append(jobs[-1] + ["--simp", str(args.simplify)])
        if args.sample:
            for scen in sorted(Path(args.sample).glob("*.map.scen")):
                jobs.append(["--one", str(scen.with_suffix("")), str(out_dir), "99",
                             str(args.queries), "--scen", str(scen), "--graph", args.graph])
                if args.simplify:
                    jobs.append(jobs[-1] + ["--simp", str(args.simplify)])
    for job in jobs:
        p = subprocess.run([sys.executable, __file__, *job], capture_output=True, text=True)
        if p.returncode != 0:
            print(f"{' '.join(job)}: failed\n{p.stderr}", file=sys.stderr)
            continue
        rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"{r['map']}: done ({r['vertices']} vertices)", file=sys.stderr, flush=True)
    print("| map | cells | obstacles | vertices N | usable convex | import (+ JSON) | load | "
          "graph | prepare | queries ok | median query | p95 query | max query | total | "
          "peak memory |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['map']} | {r['cells']} | {r['obstacles']} | {r['vertices']} | "
              f"{r['kept']} | {_fmt(r['import_s'], 's')} | {_fmt(r['load_s'], 's')} | "
              f"{_graph_cell(r)} | "
              f"{_fmt(r['prepare_s'], 's')} | {r['ok']}/{r['queries']} | "
              f"{_fmt(r['median_s'], 's')} | {_fmt(r['p95_s'], 's')} | "
              f"{_fmt(r['max_s'], 's')} | {_fmt(r.get('total_s'), 's')} | "
              f"{r['peak_mb']:.0f} MB |")
    both = [r for r in rows if "runs" in r]
    if both:
        print("\nWithout / with the graph, on the same queries (total: preparation + all "
              "queries; auto: what graph=\"auto\" chooses for that many queries):\n")
        print("| map | usable convex | graph edges | prepare lazy | graph preparation | "
              "median query lazy / graph | p95 query lazy / graph | total lazy / graph | "
              "max length rel. diff | auto |")
        print("|---|---|---|---|---|---|---|---|---|---|")
    for r in both:
        lz, gr = r["runs"]["lazy"], r["runs"].get("graph", {})
        if "error" in gr:
            print(f"| {r['map']} | {r['kept']} | - | {_fmt(lz['prepare_s'], 's')} | "
                  f"refused | {_fmt(lz['median_s'], 's')} / - | {_fmt(lz['p95_s'], 's')} / "
                  f"- | {_fmt(lz['total_s'], 's')} / - | - | no |")
            continue
        same = "" if r["same_status"] else " (statuses differ!)"
        print(f"| {r['map']} | {r['kept']} | {gr['edges']} | {_fmt(lz['prepare_s'], 's')} | "
              f"{_fmt(gr['graph_s'], 's')} | {_fmt(lz['median_s'], 's')} / "
              f"{_fmt(gr['median_s'], 's')} | {_fmt(lz['p95_s'], 's')} / "
              f"{_fmt(gr['p95_s'], 's')} | {_fmt(lz['total_s'], 's')} / "
              f"{_fmt(gr['total_s'], 's')} | {r['max_rel_diff']:.1e}{same} | "
              f"{'graph' if r['auto_graph'] else 'lazy'} |")
    for r in rows:
        if "scen" in r:
            s = r["scen"]
            print(f"\n{r['map']} .scen: {s['ok']}/{s['queries']} ok, median query "
                  f"{_fmt(s['median_s'], 's')}, p95 {_fmt(s['p95_s'], 's')}, max "
                  f"{_fmt(s['max_s'], 's')}; length / octile optimum: median "
                  f"{s['median_ratio']:.4f}, max {s['max_ratio']:.4f}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    print(f"\nmaps and scenes in {out_dir}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
