"""Recorded pedestrian trajectories (ETH/UCY text files, or CSV ``t,id,x,y``) as moving
obstacles: :func:`load_crowd` reads the samples, :func:`crowd_scenario` makes the scene.

Files
-----
* **ETH/UCY text**: whitespace-separated rows whose first four columns are ``frame
  pedestrian_id x y`` (metres; further columns, as some copies carry, are ignored; blank lines
  and lines starting with ``#`` are skipped). Frame and id are integers (``780`` or ``780.0``;
  ``1.5`` is an error). Time ``t = (frame - first frame) / step * dt``, with ``step`` the
  most common difference between consecutive distinct frame numbers (10 in the UCY files, 6
  in ETH's) unless given, and ``dt`` the seconds per step (default 0.4).
* **CSV**: a header line naming the columns ``t``, ``id``, ``x``, ``y`` (any order, further
  columns ignored), then one row per sample; ``t`` is in seconds. A file ending in ``.csv``,
  or whose first line has a comma, is read as CSV.

The bundled sample ``zara01`` (UCY, Zara sequence 1: 148 pedestrians over 6 minutes) can be
named instead of a path (:func:`crowd_names`).

Scenes
------
Each pedestrian with at least two points in the time window ``[t_from, t_to]`` becomes a
moving obstacle (the scene's time 0 is ``t_from``):

* its shape is a regular polygon (:func:`body_polygon`, 8 sides by default) that *contains*
  the disc of radius ``radius`` (its apothem is the radius);
* one already walking at ``t_from`` starts at its position interpolated there, with
  ``appear: 0``; otherwise ``start`` and ``appear`` are its first sample in the window;
* one leg per pair of consecutive points, so that it is at each sample at that sample's time;
  a pedestrian standing still gets legs of zero velocity;
* it disappears (``disappear``) at its last sample ``<= t_to``.

A pedestrian with fewer than two points in the window is skipped (the interpolated point at
``t_from`` counts as one). The documentation site's "Crowds" page has the details.

Examples
--------
>>> crowd = load_crowd("zara01")
>>> crowd.frame_step, len(crowd.pedestrians), crowd.span
(10, 148, (0.0, 360.0))
>>> win = crowd.window(200, 230)              # seconds on the recording's clock
>>> len(win.ids), win.max_at_once(), win.skipped
(26, 20, [])
>>> scn = crowd_scenario(win, start=(1, 6), goal=(14, 6))
>>> len(scn.dynamic_obstacles), scn.dynamic_obstacles[0].appear
(26, 0.0)
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OptionError, ScenarioError
from ..scenario.io import load_scenario, read_text, scenario_from_dict, scenario_to_dict
from ..scenario.models import Scenario

__all__ = ["Crowd", "CrowdWindow", "load_crowd", "crowd_scenario", "body_polygon",
           "crowd_names", "crowd_path", "CROWD_DEFAULTS"]

#: The scene of a crowd without a template: robot speeds (m/s), sensor range (m), margin (m),
#: enlargement, planner and time-out (s); and ``planner.dynamic.crowd``, which an imported
#: scene gets unless its template sets it
CROWD_DEFAULTS: dict[str, Any] = {"speed": 1.0, "max_speed": 2.0, "sensor_range": 6.0,
                                  "margin": 0.3, "enlarge": "offset", "method": "exact",
                                  "timeout_s": 600.0, "radius": 0.25, "dt": 0.4, "sides": 8,
                                  "crowd": 2}

#: World padding around the data's bounding box (m)
PAD = 1.0

_PREFIX = "crowds_"


# --------------------------------------------------------------------------------------
# bundled samples


def _data_dir():
    return resources.files("gwac.maps") / "data"


def crowd_names() -> list[str]:
    """Names of the crowd recordings shipped inside the package (e.g. ``"zara01"``).

    Returns
    -------
    list of str
    """
    names = []
    for p in _data_dir().iterdir():
        if p.name.startswith(_PREFIX) and p.name.endswith(".txt"):
            names.append(p.name[len(_PREFIX):-len(".txt")])
    return sorted(names)


def crowd_path(source: str | Path) -> Path:
    """The file for ``source``: an existing path, or the file of a bundled recording.

    Parameters
    ----------
    source : str or Path
        A path; a string without ``/`` or ``.`` that is not an existing path is taken as the
        name of a bundled recording (:func:`crowd_names`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ScenarioError
        When the path does not exist and is not a bundled name (the message lists them).
    """
    path = Path(source)
    if path.exists():
        return path
    if isinstance(source, str) and "/" not in source and "." not in source:
        bundled = Path(str(_data_dir() / f"{_PREFIX}{source}.txt"))
        if bundled.is_file():
            return bundled
        raise ScenarioError(f"no such file or bundled crowd (bundled: "
                            f"{', '.join(crowd_names())})", source=source)
    raise ScenarioError("no such file", source=str(source))


# --------------------------------------------------------------------------------------
# samples


@dataclass(frozen=True, eq=False)
class Crowd:
    """Pedestrian samples of a recording, sorted by pedestrian then time.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time of each sample, s, on the file's clock (frame files: 0 at the first frame).
    ids : ndarray of int, shape (n,)
        Pedestrian of each sample.
    xy : ndarray, shape (n, 2)
        Position of each sample, m.
    source : str, optional
        The file (or bundled name) it was read from.
    frame_step : int, optional
        Frame numbers per time step (None for a CSV file).
    dt : float, optional
        Seconds per time step (None for a CSV file).
    """

    t: np.ndarray
    ids: np.ndarray
    xy: np.ndarray
    source: str | None = None
    frame_step: int | None = None
    dt: float | None = None

    @property
    def pedestrians(self) -> np.ndarray:
        """The pedestrians' ids, increasing."""
        return np.unique(self.ids)

    @property
    def span(self) -> tuple[float, float]:
        """Times of the first and the last sample, s."""
        return float(self.t.min()), float(self.t.max())

    def samples(self, pedestrian: int) -> tuple[np.ndarray, np.ndarray]:
        """The samples of one pedestrian.

        Parameters
        ----------
        pedestrian : int
            Its id.

        Returns
        -------
        t : ndarray, shape (k,)
            Times, increasing, s.
        xy : ndarray, shape (k, 2)
            Positions, m.
        """
        sel = self.ids == pedestrian
        return self.t[sel], self.xy[sel]

    def window(self, t_from: float | None = None, t_to: float | None = None) -> CrowdWindow:
        """The pedestrians' points in the time window ``[t_from, t_to]`` (scene time 0 is
        ``t_from``); see the module docstring.

        Parameters
        ----------
        t_from, t_to : float, optional
            The window on the file's clock, s (default: the first and the last sample).

        Returns
        -------
        CrowdWindow

        Raises
        ------
        OptionError
            When the window is not finite or ``t_from > t_to``.
        ScenarioError
            When no pedestrian has two points in it (an empty window).
        """
        return _window(self, t_from, t_to)


@dataclass(frozen=True, eq=False)
class CrowdWindow:
    """The pedestrians kept in a time window, each as timed points (scene time).

    Attributes
    ----------
    t_from, t_to : float
        The window on the file's clock, s.
    ids : list of int
        The pedestrians kept, in the order of their obstacles (increasing id).
    times : list of ndarray
        Per pedestrian, the scene times of its points (``t - t_from``), increasing; the first
        is 0 for one already walking at ``t_from``.
    points : list of ndarray
        Per pedestrian, its positions at those times, shape (k, 2), k >= 2.
    skipped : list of int
        The pedestrians with samples in the window but fewer than two points.
    source : str, optional
        The recording's file.
    """

    t_from: float
    t_to: float
    ids: list[int]
    times: list[np.ndarray]
    points: list[np.ndarray]
    skipped: list[int] = field(default_factory=list)
    source: str | None = None

    def max_at_once(self) -> int:
        """The largest number of pedestrians present at once (at their points' times)."""
        events = sorted([(float(ts[0]), 1) for ts in self.times]
                        + [(float(ts[-1]), -1) for ts in self.times])
        most = now = 0
        for _, step in events:        # a departure sorts before an arrival at the same time
            now += step
            most = max(most, now)
        return most

    def bounds(self) -> tuple[float, float, float, float]:
        """Bounding box ``(xmin, ymin, xmax, ymax)`` of all points, m."""
        allp = np.vstack(self.points)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def obstacles(self, radius: float = 0.25, sides: int = 8) -> list[dict[str, Any]]:
        """The pedestrians as moving obstacles of the file format (plain data).

        Parameters
        ----------
        radius : float, optional
            Body radius, m, > 0: the shape contains the disc of this radius.
        sides : int, optional
            Sides of the body polygon, 6 to 8.

        Returns
        -------
        list of dict
            ``shape``, ``start``, ``appear``, ``disappear`` and ``legs`` of each pedestrian.
        """
        shape = body_polygon(radius, sides).tolist()
        return [_obstacle(ts, pts, shape) for ts, pts in zip(self.times, self.points,
                                                             strict=True)]


def body_polygon(radius: float, sides: int = 8) -> np.ndarray:
    """A regular polygon around the origin that contains the disc of radius ``radius``.

    Its apothem (the distance from the centre to every edge) is ``radius`` (rounded up by a
    few units in the last place), so the disc touches every edge from inside: an inscribed
    polygon would under-approximate the body.

    Parameters
    ----------
    radius : float
        The disc's radius, m, > 0.
    sides : int, optional
        Number of sides, 6 to 8 (default 8).

    Returns
    -------
    numpy.ndarray, shape (sides, 2)
        Vertices, counter-clockwise, a flat edge at the bottom.

    Raises
    ------
    OptionError
        For a radius that is not a finite number > 0 or a number of sides outside 6..8.

    Examples
    --------
    >>> p = body_polygon(0.25, 6)
    >>> len(p), bool(abs(float(p[:, 1].min()) + 0.25) < 1e-12)
    (6, True)
    """
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) \
            or not math.isfinite(radius) or radius <= 0:
        raise OptionError(f"radius: must be a finite number > 0 (got {radius!r})")
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) \
            or not 6 <= sides <= 8:
        raise OptionError(f"sides: must be 6, 7 or 8 (got {sides!r})")
    n = int(sides)
    circum = float(radius) / math.cos(math.pi / n) * (1.0 + 1e-12)
    ang = -math.pi / 2 + math.pi / n + 2 * math.pi * np.arange(n) / n
    return circum * np.column_stack([np.cos(ang), np.sin(ang)])


# --------------------------------------------------------------------------------------
# reading


def load_crowd(source: str | Path, *, dt: float | None = None,
               frame_step: int | None = None) -> Crowd:
    """Read a crowd recording: ETH/UCY text (``frame id x y ...``) or CSV ``t,id,x,y``.

    Parameters
    ----------
    source : str or Path
        The file, or the name of a bundled recording (:func:`crowd_names`).
    dt : float, optional
        Seconds per frame step of a text file, > 0 (default 0.4). A CSV gives its times in
        seconds: giving this for one is an error.
    frame_step : int, optional
        Frame numbers per time step of a text file, >= 1 (default: the most common
        difference between consecutive distinct frame numbers). Not for a CSV file.

    Returns
    -------
    Crowd

    Raises
    ------
    ScenarioError
        One line naming the file (and the line) for a missing, unreadable or invalid file:
        a field that is not a number, a frame or id that is not an integer, a CSV without its
        header, a pedestrian with two samples at one time, a file without samples.
    OptionError
        For a bad ``dt`` or ``frame_step``, or either of them with a CSV file.
    """
    path = crowd_path(source)
    label = str(source)
    text = read_text(path, label)
    first = next((ln for ln in text.splitlines() if ln.strip()), None)
    if first is None:
        raise ScenarioError("file is empty", source=label)
    if path.suffix.lower() == ".csv" or "," in first:
        for name, value in (("dt", dt), ("frame_step", frame_step)):
            if value is not None:
                raise OptionError(f"{label}: {name}: applies to frame-numbered text files, "
                                  f"not to a CSV (its t column is in seconds)")
        t, ids, xy, lines = _read_csv(text, label)
        step, step_dt = None, None
    else:
        step_dt = CROWD_DEFAULTS["dt"] if dt is None else _positive(dt, "dt")
        frames, ids, xy, lines = _read_text(text, label)
        if frame_step is None:
            step = _common_step(frames)
        elif isinstance(frame_step, bool) or not isinstance(frame_step, (int, np.integer)) \
                or frame_step < 1:
            raise OptionError(f"frame_step: must be an integer >= 1 (got {frame_step!r})")
        else:
            step = int(frame_step)
        t = (frames - frames.min()) / step * step_dt
    order = np.lexsort((t, ids))
    t, ids, xy, lines = t[order], ids[order], xy[order], lines[order]
    same = np.flatnonzero((np.diff(ids) == 0) & (np.diff(t) == 0))
    if len(same):
        k = int(same[0])
        a, b = sorted((int(lines[k]), int(lines[k + 1])))
        raise ScenarioError(f"pedestrian {int(ids[k])} has two samples at t = {t[k]:g} s "
                            f"(lines {a} and {b})", source=label)
    for arr in (t, ids, xy):
        arr.setflags(write=False)
    return Crowd(t=t, ids=ids, xy=xy, source=label, frame_step=step, dt=step_dt)


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise OptionError(f"{name}: must be a finite number > 0 (got {value!r})")
    return float(value)


def _number(word: str, what: str, label: str, line: int) -> float:
    try:
        v = float(word)
    except ValueError:
        raise ScenarioError(f"{what} is not a number: {word!r}", field=f"line {line}",
                            source=label) from None
    if not math.isfinite(v):
        raise ScenarioError(f"{what} is not a finite number: {word!r}", field=f"line {line}",
                            source=label)
    return v


def _integer(word: str, what: str, label: str, line: int) -> int:
    try:
        return int(word)
    except ValueError:
        pass
    try:
        v = float(word)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v == math.floor(v)):
        raise ScenarioError(f"{what} is not an integer: {word!r}", field=f"line {line}",
                            source=label)
    return int(v)


def _read_text(text: str, label: str):
    frames, ids, xs, ys, lines = [], [], [], [], []
    for n, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if len(words) < 4:
            raise ScenarioError(f"expected at least 4 columns (frame pedestrian_id x y), got "
                                f"{len(words)}", field=f"line {n}", source=label)
        frames.append(_integer(words[0], "frame (column 1)", label, n))
        ids.append(_integer(words[1], "pedestrian id (column 2)", label, n))
        xs.append(_number(words[2], "x (column 3)", label, n))
        ys.append(_number(words[3], "y (column 4)", label, n))
        lines.append(n)
    if not frames:
        raise ScenarioError("no samples (only blank or comment lines)", source=label)
    return (np.asarray(frames, dtype=float), np.asarray(ids, dtype=np.int64),
            np.column_stack([xs, ys]).astype(float), np.asarray(lines))


def _common_step(frames: np.ndarray) -> int:
    """Most common difference between consecutive distinct frame numbers (the smallest of
    equally common ones); 1 for a file of one frame."""
    d = np.diff(np.unique(frames)).astype(np.int64)
    if len(d) == 0:
        return 1
    counts = Counter(d.tolist())
    best = max(counts.values())
    return int(min(k for k, c in counts.items() if c == best))


_CSV_COLUMNS = ("t", "id", "x", "y")


def _read_csv(text: str, label: str):
    rows = csv.reader(io.StringIO(text))
    header = None
    for row in rows:
        if any(c.strip() for c in row):
            header = [c.strip().lower() for c in row]
            break
    if header is None:  # pragma: no cover - empty files are caught before
        raise ScenarioError("file is empty", source=label)
    n = rows.line_num
    missing = [c for c in _CSV_COLUMNS if c not in header]
    if missing:
        raise ScenarioError(f"expected a CSV header naming the columns t,id,x,y, got "
                            f"{','.join(header)!r}", field=f"line {n}", source=label)
    col = {c: header.index(c) for c in _CSV_COLUMNS}
    width = max(col.values()) + 1
    ts, ids, xs, ys, lines = [], [], [], [], []
    for row in rows:
        n = rows.line_num
        if not any(c.strip() for c in row):
            continue
        if len(row) < width:
            raise ScenarioError(f"expected {len(header)} comma-separated fields (t,id,x,y), "
                                f"got {len(row)}", field=f"line {n}", source=label)
        ts.append(_number(row[col["t"]].strip(), "t", label, n))
        ids.append(_integer(row[col["id"]].strip(), "id", label, n))
        xs.append(_number(row[col["x"]].strip(), "x", label, n))
        ys.append(_number(row[col["y"]].strip(), "y", label, n))
        lines.append(n)
    if not ts:
        raise ScenarioError("no samples after the header", source=label)
    return (np.asarray(ts, dtype=float), np.asarray(ids, dtype=np.int64),
            np.column_stack([xs, ys]).astype(float), np.asarray(lines))


# --------------------------------------------------------------------------------------
# window and obstacles


def _window(crowd: Crowd, t_from, t_to) -> CrowdWindow:
    lo_all, hi_all = crowd.span
    t0 = lo_all if t_from is None else _finite(t_from, "t_from")
    t1 = hi_all if t_to is None else _finite(t_to, "t_to")
    if t0 > t1:
        raise OptionError(f"the window is empty: from {t0:g} s is after to {t1:g} s")
    tol = 1e-9 * max(1.0, abs(t0), abs(t1))
    ids, times, points, skipped = [], [], [], []
    bounds = np.flatnonzero(np.diff(crowd.ids)) + 1
    for sl_t, sl_xy, sl_id in zip(np.split(crowd.t, bounds), np.split(crowd.xy, bounds),
                                  np.split(crowd.ids, bounds), strict=True):
        inside = (sl_t >= t0 - tol) & (sl_t <= t1 + tol)
        ts, pts = sl_t[inside], sl_xy[inside]
        before = np.flatnonzero(sl_t < t0 - tol)
        if len(ts) and len(before) and ts[0] > t0 + tol:
            # already walking at t0: its position interpolated there, appear 0
            i = int(before[-1])
            ta, tb = sl_t[i], ts[0]
            f = (t0 - ta) / (tb - ta)
            p = sl_xy[i] + f * (pts[0] - sl_xy[i])
            ts = np.concatenate([[t0], ts])
            pts = np.vstack([p, pts])
        if len(ts) == 0:
            continue
        if len(ts) < 2:
            skipped.append(int(sl_id[0]))
            continue
        ids.append(int(sl_id[0]))
        rel = ts - t0
        rel[np.abs(rel) <= tol] = 0.0            # a sample at t_from starts at scene time 0
        times.append(rel)
        points.append(np.array(pts, dtype=float))
    if not ids:
        raise ScenarioError(
            f"the window [{t0:g}, {t1:g}] s is empty: no pedestrian has two samples in it "
            f"(the recording covers [{lo_all:g}, {hi_all:g}] s)", source=crowd.source)
    return CrowdWindow(t_from=t0, t_to=t1, ids=ids, times=times, points=points,
                       skipped=skipped, source=crowd.source)


def _finite(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise OptionError(f"{name}: must be a finite number (got {value!r})")
    return float(value)


def _obstacle(ts: np.ndarray, pts: np.ndarray, shape: list) -> dict[str, Any]:
    """One pedestrian as a moving obstacle. The legs are chosen against the positions and
    times that :func:`gwac.scenario.motion.track_of` accumulates (``p + v d``, ``t + d``), so
    the track is at each sample at its time to within one rounding, with no drift."""
    legs = []
    t_acc = float(ts[0])
    p_acc = np.array(pts[0], dtype=float)
    for k in range(1, len(ts)):
        d = float(ts[k]) - t_acc
        if np.array_equal(pts[k], pts[k - 1]):
            v = np.zeros(2)                      # standing still: exactly zero
        else:
            v = (pts[k] - p_acc) / d
        legs.append({"velocity": [float(v[0]), float(v[1])], "duration": d})
        p_acc = p_acc + v * d
        t_acc = t_acc + d
    return {"shape": shape, "start": [float(pts[0][0]), float(pts[0][1])],
            "appear": float(ts[0]), "disappear": t_acc, "legs": legs}


def crowd_scenario(crowd: Crowd | CrowdWindow | str | Path, *, start=None, goal=None,
                   t_from: float | None = None, t_to: float | None = None,
                   radius: float | None = None, sides: int | None = None,
                   template: Scenario | str | Path | None = None,
                   margin: float | None = None, speed: float | None = None,
                   max_speed: float | None = None, sensor_range: float | None = None,
                   timeout_s: float | None = None, name: str | None = None) -> Scenario:
    """The scene of a crowd: its pedestrians in a time window as moving obstacles.

    Parameters
    ----------
    crowd : Crowd, CrowdWindow, str or Path
        The samples (:func:`load_crowd`; a path or bundled name is read with its defaults),
        or an already cut window (then ``t_from`` and ``t_to`` must be None).
    start, goal : (x, y), optional
        The robot's start and goal, m. Required without ``template``; with one they replace
        its robot's.
    t_from, t_to : float, optional
        The time window on the recording's clock, s (default: all of it); the scene's time
        0 is ``t_from``.
    radius : float, optional
        Pedestrian body radius, m (default 0.25).
    sides : int, optional
        Sides of the body polygon, 6 to 8 (default 8).
    template : Scenario, str or Path, optional
        A scene (or its file or built-in name) that gives the world, the static obstacles,
        the margin and enlargement, the robot and the planner settings (its moving
        obstacles are dropped). Without one: the world is the points' bounding box padded
        by 1 m, no static obstacle, and the values of :data:`CROWD_DEFAULTS`.
    margin : float, optional
        The margin, m (default: the template's, else 0.3).
    speed, max_speed, sensor_range : float, optional
        The robot's cruise and top speed (m/s) and sensor range (m), replacing the
        template's or the defaults (1.0; 2.0 or ``speed`` if faster; 6.0).
    timeout_s : float, optional
        ``planner.dynamic.timeout_s`` (default: the template's, else 600). The scene also
        gets ``planner.dynamic.crowd: 2`` (the ``gwac`` strategy steers through the crowd,
        :class:`gwac.online.strategy.GwacStrategy`) unless the template sets ``crowd``.
    name : str, optional
        The scene's name (default: the recording's name and the window).

    Returns
    -------
    Scenario

    Raises
    ------
    OptionError
        For a bad window, radius or number of sides, or missing ``start``/``goal``.
    ScenarioError
        For an empty window, and as :func:`gwac.scenario.scenario_from_dict` (e.g. a start
        outside the world or inside an enlarged static obstacle, a margin < 0).
    """
    if isinstance(crowd, (str, Path)):
        crowd = load_crowd(crowd)
    if isinstance(crowd, CrowdWindow):
        if t_from is not None or t_to is not None:
            raise OptionError("t_from/t_to: the crowd is already a window")
        win = crowd
    else:
        win = crowd.window(t_from, t_to)
    radius = CROWD_DEFAULTS["radius"] if radius is None else radius
    sides = CROWD_DEFAULTS["sides"] if sides is None else sides
    obstacles = win.obstacles(radius, sides)
    if isinstance(template, (str, Path)):
        template = load_scenario(template)
    if template is None:
        if start is None or goal is None:
            raise OptionError("start and goal are required without a template scene")
        xmin, ymin, xmax, ymax = win.bounds()
        top = CROWD_DEFAULTS["max_speed"]
        if max_speed is None and isinstance(speed, (int, float)) and speed > top:
            max_speed = speed                   # a faster cruise raises the top speed
        data: dict[str, Any] = {
            "version": 1,
            # padded by 1 m, to the micrometre (the sum's rounding noise is not written)
            "world": [round(xmin - PAD, 6), round(ymin - PAD, 6), round(xmax + PAD, 6),
                      round(ymax + PAD, 6)],
            "margin": CROWD_DEFAULTS["margin"],
            "enlarge": CROWD_DEFAULTS["enlarge"],
            "robot": {"start": None, "goal": None, "speed": CROWD_DEFAULTS["speed"],
                      "max_speed": top, "sensor_range": CROWD_DEFAULTS["sensor_range"]},
            "planner": {"method": CROWD_DEFAULTS["method"],
                        "dynamic": {"timeout_s": CROWD_DEFAULTS["timeout_s"]}},
        }
    else:
        data = scenario_to_dict(template)
        data.pop("name", None)
    robot = data["robot"]
    for key, value in (("start", start), ("goal", goal)):
        if value is not None:
            robot[key] = [float(value[0]), float(value[1])]
    for key, value in (("speed", speed), ("max_speed", max_speed),
                       ("sensor_range", sensor_range)):
        if value is not None:
            robot[key] = value
    if margin is not None:
        data["margin"] = margin
    if timeout_s is not None:
        planner = data.setdefault("planner", {})
        planner.setdefault("dynamic", {})["timeout_s"] = timeout_s
    if template is None or "crowd" not in template.planner.dynamic.model_fields_set:
        data.setdefault("planner", {}).setdefault("dynamic", {})["crowd"] = \
            CROWD_DEFAULTS["crowd"]
    data["dynamic_obstacles"] = obstacles
    if name is None:
        stem = Path(win.source).stem if win.source else "crowd"
        stem = stem[len(_PREFIX):] if stem.startswith(_PREFIX) else stem
        name = f"{stem} {win.t_from:g}-{win.t_to:g} s"
    data = {"version": 1, "name": name, **{k: v for k, v in data.items() if k != "version"}}
    return scenario_from_dict(data, source=win.source)
