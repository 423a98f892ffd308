"""The CPU an idle Dask cluster of ``gwac bench run`` takes, with Dask's default settings and
with :data:`gwac.bench.runner.CLUSTER_CONFIG`.

A local cluster is started as ``gwac bench run`` starts it (``gwac.bench.runner._client``:
W worker processes of one thread, no dashboard), left idle for a few seconds, and then for
``--seconds`` the CPU time (user + system) of this process (the client, the scheduler and the
nannies) and of every process under it (the workers) is summed from ``/proc``. With the
quieter settings every process of the cluster is started, and restarted, inside them, as
``gwac bench run`` does; with Dask's defaults nothing is set. The two alternate
``--rounds`` times. On a machine whose every core runs a worker, this CPU comes out of the
runs. Linux only (``/proc``).

Usage::

    .venv/bin/python benchmarks/cluster_idle.py [--workers 2] [--seconds 20] [--rounds 2]
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import os
import statistics
import time


def _cpu_of_tree(pid: int) -> dict[int, float]:
    """CPU seconds (user + system) of ``pid`` and of each process under it."""
    tick = os.sysconf("SC_CLK_TCK")
    out: dict[int, float] = {}
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            out[p] = (int(fields[11]) + int(fields[12])) / tick
            for name in glob.glob(f"/proc/{p}/task/*/children"):
                with open(name) as f:
                    todo += [int(c) for c in f.read().split()]
        except (OSError, ValueError, IndexError):
            continue  # a process that has just gone
    return out


def idle_cpu(quiet: bool, workers: int, seconds: float) -> tuple[float, float]:
    """(CPU of this process, CPU of the workers) over ``seconds`` of an idle cluster."""
    import dask
    import distributed

    from gwac.bench.runner import CLUSTER_CONFIG, _client

    settings = dask.config.set(CLUSTER_CONFIG) if quiet else contextlib.nullcontext()
    with settings:
        client, cluster = _client(distributed, workers, None)
        try:
            time.sleep(3.0)  # the workers' start is not idle
            me = os.getpid()
            before = _cpu_of_tree(me)
            time.sleep(seconds)
            after = _cpu_of_tree(me)
        finally:
            client.close()
            cluster.close()
    used = {p: after[p] - before.get(p, 0.0) for p in after}
    return used.pop(me, 0.0), sum(used.values())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args(argv)
    if args.workers < 1 or args.seconds <= 0 or args.rounds < 1:
        ap.error("--workers and --rounds must be >= 1, --seconds > 0")
    got: dict[str, list[float]] = {"Dask's defaults": [], "CLUSTER_CONFIG": []}
    for k in range(1, args.rounds + 1):
        for quiet, name in ((False, "Dask's defaults"), (True, "CLUSTER_CONFIG")):
            main_s, workers_s = idle_cpu(quiet, args.workers, args.seconds)
            got[name].append(main_s + workers_s)
            print(f"round {k}, {name}: {main_s + workers_s:.2f} s of CPU in "
                  f"{args.seconds:g} s idle (client, scheduler and nannies {main_s:.2f} s, "
                  f"{args.workers} workers {workers_s:.2f} s)", flush=True)
    for name, values in got.items():
        print(f"{name}: median {statistics.median(values):.2f} s of CPU per "
              f"{args.seconds:g} s idle")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
