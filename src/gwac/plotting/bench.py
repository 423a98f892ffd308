"""The figures and the HTML report of ``gwac bench report``.

* :func:`plot_metric` -- box plots of one metric per planner, over all scenes and per scene
  kind (one panel each);
* :func:`plot_success` -- the solved fraction per planner, grouped by scene kind;
* :func:`write_report` -- the figures (PNG), the tables of medians and every run (CSV), and one
  self-contained ``index.html`` (figures embedded, no outside files or scripts).

The data come from :func:`gwac.bench.results.load_results`.

Examples
--------
>>> import tempfile
>>> from gwac.bench.ompldb import BenchmarkDB
>>> from gwac.bench.results import read_results
>>> with BenchmarkDB(":memory:") as db:
...     e = db.add_experiment("env1-s0", timelimit=60.0, properties={"scene_kind": "env1"})
...     p = db.add_planner("gwac-exact", {"planner": "gwac-exact"})
...     for i in range(3):
...         _ = db.add_run(e, p, f"r{i}", {"time": 0.01 * (i + 1), "solved": True,
...                        "status": "ok", "length_ratio": 1.0})
...     res = read_results(db.conn)
>>> out = write_report(res, tempfile.mkdtemp())
>>> out.name, sorted(p.name for p in out.parent.glob("*.csv"))
('index.html', ['medians-by-kind.csv', 'medians.csv', 'runs.csv'])
"""

from __future__ import annotations

import base64
import datetime
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .._version import __version__
from ..bench.results import METRIC_LABELS, BenchResults, write_csv

__all__ = ["plot_metric", "plot_success", "write_report"]

_DPI = 110
_MAX_WIDTH = 16.0  # inches: wider rows of panels wrap

# One colour per planner, the same in every figure (matplotlib's tab10, then tab20's light
# shades).
_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
            "#7f7f7f", "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896",
            "#c5b0d5", "#c49c94")


def _colour(i: int) -> str:
    return _COLOURS[i % len(_COLOURS)]


def _groups(res: BenchResults, by_kind: bool) -> list[str | None]:
    kinds = res.kinds
    return [None, *kinds] if by_kind and len(kinds) > 1 else [None]


def _label(metric: str) -> str:
    return METRIC_LABELS.get(metric, metric)


def plot_metric(res: BenchResults, metric: str, *, by_kind: bool = True) -> Figure:
    """Box plots of ``metric``: one box per planner, one panel over all scenes and (with
    ``by_kind`` and more than one kind) one per scene kind.

    A box spans the quartiles, its line is the median, the whiskers reach the furthest value
    within 1.5 interquartile ranges, the dots beyond are drawn; under each box the number of
    runs with a value. Positive values spanning more than two decades are drawn on a log
    scale.

    Parameters
    ----------
    res : BenchResults
        The runs.
    metric : str
        A metric column of ``res``.
    by_kind : bool, optional
        Add a panel per scene kind.

    Returns
    -------
    matplotlib.figure.Figure
    """
    groups = _groups(res, by_kind)
    planners = res.planners
    width = max(4.5, 0.75 * len(planners) + 1.8)
    ncols = max(1, min(len(groups), int(_MAX_WIDTH // width)))  # panels wrap into rows
    nrows = math.ceil(len(groups) / ncols)
    fig = Figure(figsize=(width * ncols, 4.2 * nrows), dpi=_DPI, layout="constrained")
    grid = fig.subplots(nrows, ncols, squeeze=False)
    for ax in grid.flat[len(groups):]:
        ax.set_visible(False)
    axes = list(grid.flat[:len(groups)])
    for ax, kind in zip(axes, groups, strict=True):
        data = [res.values(metric, p, kind) for p in planners]
        pos = [i for i, d in enumerate(data) if d.size]
        if pos:
            parts = ax.boxplot([data[i] for i in pos], positions=pos, widths=0.6,
                               patch_artist=True, showfliers=True,
                               flierprops={"markersize": 3, "alpha": 0.5},
                               medianprops={"color": "black"})
            for box, i in zip(parts["boxes"], pos, strict=True):
                box.set_facecolor(_colour(i))
                box.set_alpha(0.75)
            flat = np.concatenate([data[i] for i in pos])
            if flat.min() > 0 and flat.max() / flat.min() > 100.0:
                ax.set_yscale("log")
            else:
                ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_xticks(range(len(planners)),
                      [f"{p}\n(n={d.size})" for p, d in zip(planners, data, strict=True)],
                      rotation=30 if len(planners) > 4 else 0, ha="right"
                      if len(planners) > 4 else "center", fontsize=8)
        ax.set_xlim(-0.6, len(planners) - 0.4)
        ax.set_title("all scenes" if kind is None else f"scenes: {kind}", fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        if not pos:
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
    for ax in grid[:, 0]:
        ax.set_ylabel(_label(metric), fontsize=9)
    return fig


def plot_success(res: BenchResults, *, by_kind: bool = True) -> Figure:
    """Bars of the solved fraction per planner (a static planner found a valid path, an
    on-line run reached the goal): over all scenes, and per scene kind beside it.

    Parameters
    ----------
    res : BenchResults
        The runs.
    by_kind : bool, optional
        Add a bar per scene kind.

    Returns
    -------
    matplotlib.figure.Figure
    """
    groups = _groups(res, by_kind)
    planners = res.planners
    width = min(_MAX_WIDTH, max(5.0, (0.5 + 0.25 * len(groups)) * len(planners) + 2.5))
    fig = Figure(figsize=(width, 4.0), dpi=_DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    w = 0.8 / len(groups)
    shades = np.linspace(1.0, 0.45, len(groups))
    for g, kind in enumerate(groups):
        x = np.arange(len(planners)) + (g - (len(groups) - 1) / 2) * w
        y = [res.success(p, kind) for p in planners]
        n = [len(res.select(p, kind)) for p in planners]
        bars = ax.bar(x, [0.0 if math.isnan(v) else 100.0 * v for v in y], width=w,
                      color=[_colour(i) for i in range(len(planners))],
                      alpha=float(shades[g]), edgecolor="black", linewidth=0.5,
                      label="all scenes" if kind is None else kind)
        for b, v, k in zip(bars, y, n, strict=True):
            # with several bars per planner only those short of 100 % are labelled (the
            # labels would run into each other)
            if k and (len(groups) <= 2 or v < 1.0):
                ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 1.0,
                        f"{100 * v:.0f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(planners)), planners, rotation=30 if len(planners) > 4 else 0,
                  ha="right" if len(planners) > 4 else "center", fontsize=8)
    ax.set_ylim(0, 112)
    ax.set_ylabel("solved / reached (% of runs)", fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    if len(groups) > 1:
        ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                  ncols=len(groups), title="bars of each planner, left to right",
                  title_fontsize=8, frameon=False)
    return fig


def _png(fig: Figure, path: Path) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    data = buf.getvalue()
    path.write_bytes(data)
    return data


def _cell(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.4g}"
    return html.escape(str(value))


def _table(rows: list[dict[str, Any]], columns: Sequence[str], headers: Sequence[str]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_cell(r.get(c))}</td>" for c in columns)
                   + "</tr>" for r in rows)
    return (f"<div class='wide'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody>"
            f"</table></div>")


_CSS = """body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:2em auto;
max-width:1200px;padding:0 1em;color:#222}h1{font-size:1.6em}h2{font-size:1.25em;
margin-top:1.8em;border-bottom:1px solid #ccc}table{border-collapse:collapse;font-size:.85em;
margin:.6em 0}th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
td{white-space:nowrap}th{background:#f3f3f3}td:first-child,td:nth-child(2){text-align:left}img{max-width:100%;
border:1px solid #eee;margin:.4em 0}.meta{color:#666;font-size:.9em}
figure{margin:1em 0}figcaption{font-size:.85em;color:#444}.wide{overflow-x:auto}
.legend{font-size:.8em;color:#444;display:grid;grid-template-columns:max-content auto;
gap:0 1em}.legend dt{font-family:monospace}.legend dd{margin:0}"""


def write_report(res: BenchResults, out: str | Path, *,
                 metrics: Sequence[str] | None = None, title: str | None = None) -> Path:
    """Write the report of a results database into folder ``out``.

    Files: ``index.html`` (self-contained: the figures embedded as PNG data, the tables,
    the planners' statuses), ``figures/success.png`` and ``figures/METRIC.png`` (one per
    metric, :func:`plot_metric`), ``medians.csv`` (per planner over all scenes),
    ``medians-by-kind.csv`` (per planner and scene kind), ``runs.csv`` (every run).

    Parameters
    ----------
    res : BenchResults
        The runs (:func:`gwac.bench.results.load_results`).
    out : str or Path
        The folder (created).
    metrics : sequence of str, optional
        The metrics to show (default: those of
        :data:`gwac.bench.results.DEFAULT_METRICS` the database has values of).
    title : str, optional
        The page's title (default: the database's name).

    Returns
    -------
    Path
        ``out/index.html``.
    """
    out = Path(out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    shown = res.present(metrics)
    title = title or f"gwac bench report: {Path(res.source).name or 'results'}"
    overall = res.summary(shown)
    by_kind = res.summary(shown, by_kind=True)
    columns = ["planner", "scene_kind", "runs", "solved", *shown]
    write_csv(overall, columns, out / "medians.csv")
    write_csv(by_kind, columns, out / "medians-by-kind.csv")
    res.to_csv(out / "runs.csv")

    def embed(fig: Figure, name: str, caption: str) -> str:
        data = _png(fig, figs / f"{name}.png")
        src = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        return (f'<figure><img alt="{html.escape(caption)}" src="{src}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    headers = ["planner", "scenes", "runs", "solved", *shown]
    legend = "".join(f"<dt>{html.escape(m)}</dt><dd>{html.escape(_label(m))}</dd>"
                     for m in shown)
    for rows in (overall, by_kind):
        for r in rows:
            r["solved"] = f"{100.0 * r['solved']:.1f} %"
    statuses: dict[str, dict[str, int]] = {}
    for r in res.rows:
        statuses.setdefault(r["planner"], {}).setdefault(r["status"], 0)
        statuses[r["planner"]][r["status"]] += 1
    words = list(dict.fromkeys(r["status"] for r in res.rows))
    status_rows = [{"planner": p, **{w: statuses[p].get(w, 0) for w in words}}
                   for p in res.planners]
    errors = [r for r in res.rows if r.get("error")]
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p class='meta'>{len(res.rows)} runs, {len(res.planners)} planners and strategies, "
        f"{len({r['scene'] for r in res.rows})} scenes ({', '.join(map(html.escape, res.kinds))})."
        f" Written by gwac {__version__} on "
        f"{datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC. Medians over the runs "
        f"that have a value; CSV files beside this page.</p>",
        "<h2>Solved</h2>",
        embed(plot_success(res), "success", "solved (static planners) or reached (on-line "
              "strategies), % of runs; all scenes, then per scene kind"),
        "<h2>Medians, all scenes</h2>",
        _table(overall, columns, headers),
        f"<dl class='legend'>{legend}</dl>",
    ]
    if len(res.kinds) > 1:
        parts += ["<h2>Medians per scene kind</h2>", _table(by_kind, columns, headers)]
    parts += ["<h2>Run statuses</h2>",
              _table(status_rows, ["planner", *words], ["planner", *words])]
    for m in shown:
        parts += [f"<h2>{html.escape(_label(m))}</h2>",
                  embed(plot_metric(res, m), m, f"{_label(m)}: box plots per planner")]
    if errors:
        parts += [f"<h2>Errors ({len(errors)})</h2>", _table(
            errors[:50], ["planner", "scene", "status", "error"],
            ["planner", "scene", "status", "error"])]
        if len(errors) > 50:
            parts.append(f"<p>... and {len(errors) - 50} more in runs.csv.</p>")
    parts.append("</body></html>")
    index = out / "index.html"
    index.write_text("\n".join(parts), encoding="utf-8")
    return index
