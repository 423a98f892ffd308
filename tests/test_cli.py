"""The command line as a user runs it: bad input, validate, schema, graph and exact plans.

Every bad input must give exit status 2 and exactly one line on stderr,
``gwac: error: FILE: FIELD: problem``, with no traceback. Most cases run ``gwac.cli.main``
in-process (an uncaught exception fails the test); a few run the installed ``gwac`` program
in a subprocess to check what a user really sees.
"""

from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from gwac.cli import main
from gwac.planning import build_visibility
from gwac.scenario import Scenario, load_scenario

GOOD = {
    "version": 1,
    "name": "cli test",
    "world": [0, 0, 100, 100],
    "margin": 1.0,
    "robot": {"start": [5, 5], "goal": [95, 95], "speed": 1.5, "max_speed": 5.0,
              "sensor_range": 20.0},
    "static_obstacles": [
        [[40, 40], [60, 40], [60, 60], [40, 60]],
        [[10, 70], [20, 70], [20, 80]],
    ],
    "dynamic_obstacles": [
        {"shape": [[-1, -1], [1, -1], [0, 1]], "start": [50, 0], "appear": 0.0,
         "legs": [{"velocity": [0, 1.2], "duration": 40}, {"velocity": [0, -1.2], "duration": 10}]},
    ],
}


def _gwac_program() -> list[str]:
    exe = Path(sys.executable).with_name("gwac")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "gwac.cli"]


def _set(data: dict, path: str, value) -> dict:
    """Copy of ``data`` with the dotted/indexed ``path`` (e.g. ``a.b[1].c``) set to value."""
    out = copy.deepcopy(data)
    parts: list = []
    for name in path.split("."):
        while "[" in name:
            head, rest = name.split("[", 1)
            if head:
                parts.append(head)
            idx, name = rest.split("]", 1)
            parts.append(int(idx))
        if name:
            parts.append(name)
    node = out
    for p in parts[:-1]:
        node = node[p]
    node[parts[-1]] = value
    return out


def _drop(data: dict, path: str) -> dict:
    out = copy.deepcopy(data)
    *head, last = path.split(".")
    node = out
    for p in head:
        node = node[p]
    del node[last]
    return out


def _yaml(data) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def _json(data) -> str:
    return json.dumps(data)


# (id, file name, content, field expected in the message, words expected in the problem)
# content is str (written as text), bytes (written raw) or None (no file at all).
PLANNER = {"method": "exact"}
CASES = [
    ("missing-file", "nothing.yaml", None, None, ["no such file"]),
    ("empty", "empty.yaml", "", None, ["empty"]),
    ("blank", "blank.json", "  \n\n", None, ["empty"]),
    ("malformed-yaml", "bad.yaml", "version: 1\nworld: [0, 0, 1\n", None,
     ["malformed YAML", "line"]),
    ("malformed-yaml-tab", "tab.yaml", "version: 1\n\tworld: 3\n", None, ["malformed YAML"]),
    ("malformed-json", "bad.json", '{"version": 1, "world": [0, 0, 1, 1],', None,
     ["malformed JSON", "line 1"]),
    ("binary", "bin.yaml", bytes(range(256)), None, ["not a text file"]),
    ("not-utf8", "latin.yaml", "name: caf\xe9\n".encode("latin-1"), None, ["not a text file"]),
    ("top-level-list", "list.yaml", "- 1\n- 2\n", None, ["mapping", "top level", "list"]),
    ("top-level-number", "num.json", "5", None, ["mapping", "top level"]),
    ("missing-required", "noworld.yaml", _yaml(_drop(GOOD, "world")), "world",
     ["required", "missing"]),
    ("missing-nested", "nogoal.yaml", _yaml(_drop(GOOD, "robot.goal")), "robot.goal",
     ["required"]),
    ("unknown-key-typo", "typo.yaml",
     _yaml(_set(_drop(GOOD, "robot.sensor_range"), "robot.sensor_rang", 20)),
     "robot.sensor_rang", ["unknown key", "did you mean 'sensor_range'", "allowed:",
                           "max_speed"]),
    ("unknown-top-key", "top.json", _json({**GOOD, "obstacles": []}), "obstacles",
     ["unknown key", "static_obstacles"]),
    ("string-for-number", "str.yaml", _yaml(_set(GOOD, "robot.sensor_range", "twenty")),
     "robot.sensor_range", ["expected a number", "text 'twenty'"]),
    ("quoted-number", "quoted.json", _json(_set(GOOD, "margin", "1.0")), "margin",
     ["expected a number", "text '1.0'"]),
    ("bool-for-number", "bool.yaml", _yaml(_set(GOOD, "robot.speed", True)), "robot.speed",
     ["expected a number", "true (a boolean)"]),
    ("null-for-number", "null.yaml", _yaml(_set(GOOD, "margin", None)), "margin",
     ["expected a number", "empty value"]),
    ("point-with-3-numbers", "p3.yaml", _yaml(_set(GOOD, "robot.start", [5, 5, 0])),
     "robot.start", ["point [x, y]", "2 numbers", "got 3"]),
    ("vertex-with-1-number", "v1.yaml", _yaml(_set(GOOD, "static_obstacles[1][2]", [20])),
     "static_obstacles[1][2]", ["point [x, y]", "got 1"]),
    ("coordinate-text", "ctext.yaml", _yaml(_set(GOOD, "static_obstacles[0][1][0]", "x")),
     "static_obstacles[0][1][0]", ["expected a number", "text 'x'"]),
    ("yaml-nan", "nan.yaml", _yaml(_set(GOOD, "robot.sensor_range", math.nan)),
     "robot.sensor_range", ["finite number", "nan"]),
    ("yaml-inf", "inf.yaml", _yaml(_set(GOOD, "margin", math.inf)), "margin",
     ["finite number", "inf"]),
    ("yaml-exponent-overflow", "big.yaml", _yaml(GOOD).replace("margin: 1.0", "margin: 1e999"),
     "margin", ["finite number"]),
    ("json-nan", "nan.json", _json(_set(GOOD, "world[2]", math.nan)), "world[2]",
     ["finite number", "nan"]),
    ("json-infinity", "inf.json", _json(_set(GOOD, "robot.goal[0]", -math.inf)),
     "robot.goal[0]", ["finite number", "inf"]),
    ("polygon-2-vertices", "p2.yaml", _yaml(_set(GOOD, "static_obstacles[1]", [[0, 0], [1, 1]])),
     "static_obstacles[1]", ["at least 3 vertices", "got 2"]),
    ("polygon-2-distinct", "p2d.yaml",
     _yaml(_set(GOOD, "static_obstacles[1]", [[10, 70], [20, 70], [20, 70], [10, 70]])),
     "static_obstacles[1]", ["3 distinct vertices", "got 2"]),
    ("self-intersecting", "bow.yaml",
     _yaml(_set(GOOD, "static_obstacles[1]", [[10, 70], [20, 80], [20, 70], [10, 80]])),
     "static_obstacles[1]", ["self-intersecting", "near 15, 75"]),
    ("zero-area", "flat.yaml",
     _yaml(_set(GOOD, "static_obstacles[0]", [[10, 70], [20, 70], [30, 70]])),
     "static_obstacles[0]", ["zero area"]),
    ("moving-shape-self-intersecting", "mbow.yaml",
     _yaml(_set(GOOD, "dynamic_obstacles[0].shape", [[0, 0], [1, 1], [1, 0], [0, 1]])),
     "dynamic_obstacles[0].shape", ["self-intersecting"]),
    ("world-inverted", "inv.yaml", _yaml(_set(GOOD, "world", [100, 0, 0, 100])), "world",
     ["inverted or empty"]),
    ("world-empty", "wempty.yaml", _yaml(_set(GOOD, "world", [0, 0, 100, 0])), "world",
     ["inverted or empty"]),
    ("world-3-numbers", "w3.yaml", _yaml(_set(GOOD, "world", [0, 0, 100])), "world",
     ["[xmin, ymin, xmax, ymax]", "got 3"]),
    ("negative-margin", "margin.yaml", _yaml(_set(GOOD, "margin", -0.5)), "margin",
     [">= 0", "-0.5"]),
    ("speed-zero", "speed0.yaml", _yaml(_set(GOOD, "robot.speed", 0)), "robot.speed",
     ["> 0", "got 0"]),
    ("speed-negative", "speedneg.json", _json(_set(GOOD, "robot.speed", -1.5)), "robot.speed",
     ["> 0"]),
    ("max-speed-below-speed", "maxspeed.yaml", _yaml(_set(GOOD, "robot.max_speed", 1.0)),
     "robot.max_speed", [">= speed (1.5)", "got 1"]),
    ("sensor-range-zero", "sensor.yaml", _yaml(_set(GOOD, "robot.sensor_range", 0.0)),
     "robot.sensor_range", ["> 0"]),
    ("negative-appear", "appear.yaml", _yaml(_set(GOOD, "dynamic_obstacles[0].appear", -2)),
     "dynamic_obstacles[0].appear", [">= 0", "-2"]),
    ("negative-duration", "dur.yaml",
     _yaml(_set(GOOD, "dynamic_obstacles[0].legs[1].duration", -10)),
     "dynamic_obstacles[0].legs[1].duration", [">= 0", "-10"]),
    ("unknown-enlarge", "enl.yaml", _yaml({**GOOD, "enlarge": "round"}), "enlarge",
     ["'bbox'", "'offset'", "'round'"]),
    ("unknown-method", "meth.yaml", _yaml({**GOOD, "planner": {"method": "astar"}}),
     "planner.method", ["'ga'", "'exact'", "'astar'"]),
    ("unknown-ga-setting", "ga.yaml", _yaml({**GOOD, "planner": {"ga": {"populaton": 30}}}),
     "planner.ga.populaton", ["unknown key", "did you mean 'population'"]),
    ("bad-ga-rate", "rate.yaml",
     _yaml({**GOOD, "planner": {"ga": {"mutation": {"generation": 1.5, "individual": 0.3}}}}),
     "planner.ga.mutation.generation", ["<= 1"]),
    ("unknown-dynamic-setting", "dyn.json",
     _json({**GOOD, "planner": {"dynamic": {"trap_wiat": 3}}}), "planner.dynamic.trap_wiat",
     ["unknown key", "trap_wait"]),
    ("unsupported-version", "v2.yaml", _yaml({**GOOD, "version": 2}), "version",
     ["unsupported format version 2"]),
    ("version-as-float", "v1f.yaml", _yaml({**GOOD, "version": 1.0}), "version",
     ["expected the integer 1", "1.0"]),
    ("version-as-text", "v1s.json", _json({**GOOD, "version": "1"}), "version",
     ["expected the number 1", "text '1'"]),
    ("start-outside-world", "sout.yaml", _yaml(_set(GOOD, "robot.start", [-1, 5])),
     "robot.start", ["outside the world", "[0, 0, 100, 100]"]),
    ("goal-outside-world", "gout.json", _json(_set(GOOD, "robot.goal", [95, 100.5])),
     "robot.goal", ["outside the world"]),
    ("goal-in-enlarged-obstacle", "gin.yaml", _yaml(_set(GOOD, "robot.goal", [50, 50])),
     "robot.goal", ["inside enlarged obstacle static_obstacles[0]"]),
    ("start-in-margin", "smargin.yaml", _yaml(_set(GOOD, "robot.start", [39.5, 50])),
     "robot.start", ["inside enlarged obstacle static_obstacles[0]", "margin 1"]),
    ("duplicate-yaml-key", "dup.yaml", _yaml(GOOD) + "margin: 2\n", None,
     ["duplicate key 'margin'", "line"]),
    ("duplicate-json-key", "dup.json", '{"version": 1, "version": 1}', None,
     ["duplicate key 'version'"]),
    ("unknown-extension", "scene.txt", _yaml(GOOD), None, ["unknown file type '.txt'"]),
    ("no-extension", "scene", _yaml(GOOD), None, ["unknown file type"]),
    ("directory", "folder.yaml", "DIR", None, ["directory"]),
]


def _make(tmp_path: Path, name: str, content) -> str:
    path = tmp_path / name
    if content == "DIR":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content, encoding="utf-8")
    return str(path)


def _check_one_line(err: str, path: str, field: str | None, words: list[str]) -> str:
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, f"not exactly one line: {err!r}"
    line = err.rstrip("\n")
    prefix = f"gwac: error: {path}: "
    assert line.startswith(prefix), line
    rest = line[len(prefix):]
    if field is not None:
        assert rest.startswith(f"{field}: "), line
        rest = rest[len(field) + 2:]
    assert rest.strip(), "the problem is not stated"
    for w in words:
        assert w in rest, f"{w!r} not in {line!r}"
    return line


@pytest.mark.parametrize("command", ["validate", "plan", "graph"])
@pytest.mark.parametrize(("name", "content", "field", "words"),
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_one_line_exit_2(tmp_path, capsys, command, name, content, field, words):
    path = _make(tmp_path, name, content)
    argv = [command, path]
    if command != "validate":
        argv += ["--out", str(tmp_path / "out.json")]
    if command == "plan":
        argv += ["--method", "exact"]
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 2
    _check_one_line(err, path, field, words)
    assert not (tmp_path / "out.json").exists()
    assert "OK" not in out


def test_unreadable_file(tmp_path, capsys, monkeypatch):
    """Permission denied: real chmod when not root, else the same OSError simulated."""
    path = tmp_path / "secret.yaml"
    path.write_text(_yaml(GOOD))
    if os.geteuid() != 0:
        path.chmod(0)
    else:
        def deny(self):
            raise PermissionError(13, "Permission denied", str(self))

        monkeypatch.setattr(Path, "read_bytes", deny)
    assert main(["validate", str(path)]) == 2
    _check_one_line(capsys.readouterr().err, str(path), None,
                    ["cannot read file", "Permission denied"])


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_file_real_chmod(tmp_path):
    path = tmp_path / "secret.yaml"
    path.write_text(_yaml(GOOD))
    path.chmod(0)
    proc = subprocess.run([*_gwac_program(), "validate", str(path)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    _check_one_line(proc.stderr, str(path), None, ["Permission denied"])


@pytest.mark.parametrize("case", ["missing-file", "malformed-yaml", "yaml-nan", "binary",
                                  "negative-duration", "goal-in-enlarged-obstacle"])
def test_bad_input_real_process(tmp_path, case):
    """The installed program itself: exit 2, one line, no traceback."""
    _, name, content, field, words = next(c for c in CASES if c[0] == case)
    path = _make(tmp_path, name, content)
    command = "plan" if case.startswith(("goal", "negative")) else "validate"
    proc = subprocess.run([*_gwac_program(), command, path], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    _check_one_line(proc.stderr, path, field, words)
    assert proc.stdout == ""


def test_several_problems_are_counted(tmp_path, capsys):
    bad = _set(_set(GOOD, "margin", -1), "robot.speed", "fast")
    path = _make(tmp_path, "two.yaml", _yaml(bad))
    assert main(["validate", path]) == 2
    line = _check_one_line(capsys.readouterr().err, path, None, [])
    assert line.endswith("(and 1 more problem)")


# --------------------------------------------------------------------------------------
# good input


@pytest.mark.parametrize("suffix", [".yaml", ".yml", ".json"])
def test_validate_ok_one_line_summary(tmp_path, capsys, suffix):
    path = tmp_path / f"good{suffix}"
    path.write_text(_json(GOOD) if suffix == ".json" else _yaml(GOOD))
    assert main(["validate", str(path)]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out.count("\n") == 1
    assert out.startswith(f"OK: {path}: ")
    assert "'cli test'" in out
    assert "100 x 100 m" in out
    assert "2 static obstacles (8 enlarged vertices, bbox margin 1)" in out
    assert "1 moving obstacle" in out


def test_validate_builtin_name(capsys):
    assert main(["validate", "fig5"]) == 0
    assert capsys.readouterr().out.startswith("OK: fig5: ")


def test_unknown_builtin_name_lists_builtins(capsys):
    assert main(["validate", "no_such_scene"]) == 2
    line = _check_one_line(capsys.readouterr().err, "no_such_scene", None, ["built-in"])
    assert "fig5" in line


def test_schema_is_json_schema_of_the_models(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert schema["type"] == "object"
    assert set(schema["properties"]) == set(Scenario.model_fields)
    assert set(schema["required"]) == {"version", "world", "margin", "robot"}
    assert schema["additionalProperties"] is False
    defs = schema["$defs"]
    assert set(defs["Robot"]["properties"]) == {"start", "goal", "speed", "max_speed",
                                                "sensor_range"}
    assert set(defs["Leg"]["properties"]) == {"velocity", "duration"}
    assert set(defs["DynamicObstacle"]["properties"]) == {"shape", "start", "appear",
                                                           "disappear", "legs"}
    assert set(defs["GAConfig"]["properties"]) >= {"population", "generations", "crossover"}
    for name, d in defs.items():
        if d.get("type") == "object":
            assert d.get("additionalProperties") is False, name
    enlarge = schema["properties"]["enlarge"]
    assert set(enlarge["enum"]) == {"bbox", "offset"}
    assert defs["Robot"]["properties"]["speed"]["exclusiveMinimum"] == 0


@pytest.mark.parametrize("bad", [
    {**GOOD, "margn": 1},
    {**GOOD, "margin": -1.0},
    {**GOOD, "version": 2},
    {**GOOD, "enlarge": "circle"},
    {**GOOD, "robot": {**GOOD["robot"], "speed": 0}},
    {**GOOD, "dynamic_obstacles": [{"shape": [[0, 0], [1, 0], [0, 1]], "legs": []}]},
    {**GOOD, "planner": {"dynamic": {"trap_wait": 0}}},
    {k: v for k, v in GOOD.items() if k != "robot"},
])
def test_schema_validates_good_and_rejects_bad_when_jsonschema_installed(bad):
    jsonschema = pytest.importorskip("jsonschema")  # in the dev extra, so CI runs this
    from gwac.scenario import scenario_from_dict, scenario_json_schema

    schema = scenario_json_schema()
    jsonschema.validate(GOOD, schema)
    for name in ("env1", "env2", "fig5"):  # the built-in scenes, as their files hold them
        raw = yaml.safe_load((Path(__file__).parents[1] / "src" / "gwac" / "scenario" / "data"
                              / f"{name}.yaml").read_text())
        jsonschema.validate(raw, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
    with pytest.raises(ValueError):  # and the loader refuses it too
        scenario_from_dict(bad)


# --------------------------------------------------------------------------------------
# graph and plan


def test_graph_json_paper_numbering(tmp_path, capsys):
    src = tmp_path / "good.yaml"
    src.write_text(_yaml(GOOD))
    out = tmp_path / "graph.json"
    assert main(["graph", str(src), "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data) == {"nodes", "kinds", "obstacle", "A", "B"}
    g = build_visibility(load_scenario(src))
    n = g.n_vertices
    assert n == 8
    assert data["kinds"] == ["vertex"] * n + ["start", "goal"]
    assert data["nodes"][n] == GOOD["robot"]["start"]
    assert data["nodes"][n + 1] == GOOD["robot"]["goal"]
    assert data["obstacle"] == [0, 0, 0, 0, 1, 1, 1, 1, None, None]
    np.testing.assert_allclose(data["A"], g.A, atol=1e-6)
    np.testing.assert_array_equal(data["B"], g.B)
    assert np.array(data["A"]).shape == (n + 2, n + 2)
    # bbox enlargement of obstacle 0 (40..60 grown by 1), counter-clockwise from (xmin, ymin)
    assert data["nodes"][:4] == [[39, 39], [61, 39], [61, 61], [39, 61]]


def test_graph_to_stdout(capsys):
    assert main(["graph", "fig5"]) == 0
    out = capsys.readouterr().out.splitlines()
    data = json.loads(out[-1])
    assert len(data["nodes"]) == 10


def test_graph_out_bad_suffix(tmp_path, capsys):
    assert main(["graph", "fig5", "--out", str(tmp_path / "graph.txt")]) == 2
    _check_one_line(capsys.readouterr().err, str(tmp_path / "graph.txt"), None,
                    ["--out must end in .json"])


def test_plan_out_missing_folder(tmp_path, capsys):
    target = tmp_path / "nope" / "plan.json"
    assert main(["plan", "fig5", "--method", "exact", "--out", str(target)]) == 2
    _check_one_line(capsys.readouterr().err, str(target), None, ["does not exist"])


def test_plan_exact_json(tmp_path, capsys):
    src = tmp_path / "good.json"
    src.write_text(_json(GOOD))
    out = tmp_path / "plan.json"
    assert main(["plan", str(src), "--method", "exact", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "exact" in stdout and "ok" in stdout
    data = json.loads(out.read_text())
    assert set(data) == {"method", "status", "vertices", "path", "length", "compute_time_s"}
    assert data["method"] == "exact" and data["status"] == "ok"
    g = build_visibility(load_scenario(src))
    n = g.n_vertices
    assert data["vertices"][0] == n + 1 and data["vertices"][-1] == n + 2
    path = np.array(data["path"])
    np.testing.assert_allclose(path, g.nodes[np.array(data["vertices"]) - 1])
    seg = np.hypot(*np.diff(path, axis=0).T)
    assert data["length"] == pytest.approx(seg.sum(), rel=1e-12)
    for a, b in zip(data["vertices"][:-1], data["vertices"][1:], strict=True):
        assert g.A[a - 1, b - 1] >= 0
    assert data["compute_time_s"] >= 0


WALL = {**GOOD, "dynamic_obstacles": [],
        "static_obstacles": [[[45, -10], [55, -10], [55, 110], [45, 110]]]}
RING = {**GOOD, "dynamic_obstacles": [], "robot": {**GOOD["robot"], "goal": [80, 80]},
        "static_obstacles": [
            [[70, 70], [90, 70], [90, 72], [70, 72]],
            [[88, 70], [90, 70], [90, 90], [88, 90]],
            [[70, 88], [90, 88], [90, 90], [70, 90]],
            [[70, 70], [72, 70], [72, 90], [70, 90]],
        ]}


@pytest.mark.parametrize("scene", [WALL, RING], ids=["wall", "ring"])
def test_plan_exact_no_path_is_a_status(tmp_path, capsys, scene):
    src = tmp_path / "closed.yaml"
    src.write_text(_yaml(scene))
    out = tmp_path / "plan.json"
    assert main(["plan", str(src), "--method", "exact", "--out", str(out)]) == 3
    stdout, err = capsys.readouterr()
    assert "Traceback" not in err and "error" not in err
    assert err.count("\n") == 1 and "no collision-free path" in err
    assert "no_path" in stdout
    data = json.loads(out.read_text())
    assert data["status"] == "no_path"
    assert data["vertices"] == [] and data["path"] == [] and data["length"] is None


def test_plan_no_path_real_process(tmp_path):
    src = tmp_path / "wall.yaml"
    src.write_text(_yaml(WALL))
    proc = subprocess.run([*_gwac_program(), "plan", str(src), "--method", "exact", "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "no collision-free path" in proc.stderr


@pytest.mark.parametrize("argv, what", [
    (["plan", "fig5", "--seed", "-1"], "--seed: must be >= 0"),
    (["simulate", "fig5", "--method", "exact", "--seed", "-2"], "--seed: must be >= 0"),
    (["plan", "fig5", "--stall", "0"], "--stall:"),
    (["simulate", "fig5", "--method", "exact", "--sensing-period", "inf"],
     "--sensing-period: must be a finite number > 0"),
    (["simulate", "fig5", "--method", "exact", "--sensing-period", "0"],
     "--sensing-period: must be a finite number > 0"),
])
def test_bad_flags_give_one_line(capsys, argv, what):
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gwac: error:") and what in err[0]


@pytest.mark.parametrize("argv, what", [
    (["plan", "fig5", "--sede", "1"], "gwac: error: unrecognized arguments: --sede"),
    (["plan", "fig5", "--seed", "x"], "gwac plan: error: argument --seed: invalid int value"),
    (["simulate", "fig5", "--method", "dijkstra"], "gwac simulate: error: argument --method"),
    (["simulate"], "gwac simulate: error: the following arguments are required: FILE"),
    (["fly"], "gwac: error: argument COMMAND: invalid choice: 'fly'"),
])
def test_usage_errors_give_one_line(capsys, argv, what):
    assert main(argv) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(what) and "--help" in err[0]
    assert cap.out == ""


def test_a_failing_animation_writer_is_one_line(tmp_path, capsys, monkeypatch):
    import gwac.plotting
    from gwac.plotting import AnimationError

    def broken(run, path, **kw):
        raise AnimationError(f"{path}: ffmpeg failed (exit status 1)")

    monkeypatch.setattr(gwac.plotting, "animate_run", broken)
    out = tmp_path / "run.gif"
    assert main(["simulate", "fig5", "--method", "exact", "--animate", str(out),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"gwac: error: {out}: ffmpeg failed (exit status 1)"]


def test_help_and_version_exit_0(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("gwac ")
    assert main(["simulate", "--help"]) == 0
    assert "--sensing-period" in capsys.readouterr().out


def test_plot_into_a_directory_is_one_line(tmp_path, capsys):
    target = tmp_path / "fig.png"
    target.mkdir()
    assert main(["plan", "fig5", "--method", "exact", "--plot", str(target), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is a directory" in err[0]


def test_a_reader_that_closes_the_pipe_gets_no_traceback(tmp_path):
    # `gwac graph SCENE | head -c 1`: the graph JSON (matrices A and B of ~250 vertices, MBs)
    # is far larger than a pipe's buffer, so the writer is still writing when the reader
    # goes away; no traceback, exit 141
    import subprocess
    import sys

    scene = tmp_path / "s.yaml"
    assert main(["generate", "--like", "env1", "--obstacles", "60", "--seed", "0", "--out",
                 str(scene), "--quiet"]) == 0
    code = "import sys; from gwac.cli import main; sys.exit(main(sys.argv[1:]))"
    p = subprocess.Popen([sys.executable, "-c", code, "graph", str(scene)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert p.stdout.read(1)  # it has started writing
    p.stdout.close()  # the reader goes away before the writer is done
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == 141
    assert "Traceback" not in err and "BrokenPipeError" not in err
