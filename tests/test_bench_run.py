"""gwac bench run: the adapters, runs in a child process killed at their limit, the runner on
a real Dask LocalCluster, and the command line (results read back with sqlite3)."""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import sqlite3
import sys
import textwrap
import time

import pytest

from gwac import plan, simulate
from gwac.bench import adapters as adapters_mod
from gwac.bench import experiment_from_dict, load_experiment, runner
from gwac.bench.adapters import adapter_for, plan_exact, plan_ga, simulate_strategy, skip_reason
from gwac.bench.runner import CLUSTER_CONFIG, INSTALL_HINT, execute_run, run_experiment
from gwac.cli import main
from gwac.evaluation import time_optimal_arrival
from gwac.maps.generate import generate_scene
from gwac.scenario import load_scenario, save_scenario

ONLINE_KEYS = {"status", "solved", "time", "path_length", "length_ratio", "arrival_time",
               "arrival_ratio", "min_clearance", "avoidable", "unavoidable", "waits",
               "accelerations", "maneuvers"}


def _configs(runs, **extra):
    data = {"experiment": "t", "scenes": [{"generate": "env1", "seeds": [0]}], "runs": runs}
    return experiment_from_dict(data | extra)


# -- the adapters -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fig5", "env1"])
def test_the_exact_planner_is_its_own_optimum(name):
    cfg, = _configs([{"planner": "gwac-exact"}]).configs
    row = plan_exact(load_scenario(name), cfg, None, 60.0)
    assert row["status"] == "ok" and row["solved"] is True
    assert row["length_ratio"] == 1.0
    assert row["path_length"] == pytest.approx(plan(load_scenario(name), "exact").length)
    assert row["time"] >= 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_ga_is_never_shorter_than_the_exact_optimum(seed):
    cfg, = _configs([{"planner": "gwac-ga", "seeds": [seed]}]).configs
    scn = generate_scene("env1", seed=seed)
    row = plan_ga(scn, cfg, seed, 60.0)
    assert row["status"] == "ok" and row["solved"]
    assert row["length_ratio"] >= 1.0 - 1e-9
    assert row["path_length"] == pytest.approx(plan(scn, "ga", seed=seed).length)


@pytest.mark.parametrize("strategy", ["gwac", "vo", "gwac-steer"])
def test_online_rows_are_audited_runs_of_the_exact_path(strategy):
    cfg, = _configs([{"simulate": strategy}]).configs
    scn = load_scenario("env1")
    row = simulate_strategy(scn, cfg, None, 60.0)
    assert ONLINE_KEYS <= set(row)
    run = simulate(scn, method="exact", strategy=strategy)
    assert row["status"] == run.status.value == "reached" and row["solved"]
    assert row["avoidable"] == 0 and row["unavoidable"] == 0  # a clean audit
    assert row["min_clearance"] == pytest.approx(run.audit.min_clearance)
    assert row["arrival_time"] == pytest.approx(run.arrival_time_s)
    assert row["length_ratio"] == 1.0  # the exact path
    # the total decision time of its own run (not compared with this second run's: wall
    # times differ, and on a cold kernel cache the first run's include the compilation)
    assert 0.0 <= row["time"] < math.inf
    counts = row["waits"] + row["accelerations"] + row["maneuvers"]
    assert 0 <= counts <= len(run.events)
    # the ratios to the time-optimal bounds are NaN exactly when the bound is not finite
    for suffix in ("", "_cruise"):
        bound = row["time_optimal_arrival" + suffix]
        assert math.isnan(row["arrival_ratio" + suffix]) == (not math.isfinite(bound))
        if math.isfinite(bound):
            assert row["arrival_ratio" + suffix] == pytest.approx(run.arrival_time_s / bound)
    # the bound at the top speed is below the one at the cruise speed
    assert not row["time_optimal_arrival"] > row["time_optimal_arrival_cruise"]


@pytest.mark.parametrize("seed", [0, 1])
def test_the_time_optimal_bounds_of_online_rows(seed):
    cfg, = _configs([{"simulate": "gwac"}]).configs
    scn = generate_scene("env2", seed=seed)
    row = simulate_strategy(scn, cfg, None, 60.0)
    path = plan(scn, "exact").path
    assert row["time_optimal_arrival_cruise"] == pytest.approx(time_optimal_arrival(scn, path))
    fast = scn.model_copy(update={"robot": scn.robot.model_copy(
        update={"speed": scn.robot.max_speed})})
    assert row["time_optimal_arrival"] == pytest.approx(time_optimal_arrival(fast, path))
    assert math.isfinite(row["arrival_ratio"])


def test_an_online_row_along_the_ga_path_compares_it_with_the_optimum():
    cfg, = _configs([{"simulate": "gwac", "planner": "gwac-ga", "seeds": [1]}]).configs
    row = simulate_strategy(generate_scene("env1", seed=1), cfg, 1, 60.0)
    assert row["length_ratio"] >= 1.0 - 1e-9 and row["avoidable"] == 0


ABSENT = "pyvisgraph: not installed (pip install gwac[peers]); skipped"


@pytest.fixture(scope="module", autouse=True)
def _pyvisgraph_absent():
    """This module's experiments use pyvisgraph as the peer that is not installed (the
    client decides what is skipped, so patching it here is enough)."""
    real = adapters_mod._missing
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(adapters_mod, "_missing",
                   lambda planner: ABSENT if planner == "pyvisgraph" else real(planner))
        yield


@pytest.mark.parametrize("run", [{"planner": "pyvisgraph"},
                                 {"simulate": "gwac", "planner": "pyvisgraph"}])
def test_a_peer_that_is_not_installed_is_skipped_with_one_line(run):
    cfg, = _configs([run]).configs
    reason = skip_reason(cfg)
    assert adapter_for(cfg) is None
    assert reason is not None and "\n" not in reason and "pip install gwac[peers]" in reason
    assert execute_run(_configs([run]).expand()[0])["status"] == "skipped"


def test_every_name_of_the_experiment_file_has_an_adapter():
    from gwac.bench.experiment import PLANNERS, STRATEGIES

    runs = [{"planner": p} for p in PLANNERS] + [{"simulate": s} for s in STRATEGIES]
    for cfg in _configs(runs).configs:
        reason = skip_reason(cfg)
        assert reason is None or "not installed" in reason or "needs" in reason, reason


# -- one run in a child process -----------------------------------------------------------


def _one_run(limit=30.0):
    return _configs([{"planner": "gwac-exact"}], time_limit_s=limit).expand()[0]


def test_a_run_in_its_child_gives_the_adapters_row():
    row = execute_run(_one_run())
    want = plan_exact(generate_scene("env1", seed=0), _one_run().config, None, 30.0)
    assert row["status"] == "ok" and row["path_length"] == pytest.approx(want["path_length"])
    assert row["wall_time"] > 0.0


def test_a_planner_that_raises_gives_an_error_row(monkeypatch):
    def boom(*_):
        raise RuntimeError("the planner fell over\nsecond line")

    monkeypatch.setitem(adapters_mod.ADAPTERS, "gwac-exact", boom)
    row = execute_run(_one_run())
    assert row["status"] == "error" and row["solved"] is False
    assert row["error"] == "RuntimeError: the planner fell over"


def test_a_run_whose_process_dies_gives_a_crashed_row(monkeypatch):
    monkeypatch.setitem(adapters_mod.ADAPTERS, "gwac-exact", lambda *_: os._exit(7))
    row = execute_run(_one_run())
    assert row["status"] == "crashed" and not row["solved"]
    assert "7" in row["error"]


def test_a_run_past_its_limit_is_stopped(monkeypatch):
    monkeypatch.setitem(adapters_mod.ADAPTERS, "gwac-exact", lambda *_: time.sleep(60))
    start = time.perf_counter()
    row = execute_run(_one_run(limit=0.5))
    assert time.perf_counter() - start < 30.0  # not the 60 s the planner wanted
    assert row["status"] == "time_limit" and not row["solved"]
    assert row["time"] >= 0.5


TIMINGS = {"time", "wall_time", "memory", "plan_time", "convert_time"}


def test_deterministic_rows_are_the_same_twice():
    runs = [{"planner": "gwac-exact"}, {"planner": "gwac-ga", "seeds": [3]},
            {"simulate": "gwac"}, {"simulate": "vo"}, {"simulate": "wait"},
            {"simulate": "gwac", "planner": "gwac-ga", "seeds": [1]}]
    for name in ("extremitypathfinder", "pyvisgraph"):
        if skip_reason(_configs([{"planner": name}]).configs[0]) is None:
            runs.append({"planner": name})
    exp = experiment_from_dict({"experiment": "twice", "scenes": [
        {"generate": "env1", "seeds": [2]}, {"generate": "env2", "seeds": [1]}], "runs": runs})
    for run in exp.expand():
        first, second = execute_run(run), execute_run(run)
        assert first["status"] in ("ok", "reached", "timeout"), (run.id, first)
        def drop(row):  # timings aside; NaN (undefined) compares equal to NaN here
            return {k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
                    for k, v in row.items() if k not in TIMINGS}

        assert drop(first) == drop(second), run.id


def test_a_run_reports_its_peak_memory(monkeypatch):
    real = adapters_mod.ADAPTERS["gwac-exact"]

    def hungry(*args):
        block = bytearray(150 * 2**20)  # 150 MB, touched
        block[:: 4096] = b"x" * len(block[:: 4096])
        return real(*args)

    small = execute_run(_one_run())["memory"]
    monkeypatch.setitem(adapters_mod.ADAPTERS, "gwac-exact", hungry)
    big = execute_run(_one_run())["memory"]
    assert 150.0 <= big < 150.0 + small + 50.0
    assert small < 100.0


class _FakeFuture:
    def __init__(self, fn, arg, log, culprit=None):
        self.fn, self.arg, self.log, self.culprit = fn, arg, log, culprit

    def result(self):
        # a batch of runs; one holding the culprit is lost with its worker
        if any(run.index == self.culprit for run in self.arg):
            raise RuntimeError("KilledWorker: the worker died")
        return [{"status": "ok", "solved": True, "time": 0.0} for _ in self.arg]

    def release(self):
        self.log["in_flight"] -= 1


class _FakeDistributed:
    """Just enough of dask.distributed to watch how many tasks are in flight."""

    def __init__(self, culprit=None):
        self.log = {"in_flight": 0, "most": 0, "submitted": 0, "sizes": []}
        outer = self

        class Client:
            def __init__(self, *_a, **_k):
                pass

            def submit(self, fn, arg, **_k):
                outer.log["in_flight"] += 1
                outer.log["submitted"] += 1
                outer.log["most"] = max(outer.log["most"], outer.log["in_flight"])
                outer.log["sizes"].append(len(arg))
                return _FakeFuture(fn, arg, outer.log, culprit)

            def scheduler_info(self):
                return {"workers": {"a": {}, "b": {}}}

            def close(self):
                pass

        class AsCompleted:
            def __init__(self, futures):
                self.queue = list(futures)

            def add(self, fut):
                self.queue.append(fut)

            def __iter__(self):
                while self.queue:
                    yield self.queue.pop(0)

        self.Client = Client
        self.as_completed = AsCompleted


def test_at_most_a_few_runs_per_worker_are_in_flight(tmp_path):
    exp = experiment_from_dict({"experiment": "t", "scenes": [
        {"generate": "env1", "seeds": list(range(40))}], "runs": [{"planner": "gwac-exact"}]})
    fake = _FakeDistributed()
    with runner.BenchmarkDB(tmp_path / "r.db") as db:
        summary = runner.BenchSummary()
        runner._dispatch(fake, exp, db, exp.expand(), None, "tcp://fake:1", None, None,
                         summary, None)
    assert fake.log["submitted"] == 40 and len(summary.done) == 40
    assert fake.log["most"] == runner.IN_FLIGHT_PER_WORKER * 2 < 40
    assert set(fake.log["sizes"]) == {1}  # a small experiment: one run per task


@pytest.mark.parametrize("culprit", [None, 37])
def test_a_large_experiment_goes_in_batches_and_a_lost_batch_run_by_run(tmp_path, culprit):
    n = 200
    exp = experiment_from_dict({"experiment": "t", "scenes": [
        {"generate": "env1", "seeds": list(range(n))}], "runs": [{"planner": "gwac-exact"}]})
    size = runner.batch_size(n, 2)
    assert 1 < size <= runner.BATCH_MAX
    fake = _FakeDistributed(culprit)
    with runner.BenchmarkDB(tmp_path / "r.db") as db:
        summary = runner.BenchSummary()
        runner._dispatch(fake, exp, db, exp.expand(), None, "tcp://fake:1", None, None,
                         summary, None)
    rows = _rows(tmp_path / "r.db")
    assert sorted(r["run_key"] for r in rows) == sorted(r.id for r in exp.expand())
    assert fake.log["most"] <= runner.IN_FLIGHT_PER_WORKER * 2
    batches = -(-n // size)
    if culprit is None:
        assert fake.log["sizes"].count(size) == n // size and len(fake.log["sizes"]) == batches
        assert len(summary.done) == n and not summary.failed
    else:  # the culprit's batch again one run per task: only the culprit fails
        assert len(fake.log["sizes"]) == batches + size
        assert summary.failed == [r.id for r in exp.expand() if r.index == culprit]
        assert [r["status_word"] for r in rows if r["status_word"] != "ok"] == ["crashed"]


def test_a_progress_bar_counts_the_rows(tmp_path):
    calls = []

    class Bar:
        def update(self, done, info):
            calls.append((done, info))

        def close(self):
            calls.append("closed")

    def make(total, description):
        calls.append((total, description))
        return Bar()

    exp = experiment_from_dict({"experiment": "bar", "scenes": [
        {"generate": "env1", "seeds": list(range(5))}], "runs": [{"planner": "gwac-exact"}]})
    log = io.StringIO()
    with runner.BenchmarkDB(tmp_path / "r.db") as db:
        runner._dispatch(_FakeDistributed(), exp, db, exp.expand(), None, "tcp://fake:1", log,
                         None, runner.BenchSummary(), make)
    assert calls[0] == (5, "bar") and calls[-1] == "closed"
    assert [c[0] for c in calls[1:-1]] == [1, 2, 3, 4, 5]
    assert all(c[1].endswith(": ok") for c in calls[1:-1])
    assert log.getvalue() == ""  # the bar replaces the per-run lines


def test_rows_that_came_back_are_kept_when_the_experiment_is_stopped(tmp_path):
    exp = experiment_from_dict({"experiment": "t", "scenes": [
        {"generate": "env1", "seeds": list(range(10))}], "runs": [{"planner": "gwac-exact"}]})
    seen = []

    def stop_after_three(run, row):
        seen.append(run.id)
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), runner.BenchmarkDB(tmp_path / "r.db") as db:
        runner._dispatch(_FakeDistributed(), exp, db, exp.expand(), None, "tcp://fake:1", None,
                         stop_after_three, runner.BenchSummary(), None)
    conn = sqlite3.connect(tmp_path / "r.db")
    try:
        keys = sorted(k for (k,) in conn.execute("SELECT run_key FROM runs"))
    finally:
        conn.close()
    assert keys == sorted(seen)


# -- the runner on Dask, through the command line -------------------------------------------

EXPERIMENT = textwrap.dedent("""\
    experiment: tiny
    scenes:
      - {generate: env1, seeds: [0, 1]}
    runs:
      - {planner: gwac-exact}
      - {simulate: gwac}
      - {planner: pyvisgraph}
    time_limit_s: 60
    """)


def _cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    pytest.importorskip("distributed")
    folder = tmp_path_factory.mktemp("bench")
    exp = folder / "tiny.yaml"
    exp.write_text(EXPERIMENT)
    db = folder / "results.db"
    first = _cli("bench", "run", str(exp), "--out", str(db), "--workers", "2")
    return exp, db, first


def _rows(db):
    conn = sqlite3.connect(db)
    conn.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in conn.execute(
            "SELECT runs.*, e.description AS status_word, p.name AS planner FROM runs "
            "JOIN enums e ON e.name = 'status' AND e.value = runs.status "
            "JOIN plannerConfigs p ON p.id = runs.plannerid ORDER BY run_key")]
    finally:
        conn.close()


def test_an_experiment_runs_on_a_local_cluster_into_the_database(ran):
    _, db, (rc, out, err) = ran
    assert rc == 0, err
    rows = _rows(db)
    assert [r["run_key"] for r in rows] == ["env1-s0/gwac-exact", "env1-s0/simulate-gwac",
                                            "env1-s1/gwac-exact", "env1-s1/simulate-gwac"]
    assert all(r["solved"] == 1 for r in rows)
    assert [r["status_word"] for r in rows] == ["ok", "reached", "ok", "reached"]
    for r in rows:
        assert r["length_ratio"] == 1.0 and r["path_length"] > 0 and r["time"] >= 0
        assert r["scene"] == r["run_key"].split("/")[0] and r["scene_kind"] == "env1"
    online = [r for r in rows if r["planner"] == "simulate-gwac"]
    assert all(r["avoidable"] == 0 and r["min_clearance"] >= 0 and r["arrival_time"] > 0
               for r in online)
    for col in ("waits", "accelerations", "maneuvers", "unavoidable"):
        assert all(isinstance(r[col], int) for r in online)
    # the exact planner's rows are those of the planner run here
    for r in rows[::2]:
        want = plan(generate_scene("env1", seed=r["scene_seed"]), "exact").length
        assert r["path_length"] == pytest.approx(want)
    # one line for the peer without an adapter, one per finished run, a summary
    lines = err.splitlines()
    assert sum("pyvisgraph" in ln and "skipped" in ln for ln in lines) == 1
    assert sum(ln.startswith("[") for ln in lines) == 4
    assert "4 runs" in out and "2 skipped" in out


def _worker_settings():
    import dask

    return {k: dask.config.get(k) for k in CLUSTER_CONFIG}


def test_the_cluster_runs_with_its_quiet_settings_also_after_a_restart(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    before = _worker_settings()
    assert before["distributed.worker.profile.enabled"] is True  # Dask's default
    seen = []
    real = runner._client

    def watching(*args):  # the cluster run_experiment makes, its worker asked twice
        client, cluster = real(*args)
        seen.extend(client.run(_worker_settings).values())
        client.restart()  # the nanny starts a new worker process
        seen.extend(client.run(_worker_settings).values())
        return client, cluster

    monkeypatch.setattr(runner, "_client", watching)
    exp = experiment_from_dict({"experiment": "q", "scenes": [
        {"generate": "env1", "seeds": [0]}], "runs": [{"planner": "gwac-exact"}]})
    summary = run_experiment(exp, tmp_path / "r.db", workers=1, log=None)
    assert summary.done == ["env1-s0/gwac-exact"]
    assert seen == [CLUSTER_CONFIG, CLUSTER_CONFIG]
    assert _worker_settings() == before  # and this process's settings are as they were


def test_resume_runs_nothing_that_is_already_there(ran):
    exp, db, _ = ran
    before = _rows(db)
    rc, out, err = _cli("bench", "run", str(exp), "--out", str(db), "--resume")
    assert rc == 0, err
    assert _rows(db) == before
    assert not any(ln.startswith("[") for ln in err.splitlines())
    assert "0 runs" in out and "4 already there" in out


def test_a_database_with_runs_is_refused_without_resume(ran):
    exp, db, _ = ran
    before = _rows(db)
    rc, _, err = _cli("bench", "run", str(exp), "--out", str(db))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--resume" in err
    assert _rows(db) == before


def test_resume_adds_the_missing_runs(tmp_path):
    pytest.importorskip("distributed")
    exp = load_experiment(_write(tmp_path, EXPERIMENT))
    db = tmp_path / "r.db"
    first = run_experiment(exp, db, workers=1, log=None)
    conn = sqlite3.connect(db)
    conn.execute("DELETE FROM runs WHERE run_key = 'env1-s1/simulate-gwac'")
    conn.commit()
    conn.close()
    again = run_experiment(exp, db, workers=1, resume=True, log=None)
    assert again.done == ["env1-s1/simulate-gwac"] and len(again.resumed) == 3
    assert len(first.done) == 4 and {r["run_key"] for r in _rows(db)} == set(first.done)


def _write(folder, text, name="exp.yaml"):
    path = folder / name
    path.write_text(text)
    return path


def test_a_failing_run_on_a_worker_is_a_row_and_the_experiment_goes_on(tmp_path):
    pytest.importorskip("distributed")
    (tmp_path / "maps").mkdir()
    for name in ("a", "b"):
        save_scenario(load_scenario("fig5"), tmp_path / "maps" / f"{name}.yaml")
    exp = load_experiment(_write(tmp_path, textwrap.dedent("""\
        experiment: broken
        scenes: [{file: "maps/*.yaml"}]
        runs: [{planner: gwac-exact}]
        """)))
    (tmp_path / "maps" / "a.yaml").unlink()  # its run raises where the scene is built
    summary = run_experiment(exp, tmp_path / "r.db", workers=1, log=None)
    assert summary.failed == ["maps/a.yaml/gwac-exact"]
    assert summary.done == ["maps/b.yaml/gwac-exact"]
    rows = {r["run_key"]: r for r in _rows(tmp_path / "r.db")}
    assert rows["maps/a.yaml/gwac-exact"]["status_word"] == "error"
    assert "a.yaml" in rows["maps/a.yaml/gwac-exact"]["error"]
    assert rows["maps/b.yaml/gwac-exact"]["solved"] == 1


def test_without_dask_the_command_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    exp = _write(tmp_path, EXPERIMENT)
    rc, _, err = _cli("bench", "run", str(exp), "--out", str(tmp_path / "r.db"))
    assert rc == 2 and err.strip().splitlines() == [f"gwac: error: {INSTALL_HINT}"]
    assert "pip install gwac[bench]" in err


@pytest.mark.parametrize("text, words", [
    ("experiment: x\n", "scenes"),
    ("experiment: x\nscenes: [{generate: env3, seeds: [0]}]\nruns: [{planner: gwac-exact}]\n",
     "env3"),
    ("experiment: x\nscenes: [{generate: env1, seeds: [0]}]\nruns: [{planner: gwac-exakt}]\n",
     "gwac-exact"),
])
def test_a_bad_experiment_file_is_one_line_and_exit_2(tmp_path, text, words):
    exp = _write(tmp_path, text, "bad.yaml")
    rc, _, err = _cli("bench", "run", str(exp), "--out", str(tmp_path / "r.db"))
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "bad.yaml" in err and words in err


def test_a_database_that_fails_under_the_run_is_one_line(tmp_path, monkeypatch):
    # e.g. "disk I/O error" at a commit: one line naming the file, exit 1, no traceback
    import gwac.bench.runner as runner_mod

    def broken(*args, **kwargs):
        raise sqlite3.OperationalError("disk I/O error")

    monkeypatch.setattr(runner_mod, "run_experiment", broken)
    exp = _write(tmp_path, EXPERIMENT)
    rc, _, err = _cli("bench", "run", str(exp), "--out", str(tmp_path / "r.db"))
    assert rc == 1 and len(err.strip().splitlines()) == 1
    assert "r.db" in err and "disk I/O error" in err and "--resume" in err


@pytest.mark.parametrize("argv, words", [(["--workers", "0"], "--workers"),
                                         (["--workers", "1", "--scheduler", "tcp://x:1"],
                                          "--scheduler")])
def test_bad_options_are_one_line_and_exit_2(tmp_path, argv, words):
    exp = _write(tmp_path, EXPERIMENT)
    rc, _, err = _cli("bench", "run", str(exp), "--out", str(tmp_path / "r.db"), *argv)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and words in err


def test_an_existing_scheduler_and_a_worker_killed_in_the_middle(tmp_path):
    distributed = pytest.importorskip("distributed")
    exp = load_experiment(_write(tmp_path, textwrap.dedent("""\
        experiment: killed
        scenes: [{generate: env1, seeds: [0, 1, 2, 3]}]
        runs: [{simulate: vo}]
        """)))
    db = tmp_path / "r.db"
    killed: list[int] = []
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": ":0"}) as cluster, \
            distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())

        def kill_the_worker(run, row):  # after the first row, with the next run under way
            if not killed:
                killed.extend(pids)
                for pid in pids:
                    os.kill(pid, signal.SIGKILL)

        summary = run_experiment(exp, db, scheduler=cluster.scheduler_address, log=None,
                                 on_row=kill_the_worker)
    assert killed
    rows = _rows(db)
    assert sorted(r["run_key"] for r in rows) == sorted(r.id for r in exp.expand())
    assert len(summary.done) + len(summary.failed) == 4
    # a run of the killed worker is run again on its restarted successor, or is a failed row
    assert all(r["status_word"] in ("reached", "crashed") for r in rows)
    assert sum(r["status_word"] == "reached" for r in rows) >= 3


def test_bench_without_a_subcommand_prints_its_help():
    rc, out, _ = _cli("bench")
    assert rc == 0 and "run" in out and "COMMAND" in out
