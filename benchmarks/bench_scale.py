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

With several ``--workers`` values and ``--rounds R`` the same experiment is run with each
worker count in turn, R times (1, 2, 1, 2, ...: a change in the machine's load falls on all
of them alike), each in ``OUT/wW-rK/``, and a table gives per run the whole command's wall
time and its *steady* throughput (rows per second between the samples at which a tenth and
nine tenths of the rows were written, leaving out the cluster's start and the last tasks),
then per round the ratios of each worker count to the first one, and their medians. With
several ``--gwac`` commands (e.g. a script running another source tree) each runs with each
worker count in every round (the commands' order turning from round to round, the folders
``OUT/gG-wW-rK/``): each command's worker counts against its own first one, and each
command against the first at the same worker count.
``--ceiling`` measures before each round what the machine itself gives: a pure-Python loop
(no numpy, no I/O) timed alone and then as two processes at once; ``2 * alone / slower of
the two`` is the most that two processes could get out of its two cores at that hour.

Usage::

    .venv/bin/python benchmarks/bench_scale.py --runs 10000 --workers 2 --out /tmp/scale
    .venv/bin/python benchmarks/bench_scale.py --runs 200 --workers 1 --out /tmp/scale1
    .venv/bin/python benchmarks/bench_scale.py --runs 200 --workers 1 2 --rounds 3 \
        --ceiling --sample 1 --out /tmp/pairs
    .venv/bin/python benchmarks/bench_scale.py --runs 200 --workers 1 2 --rounds 3 \
        --gwac .venv/bin/gwac /tmp/gwac-old --sample 1 --out /tmp/pairs
"""

from __future__ import annotations

import argparse
import csv
import math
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


_SPIN = "import time\nt = time.perf_counter()\ns = 0\nfor i in range(20_000_000):\n" \
        "    s += i * i\nprint(time.perf_counter() - t)"


def ceiling() -> tuple[float, float, float]:
    """(alone s, slower of two at once s, ratio): the machine's own two-process scaling."""
    def spin(k: int) -> list[float]:
        procs = [subprocess.Popen([sys.executable, "-c", _SPIN], stdout=subprocess.PIPE,
                                  text=True) for _ in range(k)]
        return [float(p.communicate()[0]) for p in procs]

    alone = spin(1)[0]
    two = max(spin(2))
    return alone, two, 2.0 * alone / two


def steady(samples: list[tuple[float, float, int]], n: int) -> float:
    """Rows per second between the first samples with a tenth and nine tenths of ``n``
    rows written (NaN when the samples are too coarse to tell)."""
    lo = next((s for s in samples if s[2] >= 0.1 * n), None)
    hi = next((s for s in samples if s[2] >= 0.9 * n), None)
    if lo is None or hi is None or hi[0] <= lo[0]:
        return float("nan")
    return (hi[2] - lo[2]) / (hi[0] - lo[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10000, help="on-line runs (even)")
    ap.add_argument("--workers", type=int, nargs="+", default=[2],
                    help="worker counts (several: each in turn, --rounds times)")
    ap.add_argument("--rounds", type=int, default=1, help="rounds of the worker counts")
    ap.add_argument("--ceiling", action="store_true",
                    help="before each round, the machine's own two-process scaling")
    ap.add_argument("--strategy", default="gwac")
    ap.add_argument("--sample", type=float, default=5.0, help="seconds between samples")
    ap.add_argument("--out", type=Path, required=True, help="folder for the files")
    ap.add_argument("--gwac", nargs="+", default=[str(Path(sys.executable).with_name("gwac"))],
                    help="the gwac command (several: each with each worker count in every "
                         "round, their order turning from round to round)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or len(set(args.workers)) != len(args.workers):
        ap.error("--rounds must be >= 1 and the --workers counts distinct")
    if len(set(args.gwac)) != len(args.gwac):
        ap.error("--gwac: the commands must be distinct")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    multi = len(args.gwac) > 1
    if len(args.workers) == 1 and not multi and args.rounds == 1 and not args.ceiling:
        return one(args, args.workers[0], args.out)["exit"]
    if multi:
        for i, g in enumerate(args.gwac):
            print(f"gwac {i + 1}: {g}")
    table = []
    for k in range(1, args.rounds + 1):
        ceil = ceiling() if args.ceiling else None
        if ceil is not None:
            print(f"round {k}: a pure-Python loop alone {ceil[0]:.2f} s, two at once "
                  f"{ceil[1]:.2f} s: ceiling {ceil[2]:.2f}x", flush=True)
        trees = list(range(len(args.gwac)))
        trees = trees[(k - 1) % len(trees):] + trees[:(k - 1) % len(trees)]
        for i in trees:
            for w in args.workers:
                name = f"gwac {i + 1}, {w} workers" if multi else f"{w} workers"
                print(f"round {k}, {name}:", flush=True)
                got = one(args, w, args.out / (f"g{i + 1}-w{w}-r{k}" if multi
                                               else f"w{w}-r{k}"), gwac=args.gwac[i])
                if got["exit"]:
                    return got["exit"]
                table.append({"round": k, "tree": i, "workers": w, "ceiling": ceil, **got})
    base = args.workers[0]
    # each tree's worker counts against its own first count in the same round, and with
    # several trees each tree against the first at the same count
    print("\n| round | " + ("gwac | " if multi else "") + "workers | wall s | runs/s "
          "| steady rows/s | wall ratio | steady ratio | ceiling |")
    print("|---|" + ("---|" if multi else "") + "---|---|---|---|---|---|---|")
    ratios: dict[str, list[tuple[float, float]]] = {}
    at = {(r["round"], r["tree"], r["workers"]): r for r in table}

    def ratio(row: dict, ref: dict) -> tuple[float, float]:
        return ref["wall"] / row["wall"], row["steady"] / ref["steady"]

    for row in sorted(table, key=lambda r: (r["round"], r["tree"], args.workers.index(
            r["workers"]))):
        ref = at[row["round"], row["tree"], base]
        wall_r, steady_r = ratio(row, ref)
        tree = f"gwac {row['tree'] + 1}, " if multi else ""
        if row["workers"] != base:
            ratios.setdefault(f"{tree}{row['workers']} workers against {base}", []).append(
                (wall_r, steady_r))
        if row["tree"]:
            first = at[row["round"], 0, row["workers"]]
            ratios.setdefault(f"gwac {row['tree'] + 1} against gwac 1, {row['workers']} "
                              "workers", []).append(ratio(row, first))
        ceil = f"{row['ceiling'][2]:.2f}" if row["ceiling"] and row is ref else ""
        print(f"| {row['round']} | " + (f"{row['tree'] + 1} | " if multi else "")
              + f"{row['workers']} | {row['wall']:.1f} | {args.runs / row['wall']:.2f} "
              f"| {row['steady']:.2f} | {wall_r:.2f} | {steady_r:.2f} | {ceil} |")
    for what, rs in ratios.items():
        steady_rs = [r[1] for r in rs if not math.isnan(r[1])]
        print(f"{what}: whole command median "
              f"{statistics.median(r[0] for r in rs):.2f}x, steady median "
              + (f"{statistics.median(steady_rs):.2f}x" if steady_rs else "unknown")
              + f" over {len(rs)} rounds"
              + (f" ({len(rs) - len(steady_rs)} without a steady rate: samples too coarse)"
                 if len(steady_rs) < len(rs) else ""))
    if args.ceiling:
        print(f"machine ceiling median {statistics.median(r['ceiling'][2] for r in table):.2f}x")
    return 0


def one(args, workers: int, out: Path, gwac: str | None = None) -> dict:
    """One ``gwac bench run`` of the experiment with ``workers`` workers, into ``out``
    (``gwac``: the command, default the first of ``--gwac``); its report printed, and its
    exit status, wall time and steady throughput."""
    half = args.runs // 2
    out.mkdir(parents=True, exist_ok=True)
    exp_file = out / "experiment.yaml"
    exp_file.write_text(yaml.safe_dump({
        "experiment": f"scale-{args.runs}",
        "scenes": [{"generate": "env1", "seeds": list(range(half))},
                   {"generate": "env2", "seeds": list(range(half))}],
        "runs": [{"simulate": args.strategy}], "time_limit_s": 120}))
    db = out / "results.db"
    db.unlink(missing_ok=True)
    start = time.perf_counter()
    # the run in its own process group, which goes with this script: a stopped script must
    # not leave a client (and its cluster) writing the database behind it
    child = subprocess.Popen([gwac or args.gwac[0], "bench", "run", str(exp_file), "--out",
                              str(db), "--workers", str(workers), "--quiet"],
                             start_new_session=True)
    proc = psutil.Process(child.pid)
    samples: list[tuple[float, float, int]] = []
    try:
        while child.poll() is None:
            samples.append((time.perf_counter() - start, _tree_rss(proc), _rows(db)))
            try:  # (not a sleep: the wall time is the child's, not the sampling's)
                child.wait(timeout=args.sample)
            except subprocess.TimeoutExpired:
                pass
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGTERM)
            child.wait()
    wall = time.perf_counter() - start
    with (out / "memory.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seconds", "rss_mb", "rows"])
        w.writerows([(round(t, 1), round(m, 1), n) for t, m, n in samples])
    print(f"exit {child.returncode}; wall {wall:.0f} s for {args.runs} runs on "
          f"{workers} workers ({args.runs / wall:.2f} runs/s)")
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
    rate = steady(samples, n)
    print(f"steady throughput (a tenth to nine tenths of the rows): {rate:.2f} rows/s")
    return {"exit": child.returncode, "wall": wall, "steady": rate}


if __name__ == "__main__":
    raise SystemExit(main())
