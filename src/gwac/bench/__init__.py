"""``gwac bench``: experiments of scenes x planners x seeds and their results.

* :mod:`gwac.bench.experiment` -- the experiment file (pydantic), :func:`load_experiment`,
  the concrete runs (:meth:`Experiment.expand`) and the JSON Schema;
* :mod:`gwac.bench.ompldb` -- the results database in OMPL's benchmark layout
  (:class:`BenchmarkDB`), which Planner Arena reads;
* :mod:`gwac.bench.adapters` -- the planners (``gwac-exact``, ``gwac-ga``) and on-line
  strategies (``gwac``, ``vo``, ``gwac-steer``) as rows of metrics; peers without an adapter
  are skipped with one line;
* :mod:`gwac.bench.runner` -- ``gwac bench run``: every run in a child process killed at its
  time limit, on Dask distributed (the ``bench`` extra; imported when used).

The report (``gwac bench report``) and the peers' adapters are not written yet: see
docs/bench.md.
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
