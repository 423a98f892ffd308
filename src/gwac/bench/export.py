"""One database per experiment, in OMPL's own conventions: for tools that read OMPL's
benchmark databases the way OMPL's planners fill them.

A results database of ``gwac bench run`` holds one ``experiments`` row per scene, numbers
its ``status`` words its own way (:data:`gwac.bench.ompldb.BENCH_STATUSES`) and names the
length of a path ``path_length``. Planner Arena reads it as it is. Tools that plot one
experiment per database and look for the columns that OMPL's planners write
(``best_cost`` in ``progress``; ``solution_length`` of the runs with ``status`` 6, an exact
solution; ompl_benchmark_plotter is one, docs/bench.md) read the databases that
:func:`export_ompl` writes: one per experiment (scene), each a complete database in OMPL's
layout with

* ``status`` numbered as OMPL's ``PlannerStatus`` (:data:`OMPL_STATUSES`, the words of
  ``enums``), gwac's own word kept in the ``gwac_status`` column (:data:`TO_OMPL` maps one
  to the other);
* ``solution_length``: the run's ``path_length`` (OMPL's name for it);
* ``best_cost``: the cost (a column of the run, ``path_length`` by default) of a solved
  run, NULL otherwise, in ``runs`` and in ``progress``: a row at the run's ``time``, and on
  the run's own later ``progress`` rows (a planner of gwac finds its path once: the cost
  does not improve over the run);
* every other column, the ``plannerConfigs`` rows of the experiment's runs, the other
  ``enums`` and OMPL's two views, as in the results database (columns of its own named
  ``gwac_status``, ``solution_length`` or ``best_cost`` are replaced).

Examples
--------
>>> import sqlite3, tempfile
>>> from pathlib import Path
>>> from gwac.bench.ompldb import BenchmarkDB
>>> tmp = Path(tempfile.mkdtemp())
>>> with BenchmarkDB(tmp / "r.db") as db:
...     e = db.add_experiment("env1-s0", timelimit=60.0)
...     p = db.add_planner("gwac-exact", {"planner": "gwac-exact"})
...     _ = db.add_run(e, p, "env1-s0/gwac-exact", {"time": 0.02, "solved": True,
...                    "status": "ok", "path_length": 141.3})
...     db.finish()
>>> [f.name for f in export_ompl(tmp / "r.db", tmp / "one")]
['env1-s0.db']
>>> con = sqlite3.connect(tmp / "one" / "env1-s0.db")
>>> con.execute("SELECT status, gwac_status, solution_length, best_cost FROM runs").fetchall()
[(6, 'ok', 141.3, 141.3)]
>>> con.execute("SELECT runid, time, best_cost FROM progress").fetchall()
[(1, 0.02, 141.3)]
>>> con.close()
"""

from __future__ import annotations

import math
import os
import re
import sqlite3
import tempfile
from pathlib import Path

from ..errors import OptionError
from .ompldb import _FIXED, _OMPL_SCHEMA, BENCH_STATUSES, _finish
from .results import NUMERIC_TYPES, _columns, open_readonly

__all__ = ["OMPL_STATUSES", "TO_OMPL", "export_ompl"]

#: OMPL's ``PlannerStatus`` values 0, 1, ... (``ompl/base/PlannerStatus.h``), as the words
#: of the ``status`` enum (those of ``PlannerStatus::asString`` for 1-6; 0 and 7-9 named
#: after the enum's constants)
OMPL_STATUSES = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
                 "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort",
                 "Infeasible")

#: gwac's ``status`` words as OMPL's ``PlannerStatus`` values: a path found (``ok``) or the
#: goal reached on-line (``reached``) is an exact solution (6); a goal that cannot be
#: reached (``no_path`` of the exact planner, ``blocked`` on-line) infeasible (9); a GA that
#: found no feasible path (``infeasible``), an on-line run not at the goal by its
#: ``timeout_s`` and a run stopped at its limit (``time_limit``) a timeout, as OMPL calls a
#: planner that failed to find a solution (4); a planner that raised or whose process died a
#: crash (7); a peer's path that gwac refused (``invalid_path``) an abort (8, "did not find a
#: solution for some other reason"); ``skipped`` unknown (0). A run without a status word
#: (NULL, or a number the database's enum does not name) is unknown (0) too.
TO_OMPL = {"ok": 6, "no_path": 9, "infeasible": 4, "invalid_start": 1, "invalid_goal": 2,
           "reached": 6, "blocked": 9, "timeout": 4, "time_limit": 4, "error": 7,
           "crashed": 7, "skipped": 0, "invalid_path": 8}
assert set(TO_OMPL) == set(BENCH_STATUSES)

#: The columns of ``runs`` that the export writes itself.
_ADDED = {"gwac_status": "TEXT", "solution_length": "REAL", "best_cost": "REAL"}
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_NAME_MAX = 200  # characters of a file's name before ``-k`` and ``.db``


def _q(name: str) -> str:
    """An SQL identifier, quoted (a foreign database's column names may be anything)."""
    return '"' + str(name).replace('"', '""') + '"'


def _file_name(name: str, taken: set[str]) -> str:
    """A file name for an experiment: its name with anything but letters, digits, ``.``,
    ``_`` and ``-`` as ``_``, leading and trailing ``.`` and ``_`` dropped (``experiment``
    when nothing is left), at most 200 characters, made unique (ignoring case, as some file
    systems do) with ``-2``, ``-3``, ..."""
    base = (_UNSAFE.sub("_", name).strip("._") or "experiment")[:_NAME_MAX]
    got, k = base, 1
    while got.lower() in taken:
        k += 1
        got = f"{base}-{k}"
    taken.add(got.lower())
    return got


def export_ompl(results: str | Path, out: str | Path, cost: str = "path_length") -> list[Path]:
    """Write one database per experiment of ``results`` into ``out``, in OMPL's conventions
    (see the module).

    Parameters
    ----------
    results : str or Path
        A results database of ``gwac bench run`` (opened read-only).
    out : str or Path
        The folder (made if missing); its files are ``<experiment name>.db`` (see
        :func:`_file_name`). A file of that name is replaced (each is written beside it
        first, then moved into place); other files are left as they are.
    cost : str, optional
        The numeric ``runs`` column that gives ``best_cost`` (default ``path_length``; e.g.
        ``arrival_time`` to compare on-line strategies; case as SQLite's, ignored).

    Returns
    -------
    list of Path
        The files written, in the order of the experiments' ids (none for a database
        without experiments).

    Raises
    ------
    OptionError
        One line naming the file: a missing file, or one that is not a results database of
        gwac (no ``runs`` with ``status``, ``solved`` and ``time``, no status words of
        :data:`~gwac.bench.ompldb.BENCH_STATUSES`, words this gwac does not know), ``cost``
        that is not a numeric column of its runs, an output file that would be the results
        database itself, or an ``out`` or file that cannot be written (``cannot export``).
    """
    results = Path(results)
    src = open_readonly(results)
    try:
        return _export(src, results, Path(out), cost)
    except sqlite3.DatabaseError as exc:
        raise OptionError(f"{results}: not a results database ({exc})") from None
    finally:
        src.close()


def _export(src: sqlite3.Connection, results: Path, out: Path, cost: str) -> list[Path]:
    tables = {t: _columns(src, t) for t in ("experiments", "plannerConfigs", "runs",
                                            "progress", "enums")}
    runs = tables["runs"]
    low = {c.lower(): c for c in runs}
    need = {"experiments": ("id", "name"), "plannerConfigs": ("id", "name", "settings"),
            "runs": ("id", "experimentid", "plannerid", "status", "solved", "time"),
            "progress": ("runid", "time"), "enums": ("name", "value", "description")}
    missing = [t for t, cols in tables.items() if not cols] + [
        f"{t}.{c}" for t, cs in need.items() if tables[t] for c in cs
        if c not in {k.lower() for k in tables[t]}]
    if missing:
        raise OptionError(f"{results}: not a results database of gwac bench run (no "
                          f"{', '.join(missing)})")
    words = dict(src.execute("SELECT value, description FROM enums WHERE name = 'status'"))
    if not words or words.get(0) != BENCH_STATUSES[0]:
        raise OptionError(f"{results}: not a results database of gwac bench run (its status "
                          f"enum is not gwac's)")
    unknown = sorted(set(words.values()) - set(TO_OMPL))
    if unknown:
        raise OptionError(f"{results}: status words this gwac does not know: "
                          f"{', '.join(unknown)} (written by a newer gwac?)")
    experiments = src.execute("SELECT * FROM experiments ORDER BY id").fetchall()
    if not experiments:
        return []
    key = low.get(cost.lower())
    if key is None or runs[key] not in NUMERIC_TYPES:
        numeric = [c for c, k in runs.items() if k in NUMERIC_TYPES
                   and c.lower() not in _FIXED["runs"]]
        have = ", ".join(numeric) or "none"
        if cost == "path_length":  # the default: the user named no column
            raise OptionError(f"{results}: its runs have no numeric path_length column for "
                              f"best_cost (give --cost COLUMN; it has: {have})")
        raise OptionError(f"{results}: --cost: {cost!r} is not a numeric column of its runs "
                          f"(it has: {have})")
    exp_cols = list(tables["experiments"])
    names = [dict(zip(exp_cols, row, strict=True)) for row in experiments]
    taken: set[str] = set()
    targets = [out / f"{_file_name(str(e['name']), taken)}.db" for e in names]
    try:
        out.mkdir(parents=True, exist_ok=True)
        src_file = results.resolve()
        for path in targets:
            if path.exists() and os.path.samefile(path, src_file):
                raise OptionError(f"{path}: is the results database itself (export into "
                                  f"another folder)")
        for exp, path in zip(names, targets, strict=True):
            fd, tmp = tempfile.mkstemp(suffix=".db.part", dir=out)
            os.close(fd)
            try:
                _write_one(src, Path(tmp), exp, tables, low, words, key)
                os.replace(tmp, path)
            finally:
                Path(tmp).unlink(missing_ok=True)
    except (OSError, sqlite3.OperationalError) as exc:
        where = getattr(exc, "filename", None) or out
        raise OptionError(f"{where}: cannot export ({getattr(exc, 'strerror', None) or exc})") \
            from None
    return targets


def _write_one(src: sqlite3.Connection, path: Path, exp: dict, tables: dict, low: dict,
               words: dict, cost: str) -> None:
    """One experiment of ``src`` (its row ``exp``) and its runs as the database ``path``."""
    dst = sqlite3.connect(path)
    try:
        dst.executescript(_OMPL_SCHEMA)
        _add_columns(dst, "experiments", tables["experiments"], _FIXED["experiments"])
        cols = list(exp)
        dst.execute(f"INSERT INTO experiments ({', '.join(map(_q, cols))}) VALUES "
                    f"({', '.join('?' * len(cols))})", [exp[c] for c in cols])
        eid = exp["id"]
        dst.executemany("INSERT INTO plannerConfigs VALUES (?, ?, ?)", src.execute(
            "SELECT id, name, settings FROM plannerConfigs WHERE id IN "
            "(SELECT plannerid FROM runs WHERE experimentid = ?) ORDER BY id", (eid,)))
        # runs: every column of the results database, status renumbered, three more
        keep = [c for c in tables["runs"] if c.lower() not in _ADDED]
        _add_columns(dst, "runs", {c: tables["runs"][c] for c in keep}, _FIXED["runs"])
        _add_columns(dst, "runs", _ADDED)
        at = {c: i for i, c in enumerate(keep)}
        st, solved, t_col = at[low["status"]], at[low["solved"]], at[low["time"]]
        length = at.get(low.get("path_length", ""))
        out_cols = ", ".join([*map(_q, keep), *_ADDED])
        marks = ", ".join("?" * (len(keep) + len(_ADDED)))
        rows, best_at = [], []
        for r in src.execute(f"SELECT {', '.join(map(_q, keep))} FROM runs WHERE "
                             f"experimentid = ? ORDER BY id", (eid,)):
            r = list(r)
            word = words.get(r[st]) if isinstance(r[st], int) else None
            r[st] = TO_OMPL.get(word, 0)
            best = _number(r[at[cost]]) if r[solved] else None
            rows.append([*r, word, None if length is None else r[length], best])
            if best is not None:
                best_at.append((r[at[low["id"]]], _number(r[t_col]), best))
        dst.executemany(f"INSERT INTO runs ({out_cols}) VALUES ({marks})", rows)
        # progress: the runs' own rows, then best_cost at the run's time and on later rows
        pcols = [c for c in tables["progress"] if c.lower() not in ("runid", "time",
                                                                       "best_cost")]
        _add_columns(dst, "progress", {**{c: tables["progress"][c] for c in pcols},
                                       "best_cost": "REAL"})
        pnames = ", ".join(map(_q, ["runid", "time", *pcols]))
        dst.executemany(f"INSERT INTO progress ({pnames}) VALUES "
                        f"({', '.join('?' * (2 + len(pcols)))})",
                        src.execute(f"SELECT {pnames} FROM progress WHERE runid IN "
                                    f"(SELECT id FROM runs WHERE experimentid = ?)", (eid,)))
        for runid, t, best in best_at:
            if t is None:
                continue  # (no time to put the progress row at)
            dst.execute("INSERT OR IGNORE INTO progress (runid, time) VALUES (?, ?)",
                        (runid, t))
            dst.execute("UPDATE progress SET best_cost = ? WHERE runid = ? AND time >= ?",
                        (best, runid, t))
        dst.executemany("INSERT INTO enums VALUES (?, ?, ?)", src.execute(
            "SELECT name, value, description FROM enums WHERE name != 'status'"))
        dst.executemany("INSERT INTO enums VALUES ('status', ?, ?)", enumerate(OMPL_STATUSES))
        _finish(dst)  # the experiment's totals and OMPL's views
        dst.commit()
    finally:
        dst.close()


def _add_columns(dst: sqlite3.Connection, table: str, columns: dict[str, str],
                 skip: frozenset | set = frozenset()) -> None:
    """``ALTER TABLE table ADD name type`` for each of ``columns`` (name -> declared type)
    whose lower-cased name is not in ``skip`` (the columns the schema already has)."""
    for c, k in columns.items():
        if c.lower() not in skip:
            dst.execute(f"ALTER TABLE {table} ADD {_q(c)} {k}")


def _number(value) -> float | None:
    """A finite number as a float, else None (text, NULL, NaN stored as text)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
