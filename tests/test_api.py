"""The public API at the top of the package: functions, keyword-only options, one seed
normalisation, StrEnums for every status and kind, one error tree."""

import inspect
import json
import typing

import numpy as np
import pytest

import gwac
from gwac.errors import GwacError, InputTypeError, OptionError, ScenarioError
from gwac.geometry import EnlargeMode, enlarge_polygon
from gwac.geometry.polygons import ENLARGE_MODES
from gwac.online.kinds import DecisionKind, EventKind, RunStatus
from gwac.planning import METHODS, Method, PlanStatus
from gwac.scenario.models import PlannerConfig, Scenario


@pytest.fixture(scope="module")
def fig5():
    return gwac.load_scenario("fig5")


def test_the_api_functions_are_functions_at_the_top():
    for name in ("load_scenario", "save_scenario", "plan", "simulate", "audit",
                 "generate_scene"):
        assert inspect.isfunction(getattr(gwac, name)), name
    assert gwac.Scenario is Scenario


@pytest.mark.parametrize("name", ["plan", "simulate", "audit"])
def test_options_are_keyword_only(name):
    params = inspect.signature(getattr(gwac, name)).parameters.values()
    positional = [p.name for p in params
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    assert positional == {"plan": ["scenario", "method"], "simulate": ["scenario"],
                          "audit": ["scenario", "trajectory"]}[name]


def test_none_means_the_scenarios_own_method_and_seed(fig5):
    scn = fig5.with_planner(method="ga", seed=4)
    default = gwac.plan(scn)
    assert default.method is Method.GA and default.extra["seed"] == 4
    explicit = gwac.plan(scn, "ga", seed=4)
    assert default.vertices == explicit.vertices and default.length == explicit.length
    assert gwac.plan(scn.with_planner(method="exact")).method is Method.EXACT


def test_a_generator_seed_draws_the_same_stream_as_its_integer():
    scn = gwac.generate_scene("env2", seed=3)
    by_int = gwac.plan(scn, "ga", seed=11)
    by_gen = gwac.plan(scn, "ga", seed=np.random.default_rng(11))
    assert by_int.vertices == by_gen.vertices
    assert by_int.extra["history"] == by_gen.extra["history"]
    assert by_gen.extra["seed"] is None  # a Generator has no integer to write down
    run = gwac.simulate(scn, method="ga", seed=np.random.default_rng(11))
    assert run.seed is None and run.to_dict()["seed"] is None
    assert run.plan.vertices == by_int.vertices


@pytest.mark.parametrize("seed, error, builtin", [
    (-1, OptionError, ValueError), (True, InputTypeError, TypeError),
    (1.5, InputTypeError, TypeError), ("3", InputTypeError, TypeError),
])
def test_bad_seeds_are_gwac_errors_and_builtin_errors(fig5, seed, error, builtin):
    for call in (lambda: gwac.plan(fig5, "ga", seed=seed),
                 lambda: gwac.simulate(fig5, method="exact", seed=seed),
                 lambda: gwac.generate_scene("env1", seed=seed)):
        with pytest.raises(error) as exc:
            call()
        assert isinstance(exc.value, GwacError) and isinstance(exc.value, builtin)


def test_misuse_is_caught_by_except_gwac_error(fig5):
    cases = [
        lambda: gwac.plan(fig5, "dijkstra"),
        lambda: enlarge_polygon([[0, 0], [1, 0], [0, 1]], 1.0, "circle"),
        lambda: gwac.audit(fig5, np.zeros((0, 3))),
        lambda: gwac.generate_scene("env3"),
        lambda: gwac.load_scenario("no-such-scene"),
    ]
    for call in cases:
        with pytest.raises(GwacError) as exc:
            call()
        assert isinstance(exc.value, ValueError)
    assert issubclass(ScenarioError, ValueError)


def test_enums_match_the_file_format_and_the_cli():
    (literal,) = [typing.get_args(a) for a in [PlannerConfig.model_fields["method"].annotation]]
    assert literal == METHODS == tuple(Method)
    assert typing.get_args(Scenario.model_fields["enlarge"].annotation) == ENLARGE_MODES
    assert ENLARGE_MODES == tuple(EnlargeMode)
    from gwac.cli import build_parser
    from gwac.maps.generate import LIKE

    sub = build_parser()._subparsers._group_actions[0].choices
    for cmd in ("plan", "simulate"):
        method = next(a for a in sub[cmd]._actions if a.dest == "method")
        assert tuple(method.choices) == METHODS
    like = next(a for a in sub["generate"]._actions if a.dest == "like")
    assert tuple(like.choices) == tuple(LIKE)


def test_statuses_and_kinds_are_str_enums_in_objects_and_strings_in_files(fig5):
    run = gwac.simulate(fig5, method="exact")
    assert run.status is RunStatus.REACHED and run.reached
    assert run.plan.status is PlanStatus.OK and run.plan.method is Method.EXACT
    kinds = [e["kind"] for e in run.events]
    assert all(isinstance(k, EventKind) for k in kinds) and kinds[-1] is EventKind.REACHED
    text = json.dumps(run.to_dict())
    data = json.loads(text)
    assert data["status"] == "reached" and type(data["status"]) is str
    assert data["events"][-1]["kind"] == "reached"
    assert {k.value for k in DecisionKind} == {"cruise", "accelerate", "wait", "maneuver",
                                               "evade", "blocked"}
