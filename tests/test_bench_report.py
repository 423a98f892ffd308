"""gwac bench report: reading a results database, the medians, CSV, the figures, the
self-contained index.html (rendered in headless chromium where one is installed), and the
command line."""

from __future__ import annotations

import contextlib
import csv
import io
import re
import shutil
import sqlite3
import subprocess

import numpy as np
import pytest

from gwac.bench import experiment_from_dict
from gwac.bench.ompldb import BenchmarkDB
from gwac.bench.results import load_results, read_results
from gwac.bench.runner import execute_run
from gwac.cli import main
from gwac.plotting.bench import plot_metric, plot_success, write_report

RNG = np.random.default_rng(20261216)
PLANNERS = ("alpha", "beta", "gamma")
KINDS = ("env1", "env2")


def _fill(db: BenchmarkDB) -> dict:
    """Random runs of three planners on two scene kinds; what went in, by planner."""
    truth: dict = {p: {"time": [], "solved": [], "ratio": {}, "stopped": []} for p in PLANNERS}
    pids = {p: db.add_planner(p, {"planner": p}) for p in PLANNERS}
    n = 0
    for kind in KINDS:
        for s in range(4):
            e = db.add_experiment(f"{kind}-s{s}", timelimit=10.0,
                                  properties={"scene_kind": kind})
            for p in PLANNERS:
                for _ in range(int(RNG.integers(1, 4))):
                    solved = bool(RNG.random() < 0.8)
                    t = float(RNG.lognormal(-3.0, 1.0))
                    values = {"time": t, "solved": solved, "status": "ok" if solved
                              else "no_path", "scene": f"{kind}-s{s}", "scene_kind": kind}
                    if solved:
                        r = 1.0 + float(RNG.random())
                        values["length_ratio"] = r
                        truth[p]["ratio"].setdefault(kind, []).append(r)
                    if p == "gamma":  # a text column, as gwac-ga rows have
                        values["stopped"] = str(RNG.choice(["generations", "stall", "budget"]))
                        truth[p]["stopped"].append(values["stopped"])
                    truth[p]["time"].append(t)
                    truth[p]["solved"].append(solved)
                    db.add_run(e, pids[p], f"run{n}", values)
                    n += 1
    db.finish()
    truth["n"] = n
    return truth


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "results.db"
    with BenchmarkDB(path) as db:
        truth = _fill(db)
    return path, truth


def test_results_give_the_medians_and_success_of_what_went_in(database):
    path, truth = database
    res = load_results(path)
    assert res.planners == list(PLANNERS) and res.kinds == list(KINDS)
    assert len(res.rows) == truth["n"]
    for p in PLANNERS:
        assert res.success(p) == pytest.approx(np.mean(truth[p]["solved"]))
        assert res.median("time", p) == pytest.approx(np.median(truth[p]["time"]))
        for kind in KINDS:
            got = res.values("length_ratio", p, kind)
            assert sorted(got) == pytest.approx(sorted(truth[p]["ratio"].get(kind, [])))
    table = {(r["planner"], r["scene_kind"]): r for r in res.summary(by_kind=True)}
    for p in PLANNERS:
        for kind in KINDS:
            want = truth[p]["ratio"].get(kind)
            got = table[(p, kind)]["length_ratio"]
            assert (np.isnan(got) if not want else got == pytest.approx(np.median(want)))


def test_csv_export_has_every_run(database, tmp_path):
    path, truth = database
    out = load_results(path).to_csv(tmp_path / "runs.csv")
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == truth["n"]
    assert {r["planner"] for r in rows} == set(PLANNERS)
    times = sorted(float(r["time"]) for r in rows if r["planner"] == "beta")
    assert times == pytest.approx(sorted(truth["beta"]["time"]))
    assert all(r["length_ratio"] == "" for r in rows if r["status"] == "no_path")
    # text columns too, empty where a planner has none
    assert load_results(path).texts == ["stopped"]
    assert sorted(r["stopped"] for r in rows if r["planner"] == "gamma") == \
        sorted(truth["gamma"]["stopped"])
    assert all(r["stopped"] == "" for r in rows if r["planner"] != "gamma")


def test_a_database_written_by_omplss_script_is_read_too():
    # OMPL's ompl_benchmark_statistics.py: no scene, scene_kind or status columns
    conn = sqlite3.connect(":memory:")
    conn.executescript("""
        CREATE TABLE experiments (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512));
        CREATE TABLE plannerConfigs (id INTEGER PRIMARY KEY AUTOINCREMENT,
            name VARCHAR(512) NOT NULL, settings TEXT);
        CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER,
            plannerid INTEGER, time REAL, solved BOOLEAN, "graph states" INTEGER,
            "approximate solution" BOOLEAN, "status note" VARCHAR(512));
        INSERT INTO experiments VALUES (1, 'Maze'), (2, 'Bugtrap');
        INSERT INTO plannerConfigs VALUES (1, 'geometric_RRTstar', ''), (2, 'geometric_PRM', '');
        INSERT INTO runs VALUES (1, 1, 1, 0.5, 1, 10, 0, 'exact'), (2, 1, 2, 0.25, 0, 20, 1, NULL),
                                (3, 2, 1, 1.5, 1, 30, 0, 'exact');
    """)
    res = read_results(conn)
    assert res.planners == ["geometric_RRTstar", "geometric_PRM"]
    assert [r["scene"] for r in res.rows] == ["Maze", "Maze", "Bugtrap"]
    assert res.median("time", "geometric_RRTstar") == pytest.approx(1.0)
    assert res.success("geometric_PRM") == 0.0
    assert "graph states" in res.metrics
    assert res.texts == ["status note"]  # a BOOLEAN column is neither metric nor text


def test_figures_have_a_box_per_planner_and_a_panel_per_kind(database):
    res = load_results(database[0])
    fig = plot_metric(res, "length_ratio")
    assert len(fig.axes) == 1 + len(KINDS)
    labels = [t.get_text().split("\n")[0] for t in fig.axes[0].get_xticklabels()]
    assert labels == list(PLANNERS)
    counts = [int(re.search(r"n=(\d+)", t.get_text()).group(1))
              for t in fig.axes[0].get_xticklabels()]
    assert counts == [len(res.values("length_ratio", p)) for p in PLANNERS]
    bars = plot_success(res).axes[0].patches
    assert len(bars) == len(PLANNERS) * (1 + len(KINDS))
    heights = sorted(b.get_height() for b in bars[:len(PLANNERS)])
    assert heights == pytest.approx(sorted(100 * res.success(p) for p in PLANNERS))


def test_the_report_is_one_self_contained_page(database, tmp_path):
    res = load_results(database[0])
    index = write_report(res, tmp_path / "rep")
    page = index.read_text()
    images = re.findall(r'<img[^>]*src="([^"]+)"', page)
    shown = res.present()
    assert len(images) == 1 + len(shown)  # success bars + one per metric
    assert all(src.startswith("data:image/png;base64,") for src in images)
    assert "<script" not in page and "<link" not in page
    for m in shown:
        assert (tmp_path / "rep" / "figures" / f"{m}.png").stat().st_size > 1000
    with (tmp_path / "rep" / "medians.csv").open() as f:
        med = list(csv.DictReader(f))
    assert [r["planner"] for r in med] == list(PLANNERS)
    assert float(med[0]["time"]) == pytest.approx(res.median("time", "alpha"))


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def test_the_report_renders_in_a_headless_browser(database, tmp_path):
    browser = _browser()
    if browser is None:
        pytest.skip("no chromium installed (.ci/run installs Debian's)")
    from matplotlib.image import imread

    index = write_report(load_results(database[0]), tmp_path / "rep")
    shot = tmp_path / "shot.png"
    # the flags keep chromium off the network (this machine's is closed) and out of the
    # user's profile
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                    "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync",
                    f"--user-data-dir={tmp_path / 'profile'}",
                    "--hide-scrollbars", "--window-size=1200,1600",
                    f"--screenshot={shot}", index.as_uri()],
                   check=True, capture_output=True, timeout=120)
    img = imread(shot)[..., :3]
    assert img.shape[:2] == (1600, 1200)
    # the success bars of the first planner are drawn in its colour (#1f77b4): the embedded
    # figure was decoded and painted, not a broken-image icon
    blue = np.all(np.abs(img - np.array([0x1F, 0x77, 0xB4]) / 255.0) < 0.04, axis=-1)
    assert blue.sum() > 500
    assert (img.min(axis=-1) < 0.5).mean() > 0.005  # text and lines, not a blank page


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


def test_the_command_writes_the_report(database, tmp_path):
    rc, out, err = _cli("bench", "report", str(database[0]), "--out", str(tmp_path / "r"),
                        "--metric", "time")
    assert rc == 0, err
    assert "wrote" in out and (tmp_path / "r" / "index.html").is_file()
    assert [p.name for p in (tmp_path / "r" / "figures").iterdir()] != []
    assert sorted(p.stem for p in (tmp_path / "r" / "figures").iterdir()) == [
        "success", "time"]


@pytest.mark.parametrize("kind", ["missing", "not-sqlite", "empty-db", "bad-metric"])
def test_bad_inputs_give_one_line_and_exit_2(database, tmp_path, kind):
    target = tmp_path / "x.db"
    extra = []
    if kind == "not-sqlite":
        target.write_text("hello, I am not a database\n" * 10)
    elif kind == "empty-db":
        with BenchmarkDB(target):
            pass
    elif kind == "bad-metric":
        target = database[0]
        extra = ["--metric", "speed_of_light"]
    rc, out, err = _cli("bench", "report", str(target), "--out", str(tmp_path / "r"), *extra)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(target) in lines[0] and "Traceback" not in err


def real_results(path):
    """A results database of two real runs on env1 seed 0: gwac-exact and {simulate: gwac}
    (also used by tests/test_bench_export.py)."""
    exp = experiment_from_dict({"experiment": "x", "scenes": [
        {"generate": "env1", "seeds": [0]}], "runs": [{"planner": "gwac-exact"},
                                                      {"simulate": "gwac"}]})
    with BenchmarkDB(path) as db:
        for run in exp.expand():
            db.record(run, execute_run(run), experiment="x")
        db.finish()
    return path


def test_a_real_run_row_is_reported(tmp_path):
    res = load_results(real_results(tmp_path / "r.db"))
    assert res.planners == ["gwac-exact", "simulate-gwac"]
    assert res.success() == 1.0
    assert {"time", "arrival_ratio", "memory", "avoidable"} <= set(res.present())
    assert res.values("arrival_ratio", "gwac-exact").size == 0
    index = write_report(res, tmp_path / "rep")
    assert "simulate-gwac" in index.read_text()


def test_bench_schema_prints_the_experiment_files_schema():
    import json

    from gwac.bench.experiment import experiment_json_schema

    rc, out, _ = _cli("bench", "schema")
    assert rc == 0 and json.loads(out) == experiment_json_schema()
    assert "runs" in json.loads(out)["properties"]
