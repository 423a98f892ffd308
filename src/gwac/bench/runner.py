"""The runner of ``gwac bench run``: the runs of an experiment as Dask tasks, their rows in
the results database as they come back.

:func:`execute_run` runs one run where it is called (on a Dask worker): it builds the scene
and calls the run's adapter (:mod:`gwac.bench.adapters`) in a forked child process, which
is killed at the run's limit. A run that raises gives a row with status ``error`` and the
error text, one that exceeds its limit ``time_limit``, one whose process dies ``crashed``;
the experiment goes on. :func:`run_experiment` sends the runs to a Dask ``LocalCluster``
(or an existing scheduler) and writes the rows with :class:`gwac.bench.ompldb.BenchmarkDB`,
committed at least every :data:`COMMIT_EVERY_S` seconds and at the end, so that ``resume``
finds what a stopped experiment had done (a stop loses at most that much work).

Dask is an extra (``pip install gwac[bench]``); without it :func:`run_experiment` raises
:class:`BenchSetupError` with the line to print.

Examples
--------
>>> from gwac.bench import experiment_from_dict
>>> exp = experiment_from_dict({"experiment": "x", "scenes": [{"generate": "env1",
...     "seeds": [0]}], "runs": [{"planner": "gwac-exact"}]})
>>> row = execute_run(exp.expand()[0])
>>> row["status"], row["solved"]
('ok', True)
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import sys
import time
import warnings
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import GwacError, OptionError
from .adapters import adapter_for, skip_reason
from .ompldb import BenchmarkDB

__all__ = ["BenchSetupError", "BenchSummary", "BATCH_MAX", "CLUSTER_CONFIG", "COMMIT_EVERY_S",
           "IN_FLIGHT_PER_WORKER", "batch_size", "execute_run", "execute_runs", "run_experiment",
           "INSTALL_HINT"]

#: The line printed when Dask is not installed.
INSTALL_HINT = "gwac bench run needs Dask distributed: pip install gwac[bench]"

class BenchSetupError(GwacError):
    """``gwac bench run`` cannot start (Dask missing, no cluster): one line to print."""


def _failed(status: str, error: str, elapsed: float) -> dict[str, Any]:
    return {"status": status, "solved": False, "time": float(elapsed), "error": error}


def _child(fd: int, run) -> None:  # pragma: no cover - runs in the forked child
    try:
        try:
            started = time.perf_counter()
            before = _resident()
            scn = run.scene.build()
            adapter = adapter_for(run.config)
            # the adapter gets what is left of the limit (a time-budgeted planner sizes its
            # budget by it): building the scene counts
            left = run.time_limit_s - (time.perf_counter() - started)
            row = adapter(scn, run.config, run.seed, left)
            row.setdefault("memory", _memory_mb(before))
            message: tuple = ("ok", row)
        except BaseException as exc:  # noqa: BLE001 - every failure is a row
            text = f"{type(exc).__name__}: {exc}".strip()
            message = ("error", text.splitlines()[0])
        data = pickle.dumps(message)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
    finally:
        os._exit(0)


def _read_until(fd: int, deadline: float) -> bytes | None:
    """All of ``fd`` up to its end, or None if the end does not come by ``deadline``."""
    chunks: list[bytes] = []
    while True:
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return None
        ready, _, _ = select.select([fd], [], [], left)
        if not ready:
            return None
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)


_WARM: list[bool] = []


def _warm() -> None:
    """Load the compiled kernels once in this process, so that forked children share them."""
    if _WARM:
        return
    _WARM.append(True)
    try:
        from ..online.simulate import simulate
        from ..planning.planner import plan
        from ..scenario.io import load_scenario

        fig5 = load_scenario("fig5")
        simulate(fig5, method="exact")
        plan(fig5, "ga")  # the GA's kernels too, or a GA run's budget pays for loading them
    except Exception:  # noqa: BLE001, S110 - only a speed-up; the runs report any failure
        pass


def _resident() -> tuple[float, float] | None:
    """This process's resident set now and its peak so far, bytes (Linux ``/proc``; None
    where they are unknown)."""
    try:
        with open("/proc/self/statm") as f:
            now = float(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        with open("/proc/self/status") as f:
            peak = next(float(line.split()[1]) * 1024 for line in f
                        if line.startswith("VmHWM:"))
    except (OSError, ValueError, IndexError, StopIteration):
        return None
    return now, peak


def _memory_mb(before: tuple[float, float] | None) -> float:
    """The growth of the resident set's peak since ``before`` (:func:`_resident`), MB."""
    after = _resident()
    if before is None or after is None:
        return math.nan
    return max(0.0, after[1] - before[0]) / 2**20


def execute_run(run) -> dict[str, Any]:
    """Run one run in a forked child process killed at its limit; its metrics, or a row
    saying how it failed.

    Parameters
    ----------
    run : gwac.bench.experiment.Run
        The run (its scene is built in the child).

    Returns
    -------
    dict
        The adapter's metrics (:mod:`gwac.bench.adapters`); for a run that raised
        ``status`` ``error`` and ``error`` the exception's first line, for one past its limit
        ``time_limit``, for one whose process died ``crashed``; ``solved`` False then and
        ``time`` the wall time until it was stopped. Every row also has ``wall_time``
        (seconds); a run that ends also ``memory``: its peak memory in MB, as OMPL's
        benchmarks measure it, the growth of its process's resident set (the forked child's
        peak, ``VmHWM``, less its resident set when it started; NaN off Linux).
    """
    reason = skip_reason(run.config)
    if reason is not None:
        return _failed("skipped", reason, 0.0)
    _warm()
    rfd, wfd = os.pipe()
    start = time.perf_counter()
    with warnings.catch_warnings():  # forking a multi-threaded worker: the child only computes
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        os.close(rfd)
        _child(wfd, run)
    os.close(wfd)
    try:
        data = _read_until(rfd, start + run.time_limit_s)
    finally:
        os.close(rfd)
    elapsed = time.perf_counter() - start
    if data is None:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        row = _failed("time_limit", f"stopped at the limit of {run.time_limit_s:g} s",
                      elapsed)
    else:
        _, code = os.waitpid(pid, 0)
        try:
            kind, value = pickle.loads(data)
        except Exception:  # noqa: BLE001 - the child died before it wrote its row
            status = os.waitstatus_to_exitcode(code)
            row = _failed("crashed", f"the run's process died (exit status {status})",
                          elapsed)
        else:
            row = value if kind == "ok" else _failed("error", value, elapsed)
    row["wall_time"] = float(elapsed)
    return row


@dataclass
class BenchSummary:
    """What :func:`run_experiment` did: run ids by outcome."""

    done: list[str] = field(default_factory=list)
    resumed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise BenchSetupError(INSTALL_HINT) from exc
    return distributed


#: Dask settings in force while ``gwac bench run`` has its cluster and client (a worker
#: that its nanny restarts gets them too): no 10 ms stack sampling in the workers (for the
#: dashboard's profile; the dashboard is off), and the cluster's housekeeping less often,
#: the memory monitor too (it checks a worker's memory every 1 s instead of 100 ms; the
#: runs' own memory is in their forked children). On a machine whose every core runs a
#: worker, the CPU this saves goes to the runs (docs/bench.md, "Running an experiment").
CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def _client(distributed, workers: int | None, scheduler: str | None):
    """A client of ``scheduler``, or of a new local cluster (returned too, to close)."""
    if scheduler is not None:
        try:
            return distributed.Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise BenchSetupError(f"--scheduler {scheduler}: cannot connect ({exc})") from exc
    n = workers if workers is not None else (os.cpu_count() or 1)
    import logging

    # No dashboard; the scheduler's own HTTP routes on a free port (its default, 8787, may be
    # another cluster's, and taking it would print a warning).
    cluster = distributed.LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
        scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"},
        env={"NUMBA_NUM_THREADS": "1"}, silence_logs=logging.CRITICAL)
    return distributed.Client(cluster), cluster


def _say(stream, line: str) -> None:
    if stream is not None:
        print(line, file=stream, flush=True)


def run_experiment(experiment, out: str | Path, *, workers: int | None = None,
                   scheduler: str | None = None, resume: bool = False,
                   log: Any = sys.stderr,
                   on_row: Callable[[Any, dict[str, Any]], None] | None = None,
                   progress: Callable[[int, str], Any] | None = None) -> BenchSummary:
    """Run an experiment's runs on Dask and write their rows to ``out``.

    Parameters
    ----------
    experiment : gwac.bench.experiment.Experiment
        The loaded experiment (:func:`gwac.bench.load_experiment`).
    out : str or Path
        The results database (created, or added to with ``resume``).
    workers : int, optional
        Worker processes of the local cluster (one thread each; default the CPU count).
    scheduler : str, optional
        The address of an existing Dask scheduler to use instead of a local cluster (its
        workers need gwac installed).
    resume : bool, optional
        Skip the runs whose ids are in ``out`` already; without it a database holding runs
        is refused.
    log : file, optional
        Where the one-line messages go (a skipped configuration, a finished run); None for
        none.
    on_row : callable, optional
        Called as ``on_row(run, row)`` after each row is written (committed within
        :data:`COMMIT_EVERY_S` seconds).
    progress : callable, optional
        A progress-bar maker, ``progress(total, description)`` returning an object with
        ``update(done, info)`` and ``close()`` (:func:`gwac.progress.make_progress`); with
        one, the bar replaces the per-run lines.

    Notes
    -----
    At most :data:`IN_FLIGHT_PER_WORKER` tasks per worker are submitted at a time, the next
    as each task's rows come back, so the memory of the client and the scheduler does not
    grow with the size of the experiment. A task is one run, or in a large experiment a
    batch of up to :data:`BATCH_MAX` (:func:`batch_size`); a batch lost with its worker is
    sent again one run per task, so that only a run that kills its worker fails.

    Returns
    -------
    BenchSummary

    Raises
    ------
    BenchSetupError
        Dask not installed, or the scheduler not reachable.
    OptionError
        ``out`` holds runs and ``resume`` is not given, or it is not a results database.
    """
    if workers is not None and workers < 1:
        raise OptionError(f"--workers: must be >= 1 (got {workers})")
    distributed = _import_distributed()
    summary = BenchSummary()
    with BenchmarkDB(out) as db:
        have = db.run_keys()
        if have and not resume:
            raise OptionError(f"{out}: already holds {len(have)} runs; give --resume to add "
                              f"the missing ones, or another --out")
        todo = []
        for run in experiment.expand():
            if run.id in have:
                summary.resumed.append(run.id)
            elif skip_reason(run.config) is not None:
                summary.skipped.append(run.id)
            else:
                todo.append(run)
        for cfg in experiment.configs:
            reason = skip_reason(cfg)
            if reason is not None:
                _say(log, reason)
        if todo:
            import dask  # (installed with distributed)

            # for the cluster's whole life: a worker its nanny restarts reads them again
            with dask.config.set(CLUSTER_CONFIG):
                _dispatch(distributed, experiment, db, todo, workers, scheduler, log,
                          on_row, summary, progress)
        db.finish()
    return summary


#: Rows are committed when this many seconds have passed since the last commit (and at
#: the end): a commit (an fsync) took the client about 4 ms, a limit of a few hundred rows
#: per second however many workers there are.
COMMIT_EVERY_S = 1.0

#: Tasks in flight per worker: enough to keep every worker busy, few enough that an
#: experiment of any size holds a bounded number of runs and results at once.
IN_FLIGHT_PER_WORKER = 4

#: Runs per task, at most. An experiment with many more runs than fill the workers' windows
#: sends them in batches (:func:`execute_runs`), so that the client's and the scheduler's
#: work per task (about 17 ms, on the cores the runs need) is shared by several runs; a
#: small one sends them one by one.
BATCH_MAX = 8


def batch_size(runs: int, workers: int) -> int:
    """Runs per task for an experiment of ``runs`` runs on ``workers`` workers.

    Parameters
    ----------
    runs : int
        Runs to do.
    workers : int
        Workers of the cluster.

    Returns
    -------
    int
        1 until the runs fill every worker's window (:data:`IN_FLIGHT_PER_WORKER` tasks)
        four times over, then more, up to :data:`BATCH_MAX`.

    Examples
    --------
    >>> batch_size(10, 2), batch_size(400, 2), batch_size(10_000, 2)
    (1, 8, 8)
    """
    return max(1, min(BATCH_MAX, runs // (workers * IN_FLIGHT_PER_WORKER * 4)))


def execute_runs(runs: list) -> list[dict[str, Any]]:
    """:func:`execute_run` for each run of a batch, in order.

    Parameters
    ----------
    runs : list of gwac.bench.experiment.Run

    Returns
    -------
    list of dict
        Their rows.
    """
    return [execute_run(run) for run in runs]


def _n_workers(client, workers: int | None) -> int:
    if workers is not None:
        return workers
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # noqa: BLE001 - only sizes the window
        return os.cpu_count() or 1


def _dispatch(distributed, experiment, db, todo, workers, scheduler, log, on_row,
              summary, progress) -> None:
    client, cluster = _client(distributed, workers, scheduler)
    bar = None if progress is None else progress(len(todo), experiment.name)
    try:
        n_workers = _n_workers(client, workers)
        window = IN_FLIGHT_PER_WORKER * n_workers
        size = batch_size(len(todo), n_workers)
        batches = deque(todo[i:i + size] for i in range(0, len(todo), size))
        futures: dict[Any, Any] = {}

        def submit() -> Any:
            if not batches:
                return None
            batch = batches.popleft()
            fut = client.submit(execute_runs, batch, pure=False,
                                key=f"gwac-bench-{batch[0].index}-{len(batch)}-{os.getpid()}-"
                                    f"{time.time_ns()}")
            futures[fut] = batch
            return fut

        queue = distributed.as_completed([f for f in (submit() for _ in range(window))
                                          if f is not None])
        done = 0
        committed = time.perf_counter()
        for fut in queue:
            batch = futures.pop(fut)
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker died or the task failed
                text = f"{type(exc).__name__}: {exc}".strip().splitlines()[0]
                rows = None if len(batch) > 1 else [_failed("crashed", text, math.nan)]
            fut.release()
            if rows is None:  # a batch lost: each of its runs again on its own, so that
                batches.extendleft([run] for run in reversed(batch))  # only a culprit fails
            nxt = submit()
            if nxt is not None:
                queue.add(nxt)
            for run, row in zip(batch, rows or (), strict=False):
                db.record(run, row, experiment=experiment.name)
                now = time.perf_counter()
                if now - committed >= COMMIT_EVERY_S:
                    db.commit()
                    committed = now
                done += 1
                (summary.failed if row.get("status") in ("error", "crashed", "time_limit")
                 else summary.done).append(run.id)
                if bar is not None:
                    bar.update(done, f"{run.id}: {row.get('status')}")
                else:
                    t = row.get("time")
                    _say(log, f"[{done}/{len(todo)}] {run.id}: {row.get('status')}"
                              + (f" ({t:.3g} s)" if isinstance(t, float) and math.isfinite(t)
                                 else ""))
                if on_row is not None:
                    on_row(run, row)
    finally:
        db.commit()  # what came back, also when the experiment is stopped (Ctrl-C)
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
