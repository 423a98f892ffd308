"""Scenario files, format version 1: models, loading, validation and saving.

The format is the public contract of ``shared/design/scenario-format.md`` and of the README.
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

import difflib
import json
import math
import re
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import ScenarioError

__all__ = [
    "Rate",
    "GAConfig",
    "DynamicConfig",
    "PlannerConfig",
    "Robot",
    "Leg",
    "DynamicObstacle",
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "save_scenario",
    "builtin_names",
    "builtin_path",
    "scenario_json_schema",
]

FORMAT_VERSION = 1

_CONFIG = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

Number = Annotated[float, Field(allow_inf_nan=False)]
Point = Annotated[list[Number], Field(min_length=2, max_length=2)]
Polygon = Annotated[list[Point], Field(min_length=3)]


def _polygon_problem(coords: list[list[float]]) -> str | None:
    """Return why ``coords`` is not a simple polygon, or None when it is one.

    All-collinear vertices are reported as a zero-area polygon (rather than as the
    self-intersection that a flat ring also is); the rest is
    :func:`gwac.geometry.polygon_problem`.
    """
    from .geometry import polygon_problem

    pts = [(float(x), float(y)) for x, y in coords]
    distinct = sorted(set(pts))
    if len(distinct) >= 3:
        (x0, y0), far = distinct[0], distinct[-1]
        dx, dy = far[0] - x0, far[1] - y0
        scale = math.hypot(dx, dy)
        if all(abs(dx * (y - y0) - dy * (x - x0)) <= 1e-12 * scale * max(scale, 1.0)
               for x, y in distinct):
            return "polygon has zero area (all its vertices lie on one line)"
    return polygon_problem(coords)


class Rate(BaseModel):
    """Two-level probability of a GA operator (paper Table II).

    ``generation`` is the probability that the operator is applied in a generation;
    ``individual`` is the share of the population it is applied to in that generation.
    """

    model_config = _CONFIG
    generation: Annotated[float, Field(ge=0.0, le=1.0)]
    individual: Annotated[float, Field(ge=0.0, le=1.0)]


class GAConfig(BaseModel):
    """Settings of the genetic planner; defaults are the paper's (Section IV.A, Table II)."""

    model_config = _CONFIG
    population: Annotated[int, Field(ge=2)] = 30
    generations: Annotated[int, Field(ge=1)] = 100
    stall_generations: Annotated[int, Field(ge=1)] | None = None
    crossover: Rate = Rate(generation=0.7, individual=0.6)
    mutation: Rate = Rate(generation=0.4, individual=0.3)
    repair: Rate = Rate(generation=0.85, individual=0.8)
    gene_inversion: Rate = Rate(generation=0.1, individual=0.05)
    block_inversion: Rate = Rate(generation=0.05, individual=0.5)


class DynamicConfig(BaseModel):
    """Settings of the on-line (W/A C) planner and of the simulator."""

    model_config = _CONFIG
    trap_wait: Annotated[float, Field(gt=0.0)] = 3.0
    sensing_period: Annotated[float, Field(gt=0.0)] = 0.1
    speed_step: Annotated[float, Field(gt=0.0)] = 0.1
    timeout_s: Annotated[float, Field(gt=0.0)] | None = None


class PlannerConfig(BaseModel):
    """The ``planner`` section: global method, seed, GA and dynamic settings."""

    model_config = _CONFIG
    method: Literal["ga", "exact"] = "ga"
    seed: Annotated[int, Field(ge=0)] = 0
    ga: GAConfig = GAConfig()
    dynamic: DynamicConfig = DynamicConfig()


class Robot(BaseModel):
    """The robot: a point with a cruise speed, a top speed and a sensor radius."""

    model_config = _CONFIG
    start: Point
    goal: Point
    speed: Annotated[float, Field(gt=0.0)]
    max_speed: Annotated[float, Field(gt=0.0)]
    sensor_range: Annotated[float, Field(gt=0.0)]

    @model_validator(mode="after")
    def _max_speed_at_least_speed(self) -> Robot:
        if self.max_speed < self.speed:
            raise _Located(
                f"must be >= speed ({self.speed:g}), got {self.max_speed:g}", ("max_speed",)
            )
        return self


class Leg(BaseModel):
    """One constant-velocity leg of a moving obstacle."""

    model_config = _CONFIG
    velocity: Point
    duration: Annotated[float, Field(ge=0.0)]


class DynamicObstacle(BaseModel):
    """A moving obstacle: ``shape`` around its reference point, which appears at ``start``
    at time ``appear`` and then follows ``legs``; after the last leg it stands still."""

    model_config = _CONFIG
    shape: Polygon
    start: Point
    appear: Annotated[float, Field(ge=0.0)] = 0.0
    legs: list[Leg] = []

    @field_validator("shape")
    @classmethod
    def _shape_simple(cls, v: list[list[float]]) -> list[list[float]]:
        problem = _polygon_problem(v)
        if problem:
            raise ValueError(problem)
        return v


class Scenario(BaseModel):
    """A whole scenario: world, margin, robot, static and moving obstacles, planner settings.

    Attributes follow the file format one to one; see the README for their meaning.
    """

    model_config = _CONFIG
    version: Literal[1]
    name: str | None = None
    world: Annotated[list[Number], Field(min_length=4, max_length=4)]
    margin: Annotated[float, Field(ge=0.0)]
    enlarge: Literal["bbox", "offset"] = "bbox"
    robot: Robot
    static_obstacles: list[Polygon] = []
    dynamic_obstacles: list[DynamicObstacle] = []
    planner: PlannerConfig = PlannerConfig()

    @field_validator("version", mode="before")
    @classmethod
    def _version_is_an_integer(cls, v: Any) -> Any:
        if isinstance(v, float):  # Literal[1] would take 1.0
            raise ValueError(f"expected the integer {FORMAT_VERSION}, got the number {v!r}")
        return v

    @field_validator("world")
    @classmethod
    def _world_not_inverted(cls, v: list[float]) -> list[float]:
        xmin, ymin, xmax, ymax = v
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(
                f"world [xmin, ymin, xmax, ymax] is inverted or empty "
                f"(xmax {xmax:g} <= xmin {xmin:g} or ymax {ymax:g} <= ymin {ymin:g})"
            )
        return v

    @field_validator("static_obstacles")
    @classmethod
    def _polygons_simple(cls, v: list[list[list[float]]]) -> list[list[list[float]]]:
        for k, poly in enumerate(v):
            problem = _polygon_problem(poly)
            if problem:
                raise _Located(problem, (k,))
        return v

    def with_planner(self, **changes: Any) -> Scenario:
        """Return a copy with planner settings replaced (e.g. ``method="exact"``, ``seed=3``)."""
        planner = self.planner.model_copy(update=changes)
        return self.model_copy(update={"planner": planner})


class _Located(ValueError):
    """A validator error that knows a sub-location inside its field."""

    def __init__(self, problem: str, loc: tuple[Any, ...]):
        super().__init__(problem)
        self.loc = loc


# --------------------------------------------------------------------------------------
# Error formatting


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _allowed_keys(loc: tuple[Any, ...]) -> list[str]:
    """Names of the fields allowed at the parent of ``loc`` (for unknown-key errors)."""
    model: type[BaseModel] | None = Scenario
    for part in loc[:-1]:
        if isinstance(part, int) or model is None:
            continue
        field = model.model_fields.get(str(part))
        if field is None:
            return []
        ann = field.annotation
        model = _model_in(ann)
    return sorted(model.model_fields) if model else []


def _model_in(ann: Any) -> type[BaseModel] | None:
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for arg in getattr(ann, "__args__", ()) or ():
        found = _model_in(arg)
        if found:
            return found
    return None


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _what(value: Any) -> str:
    """How a wrong value reads to someone who wrote YAML or JSON: ``text 'abc'``,
    ``true (a boolean)``, ``an empty value``, ``a list of 3 items``, ..."""
    if value is None:
        return "an empty value (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"text {_short(value)}"
    if isinstance(value, int):
        return f"the integer {_short(value)}"
    if isinstance(value, float):
        return f"the number {value!r}"
    if isinstance(value, dict):
        return f"a mapping {_short(value)}"
    if isinstance(value, list | tuple):
        return f"a list {_short(list(value))}"
    return f"{type(value).__name__} {_short(value)}"


_POINT_FIELDS = ("start", "goal", "velocity")


def _is_point(loc: tuple[Any, ...]) -> bool:
    """True when ``loc`` is the location of an ``[x, y]`` point."""
    if not loc:
        return False
    if loc[-1] in _POINT_FIELDS:
        return True
    if len(loc) == 3 and loc[0] == "static_obstacles":
        return True
    return len(loc) >= 2 and loc[-2] == "shape" and isinstance(loc[-1], int)


def _is_polygon(loc: tuple[Any, ...]) -> bool:
    """True when ``loc`` is the location of a polygon (a list of points)."""
    return (len(loc) == 2 and loc[0] == "static_obstacles") or (bool(loc) and loc[-1] == "shape")


def _length_problem(loc: tuple[Any, ...], kind: str, ctx: dict[str, Any], value: Any) -> str:
    n = len(value) if hasattr(value, "__len__") else "?"
    if loc == ("world",):
        return f"expected [xmin, ymin, xmax, ymax] (4 numbers), got {n} items"
    if _is_point(loc):
        return f"expected a point [x, y] (2 numbers), got {n} item{'s' if n != 1 else ''}"
    if _is_polygon(loc):
        return f"a polygon needs at least 3 vertices [[x, y], ...], got {n}"
    lo, hi = ctx.get("min_length"), ctx.get("max_length")
    want = f"at least {lo}" if kind == "too_short" else f"at most {hi}"
    return f"expected {want} items, got {n}"


def _bound(value: Any) -> str:
    return f"{value:g}" if isinstance(value, int | float) and not isinstance(value, bool) \
        else str(value)


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    """Return (field path, problem) for one pydantic error."""
    loc = tuple(err.get("loc", ()))
    kind = err.get("type", "")
    value = err.get("input")
    ctx = err.get("ctx") or {}
    # Errors raised inside our validators may carry a finer location.
    exc = ctx.get("error")
    if isinstance(exc, _Located):
        loc = loc + exc.loc
    field = _format_loc(loc) or "(top level)"
    if kind == "missing":
        return field, "required field is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(loc)
        guess = difflib.get_close_matches(str(loc[-1]), allowed, n=1) if allowed else []
        hint = f"; did you mean {guess[0]!r}?" if guess else ""
        listing = f" (allowed: {', '.join(allowed)})" if allowed else ""
        return field, f"unknown key{hint}{listing}"
    if kind == "invalid_key":
        return (_format_loc(loc[:-1]) or "(top level)",
                f"key {_short(value)} is not a name (keys must be text)")
    if kind == "finite_number":
        return field, f"must be a finite number (got {_short(value)})"
    if kind in ("float_type", "float_parsing") and isinstance(value, int) \
            and not isinstance(value, bool):
        return field, f"number is too large (got {_short(value)})"
    if kind in ("float_type", "int_type", "float_parsing", "int_parsing", "int_from_float"):
        want = "an integer" if kind.startswith("int") else "a number"
        if _is_point(loc[:-1]) and isinstance(loc[-1], int):
            want = "a number (a coordinate)"
        return field, f"expected {want}, got {_what(value)}"
    if kind in ("list_type", "tuple_type"):
        if _is_point(loc):
            return field, f"expected a point [x, y], got {_what(value)}"
        if _is_polygon(loc):
            return field, f"expected a polygon [[x, y], ...], got {_what(value)}"
        return field, f"expected a list, got {_what(value)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return field, f"expected a mapping of fields, got {_what(value)}"
    if kind == "string_type":
        return field, f"expected text, got {_what(value)}"
    if kind in ("too_short", "too_long"):
        return field, _length_problem(loc, kind, ctx, value)
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[kind]
        bound = _bound(next(iter(ctx.values()))) if ctx else "?"
        return field, f"must be {op} {bound} (got {_short(value)})"
    if kind == "literal_error":
        if loc == ("version",) and isinstance(value, str):
            return field, f"expected the number {FORMAT_VERSION}, got {_what(value)}"
        if loc == ("version",):
            return field, (f"unsupported format version {_short(value)} "
                           f"(this gwac reads version {FORMAT_VERSION})")
        return field, f"must be one of {ctx.get('expected', '?')} (got {_short(value)})"
    if kind == "value_error":
        return field, str(exc) if exc is not None else err.get("msg", "invalid value")
    return field, f"{err.get('msg', 'invalid value')} (got {_short(value)})"


def _first_error(errors: list[dict[str, Any]]) -> dict[str, Any]:
    """The error to report: an unknown key first (a typo also makes its field "missing")."""
    for err in errors:
        if err.get("type") == "extra_forbidden":
            return err
    return errors[0]


# --------------------------------------------------------------------------------------
# Reading


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses duplicate keys (a silent overwrite hides typos)."""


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


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)
# YAML 1.1 (PyYAML) reads 1e3 and 2E-5 as text; read them as numbers, as YAML 1.2 and JSON do.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _parse_text(text: str, kind: str) -> Any:
    if kind == "json":
        try:
            return json.loads(text, object_pairs_hook=_unique_pairs)
        except json.JSONDecodeError as exc:
            raise ScenarioError(
                f"malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
            ) from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - safe loader subclass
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
    data = resources.files("gwac") / "data"
    return sorted(p.name.rsplit(".", 1)[0] for p in data.iterdir() if p.name.endswith(".yaml"))


def builtin_path(name: str) -> Path:
    """Path of the built-in scenario ``name``."""
    path = Path(str(resources.files("gwac") / "data" / f"{name}.yaml"))
    if not path.is_file():
        raise ScenarioError(
            f"no such file or built-in scenario (built-ins: {', '.join(builtin_names())})",
            source=name,
        )
    return path


def resolve_source(source: str | Path) -> Path:
    """Return the file for ``source``: an existing path, or the file of a built-in name."""
    path = Path(source)
    if path.exists():
        return path
    if isinstance(source, str) and "/" not in source and "." not in source:
        return builtin_path(source)
    raise ScenarioError("no such file", source=str(source))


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
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a file", source=label) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read file ({exc.strerror})", source=label) from None
    if b"\x00" in raw:
        raise ScenarioError("not a text file (binary data)", source=label)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError("not a text file (not valid UTF-8)", source=label) from None
    if not text.strip():
        raise ScenarioError("file is empty", source=label)
    try:
        data = _parse_text(text, kind)
        return scenario_from_dict(data)
    except ScenarioError as exc:
        raise exc.with_source(label) from None


def scenario_from_dict(data: Any, source: str | None = None) -> Scenario:
    """Validate a parsed mapping and return a :class:`Scenario`.

    Besides the field checks of the models this checks the scene as a whole: start and goal
    inside the world and outside every enlarged static obstacle.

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
    from .geometry import enlarge_all, inside_world, obstacles_containing, tolerance

    polys = enlarge_all(scn)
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
    """The scenario as plain data, ready for YAML or JSON."""
    return scn.model_dump(mode="json", exclude_none=True)


def save_scenario(scn: Scenario, path: str | Path) -> Path:
    """Write ``scn`` as YAML or JSON, chosen by the extension of ``path``."""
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
