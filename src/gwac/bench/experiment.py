"""The experiment file of ``gwac bench``: scenes x runs x seeds, validated at the boundary.

An experiment file (YAML or JSON) names the experiment, lists its scenes (paper-like scenes
made by :func:`gwac.maps.generate.generate_scene`, or scenario files found by a glob relative
to the experiment file), its runs (a static planner, or an on-line strategy driving a global
path) and the time limit per run. :func:`load_experiment` reads it, with one-line errors
``file: field: problem``; :meth:`Experiment.expand` lists the concrete runs with stable ids.

Examples
--------
>>> exp = experiment_from_dict({
...     "experiment": "smoke",
...     "scenes": [{"generate": "env1", "seeds": [0, 1]}],
...     "runs": [{"planner": "gwac-exact"}, {"planner": "gwac-ga", "seeds": [0, 1]},
...              {"simulate": "vo"}],
...     "time_limit_s": 60,
... })
>>> [r.id for r in exp.expand()][:4]
['env1-s0/gwac-exact', 'env1-s0/gwac-ga/0', 'env1-s0/gwac-ga/1', 'env1-s0/simulate-vo']
>>> len(exp.expand()), exp.scenes[1].id
(8, 'env1-s1')
"""

from __future__ import annotations

import difflib
import glob
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from ..errors import ScenarioError
from ..scenario._messages import _first_error, _format_loc, _short, _what
from ..scenario.io import parse_text, read_text
from ..scenario.models import DynamicConfig, GAConfig, Scenario, _Located

__all__ = [
    "PLANNERS", "STRATEGIES", "SCENE_KINDS", "OMPL_PLANNERS", "GenerateScenes", "FileScenes",
    "PlannerRun", "SimulateRun", "ExperimentFile", "SceneSpec", "RunConfig", "Run",
    "Experiment", "load_experiment", "experiment_from_dict", "experiment_json_schema",
]

#: The static planners a run may name (peers need their packages; see docs/bench.md).
PLANNERS = ("gwac-exact", "gwac-ga", "extremitypathfinder", "pyvisgraph",
            "ompl-rrtstar", "ompl-bitstar", "ompl-prmstar")

#: The OMPL planner classes (``ompl.geometric.<name>``) behind the ``ompl-*`` names.
OMPL_PLANNERS = {"ompl-rrtstar": "RRTstar", "ompl-bitstar": "BITstar",
                 "ompl-prmstar": "PRMstar"}

#: The on-line strategies a ``simulate`` run may name.
STRATEGIES = ("gwac", "vo", "gwac-steer", "orca", "wait")

#: The kinds of generated scenes (:data:`gwac.maps.generate.LIKE`).
SCENE_KINDS = ("env1", "env2")

#: The default time limit per run, seconds.
DEFAULT_TIME_LIMIT_S = 60.0

_CONFIG = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

SeedList = Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)]
Name = Annotated[str, Field(min_length=1, max_length=200)]
ParamValue = bool | int | float | str


def _no_repeats(seeds: list[int] | None) -> list[int] | None:
    if seeds is not None:
        seen: set[int] = set()
        for k, s in enumerate(seeds):
            if s in seen:
                raise _Located(f"seed {s} is listed twice", (k,))
            seen.add(s)
    return seeds


class GenerateScenes(BaseModel):
    """``{generate: env1|env2, seeds: [...]}``: one paper-like scene per seed, as
    ``gwac generate --like KIND --seed S`` makes it."""

    model_config = _CONFIG
    generate: Literal["env1", "env2"] = Field(description="the kind of scene (paper Table I)")
    seeds: SeedList = Field(description="one scene per seed, in this order")
    n_obstacles: Annotated[int, Field(ge=1)] | None = Field(
        None, description="override the number of static obstacles")
    n_moving: Annotated[int, Field(ge=0)] | None = Field(
        None, description="override the number of moving obstacles")

    @field_validator("seeds")
    @classmethod
    def _seeds_unique(cls, v: list[int]) -> list[int]:
        return _no_repeats(v)


class FileScenes(BaseModel):
    """``{file: GLOB}``: the scenario files that the glob matches (relative to the experiment
    file; ``**`` descends into folders), in sorted order."""

    model_config = _CONFIG
    file: Annotated[str, Field(min_length=1, max_length=1000)] = Field(
        description="a glob of scenario files (.yaml, .yml, .json)")
    kind: Annotated[str, Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")] = \
        Field("file", description="the scene kind of these scenes in the results (the "
                                  "report's per-kind panels), e.g. maps or crowds")


class _RunBase(BaseModel):
    model_config = _CONFIG
    name: Annotated[str, Field(min_length=1, max_length=200, pattern=r"^[^/]+$")] | None = \
        Field(None, description="the row name in plannerConfigs (default: planner or "
                                "simulate-STRATEGY); unique in the experiment, no '/'")
    seeds: SeedList | None = Field(
        None, description="one run per seed (absent: one run with the scene's planner.seed)")
    time_limit_s: Annotated[float, Field(gt=0.0)] | None = Field(
        None, description="this run's limit, s (default: the experiment's)")
    ga: GAConfig | None = Field(None, description="GA settings (planner gwac-ga only)")
    params: dict[Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")],
                 ParamValue] | None = Field(
        None, description="OMPL planner parameters (ompl-* only), set by "
                          "ompl.base.ParamSet.setParam(name, str(value))")

    @field_validator("seeds")
    @classmethod
    def _seeds_unique(cls, v: list[int] | None) -> list[int] | None:
        return _no_repeats(v)

    @model_validator(mode="after")
    def _options_fit_the_planner(self):
        planner = getattr(self, "planner", None)
        if self.ga is not None and planner != "gwac-ga":
            raise _Located(f"GA settings need planner gwac-ga (this run plans with {planner})",
                           ("ga",))
        if self.params is not None and planner not in OMPL_PLANNERS:
            raise _Located(f"params are OMPL planner parameters (ompl-* planners only); this "
                           f"run plans with {planner}", ("params",))
        return self


class PlannerRun(_RunBase):
    """``{planner: NAME, seeds: [...], ...}``: a static planner, one row per scene and seed."""

    planner: Literal[PLANNERS] = Field(description="the static planner")


class SimulateRun(_RunBase):
    """``{simulate: STRATEGY, planner: NAME, ...}``: the on-line phase with a strategy, along
    the global path of ``planner`` (default gwac-exact); every run is audited."""

    simulate: Literal[STRATEGIES] = Field(description="the on-line strategy")
    planner: Literal[PLANNERS] = Field("gwac-exact", description="the global planner")
    dynamic: DynamicConfig | None = Field(
        None, description="settings of the on-line phase (default: the scene's)")


def _key_of(kinds: tuple[str, ...]):
    def pick(v: Any) -> str | None:
        if isinstance(v, dict):
            return next((k for k in kinds if k in v), None)
        return next((k for k in kinds if hasattr(v, k)), None)
    return pick


SceneEntry = Annotated[
    Annotated[GenerateScenes, Tag("generate")] | Annotated[FileScenes, Tag("file")],
    Discriminator(_key_of(("generate", "file")), custom_error_type="scene_kind",
                  custom_error_message="a scene is {generate: KIND, seeds: [...]} or "
                                       "{file: GLOB}"),
]
RunEntry = Annotated[
    Annotated[SimulateRun, Tag("simulate")] | Annotated[PlannerRun, Tag("planner")],
    Discriminator(_key_of(("simulate", "planner")), custom_error_type="run_kind",
                  custom_error_message="a run is {planner: NAME, ...} or "
                                       "{simulate: STRATEGY, ...}"),
]


class ExperimentFile(BaseModel):
    """The experiment file as written: name, scenes, runs, time limit."""

    model_config = _CONFIG
    experiment: Name = Field(description="the experiment's name")
    description: str | None = Field(None, description="free text, kept in the results")
    scenes: Annotated[list[SceneEntry], Field(min_length=1)]
    runs: Annotated[list[RunEntry], Field(min_length=1)]
    time_limit_s: Annotated[float, Field(gt=0.0)] = Field(
        DEFAULT_TIME_LIMIT_S, description="the limit of each run, s")

    @model_validator(mode="after")
    def _names_unique(self):
        seen: dict[str, int] = {}
        for k, run in enumerate(self.runs):
            label = _label(run)
            if label in seen:
                raise _Located(f"run name {label!r} is already runs[{seen[label]}]'s; give "
                               f"one of them a distinct 'name'", ("runs", k))
            seen[label] = k
        return self


def _label(run: PlannerRun | SimulateRun) -> str:
    if run.name is not None:
        return run.name
    if isinstance(run, SimulateRun):
        return f"simulate-{run.simulate}" + ("" if run.planner == "gwac-exact"
                                             else f"/{run.planner}")
    return run.planner


@dataclass(frozen=True)
class SceneSpec:
    """One scene of an experiment: a generated one (kind and seed) or a scenario file.

    ``id`` is stable (``env1-s3``, or the file's path relative to the experiment file's
    folder) and names the scene's ``experiments`` row in the results.
    """

    id: str
    kind: str
    seed: int | None = None
    path: Path | None = None
    n_obstacles: int | None = None
    n_moving: int | None = None

    def build(self) -> Scenario:
        """The scenario: made by :func:`gwac.maps.generate.generate_scene` or read by
        :func:`gwac.scenario.load_scenario`.

        Returns
        -------
        Scenario
        """
        if self.path is not None:
            from ..scenario.io import load_scenario

            return load_scenario(self.path)
        from ..maps.generate import generate_scene  # plans: imported when asked for

        return generate_scene(self.kind, n_obstacles=self.n_obstacles,
                              n_moving=self.n_moving, seed=self.seed)


@dataclass(frozen=True)
class RunConfig:
    """One entry of ``runs``: a planner or strategy with its settings (a ``plannerConfigs``
    row of the results)."""

    name: str
    planner: str
    strategy: str | None
    seeds: tuple[int, ...] | None
    time_limit_s: float
    ga: GAConfig | None = None
    params: dict[str, Any] | None = None
    dynamic: DynamicConfig | None = None

    @property
    def online(self) -> bool:
        """True for a ``simulate`` run."""
        return self.strategy is not None

    def settings(self) -> dict[str, Any]:
        """The settings as flat ``name: value`` pairs (dotted names for nested ones), for the
        ``plannerConfigs`` row.

        Returns
        -------
        dict
        """
        out: dict[str, Any] = {"planner": self.planner, "time_limit_s": self.time_limit_s}
        if self.strategy is not None:
            out["strategy"] = self.strategy
        if self.planner in OMPL_PLANNERS:
            out["ompl_planner"] = f"geometric_{OMPL_PLANNERS[self.planner]}"
        for key, model in (("ga", self.ga), ("dynamic", self.dynamic)):
            if model is not None:
                out.update(_flat(model.model_dump(mode="json"), key))
        for k, v in sorted((self.params or {}).items()):
            out[f"params.{k}"] = v
        return out


def _flat(data: dict[str, Any], prefix: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}.{k}"))
        elif v is not None:
            out[f"{prefix}.{k}"] = v
    return out


@dataclass(frozen=True)
class Run:
    """One concrete run: a scene, a run configuration and a seed.

    ``id`` is ``SCENE/RUN`` or ``SCENE/RUN/SEED`` (``env1-s3/gwac-ga/1``): the same experiment
    file gives the same ids, which the results database keeps to resume.
    """

    id: str
    index: int
    scene: SceneSpec
    config: RunConfig
    seed: int | None
    time_limit_s: float


@dataclass(frozen=True)
class Experiment:
    """A loaded experiment: its scenes (globs resolved) and run configurations."""

    name: str
    time_limit_s: float
    scenes: tuple[SceneSpec, ...]
    configs: tuple[RunConfig, ...]
    description: str | None = None
    source: str | None = None
    spec: ExperimentFile | None = field(default=None, repr=False, compare=False)

    def expand(self) -> list[Run]:
        """The concrete runs, scene-major: for each scene (in file order; a glob's files
        sorted), each entry of ``runs`` in file order, each of its seeds in listed order.

        Returns
        -------
        list of Run
            ``index`` counts from 0 in this order; ids are unique.
        """
        out: list[Run] = []
        for scene in self.scenes:
            for cfg in self.configs:
                for seed in (cfg.seeds if cfg.seeds is not None else (None,)):
                    rid = f"{scene.id}/{cfg.name}" + ("" if seed is None else f"/{seed}")
                    out.append(Run(rid, len(out), scene, cfg, seed, cfg.time_limit_s))
        return out


def _strip_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop the union's tag that pydantic puts after ``scenes[k]`` / ``runs[k]``."""
    out: list[Any] = []
    for i, part in enumerate(loc):
        if (i >= 2 and isinstance(loc[i - 1], int) and loc[i - 2] in ("scenes", "runs")
                and part in ("generate", "file", "simulate", "planner")):
            continue
        out.append(part)
    return tuple(out)


_MODELS: dict[str, type[BaseModel]] = {"generate": GenerateScenes, "file": FileScenes,
                                       "simulate": SimulateRun, "planner": PlannerRun}


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model whose fields are allowed at the parent of ``loc`` (raw pydantic loc)."""
    model: type[BaseModel] | None = ExperimentFile
    for i, part in enumerate(loc[:-1]):
        if isinstance(part, int) or model is None:
            continue
        if i >= 2 and isinstance(loc[i - 1], int) and part in _MODELS:
            model = _MODELS[part]
            continue
        fld = model.model_fields.get(str(part))
        model = _model_in(fld.annotation) if fld is not None else None
    return model


def _model_in(ann: Any) -> type[BaseModel] | None:
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for arg in getattr(ann, "__args__", ()) or ():
        found = _model_in(arg)
        if found:
            return found
    return None


def _describe(err: dict[str, Any]) -> tuple[str, str]:
    """(field path, problem) for one pydantic error of an experiment file."""
    raw = tuple(err.get("loc", ()))
    kind = err.get("type", "")
    value = err.get("input")
    ctx = err.get("ctx") or {}
    exc = ctx.get("error")
    loc = _strip_tags(raw) + (exc.loc if isinstance(exc, _Located) else ())
    if "params" in loc:  # a parameter's name, or its value (tried as each scalar type)
        at = loc.index("params")
        if "[key]" in loc:
            return _format_loc(loc[:at + 1]), \
                f"{_short(value)} is not a parameter name (letters, digits and _)"
        if len(loc) > at + 1:
            return _format_loc(loc[:at + 2]), \
                f"expected a number, text or true/false, got {_what(value)}"
    where = _format_loc(loc) or "(top level)"
    if kind == "missing":
        return where, "required field is missing"
    if kind == "extra_forbidden":
        model = _model_at(raw)
        allowed = sorted(model.model_fields) if model else []
        guess = difflib.get_close_matches(str(raw[-1]), allowed, n=1)
        hint = f"; did you mean {guess[0]!r}?" if guess else ""
        return where, f"unknown key{hint} (allowed: {', '.join(allowed)})"
    if kind == "invalid_key":
        return (_format_loc(loc[:-1]) or "(top level)",
                f"key {_short(value)} is not a name (keys must be text)")
    if kind in ("scene_kind", "run_kind"):
        return where, f"{err.get('msg')}, got {_what(value)}"
    if kind == "literal_error":
        choices = [c.strip(" '") for c in str(ctx.get("expected", "")).replace(" or ", ", ")
                   .split(",")]
        if not isinstance(value, str):
            return where, f"expected one of {', '.join(choices)}, got {_what(value)}"
        guess = difflib.get_close_matches(value, choices, n=1)
        hint = f"; did you mean {guess[0]!r}?" if guess else ""
        return where, f"unknown name {_short(value)}{hint} (choose from {', '.join(choices)})"
    if kind in ("greater_than", "greater_than_equal"):
        op = ">" if kind == "greater_than" else ">="
        bound = next(iter(ctx.values()), "?")
        return where, f"must be {op} {bound:g} (got {_short(value)})"
    if kind == "finite_number":
        return where, f"must be a finite number (got {_short(value)})"
    if kind in ("int_type", "float_type", "int_parsing", "float_parsing", "int_from_float"):
        want = "an integer" if kind.startswith("int") else "a number"
        return where, f"expected {want}, got {_what(value)}"
    if kind == "string_type":
        return where, f"expected text, got {_what(value)}"
    if kind == "string_pattern_mismatch":
        return where, f"{_short(value)} may not contain '/' (it separates the parts of run ids)"
    if kind == "string_too_short":
        return where, "must not be empty"
    if kind in ("list_type", "tuple_type"):
        return where, f"expected a list, got {_what(value)}"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return where, f"expected a mapping of fields, got {_what(value)}"
    if kind == "too_short":
        return where, "must not be empty"
    if kind == "value_error":
        return where, str(exc) if exc is not None else err.get("msg", "invalid value")
    return where, f"{err.get('msg', 'invalid value')} (got {_short(value)})"


def experiment_from_dict(data: Any, base_dir: str | Path = ".", source: str | None = None,
                         check_files: bool = True) -> Experiment:
    """Validate a parsed experiment and resolve its scenes.

    Parameters
    ----------
    data : Any
        The parsed file (a mapping; anything else is an error).
    base_dir : str or Path
        The folder that ``file`` globs are relative to (the experiment file's).
    source : str, optional
        The file the data came from, named in the error messages.
    check_files : bool
        Read every scenario file the globs match now, so that a bad one is reported before
        anything runs (default True).

    Returns
    -------
    Experiment

    Raises
    ------
    ScenarioError
        With one line ``file: field: problem``: an unknown key or name, a glob that matches
        no file, a bad scenario file (its own message, after the glob's field), ...
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"expected a mapping of fields (experiment, scenes, runs, "
                            f"time_limit_s) at the top level, got {_what(data)}", source=source)
    try:
        spec = ExperimentFile.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        where, problem = _describe(_first_error(errors))
        n = len({_describe(e)[0] for e in errors} - {where})  # one per field
        more = f" (and {n} more problem{'s' if n > 1 else ''})" if n else ""
        raise ScenarioError(problem + more, field=where, source=source) from None
    base = Path(base_dir)
    scenes: list[SceneSpec] = []
    where_of: dict[str, str] = {}
    for k, entry in enumerate(spec.scenes):
        here = f"scenes[{k}]"
        if isinstance(entry, GenerateScenes):
            tag = "".join(f"-{c}{v}" for c, v in (("n", entry.n_obstacles),
                                                   ("m", entry.n_moving)) if v is not None)
            found = [SceneSpec(f"{entry.generate}{tag}-s{s}", entry.generate, seed=s,
                               n_obstacles=entry.n_obstacles, n_moving=entry.n_moving)
                     for s in entry.seeds]
        else:
            found = _glob_scenes(entry.file, base, f"{here}.file", source, check_files,
                                 entry.kind)
        for s in found:
            if s.id in where_of:
                raise ScenarioError(f"scene {s.id!r} is already in {where_of[s.id]} (each "
                                    f"scene once)", field=here, source=source)
            where_of[s.id] = here
        scenes.extend(found)
    configs = tuple(_config(run, spec.time_limit_s) for run in spec.runs)
    return Experiment(spec.experiment, spec.time_limit_s, tuple(scenes), configs,
                      description=spec.description, source=source, spec=spec)


def _glob_scenes(pattern: str, base: Path, where: str, source: str | None,
                 check: bool, kind: str = "file") -> list[SceneSpec]:
    full = Path(pattern) if Path(pattern).is_absolute() else base / pattern
    paths = sorted(Path(p) for p in glob.glob(str(full), recursive=True))
    paths = [p for p in paths if p.is_file()]
    if not paths:
        raise ScenarioError(f"{pattern!r} matches no file (relative to {base.resolve()})",
                            field=where,
                            source=source)
    out = []
    for p in paths:
        try:
            sid = p.relative_to(base).as_posix()
        except ValueError:
            sid = p.as_posix()
        if check:
            from ..scenario.io import load_scenario

            try:
                load_scenario(p)
            except ScenarioError as exc:
                inner = ": ".join(x for x in (sid, exc.field, exc.problem) if x)
                raise ScenarioError(inner, field=where, source=source) from None
        out.append(SceneSpec(sid, kind, path=p.resolve()))
    return out


def _config(run: PlannerRun | SimulateRun, default_limit: float) -> RunConfig:
    return RunConfig(
        name=_label(run), planner=run.planner,
        strategy=run.simulate if isinstance(run, SimulateRun) else None,
        seeds=None if run.seeds is None else tuple(run.seeds),
        time_limit_s=run.time_limit_s if run.time_limit_s is not None else default_limit,
        ga=run.ga, params=dict(run.params) if run.params is not None else None,
        dynamic=run.dynamic if isinstance(run, SimulateRun) else None)


def load_experiment(path: str | Path, check_files: bool = True) -> Experiment:
    """Read, validate and resolve an experiment file (YAML or JSON).

    Parameters
    ----------
    path : str or Path
        The ``.yaml``/``.yml``/``.json`` file; ``file`` globs are relative to its folder.
    check_files : bool
        Read every scenario file the globs match now (default True).

    Returns
    -------
    Experiment

    Raises
    ------
    ScenarioError
        With one line ``file: field: problem`` for any unreadable or invalid input.
    """
    path = Path(path)
    label = str(path)
    if not path.exists():
        raise ScenarioError("no such file", source=label)
    kind = {".yaml": "yaml", ".yml": "yaml", ".json": "json"}.get(path.suffix.lower())
    if kind is None:
        raise ScenarioError(f"unknown file type {path.suffix or '(none)'!r} (use .yaml, .yml "
                            f"or .json)", source=label)
    text = read_text(path, label)
    if not text.strip():
        raise ScenarioError("file is empty", source=label)
    try:
        data = parse_text(text, kind)
    except ScenarioError as exc:
        raise exc.with_source(label) from None
    return experiment_from_dict(data, path.parent, source=label, check_files=check_files)


def experiment_json_schema() -> dict[str, Any]:
    """The JSON Schema of the experiment file.

    Returns
    -------
    dict
        Draft 2020-12.
    """
    schema = ExperimentFile.model_json_schema()

    def close(node: Any) -> None:  # params: names of the pattern only
        if isinstance(node, dict):
            if "patternProperties" in node:
                node["additionalProperties"] = False
            for v in node.values():
                close(v)
        elif isinstance(node, list):
            for v in node:
                close(v)

    close(schema)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "gwac bench experiment"
    return schema
