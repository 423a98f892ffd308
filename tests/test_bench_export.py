"""gwac bench export: one database per experiment in OMPL's own conventions (PlannerStatus
numbers, solution_length, best_cost in runs and progress), checked cell by cell against the
results database, with the queries that ompl_benchmark_plotter's source makes, and from the
command line."""

from __future__ import annotations

import contextlib
import io
import math
import sqlite3

import numpy as np
import pytest

from gwac.bench.export import OMPL_STATUSES, TO_OMPL, export_ompl
from gwac.bench.ompldb import BENCH_STATUSES, BenchmarkDB
from gwac.cli import main
from gwac.errors import OptionError

NAMES = ("env1-s0", "env1/s1", "env1_s1", "maps: room 2")  # two that read alike as files


def _fill(path):
    """Random runs of two planners in four experiments, every status word, some progress
    rows and one more enum; returns the progress rows written."""
    rng = np.random.default_rng(20261217)
    progress = []
    with BenchmarkDB(path) as db:
        db.add_enum("stopped", ("generations", "stall", "budget"))
        pids = [db.add_planner(p, {"planner": p}) for p in ("alpha", "beta")]
        db.add_planner("unused", {"planner": "unused"})
        for k, name in enumerate(NAMES):
            e = db.add_experiment(name, timelimit=10.0, properties={"scene_kind": f"kind{k % 2}"})
            for j in range(int(rng.integers(3, 8))):
                word = str(rng.choice(BENCH_STATUSES))
                solved = word in ("ok", "reached")
                values = {"time": float(rng.lognormal(-3.0, 1.0)), "solved": solved,
                          "status": word, "scene": name,
                          "path_length": float(rng.uniform(10, 50)) if solved or
                          rng.random() < 0.3 else math.nan,
                          "arrival_time": float(rng.uniform(5, 20)) if rng.random() < 0.7
                          else math.nan,
                          "stopped": str(rng.choice(["generations", "stall", "budget"]))}
                rid = db.add_run(e, pids[j % 2], f"{name}/{j}", values)
                if rng.random() < 0.3:  # progress before, at and after the run's time
                    t = values["time"]
                    samples = [{"time": t * f, "iterations": i}
                               for i, f in enumerate((0.5, 1.0, 1.5))]
                    db.add_progress(rid, samples)
                    progress += [(rid, s["time"], s["iterations"]) for s in samples]
        db.finish()
    return progress


def _rows(con, sql, *args):
    cur = con.execute(sql, args)
    names = [d[0] for d in cur.description]
    return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]


@pytest.fixture
def exported(tmp_path):
    progress = _fill(tmp_path / "r.db")
    files = export_ompl(tmp_path / "r.db", tmp_path / "one")
    return tmp_path / "r.db", files, progress


def test_one_database_per_experiment_with_unique_names(exported):
    _, files, _ = exported
    assert [f.name for f in files] == ["env1-s0.db", "env1_s1.db", "env1_s1-2.db",
                                       "maps_room_2.db"]
    for f, name in zip(files, NAMES, strict=True):
        con = sqlite3.connect(f)
        assert [r[0] for r in con.execute("SELECT name FROM experiments")] == [name]
        con.close()


def test_every_cell_is_the_results_databases_or_its_ompl_counterpart(exported):
    src_path, files, progress = exported
    src = sqlite3.connect(src_path)
    words = [w for (w,) in src.execute(
        "SELECT description FROM enums WHERE name = 'status' ORDER BY value")]
    seen_before = seen_after = 0  # progress rows of solved runs before / after their time
    for f in files:
        con = sqlite3.connect(f)
        (exp,) = _rows(con, "SELECT * FROM experiments")
        (want,) = _rows(src, "SELECT * FROM experiments WHERE id = ?", exp["id"])
        assert exp == want  # properties, runcount and totaltime too (this experiment's own)
        runs = _rows(con, "SELECT * FROM runs ORDER BY id")
        srcs = _rows(src, "SELECT * FROM runs WHERE experimentid = ? ORDER BY id", exp["id"])
        assert [r["id"] for r in runs] == [r["id"] for r in srcs] and runs
        for r, s in zip(runs, srcs, strict=True):
            word = words[s["status"]]
            assert r["status"] == TO_OMPL[word] and r["gwac_status"] == word
            assert r["solution_length"] == s["path_length"]
            ok = word in ("ok", "reached") and s["path_length"] is not None
            assert r["best_cost"] == (s["path_length"] if ok else None)
            assert {k: v for k, v in r.items() if k in s and k != "status"} == \
                {k: v for k, v in s.items() if k != "status"}
        pids = {r["plannerid"] for r in runs}
        assert {r[0] for r in con.execute("SELECT id FROM plannerConfigs")} == pids
        assert [r[1] for r in con.execute(
            "SELECT value, description FROM enums WHERE name = 'status' ORDER BY value")] == \
            list(OMPL_STATUSES)
        assert con.execute("SELECT description FROM enums WHERE name = 'stopped' "
                           "ORDER BY value").fetchall() == [("generations",), ("stall",),
                                                           ("budget",)]
        # progress: the results database's rows, and best_cost at each solved run's time
        ids = {r["id"] for r in runs}
        prog = {(p["runid"], p["time"]): p for p in _rows(con, "SELECT * FROM progress")}
        for rid, t, it in progress:
            if rid in ids:
                assert prog[(rid, t)]["iterations"] == it
        by_id = {r["id"]: r for r in runs}
        for (rid, t), p in prog.items():  # the cost from the run's time on, none before
            r = by_id[rid]
            late = r["best_cost"] is not None and t >= r["time"]
            assert p["best_cost"] == (r["best_cost"] if late else None)
        assert all((r["id"], r["time"]) in prog for r in runs if r["best_cost"] is not None)
        seen_before += sum(by_id[rid]["best_cost"] is not None and t < by_id[rid]["time"]
                           for rid, t in prog)
        seen_after += sum(by_id[rid]["best_cost"] is not None and t > by_id[rid]["time"]
                          for rid, t in prog)
        assert con.execute("SELECT COUNT(*) FROM bestPlannerConfigsPerExperiment").fetchone()[0] \
            == len(pids)
        con.close()
    src.close()
    assert seen_before and seen_after  # the data had both


def test_the_queries_of_ompl_benchmark_plotter_find_the_costs(exported):
    """The plotter's cost over time: per run, the best_cost of its latest progress row up to
    a time; without progress, the solution_length of the runs with status 6."""
    _, files, _ = exported
    for f in files:
        con = sqlite3.connect(f)
        for pid, in con.execute("SELECT id FROM plannerConfigs"):
            runs = _rows(con, "SELECT id, time, best_cost, gwac_status, solution_length "
                              "FROM runs WHERE plannerid = ?", pid)
            ids = ",".join(str(r["id"]) for r in runs)
            late = max(r["time"] for r in runs) + 1.0
            got = sorted(c for (c,) in con.execute(
                f"SELECT a.best_cost FROM (SELECT MAX(time), best_cost FROM progress WHERE "
                f"time <= {late} AND runid IN ({ids}) GROUP BY runid) a") if c is not None)
            assert got == sorted(r["best_cost"] for r in runs if r["best_cost"] is not None)
            exact = con.execute("SELECT time, solution_length FROM runs WHERE plannerid = ? "
                                "AND status = 6", (pid,)).fetchall()
            assert sorted(exact) == sorted((r["time"], r["solution_length"]) for r in runs
                                           if r["gwac_status"] in ("ok", "reached"))
        con.close()


def test_cost_from_another_column_and_bad_ones(tmp_path):
    _fill(tmp_path / "r.db")
    files = export_ompl(tmp_path / "r.db", tmp_path / "one", cost="arrival_time")
    for f in files:
        con = sqlite3.connect(f)
        for best, arrival, word in con.execute(
                "SELECT best_cost, arrival_time, gwac_status FROM runs"):
            assert best == (arrival if word in ("ok", "reached") else None)
        con.close()
    with pytest.raises(OptionError, match=r"--cost: 'scene' is not a numeric column .* "
                                          r"path_length"):
        export_ompl(tmp_path / "r.db", tmp_path / "two", cost="scene")
    con = sqlite3.connect(tmp_path / "r.db")  # no path_length: the default has nothing
    con.execute("ALTER TABLE runs DROP COLUMN path_length")
    con.commit()
    con.close()
    with pytest.raises(OptionError, match=r"r\.db: its runs have no numeric path_length "
                                          r"column for best_cost \(give --cost COLUMN; it "
                                          r"has: .*arrival_time"):
        export_ompl(tmp_path / "r.db", tmp_path / "two")
    with pytest.raises(OptionError, match="no such results database"):
        export_ompl(tmp_path / "missing.db", tmp_path / "two")
    ompl = tmp_path / "ompl.db"  # OMPL's own: no status words of gwac's
    con = sqlite3.connect(ompl)
    con.executescript("CREATE TABLE experiments (id INTEGER PRIMARY KEY, name TEXT);"
                      "CREATE TABLE runs (id INTEGER PRIMARY KEY, time REAL);"
                      "CREATE TABLE enums (name TEXT, value INTEGER, description TEXT)")
    con.close()
    with pytest.raises(OptionError, match="not a results database of gwac bench run"):
        export_ompl(ompl, tmp_path / "two")
    (tmp_path / "junk.db").write_text("not sqlite")
    with pytest.raises(OptionError, match="not a results database"):
        export_ompl(tmp_path / "junk.db", tmp_path / "two")


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


def test_the_command_and_its_one_line_errors(tmp_path):
    _fill(tmp_path / "r.db")
    rc, out, err = _cli("bench", "export", str(tmp_path / "r.db"), "--out", str(tmp_path / "o"))
    assert rc == 0, err
    assert "wrote 4 databases" in out and len(list((tmp_path / "o").glob("*.db"))) == 4
    rc, _, err = _cli("bench", "export", str(tmp_path / "r.db"), "--out", str(tmp_path / "o"),
                      "--cost", "nope")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--cost: 'nope'" in err
    rc, _, err = _cli("bench", "export", str(tmp_path / "no.db"), "--out", str(tmp_path / "o"))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "no.db" in err
    (tmp_path / "file").write_text("")
    rc, _, err = _cli("bench", "export", str(tmp_path / "r.db"), "--out", str(tmp_path / "file"))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "cannot export" in err
    with BenchmarkDB(tmp_path / "empty.db") as db:
        db.finish()
    rc, _, err = _cli("bench", "export", str(tmp_path / "empty.db"), "--out", str(tmp_path / "e"))
    assert rc == 2 and "holds no experiments" in err and "Traceback" not in err


def test_real_runs_export_as_exact_solutions(tmp_path):
    from test_bench_report import real_results

    (f,) = export_ompl(real_results(tmp_path / "r.db"), tmp_path / "o")
    con = sqlite3.connect(f)
    rows = con.execute("SELECT plannerConfigs.name, status, gwac_status, best_cost, "
                       "path_length FROM runs JOIN plannerConfigs ON plannerid = "
                       "plannerConfigs.id ORDER BY runs.id").fetchall()
    assert [r[:3] for r in rows] == [("gwac-exact", 6, "ok"), ("simulate-gwac", 6, "reached")]
    assert all(r[3] == r[4] > 0 for r in rows)
    con.close()


def _small(path, **values):
    with BenchmarkDB(path) as db:
        e = db.add_experiment("env1-s0", timelimit=10.0)
        p = db.add_planner("alpha", {"planner": "alpha"})
        db.add_run(e, p, "a", {"time": 0.5, "solved": True, "status": "ok",
                               "path_length": 12.0, **values})
        db.finish()


def test_odd_but_valid_databases_export(tmp_path):
    """Column names that need quoting, a status number the enum does not name, a NULL one,
    a file name that a URI would misread, and a solved run without a path length."""
    src = tmp_path / "r#1%41?.db"
    _small(src)
    con = sqlite3.connect(src)
    con.execute('ALTER TABLE runs ADD "a b" REAL')
    con.execute('ALTER TABLE runs ADD "order" INTEGER')
    con.execute('ALTER TABLE experiments ADD "scene kind" TEXT')
    con.execute('ALTER TABLE progress ADD "best cost" REAL')
    con.execute('UPDATE runs SET "a b" = 1.5, "order" = 3')
    con.execute('UPDATE experiments SET "scene kind" = \'env1\'')
    con.execute("INSERT INTO runs (experimentid, plannerid, run_key, status, solved, time) "
                "VALUES (1, 1, 'b', 99, 1, 0.1), (1, 1, 'c', NULL, 0, 0.2)")
    con.commit()
    con.close()
    from gwac.bench.results import load_results

    assert len(load_results(src).rows) == 3  # the report reads that file too, not "r#1"
    (f,) = export_ompl(src, tmp_path / "o", cost="PATH_LENGTH")
    con = sqlite3.connect(f)
    assert con.execute('SELECT "a b", "order", status, gwac_status, best_cost FROM runs '
                       "ORDER BY id").fetchall() == [(1.5, 3, 6, "ok", 12.0),
                                                     (None, None, 0, None, None),
                                                     (None, None, 0, None, None)]
    assert con.execute('SELECT "scene kind" FROM experiments').fetchall() == [("env1",)]
    con.close()


def test_what_is_refused_in_one_line(tmp_path):
    _small(tmp_path / "env1-s0.db")
    with pytest.raises(OptionError, match="is the results database itself"):
        export_ompl(tmp_path / "env1-s0.db", tmp_path)  # would replace its own source
    assert (tmp_path / "env1-s0.db").is_file()
    con = sqlite3.connect(tmp_path / "env1-s0.db")
    assert con.execute("SELECT COUNT(*) FROM runs").fetchone() == (1,)
    con.execute("INSERT INTO enums VALUES ('status', 99, 'teleported')")  # a newer gwac's
    con.commit()
    con.close()
    with pytest.raises(OptionError, match="status words this gwac does not know: teleported"):
        export_ompl(tmp_path / "env1-s0.db", tmp_path / "o")
    bare = tmp_path / "bare.db"  # OMPL's tables, a runs table without time and solved
    con = sqlite3.connect(bare)
    con.executescript("CREATE TABLE experiments (id INTEGER PRIMARY KEY, name TEXT);"
                      "CREATE TABLE plannerConfigs (id INTEGER PRIMARY KEY, name TEXT, "
                      "settings TEXT);"
                      "CREATE TABLE runs (id INTEGER PRIMARY KEY, experimentid INTEGER, "
                      "plannerid INTEGER, status INTEGER);"
                      "CREATE TABLE progress (runid INTEGER, time REAL);"
                      "CREATE TABLE enums (name TEXT, value INTEGER, description TEXT);"
                      "INSERT INTO enums VALUES ('status', 0, 'ok')")
    con.close()
    with pytest.raises(OptionError, match=r"no runs\.solved, runs\.time\)"):
        export_ompl(bare, tmp_path / "o")
    (tmp_path / "o2").mkdir()
    (tmp_path / "o2" / "env1-s0.db").mkdir()  # a folder where the file goes
    _small(tmp_path / "fresh.db")
    with pytest.raises(OptionError, match="cannot export"):
        export_ompl(tmp_path / "fresh.db", tmp_path / "o2")
    assert [p.name for p in (tmp_path / "o2").iterdir()] == ["env1-s0.db"]  # no leftovers


def test_an_existing_file_is_replaced(tmp_path):
    _small(tmp_path / "r.db")
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "env1-s0.db").write_text("old")
    (f,) = export_ompl(tmp_path / "r.db", tmp_path / "o")
    con = sqlite3.connect(f)
    assert con.execute("SELECT gwac_status FROM runs").fetchall() == [("ok",)]
    con.close()
