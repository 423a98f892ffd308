"""Hindsight check of avoidable violations: could a robot that knew the future have kept clear?

Issue 11 counts a contact as *unavoidable* only when the person appeared with the robot
already inside the margin; every other one is avoidable and counts against the target of 0.
This script asks, for each avoidable violation of a run, a stricter question in hindsight:
from where the robot actually was at an earlier time ``T``, does **any** motion within the
robot's speed limit keep it out of every margin from ``T`` until shortly after the contact
(``t_v + --after``), knowing exactly how every person will move (the scene's ground truth)?

The answer is computed on a grid, twice.

**Certain doom** (a liberal check: every approximation adds room, so when even this grid
robot has nowhere to go, no real robot had):

* a grid cell (``--cell`` m, default 0.005) counts as free at an instant unless its whole
  square is closer than ``margin - tol`` to a person (its centre is closer than that minus
  half the cell's diagonal), and unless it is out of the world by more than that;
* the robot may move from a cell to every cell whose centre is within ``max_speed * dt``
  plus a cell diagonal, every ``dt`` (``--dt-liberal``, default 0.1 s);
* people are checked at those instants only (not in between); a person whose margin holds
  the robot at ``T`` is left out (that contact may be the unavoidable one, going on), and so
  is one who appears later somewhere the robot may be then.

**Certain escape** (a conservative check: every approximation takes room away): the robot
moves straight between cell centres, at most ``max_speed`` fast, in steps of at most
``--dt-strict`` (default 0.02 s); a centre counts as free only with enough to spare over the
margin to keep it between the checks (a Lipschitz bound), and the first move, from where the
robot really is, is checked exactly. When this grid robot keeps clear, a real one could
have: the violation was **escapable** from ``T``.

"Doomed" means that some avoidable contact (with anyone) comes by ``t_v + --after``;
"escapable" that a motion keeps clear of everyone until then (not that no contact follows).
For each violation the script goes back from the contact in sensing periods (at most
``--back`` s): the earliest ``T`` from which it was doomed (the *point of no return*; at the
run's start, no robot could have avoided it), and the latest ``T`` from which it was
escapable. A robot that starts within the margin of someone (at ``T``) gives no certain
escape from there, and the liberal check leaves that person out: such cases (contacts in a
run's first decision) stay undecided.

Usage::

    .venv/bin/python benchmarks/crowds.py --runs 48 --strategies gwac,vo --json rows.json
    .venv/bin/python benchmarks/crowd_hindsight.py rows.json [--strategy gwac] [--json out.json]

The same for the paper-like env1/env2 scenes, from the rows of ``benchmarks/env_scan.py``
(their static obstacles are walls: the enlarged polygons the robot plans with; its worlds
are larger and its robots faster, so a coarser cell keeps the grids small)::

    .venv/bin/python benchmarks/env_scan.py --seeds 5000 15000 --json env.json
    .venv/bin/python benchmarks/crowd_hindsight.py env.json --env --cell 0.05 --back 4

It re-runs each run with avoidable violations (its scene rebuilt by ``benchmarks/crowds.py``
from the row, with ``--crowd``'s threshold; with ``--env`` generated as ``gwac generate --like
KIND --seed S``) and stops if a run's violations are not the row's: it must use the same
source tree and settings as the rows.

The conservative grid robot moves at most ``max_speed * --dt-strict`` per step, and a move
of exactly that (two cells along an axis) is not taken: with cells coarser than a quarter of
that it can hardly move off a wall (with ``--env``), and more violations stay "escapable only
from an earlier decision" or undecided than a finer grid gives (certain escapes stay
certain).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parent))

import crowds  # noqa: E402  (the benchmark's scenes)

import gwac  # noqa: E402
from gwac.geometry.convex import distance_to_convex as _dist_to_convex  # noqa: E402
from gwac.geometry.polygons import tolerance  # noqa: E402
from gwac.scenario.motion import track_of  # noqa: E402


def _convex(poly: np.ndarray) -> bool:
    """Whether the polygon's vertices turn one way only (convex, either orientation)."""
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    return bool((cross >= -1e-12).all() or (cross <= 1e-12).all())


def _dist_any(P: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distances of the points ``P`` from the polygon ``poly`` (0 inside; any polygon)."""
    import shapely

    return shapely.distance(shapely.points(P), shapely.Polygon(poly))


def _clear_near(world, X, Y, polys, need: float, dist) -> None:
    """Clear the cells of ``world`` whose centre is nearer than ``need`` to one of ``polys``
    (``dist(points, poly)``), testing only the centres within ``need`` of its bounding box."""
    if not polys:
        return
    pts = np.column_stack([X.ravel(), Y.ravel()])
    for poly in polys:
        lo, hi = poly.min(axis=0) - need, poly.max(axis=0) + need
        sel = np.flatnonzero((pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0]) &
                             (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1]))
        if len(sel):
            world.ravel()[sel[dist(pts[sel], poly) < need]] = False


class Hindsight:
    """The grid checks of one scene (see the module's docstring).

    Parameters
    ----------
    scn : Scenario
        The scene (its world, margin, robot's ``max_speed`` and people).
    cell : float
        Grid cell, m.
    dt_liberal, dt_strict : float
        Time steps of the liberal and the conservative check, s (the liberal check's slack
        per step is a cell's diagonal, the conservative one's is proportional to its step).
    walls : list of array_like, optional
        Polygons the robot keeps out of (it may touch them) instead of keeping the margin
        from the static obstacles: the robot's own model of them, the enlarged obstacles
        (``gwac.online.context.prepare(scn).polygons``), which in ``bbox`` mode are larger
        than the margin round them. The liberal check leaves them out; the conservative one
        frees a cell centre only ``tol`` plus half a step at top speed outside them, and
        checks its first move exactly (``segments_free``, as the planner does).
    """

    def __init__(self, scn, cell: float = 0.005, dt_liberal: float = 0.1,
                 dt_strict: float = 0.02, walls=None):
        self.scn = scn
        self.cell = float(cell)
        self.dts = {True: float(dt_liberal), False: float(dt_strict)}
        self.vmax = float(scn.robot.max_speed)
        self.tol = tolerance(scn.world)
        self.h = self.cell * math.sqrt(2.0) / 2.0
        self.tracks = [track_of(o) for o in scn.dynamic_obstacles]
        self.radius = np.array([float(np.max(np.hypot(*np.asarray(o.shape, float).T)))
                                for o in scn.dynamic_obstacles])
        self.vp = max((math.hypot(*leg.velocity) for o in scn.dynamic_obstacles
                       for leg in o.legs), default=0.0)
        self.walls = None if walls is None else [np.asarray(p, float) for p in walls]
        self.statics = [] if walls is not None else [np.asarray(p, float)
                                                      for p in scn.static_obstacles]
        for poly in [*(np.asarray(o.shape, float) for o in scn.dynamic_obstacles),
                     *self.statics]:
            if not _convex(poly):
                raise ValueError("crowd_hindsight measures distances to convex shapes only")

    @staticmethod
    def _grow(reach: np.ndarray, r: float, liberal: bool) -> np.ndarray:
        """The cells whose centres are within ``r`` cells of a centre of ``reach`` (a
        distance transform of the window around it, so the cost does not grow with ``r``;
        rounding taken towards more room when ``liberal``, less otherwise)."""
        ys, xs = np.nonzero(reach)
        k = int(math.ceil(r)) + 1
        j0, i0 = max(ys.min() - k, 0), max(xs.min() - k, 0)
        j1, i1 = min(ys.max() + k + 1, reach.shape[0]), min(xs.max() + k + 1, reach.shape[1])
        out = np.zeros_like(reach)
        lim = r + 1e-9 if liberal else r - 1e-9
        out[j0:j1, i0:i1] = ndimage.distance_transform_edt(~reach[j0:j1, i0:i1]) <= lim
        return out

    def escape_ends(self, pos0, T0: float, T1: float, liberal: bool,
                    keep: list | None = None) -> float | None:
        """The first instant at which the grid robot starting at ``pos0`` at ``T0`` has no
        free cell left before ``T1``; None when it keeps one until ``T1``. ``keep``, a list,
        receives ``(X, Y, times, reach sets)`` for :meth:`escape_path`.

        ``liberal``: every approximation adds room (a returned time is certain: no robot
        escapes). Otherwise every approximation takes room away (None is then certain: that
        robot escapes): the robot moves straight between cell centres, at most
        ``max_speed * dt`` per step. Its distance to a person changes by at most
        ``L = max_speed + fastest person`` m/s, so over a step it stays at least the mean of
        the two ends' distances minus ``L * dt / 2``; a centre counts as free only with
        ``L * dt / 2`` to spare over the margin (``L * dt`` for a person who appears or
        vanishes within the step, for whom one end is unchecked), and in the first step
        with what the robot's actual distance at ``T0`` leaves."""
        pos0 = np.asarray(pos0, float)
        steps = max(1, int(math.ceil((T1 - T0) / self.dts[liberal] - 1e-9)))
        dt = (T1 - T0) / steps  # equal steps, none longer than asked
        step_r = self.vmax * dt + (2.0 * self.h if liberal else 0.0)
        R = steps * step_r + 2.0 * self.cell  # all it can reach
        n = int(math.ceil(R / self.cell))
        ax = np.arange(-n, n + 1) * self.cell
        X, Y = np.meshgrid(pos0[0] + ax, pos0[1] + ax)         # [iy, ix]
        if liberal:   # blocked only when the whole cell is inside a margin
            need, pad = self.scn.margin - self.tol - self.h, self.h + self.tol
        else:         # free only when the centre has room to spare for a whole step
            need, pad = self.scn.margin + self.tol + 0.5 * (self.vmax + self.vp) * dt, 0.0
            d0 = [_dist_to_convex(pos0[None, :], tr.polygon(T0))[0]
                  for tr in self.tracks if tr.exists(T0)]
            if min(d0, default=math.inf) < self.scn.margin + self.tol:
                return T0  # in a margin already: no certain escape from here
        x0, y0, x1, y1 = self.scn.world
        world = (X >= x0 - pad) & (X <= x1 + pad) & (Y >= y0 - pad) & (Y <= y1 + pad)
        # static obstacles do not move: once
        _clear_near(world, X, Y, self.statics, need, _dist_to_convex)
        if self.walls and not liberal:
            # a straight move between two centres this far out of the walls (at most
            # ``2 (need - tol)`` apart) stays ``tol`` outside them
            _clear_near(world, X, Y, self.walls, self.tol + 0.5 * self.vmax * dt, _dist_any)
        reach = np.zeros_like(world)
        reach[n, n] = True
        people = list(range(len(self.tracks)))
        pending = []
        if liberal:
            # a person whose margin holds the robot at T0 is left out (that contact may be
            # the unavoidable one, going on); one that appears later waits for its appearance
            people = [i for i in people if self.tracks[i].appear <= T0 and not (
                self.tracks[i].exists(T0) and _dist_to_convex(
                    pos0[None, :], self.tracks[i].polygon(T0))[0] < self.scn.margin)]
            pending = [i for i in range(len(self.tracks)) if T0 < self.tracks[i].appear <= T1]
        if keep is not None:
            keep[:] = [X, Y, [T0], [reach.copy()], step_r / self.cell]
        for k in range(1, steps + 1):
            t = T1 if k == steps else T0 + k * dt
            reach = self._grow(reach, step_r / self.cell, liberal) & world
            # those that appeared since the last step: left out when they may have appeared
            # with the robot in their margin (somewhere it can be then), else counted
            for i in [i for i in pending if self.tracks[i].appear <= t]:
                pending.remove(i)
                if not self._may_hold(reach, X, Y, self.tracks[i], self.radius[i]):
                    people.append(i)
            if k == 1 and not liberal:
                self._first_step(reach, X, Y, pos0, T0, t)
            self._block(reach, X, Y, pos0, R, t, need, people, None if liberal else dt)
            if keep is not None:
                keep[2].append(t)
                keep[3].append(reach.copy())
            if not reach.any():
                return t
        return None

    def escape_path(self, pos0, T0: float, T1: float) -> np.ndarray | None:
        """The conservative grid robot's way out, as trajectory rows ``[t, x, y]`` (None when
        it has none): backwards from a cell it can hold at ``T1``, each step to a cell of the
        step before within reach. For tests: the audit of this trajectory must find no
        violation."""
        keep: list = []
        if self.escape_ends(pos0, T0, T1, liberal=False, keep=keep) is not None:
            return None
        X, Y, times, sets, r = keep
        js, iis = np.nonzero(sets[-1])
        cur = (int(js[0]), int(iis[0]))
        rows = [[times[-1], X[cur], Y[cur]]]
        for k in range(len(sets) - 2, -1, -1):
            pj, pi = np.nonzero(sets[k])
            d = np.hypot(pj - cur[0], pi - cur[1])
            best = int(np.argmin(np.where(d <= r - 1e-9, d, np.inf)))
            cur = (int(pj[best]), int(pi[best]))
            rows.append([times[k], X[cur], Y[cur]])
        rows[-1][1:] = [float(pos0[0]), float(pos0[1])]  # the start, exactly
        return np.array(rows[::-1], dtype=float)

    def _may_hold(self, reach, X, Y, tr, rad) -> bool:
        """Whether a person appearing (``tr.appear``) may have a cell of ``reach`` (a superset
        of where the robot can be then) within its margin, by the cells' centres within
        ``margin`` plus half a diagonal."""
        t = tr.appear
        poly = tr.polygon(t)
        q = tr.position(t)
        r = rad + self.scn.margin + self.h
        sel = reach & (np.abs(X - q[0]) <= r) & (np.abs(Y - q[1]) <= r)
        if not sel.any():
            return False
        P = np.column_stack([X[sel], Y[sel]])
        return bool((_dist_to_convex(P, poly) < self.scn.margin + self.h).any())

    def _first_step(self, reach, X, Y, pos0, T0, t1):
        """Clear the cells of ``reach`` that the straight move from ``pos0`` (at ``T0``, to
        the cell's centre at ``t1``) does not reach with the margin kept from every person,
        exactly (shapely distances of the relative moves to the people's shapes)."""
        import shapely

        js, iis = np.nonzero(reach)
        C = np.column_stack([X[js, iis], Y[js, iis]])
        ok = np.ones(len(C), dtype=bool)
        span = t1 - T0
        need = self.scn.margin + self.tol
        for tr, rad in zip(self.tracks, self.radius, strict=True):
            a, b = max(T0, tr.appear), min(t1, tr.disappear)
            if a >= b or math.dist(tr.position(a), pos0) > (
                    rad + need + (self.vmax + self.vp) * span + 2.0 * self.cell):
                continue
            cuts = np.concatenate([[a], tr.breakpoints(a, b), [b]])
            shape = shapely.Polygon(np.asarray(tr.shape, float))
            for u, w in zip(cuts[:-1], cuts[1:], strict=True):
                ru = pos0 + (C - pos0) * ((u - T0) / span)
                rw = pos0 + (C - pos0) * ((w - T0) / span)
                A, B = ru - tr.position(u), rw - tr.position(w)
                lines = shapely.linestrings(np.stack([A, B], axis=1))
                ok &= shapely.distance(lines, shape) >= need
        if self.statics:  # the straight moves clear of the static obstacles too
            lines = shapely.linestrings(np.stack([np.broadcast_to(pos0, C.shape), C], axis=1))
            for poly in self.statics:
                ok &= shapely.distance(lines, shapely.Polygon(poly)) >= need
        if self.walls:  # and out of the walls, by the planner's own test (touching is out)
            from gwac.geometry.predicates import pack_polygons, segments_free

            ok &= segments_free(np.broadcast_to(pos0, C.shape), C, pack_polygons(self.walls),
                                self.tol)
        reach[js[~ok], iis[~ok]] = False

    def _block(self, reach, X, Y, pos0, R, t, need, people, dt=None):
        """Clear the cells of ``reach`` whose centre is nearer than ``need`` to one of the
        ``people`` (indices) at ``t``. With ``dt`` (the conservative check's step) the people
        who exist at any time within ``dt`` of ``t`` count, and one who does not exist
        throughout that window (it appears or vanishes in a step next to ``t``, perhaps
        living less than a step) needs ``margin + L * dt``, measured to where its track
        puts it at ``t``: the bound then holds from this end alone."""
        ys, xs = np.nonzero(reach)
        if not len(ys):
            return
        lo_x, hi_x, lo_y, hi_y = xs.min(), xs.max(), ys.min(), ys.max()
        for i in people:
            tr, rad = self.tracks[i], self.radius[i]
            need_i = need
            if dt is None:
                if not tr.exists(t):
                    continue
            else:
                if not (tr.appear < t + dt and tr.disappear > t - dt):
                    continue
                if tr.appear > t - dt or tr.disappear < t + dt:
                    need_i = self.scn.margin + self.tol + (self.vmax + self.vp) * dt
            q = tr.position(t)
            reach_r = rad + need_i
            if math.dist(q, pos0) > R + reach_r:
                continue
            i0 = max(lo_x, int(math.floor((q[0] - reach_r - X[0, 0]) / self.cell)))
            i1 = min(hi_x, int(math.ceil((q[0] + reach_r - X[0, 0]) / self.cell)))
            j0 = max(lo_y, int(math.floor((q[1] - reach_r - Y[0, 0]) / self.cell)))
            j1 = min(hi_y, int(math.ceil((q[1] + reach_r - Y[0, 0]) / self.cell)))
            if i0 > i1 or j0 > j1:
                continue
            sub = reach[j0:j1 + 1, i0:i1 + 1]
            if not sub.any():
                continue
            P = np.column_stack([X[j0:j1 + 1, i0:i1 + 1].ravel(),
                                 Y[j0:j1 + 1, i0:i1 + 1].ravel()])
            sub &= ~(_dist_to_convex(P, tr.polygon(t)) < need_i).reshape(sub.shape)


def verdict(hs: Hindsight, traj: np.ndarray, t_v: float, after: float, back: float,
            period: float) -> dict:
    """What hindsight says of the violation at ``t_v``, from the robot's actual places at the
    decision instants before it (multiples of ``period``, at most ``back`` s before), latest
    first.

    Returns ``{"last": T, "doomed_from": T or None, "from_start": bool, "escapable_from": T or
    None}``: the last decision instant before the contact; the earliest instant from which
    even the liberal grid robot could not keep clear until
    ``t_v + after`` (going back while that holds: certain doom from there on; None when it
    could from the last decision), whether that is the start, and the latest instant from
    which the conservative grid robot does keep clear (a certain escape; None when none
    does within ``back``).
    """
    T1 = t_v + after

    def at(T):
        return np.array([np.interp(T, traj[:, 0], traj[:, 1]),
                         np.interp(T, traj[:, 0], traj[:, 2])])

    last = max(0.0, period * math.floor((t_v - 1e-9) / period))
    instants = []
    T = last
    while True:
        instants.append(max(T, 0.0))
        T -= period
        if T < -1e-9 or t_v - T > back + 1e-9:
            break
    doomed = None
    for T in instants:
        if hs.escape_ends(at(T), T, T1, liberal=True) is None:
            break
        doomed = T
    escapable = None
    for T in instants:
        if doomed is not None and T >= doomed:
            continue  # certainly doomed from there
        if hs.escape_ends(at(T), T, T1, liberal=False) is None:
            escapable = T
            break
    return {"last": instants[0], "doomed_from": doomed, "from_start": doomed == 0.0,
            "escapable_from": escapable}


def summary(out: list[dict], st: dict) -> None:
    """Print the verdicts' table of the rows ``out`` (settings ``st``)."""
    n = len(out)
    start = sum(o["from_start"] for o in out)
    last = sum(o["escapable_from"] == o["last"] for o in out)
    earlier = [o for o in out
               if o["escapable_from"] is not None and o["escapable_from"] != o["last"]]
    lead = max((o["t"] - o["escapable_from"] for o in earlier), default=0.0)
    doomed_then = sum(o["doomed_from"] is not None for o in earlier)
    later = sum(o["doomed_from"] is not None and not o["from_start"]
                and o["escapable_from"] is None for o in out)
    undecided = sum(o["doomed_from"] is None and o["escapable_from"] is None for o in out)
    print(f"## hindsight: {st['strategy']}, {n} avoidable violations in {st['runs']} runs "
          f"(cell {st['cell']:g} m, dt {st['dt_liberal']:g} / {st['dt_strict']:g} s, clear until "
          f"{st['after']:g} s after the contact, up to {st['back']:g} s back; "
          f"{st['seconds']} s)\n")
    print("| verdict, knowing where everyone will walk | violations |\n|---|---|")
    print(f"| escapable from the robot's place at the last decision before the contact | {last} |")
    print(f"| escapable from its place at an earlier decision (at most {lead:.2f} s before; "
          f"{doomed_then} of them doomed later on) | {len(earlier)} |")
    print(f"| doomed from a later decision on, not escapable within {st['back']:g} s | {later} |")
    print(f"| doomed from the start: no robot could have avoided it | {start} |")
    print(f"| undecided (the grid cannot tell) | {undecided} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", help="rows JSON written by benchmarks/crowds.py --json (with --env: "
                    "by benchmarks/env_scan.py --json; with "
                    "--report: a JSON written by this script's --json)")
    ap.add_argument("--report", action="store_true",
                    help="print the table of a --json file of this script again")
    ap.add_argument("--strategy", default="gwac")
    ap.add_argument("--cell", type=float, default=0.005, help="grid cell, m")
    ap.add_argument("--dt-liberal", type=float, default=0.1,
                    help="time step of the liberal check (certain doom), s")
    ap.add_argument("--dt-strict", type=float, default=0.02,
                    help="time step of the conservative check (certain escape), s")
    ap.add_argument("--after", type=float, default=0.5,
                    help="seconds after the contact the robot must stay clear too")
    ap.add_argument("--back", type=float, default=3.0,
                    help="how far back (s) to look for the point of no return")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these scenes")
    ap.add_argument("--crowd", type=crowds.crowd_value, default=crowds.CROWD, metavar="N",
                    help="planner.dynamic.crowd of the rows' scenes (crowds.py --crowd)")
    ap.add_argument("--env", action="store_true",
                    help="the rows are benchmarks/env_scan.py --json's (generated env1/env2 "
                    "scenes, the gwac strategy); the enlarged static obstacles are walls")
    ap.add_argument("--json", help="write one row per violation here")
    a = ap.parse_args(argv)
    try:
        data = json.loads(Path(a.rows).read_text())
        if a.report:
            summary(data["rows"], data["settings"])
            return 0
        if a.env:
            rows = [{"name": k, "family": k.split("-")[0], "seed": int(k.split("-")[1]),
                     "avoidable": int(r["avoidable"])} for k, r in data.items()]
            a.strategy = "gwac"
        else:
            rows = [r for r in data if r["strategy"] == a.strategy]
    except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
        what = ("a --json file of this script" if a.report else
                "rows of env_scan.py --json" if a.env else "rows of crowds.py --json")
        print(f"crowd_hindsight: {a.rows}: not {what} ({exc})", file=sys.stderr)
        return 2
    bad = [r for r in rows if r["avoidable"] and (not a.only or r["name"] in a.only)]
    if not bad:
        print(f"no {a.strategy} run with an avoidable violation in {a.rows}")
        return 0
    out = []
    t_start = time.perf_counter()
    for r in bad:
        if a.env:
            from gwac.maps.generate import generate_scene
            from gwac.online.context import prepare

            try:
                scn = generate_scene(r["family"], seed=r["seed"])
            except Exception as exc:  # noqa: BLE001  (one line, not a traceback)
                print(f"crowd_hindsight: {a.rows}: {r['name']}: not an env1/env2 run ({exc})",
                      file=sys.stderr)
                return 2
            walls = prepare(scn).polygons
        else:
            spec = {k: r.get(k) for k in ("family", "crowd", "seed", "t0", "direction",
                                          "start", "goal", "name")}
            scn = crowds.make_scene({**spec, "threshold": a.crowd})
            walls = None
        run = gwac.simulate(scn, method="exact", strategy=a.strategy)
        if len(run.audit.avoidable) != r["avoidable"]:
            print(f"crowd_hindsight: {r['name']}: the re-run has {len(run.audit.avoidable)} "
                  f"avoidable violations, the row {r['avoidable']}: use the source tree "
                  f"{'' if a.env else 'and --crowd '}of the rows", file=sys.stderr)
            return 1
        hs = Hindsight(scn, a.cell, a.dt_liberal, a.dt_strict, walls=walls)
        period = scn.planner.dynamic.sensing_period
        for v in run.audit.avoidable:
            res = verdict(hs, run.trajectory, float(v["t"]), a.after, a.back, period)
            row = {"name": r["name"], "family": r["family"], "t": float(v["t"]),
                   "obstacle": v.get("index"), "depth": float(v["depth"]), **res}
            out.append(row)
            msg = []
            if res["doomed_from"] is not None:
                msg.append("doomed from the start" if res["from_start"] else
                           f"doomed from {float(v['t']) - res['doomed_from']:.2f} s before")
            if res["escapable_from"] is not None:
                msg.append(f"escapable from {float(v['t']) - res['escapable_from']:.2f} s before")
            lead = "; ".join(msg) or "undecided"
            print(f"{r['name']:34s} t = {v['t']:6.2f} s depth {v['depth']:.3f} m: {lead}",
                  file=sys.stderr, flush=True)
    settings = {"strategy": a.strategy, "runs": len(bad), "cell": a.cell,
                "dt_liberal": a.dt_liberal, "dt_strict": a.dt_strict, "after": a.after,
                "back": a.back, "seconds": round(time.perf_counter() - t_start)}
    summary(out, settings)
    if a.json:
        Path(a.json).write_text(json.dumps({"settings": settings, "rows": out}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
