"""Crowds side by side: ``gwac``, ``gwac-steer`` and the ``vo`` baseline (issue 11).

Scenes (every random choice from one ``numpy.random.Generator`` per crowd, made from
``--seed``, the family and the crowd's number):

* **zara**: the bundled UCY Zara sample (``zara01``, 148 pedestrians over 6 min) through the
  importer's Python API (:func:`gwac.maps.crowd.crowd_scenario`), time windows of
  ``HORIZON`` s starting every 20 s, in a fixed world (the whole recording's bounding box
  padded by 1 m, given as the template scene). The flow is along x.
* **random**: random walkers with stops, entering at a random point of an edge heading
  inwards, heading drifting, a stop of 1-4 s now and then; isotropic (no flow).
* **groups**: groups of 2-4 walking abreast (0.7 m apart), 3/4 of them along +-x, 1/4 along
  +-y, stopping together now and then.
* **counterflow**: two streams in opposite directions along x (+x in the band y in [1, 10],
  -x in [5, 14]: they overlap in the middle).

Generated crowds live in a 15 x 15 m world with about 60 people at once (the ``people``
columns say how many were there); the process runs from t = 0 and the scene starts at a start
time ``t0`` >= 10 s (so it is in its steady state: people everywhere, newcomers at the edges),
its time 0 being ``t0``. People are hexagons containing the disc of radius 0.25 m
(:func:`gwac.maps.crowd.body_polygon`, apothem 0.25; Zara's too), with legs of 0.4 s (they
are exactly at each 0.4 s sample); a person enters with its body just outside the world and
``disappear`` s once its body has left it. Pedestrians do not avoid each other or the robot
(they are replayed, like the recorded ones).

Robot: speed 1.0, max_speed 2.0, sensor_range 6.0, margin 0.3, ``enlarge: offset``,
``planner.method: exact``, ``timeout_s`` ``TIMEOUT`` (120 s, not the importer's 600: the
straight-line time is 13-20 s, and the crowd is generated for the whole time-out). It goes
*along* the flow (from one x edge to the other, either way) or *across* it (from one y edge to
the other), start and goal 1 m inside the world (Zara: at its padded border), at random
offsets.

Every scene is run with each strategy (``gwac.simulate(scene, method="exact", strategy=s)``:
the same scene, sensing, margin and audit). Reported per strategy and family: runs, reached
%, avoidable collisions (runs with an avoidable violation, and the number of violations),
unavoidable contacts (:attr:`gwac.evaluation.AuditReport.unavoidable`), arrival time over the
straight-line time at cruise (distance start-goal / speed; median and p95 over the reached
runs), min clearance (median and minimum over the runs), decision time (median and p99 over
all decisions, ms), wall time per run (the ``simulate`` call: planning, simulation and audit;
and the simulation loop alone), and the counts of the events ``evade``, ``replan``, ``wait``,
``maneuver`` and ``accelerate``. Then the targets of issue 11 beside the measured values, and
the worst ``gwac`` runs.

Usage::

    .venv/bin/python benchmarks/crowds.py [--runs 12] [--strategies gwac,vo] [--seed 0]
        [--json rows.json] [--save-worst /tmp/crowd-cases] [--quick]

``--runs N``: scenes per family (each run once per strategy). ``--quick``: 2 per family.
Progress goes to stderr, the tables to stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import gwac
from gwac.maps.crowd import CROWD_DEFAULTS, body_polygon, crowd_scenario, load_crowd
from gwac.scenario import scenario_from_dict
from gwac.scenario.io import scenario_to_dict

WORLD = (0.0, 0.0, 15.0, 15.0)
LEG = 0.4
RADIUS = 0.25
SIDES = 6
TIMEOUT = 120.0
HORIZON = TIMEOUT + 4.0          # the crowd exists a little longer than the time-out
ROBOT = {"speed": 1.0, "max_speed": 2.0, "sensor_range": 6.0}
MARGIN = 0.3
CROWD = CROWD_DEFAULTS["crowd"]  # planner.dynamic.crowd, as gwac import-crowd writes it
INSET = 1.0                      # robot start/goal distance from the world's edge (generated)
OUT = 0.3                        # a body is outside once its reference is this far out
FAMILIES = ("zara", "random", "groups", "counterflow")
EVENT_KINDS = ("evade", "replan", "wait", "maneuver", "accelerate")
SCENES_PER_CROWD = 4             # start times (and start/goal pairs) per generated crowd
ZARA_STEP = 20.0                 # seconds between Zara windows
TARGETS = {"avoidable": 0, "reached_pct": 98.0, "median_ratio": 1.15}

_SHAPE = body_polygon(RADIUS, SIDES).tolist()


# --------------------------------------------------------------------------------------
# generated crowds: each person is (k0, xy) -- its first step index (time k0 * LEG) and its
# positions at consecutive steps


def _inside(p: np.ndarray, pad: float = 0.0) -> bool:
    xmin, ymin, xmax, ymax = WORLD
    return xmin - pad <= p[0] <= xmax + pad and ymin - pad <= p[1] <= ymax + pad


def _entry(rng: np.random.Generator, axis: int | None = None) -> tuple[np.ndarray, float]:
    """A point just outside an edge and a heading into the world (``axis``: 0 = enter
    through an x edge (left/right), 1 = through a y edge, None = any edge)."""
    xmin, ymin, xmax, ymax = WORLD
    if axis is None:
        axis = int(rng.integers(2))
    side = int(rng.integers(2))
    if axis == 0:
        x = xmin - OUT + 0.01 if side == 0 else xmax + OUT - 0.01
        p = np.array([x, rng.uniform(ymin + 0.5, ymax - 0.5)])
        base = 0.0 if side == 0 else math.pi
    else:
        y = ymin - OUT + 0.01 if side == 0 else ymax + OUT - 0.01
        p = np.array([rng.uniform(xmin + 0.5, xmax - 0.5), y])
        base = math.pi / 2 if side == 0 else -math.pi / 2
    return p, base


def _walk(rng, p, heading, speed, k_end, *, turn, stop_p, stop_s, pull=None,
          k0=0) -> tuple[int, np.ndarray]:
    """One person's steps from ``p`` until its body has left the world or step ``k_end``.

    ``turn``: heading noise per leg (rad, normal sd); ``stop_p``: chance per leg to start a
    stop of ``stop_s`` = (lo, hi) seconds; ``pull``: a heading it drifts back to (a stream's
    direction)."""
    pts = [p.copy()]
    k = k0
    stop_left = 0
    entered = _inside(p)
    while k < k_end:
        if stop_left > 0:
            stop_left -= 1
            q = p
        else:
            if rng.random() < stop_p:
                stop_left = int(round(rng.uniform(*stop_s) / LEG)) - 1
                q = p
            else:
                heading += rng.normal(0.0, turn)
                if pull is not None:
                    heading += 0.3 * math.remainder(pull - heading, 2 * math.pi)
                q = p + speed * LEG * np.array([math.cos(heading), math.sin(heading)])
        pts.append(q.copy())
        p = q
        k += 1
        if _inside(p):
            entered = True
        elif entered and not _inside(p, OUT):
            break                                 # its body has left the world
        elif not entered and not _inside(p, OUT + 2.0):
            break                                 # wandered off before getting in
    return k0, np.asarray(pts)


def _random_crowd(rng, k_end, n0=60, rate=4.5):
    people = []
    xmin, ymin, xmax, ymax = WORLD
    # the people already there at t = 0, then newcomers at the edges (Poisson, ``rate``/s)
    for _ in range(n0):
        p = rng.uniform([xmin + 0.3, ymin + 0.3], [xmax - 0.3, ymax - 0.3])
        people.append(_walk(rng, p, rng.uniform(0, 2 * math.pi), rng.uniform(0.5, 1.5),
                            k_end, turn=0.25, stop_p=0.04, stop_s=(1.0, 4.0)))
    for k in range(k_end):
        for _ in range(rng.poisson(rate * LEG)):
            p, base = _entry(rng)
            people.append(_walk(rng, p, base + rng.uniform(-1.0, 1.0), rng.uniform(0.5, 1.5),
                                k_end, turn=0.25, stop_p=0.04, stop_s=(1.0, 4.0), k0=k))
    return people


def _group(rng, p, heading, size, k0, k_end, flow_axis_heading):
    """``size`` people abreast (0.7 m apart, perpendicular to the heading) sharing one walk."""
    _, centre = _walk(rng, p, heading, rng.uniform(0.8, 1.3), k_end, turn=0.08,
                      stop_p=0.015, stop_s=(1.0, 3.0), pull=flow_axis_heading, k0=k0)
    d = np.diff(centre, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    moving = np.hypot(d[:, 0], d[:, 1]) > 0
    # heading per step: of the leg ahead, the last moving one while standing
    head = np.empty(len(centre))
    last = heading
    for i in range(len(d)):
        if moving[i]:
            last = ang[i]
        head[i] = last
    head[-1] = last
    normal = np.column_stack([-np.sin(head), np.cos(head)])
    out = []
    for j in range(size):
        off = (j - (size - 1) / 2) * 0.7 + rng.normal(0, 0.05)
        xy = centre + off * normal + rng.normal(0, 0.03, size=centre.shape)
        out.append((k0, xy))
    return out


def _groups_crowd(rng, k_end, n0=20, rate=1.6):
    people = []
    xmin, ymin, xmax, ymax = WORLD

    def heading_for(axis_rng):
        return 0 if axis_rng.random() < 0.75 else 1

    for _ in range(n0):
        axis = heading_for(rng)
        base = (0.0 if rng.random() < 0.5 else math.pi) if axis == 0 else \
            (math.pi / 2 if rng.random() < 0.5 else -math.pi / 2)
        p = rng.uniform([xmin + 0.5, ymin + 1.0], [xmax - 0.5, ymax - 1.0])
        people += _group(rng, p, base, int(rng.choice([2, 3, 3, 4])), 0, k_end, base)
    for k in range(k_end):
        for _ in range(rng.poisson(rate * LEG)):
            axis = heading_for(rng)
            p, base = _entry(rng, axis)
            people += _group(rng, p, base, int(rng.choice([2, 3, 3, 4])), k, k_end, base)
    return people


def _counterflow_crowd(rng, k_end, rate=2.5):
    """Two streams along x: +x in the band y in [1, 10], -x in [5, 14]."""
    xmin, ymin, xmax, ymax = WORLD
    people = []
    bands = {0: (1.0, 10.0), 1: (5.0, 14.0)}

    def speed():
        return float(np.clip(rng.normal(1.25, 0.2), 0.7, 1.8))

    # already there at t = 0: spread over the whole length
    for stream in (0, 1):
        base = 0.0 if stream == 0 else math.pi
        lo, hi = bands[stream]
        for _ in range(int(rate * (xmax - xmin) / 1.25)):
            p = np.array([rng.uniform(xmin, xmax), rng.uniform(lo, hi)])
            people.append(_walk(rng, p, base, speed(), k_end, turn=0.05, stop_p=0.005,
                                stop_s=(1.0, 2.0), pull=base))
    for k in range(k_end):
        for stream in (0, 1):
            base = 0.0 if stream == 0 else math.pi
            lo, hi = bands[stream]
            for _ in range(rng.poisson(rate * LEG)):
                x = xmin - OUT + 0.01 if stream == 0 else xmax + OUT - 0.01
                p = np.array([x, rng.uniform(lo, hi)])
                people.append(_walk(rng, p, base, speed(), k_end, turn=0.05, stop_p=0.005,
                                    stop_s=(1.0, 2.0), pull=base, k0=k))
    return people


_MAKERS = {"random": _random_crowd, "groups": _groups_crowd, "counterflow": _counterflow_crowd}


def _obstacles(people, k_from: int, k_to: int) -> list[dict]:
    """The people's steps in ``[k_from, k_to]`` as moving obstacles (scene time 0 at
    ``k_from``)."""
    obs = []
    for k0, xy in people:
        k1 = k0 + len(xy) - 1
        a, b = max(k0, k_from), min(k1, k_to)
        if b - a < 1:
            continue
        pts = xy[a - k0:b - k0 + 1]
        v = np.diff(pts, axis=0) / LEG
        ob = {"shape": _SHAPE, "start": [float(pts[0, 0]), float(pts[0, 1])],
              "appear": round((a - k_from) * LEG, 9),
              "legs": [{"velocity": [float(vx), float(vy)], "duration": LEG} for vx, vy in v]}
        if k1 <= k_to:                          # it left the world (or its walk ended)
            ob["disappear"] = round((k1 - k_from) * LEG, 9)
        obs.append(ob)
    return obs


def _people_at_once(scn, t_end: float = 30.0) -> tuple[int, int]:
    """(min, max) number of moving obstacles present over [0, t_end], sampled every 0.4 s."""
    ts = np.arange(0.0, t_end + 1e-9, LEG)
    obs = scn.dynamic_obstacles
    app = np.array([o.appear for o in obs])
    dis = np.array([np.inf if o.disappear is None else o.disappear for o in obs])
    n = ((app[None, :] <= ts[:, None] + 1e-9) & (dis[None, :] > ts[:, None] + 1e-9)).sum(1)
    return int(n.min()), int(n.max())


def _robot_pair(rng, direction: str, world, inset: float) -> tuple[list, list]:
    """Start and goal going ``along`` x (between the x edges) or ``across`` (y edges), either
    way, ``inset`` inside the world, at random offsets."""
    xmin, ymin, xmax, ymax = world
    if direction == "along":
        lo, hi = ymin + 2.0, ymax - 2.0
        a = [xmin + inset, float(rng.uniform(lo, hi))]
        b = [xmax - inset, float(rng.uniform(lo, hi))]
    else:
        lo, hi = xmin + 2.0, xmax - 2.0
        a = [float(rng.uniform(lo, hi)), ymin + inset]
        b = [float(rng.uniform(lo, hi)), ymax - inset]
    return (a, b) if rng.random() < 0.5 else (b, a)


def _base_dict(world, start, goal, name: str, threshold) -> dict:
    return {"version": 1, "name": name, "world": list(world), "margin": MARGIN,
            "enlarge": "offset", "robot": {"start": start, "goal": goal, **ROBOT},
            "planner": {"method": "exact",
                        "dynamic": {"timeout_s": TIMEOUT, "crowd": threshold}}}


# --------------------------------------------------------------------------------------
# scene specs


def scene_specs(runs: int, seed: int, threshold=CROWD) -> list[dict]:
    """The scenes: ``runs`` per family (a spec is plain data; :func:`make_scene` builds it),
    with ``planner.dynamic.crowd: threshold``."""
    specs = []
    fam_code = {f: i for i, f in enumerate(FAMILIES)}
    for fam in FAMILIES:
        for i in range(runs):
            crowd = i // SCENES_PER_CROWD
            j = i % SCENES_PER_CROWD
            direction = "along" if i % 2 == 0 else "across"
            pair_rng = np.random.default_rng([seed, fam_code[fam], crowd, j, 7])
            if fam == "zara":
                t0 = (i * ZARA_STEP) % (360.0 - 60.0)
                world = _zara_world()
                start, goal = _robot_pair(pair_rng, direction, world, 0.0)
                specs.append({"family": fam, "crowd": "zara01", "t0": t0,
                              "direction": direction, "start": start, "goal": goal,
                              "name": f"zara-{i:02d}", "threshold": threshold})
            else:
                t0 = 10.0 + 12.0 * j
                start, goal = _robot_pair(pair_rng, direction, WORLD, INSET)
                specs.append({"family": fam, "crowd": crowd, "seed": seed, "t0": t0,
                              "direction": direction, "start": start, "goal": goal,
                              "name": f"{fam}-s{seed}-c{crowd}-t{t0:g}-{direction}",
                              "threshold": threshold})
    return specs


_CACHE: dict = {}


def _zara():
    if "zara" not in _CACHE:
        _CACHE["zara"] = load_crowd("zara01")
    return _CACHE["zara"]


def _zara_world():
    c = _zara()
    lo, hi = c.xy.min(axis=0), c.xy.max(axis=0)
    return [round(float(lo[0]) - 1.0, 6), round(float(lo[1]) - 1.0, 6),
            round(float(hi[0]) + 1.0, 6), round(float(hi[1]) + 1.0, 6)]


def _people(fam: str, seed: int, crowd: int):
    key = (fam, seed, crowd)
    if key not in _CACHE:
        if len(_CACHE) > 8:
            _CACHE.clear()
        rng = np.random.default_rng([seed, FAMILIES.index(fam), crowd])
        k_end = int(round((10.0 + 12.0 * SCENES_PER_CROWD + HORIZON) / LEG))
        _CACHE[key] = _MAKERS[fam](rng, k_end)
    return _CACHE[key]


def make_scene(spec: dict):
    """The scenario of a spec (see :func:`scene_specs`)."""
    if spec["family"] == "zara":
        c = _zara()
        t0 = spec["t0"]
        t1 = min(t0 + HORIZON, c.span[1])
        template = scenario_from_dict(_base_dict(_zara_world(), spec["start"], spec["goal"],
                                                 spec["name"], spec["threshold"]))
        return crowd_scenario(c, t_from=t0, t_to=t1, template=template, radius=RADIUS,
                              sides=SIDES, name=spec["name"])
    people = _people(spec["family"], spec["seed"], spec["crowd"])
    k_from = int(round(spec["t0"] / LEG))
    k_to = k_from + int(round(HORIZON / LEG))
    data = _base_dict(WORLD, spec["start"], spec["goal"], spec["name"], spec["threshold"])
    data["dynamic_obstacles"] = _obstacles(people, k_from, k_to)
    return scenario_from_dict(data, source=spec["name"])


# --------------------------------------------------------------------------------------
# runs


def run_one(scn, strategy: str) -> dict:
    """One run and its row."""
    c0 = time.perf_counter()
    run = gwac.simulate(scn, method="exact", strategy=strategy)
    total = time.perf_counter() - c0
    start = np.asarray(scn.robot.start, float)
    goal = np.asarray(scn.robot.goal, float)
    straight = float(np.hypot(*(goal - start))) / float(scn.robot.speed)
    rep = run.audit
    d = np.asarray(run.decision_times_s, float) * 1e3
    kinds = Counter(str(e["kind"]) for e in run.events)
    reached = run.status == "reached"
    avoid = rep.avoidable
    return {
        "strategy": strategy, "status": str(run.status), "reason": run.reason,
        "reached": bool(reached),
        "arrival_s": run.arrival_time_s, "straight_s": straight,
        "ratio": (run.arrival_time_s / straight) if reached and straight > 0 else None,
        "avoidable": len(avoid), "unavoidable": len(rep.unavoidable),
        "avoidable_first": ({k: avoid[0].get(k) for k in ("t", "what", "index", "depth",
                                                          "clearance")} if avoid else None),
        "max_depth": max((float(v.get("depth") or 0.0) for v in avoid), default=0.0),
        "min_clearance": (float(rep.min_clearance) if math.isfinite(rep.min_clearance)
                          else None),
        "decisions": len(d),
        "decision_median_ms": float(np.median(d)) if len(d) else None,
        "decision_p99_ms": float(np.percentile(d, 99)) if len(d) else None,
        "decision_ms": d.tolist(),
        "wall_s": float(run.wall_time_s), "simulate_s": total,
        "end_t": float(run.trajectory[-1, 0]),
        "events": {k: int(kinds.get(k, 0)) for k in EVENT_KINDS},
        "total_wait_s": float(run.total_wait_s), "distance_m": float(run.distance_m),
        "last_events": [_short(e) for e in run.events[-6:]],
        "events_at_violation": ([_short(e) for e in run.events
                                 if avoid[0]["t"] - 2.0 <= e["t"] <= avoid[0]["t"] + 0.1
                                 and e["kind"] != "detect"][-8:] if avoid else []),
    }


def _short(e: dict) -> str:
    s = f"{e['t']:.1f} {e['kind']}"
    for k in ("obstacle", "duration", "speed", "clearance", "reason"):
        if k in e and e[k] is not None:
            v = e[k]
            s += f" {k}={v:.2f}" if isinstance(v, float) else f" {k}={v}"
    return s


# --------------------------------------------------------------------------------------
# summary


def _pct(x, q):
    return float(np.percentile(x, q)) if len(x) else float("nan")


def summarize(rows: list[dict]) -> dict:
    """Aggregates of a set of rows (one strategy, one family or all)."""
    n = len(rows)
    reached = [r for r in rows if r["reached"]]
    ratios = np.array([r["ratio"] for r in reached if r["ratio"] is not None])
    clear = np.array([r["min_clearance"] for r in rows if r["min_clearance"] is not None])
    dms = np.concatenate([np.asarray(r["decision_ms"]) for r in rows]) if rows else []
    ev = Counter()
    for r in rows:
        ev.update(r["events"])
    return {
        "runs": n,
        "reached_pct": 100.0 * len(reached) / n if n else float("nan"),
        "avoidable_runs": sum(1 for r in rows if r["avoidable"]),
        "avoidable": sum(r["avoidable"] for r in rows),
        "unavoidable": sum(r["unavoidable"] for r in rows),
        "ratio_median": float(np.median(ratios)) if len(ratios) else float("nan"),
        "ratio_p95": _pct(ratios, 95),
        "clearance_median": float(np.median(clear)) if len(clear) else float("nan"),
        "clearance_min": float(clear.min()) if len(clear) else float("nan"),
        "decision_median_ms": float(np.median(dms)) if len(dms) else float("nan"),
        "decision_p99_ms": _pct(dms, 99),
        "simulate_median_s": float(np.median([r["simulate_s"] for r in rows])) if n else 0,
        "loop_median_s": float(np.median([r["wall_s"] for r in rows])) if n else 0,
        "events": {k: int(ev.get(k, 0)) for k in EVENT_KINDS},
    }


def table(rows: list[dict], strategies: list[str]) -> str:
    head = ("| strategy | family | runs | people | reached | avoidable (runs / viol.) | "
            "unavoid. | arrival ratio med / p95 | min clear. med / min (m) | "
            "decision med / p99 (ms) | s per run (simulate / loop) | evade / replan / wait |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for s in strategies:
        for fam in (*FAMILIES, "all"):
            sel = [r for r in rows if r["strategy"] == s and (fam == "all" or
                                                              r["family"] == fam)]
            if not sel:
                continue
            a = summarize(sel)
            pmin = np.median([r["people_min"] for r in sel])
            pmax = np.median([r["people_max"] for r in sel])
            e = a["events"]
            lines.append(
                f"| {s} | {fam} | {a['runs']} | {pmin:.0f}-{pmax:.0f} | "
                f"{a['reached_pct']:.1f} % | {a['avoidable_runs']} / {a['avoidable']} | "
                f"{a['unavoidable']} | {a['ratio_median']:.3f} / {a['ratio_p95']:.3f} | "
                f"{a['clearance_median']:.3f} / {a['clearance_min']:.3f} | "
                f"{a['decision_median_ms']:.2f} / {a['decision_p99_ms']:.1f} | "
                f"{a['simulate_median_s']:.2f} / {a['loop_median_s']:.2f} | "
                f"{e['evade']} / {e['replan']} / {e['wait']} |")
    return "\n".join(lines)


def split_table(rows: list[dict], strategies: list[str]) -> str:
    """Along the flow and across it (all families), per strategy."""
    lines = ["| strategy | robot | runs | reached | avoidable runs | arrival ratio med / p95 |",
             "|---|---|---|---|---|---|"]
    for s in strategies:
        for direction in ("along", "across"):
            sel = [r for r in rows if r["strategy"] == s and r["direction"] == direction]
            if not sel:
                continue
            a = summarize(sel)
            lines.append(f"| {s} | {direction} | {a['runs']} | {a['reached_pct']:.1f} % | "
                         f"{a['avoidable_runs']} | {a['ratio_median']:.3f} / "
                         f"{a['ratio_p95']:.3f} |")
    return "\n".join(lines)


def targets(rows: list[dict], strategies: list[str]) -> str:
    agg = {s: summarize([r for r in rows if r["strategy"] == s]) for s in strategies}
    g = agg.get("gwac")
    out = ["| target | " + " | ".join(strategies) + " | gwac meets it |",
           "|---|" + "---|" * len(strategies) + "---|"]
    if g is None:
        return ""

    def row(label, key, fmt, ok):
        vals = " | ".join(fmt(agg[s][key]) for s in strategies)
        out.append(f"| {label} | {vals} | {'yes' if ok else 'NO'} |")

    row("0 avoidable collisions (violations)", "avoidable", str, g["avoidable"] == 0)
    row(">= 98 % reached", "reached_pct", lambda v: f"{v:.1f} %", g["reached_pct"] >= 98.0)
    row("median arrival <= 1.15 x straight-line", "ratio_median", lambda v: f"{v:.3f}",
        g["ratio_median"] <= 1.15)
    v = agg.get("vo")
    if v is not None:
        out.append(f"| not worse than vo: reached % | {g['reached_pct']:.1f} % | "
                   f"{v['reached_pct']:.1f} % | "
                   f"{'yes' if g['reached_pct'] >= v['reached_pct'] else 'NO'} |")
        out.append(f"| not worse than vo: avoidable collisions | {g['avoidable']} | "
                   f"{v['avoidable']} | {'yes' if g['avoidable'] <= v['avoidable'] else 'NO'} |")
        out.append(f"| not worse than vo: median arrival ratio | {g['ratio_median']:.3f} | "
                   f"{v['ratio_median']:.3f} | "
                   f"{'yes' if g['ratio_median'] <= v['ratio_median'] else 'NO'} |")
    return "\n".join(out)


def worst(rows: list[dict], strategy: str = "gwac", other: str = "vo") -> dict[str, list]:
    """The worst runs of ``strategy``, by kind: ``not_reached`` (all), ``avoidable`` (reached
    runs with an avoidable violation, deepest first), ``slow`` (reached and clean, largest
    arrival ratio first), ``zara`` (its largest ratio). Within a kind, scenes that ``other``
    did well come first (reached without an avoidable violation)."""
    sel = [r for r in rows if r["strategy"] == strategy]
    fine = {r["name"] for r in rows if r["strategy"] == other and r["reached"]
            and not r["avoidable"]}

    def key(r, value):
        return (r["name"] not in fine, -value)

    return {
        "not_reached": sorted((r for r in sel if not r["reached"]),
                              key=lambda r: key(r, r["avoidable"])),
        "avoidable": sorted((r for r in sel if r["reached"] and r["avoidable"]),
                            key=lambda r: key(r, r["max_depth"])),
        "slow": sorted((r for r in sel if r["reached"] and not r["avoidable"]),
                       key=lambda r: key(r, r["ratio"] or 0)),
        "zara": sorted((r for r in sel if r["family"] == "zara" and r["reached"]),
                       key=lambda r: -(r["ratio"] or 0)),
    }


#: how many of each kind of worst run to print, and to save with ``--save-worst``
WORST_PRINT = {"not_reached": 6, "avoidable": 4, "slow": 3, "zara": 1}
WORST_SAVE = {"not_reached": 2, "avoidable": 1, "slow": 1, "zara": 1}


def _describe(r: dict) -> str:
    ratio = f"{r['ratio']:.2f}" if r["ratio"] is not None else "-"
    first = r["avoidable_first"]
    viol = (f", first at t = {first['t']:.2f} s obstacle {first['index']} depth "
            f"{first['depth']:.3f} m" if first else "")
    text = (f"- {r['name']} ({r['strategy']}): {r['status']}, ratio {ratio}, avoidable "
            f"{r['avoidable']}{viol}, unavoidable {r['unavoidable']}; waited "
            f"{r['total_wait_s']:.1f} s, drove {r['distance_m']:.1f} m (straight "
            f"{r['straight_s'] * ROBOT['speed']:.1f} m); events {r['events']}"
            f"{'; ' + r['reason'] if r['reason'] else ''}\n"
            f"    last events: {' | '.join(r['last_events'])}")
    if r["events_at_violation"]:
        text += ("\n    before the first avoidable violation: "
                 + " | ".join(r["events_at_violation"]))
    return text


def report(rows: list[dict], strategies: list[str], header: str) -> None:
    """Print the tables and the worst runs of ``rows``."""
    print(header + "\n")
    print(table(rows, strategies))
    print()
    print(split_table(rows, strategies))
    print()
    print(targets(rows, strategies))
    if "gwac" not in strategies:
        return
    w = worst(rows, "gwac", "vo" if "vo" in strategies else "gwac")
    counts = ", ".join(f"{k} {len(v)}" for k, v in w.items() if k != "zara")
    print(f"\n## worst gwac runs ({counts})\n")
    shown = set()
    for kind, n in WORST_PRINT.items():
        for r in [r for r in w[kind] if r["name"] not in shown][:n]:
            shown.add(r["name"])
            other = next((o for o in rows if o["name"] == r["name"]
                          and o["strategy"] != "gwac"), None)
            print(_describe(r))
            if other is not None:
                ratio = f"{other['ratio']:.2f}" if other["ratio"] is not None else "-"
                print(f"    {other['strategy']} on the same scene: {other['status']}, ratio "
                      f"{ratio}, avoidable {other['avoidable']}")


def source_digest() -> str:
    """A short digest of the imported gwac package's Python sources (which tree ran)."""
    import hashlib

    root = Path(gwac.__file__).parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


def crowd_value(text: str):
    """``--crowd``: an integer >= 1 or ``never`` (the scenario format's rule)."""
    from gwac.scenario.models import crowd_threshold

    try:
        return "never" if text == "never" else crowd_threshold(int(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1 or never, got {text!r}") \
            from exc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=12, help="scenes per family (default 12)")
    ap.add_argument("--quick", action="store_true", help="2 scenes per family")
    ap.add_argument("--strategies", default="gwac,gwac-steer,vo",
                    help="comma-separated strategies (default gwac,gwac-steer,vo)")
    ap.add_argument("--families", default=",".join(FAMILIES),
                    help=f"comma-separated scene families (default {','.join(FAMILIES)})")
    ap.add_argument("--seed", type=int, default=0, help="base seed of the scenes (default 0)")
    ap.add_argument("--json", metavar="OUT", help="write every per-run row to OUT")
    ap.add_argument("--save-worst", metavar="DIR",
                    help="write the scenes of the worst gwac runs to DIR (JSON)")
    ap.add_argument("--crowd", metavar="N", default=CROWD, type=crowd_value,
                    help=f"planner.dynamic.crowd of every scene: an integer >= 1 or never "
                         f"(default {CROWD})")
    ap.add_argument("--report", metavar="ROWS",
                    help="print the tables of a --json file again (no runs)")
    args = ap.parse_args(argv)
    threshold = args.crowd
    runs = 2 if args.quick else args.runs
    strategies = [s for s in args.strategies.split(",") if s]
    if args.report:
        rows = json.loads(Path(args.report).read_text())
        strategies = [s for s in strategies if any(r["strategy"] == s for r in rows)]
        report(rows, strategies, f"## crowds: {args.report}")
        return 0
    fams = [f for f in args.families.split(",") if f]
    specs = [s for s in scene_specs(runs, args.seed, threshold) if s["family"] in fams]
    digest = source_digest()                  # the tree as imported (before the runs)
    # compile / load the kernels outside the measurement
    warm = make_scene(specs[0])
    for s in strategies:
        gwac.simulate(warm, method="exact", strategy=s)
    rows = []
    c0 = time.perf_counter()
    for i, spec in enumerate(specs):
        scn = make_scene(spec)
        pmin, pmax = _people_at_once(scn)
        for s in strategies:
            r = run_one(scn, s)
            r.update({k: spec[k] for k in ("family", "name", "t0", "direction", "start",
                                           "goal")})
            r.update({"crowd": spec.get("crowd"), "seed": spec.get("seed"),
                      "obstacles": len(scn.dynamic_obstacles), "people_min": pmin,
                      "people_max": pmax})
            rows.append(r)
            print(f"[{i + 1}/{len(specs)} {time.perf_counter() - c0:6.0f} s] {spec['name']} "
                  f"{s}: {r['status']} ratio={r['ratio'] or float('nan'):.2f} "
                  f"avoid={r['avoidable']} unavoid={r['unavoidable']} "
                  f"clear={r['min_clearance'] if r['min_clearance'] is not None else 'inf'} "
                  f"people={pmin}-{pmax} {r['simulate_s']:.1f} s", file=sys.stderr, flush=True)
    header = (f"## crowds: {runs} scenes per family, strategies {', '.join(strategies)}, "
              f"seed {args.seed}, timeout {TIMEOUT:g} s, crowd {threshold} "
              f"({time.perf_counter() - c0:.0f} s; "
              f"gwac {gwac.__version__}, sources {digest})")
    report(rows, strategies, header)
    if args.save_worst and "gwac" in strategies:
        out = Path(args.save_worst)
        out.mkdir(parents=True, exist_ok=True)
        spec_of = {s["name"]: s for s in specs}
        w = worst(rows, "gwac", "vo" if "vo" in strategies else "gwac")
        saved = []
        for kind, n in WORST_SAVE.items():
            for r in w[kind][:n]:
                if r["name"] in saved:
                    continue
                path = out / f"{r['name']}.json"
                path.write_text(json.dumps(scenario_to_dict(make_scene(spec_of[r["name"]]))))
                saved.append(r["name"])
                print(f"saved {path} ({kind})", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
