"""The scale figures of ``gwac bench run`` (issue 12): a large experiment of on-line runs in
one command, its memory over time, and what the audit found.

The experiment is ``{generate: env1, seeds: [0 .. N/2 - 1]}`` and the same for env2, with one
run configuration, ``{simulate: STRATEGY}`` (default ``gwac``): N on-line runs, each audited.
It is written beside the database and run as ``gwac bench run EXP --out DB --workers W`` in a
child process. Every ``--sample`` seconds the resident set of that process and all its
descendants (the client, the scheduler, the workers and the runs they fork) is summed, with
the number of rows committed so far; the samples go to ``OUT/memory.csv``. At the end the
database is read with ``sqlite3``: rows per status, runs with an avoidable contact and their
total, unavoidable contacts, and the median and p95 of the arrival ratio.

"Without growing memory" is judged on the samples: the median resident set over the first
and over the last tenth of the run (by rows done), and their ratio.

Usage::

    .venv/bin/python benchmarks/bench_scale.py --runs 10000 --workers 2 --out /tmp/scale
    .venv/bin/python benchmarks/bench_scale.py --runs 200 --workers 1 --out /tmp/scale1
"""

from __future__ import annotations

import argparse
import csv
import os
import signal
import sqlite3
import statistics
import subprocess
import sys
import time
from pathlib import Path

import psutil
import yaml


def _tree_rss(proc: psutil.Process) -> float:
    total = 0.0
    try:
        procs = [proc, *proc.children(recursive=True)]
    except psutil.Error:
        return total
    for p in procs:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total / 2**20


def _rows(db: Path) -> int:
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0) as con:
            return int(con.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.Error:
        return 0


def _percentile(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    values = sorted(values)
    k = min(len(values) - 1, max(0, round(q * (len(values) - 1))))
    return values[k]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10000, help="on-line runs (even)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--strategy", default="gwac")
    ap.add_argument("--sample", type=float, default=5.0, help="seconds between samples")
    ap.add_argument("--out", type=Path, required=True, help="folder for the files")
    ap.add_argument("--gwac", default=str(Path(sys.executable).with_name("gwac")))
    args = ap.parse_args(argv)
    half = args.runs // 2
    args.out.mkdir(parents=True, exist_ok=True)
    exp_file = args.out / "experiment.yaml"
    exp_file.write_text(yaml.safe_dump({
        "experiment": f"scale-{args.runs}",
        "scenes": [{"generate": "env1", "seeds": list(range(half))},
                   {"generate": "env2", "seeds": list(range(half))}],
        "runs": [{"simulate": args.strategy}], "time_limit_s": 120}))
    db = args.out / "results.db"
    db.unlink(missing_ok=True)
    start = time.perf_counter()
    # the run in its own process group, which goes with this script: a stopped script must
    # not leave a client (and its cluster) writing the database behind it
    child = subprocess.Popen([args.gwac, "bench", "run", str(exp_file), "--out", str(db),
                              "--workers", str(args.workers), "--quiet"],
                             start_new_session=True)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    proc = psutil.Process(child.pid)
    samples: list[tuple[float, float, int]] = []
    try:
        while child.poll() is None:
            samples.append((time.perf_counter() - start, _tree_rss(proc), _rows(db)))
            time.sleep(args.sample)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGTERM)
            child.wait()
    wall = time.perf_counter() - start
    with (args.out / "memory.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seconds", "rss_mb", "rows"])
        w.writerows([(round(t, 1), round(m, 1), n) for t, m, n in samples])
    print(f"exit {child.returncode}; wall {wall:.0f} s for {args.runs} runs on "
          f"{args.workers} workers ({args.runs / wall:.2f} runs/s)")
    with sqlite3.connect(db) as con:
        statuses = dict(con.execute(
            "SELECT e.description, COUNT(*) FROM runs r JOIN enums e ON e.name = 'status' "
            "AND e.value = r.status GROUP BY r.status").fetchall())
        n = con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        avoid_runs, avoid = con.execute(
            "SELECT COUNT(*), COALESCE(SUM(avoidable), 0) FROM runs "
            "WHERE avoidable > 0").fetchone()
        unavoid = con.execute("SELECT COALESCE(SUM(unavoidable), 0) FROM runs").fetchone()[0]
        ratios = [r for (r,) in con.execute(
            "SELECT arrival_ratio FROM runs WHERE arrival_ratio IS NOT NULL")]
        mem = [m for (m,) in con.execute("SELECT memory FROM runs WHERE memory IS NOT NULL")]
    print(f"rows {n}; status {statuses}")
    print(f"avoidable contacts: {avoid} in {avoid_runs} runs; unavoidable contacts: {unavoid}")
    print(f"arrival ratio (top-speed bound) over {len(ratios)} runs: median "
          f"{statistics.median(ratios) if ratios else float('nan'):.3f}, p95 "
          f"{_percentile(ratios, 0.95):.3f}")
    if mem:
        print(f"per-run peak memory (MB): median {statistics.median(mem):.1f}, max "
              f"{max(mem):.1f}")
    busy = [s for s in samples if 0 < s[2] < n]
    if len(busy) >= 20:
        tenth = max(1, len(busy) // 10)
        first = statistics.median(m for _, m, _ in busy[:tenth])
        last = statistics.median(m for _, m, _ in busy[-tenth:])
        print(f"resident set of the process tree: median {first:.0f} MB over the first tenth, "
              f"{last:.0f} MB over the last tenth (ratio {last / first:.3f}); max "
              f"{max(m for _, m, _ in samples):.0f} MB; {len(samples)} samples")
    return child.returncode


if __name__ == "__main__":
    raise SystemExit(main())
