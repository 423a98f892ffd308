"""The GA's time budget (issue 12): ``plan_ga(..., time_budget_s=S)``, ``gwac.plan``'s
``time_budget_s``, ``gwac plan --time-limit S`` and the ``gwac-ga`` bench adapter.

No assertion here is about how long anything took: a budget run is checked by what it
returns (why it stopped, how many generations, a valid path), and against the same run
without a budget.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import gwac
from gwac.bench import experiment_from_dict
from gwac.bench.adapters import plan_ga as bench_plan_ga
from gwac.bench.peers import path_length, path_problem
from gwac.bench.runner import execute_run
from gwac.cli import main
from gwac.errors import OptionError
from gwac.planning import build_visibility, plan_ga
from gwac.planning.ga.planner import STOP_REASONS
from gwac.scenario import GAConfig, load_scenario, prepare

GRAPHS = {name: build_visibility(load_scenario(name)) for name in ("fig5", "env1", "env2")}

#: so many generations that no run here can end by running them all
MANY = 100_000


def _same_run(a, b, *, why: bool = True) -> None:
    """Two plans of the same generations: everything but the clock and the budget equal
    (and why they stopped, unless ``why``)."""
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):
        for key in ("compute_time_s", "time_budget_s") + (() if why else ("stopped",)):
            d.pop(key)
    assert json.dumps(da) == json.dumps(db)


@pytest.mark.parametrize("name", sorted(GRAPHS))
@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize("config", [GAConfig(), GAConfig(generations=400, stall_generations=6)],
                         ids=["default", "stall"])
def test_a_budget_that_does_not_stop_the_ga_changes_nothing(name, seed, config):
    graph = GRAPHS[name]
    free = plan_ga(graph, config, seed=seed)
    assert free.extra["time_budget_s"] is None
    expected = "stall" if config.stall_generations else "generations"
    if expected == "stall" and free.extra["generations_run"] == config.generations:
        expected = "generations"  # the stall stop never fired
    assert free.extra["stopped"] == expected
    for budget in (math.inf, 1e6):
        timed = plan_ga(graph, config, seed=seed, time_budget_s=budget)
        assert timed.extra["time_budget_s"] == budget
        assert timed.extra["stopped"] == free.extra["stopped"]
        _same_run(free, timed)
    # the progress callback sees every generation, with or without a budget
    seen: list[int] = []
    timed = plan_ga(graph, config, seed=seed, progress=lambda g, f: seen.append(g),
                    time_budget_s=1e6)
    assert seen == list(range(1, free.extra["generations_run"] + 1))
    _same_run(free, timed)


@pytest.mark.parametrize("name", sorted(GRAPHS))
@pytest.mark.parametrize("budget", [1e-4, 0.02])
def test_the_budget_stops_the_ga_with_its_best_so_far(name, budget):
    graph = GRAPHS[name]
    r = plan_ga(graph, GAConfig(generations=MANY), seed=1, time_budget_s=budget)
    assert r.extra["stopped"] == "budget" and r.extra["stopped"] in STOP_REASONS
    gens = r.extra["generations_run"]
    assert 0 <= gens < MANY
    assert len(r.extra["history"]["min"]) == gens + 1
    assert r.status in (gwac.PlanStatus.OK, gwac.PlanStatus.INFEASIBLE)
    problem = graph.problem
    if r.ok:
        assert path_problem(problem, r.path) is None  # gwac's own check of a path
        assert r.length == pytest.approx(path_length(r.path))
        assert r.extra["history"]["min"][-1] == pytest.approx(r.length)
    else:
        assert r.length == math.inf
    # stopped after k generations, it is the run of k generations without a budget
    if gens > 0:
        _same_run(r, plan_ga(graph, GAConfig(generations=gens), seed=1), why=False)


def test_no_feasible_path_within_the_budget_is_a_status_not_an_error():
    graph = GRAPHS["env2"]
    r = plan_ga(graph, GAConfig(population=4, generations=MANY), seed=0, time_budget_s=0.0)
    assert r.extra["generations_run"] == 0 and r.extra["stopped"] == "budget"
    best = plan_ga(graph, GAConfig(population=4, generations=1), seed=0)
    # env2's initial population of 4 (seed 0) has no feasible chromosome: the result is the
    # status infeasible with the best infeasible one, not an exception
    assert r.status is gwac.PlanStatus.INFEASIBLE
    assert r.length == math.inf and r.extra["first_feasible_generation"] is None
    assert r.extra["history"]["min"][0] == best.extra["history"]["min"][0]


def test_gwac_plan_passes_the_budget_to_the_ga():
    scn = load_scenario("env1")
    r = gwac.plan(scn, "ga", seed=2, ga=GAConfig(generations=MANY), time_budget_s=0.01)
    assert r.extra["stopped"] == "budget" and r.extra["time_budget_s"] == 0.01
    assert r.extra["generations_run"] < MANY
    if r.ok:
        assert path_problem(r.problem, r.path) is None
    free = gwac.plan(scn, "ga", seed=2)
    timed = gwac.plan(scn, "ga", seed=2, time_budget_s=1e6)
    _same_run(free, timed)
    # the exact planner takes the value and has no budget
    exact = gwac.plan(scn, "exact", time_budget_s=1e-9)
    assert exact.to_dict()["length"] == gwac.plan(scn, "exact").to_dict()["length"]


@pytest.mark.parametrize("bad", [-1, -1e-9, math.nan, "1", True, [1.0], np.array([1.0])])
@pytest.mark.parametrize("method", ["ga", "exact"])
def test_bad_budgets_are_option_errors(bad, method):
    with pytest.raises(OptionError) as info:
        gwac.plan(load_scenario("fig5"), method, time_budget_s=bad)
    text = str(info.value)
    assert "\n" not in text and text.startswith("time_budget_s: ")
    with pytest.raises(OptionError):
        plan_ga(GRAPHS["fig5"], GAConfig(), time_budget_s=bad)


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf", "x", "1s"])
def test_cli_bad_time_limit_is_one_line_exit_2(value, capsys):
    assert main(["plan", "fig5", "--time-limit", value]) == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "--time-limit" in err


@pytest.mark.parametrize("extra", [["--method", "exact"], ["--queries", "q.csv"]])
def test_cli_time_limit_is_for_the_ga_only(extra, capsys):
    assert main(["plan", "fig5", "--time-limit", "1", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--time-limit" in err


def test_cli_time_limit_stops_the_ga_and_says_so(tmp_path, capsys):
    out = tmp_path / "plan.json"
    status = main(["plan", "env1", "--seed", "3", "--generations", str(MANY),
                   "--time-limit", "0.05", "--out", str(out)])
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["stopped"] == "budget" and data["time_budget_s"] == 0.05
    assert data["generations_run"] < MANY
    assert status == (0 if data["status"] == "ok" else 3)
    assert "stopped by the time limit of 0.05 s" in text
    # without a budget, all the generations and the same JSON keys
    out2 = tmp_path / "free.json"
    assert main(["plan", "env1", "--seed", "3", "--out", str(out2), "--quiet"]) == 0
    free = json.loads(out2.read_text())
    assert free["stopped"] == "generations" and free["time_budget_s"] is None
    assert free["generations_run"] == load_scenario("env1").planner.ga.generations


def _experiment(time_limit_s: float, ga: dict) -> object:
    return experiment_from_dict({
        "experiment": "budget", "scenes": [{"generate": "env2", "seeds": [0]}],
        "runs": [{"planner": "gwac-ga", "seeds": [1], "ga": ga}],
        "time_limit_s": time_limit_s})


def test_bench_adapter_gives_the_ga_the_room_left():
    exp = _experiment(60, {"generations": MANY})
    (config,) = exp.configs
    scn = load_scenario("env2")
    row = bench_plan_ga(scn, config, 1, 1e-3)  # a limit spent before the GA starts
    assert row["status"] in ("ok", "infeasible") and row["solved"] == (row["status"] == "ok")
    assert row["stopped"] == "budget" and row["generations_run"] < MANY
    assert math.isfinite(row["time"])
    optimum = gwac.plan(scn, "exact").length
    if row["solved"]:
        assert row["path_length"] == pytest.approx(row["length_ratio"] * optimum)
        assert row["length_ratio"] >= 1.0 - 1e-9
    # a roomy limit: the same row as the GA without a budget
    free = gwac.plan(prepare(scn), "ga", seed=1, ga=GAConfig(generations=100))
    row = bench_plan_ga(scn, experiment_from_dict({
        "experiment": "x", "scenes": [{"generate": "env2", "seeds": [0]}],
        "runs": [{"planner": "gwac-ga", "ga": {"generations": 100}}]}).configs[0], 1, 600.0)
    assert row["stopped"] == "generations" and row["generations_run"] == 100
    assert row["path_length"] == pytest.approx(free.length)


def test_bench_run_past_its_generations_budget_is_a_normal_row():
    # without a budget these generations take far longer than the limit (the runner would
    # kill the run: a time_limit row); with it the GA stops and its row is a result
    run = _experiment(6, {"population": 300, "generations": MANY}).expand()[0]
    row = execute_run(run)
    assert row["status"] in ("ok", "infeasible"), row
    assert row["stopped"] == "budget" and row["generations_run"] < MANY
    assert "error" not in row


def test_bench_online_run_along_a_ga_path_budgets_the_ga():
    # an on-line run along a gwac-ga path: the GA gets its share of the limit
    # (ONLINE_BUDGET_FRACTION) and stops, and the run is driven and audited along its path
    # (without the budget these generations take far longer than the limit)
    exp = experiment_from_dict({
        "experiment": "budget", "scenes": [{"generate": "env1", "seeds": [0]}],
        "runs": [{"simulate": "gwac", "planner": "gwac-ga", "seeds": [1],
                  "ga": {"population": 300, "generations": MANY}}],
        "time_limit_s": 10})
    row = execute_run(exp.expand()[0])
    assert row["status"] == "reached", row
    assert row["avoidable"] == 0 and "error" not in row
    assert math.isfinite(row["plan_time"]) and row["length_ratio"] >= 1.0 - 1e-9
