"""One database per experiment, in OMPL's own conventions: for tools that read OMPL's
benchmark databases the way OMPL's planners fill them.

A results database of ``gwac bench run`` holds one ``experiments`` row per scene, numbers
its ``status`` words its own way (:data:`gwac.bench.ompldb.BENCH_STATUSES`) and names the
length of a path ``path_length``. Planner Arena reads it as it is. Tools that plot one
experiment per database and look for the columns that OMPL's planners write
(``solution_length``, ``best_cost`` in ``runs`` and ``progress``, ``status`` 6 for an exact
solution; ompl_benchmark_plotter is one, docs/bench.md) read the databases that
:func:`export_ompl` writes: one per experiment (scene), each a complete database in OMPL's
layout with

* ``status`` numbered as OMPL's ``PlannerStatus`` (:data:`OMPL_STATUSES`, the words of
  ``enums``), gwac's own word kept in the ``gwac_status`` column (:data:`TO_OMPL` maps one
  to the other);
* ``solution_length``: the run's ``path_length`` (OMPL's name for it);
* ``best_cost``: the cost (a column of the run, ``path_length`` by default) of a solved
  run, NULL otherwise, in ``runs`` and as one ``progress`` row at the run's ``time`` (a
  planner of gwac finds its path once: the cost does not improve over the run);
* every other column, the ``plannerConfigs`` rows of the experiment's runs, the other
  ``enums`` and OMPL's two views, as in the results database.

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
import re
import sqlite3
from pathlib import Path

from ..errors import OptionError
from .ompldb import _OMPL_SCHEMA, BENCH_STATUSES, _finish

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
#: solution for some other reason"); ``skipped`` unknown (0)
TO_OMPL = {"ok": 6, "no_path": 9, "infeasible": 4, "invalid_start": 1, "invalid_goal": 2,
           "reached": 6, "blocked": 9, "timeout": 4, "time_limit": 4, "error": 7,
           "crashed": 7, "skipped": 0, "invalid_path": 8}
assert set(TO_OMPL) == set(BENCH_STATUSES)

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def _file_name(name: str, taken: set[str]) -> str:
    """A file name for an experiment: its name with anything but letters, digits, ``.``,
    ``_`` and ``-`` as ``_``, made unique with ``-2``, ``-3``, ..."""
    base = _UNSAFE.sub("_", name).strip("._") or "experiment"
    got, k = base, 1
    while got.lower() in taken:
        k += 1
        got = f"{base}-{k}"
    taken.add(got.lower())
    return got


def _columns(con: sqlite3.Connection, table: str) -> list[tuple[str, str]]:
    return [(r[1], r[2]) for r in con.execute(f"PRAGMA table_info({table})")]


def export_ompl(results: str | Path, out: str | Path, cost: str = "path_length") -> list[Path]:
    """Write one database per experiment of ``results`` into ``out``, in OMPL's conventions
    (see the module).

    Parameters
    ----------
    results : str or Path
        A results database of ``gwac bench run`` (opened read-only).
    out : str or Path
        The folder (made if missing); its files are ``<experiment name>.db`` (characters
        other than letters, digits, ``.``, ``_`` and ``-`` written ``_``); an existing file
        of that name is replaced.
    cost : str, optional
        The ``runs`` column that gives ``best_cost`` (default ``path_length``; e.g.
        ``arrival_time`` to compare on-line strategies).

    Returns
    -------
    list of Path
        The files written, in the order of the experiments' ids (none for a database
        without experiments).

    Raises
    ------
    OptionError
        A missing file or one that is not a results database of gwac (no ``status`` words
        of :data:`~gwac.bench.ompldb.BENCH_STATUSES`), ``cost`` that is not a numeric
        column of its runs, or an ``out`` that cannot be made a folder (one line).
    """
    results = Path(results)
    if not results.is_file():
        raise OptionError(f"{results}: no such results database")
    try:
        src = sqlite3.connect(f"file:{results}?mode=ro", uri=True)
        run_cols = _columns(src, "runs")
        words = [w for (w,) in src.execute(
            "SELECT description FROM enums WHERE name = 'status' ORDER BY value")]
        experiments = src.execute("SELECT * FROM experiments ORDER BY id").fetchall()
    except sqlite3.DatabaseError as exc:
        raise OptionError(f"{results}: not a results database ({exc})") from None
    names = [c for c, _ in run_cols]
    if "status" not in names or tuple(words) != BENCH_STATUSES[:len(words)] or not words:
        src.close()
        raise OptionError(f"{results}: not a results database of gwac bench run (its runs "
                          f"have no status words of gwac's)")
    if not experiments:
        src.close()
        return []
    kinds = dict(run_cols)
    if cost not in kinds or kinds[cost].upper() not in ("REAL", "INTEGER"):
        numeric = [c for c, k in run_cols if k.upper() in ("REAL", "INTEGER")
                   and c not in ("id", "experimentid", "plannerid")]
        src.close()
        raise OptionError(f"--cost: {cost!r} is not a numeric column of {results}'s runs "
                          f"(it has: {', '.join(numeric)})")
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        src.close()
        raise OptionError(f"{out}: cannot make the folder ({exc.strerror or exc})") from None
    exp_cols = [c for c, _ in _columns(src, "experiments")]
    exp_extra = [(c, k) for c, k in _columns(src, "experiments")
                 if c not in _BASE_EXPERIMENT]
    taken: set[str] = set()
    written = []
    try:
        for row in experiments:
            exp = dict(zip(exp_cols, row, strict=True))
            path = out / f"{_file_name(str(exp['name']), taken)}.db"
            path.unlink(missing_ok=True)
            _write_one(src, path, exp, exp_extra, run_cols, words, cost)
            written.append(path)
    finally:
        src.close()
    return written


_BASE_EXPERIMENT = ("id", "name", "totaltime", "timelimit", "memorylimit", "runcount",
                    "version", "hostname", "cpuinfo", "date", "seed", "setup")
_ADDED = {"gwac_status": "TEXT", "solution_length": "REAL", "best_cost": "REAL"}


def _write_one(src: sqlite3.Connection, path: Path, exp: dict, exp_extra, run_cols, words,
               cost: str) -> None:
    """One experiment of ``src`` (its row ``exp``) and its runs as the database ``path``."""
    dst = sqlite3.connect(path)
    try:
        dst.executescript(_OMPL_SCHEMA)
        for c, k in exp_extra:
            dst.execute(f"ALTER TABLE experiments ADD {c} {k}")
        cols = list(exp)
        dst.execute(f"INSERT INTO experiments ({', '.join(cols)}) VALUES "
                    f"({', '.join('?' * len(cols))})", [exp[c] for c in cols])
        eid = exp["id"]
        for pid, name, settings in src.execute(
                "SELECT id, name, settings FROM plannerConfigs WHERE id IN "
                "(SELECT plannerid FROM runs WHERE experimentid = ?) ORDER BY id", (eid,)):
            dst.execute("INSERT INTO plannerConfigs VALUES (?, ?, ?)", (pid, name, settings))
        fixed = {"id", "experimentid", "plannerid"}
        have = {c.lower() for c, _ in run_cols}
        for c, k in run_cols:
            if c not in fixed:
                dst.execute(f"ALTER TABLE runs ADD {c} {k}")
        for c, k in _ADDED.items():
            if c not in have:
                dst.execute(f"ALTER TABLE runs ADD {c} {k}")
        names = [c for c, _ in run_cols]
        at = {c: i for i, c in enumerate(names)}
        rows = src.execute(f"SELECT {', '.join(names)} FROM runs WHERE experimentid = ? "
                           f"ORDER BY id", (eid,)).fetchall()
        out_cols = names + [c for c in _ADDED if c not in have]
        progress = []
        for r in rows:
            r = list(r)
            word = words[r[at["status"]]] if r[at["status"]] is not None else None
            r[at["status"]] = TO_OMPL.get(word, 0) if word is not None else None
            value = r[at[cost]]
            solved = bool(r[at["solved"]]) if "solved" in at else False
            best = float(value) if solved and value is not None and \
                math.isfinite(float(value)) else None
            added = {"gwac_status": word,
                     "solution_length": r[at["path_length"]] if "path_length" in at else None,
                     "best_cost": best}
            for c in _ADDED:
                if c in at:
                    r[at[c]] = added[c]
            r += [added[c] for c in _ADDED if c not in have]
            dst.execute(f"INSERT INTO runs ({', '.join(out_cols)}) VALUES "
                        f"({', '.join('?' * len(out_cols))})", r)
            if best is not None and r[at["time"]] is not None:
                progress.append((r[at["id"]], float(r[at["time"]]), best))
        # progress: the results database's own rows of these runs, then best_cost
        prog_cols = [(c, k) for c, k in _columns(src, "progress") if c not in ("runid", "time")]
        for c, k in [*prog_cols, *([("best_cost", "REAL")] if "best_cost" not in
                                   {c for c, _ in prog_cols} else [])]:
            dst.execute(f"ALTER TABLE progress ADD {c} {k}")
        pnames = ["runid", "time", *(c for c, _ in prog_cols)]
        for p in src.execute(f"SELECT {', '.join(pnames)} FROM progress WHERE runid IN "
                             f"(SELECT id FROM runs WHERE experimentid = ?)", (eid,)):
            dst.execute(f"INSERT INTO progress ({', '.join(pnames)}) VALUES "
                        f"({', '.join('?' * len(pnames))})", p)
        for runid, t, best in progress:
            cur = dst.execute("UPDATE progress SET best_cost = ? WHERE runid = ? AND time = ?",
                              (best, runid, t))
            if cur.rowcount == 0:
                dst.execute("INSERT INTO progress (runid, time, best_cost) VALUES (?, ?, ?)",
                            (runid, t, best))
        for name, value, description in src.execute(
                "SELECT name, value, description FROM enums WHERE name != 'status'"):
            dst.execute("INSERT INTO enums VALUES (?, ?, ?)", (name, value, description))
        dst.executemany("INSERT INTO enums VALUES ('status', ?, ?)", enumerate(OMPL_STATUSES))
        _finish(dst)  # the experiment's totals and OMPL's views
        dst.commit()
    finally:
        dst.close()
