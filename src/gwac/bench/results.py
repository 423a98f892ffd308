"""Reading a results database of ``gwac bench run``: its runs as a table, the medians per
planner, CSV export.

:func:`load_results` reads the ``runs`` rows of a database in OMPL's layout
(:mod:`gwac.bench.ompldb`) with their planner's name (``plannerConfigs``), their scene and
its kind, the ``status`` word (from ``enums``) and every metric column. It reads any database
in that layout: one written by OMPL's own ``ompl_benchmark_statistics.py`` has no ``scene``,
``scene_kind`` or ``status`` columns, and the experiment's name then stands for the scene (the
kind is the experiment's ``scene_kind`` property where it has one, else ``all``).

Examples
--------
>>> from gwac.bench.ompldb import BenchmarkDB
>>> with BenchmarkDB(":memory:") as db:
...     e = db.add_experiment("env1-s0", timelimit=60.0, properties={"scene_kind": "env1"})
...     p = db.add_planner("gwac-exact", {"planner": "gwac-exact"})
...     q = db.add_planner("gwac-ga", {"planner": "gwac-ga"})
...     _ = db.add_run(e, p, "a", {"time": 0.02, "solved": True, "status": "ok",
...                    "length_ratio": 1.0})
...     _ = db.add_run(e, q, "b", {"time": 0.30, "solved": True, "status": "ok",
...                    "length_ratio": 1.02})
...     _ = db.add_run(e, q, "c", {"time": 0.50, "solved": False, "status": "no_path"})
...     res = read_results(db.conn)
>>> res.planners, res.kinds
(['gwac-exact', 'gwac-ga'], ['env1'])
>>> res.success("gwac-ga"), res.median("time", "gwac-ga")
(0.5, 0.4)
>>> res.values("length_ratio", "gwac-ga").tolist()
[1.02]
"""

from __future__ import annotations

import csv
import math
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OptionError

__all__ = ["BenchResults", "load_results", "read_results", "DEFAULT_METRICS",
           "METRIC_LABELS", "write_csv"]

#: The metrics a report shows by default, in this order (those a database has).
DEFAULT_METRICS = ("time", "path_length", "length_ratio", "arrival_time", "arrival_ratio",
                   "min_clearance", "avoidable", "unavoidable", "waits", "accelerations",
                   "maneuvers", "memory")

#: Axis labels of the metrics gwac writes (others are shown by their column name).
METRIC_LABELS = {
    "time": "time (s): planning; on-line rows the total decision time",
    "path_length": "path length (m)",
    "length_ratio": "path length / exact optimum",
    "arrival_time": "arrival time (s)",
    "arrival_ratio": "arrival time / time-optimal bound",
    "arrival_ratio_cruise": "arrival time / time-optimal at cruise",
    "min_clearance": "min clearance (m)",
    "avoidable": "avoidable collisions",
    "unavoidable": "unavoidable contacts",
    "waits": "waits", "accelerations": "accelerations", "maneuvers": "maneuvers",
    "memory": "peak memory (MB)", "wall_time": "wall time (s)",
    "plan_time": "global planning time (s)",
}

# Columns that identify a run rather than measure it.
_KEYS = {"id", "experimentid", "plannerid", "run_key", "scene", "scene_kind", "scene_seed",
         "run_seed", "status", "error", "solved"}


@dataclass
class BenchResults:
    """The runs of a results database.

    Attributes
    ----------
    rows : list of dict
        One per run: ``planner``, ``scene``, ``scene_kind``, ``status`` (a word), ``solved``
        (bool), ``scene_seed``, ``run_seed``, ``error``, the metric columns and the text
        columns (None where NULL).
    metrics : list of str
        The numeric metric columns, in the database's order.
    source : str
        Where the rows came from (for messages).
    texts : list of str
        The text columns (``TEXT`` or ``VARCHAR``) other than the identifying ones: gwac
        writes ``stopped`` (why a GA run stopped) and ``ompl_status``; in the database's
        order.
    """

    rows: list[dict[str, Any]]
    metrics: list[str]
    source: str = ""
    texts: list[str] = field(default_factory=list)

    @cached_property
    def planners(self) -> list[str]:
        """The planners' and strategies' names: the static planners, then the on-line
        runs (``simulate-*``), each in the order of their first row."""
        seen = list(dict.fromkeys(r["planner"] for r in self.rows))
        return sorted(seen, key=lambda n: n.startswith("simulate-"))

    @cached_property
    def kinds(self) -> list[str]:
        """The scene kinds (``env1``, ``env2``, ``file``, ...), in the order first seen."""
        return list(dict.fromkeys(r["scene_kind"] for r in self.rows))

    @cached_property
    def _by(self) -> dict[tuple[str | None, str | None], list[dict[str, Any]]]:
        """The rows by (planner, kind), None standing for all: one pass over the rows, so
        that the tables and figures do not scan them once per planner, kind and metric."""
        out: dict[tuple[str | None, str | None], list[dict[str, Any]]] = {}
        for r in self.rows:
            for key in ((None, None), (r["planner"], None), (None, r["scene_kind"]),
                        (r["planner"], r["scene_kind"])):
                out.setdefault(key, []).append(r)
        return out

    def select(self, planner: str | None = None, kind: str | None = None
               ) -> list[dict[str, Any]]:
        """The rows of one planner and/or one scene kind.

        Parameters
        ----------
        planner : str, optional
            A name of :attr:`planners` (None: all).
        kind : str, optional
            A name of :attr:`kinds` (None: all).

        Returns
        -------
        list of dict
        """
        return list(self._by.get((planner, kind), ()))

    def values(self, metric: str, planner: str | None = None,
               kind: str | None = None) -> np.ndarray:
        """The finite values of a metric over the selected rows.

        Parameters
        ----------
        metric : str
            A column of :attr:`metrics`.
        planner, kind : str, optional
            As for :meth:`select`.

        Returns
        -------
        numpy.ndarray
            float64, NULL and non-finite values left out.
        """
        out = [float(r[metric]) for r in self.select(planner, kind)
               if r.get(metric) is not None and math.isfinite(float(r[metric]))]
        return np.asarray(out, dtype=float)

    def success(self, planner: str | None = None, kind: str | None = None) -> float:
        """The fraction of the selected runs that are solved (NaN for none).

        Parameters
        ----------
        planner, kind : str, optional
            As for :meth:`select`.

        Returns
        -------
        float
        """
        rows = self.select(planner, kind)
        return sum(bool(r["solved"]) for r in rows) / len(rows) if rows else math.nan

    def median(self, metric: str, planner: str | None = None,
               kind: str | None = None) -> float:
        """The median of a metric over the selected rows (NaN when it has no value).

        Parameters
        ----------
        metric : str
            A column of :attr:`metrics`.
        planner, kind : str, optional
            As for :meth:`select`.

        Returns
        -------
        float
        """
        v = self.values(metric, planner, kind)
        return float(np.median(v)) if v.size else math.nan

    def present(self, metrics: Sequence[str] | None = None) -> list[str]:
        """The metrics of ``metrics`` (default :data:`DEFAULT_METRICS`) that have a value in
        some row.

        Parameters
        ----------
        metrics : sequence of str, optional
            The metrics asked for.

        Returns
        -------
        list of str
        """
        wanted = DEFAULT_METRICS if metrics is None else metrics
        return [m for m in wanted if m in self.metrics and self.values(m).size]

    def summary(self, metrics: Sequence[str] | None = None, *, by_kind: bool = False
                ) -> list[dict[str, Any]]:
        """The table of medians: one row per planner (and scene kind), with ``runs``,
        ``solved`` (a fraction) and the median of each metric.

        Parameters
        ----------
        metrics : sequence of str, optional
            The metrics (default: :meth:`present`).
        by_kind : bool, optional
            One row per planner and scene kind (else per planner over all scenes).

        Returns
        -------
        list of dict
            Keys ``planner``, ``scene_kind`` ("all" when not by kind), ``runs``, ``solved``,
            then the metrics.
        """
        metrics = self.present() if metrics is None else list(metrics)
        kinds: list[str | None] = list(self.kinds) if by_kind else [None]
        out = []
        for planner in self.planners:
            for kind in kinds:
                rows = self.select(planner, kind)
                if not rows:
                    continue
                row: dict[str, Any] = {"planner": planner,
                                       "scene_kind": "all" if kind is None else kind,
                                       "runs": len(rows), "solved": self.success(planner, kind)}
                row.update({m: self.median(m, planner, kind) for m in metrics})
                out.append(row)
        return out

    def to_csv(self, path: str | Path) -> Path:
        """Write every run as a CSV row (the identifying columns, the metrics, then the text
        columns).

        Parameters
        ----------
        path : str or Path
            The file to write.

        Returns
        -------
        Path
        """
        cols = ["planner", "scene", "scene_kind", "scene_seed", "run_seed", "status",
                "solved", *self.metrics, *self.texts, "error"]
        return write_csv(self.rows, cols, path)


def write_csv(rows: list[dict[str, Any]], columns: list[str], path: str | Path) -> Path:
    """Write ``rows`` as CSV with the header ``columns`` (a missing value, None or NaN, is
    an empty field).

    Parameters
    ----------
    rows : list of dict
        The rows.
    columns : list of str
        Their keys to write, in order.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
    """
    path = Path(path)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if (v := r.get(c)) is None or (isinstance(v, float)
                                                          and math.isnan(v)) else v
                        for c in columns])
    return path


def _columns(conn: sqlite3.Connection, table: str) -> dict[str, str]:
    return {r[1]: (r[2] or "").upper() for r in conn.execute(f"PRAGMA table_info({table})")}


#: Declared column types read as numbers (metrics).
NUMERIC_TYPES = ("REAL", "INTEGER", "FLOAT", "DOUBLE", "INT")


def open_readonly(path: str | Path) -> sqlite3.Connection:
    """An existing SQLite file opened read-only (its path as a ``file:`` URI, so that ``#``,
    ``?`` and ``%`` in it are the file's name), or an :class:`OptionError` naming it."""
    path = Path(path)
    if not path.is_file():
        raise OptionError(f"{path}: no such results database")
    try:
        return sqlite3.connect(path.resolve().as_uri() + "?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise OptionError(f"{path}: cannot open ({exc})") from None


def read_results(conn: sqlite3.Connection, source: str = "") -> BenchResults:
    """The runs of an open results database.

    Parameters
    ----------
    conn : sqlite3.Connection
        A database in OMPL's benchmark layout.
    source : str, optional
        Its name, for messages.

    Returns
    -------
    BenchResults

    Raises
    ------
    OptionError
        When it has no ``runs`` and ``plannerConfigs`` tables.
    """
    cols = _columns(conn, "runs")
    if not cols or not _columns(conn, "plannerConfigs"):
        raise OptionError(f"{source or 'the database'}: not a benchmark results database "
                          f"(no runs / plannerConfigs tables)")
    statuses: dict[int, str] = {}
    if _columns(conn, "enums"):
        statuses = {int(v): str(d) for v, d in conn.execute(
            "SELECT value, description FROM enums WHERE name = 'status'")}
    metrics = [c for c, t in cols.items() if c not in _KEYS and t in NUMERIC_TYPES]
    texts = [c for c, t in cols.items() if c not in _KEYS
             and (t.upper() == "TEXT" or "CHAR" in t.upper())]
    names = list(cols)
    quoted = ", ".join('r."' + c.replace('"', '""') + '"' for c in names)
    kind = "e.scene_kind" if "scene_kind" in _columns(conn, "experiments") else "NULL"
    query = (f"SELECT p.name, e.name, {kind}, {quoted}"
             + " FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid "
               "LEFT JOIN experiments e ON e.id = r.experimentid ORDER BY r.id")
    rows = []
    for rec in conn.execute(query):
        r = dict(zip(names, rec[3:], strict=True))
        status = r.get("status")
        solved = bool(r.get("solved")) if r.get("solved") is not None else False
        rows.append({**r, "planner": rec[0],
                     "scene": r.get("scene") or rec[1] or "",
                     "scene_kind": r.get("scene_kind") or rec[2] or "all",
                     "status": statuses.get(int(status), str(status)) if status is not None
                     else ("solved" if solved else "unsolved"),
                     "solved": solved})
    return BenchResults(rows=rows, metrics=metrics, source=source, texts=texts)


def load_results(path: str | Path) -> BenchResults:
    """The runs of a results database file (opened read-only).

    Parameters
    ----------
    path : str or Path
        The SQLite file (``gwac bench run --out``, or one of OMPL's).

    Returns
    -------
    BenchResults

    Raises
    ------
    OptionError
        A missing file, or one that is not a results database (one line naming it).
    """
    path = Path(path)
    conn = open_readonly(path)
    try:
        return read_results(conn, str(path))
    except sqlite3.DatabaseError as exc:
        raise OptionError(f"{path}: not a results database ({exc})") from exc
    finally:
        conn.close()
