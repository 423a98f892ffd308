"""Figures and animations of scenes, plans, runs and GA convergence (matplotlib).

This is the only module of gwac that imports matplotlib. Colours follow the paper's Figs. 4,
12 and 13: static obstacles black, their enlargement blue, moving obstacles red at their start
positions with their trajectories green; a wait position is a blue circle labelled with its
waiting time, a detour (maneuver) is dashed purple.

Every drawing function takes ``ax=None`` (a fresh figure is made when it is None) and
returns the list of artists it made. A scene is a ``Scenario`` or a prepared ``Problem``;
plans and runs are the result objects, which know what they were made from (a run file is
read back with ``Run.from_dict(data, scenario)``). Results also draw themselves:
``result.plot()``, ``run.plot()``.

Examples
--------
>>> from gwac.scenario import load_scenario
>>> from gwac.plotting import plot_scene, save_figure
>>> scn = load_scenario("fig5")
>>> artists = plot_scene(scn)
>>> len(artists) > 0
True
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.patches import Polygon as MPolygon
from matplotlib.ticker import FuncFormatter

from ..errors import InputTypeError

if TYPE_CHECKING:  # pragma: no cover - types only: plotting never imports the planners
    from ..online.run import Run
    from ..planning.result import PlanResult
from ..scenario.models import Scenario
from ..scenario.motion import track_of
from ..scenario.problem import Problem, prepare
from ._style import (
    _HALO,
    ACCEL,
    DETOUR,
    DPI,
    ENLARGED_EDGE,
    ENLARGED_FACE,
    EXECUTED,
    FIGSIZE,
    GOAL,
    MOVING,
    MOVING_PATH,
    PLANNED,
    START,
    STATIC,
    WAIT,
)

__all__ = ["plot_scene", "plot_plan", "plot_run", "plot_convergence", "save_figure"]


def _axes(ax):
    """``ax``, or the axes of a fresh figure (not managed by pyplot)."""
    if ax is not None:
        return ax
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    return fig.add_subplot(1, 1, 1)


def _made_in(result: Any, what: str):
    """The scenario a plan or run was made in (it must know its problem)."""
    problem = getattr(result, "problem", None)
    if not hasattr(result, "to_dict") or problem is None:
        hint = (" (read a run file with gwac.Run.from_dict(data, scenario))"
                if isinstance(result, Mapping) else "")
        raise InputTypeError(f"expected a {what} that knows its problem, got "
                             f"{type(result).__name__}{hint}")
    return problem


def _trajectory(data: Mapping[str, Any]) -> np.ndarray:
    traj = np.asarray(data.get("trajectory") or [], dtype=float)
    return traj.reshape(-1, 3) if traj.size else np.zeros((0, 3))


def _finish(ax, scn, title: str | None) -> None:
    x0, y0, x1, y1 = scn.world
    pad = 0.01 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=11)


def _legend(ax, handles: list) -> Any:
    leg = ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08),
                    ncol=3, fontsize=8, framealpha=0.9, handlelength=1.8, borderpad=0.4,
                    labelspacing=0.35, columnspacing=1.2)
    return leg


def _scene_handles(scn, moving: bool = True) -> list:
    h = [Patch(facecolor=STATIC, edgecolor=STATIC, label="static obstacle"),
         Patch(facecolor=ENLARGED_FACE, edgecolor=ENLARGED_EDGE, label="enlargement")]
    if moving and scn.dynamic_obstacles:
        h.append(Patch(facecolor=MOVING, edgecolor=MOVING, label="moving obstacle (start)"))
        h.append(Line2D([], [], color=MOVING_PATH, lw=1.2, label="its trajectory"))
        h.append(Patch(facecolor="none", edgecolor=MOVING, ls="--", label="its end position"))
        if any(o.disappear is not None for o in scn.dynamic_obstacles):
            h.append(Line2D([], [], ls="", marker="x", mec=MOVING, mew=1.6, ms=7,
                            label="where it vanishes"))
    h.append(Line2D([], [], ls="", marker="o", mfc=START, mec="black", ms=8, label="start"))
    h.append(Line2D([], [], ls="", marker="*", mfc=GOAL, mec="black", ms=12, label="goal"))
    return h


def _path_points(tr) -> tuple[np.ndarray, np.ndarray]:
    """The drawn trajectory of a track: the pieces' start points up to its ``disappear``
    time, then the point where it vanishes (all of ``p0`` when it never does), and the
    velocities of the pieces between them."""
    if not np.isfinite(tr.disappear):
        return tr.p0, tr.v
    keep = int(np.count_nonzero(tr.t0 < tr.disappear))
    pts = np.vstack([tr.p0[:keep], tr.position(tr.disappear)[None, :]])
    if keep and np.array_equal(pts[-1], pts[-2]):      # vanishes where a piece starts
        pts = pts[:-1]
    return pts, tr.v[:max(len(pts) - 1, 0)]


def plot_scene(scenario: Scenario | Problem, ax=None, *, graph=None, node_numbers: bool = False,
               moving: bool = True, legend: bool = True, title: str | None = None) -> list:
    """Draw a scene as in the paper's Figs. 4, 12 and 13.

    Parameters
    ----------
    scenario : Scenario or Problem
    ax : matplotlib Axes, optional
        Where to draw; a fresh figure is made when None.
    graph : VisibilityGraph, optional
        Its enlarged polygons and nodes are used (else the enlargement is computed).
    node_numbers : bool
        Label every node with its paper number (1..N obstacle vertices, N+1 start, N+2 goal).
    moving : bool
        Draw moving obstacles at their start positions and their trajectories (green); an
        obstacle's trajectory ends where it disappears (``disappear``), marked with an x.
    legend : bool
        Add a legend.
    title : str, optional
        Defaults to the scenario's name.

    Returns
    -------
    list of matplotlib artists
    """
    ax = _axes(ax)
    artists: list = []
    problem = prepare(scenario)
    scn = problem.scenario
    polys = graph.polygons if graph is not None else problem.polygons
    artists += _polygons(ax, polys, ENLARGED_FACE, ENLARGED_EDGE, 1.0, 1)
    artists += _polygons(ax, scn.static_obstacles, STATIC, STATIC, 0.8, 2)
    if moving:
        for k, obs in enumerate(scn.dynamic_obstacles):
            tr = track_of(obs)
            pts, vel = _path_points(tr)
            (line,) = ax.plot(pts[:, 0], pts[:, 1], color=MOVING_PATH, lw=1.2, zorder=3)
            artists.append(line)
            if len(pts) > 1:
                # an arrow head on the last moving leg shows the direction
                moving_legs = np.flatnonzero(np.hypot(*vel.T) > 0)
                if len(moving_legs):
                    j = int(moving_legs[-1])
                    a, b = pts[j], pts[j + 1]
                    mid = a + 0.6 * (b - a)
                    artists.append(ax.annotate(
                        "", xy=mid + 1e-3 * (b - a), xytext=mid,
                        arrowprops={"arrowstyle": "-|>", "color": MOVING_PATH, "lw": 1.0,
                                    "mutation_scale": 10}, zorder=3))
            artists.append(ax.add_patch(MPolygon(tr.polygon(tr.appear), closed=True,
                                                 fc=MOVING, ec=MOVING, lw=0.8, zorder=4)))
            artists.append(_obstacle_label(ax, scn, k, tr.polygon(tr.appear)))
            if len(pts) > 1:  # where it comes to rest after its last leg, or vanishes
                artists.append(ax.add_patch(MPolygon(tr.shape + pts[-1], closed=True,
                                                     fc="none", ec=MOVING, lw=0.9, ls="--",
                                                     zorder=4)))
            if np.isfinite(tr.disappear):
                artists += ax.plot([pts[-1, 0]], [pts[-1, 1]], ls="", marker="x", mec=MOVING,
                                   mew=1.6, ms=7, zorder=4.5)
    sx, sy = scn.robot.start
    gx, gy = scn.robot.goal
    artists += ax.plot([sx], [sy], ls="", marker="o", mfc=START, mec="black", ms=8, zorder=6)
    artists += ax.plot([gx], [gy], ls="", marker="*", mfc=GOAL, mec="black", ms=13, zorder=6)
    if node_numbers:
        artists += _node_labels(scn, ax, graph, polys)
    _finish(ax, scn, scn.name if title is None else title)
    if legend:
        artists.append(_legend(ax, _scene_handles(scn, moving)))
    return artists


#: ``plot_scene`` draws more pieces than this (an imported map) as one PolyCollection per
#: kind (raw, enlarged) instead of one patch per piece.
COLLECTION_MIN = 100


def _polygons(ax, polys, fc, ec, lw: float, zorder: float) -> list:
    """Filled polygons: one patch each, or one PolyCollection above :data:`COLLECTION_MIN`
    of them (the same colours, line width and zorder; far faster for thousands)."""
    if len(polys) <= COLLECTION_MIN:
        return [ax.add_patch(MPolygon(np.asarray(p), closed=True, fc=fc, ec=ec, lw=lw,
                                      zorder=zorder)) for p in polys]
    coll = PolyCollection([np.asarray(p, dtype=float) for p in polys], closed=True,
                          facecolors=fc, edgecolors=ec, linewidths=lw, zorder=zorder,
                          joinstyle="miter", capstyle="butt")
    return [ax.add_collection(coll, autolim=True)]


def _obstacle_label(ax, scn, k: int, poly: np.ndarray):
    """``#k`` (the index used by run events) beside moving obstacle ``k``'s polygon."""
    x0, y0, x1, y1 = scn.world
    off = 0.012 * max(x1 - x0, y1 - y0)
    x, y = poly[:, 0].max() + off, poly[:, 1].max()
    return ax.text(x, y, f"#{k}", fontsize=7, color="#8b0000", ha="left", va="center",
                   zorder=8, path_effects=_HALO)


def _node_labels(scn, ax, graph, polys) -> list:
    x0, y0, x1, y1 = scn.world
    off = 0.012 * max(x1 - x0, y1 - y0)
    out = []
    if graph is not None:
        nodes = np.asarray(graph.nodes)
        owners = list(graph.obstacle)
    else:
        nodes = np.vstack([*polys, [scn.robot.start, scn.robot.goal]]) if polys else \
            np.asarray([scn.robot.start, scn.robot.goal], float)
        owners = [k for k, p in enumerate(polys) for _ in range(len(p))] + [-1, -1]
    centers = [np.mean(p, axis=0) for p in polys]
    for i, (x, y) in enumerate(nodes):
        k = owners[i]
        if k >= 0:
            d = np.array([x, y]) - centers[k]
            d = d / (np.hypot(*d) or 1.0)
        else:
            d = np.array([1.6, -1.6])
        out.append(ax.text(x + d[0] * off, y + d[1] * off, str(i + 1), fontsize=6.5,
                           color="#102a6b", ha="center", va="center", zorder=7,
                           path_effects=_HALO))
    return out


def plot_plan(result: PlanResult, ax=None, *, graph=None, node_numbers: bool = False) -> list:
    """Draw the scene and a planned path.

    Parameters
    ----------
    result : PlanResult
        A plan that knows its problem (every plan of :func:`gwac.plan` does).
    ax : matplotlib Axes, optional
    graph : VisibilityGraph, optional
        Its polygons and nodes are drawn (else the problem's).
    node_numbers : bool
        Label every node with its paper number.

    Returns
    -------
    list of matplotlib artists
    """
    problem = _made_in(result, "PlanResult")
    scn = problem.scenario
    ax = _axes(ax)
    data = result.to_dict()
    method = data.get("method", "")
    length = data.get("length")
    title = f"{scn.name or 'scene'}: {method} path"
    if length is not None and np.isfinite(length):
        title += f", {length:.2f} m"
    artists = plot_scene(problem, ax=ax, graph=graph, node_numbers=node_numbers, legend=False,
                         title=title)
    path = np.asarray(data.get("path") or [], float).reshape(-1, 2)
    ok = data.get("status", "ok") == "ok"
    if len(path):
        artists += ax.plot(path[:, 0], path[:, 1], color=PLANNED, lw=2.2,
                           ls="-" if ok else ":", marker="o", ms=3.5, zorder=5)
    handles = _scene_handles(scn) + [Line2D([], [], color=PLANNED, lw=2.2, marker="o", ms=3.5,
                                            label=f"planned path ({method})"
                                            if ok else "best infeasible path")]
    artists.append(_legend(ax, handles))
    return artists


def _stretches(traj: np.ndarray, cruise: float) -> tuple[list, list]:
    """Waits (place, duration) and accelerated stretches (points, speed) of a trajectory."""
    waits: list[tuple[np.ndarray, float]] = []
    fast: list[tuple[np.ndarray, float]] = []
    if len(traj) < 2:
        return waits, fast
    dt = np.diff(traj[:, 0])
    dist = np.hypot(*np.diff(traj[:, 1:], axis=0).T)
    scale = max(np.ptp(traj[:, 1:], axis=0).max(), 1.0)
    still = (dist <= 1e-9 * scale) & (dt > 1e-9)
    speed = np.where(dt > 1e-12, dist / np.maximum(dt, 1e-12), 0.0)
    quick = (~still) & (speed > cruise * 1.02)
    i = 0
    n = len(dt)
    while i < n:
        if still[i]:
            j = i
            while j + 1 < n and still[j + 1]:
                j += 1
            waits.append((traj[i, 1:], float(traj[j + 1, 0] - traj[i, 0])))
            i = j + 1
        elif quick[i]:
            j = i
            while j + 1 < n and quick[j + 1]:
                j += 1
            pts = traj[i:j + 2, 1:]
            d = dist[i:j + 1].sum()
            t = traj[j + 1, 0] - traj[i, 0]
            fast.append((pts, float(d / t) if t > 0 else float(speed[i])))
            i = j + 1
        else:
            i += 1
    return waits, fast


def plot_run(run: Run, ax=None) -> list:
    """Draw a simulated run as in the paper's Fig. 12(b).

    The scene, the planned path (thin, dotted), the executed trajectory, wait positions as
    blue circles labelled with their waiting times, accelerated stretches marked with their
    speed, and detours (maneuver events) dashed purple.

    Parameters
    ----------
    run : Run
        A run that knows its problem (every run of :func:`gwac.simulate` does, and
        ``Run.from_dict(data, scenario)`` of a run file).
    ax : matplotlib Axes, optional

    Returns
    -------
    list of matplotlib artists
    """
    problem = _made_in(run, "Run")
    scn = problem.scenario
    ax = _axes(ax)
    data = run.to_dict()
    status = data.get("status", "?")
    arrival = data.get("arrival_time_s")
    title = f"{scn.name or 'scene'}: run {status}"
    if arrival is not None and status == "reached":
        title += f" in {arrival:.1f} s"
    if data.get("total_wait_s"):
        title += f", waited {data['total_wait_s']:.2f} s"
    artists = plot_scene(problem, ax=ax, legend=False, title=title)
    x0, y0, x1, y1 = scn.world
    size = max(x1 - x0, y1 - y0)
    plan = data.get("plan") or {}
    path = np.asarray(plan.get("path") or [], float).reshape(-1, 2)
    handles = _scene_handles(scn)
    if len(path):
        artists += ax.plot(path[:, 0], path[:, 1], color=PLANNED, lw=1.3, ls=":", zorder=5)
        handles.append(Line2D([], [], color=PLANNED, lw=1.3, ls=":", label="planned path"))
    traj = _trajectory(data)
    if len(traj):
        artists += ax.plot(traj[:, 1], traj[:, 2], color=EXECUTED, lw=2.0, zorder=5)
        handles.append(Line2D([], [], color=EXECUTED, lw=2.0, label="executed trajectory"))
    for ev in data.get("events") or []:
        if ev.get("kind") == "maneuver" and ev.get("path"):
            det = np.asarray(ev["path"], float).reshape(-1, 2)
            artists += ax.plot(det[:, 0], det[:, 1], color=DETOUR, lw=2.0, ls="--", zorder=6)
    if any(ev.get("kind") == "maneuver" for ev in data.get("events") or []):
        handles.append(Line2D([], [], color=DETOUR, lw=2.0, ls="--", label="detour (maneuver)"))
    waits, fast = _stretches(traj, scn.robot.speed)
    box = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8}
    for pts, v in fast:
        artists += ax.plot(pts[:, 0], pts[:, 1], color=ACCEL, lw=3.5, zorder=5.5,
                           solid_capstyle="butt")
        mid = pts[len(pts) // 2] if len(pts) > 2 else pts.mean(axis=0)
        artists.append(ax.annotate(f"{v:.1f} m/s", mid, xytext=(6, -10),
                                   textcoords="offset points", fontsize=7.5, color="#7a5c00",
                                   bbox=box, zorder=8))
    if fast:
        handles.append(Line2D([], [], color=ACCEL, lw=3.5, label="accelerated stretch"))
    r = 0.012 * size
    # Waits close together share one label ("wait 4.03 s, 3.90 s") so labels do not pile up.
    groups: list[tuple[np.ndarray, list[float]]] = []
    for at, dur in waits:
        artists.append(ax.add_patch(Circle(at, r, fc="none", ec=WAIT, lw=1.8, zorder=7)))
        near = next((g for g in groups if np.hypot(*(g[0] - at)) < 4 * r), None)
        if near is None:
            groups.append((np.asarray(at, float), [dur]))
        else:
            near[1].append(dur)
    for k, (at, durs) in enumerate(groups):
        dy = 10 if k % 2 == 0 else -14
        text = "wait " + ", ".join(f"{d:.2f} s" for d in durs)
        artists.append(ax.annotate(text, at, xytext=(8, dy), textcoords="offset points",
                                   fontsize=7.5, color=WAIT, bbox=box, zorder=8))
    if waits:
        handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec=WAIT, mew=1.8, ms=8,
                              label="wait position"))
    artists.append(_legend(ax, handles))
    return artists


def _history_of(history: Any) -> tuple[dict[str, list], Any, Any]:
    """(history, first feasible generation, best generation) from the accepted inputs."""
    first = best = None
    if hasattr(history, "extra"):
        extra = history.extra
        history = extra.get("history", {})
        first, best = extra.get("first_feasible_generation"), extra.get("best_generation")
    elif isinstance(history, Mapping) and "history" in history:
        first = history.get("first_feasible_generation")
        best = history.get("best_generation")
        history = history["history"]
    return dict(history), first, best


def plot_convergence(history, ax=None, *, first_feasible: int | None = None,
                     best_generation: int | None = None) -> list:
    """Draw the GA's minimum and mean fitness per generation (the paper's Fig. 14).

    Parameters
    ----------
    history : dict or PlanResult
        ``{"min": [...], "mean": [...]}`` (one value per generation), or a GA
        ``PlanResult`` (or its dict), whose ``first_feasible_generation`` and
        ``best_generation`` are then marked too.
    ax : matplotlib Axes, optional
    first_feasible, best_generation : int, optional
        Generations to mark (override those found in a PlanResult).

    Returns
    -------
    list of matplotlib artists

    Notes
    -----
    Infeasible chromosomes carry the GA's penalty, so the values of early generations can be
    orders of magnitude above the path lengths; the y axis is logarithmic when the values span
    more than a factor of 20, and the first feasible generation is marked.
    """
    ax = _axes(ax)
    hist, first0, best0 = _history_of(history)
    first = first0 if first_feasible is None else first_feasible
    best = best0 if best_generation is None else best_generation
    mins = np.asarray(hist.get("min") or [], float)
    means = np.asarray(hist.get("mean") or [], float)
    artists: list = []
    gens = np.arange(len(mins))
    if len(means):
        artists += ax.plot(np.arange(len(means)), means, color="#1f77b4", lw=1.5,
                           label="mean of the generation")
    if len(mins):
        artists += ax.plot(gens, mins, color="#d62728", lw=2.0,
                           label=f"minimum of the generation (last {mins[-1]:.2f})")
    vals = np.concatenate([mins, means])
    vals = vals[np.isfinite(vals) & (vals > 0)]
    if len(vals) and vals.max() / vals.min() > 20:
        ax.set_yscale("log")
        plain = FuncFormatter(lambda y, _: f"{y:g}")
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(FuncFormatter(
            lambda y, _: f"{y:g}" if f"{y:g}"[0] in "25" else ""))
    if first is not None and first >= 0:
        artists.append(ax.axvline(first, color="0.4", ls="--", lw=1.0,
                                  label=f"first feasible (generation {first})"))
    if best is not None and 0 <= best < len(mins):
        artists += ax.plot([best], [mins[best]], ls="", marker="o", ms=7, mfc="none",
                           mec="black", mew=1.5, label=f"best found (generation {best})")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (path length, m; infeasible: penalised)")
    ax.set_title("GA convergence: minimum and mean per generation", fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    artists.append(ax.legend(fontsize=8, loc="upper right"))
    return artists


def save_figure(draw: Callable[[Any], Any], path: str | Path, *,
                figsize: tuple[float, float] | None = None, dpi: int = DPI) -> Path:
    """Call ``draw(ax)`` on a fresh figure's axes and save the figure to ``path``.

    The format follows the extension (``.png``, ``.svg``, ``.pdf``).

    Parameters
    ----------
    draw : callable
        Called once with the figure's single axes; what it returns is ignored.
    path : str or pathlib.Path
        Where to save the figure.
    figsize : (float, float), optional
        Figure size in inches; default ``FIGSIZE`` (7 x 7).
    dpi : int, optional
        Resolution of raster formats, dots per inch; default ``DPI`` (120).

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, os
    >>> from gwac.scenario import load_scenario
    >>> scn = load_scenario("fig5")
    >>> out = os.path.join(tempfile.mkdtemp(), "scene.png")
    >>> save_figure(lambda ax: plot_scene(scn, ax=ax), out).suffix
    '.png'
    """
    fig = Figure(figsize=figsize or FIGSIZE, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    draw(ax)
    path = Path(path)
    fig.savefig(path, bbox_inches="tight", pad_inches=0.15)
    return path
