"""Occupancy grids from files: MovingAI ``.map`` and ROS map_server YAML + PGM/PNG, and the
scenario of a grid (:func:`scenario_from_grid`).

A :class:`GridMap` holds the blocked cells (row 0 is the *top* row of the file), the cell
size and the world position of the bottom-left corner; cell (column ``c``, row ``r``) of an
``H``-row map covers ``[ox + c R, ox + (c + 1) R] x [oy + (H - 1 - r) R, oy + (H - r) R]``.
:func:`gwac.maps.polygonize` turns the blocked cells into obstacles. The conventions are on
the documentation site's "Grid maps" page.

Examples
--------
>>> import numpy as np
>>> grid = GridMap(np.array([[False, True], [False, False]]), 0.5, (1.0, 2.0))
>>> scn = scenario_from_grid(grid)
>>> scn.world, scn.robot.start, scn.robot.goal, len(scn.static_obstacles)
([1.0, 2.0, 2.0, 3.0], [1.25, 2.75], [1.75, 2.25], 1)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OptionError, ScenarioError
from ..scenario.io import parse_text, scenario_from_dict
from ..scenario.models import Scenario
from .polygonize import polygonize

__all__ = ["GridMap", "load_grid_map", "read_pgm", "scenario_from_grid", "ROBOT_DEFAULTS"]

#: MovingAI terrain characters: passable and blocked
PASSABLE = ".GS"
BLOCKED = "@OTW"

#: The robot of an imported scene: cruise speed and top speed (m/s), sensor range (m)
ROBOT_DEFAULTS = {"speed": 1.0, "max_speed": 2.0, "sensor_range": 6.0}

_FREE, _BLOCK, _UNKNOWN = 0, 1, 2


@dataclass(frozen=True)
class GridMap:
    """An occupancy grid.

    Parameters
    ----------
    blocked : numpy.ndarray of bool, shape (H, W)
        True for a blocked cell; row 0 is the top row of the map (largest y).
    resolution : float
        Cell side (m), > 0.
    origin : (float, float)
        World position (m) of the bottom-left corner of the bottom-left cell.
    source : str, optional
        The file the grid was read from.
    """

    blocked: np.ndarray
    resolution: float
    origin: tuple[float, float]
    source: str | None = None

    @property
    def world(self) -> list[float]:
        """The map's rectangle ``[xmin, ymin, xmax, ymax]`` (m)."""
        h, w = self.blocked.shape
        ox, oy = (float(v) for v in self.origin)
        return [ox, oy, ox + w * self.resolution, oy + h * self.resolution]

    def cell_center(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates (m) of the centre of cell (``row``, ``col``).

        Parameters
        ----------
        row : int
            Row, 0 = top row.
        col : int
            Column, 0 = left column.

        Returns
        -------
        (float, float)
        """
        h = self.blocked.shape[0]
        ox, oy = self.origin
        return (float(ox + (col + 0.5) * self.resolution),
                float(oy + (h - row - 0.5) * self.resolution))


# --------------------------------------------------------------------------------------
# reading


def load_grid_map(path: str | Path, *, resolution: float | None = None,
                  unknown: str = "blocked") -> GridMap:
    """Read an occupancy grid: a MovingAI ``.map`` or a ROS map_server ``.yaml`` (+ image).

    Parameters
    ----------
    path : str or Path
        The ``.map`` file or the map_server YAML file (its ``image`` is read relative to it).
    resolution : float, optional
        Cell side (m) of a ``.map`` file, > 0 (default 1). A ROS map has its own
        ``resolution``; giving this option for one is an error.
    unknown : {"blocked", "free"}, optional
        How a ROS map's unknown cells count (default blocked). A ``.map`` has none.

    Returns
    -------
    GridMap

    Raises
    ------
    ScenarioError
        One line naming the file (and the line or field) for any unreadable or invalid map,
        and for a map without a free cell.
    OptionError
        For a bad ``resolution`` or ``unknown`` option.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.map").write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n..@\\n.T.\\n")
    >>> g = load_grid_map(d / "a.map", resolution=0.5)
    >>> g.blocked.astype(int).tolist(), g.world
    ([[0, 0, 1], [0, 1, 0]], [0.0, 0.0, 1.5, 1.0])
    """
    if unknown not in ("blocked", "free"):
        raise OptionError(f"unknown: expected 'blocked' or 'free' (got {unknown!r})")
    path = Path(path)
    label = str(path)
    suffix = path.suffix.lower()
    if suffix == ".map":
        res = 1.0 if resolution is None else _positive(resolution, "--resolution", label)
        grid = _load_movingai(path, label, res)
    elif suffix in (".yaml", ".yml"):
        if resolution is not None:
            raise OptionError(f"{label}: --resolution applies to MovingAI .map files only "
                              f"(a ROS map's YAML gives its own resolution)")
        grid = _load_ros(path, label, unknown)
    else:
        raise ScenarioError(f"unknown map type {suffix or '(none)'!r} (use a MovingAI .map or "
                            f"a ROS map_server .yaml)", source=label)
    if grid.blocked.all():
        raise ScenarioError("the map has no free cell", source=label)
    return grid


def _positive(value: Any, name: str, label: str, field: str | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"must be a number (got {value!r})", field=field, source=label) \
            if field else OptionError(f"{name}: must be a number (got {value!r})")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        if field:
            raise ScenarioError(f"must be a finite number > 0 (got {value!r})", field=field,
                                source=label)
        raise OptionError(f"{label}: {name}: must be a finite number > 0 (got {value!r})")
    return v


def _read_bytes(path: Path, label: str, field: str | None = None) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError("no such file" if field is None else f"no such file {str(path)!r}",
                            field=field, source=label) from None
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a file", field=field, source=label) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read file ({exc.strerror})", field=field,
                            source=label) from None


def _load_movingai(path: Path, label: str, res: float) -> GridMap:
    raw = _read_bytes(path, label)
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise ScenarioError("not a MovingAI map (not ASCII text)", source=label) from None
    lines = text.splitlines()
    header: dict[str, int] = {}
    i = 0
    while i < len(lines):
        words = lines[i].split()
        i += 1
        if not words:
            continue
        key = words[0].lower()
        if key == "map":
            break
        if key == "type":
            continue
        if key in ("height", "width"):
            if len(words) != 2 or not words[1].isdigit() or int(words[1]) <= 0:
                raise ScenarioError(f"{key}: expected a whole number > 0 (got "
                                    f"{' '.join(words[1:])!r})", field=f"line {i}",
                                    source=label)
            header[key] = int(words[1])
            continue
        raise ScenarioError(f"unexpected header line {lines[i - 1].strip()!r} (a MovingAI map "
                            f"starts with type, height, width, map)", field=f"line {i}",
                            source=label)
    else:
        raise ScenarioError("truncated header: no 'map' line (a MovingAI map starts with "
                            "type, height, width, map)", source=label)
    for key in ("height", "width"):
        if key not in header:
            raise ScenarioError(f"header has no '{key}' line", source=label)
    h, w = header["height"], header["width"]
    rows = lines[i:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) < h:
        raise ScenarioError(f"truncated: expected {h} rows after 'map' (height {h}), found "
                            f"{len(rows)}", source=label)
    if len(rows) > h:
        raise ScenarioError(f"more rows than the height {h} (row {h + 1} is "
                            f"{rows[h][:20]!r})", field=f"line {i + h + 1}", source=label)
    widths = np.fromiter((len(r) for r in rows), dtype=np.int64, count=h)
    bad = np.flatnonzero(widths != w)
    if bad.size:
        r = int(bad[0])
        raise ScenarioError(f"row {r} has {widths[r]} cells, expected the width {w}",
                            field=f"line {i + r + 1}", source=label)
    cells = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(h, w)
    table = np.full(256, _UNKNOWN, dtype=np.uint8)
    table[np.frombuffer(PASSABLE.encode(), np.uint8)] = _FREE
    table[np.frombuffer(BLOCKED.encode(), np.uint8)] = _BLOCK
    kind = table[cells]
    if (kind == _UNKNOWN).any():
        r, c = (int(v) for v in np.argwhere(kind == _UNKNOWN)[0])
        raise ScenarioError(f"unknown terrain character {chr(cells[r, c])!r} (passable: "
                            f"{' '.join(PASSABLE)}; blocked: {' '.join(BLOCKED)})",
                            field=f"line {i + r + 1}, column {c + 1}", source=label)
    return GridMap(kind == _BLOCK, res, (0.0, 0.0), label)


_ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")


def _load_ros(path: Path, label: str, unknown: str) -> GridMap:
    raw = _read_bytes(path, label)
    try:
        data = parse_text(raw.decode("utf-8-sig"), "yaml")
    except UnicodeDecodeError:
        raise ScenarioError("not a text file (not valid UTF-8)", source=label) from None
    except ScenarioError as exc:
        raise exc.with_source(label) from None
    if not isinstance(data, dict):
        raise ScenarioError("expected a map_server mapping (image, resolution, origin, ...)",
                            source=label)
    if "image" not in data:
        raise ScenarioError("required field is missing (the map's PGM or PNG file)",
                            field="image", source=label)
    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        raise ScenarioError(f"expected a file name (got {image!r})", field="image",
                            source=label)
    if "resolution" not in data:
        raise ScenarioError("required field is missing (m per cell)", field="resolution",
                            source=label)
    res = _positive(data["resolution"], "resolution", label, field="resolution")
    origin = data.get("origin", [0.0, 0.0, 0.0])
    if (not isinstance(origin, list) or len(origin) not in (2, 3)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in origin)):
        raise ScenarioError(f"expected [x, y, yaw], three numbers (got {origin!r})",
                            field="origin", source=label)
    if len(origin) == 3 and origin[2] != 0:
        raise ScenarioError(f"a rotated map (yaw {origin[2]:g} rad) is not supported; rotate "
                            f"the image and set yaw to 0", field="origin", source=label)
    negate = data.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise ScenarioError(f"expected 0 or 1 (got {negate!r})", field="negate", source=label)
    thresh = {}
    for key, default in (("occupied_thresh", 0.65), ("free_thresh", 0.196)):
        v = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1:
            raise ScenarioError(f"expected a number in [0, 1] (got {v!r})", field=key,
                                source=label)
        thresh[key] = float(v)
    if thresh["free_thresh"] > thresh["occupied_thresh"]:
        raise ScenarioError(f"must be <= occupied_thresh {thresh['occupied_thresh']:g} (got "
                            f"{thresh['free_thresh']:g})", field="free_thresh", source=label)
    mode = data.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise ScenarioError(f"expected trinary, scale or raw (got {mode!r})", field="mode",
                            source=label)
    extra = sorted(str(k) for k in data if k not in _ROS_KEYS)
    if extra:
        raise ScenarioError(f"unknown key (allowed: {', '.join(_ROS_KEYS)})", field=extra[0],
                            source=label)
    img_path = Path(image) if Path(image).is_absolute() else path.parent / image
    pixels, alpha = _read_image(img_path, label)
    kind = _classify(pixels, alpha, bool(negate), thresh["occupied_thresh"],
                     thresh["free_thresh"], mode)
    blocked = (kind == _BLOCK) | ((kind == _UNKNOWN) & (unknown == "blocked"))
    return GridMap(blocked, res, (float(origin[0]), float(origin[1])), label)


def _classify(v: np.ndarray, alpha: np.ndarray | None, negate: bool, occ_th: float,
              free_th: float, mode: str) -> np.ndarray:
    """map_server's reading of the pixels: free, blocked or unknown per cell."""
    v = v.astype(float)
    if mode == "raw":  # the value is the occupancy in percent; > 100 (255: -1) is unknown
        p = v / 100.0
        kind = np.where(p > occ_th, _BLOCK, np.where(p < free_th, _FREE, _UNKNOWN))
        return np.where(v > 100, _UNKNOWN, kind).astype(np.uint8)
    p = v / 255.0 if negate else (255.0 - v) / 255.0
    kind = np.where(p > occ_th, _BLOCK, np.where(p < free_th, _FREE, _UNKNOWN))
    if alpha is not None and mode == "scale":
        kind = np.where((alpha < 255) & (kind != _BLOCK) & (kind != _FREE), _UNKNOWN, kind)
    return kind.astype(np.uint8)


def _read_image(path: Path, label: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey values 0..255 (rows top first) and the alpha channel (or None) of the image."""
    if path.suffix.lower() == ".pgm":
        raw = _read_bytes(path, label, field="image")
        try:
            return read_pgm(raw, source=str(path)), None
        except ScenarioError as exc:
            raise ScenarioError(exc.problem, field=f"image {str(path)!r}" if exc.field is None
                                else f"image {str(path)!r}: {exc.field}",
                                source=label) from None
    from PIL import Image, UnidentifiedImageError

    _read_bytes(path, label, field="image")  # a missing or unreadable file: one clear line
    try:
        with Image.open(path) as im:
            im.load()
            alpha = np.asarray(im.getchannel("A")) if "A" in im.getbands() else None
            if im.mode in ("I;16", "I;16B", "I"):
                arr = np.asarray(im, dtype=np.float64)
                top = 65535.0 if im.mode.startswith("I;16") else max(float(arr.max()), 1.0)
                grey = np.rint(arr * 255.0 / top)
            else:
                rgb = np.asarray(im.convert("RGB"), dtype=np.float64)
                grey = np.floor(rgb.mean(axis=2)) if im.mode not in ("L", "LA", "P") else \
                    np.asarray(im.convert("L"), dtype=np.float64)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise ScenarioError(f"cannot read image {str(path)!r} ({exc})", field="image",
                            source=label) from None
    return grey.astype(np.uint8), alpha


_PGM_TOKEN = re.compile(rb"\s*(?:#[^\n]*\n\s*)*(\S+)")


def read_pgm(data: bytes, source: str | None = None) -> np.ndarray:
    """The pixels of a PGM image (P2 plain or P5 binary), scaled to 0..255.

    Parameters
    ----------
    data : bytes
        The file's content.
    source : str, optional
        The file's name, for error messages.

    Returns
    -------
    numpy.ndarray of uint8, shape (height, width)
        Row 0 is the image's top row; values are scaled by ``255 / maxval`` (rounded).

    Raises
    ------
    ScenarioError
        For a bad header, values above maxval, or too few pixels.

    Examples
    --------
    >>> read_pgm(b"P2\\n# a comment\\n3 2\\n255\\n0 128 255\\n255 255 0\\n").tolist()
    [[0, 128, 255], [255, 255, 0]]
    >>> read_pgm(b"P5 2 1 255\\n" + bytes([7, 9])).tolist()
    [[7, 9]]
    """
    magic = data[:2]
    if magic not in (b"P2", b"P5"):
        raise ScenarioError(f"not a grey PGM image (magic {magic!r}; expected P2 or P5)",
                            source=source)
    pos = 2
    values = []
    for name in ("width", "height", "maxval"):
        m = _PGM_TOKEN.match(data, pos)
        if not m or not m.group(1).isdigit():
            got = m.group(1)[:12] if m else b"end of file"
            raise ScenarioError(f"bad PGM header: {name} must be a whole number (got "
                                f"{got.decode('latin-1')!r})", source=source)
        values.append(int(m.group(1)))
        pos = m.end()
    w, h, maxval = values
    if w <= 0 or h <= 0:
        raise ScenarioError(f"bad PGM header: size {w} x {h} is empty", source=source)
    if not 1 <= maxval <= 65535:
        raise ScenarioError(f"bad PGM header: maxval must be 1..65535 (got {maxval})",
                            source=source)
    n = w * h
    if magic == b"P5":
        body = data[pos + 1:]  # one whitespace character ends the header
        size = 1 if maxval < 256 else 2
        if len(body) < n * size:
            raise ScenarioError(f"too few bytes: {w} x {h} pixels need {n * size} bytes of "
                                f"pixel data, found {len(body)}", source=source)
        arr = np.frombuffer(body, dtype=np.uint8 if size == 1 else ">u2", count=n)
    else:
        text = re.sub(rb"#[^\n]*", b" ", data[pos:])
        try:
            arr = np.array(text.split()[: n + 1], dtype=np.int64)
        except ValueError:
            raise ScenarioError("bad PGM pixel data: expected whole numbers",
                                source=source) from None
        if len(arr) < n:
            raise ScenarioError(f"too few pixels: {w} x {h} needs {n} values, found "
                                f"{len(arr)}", source=source)
        arr = arr[:n]
    if arr.max(initial=0) > maxval:
        raise ScenarioError(f"pixel value {int(arr.max())} above maxval {maxval}",
                            source=source)
    arr = arr.reshape(h, w)
    if maxval != 255:
        arr = np.rint(arr.astype(np.float64) * (255.0 / maxval))
    return arr.astype(np.uint8)


# --------------------------------------------------------------------------------------
# the scenario


def scenario_from_grid(grid: GridMap, *, margin: float = 0.0, start=None, goal=None,
                       name: str | None = None, simplify: float = 0.0) -> Scenario:
    """The scenario of an occupancy grid: its blocked cells as obstacles.

    Parameters
    ----------
    grid : GridMap
        The map (from :func:`load_grid_map`).
    margin : float, optional
        Robot radius plus clearance (m), >= 0; enlargement ``offset``.
    start, goal : (x, y), optional
        Robot start and goal (m). Default: the centre of the first free cell in row-major
        order (top row first) and of the last one.
    name : str, optional
        The scenario's name (default: from the grid's file name).
    simplify : float, optional
        Outward simplification tolerance (m), >= 0 (default 0: the exact union of the
        cells). Each obstacle then has fewer vertices, contains its exact polygon (it never
        uncovers a blocked cell) and reaches at most ``simplify`` further into free space
        (:func:`gwac.maps.polygonize`).

    Returns
    -------
    Scenario
        World = the map's rectangle, ``enlarge: offset``, ``planner.method: exact``, a robot
        with :data:`ROBOT_DEFAULTS` (speed 1, max_speed 2 m/s, sensor range 6 m).

    Raises
    ------
    ScenarioError
        As :func:`gwac.scenario.scenario_from_dict` (e.g. a start inside an enlarged
        obstacle).
    OptionError
        For a ``simplify`` that is not a finite number >= 0.
    """
    if (isinstance(simplify, bool) or not isinstance(simplify, (int, float))
            or not math.isfinite(simplify) or simplify < 0):
        raise OptionError(f"simplify: must be a finite number >= 0 (got {simplify!r})")
    free = np.flatnonzero(~grid.blocked.ravel())
    if free.size == 0:
        raise ScenarioError("the map has no free cell", source=grid.source)
    w = grid.blocked.shape[1]
    if start is None:
        start = grid.cell_center(*divmod(int(free[0]), w))
    if goal is None:
        goal = grid.cell_center(*divmod(int(free[-1]), w))
    polys = polygonize(grid.blocked, grid.resolution, grid.origin, simplify=simplify)
    if name is None and grid.source:
        name = Path(grid.source).stem
    data = {
        "version": 1, "world": grid.world, "margin": float(margin), "enlarge": "offset",
        "robot": {"start": [float(start[0]), float(start[1])],
                  "goal": [float(goal[0]), float(goal[1])], **ROBOT_DEFAULTS},
        "static_obstacles": [p.tolist() for p in polys],
        "planner": {"method": "exact"},
    }
    if name:
        data["name"] = name
    return scenario_from_dict(data, source=grid.source)
