"""Figures and animations (matplotlib). Importing it never changes matplotlib's backend:
figures are drawn on :class:`matplotlib.figure.Figure` objects with an Agg canvas.

* :mod:`gwac.plotting.figures` -- scenes, plans, runs, GA convergence, :func:`save_figure`;
* :mod:`gwac.plotting.animation` -- :func:`animate_run` (GIF, MP4) and event wording;
* :mod:`gwac.plotting.bench` -- the figures and the HTML page of ``gwac bench report``
  (imported on its own: ``from gwac.plotting.bench import write_report``).
"""

from __future__ import annotations

from .animation import AnimationError, animate_run, describe_event
from .figures import plot_convergence, plot_plan, plot_run, plot_scene, save_figure

__all__ = ["plot_scene", "plot_plan", "plot_run", "plot_convergence", "save_figure",
           "animate_run", "describe_event", "AnimationError"]
