"""Reading, validating and writing scenario files (YAML or JSON), the built-in scenarios and
the JSON Schema.

Everything that reads a scenario goes through :func:`load_scenario`, which raises
:class:`~gwac.errors.ScenarioError` with one line naming the file, the field and the problem.

Examples
--------
>>> from gwac.scenario import scenario_from_dict
>>> scn = scenario_from_dict({
...     "version": 1, "world": [0, 0, 100, 100], "margin": 1.0,
...     "robot": {"start": [5, 5], "goal": [95, 95], "speed": 1.5, "max_speed": 5,
...               "sensor_range": 20},
...     "static_obstacles": [[[40, 40], [60, 40], [60, 60], [40, 60]]],
... })
>>> scn.enlarge, len(scn.static_obstacles)
('bbox', 1)
"""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..errors import ScenarioError
from ..geometry.polygons import inside_world, obstacles_containing, tolerance
from ._messages import _describe, _first_error, _what
from .models import Scenario

__all__ = [
    "load_scenario", "scenario_from_dict", "scenario_to_dict", "save_scenario",
    "builtin_names", "builtin_path", "resolve_source", "scenario_json_schema", "parse_text",
    "read_text",
]


class _PyUniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses duplicate keys (a silent overwrite hides typos)."""


class _UniqueKeyLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """The same with libyaml's parser where PyYAML has it (about 10 times faster)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)  # YAML merge keys (<<: *anchor), as SafeLoader does
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "a key must be a name, not a list or mapping", key_node.start_mark
            ) from None
        if key in mapping:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", mark
            )
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


for _loader in (_PyUniqueKeyLoader, _UniqueKeyLoader):
    _loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
    # YAML 1.1 (PyYAML) reads 1e3 and 2E-5 as text; read them as numbers, as YAML 1.2 and
    # JSON do.
    _loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )


def _load_yaml(text: str) -> Any:
    """``text`` read by the fast loader; a syntax error is read again by the pure-Python one,
    which accepts what it always accepted and words its errors as it always did."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - safe loader subclass
    except yaml.constructor.ConstructorError:
        raise  # ours or SafeConstructor's: the same message and place from both loaders
    except yaml.YAMLError:
        if _UniqueKeyLoader.__mro__[1] is yaml.SafeLoader:
            raise
    return yaml.load(text, Loader=_PyUniqueKeyLoader)  # noqa: S506 - safe loader subclass


def parse_text(text: str, kind: str) -> Any:
    """Parse scenario-like text: JSON or YAML (safe loader, duplicate keys refused, 1e3 read as
    a number). YAML is read by libyaml's parser (``yaml.CSafeLoader``) where PyYAML has it,
    with the pure-Python parser's messages for malformed text.

    Parameters
    ----------
    text : str
        The file's text.
    kind : {"json", "yaml"}
        The format.

    Returns
    -------
    Any
        The parsed data.

    Raises
    ------
    ScenarioError
        For malformed text (the message says where; the caller adds the file's name).
    """
    if kind == "json":
        try:
            return json.loads(text, object_pairs_hook=_unique_pairs)
        except json.JSONDecodeError as exc:
            raise ScenarioError(
                f"malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
            ) from None
    try:
        return _load_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        context = getattr(exc, "context", None)
        if context and problem.startswith("but "):
            problem = f"{context} {problem}"
        problem = " ".join(problem.split())
        raise ScenarioError(f"malformed YAML{where}: {problem}") from None


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ScenarioError(f"malformed JSON: duplicate key {key!r}")
        out[key] = value
    return out


def builtin_names() -> list[str]:
    """Names of the scenarios shipped inside the package (``gwac scenarios`` lists them)."""
    data = resources.files("gwac.scenario") / "data"
    return sorted(p.name.rsplit(".", 1)[0] for p in data.iterdir() if p.name.endswith(".yaml"))


def builtin_path(name: str) -> Path:
    """Path of the built-in scenario ``name``.

    Parameters
    ----------
    name : str
        A name of :func:`builtin_names`, without the ``.yaml`` extension (e.g. ``"fig5"``).

    Returns
    -------
    pathlib.Path
        The scenario's YAML file inside the package.

    Raises
    ------
    ScenarioError
        When there is no such built-in scenario (the message lists them).
    """
    path = Path(str(resources.files("gwac.scenario") / "data" / f"{name}.yaml"))
    if not path.is_file():
        raise ScenarioError(
            f"no such file or built-in scenario (built-ins: {', '.join(builtin_names())})",
            source=name,
        )
    return path


def resolve_source(source: str | Path) -> Path:
    """Return the file for ``source``: an existing path, or the file of a built-in name.

    Parameters
    ----------
    source : str or Path
        A path; a string without ``/`` or ``.`` that is not an existing path is taken as a
        built-in name (:func:`builtin_path`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ScenarioError
        When the path does not exist and is not a built-in name.
    """
    path = Path(source)
    if path.exists():
        return path
    if isinstance(source, str) and "/" not in source and "." not in source:
        return builtin_path(source)
    raise ScenarioError("no such file", source=str(source))


def read_text(path: Path, label: str) -> str:
    """The text of a UTF-8 file (a BOM is dropped), or one-line errors for what is not.

    Parameters
    ----------
    path : Path
        The file.
    label : str
        How the file is named in the errors.

    Returns
    -------
    str

    Raises
    ------
    ScenarioError
        For a folder, an unreadable file, binary data or text that is not UTF-8.
    """
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a file", source=label) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read file ({exc.strerror})", source=label) from None
    if b"\x00" in raw:
        raise ScenarioError("not a text file (binary data)", source=label)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError("not a text file (not valid UTF-8)", source=label) from None


def load_scenario(source: str | Path) -> Scenario:
    """Read, validate and return a scenario.

    Parameters
    ----------
    source : str or Path
        A ``.yaml``/``.yml``/``.json`` file, or the name of a built-in scenario
        (see :func:`builtin_names`).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With one line ``file: field: problem`` for any unreadable or invalid input.
    """
    path = resolve_source(source)
    label = str(source)
    suffix = path.suffix.lower()
    kind = {".yaml": "yaml", ".yml": "yaml", ".json": "json"}.get(suffix)
    if kind is None:
        raise ScenarioError(
            f"unknown file type {suffix or '(none)'!r} (use .yaml, .yml or .json)", source=label
        )
    text = read_text(path, label)
    if not text.strip():
        raise ScenarioError("file is empty", source=label)
    try:
        data = parse_text(text, kind)
        return scenario_from_dict(data)
    except ScenarioError as exc:
        raise exc.with_source(label) from None


def scenario_from_dict(data: Any, source: str | None = None) -> Scenario:
    """Validate a parsed mapping and return a :class:`Scenario`.

    Besides the field checks of the models this checks the scene as a whole: start and goal
    inside the world and outside every enlarged static obstacle.

    Parameters
    ----------
    data : Any
        The parsed file: a mapping of the format's fields (anything else is an error).
    source : str, optional
        The file (or built-in name) the data came from, named in the error message.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        For the first problem found.
    """
    if not isinstance(data, dict):
        raise ScenarioError(
            f"expected a mapping of fields (version, world, margin, robot, ...) at the top "
            f"level, got {_what(data)}",
            source=source,
        )
    try:
        scn = Scenario.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        field, problem = _describe(_first_error(errors))
        more = f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
        raise ScenarioError(problem + (more if len(errors) > 1 else ""), field=field,
                            source=source) from None
    _check_scene(scn, source)
    return scn


def _check_scene(scn: Scenario, source: str | None) -> None:
    polys = scn.enlarged_obstacles()
    for name in ("start", "goal"):
        p = getattr(scn.robot, name)
        if not inside_world(p, scn.world):
            raise ScenarioError(
                f"({p[0]:g}, {p[1]:g}) is outside the world "
                f"[{', '.join(f'{v:g}' for v in scn.world)}]",
                field=f"robot.{name}", source=source)
        inside = obstacles_containing(p, polys, tolerance(scn.world))
        if inside:
            k = inside[0]
            raise ScenarioError(
                f"({p[0]:g}, {p[1]:g}) is inside enlarged obstacle static_obstacles[{k}] "
                f"(margin {scn.margin:g}, enlarge {scn.enlarge})",
                field=f"robot.{name}", source=source)


def scenario_to_dict(scn: Scenario) -> dict[str, Any]:
    """The scenario as plain data, ready for YAML or JSON.

    Parameters
    ----------
    scn : Scenario

    Returns
    -------
    dict
        The fields in JSON mode (lists, numbers, strings), those that are None left out;
        :func:`scenario_from_dict` reads it back.
    """
    return scn.model_dump(mode="json", exclude_none=True)


def save_scenario(scn: Scenario, path: str | Path) -> Path:
    """Write ``scn`` as YAML or JSON, chosen by the extension of ``path``.

    Parameters
    ----------
    scn : Scenario
    path : str or Path
        The file to write (overwritten): JSON for a ``.json`` extension (any case), YAML
        for any other.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    data = scenario_to_dict(scn)
    if path.suffix.lower() == ".json":
        path.write_text(json.dumps(data, indent=1) + "\n")
    else:
        path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return path


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema of scenario format version 1 (``gwac schema`` prints it)."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "gwac scenario, format version 1"
    return schema
