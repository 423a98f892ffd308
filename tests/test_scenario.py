"""Scenario files, format version 1: loading, defaults, round trips and error details."""

from __future__ import annotations

import json

import pytest
import yaml

from gwac.errors import ScenarioError
from gwac.scenario import (
    GAConfig,
    Scenario,
    builtin_names,
    load_scenario,
    save_scenario,
    scenario_from_dict,
    scenario_json_schema,
)

BASE = {
    "version": 1,
    "world": [0, 0, 50, 40],
    "margin": 0.5,
    "robot": {"start": [1, 1], "goal": [49, 39], "speed": 1.0, "max_speed": 2.0,
              "sensor_range": 5.0},
    "static_obstacles": [[[10, 10], [20, 10], [15, 20]]],
}

FULL_YAML = """\
version: 1
name: full example
world: [0, 0, 100, 100]
margin: 2.0
enlarge: offset
robot:
  start: [5, 5]
  goal: [95, 90]
  speed: 1.5
  max_speed: 5.0
  sensor_range: 20.0
static_obstacles:
  - [[10, 10], [30, 10], [30, 20], [10, 20]]
  - [[60, 60], [60, 80], [80, 80]]          # clockwise is fine
dynamic_obstacles:
  - shape: [[-1, -1], [1, -1], [0, 1]]
    start: [50, 0]
    appear: 2.5
    legs:
      - {velocity: [0, 1.2], duration: 40}
      - {velocity: [0, -1.2], duration: 10}
planner:
  method: exact
  seed: 7
  ga: {population: 40, generations: 50, stall_generations: 20,
       crossover: {generation: 0.9, individual: 0.5}}
  dynamic: {trap_wait: 2.0, sensing_period: 0.2, speed_step: 0.05, timeout_s: 600}
"""


def _err(data) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, source="x.yaml")
    return info.value


def test_full_example_reads_every_field(tmp_path):
    path = tmp_path / "full.yaml"
    path.write_text(FULL_YAML)
    scn = load_scenario(path)
    assert scn.name == "full example" and scn.enlarge == "offset"
    assert scn.robot.goal == [95, 90] and scn.robot.sensor_range == 20.0
    assert len(scn.static_obstacles) == 2
    dyn = scn.dynamic_obstacles[0]
    assert dyn.appear == 2.5 and dyn.legs[1].velocity == [0, -1.2] and dyn.legs[0].duration == 40
    assert scn.planner.method == "exact" and scn.planner.seed == 7
    assert scn.planner.ga.population == 40 and scn.planner.ga.stall_generations == 20
    assert scn.planner.ga.crossover.generation == 0.9
    # unspecified GA rates keep the paper's defaults
    assert scn.planner.ga.mutation == GAConfig().mutation
    assert scn.planner.dynamic.timeout_s == 600 and scn.planner.dynamic.speed_step == 0.05


def test_defaults():
    scn = scenario_from_dict(BASE)
    assert scn.enlarge == "bbox"
    assert scn.dynamic_obstacles == [] and scn.name is None
    assert scn.planner.method == "ga" and scn.planner.seed == 0
    assert scn.planner.ga.population == 30 and scn.planner.ga.generations == 100
    assert (scn.planner.ga.crossover.generation, scn.planner.ga.crossover.individual) == (0.7, 0.6)
    assert scn.planner.dynamic.trap_wait == 3.0


@pytest.mark.parametrize("suffix", [".yaml", ".yml", ".json", ".YAML"])
def test_save_load_round_trip(tmp_path, suffix):
    src = tmp_path / "full.yaml"
    src.write_text(FULL_YAML)
    scn = load_scenario(src)
    out = save_scenario(scn, tmp_path / f"copy{suffix}")
    again = load_scenario(out)
    assert again == scn
    text = out.read_text()
    if suffix == ".json":
        assert json.loads(text)["version"] == 1
    else:
        assert yaml.safe_load(text)["version"] == 1


def test_yaml_and_json_give_the_same_scenario(tmp_path):
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(BASE))
    (tmp_path / "a.json").write_text(json.dumps(BASE))
    assert load_scenario(tmp_path / "a.yaml") == load_scenario(tmp_path / "a.json")


def test_extension_decides_the_parser(tmp_path):
    # YAML flow syntax that is not JSON must be refused in a .json file
    (tmp_path / "a.json").write_text("{version: 1}")
    with pytest.raises(ScenarioError, match="malformed JSON"):
        load_scenario(tmp_path / "a.json")


def test_yaml_exponent_numbers_are_numbers(tmp_path):
    text = yaml.safe_dump(BASE).replace("margin: 0.5", "margin: 5e-1")
    assert "5e-1" in text
    (tmp_path / "e.yaml").write_text(text)
    assert load_scenario(tmp_path / "e.yaml").margin == 0.5


def test_yaml_merge_keys_work(tmp_path):
    text = (
        "version: 1\nworld: &w [0, 0, 50, 40]\nmargin: 0.5\n"
        "robot: {<<: {speed: 1.0, max_speed: 2.0, sensor_range: 5.0}, start: [1, 1], "
        "goal: [49, 39]}\n"
    )
    (tmp_path / "m.yaml").write_text(text)
    assert load_scenario(tmp_path / "m.yaml").robot.max_speed == 2.0


def test_utf8_bom_is_accepted(tmp_path):
    (tmp_path / "bom.json").write_bytes(b"\xef\xbb\xbf" + json.dumps(BASE).encode())
    assert load_scenario(tmp_path / "bom.json").margin == 0.5


def test_strict_types_no_silent_coercion():
    assert _err({**BASE, "margin": "0.5"}).field == "margin"
    assert _err({**BASE, "planner": {"seed": 1.5}}).field == "planner.seed"
    assert "integer" in _err({**BASE, "planner": {"ga": {"population": 3.0}}}).problem


def test_error_carries_source_field_and_problem():
    e = _err({**BASE, "robot": {**BASE["robot"], "sensor_range": -1}})
    assert (e.source, e.field) == ("x.yaml", "robot.sensor_range")
    assert e.problem == "must be > 0 (got -1)"
    assert str(e) == "x.yaml: robot.sensor_range: must be > 0 (got -1)"


def test_unknown_key_reported_before_the_missing_field_it_causes():
    robot = dict(BASE["robot"])
    robot["sensor-range"] = robot.pop("sensor_range")
    e = _err({**BASE, "robot": robot})
    assert e.field == "robot.sensor-range"
    assert "did you mean 'sensor_range'?" in e.problem
    assert "(and 1 more problem)" in e.problem


def test_unknown_key_deep_lists_allowed_keys():
    data = {**BASE, "dynamic_obstacles": [
        {"shape": [[0, 0], [1, 0], [0, 1]], "start": [5, 5],
         "legs": [{"velocity": [1, 0], "duration": 1},
                  {"velocity": [1, 0], "duration": 1, "speed": 3}]}]}
    e = _err(data)
    assert e.field == "dynamic_obstacles[0].legs[1].speed"
    assert "(allowed: duration, velocity)" in e.problem


def test_start_on_enlarged_boundary_and_world_corner_are_valid():
    # bbox of the triangle grown by 0.5: x in [9.5, 20.5], y in [9.5, 20.5]
    scn = scenario_from_dict({**BASE, "robot": {**BASE["robot"], "start": [9.5, 15],
                                                "goal": [50, 40]}})
    assert scn.robot.start == [9.5, 15]
    e = _err({**BASE, "robot": {**BASE["robot"], "start": [9.6, 15]}})
    assert e.field == "robot.start" and "static_obstacles[0]" in e.problem


def test_offset_mode_is_tighter_than_bbox_for_validation():
    # (11, 18) is inside the triangle's bounding box grown by 0.5, but far from the triangle
    robot = {**BASE["robot"], "start": [11, 18]}
    assert _err({**BASE, "robot": robot}).field == "robot.start"
    assert scenario_from_dict({**BASE, "enlarge": "offset", "robot": robot}).enlarge == "offset"


def test_builtins_load():
    names = builtin_names()
    assert "fig5" in names
    for name in names:
        assert isinstance(load_scenario(name), Scenario)


def test_with_planner_returns_a_changed_copy():
    scn = scenario_from_dict(BASE)
    other = scn.with_planner(method="exact", seed=4)
    assert (other.planner.method, other.planner.seed) == ("exact", 4)
    assert scn.planner.method == "ga"


def test_schema_lists_every_field_with_defaults():
    schema = scenario_json_schema()
    assert schema["title"].endswith("version 1")
    ga = schema["$defs"]["GAConfig"]["properties"]
    assert set(ga) == set(GAConfig.model_fields)
    assert ga["population"]["default"] == 30
    dyn = schema["$defs"]["DynamicConfig"]["properties"]
    assert set(dyn) == {"trap_wait", "sensing_period", "speed_step", "timeout_s", "crowd"}
    assert dyn["crowd"]["default"] == "never"
    assert {"type": "integer", "minimum": 1} in dyn["crowd"]["anyOf"]
