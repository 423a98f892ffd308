"""Speed of the on-line phase in dense crowds (issue 11, "never give up", item 5).

Generated scenes (one seeded ``numpy.random.Generator`` per scene): N pedestrians (default
200) in a 15 x 15 m world without static obstacles. Each pedestrian is a hexagon containing
the disc of radius 0.25 m (apothem 0.25), a random walker whose velocity changes every 0.4 s
(legs of 0.4 s, speeds 0.5-1.5 m/s, a leg being a stop with probability 0.15, walls
reflecting the heading), appearing at various times (a third at t = 0, the rest uniformly in
[0, 30] s). Margin 0.3, ``enlarge: offset``, robot speed 1, max_speed 2, sensor_range 6,
``timeout_s`` 60; the robot crosses the world from the left edge to the right edge.
With ``--disappear`` (once the format has it) every pedestrian also disappears after a
lifetime uniform in [10, 60] s.

For each seed it runs ``gwac.simulate(scene, method="exact")`` and reports: the run's status,
its simulated end time, the wall time of the simulation loop (``run.wall_time_s``) and of the
whole ``simulate`` call (planning and audit included), the number of decisions and the
decision time median and p99 (``run.decision_times_s``); then the same over all seeds.
Targets (issue 11): decision median < 1 ms, p99 < 20 ms, a 60 s run in < 5 s.

``--profile`` adds a cProfile breakdown (top functions by cumulative and by own time) of the
runs. ``--src DIR [DIR ...]`` runs the same scenes with each source tree (a subprocess per
seed and tree, ``PYTHONPATH=DIR``, the trees taking turns seed by seed so that the machine's
load falls on them alike) and prints the summaries side by side. Besides wall times it gives
the process CPU time of each ``simulate`` call (steadier on a shared machine) and the time
spent in decisions.

Usage::

    .venv/bin/python benchmarks/crowd_speed.py [--n 200] [--seeds 0 1 2] [--profile] [--crowd N]
    .venv/bin/python benchmarks/crowd_speed.py --src /tmp/old-src src
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import subprocess
import sys
import time

import numpy as np
from crowds import crowd_value  # the scenario format's rule: an integer >= 1 or never

WORLD = (0.0, 0.0, 15.0, 15.0)
LEG = 0.4
RADIUS = 0.25


def hexagon(radius: float = RADIUS) -> list[list[float]]:
    """A regular hexagon around the origin whose apothem is ``radius`` (contains the disc)."""
    R = radius / math.cos(math.pi / 6)
    ang = np.arange(6) * (math.pi / 3)
    return [[float(R * math.cos(a)), float(R * math.sin(a))] for a in ang]


def walker(rng: np.random.Generator, t_end: float) -> dict:
    """One random walker: start, appear time and legs of ``LEG`` s until ``t_end``."""
    xmin, ymin, xmax, ymax = WORLD
    start = rng.uniform([xmin + 0.5, ymin + 0.5], [xmax - 0.5, ymax - 0.5])
    appear = 0.0 if rng.random() < 1 / 3 else float(rng.uniform(0.0, 30.0))
    heading = rng.uniform(0.0, 2 * math.pi)
    p = start.copy()
    legs = []
    t = appear
    while t < t_end:
        heading += rng.normal(0.0, 0.6)
        speed = 0.0 if rng.random() < 0.15 else float(rng.uniform(0.5, 1.5))
        v = speed * np.array([math.cos(heading), math.sin(heading)])
        q = p + v * LEG
        # reflect at the walls (keep the reference point 0.3 m inside the world)
        for ax, lo, hi in ((0, xmin + 0.3, xmax - 0.3), (1, ymin + 0.3, ymax - 0.3)):
            if q[ax] < lo or q[ax] > hi:
                v[ax] = -v[ax]
                heading = math.atan2(v[1], v[0])
                q = p + v * LEG
        q = np.clip(q, [xmin + 0.3, ymin + 0.3], [xmax - 0.3, ymax - 0.3])
        v = (q - p) / LEG
        legs.append({"velocity": [float(v[0]), float(v[1])], "duration": LEG})
        p = q
        t += LEG
    return {"shape": hexagon(), "start": [float(start[0]), float(start[1])],
            "appear": appear, "legs": legs}


def crowd_scene(seed: int, n: int = 200, disappear: bool = False, timeout: float = 60.0,
                crowd=None):
    """The benchmark scene of ``seed``: ``n`` random walkers, the robot crossing the world.

    Parameters
    ----------
    seed : int
        Seed of the scene's generator.
    n : int
        Number of pedestrians.
    disappear : bool
        Give every pedestrian a ``disappear`` time (a lifetime uniform in [10, 60] s).
    timeout : float
        The run's ``timeout_s``.
    crowd : int or "never", optional
        ``planner.dynamic.crowd`` (default: unset, the format's ``never``: the W/A C rules
        throughout; ``gwac import-crowd`` writes 2).

    Returns
    -------
    gwac.Scenario
    """
    from gwac.scenario import scenario_from_dict

    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = WORLD
    start = [xmin + 0.3, float(rng.uniform(ymin + 1.0, ymax - 1.0))]
    goal = [xmax - 0.3, float(rng.uniform(ymin + 1.0, ymax - 1.0))]
    peds = [walker(rng, timeout + 5.0) for _ in range(n)]
    if disappear:
        for p in peds:
            p["disappear"] = p["appear"] + float(rng.uniform(10.0, 60.0))
    data = {
        "version": 1, "name": f"crowd-{n}-{seed}", "world": list(WORLD), "margin": 0.3,
        "enlarge": "offset",
        "robot": {"start": start, "goal": goal, "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "dynamic_obstacles": peds,
        "planner": {"method": "exact", "dynamic": {"timeout_s": timeout}},
    }
    if crowd is not None:
        data["planner"]["dynamic"]["crowd"] = crowd
    return scenario_from_dict(data, source=f"crowd-{seed}")


def measure(seeds: list[int], n: int, disappear: bool, profile: bool, crowd=None) -> dict:
    """Run the scenes of ``seeds``; per-run rows and the overall summary (a JSON-able dict)."""
    import gwac

    gwac.simulate(crowd_scene(10_000, 20), method="exact")  # compile / load the kernels
    prof = cProfile.Profile() if profile else None
    rows, dts = [], []
    for s in seeds:
        scn = crowd_scene(s, n, disappear, crowd=crowd)
        if prof:
            prof.enable()
        c0, p0 = time.perf_counter(), time.process_time()
        run = gwac.simulate(scn, method="exact")
        total, cpu = time.perf_counter() - c0, time.process_time() - p0
        if prof:
            prof.disable()
        d = np.asarray(run.decision_times_s, dtype=float)
        dts.append(d)
        rows.append({
            "seed": s, "status": run.status.value, "t_end": float(run.trajectory[-1, 0]),
            "loop_s": float(run.wall_time_s), "total_s": total, "cpu_s": cpu,
            "decide_s": float(d.sum()), "decisions": len(d),
            "med_ms": 1e3 * float(np.median(d)) if len(d) else math.nan,
            "p99_ms": 1e3 * float(np.percentile(d, 99)) if len(d) else math.nan,
            "events": len(run.events), "audit_ok": bool(run.audit.ok),
        })
    out = {"src": os.path.dirname(os.path.dirname(gwac.__file__)), "rows": rows,
           "dtimes": [x.tolist() for x in dts]}
    out["summary"] = summarize(rows, dts)
    if prof:
        buf = io.StringIO()
        st = pstats.Stats(prof, stream=buf).strip_dirs()
        st.sort_stats("cumulative").print_stats(30)
        st.sort_stats("tottime").print_stats(25)
        out["profile"] = buf.getvalue()
    return out


def summarize(rows: list[dict], dts: list) -> dict:
    """Medians and totals over the runs; decision-time percentiles over all decisions."""
    d = np.concatenate([np.asarray(x, dtype=float) for x in dts]) if dts else np.zeros(0)
    return {
        "runs": len(rows),
        "loop_s_median": float(np.median([r["loop_s"] for r in rows])),
        "loop_s_max": float(max(r["loop_s"] for r in rows)),
        "total_s_median": float(np.median([r["total_s"] for r in rows])),
        "total_s_sum": float(sum(r["total_s"] for r in rows)),
        "cpu_s_median": float(np.median([r["cpu_s"] for r in rows])),
        "decide_s_median": float(np.median([r["decide_s"] for r in rows])),
        "decisions": int(len(d)),
        "med_ms": 1e3 * float(np.median(d)) if len(d) else math.nan,
        "p99_ms": 1e3 * float(np.percentile(d, 99)) if len(d) else math.nan,
    }


def print_rows(res: dict) -> None:
    print(f"source: {res['src']}")
    print("| seed | status | t_end s | loop s | simulate s | cpu s | in decide s | decisions "
          "| median ms | p99 ms | events | audit |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in res["rows"]:
        print(f"| {r['seed']} | {r['status']} | {r['t_end']:.1f} | {r['loop_s']:.2f} "
              f"| {r['total_s']:.2f} | {r['cpu_s']:.2f} | {r['decide_s']:.2f} | {r['decisions']} "
              f"| {r['med_ms']:.3f} | {r['p99_ms']:.2f} | {r['events']} "
              f"| {'ok' if r['audit_ok'] else 'FAIL'} |")
    s = res["summary"]
    print(f"\nall runs: loop median {s['loop_s_median']:.2f} s (max {s['loop_s_max']:.2f}), "
          f"simulate median {s['total_s_median']:.2f} s (sum {s['total_s_sum']:.2f}, cpu median "
          f"{s['cpu_s_median']:.2f}), {s['decisions']} decisions, median {s['med_ms']:.3f} ms, "
          f"p99 {s['p99_ms']:.2f} ms")
    if "profile" in res:
        print(res["profile"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="pedestrians per scene")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--disappear", action="store_true",
                    help="pedestrians disappear after a lifetime (needs the format's field)")
    ap.add_argument("--profile", action="store_true", help="cProfile breakdown")
    ap.add_argument("--crowd", type=crowd_value, default=None, metavar="N",
                    help="planner.dynamic.crowd of the scenes (default unset: W/A C only; "
                         "gwac import-crowd writes 2)")
    ap.add_argument("--src", nargs="+", help="source trees to compare (each in a subprocess)")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.src:
        # one subprocess per (seed, tree), the trees taking turns on each seed, so that a
        # change in the machine's load falls on all of them alike
        results = {src: {"src": None, "rows": [], "dtimes": [], "profile": ""} for src in a.src}
        for seed in a.seeds:
            for src in a.src:
                env = dict(os.environ, PYTHONPATH=os.path.abspath(src))
                cmd = [sys.executable, os.path.abspath(__file__), "--json", "--n", str(a.n),
                       "--seeds", str(seed)] + (["--disappear"] if a.disappear else []) \
                    + (["--profile"] if a.profile else []) \
                    + (["--crowd", str(a.crowd)] if a.crowd is not None else [])
                p = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
                if p.returncode:
                    print(p.stderr, file=sys.stderr)
                    return p.returncode
                one = json.loads(p.stdout)
                res = results[src]
                res["src"] = one["src"]
                res["rows"] += one["rows"]
                res["dtimes"] += one["dtimes"]
                res["profile"] += one.get("profile", "")
        for res in results.values():
            res["summary"] = summarize(res["rows"], res["dtimes"])
            if not res["profile"]:
                del res["profile"]
            print_rows(res)
            print()
        print("| source | loop median s | loop max s | simulate median s | cpu median s "
              "| in decide median s | decisions | median ms | p99 ms |")
        print("|---|---|---|---|---|---|---|---|---|")
        for res in results.values():
            s = res["summary"]
            print(f"| {res['src']} | {s['loop_s_median']:.2f} | {s['loop_s_max']:.2f} "
                  f"| {s['total_s_median']:.2f} | {s['cpu_s_median']:.2f} "
                  f"| {s['decide_s_median']:.2f} | {s['decisions']} | {s['med_ms']:.3f} "
                  f"| {s['p99_ms']:.2f} |")
        return 0
    res = measure(a.seeds, a.n, a.disappear, a.profile, a.crowd)
    if a.json:
        print(json.dumps(res))
    else:
        print_rows(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
