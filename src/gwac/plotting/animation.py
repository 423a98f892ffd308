"""Animations of runs (GIF with Pillow, MP4 with ffmpeg) and the wording of run events."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MPolygon

from ..errors import GwacError

if TYPE_CHECKING:  # pragma: no cover
    from ..online.run import Run
from ..scenario.motion import track_of
from ._style import EXECUTED, FIGSIZE, MOVING, MOVING_PATH, PLANNED
from .figures import _made_in, _obstacle_label, _path_points, _trajectory, plot_scene

__all__ = ["animate_run", "describe_event", "AnimationError"]


class AnimationError(GwacError):
    """An animation cannot be written (e.g. ``.mp4`` without ffmpeg on PATH)."""


def describe_event(ev: Mapping[str, Any]) -> str:
    """One line in plain words for a run event.

    Parameters
    ----------
    ev : mapping
        A run event: its ``kind`` (a :class:`gwac.online.kinds.EventKind` or its value)
        and, depending on the kind, ``obstacle``, ``at``, ``speed``, ``duration`` or
        ``reason``.

    Returns
    -------
    str
        E.g. ``"wait 2.50 s for obstacle 3"``; an unknown kind is given as it is.
    """
    kind = ev.get("kind", "?")
    k = ev.get("obstacle")
    who = f"obstacle {k}" if k is not None else "an obstacle"
    if kind == "detect":
        return f"detected {who}"
    if kind == "collision_predicted":
        at = ev.get("at")
        where = f" at ({at[0]:.1f}, {at[1]:.1f})" if at else ""
        return f"collision predicted with {who}{where}"
    if kind == "accelerate":
        return f"accelerate to {ev.get('speed', float('nan')):.1f} m/s to pass {who}"
    if kind == "wait":
        return f"wait {ev.get('duration', float('nan')):.2f} s for {who}"
    if kind == "maneuver":
        return f"maneuver around {who}"
    if kind == "rejoin":
        return "rejoin the global path"
    if kind == "cruise":
        return "cruise along the path"
    if kind == "blocked":
        return f"blocked: {ev.get('reason', '')}".rstrip(": ")
    if kind == "reached":
        return "goal reached"
    return str(kind)


def _position_at(traj: np.ndarray, t: float) -> np.ndarray:
    if len(traj) == 0:
        return np.array([np.nan, np.nan])
    if t <= traj[0, 0]:
        return traj[0, 1:].copy()
    if t >= traj[-1, 0]:
        return traj[-1, 1:].copy()
    x = np.interp(t, traj[:, 0], traj[:, 1])
    y = np.interp(t, traj[:, 0], traj[:, 2])
    return np.array([x, y])


def animate_run(run: Run, path: str | Path, *, frames: int | None = None,
                fps: float = 12.0, dpi: int = 80,
                progress: Callable[[int, int], Any] | None = None) -> Path:
    """Animate a run: GIF (Pillow) or MP4 (ffmpeg, when on PATH).

    Shows the robot, its sensor circle, the moving obstacles at their ground-truth positions
    while they exist (from ``appear`` until ``disappear``), the path travelled, the latest
    decision as a caption and the clock.

    Parameters
    ----------
    run : Run
        A run that knows its problem (see :func:`gwac.plotting.plot_run`).
    path : str or Path
        ``.gif`` or ``.mp4``.
    frames : int, optional
        Number of frames (at a fixed time step over the run). Default: one per second of
        run time, clamped to 100..160.
    fps : float
        Frames per second of the file.
    dpi : int
        Resolution (the figure is 7 x 7 inches).
    progress : callable, optional
        Called as ``progress(frames_done, frames_total)`` after each frame is written.

    Returns
    -------
    Path

    Raises
    ------
    AnimationError
        For an unknown extension or ``.mp4`` without ffmpeg.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise AnimationError(f"{path}: animations are .gif or .mp4 (got {suffix or 'none'!r})")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise AnimationError(f"{path}: writing .mp4 needs ffmpeg on PATH; write a .gif instead")
    problem = _made_in(run, "Run")
    scn = problem.scenario
    data = run.to_dict()
    traj = _trajectory(data)
    t_end = float(traj[-1, 0]) if len(traj) else 0.0
    if frames is None:
        frames = int(min(160, max(100, round(t_end * 1.0))))
    frames = max(int(frames), 2)
    times = np.linspace(0.0, t_end, frames)
    events = sorted((ev for ev in (data.get("events") or []) if "t" in ev),
                    key=lambda e: e["t"])
    ev_times = np.array([e["t"] for e in events], float)

    fig = Figure(figsize=FIGSIZE, dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    plot_scene(problem, ax=ax, moving=False, legend=False, title=scn.name or "run")
    for obs in scn.dynamic_obstacles:  # trajectories, faint (up to where they vanish)
        pts = _path_points(track_of(obs))[0]
        ax.plot(pts[:, 0], pts[:, 1], color=MOVING_PATH, lw=0.8, alpha=0.5, zorder=3)
    plan = data.get("plan") or {}
    ppath = np.asarray(plan.get("path") or [], float).reshape(-1, 2)
    if len(ppath):
        ax.plot(ppath[:, 0], ppath[:, 1], color=PLANNED, lw=1.2, ls=":", zorder=5)
    tracks = [track_of(o) for o in scn.dynamic_obstacles]
    bodies = [ax.add_patch(MPolygon(tr.polygon(tr.appear), closed=True, fc=MOVING, ec=MOVING,
                                    zorder=6, visible=False)) for tr in tracks]
    tags = [_obstacle_label(ax, scn, k, tr.polygon(tr.appear)) for k, tr in enumerate(tracks)]
    (travelled,) = ax.plot([], [], color=EXECUTED, lw=2.0, zorder=7)
    (robot,) = ax.plot([], [], ls="", marker="o", ms=7, mfc="#1f77b4", mec="black", zorder=9)
    sensor = ax.add_patch(Circle(tuple(scn.robot.start), scn.robot.sensor_range, fc="#1f77b4",
                                 alpha=0.08, ec="#1f77b4", lw=1.0, zorder=4))
    box = {"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.6", "alpha": 0.9}
    clock = ax.text(0.98, 0.02, "", transform=ax.transAxes, ha="right", va="bottom",
                    fontsize=10, family="monospace", bbox=box, zorder=10)
    caption = ax.text(0.02, 0.98, "", transform=ax.transAxes, ha="left", va="top",
                      fontsize=9, bbox=box, zorder=10)
    fig.tight_layout()

    def update(i: int):
        t = float(times[i])
        x0, y0, x1, y1 = scn.world
        off = 0.012 * max(x1 - x0, y1 - y0)
        for tr, body, tag in zip(tracks, bodies, tags, strict=True):
            shown = tr.exists(t)
            if shown:
                poly = tr.polygon(t)
                body.set_xy(poly)
                tag.set_position((poly[:, 0].max() + off, poly[:, 1].max()))
            body.set_visible(shown)
            tag.set_visible(shown)
        p = _position_at(traj, t)
        past = traj[traj[:, 0] <= t, 1:] if len(traj) else np.zeros((0, 2))
        pts = np.vstack([past, p]) if len(traj) else past
        travelled.set_data(pts[:, 0], pts[:, 1])
        robot.set_data([p[0]], [p[1]])
        sensor.set_center((p[0], p[1]))
        clock.set_text(f"t = {t:6.1f} s")
        k = int(np.searchsorted(ev_times, t, side="right")) - 1
        if k >= 0:
            ev = events[k]
            caption.set_text(f"{ev['t']:.1f} s: {describe_event(ev)}")
        else:
            caption.set_text("cruise along the global path")
        return [*bodies, *tags, travelled, robot, sensor, clock, caption]

    # Blitting: the static scene is drawn once; each frame restores it and draws only the
    # moving artists, then hands the pixels to Pillow (GIF) or ffmpeg (MP4).
    dynamic = [*bodies, *tags, travelled, robot, sensor, clock, caption]
    for a in dynamic:
        a.set_animated(True)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    def render(i: int) -> np.ndarray:
        update(i)
        canvas.restore_region(background)
        for a in dynamic:
            fig.draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    if suffix == ".gif":
        _write_gif(path, render, frames, fps, progress)
    else:  # pragma: no cover - needs ffmpeg
        _write_mp4(path, render, frames, fps, progress)
    return path


def _write_gif(path: Path, render, frames: int, fps: float, progress) -> None:
    from PIL import Image

    # one palette for all frames, from the first, middle and last frames side by side
    sample = np.hstack([render(0), render(frames // 2), render(frames - 1)])
    palette = Image.fromarray(sample).quantize(colors=255, dither=Image.Dither.NONE)
    images = []
    for i in range(frames):
        images.append(Image.fromarray(render(i)).quantize(palette=palette,
                                                          dither=Image.Dither.NONE))
        if progress is not None:
            progress(i + 1, frames)
    hold = [round(1000 / fps)] * frames
    hold[-1] = 2000  # rest on the final state
    images[0].save(path, save_all=True, append_images=images[1:], duration=hold, loop=0,
                   optimize=False, disposal=1)


def _write_mp4(path: Path, render, frames: int, fps: float, progress
               ) -> None:  # pragma: no cover - needs ffmpeg
    import subprocess

    first = render(0)
    h, w = first.shape[:2]
    cmd = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-vf",
           "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", str(path)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
    try:
        for i in range(frames):
            proc.stdin.write((first if i == 0 else render(i)).tobytes())
            if progress is not None:
                progress(i + 1, frames)
    finally:
        proc.stdin.close()
        code = proc.wait()
    if code != 0:
        raise AnimationError(f"{path}: ffmpeg failed (exit status {code})")
