"""gwac.bench: the experiment file (validation, expansion, schema) and the results database in
OMPL's benchmark layout (written from synthetic rows, read back with sqlite3)."""

from __future__ import annotations

import copy
import itertools
import json
import math
import pickle
import sqlite3
import textwrap

import jsonschema
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gwac.bench import (
    BENCH_STATUSES,
    PLANNERS,
    STRATEGIES,
    BenchmarkDB,
    experiment_from_dict,
    experiment_json_schema,
    load_experiment,
    settings_text,
)
from gwac.errors import OptionError, ScenarioError
from gwac.scenario import load_scenario, save_scenario, scenario_to_dict

# The issue's example, word for word.
EXAMPLE = textwrap.dedent("""\
    experiment: smoke                           # name
    scenes:
      - {generate: env1, seeds: [0, 1, 2, 3, 4, 5]}   # as gwac generate --like env1 --seed S
      - {generate: env2, seeds: [0, 1]}
      - {file: "maps/*.yaml"}                    # scenario files (globs), e.g. imported maps
    runs:
      - {planner: gwac-exact}                    # one row per scene
      - {planner: gwac-ga, seeds: [0, 1]}        # one row per scene and seed
      - {planner: extremitypathfinder}
      - {simulate: gwac}                         # the on-line phase, audited
      - {simulate: vo}                           # a velocity-obstacle baseline robot
    time_limit_s: 60                             # per run
    """)

BASE = {"experiment": "t", "scenes": [{"generate": "env1", "seeds": [0, 1]}],
        "runs": [{"planner": "gwac-exact"}], "time_limit_s": 5}


@pytest.fixture
def example(tmp_path):
    maps = tmp_path / "maps"
    maps.mkdir()
    save_scenario(load_scenario("fig5"), maps / "b.yaml")
    save_scenario(load_scenario("env1"), maps / "a.yaml")
    (maps / "notes.txt").write_text("not matched by the glob")
    path = tmp_path / "smoke.yaml"
    path.write_text(EXAMPLE)
    return path


# -- the experiment file ------------------------------------------------------------------


def test_the_example_of_the_issue_loads_and_expands(example):
    exp = load_experiment(example)
    assert exp.name == "smoke" and exp.time_limit_s == 60
    ids = [s.id for s in exp.scenes]
    assert ids == [f"env1-s{k}" for k in range(6)] + ["env2-s0", "env2-s1",
                                                      "maps/a.yaml", "maps/b.yaml"]
    assert [c.name for c in exp.configs] == ["gwac-exact", "gwac-ga", "extremitypathfinder",
                                             "simulate-gwac", "simulate-vo"]
    sims = [c for c in exp.configs if c.online]
    assert [c.strategy for c in sims] == ["gwac", "vo"]
    assert all(c.planner == "gwac-exact" for c in sims)  # the exact path unless named
    runs = exp.expand()
    per_scene = 1 + 2 + 1 + 1 + 1
    assert len(runs) == len(exp.scenes) * per_scene
    assert [r.index for r in runs] == list(range(len(runs)))
    assert len({r.id for r in runs}) == len(runs)
    # scene-major, then the runs in file order, then their seeds
    first = [r.id for r in runs[:per_scene]]
    assert first == ["env1-s0/gwac-exact", "env1-s0/gwac-ga/0", "env1-s0/gwac-ga/1",
                     "env1-s0/extremitypathfinder", "env1-s0/simulate-gwac",
                     "env1-s0/simulate-vo"]
    assert [r.seed for r in runs[:per_scene]] == [None, 0, 1, None, None, None]
    assert all(r.time_limit_s == 60 for r in runs)
    # the same file, the same runs
    assert [r.id for r in load_experiment(example).expand()] == [r.id for r in runs]


def test_file_scenes_are_the_scenario_files_of_the_glob(example):
    exp = load_experiment(example)
    files = [s for s in exp.scenes if s.kind == "file"]
    assert [s.path.name for s in files] == ["a.yaml", "b.yaml"]
    want = scenario_to_dict(load_scenario(example.parent / "maps" / "b.yaml"))
    assert scenario_to_dict(files[1].build()) == want


def test_file_scenes_may_name_their_kind(example):
    text = example.read_text().replace('{file: "maps/*.yaml"}',
                                       '{file: "maps/*.yaml", kind: maps}')
    assert text != example.read_text()
    other = example.with_name("kinds.yaml")
    other.write_text(text)
    kinds = {s.id: s.kind for s in load_experiment(other).scenes}
    assert kinds["maps/a.yaml"] == kinds["maps/b.yaml"] == "maps"
    assert kinds["env1-s0"] == "env1"
    other.write_text(text.replace("kind: maps", "kind: 'two words'"))
    with pytest.raises(ScenarioError, match="kind"):
        load_experiment(other)


def test_generated_scenes_are_those_of_generate_scene(example):
    from gwac.maps.generate import generate_scene

    scene = load_experiment(example).scenes[1]
    assert (scene.kind, scene.seed) == ("env1", 1)
    assert scenario_to_dict(scene.build()) == scenario_to_dict(generate_scene("env1", seed=1))


def test_the_glob_is_relative_to_the_experiment_file(example, monkeypatch, tmp_path_factory):
    monkeypatch.chdir(tmp_path_factory.mktemp("elsewhere"))
    exp = load_experiment(example)
    assert sum(s.kind == "file" for s in exp.scenes) == 2


@settings(max_examples=40, deadline=None)
@given(scene_seeds=st.lists(st.lists(st.integers(0, 50), min_size=1, max_size=4, unique=True),
                            min_size=1, max_size=3),
       run_seeds=st.lists(st.none() | st.lists(st.integers(0, 9), min_size=1, max_size=3,
                                               unique=True), min_size=1, max_size=4))
def test_expansion_is_the_product_in_the_documented_order(scene_seeds, run_seeds):
    scenes = [{"generate": "env1" if k % 2 == 0 else "env2", "seeds": s, "n_moving": k}
              for k, s in enumerate(scene_seeds)]
    runs = [{"planner": "gwac-ga", "name": f"r{k}"} | ({} if s is None else {"seeds": s})
            for k, s in enumerate(run_seeds)]
    exp = experiment_from_dict({"experiment": "p", "scenes": scenes, "runs": runs})
    got = [(r.scene.id, r.config.name, r.seed) for r in exp.expand()]
    want = [(s.id, f"r{k}", seed) for s in exp.scenes for k, seeds in enumerate(run_seeds)
            for seed in (seeds if seeds is not None else [None])]
    assert got == want
    assert len({r.id for r in exp.expand()}) == len(got)
    assert [s.seed for s in exp.scenes] == list(itertools.chain(*scene_seeds))


def test_runs_travel_to_other_processes(example):
    runs = load_experiment(example).expand()
    back = pickle.loads(pickle.dumps(runs))
    assert back == runs and back[1].config.settings() == runs[1].config.settings()


def test_run_options_reach_the_settings():
    data = copy.deepcopy(BASE)
    data["runs"] = [
        {"planner": "gwac-ga", "name": "ga-big", "ga": {"population": 60}, "seeds": [3]},
        {"planner": "ompl-rrtstar", "params": {"range": 2.5, "goal_bias": 0.1},
         "time_limit_s": 2},
        {"simulate": "orca", "planner": "gwac-ga", "dynamic": {"trap_wait": 1.5}},
    ]
    ga, rrt, orca = experiment_from_dict(data).configs
    s = ga.settings()
    assert s["ga.population"] == 60 and s["ga.crossover.generation"] == 0.7
    assert rrt.settings()["ompl_planner"] == "geometric_RRTstar"
    assert rrt.settings()["params.range"] == 2.5 and rrt.time_limit_s == 2
    assert ga.time_limit_s == 5
    assert orca.name == "simulate-orca/gwac-ga"
    assert orca.settings()["dynamic.trap_wait"] == 1.5
    assert orca.settings()["strategy"] == "orca"


def test_every_planner_and_strategy_name_is_accepted():
    data = copy.deepcopy(BASE)
    data["runs"] = [{"planner": p} for p in PLANNERS] + [{"simulate": s} for s in STRATEGIES]
    assert len(experiment_from_dict(data).configs) == len(PLANNERS) + len(STRATEGIES)


def _set(path, value):
    def change(d):
        *head, last = path
        for k in head:
            d = d[k]
        if value is _DROP:
            del d[last]
        elif isinstance(d, list) and last == len(d):
            d.append(value)
        else:
            d[last] = value
    return change


_DROP = object()

BAD = [
    (("colour",), "red", "colour", "unknown key"),
    (("time_limit_s",), -1, "time_limit_s", "must be > 0"),
    (("time_limit_s",), 0, "time_limit_s", "must be > 0"),
    (("time_limit_s",), "1 min", "time_limit_s", "expected a number"),
    (("experiment",), _DROP, "experiment", "required field is missing"),
    (("experiment",), "", "experiment", "must not be empty"),
    (("scenes",), [], "scenes", "must not be empty"),
    (("runs",), [], "runs", "must not be empty"),
    (("runs", 1), {"planner": "rrt-star"}, "runs[1].planner", "unknown name 'rrt-star'"),
    (("runs", 1), {"planner": "gwac-exct"}, "runs[1].planner", "did you mean 'gwac-exact'"),
    (("runs", 1), {"simulate": "rvo"}, "runs[1].simulate", "unknown name 'rvo'"),
    (("runs", 1), {"simulate": "vo", "planer": "gwac-ga"}, "runs[1].planer",
     "did you mean 'planner'"),
    (("runs", 1), {"plan": "gwac-ga"}, "runs[1]", "a run is {planner"),
    (("runs", 1), "gwac-ga", "runs[1]", "a run is {planner"),
    (("runs", 1), {"planner": "gwac-exact"}, "runs[1]", "already runs[0]"),
    (("runs", 1), {"planner": "gwac-ga", "name": "ga/1"}, "runs[1].name", "may not contain"),
    (("runs", 1), {"planner": "gwac-ga", "seeds": [1, 1]}, "runs[1].seeds[1]", "twice"),
    (("runs", 1), {"planner": "gwac-ga", "seeds": [-2]}, "runs[1].seeds[0]", ">= 0"),
    (("runs", 1), {"planner": "gwac-ga", "seeds": 3}, "runs[1].seeds", "expected a list"),
    (("runs", 1), {"planner": "gwac-ga", "seeds": [1.5]}, "runs[1].seeds[0]",
     "expected an integer"),
    (("runs", 1), {"planner": "gwac-exact", "name": "x", "ga": {"population": 9}},
     "runs[1].ga", "need planner gwac-ga"),
    (("runs", 1), {"planner": "gwac-ga", "ga": {"popul": 9}}, "runs[1].ga.popul",
     "did you mean 'population'"),
    (("runs", 1), {"planner": "gwac-ga", "ga": {"population": 1}}, "runs[1].ga.population",
     ">= 2"),
    (("runs", 1), {"planner": "pyvisgraph", "params": {"range": 1}}, "runs[1].params",
     "ompl-* planners only"),
    (("runs", 1), {"planner": "ompl-prmstar", "params": {"max-nn": 1}}, "runs[1].params",
     "not a parameter name"),
    (("runs", 1), {"planner": "ompl-bitstar", "params": {"samples": [1]}},
     "runs[1].params.samples", "expected a number, text or true/false"),
    (("runs", 1), {"simulate": "wait", "time_limit_s": -3}, "runs[1].time_limit_s", "> 0"),
    (("runs", 1), {"simulate": "wait", "dynamic": {"trap_wiat": 1}},
     "runs[1].dynamic.trap_wiat", "did you mean 'trap_wait'"),
    ((7,), "seven", "(top level)", "key 7 is not a name"),
    (("runs", 1), {"planner": None}, "runs[1].planner", "expected one of gwac-exact"),
    (("scenes", 1), None, "scenes[1]", "a scene is {generate"),
    (("scenes", 1), {"generate": "env3", "seeds": [0]}, "scenes[1].generate",
     "unknown name 'env3'"),
    (("scenes", 1), {"generate": "env2"}, "scenes[1].seeds", "required field is missing"),
    (("scenes", 1), {"generate": "env2", "seeds": []}, "scenes[1].seeds", "must not be empty"),
    (("scenes", 1), {"generate": "env2", "seeds": [4, 4]}, "scenes[1].seeds[1]", "twice"),
    (("scenes", 1), {"generate": "env2", "seeds": [0], "n_moving": -1}, "scenes[1].n_moving",
     ">= 0"),
    (("scenes", 1), {"generate": "env1", "seeds": [1]}, "scenes[1]", "already in scenes[0]"),
    (("scenes", 1), {"file": ""}, "scenes[1].file", "must not be empty"),
    (("scenes", 1), {"file": "nowhere/*.yaml"}, "scenes[1].file", "matches no file"),
    (("scenes", 1), {"files": "*.yaml"}, "scenes[1]", "a scene is {generate"),
    (("scenes", 1), {"generate": "env1", "seeds": [7], "file": "x"}, "scenes[1].file",
     "unknown key"),
]


@pytest.mark.parametrize(("path", "value", "field", "words"), BAD,
                         ids=[f"{b[2]}-{k}" for k, b in enumerate(BAD)])
def test_bad_experiments_get_one_line(path, value, field, words, tmp_path):
    data = copy.deepcopy(BASE)
    data["runs"].append({"planner": "gwac-ga"})
    _set(path, value)(data)
    with pytest.raises(ScenarioError) as err:
        experiment_from_dict(data, tmp_path, source="exp.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"exp.yaml: {field}: "), msg
    assert words in msg, msg


def test_the_base_experiment_of_the_bad_cases_is_good(tmp_path):
    data = copy.deepcopy(BASE)
    data["runs"].append({"planner": "gwac-ga"})
    assert len(experiment_from_dict(data, tmp_path).expand()) == 4


@pytest.mark.parametrize(("name", "text", "words"), [
    ("e.yaml", "", "file is empty"),
    ("e.yaml", "experiment: [unclosed", "malformed YAML"),
    ("e.yaml", "experiment: a\nexperiment: b\n", "duplicate key"),
    ("e.json", "{\"experiment\": }", "malformed JSON"),
    ("e.txt", "experiment: a", "unknown file type"),
    ("e.yaml", "- 1\n- 2\n", "expected a mapping of fields"),
])
def test_unreadable_files_get_one_line(tmp_path, name, text, words):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_experiment(path)
    assert str(err.value).startswith(str(path)) and words in str(err.value)
    assert "\n" not in str(err.value)


def test_a_missing_file_and_a_bad_scenario_in_the_glob(tmp_path, example):
    with pytest.raises(ScenarioError, match="no such file"):
        load_experiment(tmp_path / "nope.yaml")
    (example.parent / "maps" / "c.yaml").write_text("version: 1\nworld: [0, 0, 10]\n")
    with pytest.raises(ScenarioError) as err:
        load_experiment(example)
    msg = str(err.value)
    assert msg.startswith(f"{example}: scenes[2].file: maps/c.yaml: world: "), msg
    assert msg.count("maps/c.yaml") == 1
    # not read before running when asked so
    assert len(load_experiment(example, check_files=False).scenes) == 11


SCHEMA_BAD = [
    (("colour",), "red"), (("time_limit_s",), -1), (("time_limit_s",), "60"),
    (("scenes",), []), (("experiment",), _DROP), (("runs", 0), {"planner": "rrt-star"}),
    (("runs", 0), {"simulate": "rvo"}), (("runs", 0), {"planner": "gwac-ga", "sedes": [1]}),
    (("runs", 0), {"plan": "gwac-ga"}), (("scenes", 0), {"generate": "env3", "seeds": [0]}),
    (("scenes", 0), {"generate": "env1", "seeds": [-1]}),
    (("scenes", 0), {"generate": "env1", "seeds": [0], "file": "x"}),
    (("runs", 0), {"planner": "ompl-rrtstar", "params": {"max-nn": 1}}),
]


def test_the_json_schema_accepts_the_example_and_refuses_bad_files(example):
    import yaml

    schema = experiment_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    json.dumps(schema)
    jsonschema.validate(yaml.safe_load(EXAMPLE), schema)
    jsonschema.validate(BASE, schema)
    for path, value in SCHEMA_BAD:
        data = copy.deepcopy(BASE)
        _set(path, value)(data)
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(data, schema)
        with pytest.raises(ScenarioError):  # and the loader agrees
            experiment_from_dict(data)


# -- the results database -----------------------------------------------------------------

# The layout of OMPL's scripts/ompl_benchmark_statistics.py (readBenchmarkLog), written out
# here from that script, not from gwac's module.
OMPL_EXPERIMENTS = ["id", "name", "totaltime", "timelimit", "memorylimit", "runcount",
                    "version", "hostname", "cpuinfo", "date", "seed", "setup"]
OMPL_PLANNERCONFIGS = ["id", "name", "settings"]
OMPL_RUNS_FIRST = ["id", "experimentid", "plannerid"]
OMPL_PROGRESS_FIRST = ["runid", "time"]
OMPL_ENUMS = ["name", "value", "description"]


def _columns(conn, table):
    return [(r[1], r[2]) for r in conn.execute(f"PRAGMA table_info({table})")]


def _synthetic(exp, seed=0):
    """One row of made-up metrics per run of ``exp`` (drawn from one Generator)."""
    rng = np.random.default_rng(seed)
    rows = []
    for run in exp.expand():
        solved = bool(rng.random() < 0.8)
        status = ("reached" if solved else "blocked") if run.config.online else \
            ("ok" if solved else "no_path")
        rows.append((run, {
            "time": float(rng.uniform(0.001, 2.0)), "solved": solved, "status": status,
            "scene": run.scene.id, "scene_kind": run.scene.kind,
            "scene_seed": run.scene.seed, "run_seed": run.seed,
            "length": float(rng.uniform(100, 200)) if solved else math.nan,
            "waits": int(rng.integers(0, 5)), "collisions_avoidable": 0,
        }))
    return rows


def _write(db, exp, rows):
    for run, values in rows:
        e = db.add_experiment(run.scene.id, timelimit=run.time_limit_s,
                              seed=run.scene.seed,
                              properties={"scene_kind": run.scene.kind,
                                          "bench_experiment": exp.name})
        p = db.add_planner(run.config.name, run.config.settings())
        db.add_run(e, p, run.id, values)


def test_the_database_has_ompls_tables_and_columns(example, tmp_path):
    exp = load_experiment(example)
    rows = _synthetic(exp)
    path = tmp_path / "r.db"
    with BenchmarkDB(path) as db:
        _write(db, exp, rows)
        db.add_progress(1, [{"time": 0.1, "best_cost": 150.0}, {"time": 0.2, "best_cost": 149}])
        db.finish()
    conn = sqlite3.connect(path)
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"experiments", "plannerConfigs", "runs", "progress", "enums"} <= tables
    exp_cols = _columns(conn, "experiments")
    assert [c for c, _ in exp_cols[:len(OMPL_EXPERIMENTS)]] == OMPL_EXPERIMENTS
    assert dict(exp_cols)["scene_kind"] == "TEXT"
    assert [c for c, _ in _columns(conn, "plannerConfigs")] == OMPL_PLANNERCONFIGS
    assert [c for c, _ in _columns(conn, "enums")] == OMPL_ENUMS
    runs = _columns(conn, "runs")
    assert [c for c, _ in runs[:3]] == OMPL_RUNS_FIRST
    types = dict(runs)
    assert types["time"] == "REAL" and types["solved"] == "BOOLEAN"
    assert types["status"] == "ENUM" and types["length"] == "REAL"
    assert types["waits"] == "INTEGER" and types["scene"] == "TEXT"
    assert types["scene_seed"] == "INTEGER" and types["run_seed"] == "INTEGER"
    # what OMPL's plotStatistics plots: the typed columns after the first three
    plotted = {c for c, t in runs[3:] if t in ("BOOLEAN", "ENUM", "INTEGER", "REAL")}
    assert {"time", "solved", "status", "length", "waits"} <= plotted
    assert [c for c, _ in _columns(conn, "progress")[:2]] == OMPL_PROGRESS_FIRST
    views = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='view'")}
    assert views == {"bestPlannerConfigs", "bestPlannerConfigsPerExperiment"}
    assert conn.execute("SELECT COUNT(*) FROM bestPlannerConfigs").fetchone()[0] == 5


def test_rows_read_back_as_written(example, tmp_path):
    exp = load_experiment(example)
    rows = _synthetic(exp, seed=3)
    path = tmp_path / "r.db"
    with BenchmarkDB(path) as db:
        _write(db, exp, rows)
        db.finish()
    conn = sqlite3.connect(path)
    # one experiments row per scene, one plannerConfigs row per run entry
    names = [r[0] for r in conn.execute("SELECT name FROM experiments ORDER BY id")]
    assert names == [s.id for s in exp.scenes]
    planners = dict(conn.execute("SELECT name, settings FROM plannerConfigs"))
    assert set(planners) == {c.name for c in exp.configs}
    assert planners["gwac-ga"] == settings_text(exp.configs[1].settings())
    got = {r[0]: r[1:] for r in conn.execute(
        "SELECT run_key, experiments.name, plannerConfigs.name, time, solved, "
        "enums.description, length, waits, run_seed, scene_seed FROM runs "
        "JOIN experiments ON experiments.id = runs.experimentid "
        "JOIN plannerConfigs ON plannerConfigs.id = runs.plannerid "
        "JOIN enums ON enums.name = 'status' AND enums.value = runs.status")}
    assert len(got) == len(rows)
    for run, v in rows:
        scene, planner, t, solved, status, length, waits, run_seed, scene_seed = got[run.id]
        assert (scene, planner, status) == (run.scene.id, run.config.name, v["status"])
        assert t == v["time"] and solved == int(v["solved"]) and waits == v["waits"]
        assert (run_seed, scene_seed) == (run.seed, run.scene.seed)
        assert length == (None if math.isnan(v["length"]) else v["length"])
    # the experiments' totals
    for sid, runcount, total in conn.execute("SELECT name, runcount, totaltime FROM "
                                             "experiments"):
        mine = [v for run, v in rows if run.scene.id == sid]
        assert runcount == 2  # gwac-ga's two seeds: the most runs of one planner
        assert total == pytest.approx(sum(v["time"] for v in mine))
    # success per planner, as Planner Arena aggregates it
    for name, avg in conn.execute("SELECT plannerConfigs.name, AVG(solved) FROM runs JOIN "
                                  "plannerConfigs ON plannerConfigs.id = runs.plannerid "
                                  "GROUP BY plannerConfigs.name"):
        mine = [v["solved"] for run, v in rows if run.config.name == name]
        assert avg == pytest.approx(sum(mine) / len(mine))
    status_enum = [r[0] for r in conn.execute("SELECT description FROM enums WHERE "
                                              "name = 'status' ORDER BY value")]
    assert tuple(status_enum) == BENCH_STATUSES


def test_resume_knows_the_runs_already_written(example, tmp_path):
    exp = load_experiment(example)
    rows = _synthetic(exp, seed=5)
    half = len(rows) // 2
    path = tmp_path / "r.db"
    with BenchmarkDB(path) as db:
        assert db.run_keys() == set()
        _write(db, exp, rows[:half])
    with BenchmarkDB(path) as db:
        done = db.run_keys()
        assert done == {run.id for run, _ in rows[:half]}
        todo = [(run, v) for run, v in rows if run.id not in done]
        assert len(todo) == len(rows) - half
        _write(db, exp, todo)
        assert db.run_keys() == {r.id for r in exp.expand()}
        run, v = rows[0]
        with pytest.raises(OptionError, match="already in"):
            db.add_run(1, 1, run.id, v)
    conn = sqlite3.connect(path)
    assert conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == len(rows)
    # reopening added no second experiments or plannerConfigs rows
    assert conn.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == len(exp.scenes)
    assert conn.execute("SELECT COUNT(*) FROM plannerConfigs").fetchone()[0] == len(exp.configs)


def test_rows_not_committed_are_not_resumed(tmp_path):
    path = tmp_path / "r.db"
    db = BenchmarkDB(path)
    e, p = db.add_experiment("s", timelimit=1.0), db.add_planner("x", {})
    db.add_run(e, p, "s/x/0", {"time": 1.0})
    db.commit()
    db.add_run(e, p, "s/x/1", {"time": 1.0})
    db.close()  # as a killed writer would
    assert BenchmarkDB(path).run_keys() == {"s/x/0"}


def test_planners_and_experiments_are_found_again():
    with BenchmarkDB(":memory:") as db:
        a = db.add_planner("gwac-ga", {"ga.population": 30})
        assert db.add_planner("gwac-ga", {"ga.population": 30}) == a
        assert db.add_planner("gwac-ga", {"ga.population": 60}) != a
        e = db.add_experiment("env1-s0", timelimit=60)
        assert db.add_experiment("env1-s0", timelimit=60) == e
        assert db.add_experiment("env1-s1", timelimit=60) != e


@pytest.mark.parametrize(("values", "words"), [
    ({"time": "fast"}, "REAL column"),
    ({"solved": 1.5}, "BOOLEAN column"),
    ({"status": "lost"}, "not one of"),
    ({"status": len(BENCH_STATUSES)}, "not one of"),
    ({"bad name": 1}, "not a column name"),
    ({"1st": 1}, "not a column name"),
    ({"plannerid": 3}, "set by the database"),
    ({"length": [1, 2]}, "cannot store list"),
    ({"run_key": "x"}, "run_key"),
])
def test_bad_values_are_refused(values, words):
    with BenchmarkDB(":memory:") as db:
        e, p = db.add_experiment("s", timelimit=1.0), db.add_planner("x", {})
        with pytest.raises(OptionError, match=words):
            db.add_run(e, p, "s/x", values)
        assert db.run_keys() == set()


def test_metric_columns_are_typed_by_their_first_value(tmp_path):
    path = tmp_path / "r.db"
    with BenchmarkDB(path) as db:
        e, p = db.add_experiment("s", timelimit=1.0), db.add_planner("x", {})
        db.add_run(e, p, "a", {"clearance": None, "count": np.int64(3)})
        assert "clearance" not in db.columns("runs")  # no value to type it by yet
        db.add_run(e, p, "b", {"clearance": np.float64(0.25), "count": 4, "ok": np.bool_(True),
                               "ratio": math.inf})
        cols = db.columns("runs")
        assert (cols["clearance"], cols["count"], cols["ok"], cols["ratio"]) == \
            ("REAL", "INTEGER", "BOOLEAN", "REAL")
        db.add_run(e, p, "c", {"clearance": 2})  # an integer into a REAL column is fine
        with pytest.raises(OptionError, match="INTEGER column"):
            db.add_run(e, p, "d", {"count": 2.5})
    rows = sqlite3.connect(path).execute(
        "SELECT run_key, clearance, count, ok, ratio FROM runs ORDER BY id").fetchall()
    assert rows == [("a", None, 3, None, None), ("b", 0.25, 4, 1, None), ("c", 2.0, None, None,
                                                                          None)]


def test_enums_are_kept_across_sessions(tmp_path):
    path = tmp_path / "r.db"
    with BenchmarkDB(path) as db:
        db.add_enum("decision", ["go", "wait", "accelerate", "maneuver"])
        e, p = db.add_experiment("s", timelimit=1.0), db.add_planner("x", {})
        db.add_run(e, p, "a", {"decision": "wait"})
    with BenchmarkDB(path) as db:
        db.add_run(1, 1, "b", {"decision": "maneuver"})
        assert db.columns("runs")["decision"] == "ENUM"
        with pytest.raises(OptionError, match="enum 'decision'"):
            db.add_enum("decision", ["stop", "go"])
    got = sqlite3.connect(path).execute("SELECT decision FROM runs ORDER BY id").fetchall()
    assert got == [(1,), (3,)]


def test_a_database_with_another_status_enum_is_refused(tmp_path):
    path = tmp_path / "other.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE enums (name VARCHAR(512), value INTEGER, description TEXT, "
                 "PRIMARY KEY (name, value))")
    conn.executemany("INSERT INTO enums VALUES ('status', ?, ?)",
                     [(0, "Unknown status"), (1, "Invalid start")])
    conn.commit()
    conn.close()
    with pytest.raises(OptionError, match="enum 'status'"):
        BenchmarkDB(path)


def test_progress_rows():
    with BenchmarkDB(":memory:") as db:
        e, p = db.add_experiment("s", timelimit=1.0), db.add_planner("x", {})
        r = db.add_run(e, p, "a", {"time": 0.3})
        assert db.add_progress(r, [{"time": t, "best_cost": 10 - t} for t in (0.1, 0.2)]) == 2
        got = db.conn.execute("SELECT runid, time, best_cost FROM progress ORDER BY time")
        assert got.fetchall() == [(r, 0.1, 9.9), (r, 0.2, 9.8)]
        with pytest.raises(OptionError, match="time"):
            db.add_progress(r, [{"best_cost": 1.0}])


def test_a_file_that_is_not_a_database_is_refused_in_one_line(tmp_path):
    path = tmp_path / "r.db"
    path.write_bytes(b"this is not sqlite, " * 100)
    with pytest.raises(OptionError) as err:
        BenchmarkDB(path)
    assert str(err.value).startswith(f"{path}: cannot open") and "\n" not in str(err.value)


def test_record_writes_a_run_with_its_scene_and_planner_rows(example, tmp_path):
    exp = load_experiment(example)
    rows = _synthetic(exp, seed=9)
    by_hand, recorded = tmp_path / "a.db", tmp_path / "b.db"
    with BenchmarkDB(by_hand) as db:
        _write(db, exp, rows)
    with BenchmarkDB(recorded) as db:
        for run, values in rows:
            mine = {k: v for k, v in values.items()
                    if k not in ("scene", "scene_kind", "scene_seed", "run_seed")}
            db.record(run, mine, experiment=exp.name)
    query = ("SELECT run_key, experiments.name, experiments.seed, runs.scene_kind, "
             "plannerConfigs.name, settings, time, solved, status, length, run_seed, "
             "scene_seed, scene FROM runs JOIN experiments ON experiments.id = experimentid "
             "JOIN plannerConfigs ON plannerConfigs.id = plannerid ORDER BY runs.id")
    a = sqlite3.connect(by_hand).execute(query).fetchall()
    b = sqlite3.connect(recorded).execute(query).fetchall()
    assert a == b and len(a) == len(rows)
    setups = dict(sqlite3.connect(recorded).execute("SELECT name, setup FROM experiments"))
    assert setups["env2-s1"] == "generate env2 seed 1"
    assert setups["maps/a.yaml"] == f"file {(example.parent / 'maps' / 'a.yaml').resolve()}"
