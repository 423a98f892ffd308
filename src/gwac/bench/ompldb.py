"""The results database of ``gwac bench``: SQLite in OMPL's benchmark layout.

The tables are those that OMPL's ``scripts/ompl_benchmark_statistics.py`` creates (and that
Planner Arena reads; tools that want OMPL's own status numbers and ``best_cost`` read
the per-scene copies of :func:`gwac.bench.export.export_ompl`):
``experiments`` (one row per scene),
``plannerConfigs`` (one row per planner or strategy with its settings), ``runs`` (one row per
run: ``experimentid``, ``plannerid`` and one typed column per metric, added when first
given, as the script's ``ALTER TABLE runs ADD name type``), ``progress`` and ``enums``. gwac
adds the columns ``run_key`` (the run's stable id, for ``--resume``), ``scene``,
``scene_kind``, ``scene_seed``, ``run_seed``, ``status`` (an ``ENUM``: :data:`BENCH_STATUSES`)
and ``error`` to ``runs``.

Examples
--------
>>> import sqlite3
>>> with BenchmarkDB(":memory:") as db:
...     e = db.add_experiment("env1-s0", timelimit=60.0)
...     p = db.add_planner("gwac-exact", {"planner": "gwac-exact"})
...     _ = db.add_run(e, p, "env1-s0/gwac-exact", {"time": 0.02, "solved": True,
...                    "status": "ok", "length": 141.3})
...     sorted(db.run_keys()), db.columns("runs")["length"]
(['env1-s0/gwac-exact'], 'REAL')
"""

from __future__ import annotations

import datetime
import math
import numbers
import platform
import re
import socket
import sqlite3
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import OptionError

__all__ = ["BENCH_STATUSES", "BenchmarkDB", "settings_text"]

#: The ``status`` enum of ``runs`` (``enums`` rows ``('status', k, word)``), in this order;
#: new words are only ever appended. Static planners end ``ok`` .. ``invalid_goal`` (as
#: :class:`gwac.planning.result.PlanStatus`), on-line runs ``reached`` / ``blocked`` /
#: ``timeout`` (as :class:`gwac.online.kinds.RunStatus`); the runner adds ``time_limit``
#: (stopped at the run's limit), ``error`` (the planner raised), ``crashed`` (its process
#: died) and ``skipped`` (a peer package that is not installed; no row is written for it
#: today); ``invalid_path``: a peer's path that gwac's own check refused.
BENCH_STATUSES = ("ok", "no_path", "infeasible", "invalid_start", "invalid_goal", "reached",
                  "blocked", "timeout", "time_limit", "error", "crashed", "skipped",
                  "invalid_path")

# The statements of ompl_benchmark_statistics.py (readBenchmarkLog), word for word.
_OMPL_SCHEMA = """CREATE TABLE IF NOT EXISTS experiments
    (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512),
    totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER,
    version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT,
    date DATETIME, seed VARCHAR(24), setup TEXT);
    CREATE TABLE IF NOT EXISTS plannerConfigs
    (id INTEGER PRIMARY KEY AUTOINCREMENT,
    name VARCHAR(512) NOT NULL, settings TEXT);
    CREATE TABLE IF NOT EXISTS enums
    (name VARCHAR(512), value INTEGER, description TEXT,
    PRIMARY KEY (name, value));
    CREATE TABLE IF NOT EXISTS runs
    (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
    CREATE TABLE IF NOT EXISTS progress
    (runid INTEGER, time REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE)"""

#: gwac's own columns of ``runs``, added after OMPL's three.
_GWAC_RUN_COLUMNS = {"run_key": "TEXT", "scene": "TEXT", "scene_kind": "TEXT",
                     "scene_seed": "INTEGER", "run_seed": "INTEGER", "status": "ENUM",
                     "solved": "BOOLEAN", "time": "REAL", "error": "TEXT"}

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_FIXED = {"runs": {"id", "experimentid", "plannerid"}, "progress": {"runid"},
          "experiments": {"id", "name", "totaltime", "timelimit", "memorylimit", "runcount",
                          "version", "hostname", "cpuinfo", "date", "seed", "setup"}}


def settings_text(settings: Mapping[str, Any]) -> str:
    """A planner's settings as the ``plannerConfigs.settings`` text: one ``name = value``
    line per setting, each followed by ``;`` (as OMPL's script joins a planner's common
    properties), names sorted.

    Parameters
    ----------
    settings : mapping
        Setting names and values (booleans written ``true`` / ``false``).

    Returns
    -------
    str

    Examples
    --------
    >>> settings_text({"planner": "gwac-ga", "ga.population": 30, "strict": False})
    'ga.population = 30\\n;planner = gwac-ga\\n;strict = false\\n;'
    """
    def word(v: Any) -> str:
        return str(v).lower() if isinstance(v, bool) else str(v)

    return "".join(f"{k} = {word(settings[k])}\n;" for k in sorted(settings))


def _sql_type(value: Any) -> str | None:
    """The column type a value asks for: BOOLEAN, INTEGER, REAL or TEXT (None for None)."""
    if value is None:
        return None
    if isinstance(value, bool | np.bool_):
        return "BOOLEAN"
    if isinstance(value, numbers.Integral):
        return "INTEGER"
    if isinstance(value, numbers.Real):
        return "REAL"
    if isinstance(value, str):
        return "TEXT"
    raise OptionError(f"cannot store {type(value).__name__} {value!r} in the database "
                      f"(numbers, booleans and text only)")


class BenchmarkDB:
    """A benchmark database in OMPL's layout: creates the tables, adds rows, knows which runs
    it holds.

    Rows are written inside one transaction until :meth:`commit` (or the end of a ``with``
    block, which commits unless an exception is passing).

    Parameters
    ----------
    path : str or Path
        The SQLite file (created when missing; an existing one is added to) or
        ``":memory:"``.

    Raises
    ------
    OptionError
        When the file cannot be opened as a database, or an existing database's ``status``
        enum differs from :data:`BENCH_STATUSES`.
    """

    def __init__(self, path: str | Path):
        self.path = str(path)
        try:
            self.conn = sqlite3.connect(self.path)
            self.conn.execute("PRAGMA FOREIGN_KEYS = ON")
            self.conn.executescript(_OMPL_SCHEMA)
        except sqlite3.Error as exc:
            raise OptionError(f"{self.path}: cannot open as an SQLite database ({exc})") \
                from None
        self._enums: dict[str, tuple[str, ...]] = {}
        self._cols: dict[str, dict[str, str]] = {}
        for name, _, word in self.conn.execute("SELECT * FROM enums ORDER BY name, value"):
            self._enums[name] = (*self._enums.get(name, ()), word)
        self.add_enum("status", BENCH_STATUSES)
        for name, kind in _GWAC_RUN_COLUMNS.items():
            self._ensure_column("runs", name, kind)
        self.conn.execute("CREATE UNIQUE INDEX IF NOT EXISTS runs_run_key ON runs(run_key)")
        self.conn.commit()

    # -- plumbing ---------------------------------------------------------------------------

    def __enter__(self) -> BenchmarkDB:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.commit()
        self.close()

    def commit(self) -> None:
        """Write the rows added so far to the file."""
        self.conn.commit()

    def close(self) -> None:
        """Close the database (rows not committed are dropped)."""
        self.conn.close()

    def columns(self, table: str) -> dict[str, str]:
        """The columns of a table and their declared types, in table order.

        Parameters
        ----------
        table : str
            ``experiments``, ``plannerConfigs``, ``runs``, ``progress`` or ``enums``.

        Returns
        -------
        dict
            Column name -> declared type (``REAL``, ``BOOLEAN``, ``ENUM``, ...).
        """
        rows = self.conn.execute(f"PRAGMA table_info({table})").fetchall()
        return {r[1]: r[2] for r in rows}

    def _have(self, table: str) -> dict[str, str]:
        """Lower-cased column names -> declared types (cached; SQLite names ignore case)."""
        if table not in self._cols:
            self._cols[table] = {k.lower(): v for k, v in self.columns(table).items()}
        return self._cols[table]

    def _ensure_column(self, table: str, name: str, kind: str) -> str:
        """Add column ``name`` of type ``kind`` unless it exists; return its declared type."""
        have = self._have(table)
        if name.lower() in have:
            return have[name.lower()]
        self.conn.execute(f"ALTER TABLE {table} ADD {name} {kind}")
        have[name.lower()] = kind
        return kind

    def add_enum(self, name: str, descriptions: Iterable[str]) -> None:
        """Declare an ``ENUM`` metric: ``enums`` rows ``(name, k, description)``.

        Parameters
        ----------
        name : str
            The metric (column) name.
        descriptions : iterable of str
            The words of values 0, 1, ...; a column's values may then be given as words.

        Raises
        ------
        OptionError
            When the database already has this enum with other words.
        """
        words = tuple(descriptions)
        rows = self.conn.execute("SELECT value, description FROM enums WHERE name = ? "
                                 "ORDER BY value", (name,)).fetchall()
        if rows:
            have = tuple(d for _, d in rows)
            if have != words[:len(have)]:
                raise OptionError(f"{self.path}: enum {name!r} in the database is "
                                  f"{', '.join(have)}, not {', '.join(words)}")
            words = have + words[len(have):] if len(words) > len(have) else have
        self.conn.executemany("INSERT OR IGNORE INTO enums VALUES (?, ?, ?)",
                              [(name, k, d) for k, d in enumerate(words)])
        self._enums[name] = words

    def _cell(self, table: str, name: str, value: Any) -> Any:
        """Check ``value`` against column ``name`` (adding the column if needed) and return
        what to store: 0/1 for booleans, enum words as their numbers, NaN and inf as NULL."""
        if not _NAME.match(name):
            raise OptionError(f"{name!r} is not a column name (letters, digits and _, not "
                              f"starting with a digit)")
        if name.lower() in _FIXED.get(table, set()):
            raise OptionError(f"{table}.{name} is set by the database, not by a metric")
        kind = "ENUM" if name in self._enums else _sql_type(value)
        if kind is None:  # None: stored as NULL; a column not seen yet waits for a value
            return None
        declared = self._ensure_column(table, name, kind).upper()
        if kind == "REAL" and not math.isfinite(float(value)):
            value = None  # as OMPL's script stores nan and inf
        if value is None:
            return None
        if declared == "ENUM":
            words = self._enums.get(name, ())
            if isinstance(value, str) and value in words:
                return words.index(value)
            if isinstance(value, numbers.Integral) and not isinstance(value, bool) \
                    and 0 <= int(value) < len(words):
                return int(value)
            raise OptionError(f"{table}.{name}: {value!r} is not one of "
                              f"{', '.join(words) or '(no words declared)'}")
        got = _sql_type(value)
        ok = {"BOOLEAN": {"BOOLEAN"}, "INTEGER": {"INTEGER", "BOOLEAN"},
              "REAL": {"REAL", "INTEGER"}, "TEXT": {"TEXT"}}.get(declared, {got})
        if got not in ok:
            raise OptionError(f"{table}.{name} is a {declared} column; got {value!r}")
        if got == "BOOLEAN":
            return int(bool(value))
        if got == "INTEGER":
            return int(value)
        if got == "REAL":
            return float(value)
        return value

    def _insert(self, table: str, fixed: dict[str, Any], values: Mapping[str, Any]) -> int:
        row = dict(fixed)
        for name, value in values.items():
            cell = self._cell(table, name, value)
            if name.lower() in self._have(table):
                row[name] = cell
        names = list(row)
        cur = self.conn.execute(
            f"INSERT INTO {table} ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
            [row[n] for n in names])
        return int(cur.lastrowid)

    # -- rows -------------------------------------------------------------------------------

    def add_experiment(self, name: str, *, timelimit: float, memorylimit: float = 0.0,
                       setup: str = "", seed: int | str | None = None,
                       properties: Mapping[str, Any] | None = None) -> int:
        """The ``experiments`` row of ``name`` (a scene), created when missing.

        Parameters
        ----------
        name : str
            The experiment's name (gwac writes the scene's id); an existing row of this name
            is returned as it is (a resumed experiment adds its runs there).
        timelimit : float
            Seconds per run.
        memorylimit : float
            MB per run (0: none), as OMPL writes it.
        setup : str
            Free text describing the scene.
        seed : int or str, optional
            The scene's seed (OMPL's ``seed`` column is text).
        properties : mapping, optional
            More columns (typed by their values, added to the table as needed), e.g.
            ``scene_kind``; OMPL calls them experiment properties.

        Returns
        -------
        int
            The row's ``id``.
        """
        row = self.conn.execute("SELECT id FROM experiments WHERE name = ?",
                                (name,)).fetchone()
        if row is not None:
            return int(row[0])
        fixed = {"name": name, "totaltime": 0.0, "timelimit": float(timelimit),
                 "memorylimit": float(memorylimit), "runcount": 0,
                 "version": f"gwac {__version__}", "hostname": socket.gethostname(),
                 "cpuinfo": platform.processor() or platform.machine() or None,
                 "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S"),
                 "seed": None if seed is None else str(seed), "setup": setup}
        return self._insert("experiments", fixed, properties or {})

    def add_planner(self, name: str, settings: Mapping[str, Any] | str) -> int:
        """The ``plannerConfigs`` row of ``name`` with ``settings``, created when missing.

        Parameters
        ----------
        name : str
            The planner's or strategy's name (a run's ``name``).
        settings : mapping or str
            Its settings (written by :func:`settings_text`) or the text itself.

        Returns
        -------
        int
            The row's ``id`` (the same for the same name and settings, as in OMPL's script).
        """
        text = settings if isinstance(settings, str) else settings_text(settings)
        row = self.conn.execute("SELECT id FROM plannerConfigs WHERE (name = ? AND "
                                "settings = ?)", (name, text)).fetchone()
        if row is not None:
            return int(row[0])
        cur = self.conn.execute("INSERT INTO plannerConfigs VALUES (?, ?, ?)",
                                (None, name, text))
        return int(cur.lastrowid)

    def add_run(self, experiment_id: int, planner_id: int, run_key: str,
                values: Mapping[str, Any]) -> int:
        """Add one ``runs`` row.

        Parameters
        ----------
        experiment_id, planner_id : int
            Rows of :meth:`add_experiment` and :meth:`add_planner`.
        run_key : str
            The run's stable id (:attr:`gwac.bench.experiment.Run.id`); one row per id.
        values : mapping
            Column -> value: ``time``, ``solved``, ``status`` (a word of
            :data:`BENCH_STATUSES`), ``scene``, ``scene_seed``, ``run_seed``, ``error`` and
            any metric (a new name adds a column typed by its value: ``bool`` BOOLEAN,
            ``int`` INTEGER, ``float`` REAL, ``str`` TEXT; NaN and inf are stored as NULL).

        Returns
        -------
        int
            The row's ``id`` (for :meth:`add_progress`).

        Raises
        ------
        OptionError
            For a run already in the database, a bad column name, a value of the wrong type
            for its column, or an unknown status word.
        """
        if self.conn.execute("SELECT 1 FROM runs WHERE run_key = ?", (run_key,)).fetchone():
            raise OptionError(f"run {run_key!r} is already in {self.path}")
        if "run_key" in values:
            raise OptionError("give the run's id as run_key, not among the values")
        return self._insert("runs", {"experimentid": int(experiment_id),
                                     "plannerid": int(planner_id), "run_key": run_key},
                            values)

    def add_progress(self, run_id: int, samples: Iterable[Mapping[str, Any]]) -> int:
        """Add ``progress`` rows of a run: a property's values over the run's time.

        Parameters
        ----------
        run_id : int
            A row of :meth:`add_run`.
        samples : iterable of mapping
            Each with ``time`` (seconds since the run started; one sample per time) and
            property values (new names add typed columns).

        Returns
        -------
        int
            The number of rows added.
        """
        n = 0
        for sample in samples:
            if "time" not in sample:
                raise OptionError("a progress sample needs a 'time'")
            rest = {k: v for k, v in sample.items() if k != "time"}
            self._insert("progress", {"runid": int(run_id), "time": float(sample["time"])},
                         rest)
            n += 1
        return n

    def record(self, run: Any, values: Mapping[str, Any], experiment: str | None = None) -> int:
        """Add the row of one run of an experiment, with its ``experiments`` row (its scene)
        and its ``plannerConfigs`` row made as needed.

        Parameters
        ----------
        run : gwac.bench.experiment.Run
            The run (of :meth:`gwac.bench.experiment.Experiment.expand`).
        values : mapping
            Its metrics, as for :meth:`add_run`; ``scene``, ``scene_kind``, ``scene_seed``
            and ``run_seed`` are filled in from ``run``.
        experiment : str, optional
            The experiment's name, kept in the ``experiments`` column ``bench_experiment``.

        Returns
        -------
        int
            The ``runs`` row's ``id``.
        """
        scene = run.scene
        if scene.path is not None:
            setup = f"file {scene.path}"
        else:
            setup = f"generate {scene.kind} seed {scene.seed}" + "".join(
                f" {k} {v}" for k, v in (("n_obstacles", scene.n_obstacles),
                                         ("n_moving", scene.n_moving)) if v is not None)
        props: dict[str, Any] = {"scene_kind": scene.kind}
        if experiment is not None:
            props["bench_experiment"] = experiment
        e = self.add_experiment(scene.id, timelimit=run.time_limit_s, setup=setup,
                                seed=scene.seed, properties=props)
        p = self.add_planner(run.config.name, run.config.settings())
        row = {"scene": scene.id, "scene_kind": scene.kind, "scene_seed": scene.seed,
               "run_seed": run.seed, **values}
        return self.add_run(e, p, run.id, row)

    def run_keys(self) -> set[str]:
        """The ids of the runs in the database (those ``--resume`` skips).

        Returns
        -------
        set of str
        """
        return {r[0] for r in self.conn.execute(
            "SELECT run_key FROM runs WHERE run_key IS NOT NULL")}

    def finish(self) -> None:
        """Fill in each experiment's ``runcount`` (runs per planner, the largest) and
        ``totaltime`` (sum of its runs' ``time``), make OMPL's two views
        (``bestPlannerConfigsPerExperiment``, ``bestPlannerConfigs``, as the script's
        ``computeViews``) and commit."""
        _finish(self.conn)
        self.conn.commit()


def _finish(conn: sqlite3.Connection) -> None:
    """:meth:`BenchmarkDB.finish` on a connection (without the commit)."""
    conn.execute("""UPDATE experiments SET
        runcount = COALESCE((SELECT MAX(c) FROM (SELECT COUNT(*) AS c FROM runs
            WHERE runs.experimentid = experiments.id GROUP BY plannerid)), 0),
        totaltime = COALESCE((SELECT SUM(time) FROM runs
            WHERE runs.experimentid = experiments.id), 0.0)""")
    s0 = ("SELECT plannerid, plannerConfigs.name AS plannerName, experimentid, solved, "
          "time AS total_time FROM plannerConfigs INNER JOIN experiments INNER JOIN runs "
          "ON plannerConfigs.id=runs.plannerid AND experiments.id=runs.experimentid")
    s1 = (f"SELECT plannerid, plannerName, experimentid, AVG(solved) AS avg_solved, "
          f"AVG(total_time) AS avg_total_time FROM ({s0}) GROUP BY plannerid, experimentid")
    s2 = (f"SELECT plannerid, experimentid, MIN(avg_solved) AS avg_solved, avg_total_time "
          f"FROM ({s1}) GROUP BY plannerName, experimentid ORDER BY avg_solved DESC, "
          f"avg_total_time ASC")
    conn.execute("DROP VIEW IF EXISTS bestPlannerConfigsPerExperiment")
    conn.execute(f"CREATE VIEW bestPlannerConfigsPerExperiment AS {s2}")
    s1 = (f"SELECT plannerid, plannerName, AVG(solved) AS avg_solved, "
          f"AVG(total_time) AS avg_total_time FROM ({s0}) GROUP BY plannerid")
    s2 = (f"SELECT plannerid, MIN(avg_solved) AS avg_solved, avg_total_time FROM ({s1}) "
          f"GROUP BY plannerName ORDER BY avg_solved DESC, avg_total_time ASC")
    conn.execute("DROP VIEW IF EXISTS bestPlannerConfigs")
    conn.execute(f"CREATE VIEW bestPlannerConfigs AS {s2}")
