"""``gwac bench``: experiments of scenes x planners x seeds and their results.

* :mod:`gwac.bench.experiment` -- the experiment file (pydantic), :func:`load_experiment`,
  the concrete runs (:meth:`Experiment.expand`) and the JSON Schema;
* :mod:`gwac.bench.ompldb` -- the results database in OMPL's benchmark layout
  (:class:`BenchmarkDB`), which Planner Arena reads.

Running the runs (adapters, Dask) and the report are not written yet: see docs/bench.md.
"""

from __future__ import annotations

from .experiment import (
    OMPL_PLANNERS,
    PLANNERS,
    SCENE_KINDS,
    STRATEGIES,
    Experiment,
    ExperimentFile,
    Run,
    RunConfig,
    SceneSpec,
    experiment_from_dict,
    experiment_json_schema,
    load_experiment,
)
from .ompldb import BENCH_STATUSES, BenchmarkDB, settings_text

__all__ = ["PLANNERS", "STRATEGIES", "SCENE_KINDS", "OMPL_PLANNERS", "Experiment",
           "ExperimentFile", "Run", "RunConfig", "SceneSpec", "experiment_from_dict",
           "experiment_json_schema", "load_experiment", "BenchmarkDB", "BENCH_STATUSES",
           "settings_text"]
